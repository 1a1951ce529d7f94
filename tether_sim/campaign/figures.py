"""Figures of the campaign analyses (matplotlib, Agg: no display needed)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["histograms", "threshold", "curves", "contour", "optimize_figure"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)
    _plt().close(fig)
    return path


def histograms(spec, table, metrics, bins: int, path: Path) -> Path:
    plt = _plt()
    ok = table[table["status"] == "ok"]
    n = len(metrics)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    for ax, m in zip(axes.flat, metrics):
        v = ok[m].to_numpy(float)
        v = v[np.isfinite(v)]
        span, note = None, ""
        if v.size > 20:
            q1, q3 = np.quantile(v, [0.25, 0.75])
            lo, hi = max(v.min(), q1 - 5 * (q3 - q1)), min(v.max(), q3 + 5 * (q3 - q1))
            if hi > lo and (lo > v.min() or hi < v.max()):  # a long tail would squash the bulk
                span = (lo, hi)
                note = f", {int(((v < lo) | (v > hi)).sum())} outside"
        ax.hist(v, bins=bins if v.size else 1, range=span, color="#4472c4", edgecolor="white")
        ax.set_xlabel(m)
        ax.set_ylabel("runs")
        if v.size:
            ax.set_title(f"{v.size} runs: p50 {np.median(v):.4g}, p95 {np.quantile(v, 0.95):.4g}"
                         f"{note}", fontsize=9)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(f"{spec.name}: {len(ok)} of {len(table)} runs ok", fontsize=10)
    return _save(fig, path)


def threshold(spec, table, x, conditions, reg, result, path: Path) -> Path:
    """Each condition's metric against x, the regular runs (`reg`, a mask of the table's rows)
    told apart from the others, and the largest regular x."""
    plt = _plt()
    metrics = [c["metric"] for c in conditions]
    fig, axes = plt.subplots(len(metrics), 1, figsize=(6.5, 2.6 * len(metrics)), sharex=True,
                             squeeze=False)
    xs = table[x].to_numpy(float)
    for ax, c in zip(axes[:, 0], conditions):
        v = table[c["metric"]].to_numpy(float)
        ax.plot(xs[reg], v[reg], "o", ms=4, color="#2e7d32", label="regular")
        ax.plot(xs[~reg], v[~reg], "x", ms=5, color="#c62828", label="not regular")
        for key in ("max", "min"):
            if key in c:
                ax.axhline(float(c[key]), color="0.5", lw=0.8, ls="--")
        ax.set_ylabel(c["metric"], fontsize=8)
        if math.isfinite(result["largest_regular"]):
            ax.axvline(result["largest_regular"], color="#2e7d32", lw=0.8)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel(x)
    fig.suptitle(f"{spec.name}: largest regular {x.split('.')[-1]} = "
                 f"{result['largest_regular']:.4g}", fontsize=10)
    return _save(fig, path)


def contour(spec, grids: dict, x: str, y: str, path: Path) -> Path:
    """One filled contour per metric over the (x, y) grid, the runs marked (blank: no value)."""
    plt = _plt()
    fig, axes = plt.subplots(len(grids), 1, figsize=(6.5, 4.2 * len(grids)), squeeze=False)
    for ax, (name, grid) in zip(axes[:, 0], grids.items()):
        xs, ys = grid.columns.to_numpy(float), grid.index.to_numpy(float)
        z = np.ma.masked_invalid(grid.to_numpy(float))
        filled = ax.contourf(xs, ys, z, levels=12, cmap="viridis")
        fig.colorbar(filled, ax=ax).set_label(name, fontsize=8)
        gx, gy = np.meshgrid(xs, ys)
        ax.plot(gx[~z.mask], gy[~z.mask], "k.", ms=2)
        ax.plot(gx[z.mask], gy[z.mask], "rx", ms=4, label="no value (failed or nan)")
        if np.any(z.mask):
            ax.legend(fontsize=7, loc="upper right")
        ax.set_xlabel(x, fontsize=8)
        ax.set_ylabel(y, fontsize=8)
        ax.set_title(name, fontsize=9)
    fig.suptitle(spec.name, fontsize=10)
    return _save(fig, path)


def curves(spec, table, x, ys, path: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(len(ys), 1, figsize=(6.5, 2.4 * len(ys)), sharex=True, squeeze=False)
    t = table.sort_values(x)
    for ax, y in zip(axes[:, 0], ys):
        ax.plot(t[x].to_numpy(float), t[y].to_numpy(float), "o-", ms=4)
        ax.set_ylabel(y, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(x)
    fig.suptitle(spec.name, fontsize=10)
    return _save(fig, path)


def optimize_figure(spec, table, output: Path) -> Path:
    plt = _plt()
    t = table.sort_values("case_index")
    names = [v.path for v in spec.optimize.variables]
    fig, axes = plt.subplots(1 + len(names), 1, figsize=(6.5, 2.0 * (1 + len(names))),
                             sharex=True, squeeze=False)
    cost = t["cost"].to_numpy(float)
    axes[0, 0].semilogy(t["case_index"], cost, ".", ms=3, color="0.6")
    axes[0, 0].semilogy(t["case_index"], np.minimum.accumulate(cost), "-", color="#c62828")
    axes[0, 0].set_ylabel("cost")
    for ax, n in zip(axes[1:, 0], names):
        ax.plot(t["case_index"], t[n].to_numpy(float), ".-", ms=3)
        ax.set_ylabel(n.split(".")[-1])
    axes[-1, 0].set_xlabel("evaluation")
    fig.suptitle(f"{spec.name}: Nelder-Mead", fontsize=10)
    return _save(fig, Path(output) / "optimize.png")
