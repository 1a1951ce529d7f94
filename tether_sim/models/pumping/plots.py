"""Figures of a pumping run (Ferro Ardanuy 2017, seed 003).

cycle figure        the thesis's Figs. 14-16 in one column: tether length (km), libration
                    angle (deg), semi-major-axis change (m), then what the thesis does not
                    plot and a reader needs to tell orbit raising from eccentricity pumping:
                    the semi-latus rectum's change (m) and the eccentricity; stage switches
                    marked. Time in hours.
bookkeeping figure  the exact invariants: |H - H0 - J|/|H0| and |E - E0 - W|/|E0| (log scale),
                    and the angular momentum the tether's own rotation gives to the mass
                    centre's orbit (the source of every change of a in this model).
libration figure    the thesis's Figs. 4-8 layout: libration angle and length vs time in orbits
                    (the validation cases).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from tether_sim.models.pumping.metrics import stage_table
from tether_sim.analysis.panels import finish_panels, stacked_panels
from tether_sim.analysis.run_data import RunData

__all__ = ["cycle_figure", "bookkeeping_figure", "libration_figure", "write_pumping_figures"]



def cycle_figure(data: RunData, model, title: str = "") -> Figure:
    fig, axes = stacked_panels(5, 11)
    hours = data.time_s / 3600.0
    a = data.output("semi_major_axis_m")
    p = data.output("semi_latus_rectum_m")
    axes[0].plot(hours, data.coordinate("l") / 1e3)
    axes[0].set_ylabel("tether length (km)")
    axes[1].plot(hours, np.degrees(data.coordinate("theta")))
    axes[1].set_ylabel(r"libration $\theta$ (deg)")
    axes[2].plot(hours, a - a[0])
    axes[2].set_ylabel(r"$a - a_0$ (m)")
    axes[3].plot(hours, p - p[0], color="C2")
    axes[3].set_ylabel(r"$p - p_0$ (m)")
    axes[4].plot(hours, data.output("eccentricity"), color="C3")
    axes[4].set_ylabel("eccentricity")
    stages, _ = stage_table(data, model)
    for stage in stages[1:]:
        for ax in axes:
            ax.axvline(stage["start_time_s"] / 3600.0, color="0.5", lw=0.8, ls="--")
    shown = 0.03 * (data.time_s[-1] - data.time_s[0])  # label the stages wide enough to read
    for stage in (s for s in stages if s["duration_s"] > shown):
        axes[0].annotate(stage["stage"], (stage["start_time_s"] / 3600.0, 1.0),
                         xycoords=("data", "axes fraction"), fontsize=7, va="top",
                         xytext=(2, -2), textcoords="offset points")
    finish_panels(fig, axes, title, "time (hr)")
    return fig


def bookkeeping_figure(data: RunData, model, title: str = "") -> Figure:
    fig, axes = stacked_panels(3, 8)
    hours = data.time_s / 3600.0
    h = data.output("total_angular_momentum_kg_m2_s")
    e = data.output("total_energy_J")
    floor = 1e-17  # log axes: below round-off, so that exact zeros (t = 0) stay on the plot
    axes[0].semilogy(hours, np.abs(h - h[0] - data.output("couple_impulse_N_m_s")) / abs(h[0])
                     + floor)
    axes[0].set_ylabel(r"$|H - H_0 - J|/|H_0|$")
    axes[1].semilogy(hours, np.abs(e - e[0] - data.output("actuator_work_J")) / abs(e[0]) + floor)
    axes[1].set_ylabel(r"$|E - E_0 - W|/|E_0|$")
    pr = model.params
    l = data.coordinate("l")
    spin = pr.reduced_mass_kg * l * l * (data.output("orbit_rate_rad_s") + data.rate("theta"))
    h_cm = pr.total_mass_kg * data.output("cm_angular_momentum_m2_s")
    couple = data.output("couple_impulse_N_m_s")
    axes[2].plot(hours, h_cm - h_cm[0], label=r"orbit: $M\,\Delta h_{cm}$")
    axes[2].plot(hours, -(spin - spin[0]) + couple, ls="--",
                 label=r"tether and couple: $-\Delta(m_r l^2 \dot\psi) + J$")
    if np.any(couple != 0.0):
        axes[2].plot(hours, couple, ls=":", label=r"couple's impulse $J$")
    axes[2].set_ylabel(r"kg m$^2$/s")
    axes[2].legend(fontsize=8)
    finish_panels(fig, axes, title, "time (hr)")
    return fig


def libration_figure(data: RunData, model, title: str = "") -> Figure:
    fig, axes = stacked_panels(2, 6)
    orbits = data.time_s / model.orbit_period_s
    axes[0].plot(orbits, np.degrees(data.coordinate("theta")))
    axes[0].set_ylabel(r"libration $\theta$ (deg)")
    axes[1].plot(orbits, data.coordinate("l") / 1e3)
    axes[1].set_ylabel("tether length (km)")
    finish_panels(fig, axes, title, "time (orbits)")
    return fig


def write_pumping_figures(data: RunData, out: Path, scenario, period_s, title: str) -> list[Path]:
    """The generic time histories and <title>_cycle.png, _bookkeeping.png, _libration.png."""
    from tether_sim.analysis.plots import write_model_figures

    return write_model_figures(data, out, scenario, period_s, title, "pumping", lambda model: {
        "cycle": cycle_figure(data, model, title),
        "bookkeeping": bookkeeping_figure(data, model, title),
        "libration": libration_figure(data, model, title)})
