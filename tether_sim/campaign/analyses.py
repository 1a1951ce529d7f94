"""What a campaign's `analysis:` section computes from the results table (and its figure).

    analysis: {kind: summary, metrics: [max_tension_N, ...], bins: 40}
        Monte Carlo: count, mean, std, min, 5/50/95 % quantiles and max of each metric over
        the ok runs (summary.csv) and a histogram per metric (summary.png).
    analysis: {kind: threshold, x: model.params.orbit.eccentricity,
               regular: [{metric: max_abs_theta_deg, max: 90.0}, {metric: time_to_target_orbits,
               finite: true}]}
        Largest x for which the run and every run at a smaller x are regular (each condition
        holds; a failed run is not regular), and the first x that is not (threshold.json,
        threshold.png). The grid's step bounds the answer's resolution.
    analysis: {kind: curves, x: <input column>, y: [metrics]}
        The metrics against one input (curves.csv, curves.png): a study like Modi's.
    analysis: {kind: contour, x: <input column>, y: <input column>, z: [metrics]}
        Each metric over a two-input grid, one filled contour per metric (contour.csv: the
        pivot tables, contour.png; failed runs and nan metrics left blank): a map like Ferro
        Ardanuy's Fig. 13.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from tether_base.errors import ScenarioError
from tether_sim.campaign import figures

__all__ = ["run_analysis", "summary_table", "regular_mask", "largest_regular", "check_analysis",
           "contour_grids"]


def check_analysis(spec) -> None:
    a = spec.analysis
    if not a:
        return
    kind = a.get("kind")
    if not isinstance(kind, str):
        raise ScenarioError(f"analysis.kind = {kind!r}: must be one of summary, threshold, "
                            "curves, contour")
    for key in ("metrics", "y", "z"):
        if key in a and not isinstance(a[key], (list, str)) and a[key] is not None:
            raise ScenarioError(f"analysis.{key} = {a[key]!r}: must be a metric name or a list")
    known = {"summary": {"kind", "metrics", "bins"}, "threshold": {"kind", "x", "regular"},
             "curves": {"kind", "x", "y"}, "contour": {"kind", "x", "y", "z"}}
    if kind not in known:
        raise ScenarioError(f"analysis.kind = {kind!r}: must be one of {sorted(known)}")
    unknown = sorted(set(a) - known[kind])
    if unknown:
        raise ScenarioError(f"analysis: unknown field(s) {unknown} for kind {kind}")
    for key in ("metrics", "y", "z"):
        if kind == "contour" and key == "y":
            continue  # contour's y is an input
        names = a.get(key) or []
        for m in [names] if isinstance(names, str) else names:
            if not isinstance(m, str) or m not in spec.metrics:
                raise ScenarioError(f"analysis.{key}: {m} is not in the campaign's metrics")
    if kind in ("threshold", "curves") and not (isinstance(a.get("x"), str)
                                                and a.get("x") in spec.input_columns):
        raise ScenarioError(f"analysis.x = {a.get('x')!r}: must be a varied path "
                            f"({list(spec.input_columns)})")
    if kind == "contour":
        for key in ("x", "y"):
            if not (isinstance(a.get(key), str) and a.get(key) in spec.input_columns):
                raise ScenarioError(f"analysis.{key} = {a.get(key)!r}: must be a varied path "
                                    f"({list(spec.input_columns)})")
        if a["x"] == a["y"] or not a.get("z"):
            raise ScenarioError("analysis: a contour needs two different inputs x, y and a "
                                "non-empty list of metrics z")
    if kind == "threshold":
        conds = a.get("regular")
        if not isinstance(conds, list) or not conds:
            raise ScenarioError("analysis.regular must be a non-empty list of conditions")
        for i, c in enumerate(conds):
            if not isinstance(c, dict) or c.get("metric") not in spec.metrics:
                raise ScenarioError(f"analysis.regular[{i}]: metric must be one of the "
                                    "campaign's metrics")
            if not set(c) - {"metric"} or set(c) - {"metric", "max", "min", "finite"}:
                raise ScenarioError(f"analysis.regular[{i}]: give max, min and/or finite: true")


def summary_table(table, metrics):
    import pandas as pd

    ok = table[table["status"] == "ok"]
    rows = []
    for m in metrics:
        v = pd.to_numeric(ok[m], errors="coerce").to_numpy(float)
        finite = v[np.isfinite(v)]
        q = np.quantile(finite, [0.05, 0.5, 0.95]) if finite.size else [math.nan] * 3
        rows.append({"metric": m, "runs_ok": int(len(ok)), "finite": int(finite.size),
                     "mean": float(finite.mean()) if finite.size else math.nan,
                     "std": float(finite.std(ddof=1)) if finite.size > 1 else math.nan,
                     "min": float(finite.min()) if finite.size else math.nan,
                     "p05": float(q[0]), "p50": float(q[1]), "p95": float(q[2]),
                     "max": float(finite.max()) if finite.size else math.nan})
    return pd.DataFrame(rows)


def regular_mask(table, conditions) -> np.ndarray:
    ok = (table["status"] == "ok").to_numpy().copy()
    for c in conditions:
        v = table[c["metric"]].to_numpy(float)
        with np.errstate(invalid="ignore"):
            if "max" in c:
                ok = ok & (v <= float(c["max"]))
            if "min" in c:
                ok = ok & (v >= float(c["min"]))
            if c.get("finite"):
                ok = ok & np.isfinite(v)
    return ok


def largest_regular(table, x: str, conditions) -> dict:
    """Largest x with every run at x' <= x regular; the first irregular x above it."""
    xs = table[x].to_numpy(float)
    reg = regular_mask(table, conditions)
    order = np.unique(xs)
    last, first_bad = math.nan, math.nan
    for value in order:
        if reg[xs == value].all():
            last = float(value)
        else:
            first_bad = float(value)
            break
    regular_values = [float(v) for v in order if reg[xs == v].all()]
    return {"largest_regular": last, "first_irregular": first_bad,
            "regular_above_first_irregular": [v for v in regular_values
                                              if math.isfinite(first_bad) and v > first_bad],
            "grid_step": float(np.min(np.diff(order))) if order.size > 1 else math.nan,
            "n_cases": int(len(table))}


def run_analysis(spec, table, output: Path) -> dict:
    """Write the analysis's files; return a short summary for the command's output."""
    a = spec.analysis
    kind = a["kind"]
    output = Path(output)
    if kind == "summary":
        metrics = a.get("metrics") or list(spec.metrics)
        summary = summary_table(table, metrics)
        summary.to_csv(output / "summary.csv", index=False)
        fig = figures.histograms(spec, table, metrics, int(a.get("bins", 40)),
                                 output / "summary.png")
        return {"summary": str(output / "summary.csv"), "figure": str(fig)}
    if kind == "threshold":
        result = largest_regular(table, a["x"], a["regular"])
        result.update(x=a["x"], criterion=a["regular"])
        (output / "threshold.json").write_text(json.dumps(result, indent=2) + "\n")
        fig = figures.threshold(spec, table, a["x"], a["regular"],
                                regular_mask(table, a["regular"]), result,
                                output / "threshold.png")
        return {"largest_regular": result["largest_regular"],
                "first_irregular": result["first_irregular"], "figure": str(fig)}
    if kind == "curves":
        cols = [a["x"]] + list(a["y"]) + ["status"]
        table[cols].sort_values(a["x"]).to_csv(output / "curves.csv", index=False)
        fig = figures.curves(spec, table, a["x"], a["y"], output / "curves.png")
        return {"curves": str(output / "curves.csv"), "figure": str(fig)}
    if kind == "contour":
        grids = contour_grids(table, a["x"], a["y"], a["z"])
        with open(output / "contour.csv", "w") as f:
            for name, grid in grids.items():
                f.write(f"# {name}: rows {a['y']}, columns {a['x']}\n")
                grid.to_csv(f)
        fig = figures.contour(spec, grids, a["x"], a["y"], output / "contour.png")
        return {"contour": str(output / "contour.csv"), "figure": str(fig)}
    raise ScenarioError(f"analysis.kind = {kind!r}")


def contour_grids(table, x: str, y: str, metrics) -> dict:
    """{metric: DataFrame indexed by y, columns x} over the ok runs (blank elsewhere)."""
    ok = table[table["status"] == "ok"] if "status" in table else table
    return {m: ok.pivot_table(index=y, columns=x, values=m, aggfunc="mean", dropna=False)
            .reindex(index=sorted(table[y].unique()), columns=sorted(table[x].unique()))
            for m in metrics}
