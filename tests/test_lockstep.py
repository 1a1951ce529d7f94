"""The one lock-step loop (tether_sim.core.lockstep) through ports of a test: a controller that
answers, falls silent, comes back or leaves. No ROS, no processes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tether_base.scenario import load_scenario
from tether_sim.core.command_gate import CommandGate
from tether_sim.core.command_policy import CommandPolicy
from tether_sim.core.lockstep import (RUN_ABORTED, RUN_COMPLETE, SILENT_START_TIMEOUTS,
                                      LoopSettings, run_lockstep)
from tether_sim.core.plant import build_plant

SCENARIO = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "retrieval.yaml"


class _Ports:
    """Answers every state with a fixed command, except the steps in `silent`; the controller
    is gone (the graph) from `gone_after` timeouts on."""

    def __init__(self, policy, names, silent=(), gone_after=None):
        self.policy, self.names = policy, names
        self.silent, self.gone_after = set(silent), gone_after
        self.waits, self.events, self.step = [], [], -1
        self.clock_s = 0.0

    def publish_state(self, snap):
        self.step = snap.step

    def await_command(self, step):
        self.waits.append(step)  # every step is waited for, whatever the one before did
        if step in self.silent:
            self.clock_s += self.policy.timeout_s  # the wait ran out
            self.policy.timed_out()
        else:
            self.policy.offer((step, self.names, (1000.0, 0.0)))

    def poll(self):
        pass

    def emit(self, step, time_s, event):
        self.events.append((step, event))

    def controller_gone(self):
        if self.gone_after is not None and self.policy.timeouts >= self.gone_after:
            return "node 'ctl' no longer publishes /tether/command (it left the graph)"
        return ""

    def now_s(self):
        return self.clock_s

    def sleep_until(self, wall_s):
        pass


def _loop(n_steps, **ports):
    spec = load_scenario(SCENARIO)
    model = spec.build_model()
    plant = build_plant(spec, model)
    gate = CommandGate(model.input_names, "hold_last", limits=model.input_limits())
    policy = CommandPolicy(gate, lockstep=True, timeout_s=2.0)
    p = _Ports(policy, tuple(model.input_names), **ports)
    outcome = run_lockstep(plant, gate, policy, LoopSettings(n_steps, 1.0), p)
    return outcome, p, plant


def test_a_late_step_costs_one_fallback_and_the_next_step_is_waited_for_again():
    outcome, ports, _ = _loop(10, silent={4})
    assert outcome.kind == RUN_COMPLETE
    assert ports.waits == list(range(11))  # every step, the one after the timeout too
    c = outcome.counts
    assert (c["timeouts"], c["fallback_steps"], c["stale_commands"]) == (1.0, 1.0, 0.0)
    kinds = [e.kind for _, e in ports.events]
    assert kinds.count("command_timeout") == 1 and kinds.count("command_resumed") == 1


def test_a_controller_that_left_ends_the_run_named_at_the_step_it_was_missed():
    outcome, ports, plant = _loop(50, silent=set(range(7, 51)), gone_after=3)
    assert outcome.kind == RUN_ABORTED and outcome.reason == "controller_lost"
    # steps 7 and 8 ran on the held command while the graph still showed the node; at step 9
    # (the third timeout) it was gone: the run ends there, that step not integrated
    assert outcome.steps == plant.step == 9
    assert outcome.counts["timeouts"] == 3.0 == outcome.counts["fallback_steps"]
    assert "controller lost at step 9" in outcome.detail and "'ctl'" in outcome.detail
    assert ports.events[-1][1].kind == RUN_ABORTED


def test_undecodable_bytes_answer_no_step_and_are_counted_apart():
    spec = load_scenario(SCENARIO)
    model = spec.build_model()
    policy = CommandPolicy(CommandGate(model.input_names, "hold_last"), True, 2.0)
    policy.expect(0)
    for _ in range(3):
        policy.offer(None)
    assert not policy.has_command
    assert (policy.undecodable_commands, policy.stale_commands) == (3, 0)
    policy.offer((0, tuple(model.input_names), (1.0, 0.0)))
    assert policy.has_command and np.allclose(policy.decide(0).u, [1.0, 0.0])


def test_a_controller_there_but_silent_from_the_start_ends_the_run_named():
    """Issue 19: a node of the controller's name serving another run answers none of this
    run's states; the graph shows it, so it is not lost, and every step would wait out the
    timeout to the end. After SILENT_START_TIMEOUTS timeouts with no answer the run ends."""
    outcome, ports, plant = _loop(50, silent=set(range(51)))
    assert outcome.kind == RUN_ABORTED and outcome.reason == "controller_silent"
    assert plant.step == SILENT_START_TIMEOUTS - 1 and ports.waits == [0, 1, 2]
    assert "answered none of the first 3 states" in outcome.detail


def test_a_controller_that_answered_once_is_waited_for_however_long_it_is_silent():
    outcome, ports, _ = _loop(30, silent=set(range(1, 20)))
    assert outcome.kind == RUN_COMPLETE and outcome.counts["timeouts"] == 19.0
