"""The `sim` node: owns time, integrates the plant, publishes /clock and /tether/state.

Run:  python -m tether_sim.nodes.sim_node --ros-args -p run_spec:=runs/<run>/run_spec.json
      (or -p scenario_file:=my.yaml, resolved here as `tethersim run` resolves it; neither:
      the installed retrieval scenario; `ros2 run tether_sim sim_node` from an install).

One adapter of the core loop (tether_sim.core.lockstep): these ports publish each state (and
its measurement first, as an estimating controller waits on it) as CDR bytes, wait up to the
spec's `command_timeout_s` for the command answering it, and put events on /tether/events.
What happens to commands is the pure CommandPolicy's and CommandGate's; a command reaches the
policy only with this run's id and from the node the wiring names (CommandAdmission).

Start-up: step 0 is published only once every peer the wiring names said peer_ready for this
run and is matched on the topics, then `startup_settle_s` more; otherwise after
`startup_timeout_s` exit 2 with the missing peers named. At the end the node lingers
(bounded, `linger_s`) until every subscriber acknowledged the last messages. Exit codes:
tether_base.node.runtime (0 complete, 3 aborted, 4 simulation error). Protocol and
recovery rules: docs/protocol.md, docs/reliability.md.
"""

from __future__ import annotations

import struct
import sys
import time

import numpy as np

from tether_base.events import Event
from tether_base.model_description import model_description
from tether_base.node.runtime import (DEFAULT_HISTORY_DEPTH, EXIT_ABORTED, EXIT_ERROR, EXIT_OK,
                                      HISTORY_DEPTH_DESCRIPTION, HotLoop, NodeParameterError,
                                      StartupTimeout, declare, hot_qos, node_session, run_main,
                                      stop_signals_held)
from tether_base.node.spec import installed_scenario, run_spec_of
from tether_base.node.publisher_names import PublisherNames
from tether_base.run_identity import (PEER_READY, RUN_ID_PARAMETER, RUN_WAITING, check_run_id)
from tether_base.run_spec import RunSpec
from tether_base.wiring import SIM_NODE
from tether_msgs_py.cdr import (CdrError, StateEncoder, decode_command, decode_event_identity,
                                encode_clock)
from tether_msgs_py.convert import dict_to_msg, time_to_ns
from tether_msgs_py.qos import qos_for_topic, to_rclpy
from tether_msgs_py.topics import (CLOCK_TOPIC, COMMAND_TOPIC, EVENTS_TOPIC, MEASUREMENT_TOPIC,
                                   MODEL_TOPIC, STATE_TOPIC)
from tether_sim.core.command_admission import CommandAdmission
from tether_sim.core.command_gate import CommandGate
from tether_sim.core.command_policy import CommandPolicy
from tether_sim.core.end_counts import COMMANDS_FROM_NODE, UNDECODABLE_EVENTS
from tether_sim.core.lockstep import RUN_ABORTED, LoopSettings, run_lockstep
from tether_sim.core.measurement import Sensor
from tether_sim.core.plant import build_plant

__all__ = ["SimNode", "main", "NODE_NAME"]

NODE_NAME = SIM_NODE
_EXIT_CODES = {"": EXIT_OK, "fallback_abort": EXIT_ABORTED, "model_stop": EXIT_ABORTED,
               "controller_lost": EXIT_ABORTED, "controller_silent": EXIT_ABORTED,
               "simulation_error": EXIT_ERROR}


def _declare_parameters(node, spec: RunSpec) -> dict:
    """The node-level parameters (the run itself is the spec's)."""
    p = {}
    p["startup_timeout_s"] = declare(node, "startup_timeout_s", float(spec.run.startup_timeout_s),
                                     "s wall time to wait for the peers (default: the "
                                     "scenario's run.startup_timeout_s)", low=0.0)
    p["startup_settle_s"] = declare(node, "startup_settle_s", 0.25,
                                    "s wall time after the peers matched, before step 0",
                                    low=0.0, high=60.0)
    p["progress_period_s"] = declare(node, "progress_period_s", 1.0,
                                     "s wall time between progress lines on stderr; 0 = none",
                                     low=0.0)
    p["history_depth"] = declare(node, "history_depth", DEFAULT_HISTORY_DEPTH,
                                 HISTORY_DEPTH_DESCRIPTION, low=1, high=10_000_000)
    p["linger_s"] = declare(node, "linger_s", 10.0, "s wall time to wait at the end for the "
                            "subscribers to acknowledge the last messages", low=0.0, high=600.0)
    p[RUN_ID_PARAMETER] = declare(node, RUN_ID_PARAMETER, "", "this run's id, stamped on every "
                                  "state and event ('' = the spec's)")
    return p


def _run_id(node_name: str, value: str, spec: RunSpec) -> str:
    if not value:
        return spec.run_id
    try:
        return check_run_id(value)
    except ValueError as exc:
        raise NodeParameterError(node_name, RUN_ID_PARAMETER, value, str(exc)) from None


class SimNode:
    """The simulator node around a Plant and a CommandGate (see the module docstring)."""

    def __init__(self, node, executor):
        from rosgraph_msgs.msg import Clock
        from tether_msgs.msg import (ActuatorCommand, Event as EventMsg, ModelDescription,
                                     TetherState)

        self.node = node
        self.executor = executor
        self.spec = spec = run_spec_of(node, default_scenario=installed_scenario)
        p = self.params = _declare_parameters(node, spec)
        if node.get_parameter("use_sim_time").value:
            node.get_logger().warning("use_sim_time is ignored by the sim: it owns time")
        run = spec.run
        self.run_id = _run_id(node.get_name(), p[RUN_ID_PARAMETER], spec)
        self.model = spec.build_model()
        self.plant = build_plant(spec, self.model, run_id=self.run_id)
        self.gate = CommandGate(self.model.input_names, run.fallback,
                                limits=self.model.input_limits(), bounds=run.command_bounds)
        self.lockstep = run.mode == "lockstep"
        self.policy = CommandPolicy(self.gate, self.lockstep, run.command_timeout_s)
        self.controlled = spec.controller_name is not None
        wiring = spec.wiring
        self.controller_node = wiring.command_node
        self.required_subscribers = list(wiring.state_subscribers)
        self.required_ready = list(wiring.ready_peers)
        self.ready_peers: set[str] = set()  # nodes whose peer_ready of this run arrived
        self.admission = CommandAdmission(self.run_id, self.controller_node)
        self.publishers = PublisherNames(node, COMMAND_TOPIC)
        self._Event = EventMsg
        depth = p["history_depth"]
        self.state_pub = node.create_publisher(TetherState, STATE_TOPIC,
                                               hot_qos(qos_for_topic(STATE_TOPIC), depth))
        # output feedback: the scenario's sensors, measurement k published just before state k
        self.sensor = (Sensor(spec.measurement, self.model.coordinate_names)
                       if spec.measurement is not None else None)
        self.measurement_pub = (
            node.create_publisher(TetherState, MEASUREMENT_TOPIC,
                                  hot_qos(qos_for_topic(MEASUREMENT_TOPIC), depth))
            if self.sensor is not None else None)
        self._measurement_encoder = None
        self.clock_pub = node.create_publisher(Clock, CLOCK_TOPIC,
                                               hot_qos(qos_for_topic(CLOCK_TOPIC), depth))
        self.events_pub = node.create_publisher(EventMsg, EVENTS_TOPIC,
                                               to_rclpy(qos_for_topic(EVENTS_TOPIC)))
        # latched: a controller that starts late, and the recorder, still get it
        self.model_pub = node.create_publisher(ModelDescription, MODEL_TOPIC,
                                               to_rclpy(qos_for_topic(MODEL_TOPIC)))
        self._ModelDescription = ModelDescription
        # a deep reader history: commands dropped by admission still occupy it until taken, and
        # a flood from another publisher overflowed the contract's 100 and pushed out the
        # controller's command (a fallback step, measured with a rogue answering every state)
        self.cmd_sub = node.create_subscription(ActuatorCommand, COMMAND_TOPIC, self._on_command,
                                                hot_qos(qos_for_topic(COMMAND_TOPIC), depth),
                                                raw=True)
        # raw and deep, taken by a loop of their own while the sim waits for its peers: a flood
        # on /tether/events from another process (6,000 a second, measured) outran the
        # executor's one callback per spin and pushed the peers' peer_ready out of a history
        # of 100, so the run never started
        self.events_sub = node.create_subscription(EventMsg, EVENTS_TOPIC, self._on_event,
                                                   hot_qos(qos_for_topic(EVENTS_TOPIC), depth),
                                                   raw=True)
        self.loop = HotLoop(node, [(self.cmd_sub, self._on_command, True)], executor)
        self.startup_loop = HotLoop(node, [(self.events_sub, self._on_event, False)], executor)
        # this node's counts for the end event: messages of other topics dropped (bytes on
        # /tether/events that are no Event) and, per node name from the graph, the commands
        # admitted (commands_from_node:<name>): who answered, not what a command says it is
        self.end_counts = {UNDECODABLE_EVENTS: 0}
        # states and clock go out as CDR bytes (see tether_msgs_py.cdr: no message objects)
        self._state_encoder = None
        self.clock_bytes = b""
        self.events_published = 0
        self.ignored_commands = 0  # commands received while the scenario has no controller
        self._warm_up()

    def _warm_up(self) -> None:
        """Compile the integrator now, while the peers are still being discovered.

        The integrator takes the model's rhs as an argument, a specialization numba's on-disk
        cache cannot hold: the first advance() compiles, which would otherwise stall step 0.
        """
        try:
            with stop_signals_held():  # numba compiles here
                scratch = build_plant(self.spec, self.model)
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
        publisher = self.publishers.node_of(info)
        if not admission.admit(run_id, publisher):
            for ev in admission.pending_events:
                self.emit(self.plant.step, self.plant.t, ev)
            admission.pending_events.clear()
            return
        key = f"{COMMANDS_FROM_NODE}{publisher or '(unknown)'}"
        self.end_counts[key] = self.end_counts.get(key, 0) + 1
        self.policy.offer((step, names, values))

    def _on_event(self, data: bytes) -> None:
        """The start-up handshake: a peer says which run it serves (tether_base.run_identity).
        Bytes that are no Event are dropped and counted (said once)."""
        try:
            run_id, kind, source = decode_event_identity(data)
        except CdrError:
            self.end_counts[UNDECODABLE_EVENTS] += 1
            if self.end_counts[UNDECODABLE_EVENTS] == 1:
                self._log(f"warning: bytes on {EVENTS_TOPIC} that are no Event dropped "
                          "(said once; counted at the end)")
            return
        if kind == PEER_READY and run_id == self.run_id:
            self.ready_peers.add(source)

    def _ignore_command(self) -> None:
        """A command while the scenario names no controller: say so once (it is not integrated)."""
        self.ignored_commands += 1
        if self.ignored_commands == 1:
            detail = ("a command arrived but the scenario has no controller: the sim integrates "
                      "zero inputs and ignores /tether/command (choose `controller: {name: "
                      "external, node: <your node>}` or `tethersim run --controller-node`)")
            self._log(f"warning: {detail}")
            self.emit(self.plant.step, self.plant.t, Event("ignored_command", detail))

    def await_command(self, k: int) -> None:
        """Lock-step (a loop port): wait (wall clock) until the command answering step k is
        in, or the spec's command_timeout_s."""
        policy, loop = self.policy, self.loop
        timeout_s = self.spec.run.command_timeout_s
        loop.take_all()
        if policy.has_command:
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

    def emit(self, step: int, time_s: float, event: Event) -> None:
        """An Event of the sim on /tether/events (a loop port)."""
        from tether_msgs_py.convert import event_to_dict

        msg = dict_to_msg(self._Event(), event_to_dict(step, time_s, event.kind, SIM_NODE,
                                                       event.detail, event.value_names,
                                                       event.values))
        msg.run_id = self.run_id
        self.events_pub.publish(msg)
        self.events_published += 1
        if event.kind == "run_progress":
            self._log(f"{event.detail} ({event.values[2]:.0f} steps/s, "
                      f"{event.values[3]:.0f} fallback)")

    # ---- start-up ------------------------------------------------------------------------
    def _startup_missing(self) -> list[str]:
        node = self.node
        missing = [f"no peer_ready of run {self.run_id} from node '{name}'"
                   for name in self.required_ready if name not in self.ready_peers]
        subscribers = {i.node_name for i in node.get_subscriptions_info_by_topic(STATE_TOPIC)}
        matched = self.state_pub.get_subscription_count()
        topics = STATE_TOPIC
        if self.measurement_pub is not None:  # an estimator takes measurements instead
            subscribers |= {i.node_name
                            for i in node.get_subscriptions_info_by_topic(MEASUREMENT_TOPIC)}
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
                missing.append(f"no publisher on {COMMAND_TOPIC} from node "
                               f"'{self.controller_node}'")
            elif self.cmd_sub.get_publisher_count() < 1:
                missing.append(f"no publisher on {COMMAND_TOPIC} matched")
        return missing

    def wait_for_peers(self) -> None:
        """Block until the peers are matched; StartupTimeout names what did not appear."""
        timeout_s = self.params["startup_timeout_s"]
        deadline = time.monotonic() + timeout_s
        peers = sorted(set(self.required_ready) | set(self.required_subscribers))
        self._log(f"waiting up to {timeout_s:g} s (parameter startup_timeout_s) for {peers} "
                  f"to serve run {self.run_id}")
        self.publish_model_description()
        self.emit(0, self.plant.t, Event(RUN_WAITING, f"run {self.run_id} waits for {peers}"))
        while True:
            missing = self._startup_missing()
            if not missing:
                break
            if time.monotonic() > deadline:
                seen = sorted(set(self.node.get_node_names()) - {self.node.get_name()})
                raise StartupTimeout(
                    f"start-up timeout after {timeout_s:g} s (startup_timeout_s): "
                    + "; ".join(missing) + f". Nodes seen: {seen}")
            self.startup_loop.wait(0.05)
        settle_end = time.monotonic() + self.params["startup_settle_s"]
        while time.monotonic() < settle_end:
            self.startup_loop.wait(max(0.0, min(0.05, settle_end - time.monotonic())))
        self.publishers.refresh()  # the controller's publisher is in the graph by now
        self.loop.take_all()  # nothing is expected yet; anything here is stale
        self.policy.discard_pending()
        for key in [k for k in self.end_counts if k.startswith(COMMANDS_FROM_NODE)]:
            del self.end_counts[key]  # answers to no state of this run

    def publish_model_description(self) -> None:
        """/tether/model, once: coordinates and units, input limits, the operating point."""
        sec, nanosec = divmod(time_to_ns(self.plant.t), 1_000_000_000)
        self.model_pub.publish(dict_to_msg(self._ModelDescription(), model_description(
            self.model, self.run_id, sec, nanosec)))

    # ---- the run: the core loop through this node's ports ------------------------------
    def publish_state(self, snap) -> None:
        state_bytes = self._encode_state(snap)
        self.clock_pub.publish(self.clock_bytes)
        if self.sensor is not None:  # first: with output feedback the controller waits on it
            self._publish_measurement(snap)
        self.state_pub.publish(state_bytes)

    def poll(self) -> None:
        self.loop.take_all()

    def controller_gone(self) -> str:
        """A loop port: '' while the controller node still publishes commands in the graph.
        A node that exits leaves at once; one killed leaves when the middleware's lease of its
        participant runs out (the timeouts until then are counted)."""
        if self.controller_node:
            names = {i.node_name for i in self.node.get_publishers_info_by_topic(COMMAND_TOPIC)}
            if self.controller_node in names:
                return ""
            return (f"node '{self.controller_node}' no longer publishes {COMMAND_TOPIC} "
                    "(it left the graph)")
        if self.cmd_sub.get_publisher_count() > 0:
            return ""
        return f"no node publishes {COMMAND_TOPIC} any more"

    def now_s(self) -> float:
        return time.monotonic()

    def sleep_until(self, wall_target: float) -> None:
        while True:
            remaining = wall_target - time.monotonic()
            if remaining <= 0:
                return
            self.loop.wait(min(remaining, 0.05))

    def run(self) -> int:
        run = self.spec.run
        self._log(f"start: {run.n_steps} steps of {run.control_period_s:g} s, {run.mode}, "
                  f"fallback {run.fallback}, waiting for {self.required_subscribers}")
        settings = LoopSettings(n_steps=run.n_steps, control_period_s=run.control_period_s,
                                mode=run.mode, real_time_factor=run.real_time_factor,
                                controlled=self.controlled,
                                progress_period_s=self.params["progress_period_s"],
                                controller=(f"node '{self.controller_node}'"
                                            if self.controller_node else
                                            f"the publishers of {COMMAND_TOPIC}"))
        outcome = run_lockstep(self.plant, self.gate, self.policy, settings, self,
                               self.admission.dropped, self.end_counts)
        self._log(f"{outcome.kind}: {outcome.detail}")
        self._linger()
        if outcome.error is not None:
            sys.stderr.write(f"{self.node.get_name()}: error: {outcome.error}\n")
        return _EXIT_CODES[outcome.reason]

    def _linger(self, limit_s: float | None = None) -> None:
        """Bounded wait until every subscriber acknowledged what was published."""
        from rclpy.duration import Duration

        deadline = time.monotonic() + (self.params["linger_s"] if limit_s is None else limit_s)
        for pub in (self.events_pub, self.model_pub, self.state_pub, self.clock_pub,
                    self.measurement_pub):
            if pub is None:
                continue
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not pub.wait_for_all_acked(
                    Duration(nanoseconds=int(remaining * 1e9))):
                self._log(f"linger: not every subscriber of {pub.topic_name} acknowledged")

    def _log(self, text: str) -> None:
        sys.stderr.write(f"{self.node.get_name()}: {text}\n")
        sys.stderr.flush()

    def destroy(self) -> None:
        self.loop.destroy()
        self.startup_loop.destroy()


def _main() -> int:
    with node_session(NODE_NAME) as (node, executor):
        sim = SimNode(node, executor)
        try:
            try:
                sim.wait_for_peers()
            except StartupTimeout as exc:
                # the runner learns why from the event, people from the log
                sim.emit(0, sim.plant.t, Event(RUN_ABORTED, f"start-up: {exc}", ("steps",),
                                               (0.0,)))
                sim._linger(1.0)
                raise
            return sim.run()
        finally:
            sim.destroy()


def main() -> None:
    run_main(NODE_NAME, _main, hard_exit=True)


if __name__ == "__main__":
    main()
