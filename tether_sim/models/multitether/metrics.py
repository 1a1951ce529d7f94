"""Metrics of a multitether run (added to the generic ones of tether_sim.analysis.metrics).

  initial_spin_rate_rad_s, final_spin_rate_rad_s   the hub's body z rate
  linear_momentum_max_N_s        largest |L| over the run (0 for a free system started with its
                                 mass centre at rest; the model's initial state does that)
  angular_momentum_relative_drift  max | |H_c| - |H_c(0)| | / |H_c(0)|
  energy_balance_relative_error  max |E - E0 - (actuator work - damper work)| / E0: the energy
                                 books close (kinetic + elastic energy against the two work states)
  damper_work_J, actuator_work_J  at the end of the run
  centripetal_balance_error_max  max over states and tethers of |T / (m w_z^2 (|a| + d)) - 1|:
                                 steady spin of a radial layout (0 there, to round-off)
  elastic_balance_error_max      max |m w_z^2 (|a| + d) / (EA (d - l0) / l0) - 1| over the
                                 extensible tethers: the elastic equilibrium's force balance
  slack_tether_time_s, max_slack_tethers   tether-seconds without tension, and the most at once
  prescription_residual_max_m, prescription_residual_max_rad_s
                                 the largest |simulated - prescribed| of the lengths and radii
                                 (m) and of the spin rates (rad/s), for the model's own
                                 prescription or the prescribed_motion controller's
  max_abs_constraint_<coordinate>_<N|N_m>  the largest constraint force or torque (eq. 31)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tether_sim.analysis.run_data import RunData

__all__ = ["multitether_metrics", "prescription_residuals"]


def prescription_residuals(data: RunData, model, prescriptions) -> dict[str, np.ndarray]:
    """Per prescription, simulated - prescribed over the run's states (SI)."""
    out = {}
    for pr in prescriptions:
        target = np.array([pr.value(t)[0] for t in data.time_s])
        if pr.kind == "spin":
            simulated = data.q_dot[:, 3 + pr.target]
        elif pr.kind == "length":
            simulated = data.length_m[:, pr.target]
        else:
            rel = data.q[:, 6 + 3 * pr.target:9 + 3 * pr.target] - data.q[:, 0:3]
            simulated = np.linalg.norm(rel, axis=1)
        out[pr.coordinate] = simulated - target
    return out


def multitether_metrics(data: RunData, scenario, model) -> dict[str, Any]:
    out: dict[str, Any] = {}
    spin = data.output("hub_spin_rate_rad_s")
    out["initial_spin_rate_rad_s"] = float(spin[0])
    out["final_spin_rate_rad_s"] = float(spin[-1])
    out["linear_momentum_max_N_s"] = float(np.max(data.output("linear_momentum_N_s")))
    h0 = data.angular_momentum[0]
    if h0 > 0:
        out["angular_momentum_relative_drift"] = float(
            np.max(np.abs(data.angular_momentum - h0)) / h0)
    damper, actuator = data.output("damper_work_J"), data.output("actuator_work_J")
    e0 = data.energy_J[0]
    books = data.energy_J - e0 - (actuator - actuator[0]) + (damper - damper[0])
    out["energy_balance_relative_error"] = (float(np.max(np.abs(books)) / e0) if e0 > 0
                                            else float("nan"))
    out["damper_work_J"], out["actuator_work_J"] = float(damper[-1]), float(actuator[-1])
    masses = model.collector_masses_kg
    reach = np.array([np.linalg.norm(t.attachment_m) for t in model.tethers])
    centripetal = masses * spin[:, None] ** 2 * (reach + data.length_m)
    taut = data.tension_N > 0
    if np.any(taut):
        out["centripetal_balance_error_max"] = float(np.max(np.abs(
            data.tension_N[taut] / centripetal[taut] - 1.0)))
    extensible = [i for i, law in enumerate(model.tether_laws)
                  if law in ("elastic", "viscoelastic")]
    if extensible:
        ea = np.array([model.tethers[i].axial_stiffness_N for i in extensible])
        l0 = data.unstretched_length_m[:, extensible]
        stretch = data.length_m[:, extensible] - l0
        elastic = ea * stretch / l0
        ok = stretch > 0
        if np.any(ok):
            out["elastic_balance_error_max"] = float(np.max(np.abs(
                centripetal[:, extensible][ok] / elastic[ok] - 1.0)))
    slack = data.output("slack_tethers")
    dt = np.diff(data.time_s)
    out["slack_tether_time_s"] = float(np.sum(slack[:-1] * dt)) if dt.size else 0.0
    out["max_slack_tethers"] = float(np.max(slack))
    prescriptions = list(model.prescriptions)
    if scenario is not None and scenario.controller_name == "prescribed_motion":
        prescriptions += list(model.parse_prescription(
            list(scenario.controller_params.get("prescription", ())),
            "controller.params.prescription"))
    residuals = prescription_residuals(data, model, prescriptions)
    for unit, kinds in (("m", ("length", "radius")), ("rad_s", ("spin",))):
        values = [np.max(np.abs(residuals[pr.coordinate])) for pr in prescriptions
                  if pr.kind in kinds]
        if values:
            out[f"prescription_residual_max_{unit}"] = float(max(values))
    for name in data.output_names:
        if name.startswith("constraint_"):
            out[f"max_abs_{name}"] = float(np.max(np.abs(data.output(name))))
    return out
