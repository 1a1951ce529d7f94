"""Figures of a multitether run.

configuration figure  3D view of the hub and collectors at a few instants (snapshots along the
                      run, inertial frame): the tethers as lines from the attachment points,
                      the collectors' paths faint behind them;
histories figure      hub spin rate, tensions, tether lengths, and, when the run has
                      prescriptions (the model's), the constraint forces and torques (eq. 31).
Time in spin periods (the model's orbit_period_s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from tether_sim.analysis.run_data import RunData

__all__ = ["configuration_figure", "histories_figure", "write_multitether_figures"]

SNAPSHOTS = 4


def _quaternion_from_rotation_vector(rv: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(rv))
    if angle == 0.0:
        return np.eye(3)
    k = rv / angle
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew  # Rodrigues


def configuration_figure(data: RunData, model, title: str = "") -> Figure:
    fig = Figure(figsize=(7, 6))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    n = model.n
    collectors = data.q[:, 6:].reshape(len(data.time_s), n, 3)
    for i in range(n):
        ax.plot(*collectors[:, i, :].T, color="0.8", lw=0.6)
    picks = np.unique(np.linspace(0, len(data.time_s) - 1, SNAPSHOTS).astype(int))
    attach = np.array([t.attachment_m for t in model.tethers])
    for j, k in enumerate(picks):
        colour = f"C{j}"
        rot = _quaternion_from_rotation_vector(data.q[k, 3:6])
        hub = data.q[k, 0:3]
        points = hub + attach @ rot.T
        for i in range(n):
            ax.plot(*np.vstack((points[i], collectors[k, i])).T, color=colour, lw=1.0)
        ax.scatter(*collectors[k].T, color=colour, s=14,
                   label=f"t = {data.time_s[k]:.4g} s")
        ax.scatter(*hub, color=colour, marker="s", s=20)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title)
    return fig


def histories_figure(data: RunData, period_s: float, title: str = "") -> Figure:
    constraint = [k for k, name in enumerate(data.output_names) if name.startswith("constraint_")]
    panels = 3 + (1 if constraint else 0)
    fig = Figure(figsize=(7, 2.2 * panels))
    FigureCanvasAgg(fig)
    axes = fig.subplots(panels, 1, sharex=True, squeeze=False)[:, 0]
    t = data.time_s / period_s
    axes[0].plot(t, data.output("hub_spin_rate_rad_s"))
    axes[0].set_ylabel("hub spin (rad/s)")
    for i, name in enumerate(data.tether_names):
        axes[1].plot(t, data.tension_N[:, i], label=name)
        axes[2].plot(t, data.length_m[:, i], label=name)
    axes[1].set_ylabel("tension (N)")
    axes[2].set_ylabel("length A-P (m)")
    axes[1].legend(fontsize=7, ncol=4)
    if constraint:
        for k in constraint:
            axes[3].plot(t, data.outputs[:, k], label=data.output_names[k][len("constraint_"):])
        axes[3].set_ylabel("constraint (N, N m)")
        axes[3].legend(fontsize=7, ncol=2)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (spin periods)")
    fig.suptitle(title)
    fig.align_ylabels(axes)
    fig.tight_layout()
    return fig


def write_multitether_figures(data: RunData, out: Path, scenario, period_s,
                              title: str) -> list[Path]:
    """The generic time histories, <title>_configuration.png and <title>_histories.png."""
    from tether_sim.analysis.plots import write_model_figures

    return write_model_figures(data, out, scenario, period_s, title, "multitether", lambda model: {
        "configuration": configuration_figure(data, model, title),
        "histories": histories_figure(data, period_s or model.orbit_period_s, title)})
