"""The `sim` node: owns time, integrates the plant, publishes /clock and /tether/state.

With a `measurement` section in the scenario it also publishes /tether/measurement with each
state, just before it (tether_sim.core.measurement: the measured coordinates, noise included,
same step and stamp; first, because an estimating controller waits on it), and waits at
start-up for the subscribers of either topic.

Run:  python -m tether_sim.nodes.sim_node --ros-args --params-file sim.yaml
      (or `ros2 run tether_sim sim_node --ros-args ...` from an install with the data files).

It runs exactly the sequence of `tether_sim.inprocess.run_inprocess` (same Plant, same
CommandGate, same step and stamp conventions), so a lock-step run over ROS 2 reproduces the
in-process run bit for bit:
    for k = 0..N: publish /clock and state k; get command k; gate it; if k < N advance.

What happens to the commands is decided by the pure `tether_sim.core.command_policy`
(tested without ROS); the node only waits, decodes and publishes. The gate is built from the
model's input limits and `run.command_bounds` exactly as in process, so a command outside them
is clipped or rejected the same way on both paths (docs/protocol.md).
Lock-step: after state k the node waits (wall clock, `command_timeout_s`) for the
ActuatorCommand whose `step` is k; commands for other steps are ignored and counted
(`stale_commands`). On a timeout the gate's fallback is applied (`command_timeout` and
`fallback` Events, not repeated while the timeouts go on). After a timeout the node waits
again only once some command (even a stale one) has arrived: a live but late controller soon
sends one, a dead one never does (SIGKILL leaves its publisher in the graph until the DDS
lease ends), so a run with a dead controller finishes at full speed under its fallback. A
command for the current step arriving again raises `command_resumed`. The `abort` policy
ends the run (`run_aborted`, exit 3).

Free-run: steps are paced to `real_time_factor` sim seconds per wall second (0 = as fast as
possible). Right after state k is published, the latest command received so far (whatever
step it answers) is held over period k (zero-order hold, no waiting, so a controller's
answer usually acts one period later, as on a real bus). No command for `command_timeout_s`
wall time applies the fallback once (events) until commands come back.

Run identity (tether_base.run_identity): every state and event carries the run's `run_id`
(parameter, or a new random one); a command reaches the policy only if it carries that id and
was published by `controller_node` (tether_sim.core.command_admission; drops are counted and
reported once per kind, the counts go into run_complete).

Start-up: the node publishes `run_waiting` and waits for a `peer_ready` of its run from every
node in `wait_for_ready` (the runner's nodes); step 0 is published only once, too, every node
named in `wait_for_subscribers` has a
subscription on /tether/state that the state publisher has matched, and (lock-step, with a
controller) a publisher on /tether/command from `controller_node` is matched; then the node
waits `startup_settle_s` more so the peers finish matching each other (the controller's
command publisher and the recorder). Not in `startup_timeout_s`: exit 2 with an error naming
what did not appear.

Progress and outcome go to /tether/events (the runner follows them, tether_sim.run_monitor):
run_started before step 0, run_progress every `progress_period_s` of wall time, and at the
end run_complete (values steps, wall_time_s, fallback_steps, stale_commands) or run_aborted
with the reason (also a start-up timeout). Then the node waits (bounded) until every
subscriber acknowledged what it published, so the recorder gets the last messages, and exits
0 (3 aborted, 4 simulation error; see tether_base.node_runtime). Lines for people go to stderr.
"""

from __future__ import annotations

import dataclasses
import math
import struct
import sys
import time

import numpy as np

from tether_base.errors import SimulationError
from tether_base.node_runtime import (DEFAULT_HISTORY_DEPTH, EXIT_ABORTED, EXIT_ERROR, EXIT_OK,
                                      HISTORY_DEPTH_DESCRIPTION, HotLoop, NodeParameterError,
                                      StartupTimeout, declare, hot_qos, node_session, run_main,
                                      stop_signals_held)
from tether_base.wiring import SIM_NODE
from tether_msgs_py.cdr import CdrError, StateEncoder, decode_command, encode_clock
from tether_msgs_py.convert import time_to_ns
from tether_msgs_py.qos import qos_for_topic, to_rclpy
from tether_msgs_py.topics import (CLOCK_TOPIC, COMMAND_TOPIC, EVENTS_TOPIC, MEASUREMENT_TOPIC,
                                   STATE_TOPIC)
from tether_base.publisher_names import PublisherNames
from tether_base.run_identity import (PEER_READY, RUN_ID_PARAMETER, RUN_WAITING, check_run_id,
                                      new_run_id)
from tether_sim.core.command_admission import CommandAdmission
from tether_sim.core.command_gate import CommandGate
from tether_sim.core.command_policy import CommandPolicy
from tether_sim.core.measurement import Sensor
from tether_sim.run_monitor import PROGRESS, STARTED
from tether_sim.scenario import Scenario, load_scenario
from tether_sim.wiring import build_wiring

__all__ = ["SimNode", "main", "NODE_NAME", "default_peers"]

NODE_NAME = SIM_NODE
_MODES = ("lockstep", "free_run")
_FALLBACKS = ("hold_last", "zero", "abort")


def default_peers(scenario: Scenario, scenario_file: str) -> tuple[str, list[str]]:
    """(controller node, subscribers to wait for) of the scenario's wiring: the sim started
    alone waits for exactly the nodes the runner would start (tether_sim.wiring)."""
    wiring = build_wiring(scenario, scenario_file)
    return wiring.command_node, list(wiring.state_subscribers)


def _declare_parameters(node):
    """All parameters of the node; returns a dict of their values (None = not set)."""
    from rclpy.parameter import Parameter

    p = {}
    p["scenario_file"] = declare(node, "scenario_file", "", "scenario YAML file; '' = the "
                                 "installed retrieval scenario (share/tether_sim/config/"
                                 "scenarios/retrieval.yaml)")
    p["mode"] = declare(node, "mode", "", "'' = the scenario's, 'lockstep' or 'free_run'")
    p["control_period_s"] = declare(node, "control_period_s", 0.0,
                                    "s, control period; 0 = the scenario's", low=0.0)
    p["duration_s"] = declare(node, "duration_s", 0.0, "s of sim time; 0 = the scenario's", low=0.0)
    p["command_timeout_s"] = declare(node, "command_timeout_s", 0.0,
                                     "s wall time to wait for a command; 0 = the scenario's", low=0.0)
    p["real_time_factor"] = declare(node, "real_time_factor", -1.0,
                                    "free-run pace, sim s per wall s; 0 = as fast as possible, "
                                    "negative = the scenario's", low=-1.0)
    p["startup_timeout_s"] = declare(node, "startup_timeout_s", 0.0,
                                     "s wall time to wait for the peers; 0 = the scenario's", low=0.0)
    p["startup_settle_s"] = declare(node, "startup_settle_s", 0.25,
                                    "s wall time after the peers matched, before step 0", low=0.0, high=60.0)
    p["fallback"] = declare(node, "fallback", "", "'' = the scenario's, hold_last, zero or abort")
    p["wait_for_subscribers"] = declare(
        node, "wait_for_subscribers", None, "node names that must subscribe to /tether/state "
        "before step 0 (default: the wiring's controller nodes and 'recorder')",
        ptype=Parameter.Type.STRING_ARRAY)
    p["controller_node"] = declare(
        node, "controller_node", None, "node expected to publish /tether/command "
        "(default: the wiring's, e.g. hybrid_switch for controller hybrid; '' = any node)",
        ptype=Parameter.Type.STRING)
    p["progress_period_s"] = declare(node, "progress_period_s", 1.0,
                                     "s wall time between progress lines on stderr; 0 = none",
                                     low=0.0)
    p["history_depth"] = declare(node, "history_depth", DEFAULT_HISTORY_DEPTH,
                                 HISTORY_DEPTH_DESCRIPTION, low=1, high=10_000_000)
    p["linger_s"] = declare(node, "linger_s", 10.0, "s wall time to wait at the end for the "
                            "subscribers to acknowledge the last messages", low=0.0, high=600.0)
    p[RUN_ID_PARAMETER] = declare(node, RUN_ID_PARAMETER, "", "this run's id, stamped on every "
                                  "state and event ('' = a new random one; the runner sets it)")
    p["wait_for_ready"] = declare(
        node, "wait_for_ready", None, "node names whose peer_ready Event of this run must "
        "arrive before step 0 (default: the wiring's nodes started by the runner)",
        ptype=Parameter.Type.STRING_ARRAY)
    return p


DEFAULT_SCENARIO = "retrieval.yaml"


def _installed_default_scenario() -> str:
    """share/tether_sim/config/scenarios/retrieval.yaml of the ament prefix the project is
    installed in (scripts/setup.sh installs it), or '' when there is none (source tree)."""
    import os

    from ament_index_python.packages import get_package_share_directory
    try:
        path = os.path.join(get_package_share_directory("tether_sim"), "config", "scenarios",
                            DEFAULT_SCENARIO)
    except (LookupError, OSError, ValueError):  # not installed, or no AMENT_PREFIX_PATH
        return ""
    return path if os.path.isfile(path) else ""


def _run_id(node_name: str, value: str) -> str:
    if not value:
        return new_run_id()
    try:
        return check_run_id(value)
    except ValueError as exc:
        raise NodeParameterError(node_name, RUN_ID_PARAMETER, value, str(exc)) from None


def _effective_scenario(node_name: str, p: dict) -> Scenario:
    """The scenario with the node's overrides applied (errors name the node parameter)."""
    path = p["scenario_file"]
    if not path:
        path = p["scenario_file"] = _installed_default_scenario()
    if not path:
        raise NodeParameterError(node_name, "scenario_file", "",
                                 "required here: no installed share/tether_sim/config/scenarios/"
                                 f"{DEFAULT_SCENARIO} to default to; give a scenario YAML file")
    try:
        scenario = load_scenario(path)
    except (ValueError, OSError) as exc:
        raise NodeParameterError(node_name, "scenario_file", path,
                                 f"must name a valid scenario file ({exc})") from None
    run = scenario.run
    changes = {}
    if p["mode"]:
        if p["mode"] not in _MODES:
            raise NodeParameterError(node_name, "mode", p["mode"], f"one of '', {', '.join(_MODES)}")
        changes["mode"] = p["mode"]
    if p["fallback"]:
        if p["fallback"] not in _FALLBACKS:
            raise NodeParameterError(node_name, "fallback", p["fallback"],
                                     f"one of '', {', '.join(_FALLBACKS)}")
        changes["fallback"] = p["fallback"]
    from tether_base.errors import ParameterError
    from tether_base.validation import number

    for key in ("control_period_s", "duration_s", "command_timeout_s", "startup_timeout_s"):
        try:  # 0: the scenario's value
            value = number(key, p[key], ge=0, unit="s")
        except ParameterError as exc:
            raise NodeParameterError(node_name, key, p[key], exc.allowed) from None
        if value > 0:
            changes[key] = float(value)
    if p["real_time_factor"] >= 0:
        changes["real_time_factor"] = float(p["real_time_factor"])
    if changes:
        scenario = dataclasses.replace(scenario, run=dataclasses.replace(run, **changes))
    if scenario.run.n_steps < 0:
        raise NodeParameterError(node_name, "duration_s", scenario.run.duration_s, ">= 0")
    return scenario


class SimNode:
    """The simulator node around a Plant and a CommandGate (see the module docstring)."""

    def __init__(self, node, executor):
        from rosgraph_msgs.msg import Clock
        from tether_msgs.msg import ActuatorCommand, Event, TetherState

        self.node = node
        self.executor = executor
        p = _declare_parameters(node)
        self.params = p
        if node.get_parameter("use_sim_time").value:
            node.get_logger().warning("use_sim_time is ignored by the sim: it owns time")
        self.scenario = scenario = _effective_scenario(node.get_name(), p)
        run = scenario.run
        self.run_id = _run_id(node.get_name(), p[RUN_ID_PARAMETER])
        self.model = scenario.build_model()
        self.plant = scenario.build_plant(self.model, run_id=self.run_id)
        self.gate = CommandGate(self.model.input_names, run.fallback,
                                limits=self.model.input_limits(), bounds=run.command_bounds)
        self.policy = CommandPolicy(self.gate, run.mode == "lockstep", run.command_timeout_s)
        self.n_steps = run.n_steps
        self.lockstep = run.mode == "lockstep"
        self.controlled = scenario.controller_name is not None
        wiring = build_wiring(scenario, p["scenario_file"])
        self.controller_node = (p["controller_node"] if p["controller_node"] is not None
                                else wiring.command_node)
        subs = p["wait_for_subscribers"]
        self.required_subscribers = [n for n in (subs if subs is not None
                                                 else wiring.state_subscribers) if n]
        ready = p["wait_for_ready"]
        self.required_ready = [n for n in (ready if ready is not None else wiring.ready_peers) if n]
        self.ready_peers: set[str] = set()  # nodes whose peer_ready of this run arrived
        self.admission = CommandAdmission(self.run_id, self.controller_node)
        self.publishers = PublisherNames(node, COMMAND_TOPIC)
        self._Event = Event
        depth = p["history_depth"]
        self.state_pub = node.create_publisher(TetherState, STATE_TOPIC, hot_qos(qos_for_topic(STATE_TOPIC), depth))
        # output feedback: the scenario's sensors, measurement k published right after state k
        self.sensor = (Sensor(scenario.measurement, self.model.coordinate_names)
                       if scenario.measurement is not None else None)
        self.measurement_pub = (node.create_publisher(TetherState, MEASUREMENT_TOPIC,
                                                      hot_qos(qos_for_topic(MEASUREMENT_TOPIC), depth))
                                if self.sensor is not None else None)
        self._measurement_encoder = None
        self.clock_pub = node.create_publisher(Clock, CLOCK_TOPIC, hot_qos(qos_for_topic(CLOCK_TOPIC), depth))
        self.events_pub = node.create_publisher(Event, EVENTS_TOPIC, to_rclpy(qos_for_topic(EVENTS_TOPIC)))
        # a deep reader history: commands dropped by admission still occupy it until taken, and
        # a flood from another publisher overflowed the contract's 100 and pushed out the
        # controller's command (a fallback step, measured with a rogue answering every state)
        self.cmd_sub = node.create_subscription(ActuatorCommand, COMMAND_TOPIC, self._on_command,
                                                hot_qos(qos_for_topic(COMMAND_TOPIC), depth),
                                                raw=True)
        self.events_sub = node.create_subscription(Event, EVENTS_TOPIC, self._on_event,
                                                   to_rclpy(qos_for_topic(EVENTS_TOPIC)))
        self.loop = HotLoop(node, [(self.cmd_sub, self._on_command, True)], executor)
        # states and clock go out as CDR bytes (see tether_msgs_py.cdr: no message objects)
        self._state_encoder = None
        self.clock_bytes = b""
        self.events_published = 0
        self.ignored_commands = 0  # commands received while the scenario has no controller
        self._warm_up()

    def _warm_up(self) -> None:
        """Compile the integrator now, while the peers are still being discovered.

        The numba kernels take the model's rhs as an argument, and that specialization is not
        found in numba's on-disk cache by a new process: the first advance() compiles for
        seconds, which would otherwise stall step 0 (and count as run time).
        """
        try:
            with stop_signals_held():  # numba compiles here
                scratch = self.scenario.build_plant(self.model)
                scratch.snapshot()
                scratch.advance(np.zeros(len(self.model.input_names)))
        except Exception:  # a scenario the zero input does not suit: compile on the first step
            pass

    # ---- commands (the policy decides; the node only waits and decodes) -------------------
    def _on_command(self, data: bytes, info) -> None:
        # `info` has no default: rclpy passes the message info (the publisher's gid) only to a
        # callback that cannot be called with the message alone (the executor path, too)
        if not self.controlled:
            self._ignore_command()
            return
        try:
            step, run_id, names, values = decode_command(data)
        except CdrError:
            self.policy.offer(None)
            return
        admission = self.admission
        if not admission.admit(run_id, self.publishers.node_of(info)):
            self._publish_gate_events(self.plant.step, self.plant.t, admission.pending_events)
            admission.pending_events.clear()
            return
        self.policy.offer((step, names, values))

    def _on_event(self, msg) -> None:
        """The start-up handshake: a peer says which run it serves (tether_base.run_identity)."""
        if msg.kind == PEER_READY and msg.run_id == self.run_id:
            self.ready_peers.add(msg.source)

    def _ignore_command(self) -> None:
        """A command while the scenario names no controller: say so once (it is not integrated)."""
        self.ignored_commands += 1
        if self.ignored_commands == 1:
            detail = ("a command arrived but the scenario has no controller: the sim integrates "
                      "zero inputs and ignores /tether/command (choose `controller: {name: "
                      "external, node: <your node>}` or `tethersim run --controller-node`)")
            self._log(f"warning: {detail}")
            self.publish_event(self.plant.step, self.plant.t, "ignored_command", detail)

    def _await_command(self, k: int, timeout_s: float) -> None:
        """Lock-step: wait (wall clock) until the command answering step k is in, or timeout_s."""
        policy, loop = self.policy, self.loop
        policy.expect(k)
        loop.take_all()
        if policy.has_command or not policy.worth_waiting():
            return
        deadline = time.monotonic() + timeout_s
        while not policy.has_command:
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                policy.timed_out()
                return
            loop.wait(remaining if remaining < 0.05 else 0.05)

    # ---- publishing ----------------------------------------------------------------------
    def _encode_state(self, s) -> bytes:
        """TetherState bytes of a snapshot (and the /clock bytes of its stamp)."""
        sec, nanosec = divmod(time_to_ns(s.time_s), 1_000_000_000)
        self.clock_bytes = encode_clock(sec, nanosec)
        enc = self._state_encoder
        if enc is None:
            enc = self._state_encoder = StateEncoder(s)
        try:
            return enc.encode(s, sec, nanosec)
        except struct.error:  # the model changed its array sizes: new layout
            self._state_encoder = None
            return self._encode_state(s)

    def _publish_measurement(self, snap) -> None:
        """Measurement k (tether_sim.core.measurement) with state k's stamp."""
        m = self.sensor.measure(snap)
        sec, nanosec = divmod(time_to_ns(m.time_s), 1_000_000_000)
        if self._measurement_encoder is None:
            self._measurement_encoder = StateEncoder(m)
        self.measurement_pub.publish(self._measurement_encoder.encode(m, sec, nanosec))

    def publish_event(self, step: int, time_s: float, kind: str, detail: str,
                      names=(), values=()) -> None:
        from tether_msgs_py.convert import dict_to_msg, event_to_dict

        msg = dict_to_msg(self._Event(), event_to_dict(step, time_s, kind, SIM_NODE, detail,
                                                       names, values))
        msg.run_id = self.run_id
        self.events_pub.publish(msg)
        self.events_published += 1

    def _publish_gate_events(self, step: int, time_s: float, events) -> None:
        for ev in events:
            self.publish_event(step, time_s, ev.kind, ev.detail, ev.value_names, ev.values)

    # ---- start-up ------------------------------------------------------------------------
    def _startup_missing(self) -> list[str]:
        node = self.node
        missing = [f"no peer_ready of run {self.run_id} from node '{name}'"
                   for name in self.required_ready if name not in self.ready_peers]
        subscribers = {i.node_name for i in node.get_subscriptions_info_by_topic(STATE_TOPIC)}
        matched = self.state_pub.get_subscription_count()
        topics = STATE_TOPIC
        if self.measurement_pub is not None:  # an estimator takes measurements instead
            subscribers |= {i.node_name for i in node.get_subscriptions_info_by_topic(MEASUREMENT_TOPIC)}
            matched += self.measurement_pub.get_subscription_count()
            topics = f"{STATE_TOPIC} or {MEASUREMENT_TOPIC}"
        for name in self.required_subscribers:
            if name not in subscribers:
                missing.append(f"no subscriber on {topics} from node '{name}'")
        if not missing and matched < len(self.required_subscribers):
            missing.append(f"{topics}: {matched} of {len(self.required_subscribers)} "
                           "subscriptions matched")
        if self.lockstep and self.controlled:
            publishers = {i.node_name for i in node.get_publishers_info_by_topic(COMMAND_TOPIC)}
            if self.controller_node and self.controller_node not in publishers:
                missing.append(f"no publisher on {COMMAND_TOPIC} from node '{self.controller_node}'")
            elif self.cmd_sub.get_publisher_count() < 1:
                missing.append(f"no publisher on {COMMAND_TOPIC} matched")
        return missing

    def wait_for_peers(self) -> None:
        """Block until the peers are matched; StartupTimeout names what did not appear."""
        timeout_s = self.scenario.run.startup_timeout_s
        deadline = time.monotonic() + timeout_s
        self.publish_event(0, self.plant.t, RUN_WAITING, f"run {self.run_id} waits for "
                           f"{sorted(set(self.required_ready) | set(self.required_subscribers))}")
        while True:
            missing = self._startup_missing()
            if not missing:
                break
            if time.monotonic() > deadline:
                seen = sorted(set(self.node.get_node_names()) - {self.node.get_name()})
                raise StartupTimeout(
                    f"start-up timeout after {timeout_s:g} s (startup_timeout_s): "
                    + "; ".join(missing) + f". Nodes seen: {seen}")
            self.executor.spin_once(timeout_sec=0.05)
        settle_end = time.monotonic() + self.params["startup_settle_s"]
        while time.monotonic() < settle_end:
            self.executor.spin_once(timeout_sec=max(0.0, min(0.05, settle_end - time.monotonic())))
        self.publishers.refresh()  # the controller's publisher is in the graph by now
        self.loop.take_all()  # nothing is expected yet; anything here is stale
        self.policy.discard_pending()

    # ---- the run -------------------------------------------------------------------------
    def run(self) -> int:
        plant, gate, model = self.plant, self.gate, self.model
        run = self.scenario.run
        total = self.n_steps
        timeout_s = run.command_timeout_s
        zeros = [0.0] * len(model.input_names)
        input_names = list(model.input_names)
        pace_s = (run.control_period_s / run.real_time_factor
                  if (not self.lockstep and run.real_time_factor > 0) else 0.0)
        progress_s = self.params["progress_period_s"]
        state_pub, clock_pub = self.state_pub, self.clock_pub  # both publish raw CDR bytes
        aborted = False
        sim_error = None
        policy = self.policy
        self._log(f"start: {total} steps of {run.control_period_s:g} s, {run.mode}, "
                  f"fallback {run.fallback}, waiting for {self.required_subscribers}")
        for ev in plant.initial_events:
            self.publish_event(0, ev.time_s, ev.kind, ev.detail, ev.value_names, ev.values)
        self.publish_event(0, plant.t, STARTED, f"{total} steps of {run.control_period_s:g} s, "
                           f"{run.mode}", ("n_steps", "control_period_s"),
                           (float(total), float(run.control_period_s)))
        started = time.monotonic()
        next_progress = started + progress_s if progress_s > 0 else math.inf
        for k in range(total + 1):
            snap = plant.snapshot()
            state_bytes = self._encode_state(snap)
            if pace_s:
                self._sleep_until(started + k * pace_s)
            clock_pub.publish(self.clock_bytes)
            if self.sensor is not None:  # first: with output feedback the controller waits on it
                self._publish_measurement(snap)
            state_pub.publish(state_bytes)
            if not self.controlled:
                self.loop.take_all()  # only to notice (and report) commands nobody asked for
                decision = gate.accept(input_names, zeros)  # uncontrolled, as in-process
            elif self.lockstep:
                self._await_command(k, timeout_s)
                decision = policy.decide(k)
            else:
                self.loop.take_all()
                decision = policy.decide_free_run(time.monotonic(), started)
            if decision.events:
                self._publish_gate_events(snap.step, snap.time_s, decision.events)
            if k == total:
                break  # the final state's command is recorded but never integrated
            if decision.u is None:
                aborted = True
                break
            try:
                events = plant.advance(decision.u)
            except SimulationError as exc:
                sim_error = exc
                break
            for ev in events:
                self.publish_event(plant.step, ev.time_s, ev.kind, ev.detail, ev.value_names, ev.values)
            if plant.stopped is not None:  # the model ended the run (e.g. the trolley's travel limit)
                aborted = True
                break
            if (k & 255) == 0 and time.monotonic() >= next_progress:
                next_progress = time.monotonic() + progress_s
                self._progress(k, total, started, snap.time_s)
        wall_s = time.monotonic() - started
        return self._finish(aborted, sim_error, wall_s)

    def _sleep_until(self, wall_target: float) -> None:
        while True:
            remaining = wall_target - time.monotonic()
            if remaining <= 0:
                return
            self.loop.wait(min(remaining, 0.05))

    def _finish(self, aborted: bool, sim_error, wall_s: float) -> int:
        plant = self.plant
        steps = plant.step
        policy = self.policy
        dropped = self.admission.dropped
        names = ("steps", "wall_time_s", "fallback_steps", "stale_commands", "clipped_commands",
                 "rejected_commands", *(f"{kind}s" for kind in dropped))
        values = (float(steps), wall_s, float(policy.fallback_steps), float(policy.stale_commands),
                  float(self.gate.clipped_commands), float(self.gate.rejected_commands),
                  *(float(n) for n in dropped.values()))
        rate = steps / wall_s if wall_s > 0 else 0.0
        if sim_error is not None:
            kind, detail, code = "run_aborted", f"simulation error: {sim_error}", EXIT_ERROR
        elif aborted and plant.stopped is not None:
            kind, detail, code = "run_aborted", (f"{plant.stopped.kind} at step {steps}: "
                                                  f"{plant.stopped.detail}"), EXIT_ABORTED
        elif aborted:
            kind, detail, code = "run_aborted", (f"fallback policy abort at step {steps}: "
                                                  "no usable command"), EXIT_ABORTED
        else:
            kind, code = "run_complete", EXIT_OK
            detail = (f"{steps} control steps, {plant.total_steps} integrator steps, "
                      f"{wall_s:.3f} s wall ({rate:.0f} steps/s), {policy.fallback_steps} fallback "
                      f"step(s), {policy.stale_commands} stale, {self.gate.clipped_commands} "
                      f"clipped, {self.gate.rejected_commands} rejected, "
                      f"{sum(dropped.values())} dropped command(s) (other runs or publishers)")
        self.publish_event(steps, plant.t, kind, detail, names, values)
        self._log(f"{kind}: {detail}")
        self._linger()
        if sim_error is not None:
            sys.stderr.write(f"{self.node.get_name()}: error: {sim_error}\n")
        return code

    def _linger(self, limit_s: float | None = None) -> None:
        """Bounded wait until every subscriber acknowledged what was published."""
        from rclpy.duration import Duration

        deadline = time.monotonic() + (self.params["linger_s"] if limit_s is None else limit_s)
        for pub in (self.events_pub, self.state_pub, self.clock_pub, self.measurement_pub):
            if pub is None:
                continue
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not pub.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9))):
                self._log(f"linger: not every subscriber of {pub.topic_name} acknowledged")

    def _progress(self, k: int, total: int, started: float, time_s: float) -> None:
        """run_progress Event (the runner follows it) and a line for people."""
        elapsed = time.monotonic() - started
        rate = k / elapsed if elapsed > 0 else 0.0
        self.publish_event(k, time_s, PROGRESS, f"step {k}/{total}",
                           ("step", "n_steps", "steps_per_s", "fallback_steps"),
                           (float(k), float(total), rate, float(self.policy.fallback_steps)))
        self._log(f"step {k}/{total} ({100.0 * k / max(total, 1):.1f} %) {rate:.0f} steps/s, "
                  f"{self.policy.fallback_steps} fallback")

    def _log(self, text: str) -> None:
        sys.stderr.write(f"{self.node.get_name()}: {text}\n")
        sys.stderr.flush()

    def destroy(self) -> None:
        self.loop.destroy()


def _main() -> int:
    with node_session(NODE_NAME) as (node, executor):
        sim = SimNode(node, executor)
        try:
            try:
                sim.wait_for_peers()
            except StartupTimeout as exc:  # the runner learns why from the event, people from the log
                sim.publish_event(0, sim.plant.t, "run_aborted", f"start-up: {exc}",
                                  ("steps",), (0.0,))
                sim._linger(1.0)
                raise
            return sim.run()
        finally:
            sim.destroy()


def main() -> None:
    run_main(NODE_NAME, _main, hard_exit=True)


if __name__ == "__main__":
    main()
