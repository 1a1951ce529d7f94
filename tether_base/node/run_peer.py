"""A peer node's side of a run (tether_base.run_identity: the ids and the handshake's words)."""

from __future__ import annotations

import time

from tether_base.node.parameters import NodeParameterError, declare
from tether_base.node.publisher_names import participant_of
from tether_base.run_identity import (NODE_ERROR, PEER_READY, RUN_END_KINDS, RUN_ID_PARAMETER,
                                      RUN_WAITING, RunMembership, check_run_id, outputs_matched)
from tether_msgs_py.cdr import CdrError, decode_event_identity

__all__ = ["RunPeer"]


class RunPeer:
    """A peer node's side of a run: its RunMembership (the `run_id` parameter), the
    peer_ready answer of the handshake, and when the run is over.

    `done()` is true `grace_s` after the sim's run_complete or run_aborted *of the served run*,
    or `lost_s` after the sim node (seen once) stopped publishing /tether/state in the graph (a
    sim killed without an end event), looked at every `check_period_s`; the events are taken
    on every `done()` call, so a flood on /tether/events cannot hide the end. So a node whose
    runner is gone cannot sit in the domain and serve the next run. Create it after the node's own
    subscriptions, so that peer_ready means "I am listening"; with `outputs` (publishers) it
    also means "what I publish reaches my consumers": peer_ready waits for `outputs_matched`,
    looked at on every `done()` call (at most `output_patience_s` for the last ones), counting
    at least `expected_readers` (the wiring's readers of each output) as shown.
    """

    def __init__(self, node, grace_s: float = 0.5, lost_s: float = 3.0,
                 check_period_s: float = 0.5, sim_node: str = "sim", state_source: str = "",
                 outputs=(), output_patience_s: float = 10.0, executor=None,
                 expected_readers=()):
        from tether_base.node.hot_loop import DEFAULT_HISTORY_DEPTH, HotLoop, hot_qos
        from tether_msgs.msg import Event
        from tether_msgs_py.convert import dict_to_msg, event_to_dict
        from tether_msgs_py.qos import EVENTS_QOS, to_rclpy
        from tether_msgs_py.topics import EVENTS_TOPIC, STATE_TOPIC

        self._node, self._time = node, time.monotonic
        self._Event, self._dict_to_msg, self._event_to_dict = Event, dict_to_msg, event_to_dict
        self.grace_s, self.lost_s, self.check_period_s = grace_s, lost_s, check_period_s
        self.sim_node, self.state_topic = sim_node, STATE_TOPIC
        # the node whose states this peer takes: the sim, or an upstream node of the run (an
        # estimator's /tether/estimate), known by the participant of its peer_ready
        self.state_source = state_source or sim_node
        self.end_at = None
        self.end_kind = ""
        self.reason = ""
        self._seen_at = None  # when the sim was last in the graph as a state publisher
        self._next_check = 0.0
        self._outputs = tuple(outputs)
        # per output, the readers the run's wiring has: the graph may not show them all yet
        # (the recorder's reader discovered after the sim's: its first commands were lost)
        self._expected = tuple(expected_readers) + (0,) * (len(self._outputs)
                                                           - len(tuple(expected_readers)))
        self.output_patience_s = output_patience_s
        self._ready_pending: str | None = None  # the run joined, peer_ready not said yet
        self._joined_at = 0.0
        run_id = declare(node, RUN_ID_PARAMETER, "", "the run to serve (the runner sets it); "
                         "'' = the first run heard of (the sim's run_waiting or first state)")
        if run_id:
            try:
                check_run_id(run_id)
            except ValueError as exc:
                raise NodeParameterError(node.get_name(), RUN_ID_PARAMETER, run_id,
                                         str(exc)) from None
        self._pub = node.create_publisher(Event, EVENTS_TOPIC, to_rclpy(EVENTS_QOS))
        # raw, deep and taken on every done(): a flood on /tether/events from another process
        # outran the executor's one callback per spin and pushed the sim's end event out of a
        # history of 100, so the node never heard that its run was over
        self._sub = node.create_subscription(Event, EVENTS_TOPIC, self._on_event,
                                             hot_qos(EVENTS_QOS, DEFAULT_HISTORY_DEPTH), raw=True)
        self._events = HotLoop(node, [(self._sub, self._on_event, True)], executor)
        self.undecodable_events = 0
        self.sim_participant: bytes | None = None  # GUID prefix of the served run's sim
        self.source_participant: bytes | None = None  # of state_source, when not the sim
        self.foreign_states = 0
        self.membership = RunMembership(run_id, on_join=self._join)

    @property
    def run_id(self) -> str | None:
        return self.membership.run_id

    def from_sim(self, info) -> bool:
        """True if a /tether/state message (its rclpy message info) comes from the served run's sim:
        the participant that published its run_waiting Event (or, if a state comes first, the first
        state's); with a `state_source` other than the sim, from that node's participant (of its
        peer_ready, or the first state's). A state from another participant, even with the run's id,
        is refused (counted in `foreign_states`, said once on the node's log): a process that copied
        the id cannot feed the controller states of its own."""
        publisher = participant_of(info)
        if publisher is None:  # no publisher id from this middleware: cannot tell
            return True
        if self.state_source == self.sim_node:
            if self.sim_participant is None:
                self.sim_participant = publisher
            expected = self.sim_participant
        else:
            if self.source_participant is None:
                self.source_participant = publisher
            expected = self.source_participant
        if publisher == expected:
            return True
        self.foreign_states += 1
        if self.foreign_states == 1:
            self._node.get_logger().warning(
                f"a state not from node '{self.state_source}' ignored (said once)")
        return False

    def accepts(self, run_id: str) -> bool:
        """True for a message of the served run (see RunMembership.accepts)."""
        return self.membership.accepts(run_id)

    def _join(self, run_id: str) -> None:
        self._ready_pending, self._joined_at = run_id, self._time()
        self._say_ready_when_matched()

    def _say_ready_when_matched(self) -> None:
        if self._ready_pending is None:
            return
        counts = [(pub.get_subscription_count(),
                   max(self._node.count_subscribers(pub.topic_name), expected))
                  for pub, expected in zip(self._outputs, self._expected)]
        if outputs_matched(counts, self._time() - self._joined_at, self.output_patience_s):
            self._say_ready(self._ready_pending)
            self._ready_pending = None

    def _say_ready(self, run_id: str) -> None:
        msg = self._dict_to_msg(self._Event(), self._event_to_dict(
            0, 0.0, PEER_READY, self._node.get_name(), f"serving run {run_id}"))
        msg.run_id = run_id
        self._pub.publish(msg)

    def report_error(self, detail: str, linger_s: float = 1.0) -> None:
        """A node_error Event of the served run (the runner shows it and files it with the
        run): for a failure whose log file may not be writable, such as a full disk. Waits up
        to `linger_s` for the subscribers to acknowledge it."""
        from rclpy.duration import Duration

        msg = self._dict_to_msg(self._Event(), self._event_to_dict(
            0, 0.0, NODE_ERROR, self._node.get_name(), detail))
        msg.run_id = self.membership.run_id or ""
        self._pub.publish(msg)
        self._pub.wait_for_all_acked(Duration(nanoseconds=int(linger_s * 1e9)))

    def _on_event(self, data: bytes, info) -> None:
        try:
            run_id, kind, source = decode_event_identity(data)
        except CdrError:  # from anyone: dropped, counted, said once
            self.undecodable_events += 1
            if self.undecodable_events == 1:
                self._node.get_logger().warning(
                    "bytes on /tether/events that are no Event dropped (said once)")
            return
        if (kind == PEER_READY and source == self.state_source != self.sim_node
                and run_id and run_id == self.membership.run_id
                and self.source_participant is None):
            self.source_participant = participant_of(info)
        if source != self.sim_node:
            return
        if kind == RUN_WAITING:
            if self.membership.adopt(run_id) and self.sim_participant is None:
                self.sim_participant = participant_of(info)
        elif (kind in RUN_END_KINDS and self.end_at is None
              and run_id and run_id == self.membership.run_id):
            self.end_at = self._time()
            self.end_kind = kind
            self.reason = f"the sim's {kind}"

    def done(self) -> bool:
        self._events.take_all()
        self._say_ready_when_matched()
        now = self._time()
        if self.end_at is not None and now - self.end_at >= self.grace_s:
            return True
        if now < self._next_check:
            return False
        self._next_check = now + self.check_period_s
        # the sim by name: another process publishing on the topic (garbage, another run)
        # must not keep this node alive once the sim has left
        if self.sim_node in {i.node_name for i in
                                 self._node.get_publishers_info_by_topic(self.state_topic)}:
            self._seen_at = now
        elif self._seen_at is not None and now - self._seen_at >= self.lost_s:
            self.reason = (f"node '{self.sim_node}' has not published {self.state_topic} "
                           f"for {self.lost_s:g} s")
            return True
        return False

    def destroy(self) -> None:
        self._events.destroy()
