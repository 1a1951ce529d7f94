"""Metrics of a platform3d run (added to the generic ones of tether_sim.analysis.metrics).

  theta_eq_rad, alpha_eq_rad, stationkeeping_tension_N   the model's nonlinear equilibrium
  max_abs_delta_<angle>_deg   largest |angle - angle_eq| over the run (theta, alpha, phi, psi,
                              gamma): the note's variational angles
  max_abs_delta_length_m, final_delta_length_m   |l - l_c|, and l - l_c at the end
  min_attitude_margin         smallest state_event_margin (> 0: inside the range the Euler and
                              tether angles are used in; the run ends where it reaches 0)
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
    return out
