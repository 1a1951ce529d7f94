"""The plant: a model's state advanced one control period at a time with the input held.

The ROS sim node and the in-process runner both drive a Plant, so the state history of a
lock-step run over ROS 2 equals the in-process one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tether_sim.core.integrator import IntegratorSettings, integrate_interval
from tether_base.errors import ParameterError, SimulationError
from tether_base.validation import number

__all__ = ["Plant", "Impulse", "PlantEvent"]

_STATUS = {1: "too many steps in one control period", 2: "step size underflow",
           3: "non-finite state"}


@dataclass(frozen=True)
class Impulse:
    """A velocity jump applied at the first control-step boundary at or after `time_s`."""

    time_s: float
    deltas: dict[str, float]  # state name -> increment (SI), e.g. {"theta_dot": 1e-4}


@dataclass(frozen=True)
class PlantEvent:
    kind: str
    time_s: float
    detail: str
    value_names: tuple[str, ...] = ()
    values: tuple[float, ...] = ()


class Plant:
    def __init__(self, model, x0: np.ndarray, control_period_s: float,
                 settings: IntegratorSettings | None = None, t0: float = 0.0,
                 impulses: Sequence[Impulse] = ()):
        control_period_s = number("run.control_period_s", control_period_s, gt=0, unit="s")
        self.model = model
        self.x = np.asarray(x0, float).copy()
        if self.x.size != len(model.state_names):
            raise ParameterError("initial_state", self.x.size,
                                 f"{len(model.state_names)} values {list(model.state_names)}")
        self.dt = float(control_period_s)
        self.settings = settings or IntegratorSettings()
        self.t0 = float(t0)
        self.step = 0
        self.u = np.zeros(len(model.input_names))
        self._h = min(self.dt, self.settings.max_step_s)
        for imp in impulses:
            unknown = set(imp.deltas) - set(model.state_names)
            if unknown:
                raise ParameterError("impulses.deltas", sorted(unknown),
                                     f"names of states {list(model.state_names)}")
        self._impulses = sorted(impulses, key=lambda i: i.time_s)
        self.total_steps = 0  # accepted integrator steps, for diagnostics
        self.initial_events = self.apply_due_impulses()

    @property
    def t(self) -> float:
        # time from the step counter, not accumulated, so it is exact for any number of steps
        return self.t0 + self.step * self.dt

    def snapshot(self):
        """State message content for the current step (tension uses the input now held)."""
        return self.model.snapshot(self.step, self.t, self.x, self.u)

    def apply_due_impulses(self) -> list[PlantEvent]:
        events = []
        while self._impulses and self._impulses[0].time_s <= self.t + 1e-9 * self.dt:
            imp = self._impulses.pop(0)
            names = tuple(imp.deltas)
            for name, delta in imp.deltas.items():
                self.x[self.model.state_names.index(name)] += delta
            events.append(PlantEvent("impulse", self.t, f"impulse scheduled at {imp.time_s} s",
                                     names, tuple(float(imp.deltas[n]) for n in names)))
        return events

    def advance(self, u: np.ndarray) -> list[PlantEvent]:
        """Integrate one control period holding u; returns slack/taut events crossed on the way."""
        u = np.asarray(u, float)
        if u.shape != self.u.shape or not np.all(np.isfinite(u)):
            raise SimulationError(f"input {u} is not {self.u.size} finite values "
                                  f"{list(self.model.input_names)}: never integrated")
        # the event function may depend on the input (tension mode), so compare the state and
        # input held before this period with those at its end
        u_before = self.u if self.step > 0 else u  # no input was held before step 0
        g_before = self.model.slack_margin(self.x, u_before)
        t0 = self.t
        x1, h_next, n_steps, status = integrate_interval(
            self.model.rhs_kernel, t0, t0 + self.dt, self.x, u, self.model.packed,
            self.settings, self._h)
        if status != 0:
            raise SimulationError(f"integration failed at t = {t0:.6g} s (step {self.step}): "
                                  f"{_STATUS.get(status, status)}")
        self.total_steps += n_steps
        self._h = h_next
        self.x = x1
        self.u = u
        self.step += 1
        g_after = self.model.slack_margin(self.x, u)
        events = []
        if (g_before > 0) != (g_after > 0):
            # located by linear interpolation of the event function within the period
            frac = g_before / (g_before - g_after) if g_before != g_after else 1.0
            kind = "slack" if g_before > 0 else "taut"
            events.append(PlantEvent(kind, t0 + frac * self.dt,
                                     f"tether {kind} (event function {g_before:.4g} -> {g_after:.4g})",
                                     ("event_function_before", "event_function_after"),
                                     (float(g_before), float(g_after))))
        events.extend(self.apply_due_impulses())
        return events
