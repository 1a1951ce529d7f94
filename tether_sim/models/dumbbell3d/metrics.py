"""Metrics of a dumbbell3d run (added to the generic ones of tether_sim.analysis.metrics).

  time_to_target_orbits   first time after which the separation stays within TARGET_BAND of
                          the commanded length change |r0 - r_f| of the target r_f.
  *_nondim                tension scaled by m n^2 L (Abel 2006, eq. 4.1), L the controller's
                          reference length, n the mean motion.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tether_sim.analysis.metrics import time_inside_band_from
from tether_sim.analysis.run_data import RunData

__all__ = ["dumbbell3d_metrics", "TARGET_BAND"]

TARGET_BAND = 0.01  # fraction of the length change


def dumbbell3d_metrics(data: RunData, scenario, model) -> dict[str, Any]:
    """Abel 2006's measures: time to the target length (band TARGET_BAND of the change) and
    tensions in units of m n^2 L (L = the controller's reference length)."""
    t, tension = data.time_s, data.tension_N[:, 0]
    th, ph, r = data.coordinate("theta"), data.coordinate("phi"), data.coordinate("r")
    out: dict[str, Any] = dict(final_theta_deg=float(np.degrees(th[-1])),
                               final_phi_deg=float(np.degrees(ph[-1])),
                               initial_length_m=float(r[0]), final_length_m=float(r[-1]))
    cp = scenario.controller_params
    target = cp.get("target_length_m")
    if target is not None:
        change = abs(r[0] - target)
        if change > 0:
            inside = np.abs(r - target) <= TARGET_BAND * change
            out["time_to_target_s"] = time_inside_band_from(t, inside)
    ref = cp.get("reference_length_m")
    if ref is not None:
        n = 2 * math.pi / model.orbit_period_s
        scale = model.params.subsatellite_mass_kg * n * n * ref
        out.update(initial_tension_nondim=float(tension[0] if data.command_values.size == 0
                                                else data.command_values[0, 0]) / scale,
                   final_tension_nondim=float(tension[-1]) / scale,
                   max_tension_nondim=float(tension.max()) / scale)
    return out
