"""The `prescribed_motion` controller for `multitether`: the actuator commands that make the
simulated system follow a prescription (hub spin, tether lengths, collector radii as functions
of time), in the spirit of the report's "Prescribed Motion" (seed 004, eqs. 27-31).

The constraint forces of the model's own solver as feedforward, plus a PD term on the residual
(the command is held over the control period). Which force answers which prescription, and the
PD terms: docs/multitether.md ("The `prescribed_motion` controller in detail"). This package
does not import the simulator: the model comes through the plug.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tether_base.controller import Command, ControllerBase, Observation
from tether_base.errors import ParameterError
from tether_base.validation import check_fields

__all__ = ["PrescribedMotionParams", "PrescribedMotion", "build_prescribed_motion"]

_P = "controller.params."


@dataclass(frozen=True)
class PrescribedMotionParams:
    """prescription: the list of {coordinate, profile} (as the model's own `prescription`);
    the PD correction's natural frequency (rad/s) and damping ratio for lengths and radii,
    and the spin-rate gain (1/s)."""

    prescription: Any = ()
    correction_frequency_rad_s: float = 0.3
    correction_damping_ratio: float = 1.0
    spin_gain_1_s: float = 0.5

    def __post_init__(self):
        c = check_fields(self, _P)
        c.number("correction_frequency_rad_s", ge=0, le=1e4, unit="rad/s")
        c.number("correction_damping_ratio", ge=0, le=100.0)
        c.number("spin_gain_1_s", ge=0, le=1e4, unit="1/s")
        if not isinstance(self.prescription, (list, tuple)) or not self.prescription:
            raise ParameterError(_P + "prescription", self.prescription,
                                 "a non-empty list of {coordinate, profile}")
        object.__setattr__(self, "prescription", tuple(self.prescription))


class PrescribedMotion(ControllerBase):
    """Feedforward from the constraint forces plus a PD correction (module docstring)."""

    name = "prescribed_motion"

    def __init__(self, params: PrescribedMotionParams, model):
        self.params = params
        self.model = model
        self.channel_names = tuple(model.input_names)
        self.prescriptions = model.parse_prescription(list(params.prescription),
                                                      _P + "prescription")
        # no Baumgarte terms in the feedforward: the PD below is the one feedback (the two
        # together at a 1 s hold made the spin loop's gain 2 per step: unstable)
        self.packed = model.compile_prescription(self.prescriptions, stabilisation_rate_1_s=0.0)
        self.low, self.high = model.input_limits()
        axes = "xyz"
        for k, pr in enumerate(self.prescriptions):
            if pr.kind == "length" and model.tether_laws[pr.target] != "known_tension":
                raise ParameterError(f"{_P}prescription", pr.coordinate,
                                     f"a tether of law known_tension (tether {pr.target + 1} is "
                                     f"{model.tether_laws[pr.target]}: "
                                     "its tension is not a command)")
        self._spin = [(k, pr.target, model.channel_index(f"hub_torque_{axes[pr.target]}_N_m"))
                      for k, pr in enumerate(self.prescriptions) if pr.kind == "spin"]
        self._length = [(k, pr.target, model.channel_index(f"tether_{pr.target + 1}_tension_N"))
                        for k, pr in enumerate(self.prescriptions) if pr.kind == "length"]
        self._radius = [(k, pr.target,
                         [model.channel_index(f"collector_{pr.target + 1}_force_{a}_N")
                          for a in axes])
                        for k, pr in enumerate(self.prescriptions) if pr.kind == "radius"]
        self._hub_force = [model.channel_index(f"hub_force_{a}_N") for a in axes]
        self.residual = np.zeros(len(self.prescriptions))  # of the last observation (SI)

    def command(self, observation: Observation) -> Command:
        model, pr = self.model, self.params
        t = float(observation.time_s)
        x = model.state_from(observation.q, observation.q_dot, observation.output_names,
                             observation.outputs)
        u = np.zeros(len(self.channel_names))
        _, lam = model.constraint_solution(t, x, u, self.packed)
        forces = model.constraint_forces(lam, self.prescriptions)
        w_n, zeta = pr.correction_frequency_rad_s, pr.correction_damping_ratio
        q, q_dot = np.asarray(observation.q, float), np.asarray(observation.q_dot, float)
        hub, hub_rate = q[0:3], q_dot[0:3]
        for k, axis, ch in self._spin:
            target, _, _ = self.prescriptions[k].value(t)
            error = q_dot[3 + axis] - target
            self.residual[k] = error
            u[ch] += forces[k] - model.inertia[axis, axis] * pr.spin_gain_1_s * error
        lengths, length_rates = model.tether_lengths(x)
        for k, i, ch in self._length:
            target, rate, _ = self.prescriptions[k].value(t)
            length, length_rate = lengths[i], length_rates[i]
            error, error_rate = length - target, length_rate - rate
            self.residual[k] = error
            mass = model.collector_masses_kg[i]
            u[ch] = forces[k] + mass * (w_n * w_n * error + 2.0 * zeta * w_n * error_rate)
        for k, i, chs in self._radius:
            target, rate, _ = self.prescriptions[k].value(t)
            rel = q[6 + 3 * i:9 + 3 * i] - hub
            rel_rate = q_dot[6 + 3 * i:9 + 3 * i] - hub_rate
            radius = float(np.linalg.norm(rel))
            unit = rel / radius
            error, error_rate = radius - target, float(unit @ rel_rate) - rate
            self.residual[k] = error
            mass = model.collector_masses_kg[i]
            outward = forces[k] - mass * (w_n * w_n * error + 2.0 * zeta * w_n * error_rate)
            for j in range(3):
                u[chs[j]] += outward * unit[j]
                u[self._hub_force[j]] -= outward * unit[j]
        clipped = np.clip(u, self.low, self.high)
        return Command(self.channel_names, clipped, clipped != u, "prescribed")


def build_prescribed_motion(params: dict, model) -> PrescribedMotion:
    """The in-process controller of `controller: {name: prescribed_motion, params: ...}`."""
    from tether_base.registry import construct

    return PrescribedMotion(construct(PrescribedMotionParams, params, "controller.params"), model)
