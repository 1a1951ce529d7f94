"""`kind: optimize`: tune inputs by scipy.optimize.minimize (Nelder-Mead) over a cost built
from a run's metrics, as Abel 2006 tunes his gains with MATLAB's fminsearch (eqs. 4.28-4.29,
appendix J).

    cost = sum_i weight_i * (metric_i - target_i) ** power_i      (optimize.cost)

Every evaluation is a case: one run in this process (Nelder-Mead is sequential), one row in
the results table with its values, metrics and `cost`, so --resume replays the evaluations
done from the table (same values -> same case id) and goes on where it stopped. A failed run
costs `failed_cost`. The simplex works in variables scaled by their initial values, so xatol
is relative. Every evaluation uses the campaign seed: the cost is a function of the variables.
Writes <output>/optimum.json (the best values, their cost and scipy's report).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from tether_sim.campaign.cases import Case, case_id, case_seed
from tether_sim.campaign.progress import Progress
from tether_sim.campaign.results import CampaignOutcome, ResultsStore, column_order, read_parts
from tether_sim.campaign.run_case import run_case

__all__ = ["run_optimize", "case_cost"]


def case_cost(spec, row: dict) -> float:
    opt = spec.optimize
    if row.get("status") != "ok":
        return opt.failed_cost
    total = 0.0
    for term in opt.cost:
        value = row.get(term.metric)
        if value is None or not math.isfinite(float(value)):
            return opt.failed_cost
        total += term.weight * (float(value) - term.target) ** term.power
    return total


def run_optimize(spec, output: Path, *, resume=False, overwrite=False, progress=True, stream=None,
                 analyse=True):
    from scipy.optimize import minimize

    opt = spec.optimize
    started = time.monotonic()
    store = ResultsStore(output, batch_rows=1, batch_s=0.0)  # an evaluation is seconds of work
    store.prepare(spec, resume, overwrite)
    cache = {}
    if resume:
        table = read_parts(store.parts, spec.fingerprint)
        cache = {r["case_id"]: r for r in table.to_dict("records")} if len(table) else {}
    scale = np.array([abs(v.initial) or 1.0 for v in opt.variables])
    seed = case_seed(spec.seed, 0)
    bar = Progress(opt.max_evaluations, 0, stream=stream, enabled=progress, label="optimize")
    state = {"n": 0, "run": 0, "failed": 0, "best": (math.inf, None)}

    def cost(z):
        values = {v.path: float(x) for v, x in zip(opt.variables, np.asarray(z) * scale)}
        cid = case_id(spec.base_hash, values, seed)
        row = cache.get(cid)
        if row is None:
            row = run_case(spec, Case(state["n"], cid, values, seed))
            row["cost"] = case_cost(spec, row)
            cache[cid] = row
            store.add([row])
            state["run"] += 1
            state["failed"] += row["status"] != "ok"
        state["n"] += 1
        bar.update([row])
        if row["cost"] < state["best"][0]:
            state["best"] = (row["cost"], values)
        return row["cost"]

    bounds = None
    if any(v.lower is not None or v.upper is not None for v in opt.variables):
        bounds = [(None if v.lower is None else v.lower / s,
                   None if v.upper is None else v.upper / s)
                  for v, s in zip(opt.variables, scale)]
    try:
        result = minimize(cost, np.array([v.initial for v in opt.variables]) / scale,
                          method="Nelder-Mead", bounds=bounds,
                          options={"maxfev": opt.max_evaluations, "xatol": opt.xatol,
                                   "fatol": opt.fatol})
    finally:
        store.flush()
        bar.finish()
    table = store.consolidate(column_order(spec) + ["cost"], spec.fingerprint)
    store.close()
    best_cost, best_values = state["best"]
    initial = {v.path: v.initial for v in opt.variables}
    initial_row = cache.get(case_id(spec.base_hash, initial, seed), {})
    report = {"best_values": best_values, "best_cost": best_cost,
              "initial_values": initial, "initial_cost": initial_row.get("cost"),
              "evaluations": state["n"], "runs_this_session": state["run"],
              "scipy_success": bool(result.success), "scipy_message": str(result.message),
              "iterations": int(result.nit),
              "cost": [{"metric": t.metric, "weight": t.weight, "target": t.target,
                        "power": t.power} for t in opt.cost]}
    (output / "optimum.json").write_text(json.dumps(report, indent=2) + "\n")
    outcome = CampaignOutcome(output, state["n"], state["run"], state["n"] - state["run"],
                              state["failed"], time.monotonic() - started, "in process", 1,
                              table, {"best_values": best_values, "best_cost": best_cost,
                                      "initial_cost": initial_row.get("cost")})
    if analyse:
        from tether_sim.campaign.figures import optimize_figure

        outcome.analysis["figure"] = str(optimize_figure(spec, table, output))
    return outcome
