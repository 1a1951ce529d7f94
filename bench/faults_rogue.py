"""Fault kind `rogue`: a process of the campaign publishing commands or states during a run.

The rogue (this module run as `python -m bench.faults_rogue`, in the run's domain) listens to
/tether/state and, for each state it hears (or at 1 kHz on the last one), publishes on
/tether/command an ActuatorCommand, or on /tether/state a forged TetherState, as drawn:
    values   nan, inf, huge (1e12), negative (-1e6), plausible (in the limits), wrong channel
             names, a wrong number of values; forged states: q scaled (r x 10, theta + 0.5)
    step     the state's, the next, +1000, the previous, 2^64 - 1
    run_id   blank, random, or copied from the state it heard
    node     its own name (`rogue`) or the name of the run's node it imitates
             (`lyapunov_controller` for commands, `sim` for states)
The run is the short retrieval over ROS 2 in lock-step, with run.fallback and
run.command_bounds drawn.

Documented (docs/protocol.md, tether_sim/core/command_admission.py, command_gate.py,
tether_base/run_identity.py): the sim takes a command only with its run's id and from the
wiring's controller node; other commands are dropped, counted, and reported once per kind
(`foreign_run_command`, `unexpected_publisher_command`); the controllers and the recorder take
states only from the participant of the run's sim, and the recorder records its run only.
Whatever is taken passes the gate: never a non-finite input, never one outside the model's
input limits. Anyone in the domain can read the run's id from a state, and the sim knows the
controller by its node name, so a rogue that copies the id *and* takes the controller's node
name is inside the trust boundary (docs/reliability.md): its commands may be integrated, but
only as the gate passes them. Checked here:
  - strict faults (every other one): the run completes (exit 0, final folder) with exactly the
    in-process run's numbers, no rogue command integrated, the drop reported in the log;
  - every fault: exit 0 with a final folder or exit 1 with `.failed` and the reason, a readable
    MCAP, every logged applied_inputs finite and within the limits and reproducing the states
    when re-integrated (bench/faults_reintegrate.py), each integrated input one the gate could
    pass, and the gate's events in the log when it clipped or fell back.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from pathlib import Path

from bench.faults_base import FaultContext, Outcome, exit_code_in, no_traceback, same_run
from bench.faults_procs import Spawned, fault_env
from bench.faults_reintegrate import check_applied_inputs, has_applied_inputs, reintegrate
from bench.faults_runs import RUN_TIMEOUT_S, RunFolder, check_log, start_run, wait_for

__all__ = ["KIND", "Rogue", "trust_boundary", "rogue_main"]

COMMAND_VALUES = ("nan", "inf", "huge", "negative", "plausible", "wrong_channels", "wrong_count")
STEPS = {"current": 0, "next": 1, "future": 1000, "past": -1}
MAX_STEP = 2**64 - 1
ROGUE_FRAME = "rogue"  # frame_id of forged states, so the rogue does not answer its own
FLOOD_PERIOD_S = 0.001
READY_WAIT_S = 30.0
LIFETIME_S = 300.0  # the rogue ends by itself after this (it is stopped long before)
RUNNING_GAP_S = 0.5  # a state heard this recently: the sim is stepping (>= 100 steps/s)
RUN_S = 1000.0  # sim s of the run (1000 lock-steps): the rogue matches during start-up, or
# at worst during the first steps on a loaded machine, and acts on most of the run
MIN_SENT_WHILE_RUNNING = 10  # rogue commands the sim surely received that show it acted
CONTROLLER_NODE = "lyapunov_controller"
DROP_EVENTS = ("foreign_run_command", "unexpected_publisher_command")


def draw(rng: random.Random) -> dict:
    target = rng.choices(["command", "state"], weights=[3, 1])[0]
    return {
        "target": target,
        "values": rng.choice(COMMAND_VALUES) if target == "command" else "scaled",
        "step": rng.choice([*STEPS, "max"]),
        "timing": rng.choices(["per_state", "flood_1kHz"], weights=[3, 1])[0],
        "run_id": rng.choice(["blank", "random", "copied"]),
        "node": rng.choice(["rogue", "impersonate"]),
        "fallback": rng.choice(["hold_last", "zero", "abort"]),
        "bounds": rng.choice(["clip", "reject"]),
    }


def trust_boundary(params: dict) -> bool:
    """True when the rogue holds all the sim checks of a command: the run's id and the
    controller's node name. Its commands may be taken (gate-legally); everything else,
    forged states included (the peers know the sim's participant), must be dropped."""
    return (params["target"] == "command" and params["run_id"] == "copied"
            and params["node"] == "impersonate")


# ---- the rogue process -----------------------------------------------------------------------

def _values(kind: str, n: int) -> list[float]:
    """The values of a rogue command for a model with n input channels."""
    if kind == "nan":
        return [math.nan] * n
    if kind == "inf":
        return [math.inf if i % 2 == 0 else -math.inf for i in range(n)]
    if kind == "huge":
        return [1e12] * n
    if kind == "negative":
        return [-1e6] * n
    if kind == "wrong_count":
        return [1.0] * (n + 1)
    return [50.0] + [0.0] * (n - 1)  # plausible (and wrong_channels): inside every limit


def _command(params: dict, state, cls):
    names = list(state.input_names)
    values = _values(params["values"], len(names))
    if params["values"] == "wrong_channels":
        names = [f"{name}_x" for name in names]
    msg = cls()
    msg.header.stamp = state.header.stamp
    msg.step = _step(params, state.step)
    msg.run_id = _run_id(params, state.run_id)
    msg.controller = "lyapunov" if params["node"] == "impersonate" else "rogue"
    msg.mode = "rogue"
    msg.channel_names = names
    msg.values = [float(v) for v in values]
    msg.saturated = [False] * len(values)
    return msg


def _forged_state(params: dict, state):
    import copy

    msg = copy.deepcopy(state)
    msg.header.frame_id = ROGUE_FRAME
    msg.step = _step(params, state.step)
    msg.run_id = _run_id(params, state.run_id)
    q = list(msg.q)
    q[0] += 0.5
    q[-1] *= 10.0
    msg.q = q
    return msg


def _step(params: dict, step: int) -> int:
    if params["step"] == "max":
        return MAX_STEP
    return min(max(int(step) + STEPS[params["step"]], 0), MAX_STEP)


def _run_id(params: dict, heard: str) -> str:
    if params["run_id"] == "copied":
        return heard
    if params["run_id"] == "random":
        import secrets

        return secrets.token_hex(16)
    return ""


class _MatchedAll:
    """True while the publisher is matched with every subscription of its topic in the graph
    (the sim's among them): only then does a reliable message surely reach the sim. The graph
    is asked at most every 50 ms."""

    def __init__(self, node, pub, topic: str):
        self._node, self._pub, self._topic = node, pub, topic
        self._next, self._value = 0.0, False

    def __call__(self) -> bool:
        now = time.monotonic()
        if now >= self._next:
            self._next = now + 0.05
            wanted = len(self._node.get_subscriptions_info_by_topic(self._topic))
            self._value = wanted > 0 and self._pub.get_subscription_count() >= wanted
        return self._value


def rogue_main(argv: list[str] | None = None) -> int:
    """python -m bench.faults_rogue --params JSON --ready FILE: publish until stopped."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--params", required=True)
    parser.add_argument("--ready", required=True, type=Path)
    args = parser.parse_args(argv)
    params = json.loads(args.params)
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from tether_msgs.msg import ActuatorCommand, TetherState
    from tether_msgs_py.qos import qos_for_topic, to_rclpy
    from tether_msgs_py.topics import COMMAND_TOPIC, STATE_TOPIC

    imitated = CONTROLLER_NODE if params["target"] == "command" else "sim"
    rclpy.init()
    node = rclpy.create_node(imitated if params["node"] == "impersonate" else "rogue")
    topic, cls = ((COMMAND_TOPIC, ActuatorCommand) if params["target"] == "command"
                  else (STATE_TOPIC, TetherState))
    pub = node.create_publisher(cls, topic, to_rclpy(qos_for_topic(topic)))
    heard = {"state": None, "published": 0, "states": 0, "first_step": None, "last_step": None,
             "published_while_running": 0, "heard_at": 0.0}
    matched = _MatchedAll(node, pub, topic)

    def publish() -> None:
        state = heard["state"]
        if state is None:
            return
        pub.publish(_command(params, state, cls) if params["target"] == "command"
                    else _forged_state(params, state))
        heard["published"] += 1
        # delivered to the sim (reliable, matched) while it still steps
        if time.monotonic() - heard["heard_at"] < RUNNING_GAP_S and matched():
            heard["published_while_running"] += 1

    def on_state(msg) -> None:
        if msg.header.frame_id == ROGUE_FRAME:
            return
        heard["state"], heard["heard_at"] = msg, time.monotonic()
        heard["states"] += 1
        heard["last_step"] = int(msg.step)
        if heard["first_step"] is None:
            heard["first_step"] = int(msg.step)
        if params["timing"] == "per_state":
            publish()

    node.create_subscription(TetherState, STATE_TOPIC, on_state,
                             to_rclpy(qos_for_topic(STATE_TOPIC)))
    if params["timing"] == "flood_1kHz":
        node.create_timer(FLOOD_PERIOD_S, publish)
    args.ready.write_text("ready\n")
    deadline = time.monotonic() + LIFETIME_S
    try:
        while rclpy.ok() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        print(json.dumps({k: v for k, v in heard.items() if k not in ("state", "heard_at")}),
              flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


# ---- the fault -----------------------------------------------------------------------------

def _start_rogue(params: dict, fault_dir: Path, marker: str, domain: int) -> Spawned:
    ready = fault_dir / "rogue.ready"
    rogue = Spawned([sys.executable, "-m", "bench.faults_rogue", "--params", json.dumps(params),
                     "--ready", str(ready)], fault_env(marker, domain), fault_dir, "rogue")
    wait_for(lambda: ready.exists() or rogue.poll() is not None, READY_WAIT_S)
    return rogue


def _published(rogue: Spawned) -> dict:
    out, _ = rogue.text()
    for line in reversed(out.splitlines()):
        try:
            return json.loads(line)
        except ValueError:
            continue
    return {}


class Rogue:
    name = "rogue"

    def draw(self, rng: random.Random) -> dict:
        return draw(rng)

    def unavailable(self, ctx: FaultContext) -> str:
        return ""

    def run(self, params: dict, ctx: FaultContext, fault_dir: Path, marker: str,
            domain: int) -> Outcome:
        scenario = ctx.short_scenario(RUN_S, fallback=params["fallback"],
                                      command_bounds=params["bounds"])
        outcome = Outcome("")
        out = fault_dir / "runs"
        with _start_rogue(params, fault_dir, marker, domain) as rogue:
            if not outcome.check("the rogue started", rogue.poll() is None, rogue.text()[1][-300:]):
                outcome.label = "no rogue"
                return outcome
            with start_run(scenario, out, domain, marker, fault_dir) as runner:
                code = runner.wait(RUN_TIMEOUT_S + 30.0)
                finished = runner.finished(timed_out=code is None)
            rogue.stop()
            sent = _published(rogue)
        self._check(outcome, params, finished, RunFolder.find(out), scenario, ctx, sent)
        return outcome

    def _check(self, outcome, params, finished, run, scenario_path, ctx, sent) -> None:
        from tether_base.scenario import load_scenario

        strict = not trust_boundary(params)
        no_traceback(outcome, finished, "tethersim run")
        if strict:
            exit_code_in(outcome, finished, {0}, "run with a rogue outside the run")
        else:
            # 3: degraded, a rogue's accepted non-finite commands put steps on the fallback
            exit_code_in(outcome, finished, {0, 1, 3},
                         "run with a rogue inside the trust boundary")
        consistent = ((finished.returncode in (0, 3)) == (run.state == "final")
                      and run.state in ("final", ".failed"))
        outcome.check("exit 0 (or 3, degraded) with a final folder, else .failed", consistent,
                      f"exit {finished.returncode}, {run.state}")
        if run.state == ".failed":
            outcome.check("metrics.json of a failed run says why",
                          bool((run.metrics() or {}).get("reason")), str(run.metrics())[:200])
        reading = check_log(outcome, run, required=True)
        if reading is None or reading.verdict == "refused":
            outcome.label = f"no log, exit {finished.returncode}"
            return
        scenario = load_scenario(scenario_path)
        self._check_inputs(outcome, scenario, reading)
        replay = reintegrate(scenario, reading.states, reading.commands)
        outcome.check("every integrated input is one the gate could pass", not replay.problems,
                      "; ".join(replay.problems)[:300])
        kinds = {e.kind for e in reading.events if e.source == "sim"}
        missing = sorted(k for k in replay.gate_kinds if k not in kinds)
        outcome.check("the gate's events are in the log", not missing, f"missing {missing}")
        if strict:
            self._check_dropped(outcome, params, reading, replay, ctx, scenario_path, kinds, sent)
        outcome.label = (f"{'taken' if replay.foreign else 'dropped'}"
                         f"{'' if strict else ' (boundary)'}, exit {finished.returncode}")

    @staticmethod
    def _check_inputs(outcome, scenario, reading) -> None:
        if outcome.check("the states carry applied_inputs", has_applied_inputs(reading.states)):
            problems = check_applied_inputs(scenario, reading.states)
            outcome.check("applied_inputs finite, within the limits, reproduce the states",
                          not problems, "; ".join(problems)[:300])

    @staticmethod
    def _check_dropped(outcome, params, reading, replay, ctx, scenario_path, kinds, sent) -> None:
        reference = ctx.inprocess_states(scenario_path)
        outcome.check("no rogue command integrated", replay.foreign == 0,
                      f"{replay.foreign} steps integrated a rogue command")
        same, why = same_run(reading.states, reference)
        outcome.check("the run has exactly the in-process run's states", same, why)
        acted = sent.get("published_while_running", 0) >= MIN_SENT_WHILE_RUNNING
        if params["target"] == "command" and acted:
            expected = ("unexpected_publisher_command" if params["run_id"] == "copied"
                        else "foreign_run_command")
            outcome.check(f"the log says rogue commands were dropped ({expected})",
                          expected in kinds, f"sim events: {sorted(kinds)}; rogue: {sent}")


KIND = Rogue()


if __name__ == "__main__":
    sys.exit(rogue_main())
