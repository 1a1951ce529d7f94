"""Figures of a platform3d run, laid out like the note's Figs. 4 and 5 (seed 002).

transient figure  Fig. 4: differential length l - l_c, then the variations from the
                  stationkeeping equilibrium of pitch, in-plane swing, roll, yaw and out-of-plane
                  swing (deg), one panel each, in the note's order;
control figure    Fig. 5: the commanded tension modulation and the three torques, written only
                  when the run has commands.
estimate figure   with /tether/estimate in the log: the unmeasured tether swing angles and
                  their estimates, and the estimation error in the note's units (log scale).
weight study      the note's Figs. 2-3: the real part of the least-damped oscillatory
                  closed-loop mode vs the Q scale, one curve per R scale, per subsystem
                  (`tethersim lqr-study`).
Time in hours, as the note's figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from tether_sim.analysis.panels import finish_panels, stacked_panels
from tether_sim.analysis.run_data import RunData

__all__ = ["transient_figure", "control_figure", "estimate_figure", "weight_study_figure",
           "write_platform3d_figures"]

DPI = 110  # as tether_sim.analysis.plots
# (coordinate, axis label, what it is): in the note's order
PANELS = (("theta", r"$\theta - \theta_{eq}$ (deg)", "platform pitch"),
          ("alpha", r"$\alpha - \alpha_{eq}$ (deg)", "tether in-plane swing"),
          ("phi", r"$\phi - \phi_{eq}$ (deg)", "platform roll"),
          ("psi", r"$\psi - \psi_{eq}$ (deg)", "platform yaw"),
          ("gamma", r"$\gamma - \gamma_{eq}$ (deg)", "tether out-of-plane swing"))
INPUT_LABELS = {"tension_modulation_N": r"$\Delta T$ (N)", "torque_pitch_Nm": r"$M_\theta$ (N m)",
                "torque_roll_Nm": r"$M_\phi$ (N m)", "torque_yaw_Nm": r"$M_\psi$ (N m)"}


def transient_figure(data: RunData, model, title: str = "") -> Figure:
    """l - l_c and the five angles' variations from the model's equilibrium vs time."""
    eq = model.equilibrium
    fig, axes = stacked_panels(6, 11)
    hours = data.time_s / 3600.0
    axes[0].plot(hours, data.coordinate("l") - model.params.reference_length_m)
    axes[0].set_ylabel(r"$l - l_c$ (m)")
    axes[0].set_title("differential length", fontsize="small", loc="left")
    for ax, (name, label, words) in zip(axes[1:], PANELS):
        ax.plot(hours, np.degrees(data.coordinate(name) - getattr(eq, f"{name}_rad")))
        ax.set_ylabel(label)
        ax.set_title(words, fontsize="small", loc="left")
    finish_panels(fig, axes, f"{title} transient (note Fig. 4 layout)".strip(), "time (hr)")
    return fig


def control_figure(data: RunData, title: str = "") -> Figure:
    """The commanded inputs vs time (the note's Fig. 5), at the time of the state each answers."""
    names = [n for n in INPUT_LABELS if n in data.command_channels]
    fig, axes = stacked_panels(len(names), 8)
    k = data.command_state_index()
    matched = k >= 0
    hours = data.time_s[k[matched]] / 3600.0
    for ax, name in zip(axes, names):
        ax.plot(hours, data.channel(name)[matched], color="tab:red")
        ax.set_ylabel(INPUT_LABELS[name])
    finish_panels(fig, axes, f"{title} control effort (note Fig. 5 layout)".strip(), "time (hr)")
    return fig


def estimate_figure(data: RunData, model, title: str = "") -> Figure:
    """In-plane and out-of-plane swing: state and estimate (deg); the largest estimation
    error over the 12 states in the note's units (eps, angles, rates per omega)."""
    rows, dq, dq_dot = data.estimate_error()
    eq = model.equilibrium
    fig, axes = stacked_panels(3, 8)
    hours = data.time_s[rows] / 3600.0
    for ax, name in zip(axes[:2], ("alpha", "gamma")):
        i = data.coordinate_names.index(name)
        ref = getattr(eq, f"{name}_rad")
        ax.plot(hours, np.degrees(data.q[rows, i] - ref), label="state")
        ax.plot(hours, np.degrees(data.q[rows, i] + dq[:, i] - ref), "--", label="estimate")
        ax.set_ylabel(rf"$\{name} - \{name}_{{eq}}$ (deg)")
        ax.legend(fontsize="small")
    scale = np.array([1.0 / model.params.reference_length_m] + [1.0] * 5)
    err = np.hstack((dq * scale, dq_dot * scale / model.params.orbit_rate_rad_s))
    axes[2].semilogy(hours, np.maximum(np.abs(err).max(axis=1), 1e-16), color="tab:purple")
    axes[2].set_ylabel("max |estimate - state|\n(note's units)")
    finish_panels(fig, axes, f"{title} estimation (measured: l, theta, phi, psi and rates)".strip(),
                  "time (hr)")
    return fig


def weight_study_figure(q_scales, r_scales, real_parts: dict, design: dict | None = None,
                        title: str = "") -> Figure:
    """The note's Figs. 2-3: Re of the least-damped oscillatory mode (units of omega) vs the
    Q scale q (Q = q I), one curve per R scale r (R = r I); real_parts[subsystem] is an array
    (len(r_scales), len(q_scales)); design[subsystem] = (q, Re) marks the design point."""
    fig, axes = stacked_panels(len(real_parts), 3.2 * len(real_parts))
    for ax, (name, values) in zip(axes, real_parts.items()):
        for r, row in zip(r_scales, values):
            ax.semilogx(q_scales, row, label=f"R = {r:g} I")
        if design and name in design:
            ax.plot(*design[name], "kx", markersize=10, label="design")
        ax.set_ylabel("Re of least-damped\nmode (units of $\\omega$)")
        ax.set_title(name.replace("_", "-") + " subsystem", fontsize="small", loc="left")
        ax.legend(fontsize="small")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("Q scale q (Q = q I)")
    fig.suptitle(f"{title} least-damped mode vs Q, R (note Figs. 2-3)".strip())
    fig.tight_layout()
    return fig


def write_platform3d_figures(data: RunData, out: Path, scenario, period_s,
                             title: str) -> list[Path]:
    """The generic time histories, <title>_transient.png and, with commands, <title>_control.png
    (with /tether/estimate in the log also <title>_estimate.png)."""
    from tether_sim.analysis.plots import write_model_figures

    def figures(model):
        out = {"transient": transient_figure(data, model, title)}
        if data.command_values.size:
            out["control"] = control_figure(data, title)
        if data.estimate_step.size:
            out["estimate"] = estimate_figure(data, model, title)
        return out

    return write_model_figures(data, out, scenario, period_s, title, "platform3d", figures)
