"""Metrics of a pumping run (added to the generic ones of tether_sim.analysis.metrics).

Stages come from the commands' modes (the pumping controller names each command after its
stage: retrieval, slew, deployment, hold, stage, constant_rate); a stage starts at the state its
first command answers and ends where the next stage starts (or at the last state).

Per stage (`stages`, a list in metrics.json) and flat for the first of each kind
(`retrieval_*`, `slew_*`, `deployment_*`):
  duration_s, delta_a_m, rate_m_h (delta a per hour), delta_e, delta_p_m (semi-latus rectum),
  delta_h_cm_m2_s (mass centre's angular momentum per unit mass), actuator_work_J (the reel's
  and the couple's), couple_impulse_N_m_s, and
  delta_a_from_momentum_m: the change of a that the angular-momentum bookkeeping predicts:
      M delta(h_cm) = -delta(m_r l^2 psi_dot) + couple impulse   (H is conserved otherwise)
      delta a = 2 a delta(h_cm) / h_cm                            (a = h^2/mu for e -> 0)
  so a measured delta_a that differs from it went into eccentricity or into the osculating
  elements' configuration term, not into the orbit's angular momentum;
  delta_a_from_couple_m: the part of delta_a_from_momentum_m that the couple's external
  angular impulse gave (a slew; 0 when the reel is the only actuator);
  delta_a_from_libration_rate_m: the part the libration rate's angular momentum m_r l^2
  theta_dot gave (it returns when the swing does);
  delta_a_length_exchange_m: the part the length change gives, -delta(m_r l^2 nu_dot);
  delta_a_residual_m: delta_a less those three parts (eccentricity and the osculating
  elements' configuration term);
  delta_a_closed_form_m: 2 (m_r/M)(l_start^2 - l_end^2)/a, the bookkeeping's closed form for
  theta_dot = 0 and nu_dot = n at both ends.
Per cycle (`cycles`; `cycle_*` flat for the first): from a retrieval's start to the next
retrieval's (or hold's) start: the same fields, and rate_m_h = delta_a / duration (thesis
eq. 52).
Over all complete cycles: mean_cycle_rate_m_h (delta a per hour) and mean_reel_rate_m_h (the
same without the couple's part: what the reel alone pumped); retrieval_closed_form_error_m:
the first retrieval's delta a less its closed form.
Invariants: angular_momentum_error_rel = max |H - H0 - J| / |H0| (J: the couple's impulse),
energy_balance_error_rel = max |E - E0 - W| / |E0| (W: the actuators' work).
min_tension_after_start_N: the smallest tension after the first state (the first state is
reported with no reel command applied yet, so its tension says nothing about the run).
Mode "stage": equilibrium_lost_time_s, the first time |theta - stage angle| exceeds
EQUILIBRIUM_BAND_DEG (nan if never). Mode "constant_rate": final_mean_theta_deg (over the last
orbit), max_swing_deg (the largest |theta - final mean|) and libration_settled_time_s, the time
after which |theta - final mean| stays below SETTLED_FRACTION of that largest swing (the swing
decays as 1/l, the adiabatic invariant of a pendulum whose inertia m_r l^2 grows slowly, so a
faster deployment settles first).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tether_sim.analysis.metrics import time_inside_band_from
from tether_sim.analysis.run_data import RunData

__all__ = ["pumping_metrics", "stage_table", "EQUILIBRIUM_BAND_DEG", "SETTLED_FRACTION"]

EQUILIBRIUM_BAND_DEG = 5.0  # ours: the thesis's Fig. 8 says only "loses the equilibrium"
SETTLED_FRACTION = 0.2  # ours: Mantri's "almost stabilized", of the run's largest swing
STAGE_MODES = ("retrieval", "slew", "deployment", "hold", "stage", "constant_rate")
FIELDS = ("semi_major_axis_m", "eccentricity", "semi_latus_rectum_m", "cm_angular_momentum_m2_s",
          "actuator_work_J", "couple_impulse_N_m_s")


def _segments(data: RunData) -> list[tuple[str, int, int]]:
    """(mode, first state index, last state index) of each run of equal command modes."""
    index = {int(s): i for i, s in enumerate(data.step)}
    segments: list[tuple[str, int, int]] = []
    for step, mode in zip(data.command_step, data.command_modes):
        i = index[int(step)]
        if segments and segments[-1][0] == mode:
            continue
        if segments:
            segments[-1] = (segments[-1][0], segments[-1][1], i)
        segments.append((mode, i, len(data.step) - 1))
    return segments


def _change(data: RunData, model, i0: int, i1: int) -> dict[str, float]:
    out = {name: data.output(name) for name in FIELDS}
    duration = float(data.time_s[i1] - data.time_s[i0])
    pr = model.params
    l, theta_dot = data.coordinate("l"), data.rate("theta")
    # the tether's
    spin = pr.reduced_mass_kg * l * l * (data.output("orbit_rate_rad_s") + theta_dot)
    libration = pr.reduced_mass_kg * l * l * theta_dot  # its part from the libration rate
    a0, h0 = out["semi_major_axis_m"][i0], out["cm_angular_momentum_m2_s"][i0]
    couple = out["couple_impulse_N_m_s"]
    dh_predicted = (-(spin[i1] - spin[i0]) + (couple[i1] - couple[i0])) / pr.total_mass_kg
    d_a = float(out["semi_major_axis_m"][i1] - a0)
    row = {
        "start_time_s": float(data.time_s[i0]), "duration_s": duration,
        "start_length_m": float(l[i0]), "end_length_m": float(l[i1]),
        "start_theta_deg": math.degrees(data.coordinate("theta")[i0]),
        "end_theta_deg": math.degrees(data.coordinate("theta")[i1]),
        "delta_a_m": d_a,
        "rate_m_h": d_a / (duration / 3600.0) if duration > 0 else math.nan,
        "delta_e": float(out["eccentricity"][i1] - out["eccentricity"][i0]),
        "delta_p_m": float(out["semi_latus_rectum_m"][i1] - out["semi_latus_rectum_m"][i0]),
        "delta_h_cm_m2_s": float(out["cm_angular_momentum_m2_s"][i1] - h0),
        "delta_a_from_momentum_m": float(2.0 * a0 * dh_predicted / h0),
        # the part of it the couple's external impulse gave (0 without a couple)
        "delta_a_from_couple_m": float(2.0 * a0 * (couple[i1] - couple[i0])
                                       / pr.total_mass_kg / h0),
        # the part the libration rate's angular momentum m_r l^2 theta_dot lends to the orbit
        "delta_a_from_libration_rate_m": float(-2.0 * a0 * (libration[i1] - libration[i0])
                                               / pr.total_mass_kg / h0),
        # the part the length change gives: -delta(m_r l^2 nu_dot), the exchange itself
        "delta_a_length_exchange_m": float(-2.0 * a0 * ((spin[i1] - libration[i1])
                                                       - (spin[i0] - libration[i0]))
                                           / pr.total_mass_kg / h0),
        # the closed form for theta_dot = 0 and nu_dot = n at both ends: 2 (m_r/M)(l0^2 - l1^2)/a
        "delta_a_closed_form_m": float(2.0 * pr.reduced_mass_kg / pr.total_mass_kg
                                       * (l[i0] ** 2 - l[i1] ** 2) / a0),
        "actuator_work_J": float(out["actuator_work_J"][i1] - out["actuator_work_J"][i0]),
        "couple_impulse_N_m_s": float(couple[i1] - couple[i0]),
    }
    # what the three momentum terms leave: eccentricity and the elements' configuration term
    row["delta_a_residual_m"] = d_a - (row["delta_a_length_exchange_m"]
                                       + row["delta_a_from_libration_rate_m"]
                                       + row["delta_a_from_couple_m"])
    return row


def stage_table(data: RunData, model) -> tuple[list[dict], list[dict]]:
    """(stages, cycles): the per-stage and per-cycle changes (module docstring)."""
    segments = [s for s in _segments(data) if s[0] in STAGE_MODES]
    stages = [{"stage": mode, **_change(data, model, i0, i1)} for mode, i0, i1 in segments]
    starts = [i0 for mode, i0, _ in segments if mode == "retrieval"]
    ends = [i0 for mode, i0, _ in segments if mode in ("retrieval", "hold")]
    cycles = []
    for i0 in starts:
        later = [i for i in ends if i > i0]
        if later:  # a complete cycle: back at a retrieval's (or the hold's) start
            cycles.append({"cycle": len(cycles) + 1, **_change(data, model, i0, later[0])})
    return stages, cycles


def pumping_metrics(data: RunData, scenario, model) -> dict[str, Any]:
    out: dict[str, Any] = {}
    h_total = data.output("total_angular_momentum_kg_m2_s")
    couple = data.output("couple_impulse_N_m_s")
    energy = data.output("total_energy_J")
    work = data.output("actuator_work_J")
    out["angular_momentum_error_rel"] = float(np.max(np.abs(h_total - h_total[0] - couple))
                                              / abs(h_total[0]))
    out["energy_balance_error_rel"] = float(np.max(np.abs(energy - energy[0] - work))
                                            / abs(energy[0]))
    tension = data.tension_N[1:, 0] if data.tension_N.shape[0] > 1 else data.tension_N[:, 0]
    out["min_tension_after_start_N"] = float(tension.min())
    out["final_eccentricity"] = float(data.output("eccentricity")[-1])
    out["final_delta_a_m"] = float(data.output("semi_major_axis_m")[-1]
                                   - data.output("semi_major_axis_m")[0])
    stages, cycles = stage_table(data, model)
    out["stages"] = stages
    out["cycles"] = cycles
    # the same columns in every run (nan where a stage or cycle did not happen), so that a
    # campaign's table has one schema
    blank = dict.fromkeys(_change(data, model, 0, 0), math.nan)
    for kind in ("retrieval", "slew", "deployment"):
        first = next((s for s in stages if s["stage"] == kind), blank)
        out.update({f"{kind}_{k}": v for k, v in first.items() if k != "stage"})
    first_cycle = cycles[0] if cycles else blank
    out.update({f"cycle_{k}": v for k, v in first_cycle.items() if k != "cycle"})
    out["complete_cycles"] = len(cycles)
    out["mean_cycle_rate_m_h"] = out["mean_reel_rate_m_h"] = math.nan
    if cycles:  # over every complete cycle: what the reel gained, the couple's impulse left out
        reel = sum(c["delta_a_m"] - c["delta_a_from_couple_m"] for c in cycles)
        hours = sum(c["duration_s"] for c in cycles) / 3600.0
        out["mean_cycle_rate_m_h"] = sum(c["delta_a_m"] for c in cycles) / hours
        out["mean_reel_rate_m_h"] = reel / hours
    out["retrieval_closed_form_error_m"] = (out["retrieval_delta_a_m"]
                                            - out["retrieval_delta_a_closed_form_m"])
    theta_deg = np.degrees(data.coordinate("theta"))
    t = data.time_s
    params = dict(scenario.controller_params or {}) if scenario is not None else {}
    mode = params.get("mode", "cycle")
    if mode == "stage":
        target = float(params.get("stage_angle_deg", 45.0))
        lost = np.flatnonzero(np.abs(theta_deg - target) > EQUILIBRIUM_BAND_DEG)
        out["equilibrium_lost_time_s"] = float(t[lost[0]]) if lost.size else math.nan
    elif mode == "constant_rate":
        last = t >= t[-1] - model.orbit_period_s
        mean = float(theta_deg[last].mean())
        out["final_mean_theta_deg"] = mean
        swing = np.abs(theta_deg - mean)
        out["max_swing_deg"] = float(swing.max())
        out["libration_settled_time_s"] = time_inside_band_from(
            t, swing < SETTLED_FRACTION * swing.max())
    return out
