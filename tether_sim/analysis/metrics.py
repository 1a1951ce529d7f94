"""Metrics of a run, named with units, and the check of a scenario's `expect:` block.

The generic metrics every run gets are defined here; a model's own come from its plug
(`ModelPlug.metrics`, found by TetherState.model) and are defined in its package.

Definitions (so a number in a report means one thing):
  settling_time_orbits    first time after which every angle coordinate (theta, phi; psi,
                          alpha, gamma) stays below 10 % of the largest initial angle.
  energy_relative_drift   max |H - H0| / |H0| of the model's energy integral over the run.
  impulse_<channel>s      integral |u| dt of a command channel (T_alpha_N -> impulse_T_alpha_Ns
                          in N s, M_psi_Nm -> impulse_M_psi_Nms in N m s), exact for held commands.
  max_abs_x_m             largest |x| of a coordinate named x (an offset, in m).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tether_base.registry import find_model_plug, load_path
from tether_sim.analysis.run_data import RunData

__all__ = ["compute_metrics", "check_expectations", "time_inside_band_from"]

ANGLE_COORDINATES = ("theta", "phi", "psi", "alpha", "gamma")  # rad in the state, deg in metrics
SETTLE_FRACTION = 0.10
RATE_UNITS = ("_m_s", "_rad_s", "_m2_s", "_N_m_s", "_kg_m2_s")  # "..._s" names that are not times


def time_inside_band_from(time_s: np.ndarray, inside: np.ndarray) -> float:
    """First time after which `inside` holds to the end (nan if it never settles)."""
    if inside.size == 0 or not inside[-1]:
        return math.nan
    outside = np.nonzero(~inside)[0]
    return float(time_s[0] if outside.size == 0 else time_s[outside[-1] + 1])


def _hold_durations_s(data: RunData) -> np.ndarray:
    """How long each command acted: from its state's time to the next state's (the command
    answering the final state is recorded but never integrated)."""
    t = data.time_s
    k = np.searchsorted(data.step, data.command_step)  # index of the state each command answers
    held = np.zeros(k.size)
    inside = k + 1 < t.size
    held[inside] = t[k[inside] + 1] - t[k[inside]]
    return held


def compute_metrics(data: RunData, scenario=None) -> dict[str, Any]:
    t = data.time_s
    period = None
    metrics: dict[str, Any] = {
        "n_states": int(data.step.size),
        "n_commands": int(data.command_step.size),
        "controllers": list(data.controllers),  # who answered (ActuatorCommand.controller)
        "unmatched_commands": int(data.unmatched_commands),  # for no state of the log: dropped
        "malformed_commands": int(data.malformed_commands),  # not the run's channels: dropped
        "run_id": data.run_id,  # TetherState.run_id of every state analysed
        "foreign_messages": int(data.foreign_messages),  # of another run: left out
        "duration_s": float(t[-1] - t[0]),
        "events": {},
    }
    for ev in data.events:
        metrics["events"][ev["kind"]] = metrics["events"].get(ev["kind"], 0) + 1
    for kind, count in metrics["events"].items():
        metrics[f"events_{kind}"] = count  # flat, so an expect block can name it
    tension = data.tension_N[:, 0]
    # over every tether segment: "tension never negative" must hold for all of them
    metrics.update(min_tension_N=float(data.tension_N.min()),
                   max_tension_N=float(data.tension_N.max()),
                   final_tension_N=float(tension[-1]))  # of the first segment
    for name in data.coordinate_names:
        if name in ANGLE_COORDINATES:
            metrics[f"max_abs_{name}_deg"] = float(np.degrees(np.abs(data.coordinate(name))).max())
    angles = [data.coordinate(n) for n in data.coordinate_names if n in ANGLE_COORDINATES]
    if angles:
        angles = np.abs(np.array(angles))
        metrics["final_max_abs_angle_deg"] = float(np.degrees(angles[:, -1].max()))
        initial = angles[:, 0].max()
        if initial > 0:
            settled = np.all(angles < SETTLE_FRACTION * initial, axis=0)
            metrics["settling_time_s"] = time_inside_band_from(t, settled)
    if data.tension_N.shape[1] > 1:
        for i, name in enumerate(data.tether_names):
            metrics[f"max_tension_{name}_N"] = float(data.tension_N[:, i].max())
            metrics[f"min_tension_{name}_N"] = float(data.tension_N[:, i].min())
    h0 = data.energy_J[0]
    if h0 != 0:
        metrics["energy_relative_drift"] = float(np.max(np.abs(data.energy_J - h0)) / abs(h0))
    if "x" in data.coordinate_names:  # by convention an offset along the body axis, in m
        metrics["max_abs_x_m"] = float(np.abs(data.coordinate("x")).max())
    if data.command_values.size:
        held_s = _hold_durations_s(data)
        for i, name in enumerate(data.command_channels):
            metrics[f"max_abs_{name}"] = float(np.abs(data.command_values[:, i]).max())
            metrics[f"saturated_fraction_{name}"] = float(data.command_saturated[:, i].mean())
            # integral |u| dt (N s, or N m s for a torque): the paper's control effort measure
            # (Modi et al. 1993 sec. 5.1); exact for zero-order-held commands
            metrics[f"impulse_{name}s"] = float(np.abs(data.command_values[:, i]) @ held_s)
    if scenario is not None:
        model = scenario.build_model()
        period = model.orbit_period_s
        plug = find_model_plug(data.model, scenario.model_name)
        if plug is not None and plug.metrics:
            metrics.update(load_path(plug.metrics,
                                     f"metrics of model {plug.name}")(data, scenario, model))
    if period is not None:
        # times in seconds also in orbits; not rates and momenta whose unit ends in "per s"
        for key in [k for k in metrics if k.endswith("_s") and k != "duration_s"
                    and not k.endswith(RATE_UNITS)]:
            metrics[key[:-2] + "_orbits"] = metrics[key] / period
        metrics["duration_orbits"] = metrics["duration_s"] / period
        metrics["orbit_period_s"] = period
    return metrics


ANY_CONTROLLER = "any"  # an expectation's `controller: any`


def check_expectations(metrics: dict[str, Any], expectations,
                       controller: str | None = None) -> list[dict[str, Any]]:
    """One row per expectation: metric, measured, expected, tolerance, ok, source.

    An expectation that names another controller than the run's (`controller`, the scenario's
    controller.name) is not graded: ok is None and `not_applicable` says why. `controller:
    any` marks a requirement on whatever controls the run (a tether cannot push; the attitude
    stays inside its limits): graded for every controller, an external node's too.
    """
    rows = []
    for e in expectations:
        measured = metrics.get(e.metric)
        if e.controller not in (None, ANY_CONTROLLER) and e.controller != controller:
            rows.append({"metric": e.metric, "measured": measured, "expected": e.value,
                         "tolerance": e.tolerance, "comparison": e.comparison, "ok": None,
                         "source": e.source, "not_applicable":
                         f"the number belongs to controller {e.controller!r}; this run's is "
                         f"{controller!r}"})
            continue
        if measured is None or (isinstance(measured, float) and math.isnan(measured)):
            ok = False
        elif e.comparison == "max":
            ok = measured <= e.value + e.tolerance
        elif e.comparison == "min":
            ok = measured >= e.value - e.tolerance
        else:
            ok = abs(measured - e.value) <= e.tolerance
        rows.append({"metric": e.metric, "measured": measured, "expected": e.value,
                     "tolerance": e.tolerance, "comparison": e.comparison, "ok": bool(ok),
                     "source": e.source})
    return rows
