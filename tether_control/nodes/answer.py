"""What every controller node does with a state: decode it, ask the pure controller, publish.

Shared by lyapunov_controller and lqr_controller so both answer a state the same way: the
command for state k carries step k and the state's stamp, time_s is that stamp, controller
events go to /tether/events with the state's time, and a state that cannot be answered is
logged and left without a command (the sim's fallback then acts).
"""

from __future__ import annotations

import numpy as np

from tether_base.controller import ORBIT_RATE_OUTPUT, Observation
from tether_base.node.runtime import PeerNode
from tether_msgs_py.cdr import CdrError, StateEncoder, decode_measurement, decode_state_inputs
from tether_msgs_py.convert import dict_to_msg, event_to_dict

__all__ = ["StateAnswerer", "EstimateOut", "decode_measurement_observation", "ORBIT_RATE_OUTPUT"]


def decode_measurement_observation(data: bytes) -> tuple[int, int, str, Observation]:
    """(sec, nanosec, run_id, Observation) of /tether/measurement bytes, with the measured
    coordinate names and the applied inputs an estimator predicts with (CdrError if not
    decodable)."""
    (sec, nanosec, step, run_id, names, q, q_dot, output_names, outputs,
     applied) = decode_measurement(data)
    return sec, nanosec, run_id, Observation(
        step, (sec * 1_000_000_000 + nanosec) / 1e9, np.asarray(q), np.asarray(q_dot),
        tuple(output_names), np.asarray(outputs), tuple(names), np.asarray(applied, float))


class EstimateOut:
    """What an estimating node publishes on /tether/estimate: each estimate (an Observation of
    the whole state) as TetherState bytes (tether_base.model.estimate_snapshot) with the stamp
    of the measurement it used."""

    def __init__(self, publisher, model_name: str, input_names):
        self.publisher, self.model_name, self.input_names = (publisher, model_name,
                                                             tuple(input_names))
        self._encoder = None

    def publish(self, estimate: Observation, sec: int, nanosec: int, run_id: str) -> None:
        from tether_base.model import estimate_snapshot

        snap = estimate_snapshot(estimate, self.model_name, self.input_names, run_id)
        if self._encoder is None:
            self._encoder = StateEncoder(snap)
        self.publisher.publish(self._encoder.encode(snap, sec, nanosec))


class StateAnswerer(PeerNode):
    """Mixin: the node sets node, controller, encoder, command_pub, events_pub, _Event and
    source_name before states arrive, then subscribes `on_state` (raw CDR bytes).
    `run` (tether_base.node.run_peer.RunPeer) is set by run_controller_node: states of other
    runs are not answered, and the command and events carry the state's run_id.
    A node whose controller estimates from the sim's measurements sets `estimate_out` (an
    EstimateOut): it then takes measurements and publishes each estimate after the command."""

    _output_names = None
    states_handled = 0
    undecodable_states = 0  # bytes on the state topic that are no TetherState, dropped
    estimate_out: EstimateOut | None = None

    @property
    def output_publisher(self):
        return self.command_pub  # peer_ready once the commands reach their readers

    _queued = None  # the newest accepted state not answered yet (a decoded tuple)
    skipped_states = 0  # older states of the run left unanswered: the controller fell behind

    def on_state(self, data: bytes, info) -> None:
        """A state from the hot loop or the executor (`info`: the middleware's message info,
        whose publisher id must be the sim's: a state from anyone else is not answered).
        Accepted states wait in a queue of one, answered by `after_messages`: a controller that
        fell behind (paused, slow) answers the newest state the loop took and skips the older
        ones, whose steps the lock-step sim has given up on. A node that estimates answers
        every measurement in order (its filter needs each)."""
        decoded = self._accepted(data, info)
        if decoded is None:
            return
        if self.estimate_out is not None:
            self._answer(*decoded)
            return
        if self._queued is not None:
            self.skipped_states += 1
            if self.skipped_states == 1:
                self.node.get_logger().warning(
                    f"fell behind: state {self._queued[2]} skipped for a newer one (said once; "
                    "only the newest queued state is answered)")
        self._queued = decoded

    def after_messages(self) -> None:
        if self._queued is not None:
            decoded, self._queued = self._queued, None
            self._answer(*decoded)

    def _accepted(self, data: bytes, info):
        """The state's decoded fields if it is the served run's, from its sim; else None."""
        log = self.node.get_logger()
        coordinate_names, applied = (), ()
        try:
            if self.estimate_out is not None:  # a measurement: its coordinates and inputs too
                (sec, nanosec, step, run_id, coordinate_names, q, q_dot, output_names, outputs,
                 applied) = decode_measurement(data)
            else:
                (sec, nanosec, step, run_id, q, q_dot, output_names,
                 outputs) = decode_state_inputs(data)
        except CdrError as exc:  # from anyone: dropped, said once (a flood must not flood the log)
            self.undecodable_states += 1
            if self.undecodable_states == 1:
                log.warning(f"bytes on the state topic that are no state dropped: {exc} "
                            "(said once)")
            return None
        if not self.run.accepts(run_id):
            if self.run.membership.dropped == 1:
                log.warning(f"a state of run {run_id!r} ignored: this node serves run "
                            f"{self.run.run_id!r} (said once)")
            return None
        if not self.run.from_sim(info):
            return None
        return (sec, nanosec, step, run_id, coordinate_names, q, q_dot, output_names, outputs,
                applied)

    def _answer(self, sec, nanosec, step, run_id, coordinate_names, q, q_dot, output_names,
                outputs, applied) -> None:
        log = self.node.get_logger()
        if output_names != self._output_names:  # the names of a run's states do not change
            self._output_names = tuple(output_names)
        time_s = (sec * 1_000_000_000 + nanosec) / 1e9
        observation = Observation(step, time_s, np.asarray(q), np.asarray(q_dot),
                                  self._output_names, np.asarray(outputs),
                                  tuple(coordinate_names), np.asarray(applied, float))
        try:
            cmd = self.controller.command(observation)
        except (ValueError, ArithmeticError, KeyError) as exc:  # a missing output, a bad
            # orbit rate, a failed redesign: no command, the sim's fallback acts
            log.error(f"state step {step}: no command: {exc}")
            return
        self.command_pub.publish(self.encoder.encode(sec, nanosec, step, cmd.mode, cmd.values,
                                                     cmd.saturated, run_id))
        self.states_handled += 1
        if self.estimate_out is not None:  # after the command: the sim waits for that, not this
            self.estimate_out.publish(self.controller.last_estimate, sec, nanosec, run_id)
        for e in cmd.events:  # tether_base.events.Event
            event = dict_to_msg(self._Event(), event_to_dict(step, 0.0, e.kind, self.source_name,
                                                             e.detail, e.value_names, e.values))
            event.header.stamp.sec, event.header.stamp.nanosec = sec, nanosec  # the state's time
            event.run_id = run_id
            self.events_pub.publish(event)
