"""Which input did the sim integrate at each step? Re-integrate a logged run in process and see.

The log of a lock-step run over ROS 2 holds every state the sim published and every command
anyone published (the recorder takes all of /tether/command). The sim's own loop is
deterministic: from state k it integrates one control period with the input its gate made of
the command it took (tether_sim/core/command_gate.py), or with the fallback. So, starting from
the scenario's initial state, for each step k this module tries the inputs the sim could have
integrated, through a copy of the same gate, in this order:
    own        what the scenario's controller answers to state k (computed here)
    logged     each other command logged for step k (a rogue's, or the controller's answer to
               a forged state), as the gate passes it (clipped, or refused: then a fallback)
    fallback   the gate's fallback for a missing command (run.fallback)
and keeps the first whose integrated state equals a logged state k + 1 (q, q_dot to 1e-9).
A step none of them reproduces means the sim integrated something its gate would not have
produced: always a failure. `foreign` counts the steps integrated from a command that is not
the controller's answer to the real state (a rogue command the sim took).

When the states carry `applied_inputs` (TetherState, the input integrated over the period that
ended at the state; zeros at step 0), `check_applied_inputs` checks them directly: finite,
within the model's input limits, and re-integrating the scenario from its initial state with
them reproduces every logged state.
"""

from __future__ import annotations

import copy
import math
from collections import Counter, defaultdict
from dataclasses import dataclass, field

import numpy as np

from bench.faults_base import states_equal
from tether_sim.core.plant import build_plant
from tether_base.errors import SimulationError

__all__ = ["Reintegration", "reintegrate", "check_applied_inputs", "has_applied_inputs"]


@dataclass
class Reintegration:
    steps: int = 0  # control periods whose input was identified
    sources: Counter = field(default_factory=Counter)  # own, foreign, fallback:<event kind>
    gate_kinds: set = field(default_factory=set)  # event kinds the sim's gate must have raised
    problems: list = field(default_factory=list)
    extra_states: int = 0  # logged states that are not the run's (forged ones)

    @property
    def foreign(self) -> int:
        return self.sources.get("foreign", 0)


def _snap_ref(snap) -> dict:
    return {"step": int(snap.step), "q": list(snap.q), "q_dot": list(snap.q_dot)}


def _fork(plant):
    """A copy of a Plant that can be advanced without touching the original (the model and
    its compiled kernels are shared; the state arrays and lists are copied)."""
    twin = copy.copy(plant)
    for name, value in vars(plant).items():
        if isinstance(value, np.ndarray):
            setattr(twin, name, value.copy())
        elif isinstance(value, list):
            setattr(twin, name, list(value))
    return twin


def _by_step(messages) -> dict[int, list]:
    out = defaultdict(list)
    for m in messages:
        out[int(m.step)].append(m)
    return out


def _build(scenario):
    from tether_sim.core.command_gate import CommandGate

    model = scenario.build_model()
    plant = build_plant(scenario, model)
    controller = scenario.build_controller(model)
    gate = CommandGate(model.input_names, scenario.run.fallback, limits=model.input_limits(),
                       bounds=scenario.run.command_bounds)
    return model, plant, controller, gate


def _candidates(gate, controller, snap, logged, timeout_s):
    """(label, gate copy, decision) of every input the sim could have integrated after snap."""
    from tether_base.controller import Observation

    own = controller.command(Observation.of(snap)) if controller is not None else None
    tried = []
    if own is not None:
        tried.append(("own", list(own.channel_names), [float(v) for v in own.values]))
    for cmd in logged:
        names, values = list(cmd.channel_names), [float(v) for v in cmd.values]
        if own is not None and names == tried[0][1] and _same(values, tried[0][2]):
            continue  # the controller's own answer, logged
        tried.append(("logged", names, values))
    for label, names, values in tried:
        g = copy.deepcopy(gate)
        decision = g.accept(names, values)
        if not decision.from_command:
            label = "fallback:" + (decision.events[0].kind if decision.events else "streak")
        elif label == "logged":
            label = "foreign"
        yield label, g, decision
    g = copy.deepcopy(gate)
    yield "fallback:command_timeout", g, g.missing(timeout_s)


def _same(a, b) -> bool:
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y))
                                    for x, y in zip(a, b))


def reintegrate(scenario, states, commands) -> Reintegration:
    """Identify the input of every logged step (see the module docstring)."""
    model, plant, controller, gate = _build(scenario)
    states_at, commands_at = _by_step(states), _by_step(commands)
    result = Reintegration(extra_states=max(0, len(states) - len(states_at)))
    for k in range(scenario.run.n_steps + 1):
        snap = plant.snapshot()
        if not any(states_equal(s, _snap_ref(snap)) for s in states_at.get(k, [])):
            result.problems.append(f"state {k}: no logged state equals the re-integrated one")
            return result
        if k == scenario.run.n_steps or k + 1 not in states_at:
            return result  # the end, or the run stopped there (an abort, a stopped node)
        chosen = _first_reproducing(plant, gate, controller, snap, commands_at.get(k, []),
                                    states_at[k + 1], scenario.run.command_timeout_s)
        if chosen is None:
            result.problems.append(
                f"step {k}: no input the gate could pass reproduces the logged state {k + 1} "
                f"(commands logged for step {k}: {len(commands_at.get(k, []))})")
            return result
        label, gate, plant, decision = chosen
        result.sources[label] += 1
        result.gate_kinds |= {e.kind for e in decision.events}
        result.steps += 1
    return result


def _first_reproducing(plant, gate, controller, snap, logged, next_states, timeout_s):
    for label, g, decision in _candidates(gate, controller, snap, logged, timeout_s):
        if decision.u is None:  # abort: the sim would have published no state k + 1
            continue
        twin = _fork(plant)
        twin.advance(decision.u)
        if any(states_equal(s, _snap_ref(twin.snapshot())) for s in next_states):
            return label, g, twin, decision
    return None


# ---- applied_inputs (TetherState, issue 9 "run identity") -----------------------------------

def has_applied_inputs(states) -> bool:
    return bool(states) and all(len(getattr(s, "applied_inputs", ()) or ()) > 0 for s in states)


def check_applied_inputs(scenario, states) -> list[str]:
    """Problems with the logged applied_inputs ([] = none): finite, within the model's input
    limits, zeros at step 0, and integrating them from the initial state gives the logged
    states. Forged states in the log (another publisher's) are skipped: only one state per
    step can be reproduced."""
    model, plant, _, _ = _build(scenario)
    low, high = (np.asarray(v, float) for v in model.input_limits())
    states_at = _by_step(states)
    problems = []
    for k in range(scenario.run.n_steps + 1):
        snap = plant.snapshot()
        real = [s for s in states_at.get(k, []) if states_equal(s, _snap_ref(snap))]
        if not real:
            problems.append(f"state {k}: not reproduced by integrating the logged applied_inputs")
            break
        u = np.asarray(real[0].applied_inputs, float)
        if k == 0 and np.any(u != 0.0):
            problems.append(f"state 0: applied_inputs {u.tolist()} are not zeros")
        inside = (u.shape == low.shape and np.all(np.isfinite(u))
                  and np.all((low <= u) & (u <= high)))
        if not inside:
            problems.append(f"state {k}: applied_inputs {u.tolist()} outside the limits "
                            f"[{low.tolist()}, {high.tolist()}]")
            break
        nxt = states_at.get(k + 1, [])
        if not nxt:
            break
        advanced = False
        for s in nxt:  # the real state k + 1 is the one its own applied_inputs reproduce
            twin = _fork(plant)
            try:
                twin.advance(np.asarray(s.applied_inputs, float))
            except SimulationError:  # not a finite input of the model's size: not integrable
                continue
            if states_equal(s, _snap_ref(twin.snapshot())):
                plant, advanced = twin, True
                break
        if not advanced:
            problems.append(f"state {k + 1}: integrating its applied_inputs from state {k} does "
                            "not reproduce it")
            break
    return problems
