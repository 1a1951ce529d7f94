"""The whole lock-step loop compiled: for batch runs and campaigns where speed matters.

Same sequence and the same kernels as the Python loop (`tether_sim.inprocess`): observe the
state, evaluate the control law, integrate one period with the command held. Its command gate
is the CommandGate's default in compiled form: `hold_last` for a non-finite command and the
model's input limits (`input_limits()`) by clipping, counted in `clipped_commands` (no events,
no `reject` policy: use the Python loop for those). It records the state, command and applied
input arrays; `tests/test_batch.py` checks it reproduces the Python loop.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from tether_sim.core.integrator import N_WORK_ROWS, IntegratorSettings, dopri5_interval
from tether_base.errors import SimulationError

__all__ = ["run_compiled", "BatchResult"]


# not cached on disk: numba cannot reliably cache functions that take other compiled
# functions as arguments (the cache index fails to pickle the dispatcher type)
@numba.njit
def _loop(rhs, observe, law, p, c, x0, t0, dt, n_steps, rtol, atol, h_max, max_steps, n_inputs,
          n_coords, low, high):
    nx = x0.size
    states = np.empty((n_steps + 1, nx))
    commands = np.empty((n_steps + 1, n_inputs))
    saturated = np.zeros((n_steps + 1, n_inputs), dtype=np.bool_)
    applied = np.zeros((n_steps + 1, n_inputs))  # row k: held over the period ending at k
    clipped = 0
    work = np.empty((N_WORK_ROWS, nx))
    q, q_dot = np.empty(n_coords), np.empty(n_coords)
    u, sat = np.empty(n_inputs), np.zeros(n_inputs, dtype=np.bool_)
    u_held = np.zeros(n_inputs)
    x = x0.copy()
    h = min(dt, h_max)
    for k in range(n_steps + 1):
        w = observe(x, p, q, q_dot)
        law(q, q_dot, w, c, u, sat)
        states[k] = x
        commands[k] = u
        saturated[k] = sat
        if k == n_steps:
            break
        finite = True
        for i in range(n_inputs):
            if not np.isfinite(u[i]):
                finite = False
        if finite:  # hold_last for a non-finite command, as the command gate does
            out = False
            for i in range(n_inputs):
                v = min(max(u[i], low[i]), high[i])  # the model's limits, as the gate clips
                out = out or v != u[i]
                u_held[i] = v
            if out:
                clipped += 1
        applied[k + 1] = u_held
        h, _, status = dopri5_interval(rhs, t0 + k * dt, t0 + (k + 1) * dt, x, u_held, p,
                                       rtol, atol, h_max, h, max_steps, work)
        if status != 0:
            return (states[: k + 1], commands[: k + 1], saturated[: k + 1], applied[: k + 1],
                    clipped, status)
    return states, commands, saturated, applied, clipped, 0


class BatchResult:
    def __init__(self, time_s, states, commands, saturated, applied_inputs, clipped_commands):
        self.time_s = time_s
        self.states = states
        self.commands = commands  # what the law asked for, per state
        self.saturated = saturated
        self.applied_inputs = applied_inputs  # what was integrated up to each state (row 0: 0)
        self.clipped_commands = int(clipped_commands)


def run_compiled(model, controller, x0, control_period_s: float, n_steps: int,
                 settings: IntegratorSettings | None = None, t0: float = 0.0) -> BatchResult:
    """Run n_steps control periods fully compiled; raises SimulationError if integration fails.

    The compiled loop integrates the model's equations only: a model with impulsive events
    (jumps of a prescribed motion, end stops: the Model hooks the Plant handles) is refused
    rather than integrated through them without a word.
    """
    x0 = np.asarray(x0, float)
    duration_s = control_period_s * n_steps
    if (model.next_discontinuity(x0, duration_s) is not None
            or math.isfinite(model.state_event_margin(x0, np.zeros(len(model.input_names))))):
        raise ValueError(f"model {model.name} has impulsive events the compiled loop does not "
                         "handle: run it with tether_sim.inprocess.run_inprocess (the Plant)")
    s = settings or IntegratorSettings()
    low, high = (np.asarray(v, float) for v in model.input_limits())
    states, commands, saturated, applied, clipped, status = _loop(
        model.rhs_kernel, model.observe_kernel, controller.law_kernel, model.packed,
        controller.packed, x0, float(t0), float(control_period_s), int(n_steps),
        s.rtol, s.atol, s.max_step_s, s.max_steps_per_period, len(model.input_names),
        len(model.coordinate_names), low, high)
    if status != 0:
        raise SimulationError(f"compiled run stopped at step {states.shape[0] - 1}: "
                              f"status {status}")
    time_s = t0 + control_period_s * np.arange(states.shape[0])
    return BatchResult(time_s, states, commands, saturated, applied, clipped)
