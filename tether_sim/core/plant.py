"""The plant: a model's state advanced one control period at a time with the input held.

The ROS sim node and the in-process runner both drive a Plant, so the state history of a
lock-step run over ROS 2 equals the in-process one.

Impulsive events (optional model hooks, the `elevator` has them): a model with
`next_discontinuity(x, span_s)` -> None | (dt_s, packed, token) has the period split there and
`cross_discontinuity(x, token)` -> (x, notes) applied (a prescribed rate that jumps at a known
time); a model with `state_event_margin(x, u)` (> 0 while nothing happens) has its zero located
within the period (by re-integration) and `on_state_event(x, u)` -> (x, notes, stop) applied
(an end stop); stop = True ends the run: `stopped` holds the event and the loops end there.
notes are (kind, detail, value_names, values), reported as Events at their time.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from tether_sim.core.integrator import IntegratorSettings, integrate_interval
from tether_base.errors import ParameterError, SimulationError
from tether_base.events import Event
from tether_base.run_spec import Impulse
from tether_base.validation import number

__all__ = ["Plant", "Impulse", "build_plant"]

_STATUS = {1: "too many steps in one control period", 2: "step size underflow",
           3: "non-finite state"}
_LOCATE_TOL_S = 1e-7  # time resolution of a located state event


class Plant:
    def __init__(self, model, x0: np.ndarray, control_period_s: float,
                 settings: IntegratorSettings | None = None, t0: float = 0.0,
                 impulses: Sequence[Impulse] = (), run_id: str = ""):
        control_period_s = number("run.control_period_s", control_period_s, gt=0, unit="s")
        self.model = model
        self.run_id = run_id  # stamped on every snapshot (TetherState.run_id)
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
        # the step whose command the held input came from (-1: none); the loop sets it
        self.applied_command_step = -1
        self.stopped: Event | None = None  # the event that ended the run (model hook)
        self.initial_events = self.apply_due_impulses()

    @property
    def t(self) -> float:
        # time from the step counter, not accumulated, so it is exact for any number of steps
        return self.t0 + self.step * self.dt

    def snapshot(self):
        """State message content for the current step (tension uses the input now held).

        applied_inputs is that held input: the one integrated over the period that ended here
        (zeros at step 0, before any was integrated)."""
        snap = self.model.snapshot(self.step, self.t, self.x, self.u)
        snap.run_id = self.run_id
        snap.applied_inputs = self.u.copy()
        snap.applied_command_step = self.applied_command_step
        return snap

    def apply_due_impulses(self) -> list[Event]:
        events = []
        while self._impulses and self._impulses[0].time_s <= self.t + 1e-9 * self.dt:
            imp = self._impulses.pop(0)
            names = tuple(imp.deltas)
            for name, delta in imp.deltas.items():
                self.x[self.model.state_names.index(name)] += delta
            events.append(Event("impulse", f"impulse scheduled at {imp.time_s} s", names,
                                tuple(float(imp.deltas[n]) for n in names), time_s=self.t))
        return events

    def advance(self, u: np.ndarray) -> list[Event]:
        """Integrate one control period holding u; returns slack/taut events crossed on the way."""
        u = np.asarray(u, float)
        if u.shape != self.u.shape or not np.all(np.isfinite(u)):
            raise SimulationError(f"input {u} is not {self.u.size} finite values "
                                  f"{list(self.model.input_names)}: never integrated")
        # the event function may depend on the input (tension mode), so compare the state and
        # input held before this period with those at its end
        u_before = self.u if self.step > 0 else u  # no input was held before step 0
        g_before = self.model.slack_margin(self.x, u_before)
        if self.stopped is not None:
            raise SimulationError(f"the run was stopped at t = {self.stopped.time_s:.6g} s: "
                                  f"{self.stopped.detail}")
        t0 = self.t
        events = []
        self.x = self._advance_with_events(t0, t0 + self.dt, u, events)
        self.u = u
        self.step += 1
        if self.stopped is not None:
            return events
        g_after = self.model.slack_margin(self.x, u)
        if (g_before > 0) != (g_after > 0):
            # located by linear interpolation of the event function within the period
            frac = g_before / (g_before - g_after) if g_before != g_after else 1.0
            kind = "slack" if g_before > 0 else "taut"
            events.append(Event(kind, f"tether {kind} (event function {g_before:.4g} -> "
                                f"{g_after:.4g})",
                                ("event_function_before", "event_function_after"),
                                (float(g_before), float(g_after)), time_s=t0 + frac * self.dt))
        events.extend(self.apply_due_impulses())
        return events

    def _integrate(self, t0, t1, x, u, p):
        x1, h_next, n_steps, status = integrate_interval(
            self.model.rhs_kernel, t0, t1, x, u, p, self.settings, self._h)
        if status != 0:
            raise SimulationError(f"integration failed at t = {t0:.6g} s (step {self.step}): "
                                  f"{_STATUS.get(status, status)}")
        self.total_steps += n_steps
        self._h = h_next
        return x1

    def _advance_with_events(self, t, t_end, u, events) -> np.ndarray:
        """Integrate [t, t_end] through the model's discontinuities and state events."""
        model, x = self.model, self.x
        while t < t_end - 1e-12 * self.dt:
            jump = model.next_discontinuity(x, t_end - t)
            t_seg, p_seg = (t_end, model.packed) if jump is None else (t + jump[0], jump[1])
            g0 = model.state_event_margin(x, u)
            x1 = self._integrate(t, t_seg, x, u, p_seg)
            if g0 > 0 >= model.state_event_margin(x1, u):
                t, x = self._locate(t, t_seg, x, u, p_seg)
                x, notes, stop = model.on_state_event(x, u)
                events.extend(Event(k, d, tuple(n), tuple(v), time_s=t) for k, d, n, v in notes)
                if stop:
                    self.stopped = events[-1]
                    return x
                continue
            x, t = x1, t_seg
            if jump is not None:
                x, notes = model.cross_discontinuity(x, jump[2])
                events.extend(Event(k, d, tuple(n), tuple(v), time_s=t) for k, d, n, v in notes)
        return x

    def _locate(self, ta, tb, xa, u, p):
        """(t, x(t)) just past the zero of the state event margin in (ta, tb]: Illinois
        regula falsi on the margin of the state re-integrated from (ta, xa)."""
        g = self.model.state_event_margin
        ga, lo, hi = g(xa, u), ta, tb
        gb = g(self._integrate(ta, tb, xa, u, p), u)
        x_hi = None
        side = 0
        while hi - lo > _LOCATE_TOL_S:
            tm = hi - gb * (hi - lo) / (gb - ga) if gb != ga else 0.5 * (lo + hi)
            tm = min(max(tm, lo + 0.01 * (hi - lo)), hi - 0.01 * (hi - lo))
            xm = self._integrate(ta, tm, xa, u, p)
            gm = g(xm, u)
            if gm > 0:
                lo, ga = tm, gm
                if side == -1:
                    gb *= 0.5
                side = -1
            else:
                hi, gb, x_hi = tm, gm, xm
                if side == 1:
                    ga *= 0.5
                side = 1
        if x_hi is None:
            x_hi = self._integrate(ta, hi, xa, u, p)
        return hi, x_hi


def build_plant(spec, model=None, run_id: str | None = None) -> Plant:
    """The Plant of a RunSpec (its model, initial state, control period, integrator and
    impulses), stamping `run_id` (None: the spec's own) on every snapshot."""
    model = model or spec.build_model()
    x0 = model.initial_state(**spec.initial_state_si)
    return Plant(model, x0, spec.run.control_period_s, spec.run.integrator,
                 impulses=spec.impulses, run_id=spec.run_id if run_id is None else run_id)
