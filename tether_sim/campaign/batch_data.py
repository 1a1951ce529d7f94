"""A RunData from the compiled loop's arrays, so its metrics come from the same functions
(tether_sim.analysis.metrics) as a Python-loop run's.

Per state the compiled loop keeps the state vector, the command and the input integrated up to
it. The rest of what /tether/state would carry is rebuilt here:
  q, q_dot, orbit rate   the model's observe_kernel over every state (compiled, any model);
  tension, lengths,      the model's own compiled kernels where this module knows them
  energy                 (_KERNELS: one compiled pass), else `model.snapshot` per state (any
                         model, about 12 us a state);
  energy                 only when asked (`with_energy`, else nan);
  slack / taut events    only when asked (`with_events`): the Plant's rule, a sign change of
                         model.slack_margin between consecutive states (Plant.advance), and
                         the gate's (command_clipped per streak, nonfinite_command, fallback);
  run_started/complete   as the Python loop publishes them.
Not rebuilt: the command modes, the controller's own events (e.g. the Lyapunov law's
manoeuvre_complete) and the model's extra outputs beyond the orbit rate: metrics that need them use
the Python loop (`loop: python`). tests/test_campaign_run.py checks the two paths' metrics agree.
"""

from __future__ import annotations

import numba
import numpy as np

from tether_sim.analysis.run_data import RunData

__all__ = ["run_data_from_batch"]


@numba.njit
def _observe_all(observe, states, p, n_coords, q, q_dot, rate):
    qk, qdk = np.empty(n_coords), np.empty(n_coords)
    for k in range(states.shape[0]):
        rate[k] = observe(states[k], p, qk, qdk)
        q[k] = qk
        q_dot[k] = qdk


@numba.njit
def _pairs_all(fn, states, inputs, p, a, b):
    """a[k], b[k] = fn(states[k], inputs[k], p) for a kernel returning two numbers."""
    for k in range(states.shape[0]):
        a[k], b[k] = fn(states[k], inputs[k], p)


def _dumbbell3d_arrays(model, states, applied, with_energy=True):
    from tether_sim.models import dumbbell3d as d

    n = states.shape[0]
    tension, unstretched = np.empty(n), np.empty(n)
    energy, h_z = np.full(n, np.nan), np.full(n, np.nan)
    _pairs_all(d.tether_tension, states, applied, model.packed, tension, unstretched)
    if with_energy:
        _pairs_all(d.jacobi_integral, states, applied, model.packed, energy, h_z)
    # Dumbbell3D.snapshot: one tether, its length the separation r
    return (tension[:, None], states[:, d.I_R][:, None].copy(), unstretched[:, None], energy, h_z)


def _dumbbell3d_margin(model, states, held):
    """Dumbbell3D.slack_margin over every row: the stretch r - l (rate mode) or the tension
    input (tension mode)."""
    from tether_sim.models import dumbbell3d as d

    return states[:, d.I_R] - states[:, d.I_L] if model.rate_mode else held[:, 0].copy()


# model name -> the compiled pass of its tension, lengths and integrals (same kernels as its
# snapshot) and its slack margin over all rows; tests/test_campaign_run.py checks each against
# model.snapshot and model.slack_margin state by state
_KERNELS = {"dumbbell3d": _dumbbell3d_arrays}
_MARGINS = {"dumbbell3d": _dumbbell3d_margin}


def slack_margins(model, states, held, *, generic: bool = False) -> np.ndarray:
    fn = None if generic else _MARGINS.get(model.name)
    if fn is not None:
        return fn(model, states, held)
    return np.array([model.slack_margin(x, u) for x, u in zip(states, held)])


def _snapshot_arrays(model, states, applied, with_energy=True):
    snaps = [model.snapshot(0, 0.0, x, u) for x, u in zip(states, applied)]
    return (np.array([s.tension for s in snaps]), np.array([s.length for s in snaps]),
            np.array([s.unstretched_length for s in snaps]),
            np.array([s.energy for s in snaps]), np.array([s.angular_momentum for s in snaps]))


def state_arrays(model, states, applied, *, generic: bool = False, with_energy: bool = True):
    fn = None if generic else _KERNELS.get(model.name)
    return (fn or _snapshot_arrays)(model, states, applied, with_energy)


def _slack_events(model, time_s, states, applied, generic=False) -> list[dict]:
    """The Plant's slack/taut events: the margin before a period (with the input held before
    it; at step 0 the new one) against the margin after it."""
    n = states.shape[0]
    if n < 2:
        return []
    held = applied.copy()
    held[0] = applied[1]
    g = slack_margins(model, states, held, generic=generic)
    taut = g > 0
    change = np.nonzero(taut[:-1] != taut[1:])[0]
    return [{"kind": "slack" if taut[k] else "taut", "source": "sim", "detail": "",
             "step": int(k + 1), "time_s": float(time_s[k + 1])} for k in change]


def _gate_events(time_s, commands, low, high) -> list[dict]:
    """The CommandGate's events for the commands the compiled loop saw (its gate is the
    CommandGate's default: hold_last, clip): `command_clipped` at the start of each streak of a
    channel out of range on one side, `nonfinite_command` and `fallback` for a non-finite one."""
    finite = np.isfinite(commands).all(axis=1)
    with np.errstate(invalid="ignore"):
        above, below = commands > high, commands < low
    weights = 1 << np.arange(2 * commands.shape[1], dtype=np.int64)
    code = np.concatenate([above, below], axis=1).astype(np.int64) @ weights  # the out-of-range set
    rows = np.nonzero(finite)[0]
    c = code[rows]
    # a non-finite command leaves the gate's streaks as they are
    prev = np.concatenate([[0], c[:-1]])
    events = [(int(k), "command_clipped") for k in rows[(c & ~prev) != 0]]
    for k in np.nonzero(~finite)[0]:
        events += [(int(k), "nonfinite_command"), (int(k), "fallback")]
    return [{"kind": kind, "source": "sim", "detail": "", "step": k, "time_s": float(time_s[k])}
            for k, kind in sorted(events)]


def run_data_from_batch(scenario, model, controller, result, *, with_events: bool = True,
                        with_energy: bool = True, generic: bool = False) -> RunData:
    """with_events: rebuild the slack/taut events (a Python call per state); with_energy: the
    model's integrals (else nan, and so energy_relative_drift)."""
    states, applied = result.states, result.applied_inputs
    n = states.shape[0]
    nc = len(model.coordinate_names)
    q, q_dot, rate = np.empty((n, nc)), np.empty((n, nc)), np.empty(n)
    _observe_all(model.observe_kernel, states, model.packed, nc, q, q_dot, rate)
    tension, length, unstretched, energy, h_z = state_arrays(
        model, states, applied, generic=generic, with_energy=with_energy)
    t = result.time_s
    events = [{"kind": "run_started", "source": "sim", "detail": "", "step": 0,
               "time_s": float(t[0])}]
    if with_events:
        low, high = (np.asarray(v, float) for v in model.input_limits())
        events += _gate_events(t, result.commands, low, high)
        events += _slack_events(model, t, states, applied, generic)
    events.append({"kind": "run_complete", "source": "sim", "detail": "", "step": n - 1,
                   "time_s": float(t[-1])})
    return RunData(
        scenario_yaml=None, model=model.name, coordinate_names=tuple(model.coordinate_names),
        tether_names=tuple(model.tether_names), step=np.arange(n, dtype=np.int64), time_s=t,
        q=q, q_dot=q_dot, tension_N=tension, length_m=length, unstretched_length_m=unstretched,
        energy_J=energy, angular_momentum=h_z, output_names=("orbit_rate_rad_s",),
        outputs=rate[:, None], command_step=np.arange(n, dtype=np.int64),
        command_channels=tuple(controller.channel_names), command_values=result.commands,
        command_saturated=result.saturated, command_modes=[""] * n, events=events,
        controllers=(controller.name,), input_names=tuple(model.input_names))
