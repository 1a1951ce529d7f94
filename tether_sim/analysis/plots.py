"""Figures of a run: the generic time histories and energy plot every model gets, and the
dispatch to a model's own layouts through its plug (`ModelPlug.figures`, by TetherState.model).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt
import numpy as np

from tether_base.registry import find_model_plug, load_path
from tether_sim.analysis.run_data import RunData

DPI = 110  # every figure of a run folder

__all__ = ["write_figures", "write_generic_figures", "write_model_figures", "command_points", "DPI"]


def command_points(data: RunData, x: np.ndarray):
    """(x of the state each command answers, the mask of the commands that have one): commands
    are plotted at their state's time, matched by step, never by position."""
    k = data.command_state_index()
    matched = k >= 0
    return x[k[matched]], matched


def write_model_figures(data: RunData, out: Path, scenario, period, title: str, default_stem: str,
                        make) -> list[Path]:
    """The generic time histories, then a model's own figures: make(model) -> {kind: Figure},
    each saved as <title>_<kind>.png. Without a scenario only the generic ones (a model's
    figures need its parameters)."""
    import re

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = write_generic_figures(data, out, scenario, period, title)
    if scenario is None:
        return paths
    stem = re.sub(r"[^\w.-]+", "_", title).strip("_") or default_stem
    for kind, fig in make(scenario.build_model()).items():
        paths.append(out / f"{stem}_{kind}.png")
        fig.savefig(paths[-1], dpi=DPI)
    return paths


def write_generic_figures(data: RunData, out: Path, scenario, period, title: str) -> list[Path]:
    """Any model: angles, tensions, lengths and commands vs orbits
    (Modi et al. 1993 figs. layout)."""
    from tether_sim.analysis.metrics import ANGLE_COORDINATES

    x = data.time_s / period if period else data.time_s
    xlabel = "orbits" if period else "time (s)"
    fig, axes = plt.subplots(4, 1, figsize=(10, 12), sharex=True)
    for name in data.coordinate_names:
        if name in ANGLE_COORDINATES:
            axes[0].plot(x, np.degrees(data.coordinate(name)), label=name)
        else:
            axes[2].plot(x, data.coordinate(name), label=f"{name} (m)")
    axes[0].set_ylabel("angle (deg)")
    for i, name in enumerate(data.tether_names):
        axes[1].plot(x, data.tension_N[:, i], label=f"tension {name}")
    axes[1].set_ylabel("tension (N)")
    axes[2].set_ylabel("length / offset (m)")
    if data.command_values.size:
        cx, matched = command_points(data, x)
        for i, name in enumerate(data.command_channels):
            axes[3].plot(cx, data.command_values[matched, i], label=name)
    else:
        axes[3].text(0.5, 0.5, "uncontrolled: no commands", ha="center", va="center",
                     transform=axes[3].transAxes)
    axes[3].set_ylabel("command (SI)")
    axes[3].set_xlabel(xlabel)
    for a in axes:
        a.grid(True, alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="best")
    fig.suptitle(title or "time histories")
    fig.tight_layout()
    path = out / "time_histories.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def _scenario_period(data: RunData, scenario):
    """Orbit period (s) of the run's model: from the scenario, else the log's embedded one."""
    if scenario is None and data.scenario_yaml:  # e.g. a log analysed without its scenario
        from tether_base.scenario import parse_scenario

        scenario = parse_scenario(data.scenario_yaml)
    return (scenario.build_model().orbit_period_s if scenario is not None else None), scenario


def write_figures(data: RunData, out_dir: str | Path, scenario=None, title: str = "") -> list[Path]:
    """Write the run's PNG figures into out_dir; returns their paths.

    The model's own layouts come from its plug (found by TetherState.model, else by the
    scenario's model.name); a model without them gets the generic time histories. Every run
    gets the energy plot.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    period, scenario = _scenario_period(data, scenario)
    plug = find_model_plug(data.model, scenario.model_name if scenario is not None else None)
    writer = (load_path(plug.figures, f"figures of model {plug.name}")
              if plug is not None and plug.figures else write_generic_figures)
    paths = writer(data, out, scenario, period, title)
    paths.append(_write_energy(data, out, period))
    return paths


def _write_energy(data: RunData, out: Path, period) -> Path:
    """The energy integral: flat for conservative settings, a check anybody can look at."""
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(data.time_s / period if period else data.time_s, data.energy_J)
    ax.set_xlabel("orbits" if period else "time (s)")
    ax.set_ylabel("energy integral (J)")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = out / "energy.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
