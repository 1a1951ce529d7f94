"""What every controller node does with a state: decode it, ask the pure controller, publish.

Shared by lyapunov_controller and lqr_controller so both answer a state the same way: the
command for state k carries step k and the state's stamp, time_s is that stamp, controller
events go to /tether/events with the state's time, and a state that cannot be answered is
logged and left without a command (the sim's fallback then acts).
"""

from __future__ import annotations

import numpy as np

from tether_base.controller import ORBIT_RATE_OUTPUT, Observation
from tether_msgs_py.cdr import CdrError, StateEncoder, decode_measurement, decode_state_inputs
from tether_msgs_py.convert import dict_to_msg, event_to_dict

__all__ = ["StateAnswerer", "ORBIT_RATE_OUTPUT"]


class StateAnswerer:
    """Mixin: the node sets node, controller, encoder, command_pub, events_pub, _Event and
    source_name before states arrive, then subscribes `on_state` (raw CDR bytes).
    `run` (tether_base.run_identity.RunPeer) is set by run_controller_node: states of other
    runs are not answered, and the command and events carry the state's run_id."""

    _output_names = None
    states_handled = 0
    estimate_pub = None  # set by a node that runs an estimator in front of its controller
    _estimate_encoder = None

    def on_state(self, data: bytes, info) -> None:
        """A state from the hot loop or the executor (`info`: the middleware's message info,
        whose publisher id must be the sim's: a state from anyone else is not answered)."""
        log = self.node.get_logger()
        coordinate_names, applied = (), ()
        try:
            if self.estimate_pub is not None:  # a measurement: its coordinates and inputs too
                (sec, nanosec, step, run_id, coordinate_names, q, q_dot, output_names, outputs,
                 applied) = decode_measurement(data)
            else:
                sec, nanosec, step, run_id, q, q_dot, output_names, outputs = decode_state_inputs(data)
        except CdrError as exc:
            log.error(f"state not decodable, no command: {exc}")
            return
        if not self.run.accepts(run_id):
            if self.run.membership.dropped == 1:
                log.warning(f"a state of run {run_id!r} ignored: this node serves run "
                            f"{self.run.run_id!r} (said once)")
            return
        if not self.run.from_sim(info):
            return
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
        if self.estimate_pub is not None:  # after the command: the sim waits for that, not this
            self._publish_estimate(self.controller.last_estimate, sec, nanosec, run_id)
        for kind, detail, *values in cmd.events:
            event = dict_to_msg(self._Event(), event_to_dict(step, 0.0, kind, self.source_name,
                                                             detail, *values))
            event.header.stamp.sec, event.header.stamp.nanosec = sec, nanosec  # the state's time
            event.run_id = run_id
            self.events_pub.publish(event)

    def _publish_estimate(self, estimate, sec: int, nanosec: int, run_id: str) -> None:
        """The estimate as a TetherState on /tether/estimate (tether_base.model.estimate_snapshot)."""
        from tether_base.model import estimate_snapshot

        snap = estimate_snapshot(estimate, self.model_name, self.input_names, run_id)
        if self._estimate_encoder is None:
            self._estimate_encoder = StateEncoder(snap)
        self.estimate_pub.publish(self._estimate_encoder.encode(snap, sec, nanosec))
