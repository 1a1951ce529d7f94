"""Metrics of a platform3d run (added to the generic ones of tether_sim.analysis.metrics).

  theta_eq_rad, alpha_eq_rad, stationkeeping_tension_N   the model's nonlinear equilibrium
  max_abs_delta_<angle>_deg   largest |angle - angle_eq| over the run (theta, alpha, phi, psi,
                              gamma): the note's variational angles
  max_abs_delta_length_m, final_delta_length_m   |l - l_c|, and l - l_c at the end
  min_attitude_margin         smallest state_event_margin (> 0: inside the range the Euler and
                              tether angles are used in; the run ends where it reaches 0)
  in_plane_settling_time_s, out_of_plane_settling_time_s
                              the time after which the subsystem's largest variation in the
                              note's units (in-plane |eps|, |theta_v|, |alpha_v|; out-of-plane
                              |phi|, |psi|, |gamma| from their equilibrium values) stays below
                              SETTLED_FRACTION (2 %, the usual settling band) of its initial
                              value; nan when it has not by the end of the run
  settling_time_ratio         out-of-plane over in-plane settling time (the note: "it takes much
                              more time for the out-of-plane subsystem to reach equilibrium")
  estimate_error_initial, estimate_error_final, estimate_error_max
                              with /tether/estimate in the log: the largest |x_hat - x| over the
                              12 states in the note's units (eps, angles; rates per omega), at the
                              first and last estimate and over the run
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tether_sim.analysis.run_data import RunData

__all__ = ["platform3d_metrics"]

ANGLES = ("theta", "alpha", "phi", "psi", "gamma")


def platform3d_metrics(data: RunData, scenario, model) -> dict[str, Any]:
    eq = model.equilibrium
    length_error = data.coordinate("l") - model.params.reference_length_m
    out: dict[str, Any] = {"theta_eq_rad": eq.theta_rad, "alpha_eq_rad": eq.alpha_rad,
                           "stationkeeping_tension_N": eq.tension_N,
                           "max_abs_delta_length_m": float(np.abs(length_error).max()),
                           "final_delta_length_m": float(length_error[-1])}
    for name in ANGLES:
        delta = data.coordinate(name) - getattr(eq, f"{name}_rad")
        out[f"max_abs_delta_{name}_deg"] = float(np.degrees(np.abs(delta)).max())
    states = np.hstack((data.q, data.q_dot))
    out["min_attitude_margin"] = float(min(model.state_event_margin(x, None) for x in states))
    variation = (data.q - eq.q) / np.array([model.params.reference_length_m] + [1.0] * 5)
    settled = {}
    for name, cols in (("in_plane", [0, 1, 2]), ("out_of_plane", [3, 4, 5])):
        settled[name] = out[f"{name}_settling_time_s"] = settling_time(
            data.time_s, np.abs(variation[:, cols]).max(axis=1))
    out["settling_time_ratio"] = (settled["out_of_plane"] / settled["in_plane"]
                                  if settled["in_plane"] > 0 else float("nan"))
    rows, dq, dq_dot = data.estimate_error()
    if rows.size:
        scale = np.array([1.0 / model.params.reference_length_m] + [1.0] * 5)
        err = np.hstack((dq * scale, dq_dot * scale / model.params.orbit_rate_rad_s))
        norm = np.abs(err).max(axis=1)
        out.update(estimate_error_initial=float(norm[0]), estimate_error_final=float(norm[-1]),
                   estimate_error_max=float(norm.max()))
    return out


SETTLED_FRACTION = 0.02


def settling_time(time_s: np.ndarray, envelope: np.ndarray) -> float:
    """Time (s from the start) after which `envelope` stays below SETTLED_FRACTION of its first
    value; nan if it is above at the end (not settled in the run)."""
    limit = SETTLED_FRACTION * envelope[0]
    above = np.nonzero(envelope > limit)[0]
    if not above.size:
        return 0.0
    if above[-1] == envelope.size - 1:
        return float("nan")
    return float(time_s[above[-1] + 1] - time_s[0])
