"""The `estimator` node: the sim's measurements in, the estimate of the whole state out.

Run:  python -m tether_control.nodes.estimator_node --ros-args -p run_spec:=<run>/run_spec.json

It builds the scenario's controller through its plug (as the in-process loop does) and keeps
its estimator part (a controller with `feedback: estimate`, e.g. tether_control.platform3d_lqr:
a steady-state Kalman filter). For each /tether/measurement of its run, from the sim, it
updates the estimate (predicting with the measurement's applied_inputs, the input held over
the period that ended at it) and publishes a TetherState on /tether/estimate with the
measurement's step and stamp (tether_base.model.estimate_snapshot). The controller node
behind it (scenario_controller, stage 'feedback', state_topic /tether/estimate) answers that
with the command the sim waits for.

Start-up: the measurement subscription (which the sim waits for, with this node's peer_ready)
is made only once /tether/estimate has a matched subscriber (bounded by `startup_timeout_s`,
else exit 2), so step 0 is published when the whole chain is connected.

Parameters: run_spec | scenario_file (the run), startup_timeout_s (60 s), history_depth.
use_sim_time is rclpy's own.
"""

from __future__ import annotations

import time

import numpy as np

from tether_base.controller import Observation
from tether_base.node.runtime import (DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION, HotLoop,
                                      NodeParameterError, PeerNode, StartupTimeout, declare,
                                      hot_qos, run_controller_node, stop_signals_held)
from tether_base.node.spec import run_spec_of
from tether_base.wiring import NodeSpec
from tether_control.nodes.answer import EstimateOut, decode_measurement_observation
from tether_msgs_py.cdr import CdrError
from tether_msgs_py.qos import STATE_QOS
from tether_msgs_py.topics import ESTIMATE_TOPIC, EVENTS_TOPIC, MEASUREMENT_TOPIC

__all__ = ["EstimatorNode", "main", "NODE_NAME", "estimator_node"]

NODE_NAME = "estimator"


def estimator_node(name: str) -> NodeSpec:
    """NodeSpec of this node under `name` (for a plug's `nodes`)."""
    return NodeSpec(name=name, package="tether_control", executable=NODE_NAME, module=__name__,
                    publishes=(ESTIMATE_TOPIC, EVENTS_TOPIC), subscribes=(MEASUREMENT_TOPIC,))


class EstimatorNode(PeerNode):
    def __init__(self, node, executor):
        from tether_msgs.msg import TetherState

        from tether_control.nodes.scenario_controller import load_controller

        self.node = node
        name = node.get_name()
        spec = run_spec_of(node)
        startup_timeout_s = declare(node, "startup_timeout_s", 60.0, "s to wait for a "
                                    f"subscriber of {ESTIMATE_TOPIC}", low=0.0)
        depth = declare(node, "history_depth", DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION,
                        low=1, high=10_000_000)
        controller, model, _ = load_controller(name, spec)
        if controller.observes != "measurement":
            raise NodeParameterError(name, "run_spec", spec.path or spec.name,
                                     f"a run whose controller has an estimator (controller "
                                     f"{controller.name!r} acts on the state: no estimator node)")
        self.estimator = controller.estimator
        scratch, _, x0 = load_controller(name, spec)  # load the compiled model now
        with stop_signals_held():
            scratch.warm_up(Observation.of(model.snapshot(0, 0.0, x0,
                                                          np.zeros(len(model.input_names)))))
        self.estimate_pub = self.output_publisher = node.create_publisher(
            TetherState, ESTIMATE_TOPIC, hot_qos(STATE_QOS, depth))
        self.output_readers = spec.wiring.readers_of(ESTIMATE_TOPIC)
        self.estimate_out = EstimateOut(self.estimate_pub, model.name, model.input_names)
        deadline = time.monotonic() + startup_timeout_s
        while self.estimate_pub.get_subscription_count() < 1:
            if time.monotonic() > deadline:
                raise StartupTimeout(f"start-up timeout after {startup_timeout_s:g} s "
                                     f"(startup_timeout_s): no subscriber on {ESTIMATE_TOPIC}")
            executor.spin_once(timeout_sec=0.05)
        self.measurement_sub = node.create_subscription(TetherState, MEASUREMENT_TOPIC,
                                                        self.on_measurement,
                                                        hot_qos(STATE_QOS, depth), raw=True)
        self.loop = HotLoop(node, [(self.measurement_sub, self.on_measurement, True)], executor)
        self.measurements_handled = 0
        node.get_logger().info(f"estimator on {model.name}: {MEASUREMENT_TOPIC} "
                               f"{list(self.estimator.measured)} -> {ESTIMATE_TOPIC}")

    def on_measurement(self, data: bytes, info) -> None:
        log = self.node.get_logger()
        try:
            sec, nanosec, run_id, observation = decode_measurement_observation(data)
        except CdrError as exc:
            log.error(f"measurement not decodable, no estimate: {exc}")
            return
        if not self.run.accepts(run_id) or not self.run.from_sim(info):
            return  # another run's, or not the sim's (self.run: run_controller_node)
        try:
            estimate = self.estimator.estimate(observation)
        except (ValueError, ArithmeticError) as exc:  # a measurement of other coordinates
            log.error(f"measurement step {observation.step}: no estimate: {exc}")
            return
        self.estimate_out.publish(estimate, sec, nanosec, run_id)
        self.measurements_handled += 1


def main() -> None:
    run_controller_node(NODE_NAME, EstimatorNode)


if __name__ == "__main__":
    main()
