"""Figures of an elevator run, laid out like Modi, Bachmann & Misra 1993.

attitude figure   Figs. 4-8, 12 and 13: psi, alpha, gamma (one panel each), then the
                  commanded inputs that are nonzero in the run (M_psi, T_alpha, T_gamma,
                  F_x) and the offset x, stacked on one time axis.
retrieval figure  Figs. 10-13: l1, l1_dot and the segment tensions T1, T2, written only
                  when l1 changes during the run; intervals of negative tension are shaded.

Time is in orbits throughout (t / orbit period); a "switch" event (hybrid control) is drawn
as a dashed vertical line on every panel.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from tether_sim.analysis.run_data import RunData

__all__ = ["RETRIEVAL_MIN_CHANGE_M", "attitude_figure", "retrieval_figure",
           "write_elevator_figures"]

RETRIEVAL_MIN_CHANGE_M = 1.0  # l1 max - min above which the retrieval figure is written
DPI = 110  # as tether_sim.analysis.plots
FIGSIZE = (7, 9)

# command channel -> axis label, in the paper's panel order
INPUT_LABELS = {
    "M_psi_Nm": r"M$_\psi$ (N m)",
    "T_alpha_N": r"T$_\alpha$ (N)",
    "T_gamma_N": r"T$_\gamma$ (N)",
    "F_x_N": r"F$_x$ (N)",
}
ANGLE_LABELS = {"psi": r"$\psi$ (deg)", "alpha": r"$\alpha$ (deg)", "gamma": r"$\gamma$ (deg)"}


def _time(data: RunData, t_s: np.ndarray, period_s: float | None):
    return (t_s / period_s, "time (orbits)") if period_s else (t_s, "time (s)")


def _nonzero_inputs(data: RunData) -> list[str]:
    if not data.command_values.size:
        return []
    return [name for name in INPUT_LABELS
            if name in data.command_channels and np.any(data.channel(name) != 0.0)]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, one past last) sample index of each run of True, so one sample still has width."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    return [(int(a), int(min(b, mask.size - 1))) for a, b in zip(starts, ends)]


def _stack(n_panels: int) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=FIGSIZE)  # not pyplot: no global state, nothing to close
    FigureCanvasAgg(fig)  # files only (Agg), as plots.py
    axes = fig.subplots(n_panels, 1, sharex=True, squeeze=False)[:, 0]
    return fig, axes


def _finish(fig: Figure, axes, data: RunData, period_s, xlabel: str, title: str) -> None:
    switches = [e["time_s"] for e in data.events if e["kind"] == "switch"]
    for i, ax in enumerate(axes):
        for j, t in enumerate(switches):
            ax.axvline(_time(data, np.asarray(t), period_s)[0], color="k", ls="--", lw=0.8,
                       label="switch-over" if i == 0 and j == 0 else None)
        ax.grid(True, alpha=0.3)
    if switches:
        axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(title)
    fig.align_ylabels(axes)
    fig.tight_layout()


def attitude_figure(data: RunData, period_s: float | None, title: str = "") -> Figure:
    """Angles, nonzero inputs and offset vs time (Modi et al. 1993, Figs. 4-8, 12, 13)."""
    inputs = _nonzero_inputs(data)
    has_x = "x" in data.coordinate_names
    fig, axes = _stack(3 + len(inputs) + has_x)
    x, xlabel = _time(data, data.time_s, period_s)
    for ax, name in zip(axes, ANGLE_LABELS):
        ax.plot(x, np.degrees(data.coordinate(name)))
        ax.set_ylabel(ANGLE_LABELS[name])
    if inputs:
        # command k was computed from state k: place it at that state's time
        cx, _ = _time(data, np.interp(data.command_step, data.step, data.time_s), period_s)
        for ax, name in zip(axes[3:], inputs):
            ax.plot(cx, data.channel(name), color="tab:red")
            ax.set_ylabel(INPUT_LABELS[name])
    if has_x:
        axes[-1].plot(x, data.coordinate("x"), color="tab:green")
        axes[-1].set_ylabel("offset x (m)")
    _finish(fig, axes, data, period_s, xlabel, f"{title} attitude and inputs".strip())
    return fig


def retrieval_figure(data: RunData, period_s: float | None, title: str = "") -> Figure:
    """l1, l1_dot and tensions T1, T2 vs time (Modi et al. 1993, Figs. 10-13)."""
    fig, axes = _stack(2 + data.tension_N.shape[1])
    x, xlabel = _time(data, data.time_s, period_s)
    axes[0].plot(x, data.coordinate("l1") / 1e3)
    axes[0].set_ylabel(r"l$_1$ (km)")
    axes[1].plot(x, data.rate("l1"))
    axes[1].set_ylabel(r"$\dot{l}_1$ (m/s)")
    for i, ax in enumerate(axes[2:]):
        tension = data.tension_N[:, i]
        ax.plot(x, tension / 1e3)
        ax.axhline(0.0, color="k", lw=0.6)
        for j, (i0, i1) in enumerate(_runs(tension < 0.0)):
            ax.axvspan(x[i0], x[i1], color="tab:orange", alpha=0.4, lw=0,
                       label="slack (T < 0)" if j == 0 else None)
        if ax.patches:
            ax.legend(loc="best", fontsize="small")
        ax.set_ylabel(f"T$_{i + 1}$ (kN)")  # segment i + 1 (tether_names l1, l2)
    _finish(fig, axes, data, period_s, xlabel, f"{title} retrieval and tensions".strip())
    return fig


def write_elevator_figures(data: RunData, out: Path, scenario, period_s: float | None,
                           title: str) -> list[Path]:
    """The generic time histories, <title>_attitude.png and, if l1 changes by > 1 m,
    <title>_retrieval.png (Modi et al. 1993 layouts)."""
    from tether_sim.analysis.plots import write_generic_figures

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    generic = write_generic_figures(data, out, scenario, period_s, title)
    stem = re.sub(r"[^\w.-]+", "_", title).strip("_") or "elevator"
    figures = {"attitude": attitude_figure(data, period_s, title)}
    l1 = data.coordinate("l1")
    if l1.max() - l1.min() > RETRIEVAL_MIN_CHANGE_M:
        figures["retrieval"] = retrieval_figure(data, period_s, title)
    paths = []
    for kind, fig in figures.items():
        paths.append(out / f"{stem}_{kind}.png")
        fig.savefig(paths[-1], dpi=DPI)
    return generic + paths
