"""The `scenario_controller` node: any controller a scenario names, as a ROS 2 node.

Run:  python -m tether_control.nodes.scenario_controller --ros-args -p run_spec:=<run>/run_spec.json
      (or -p scenario_file:=my.yaml, resolved here as `tethersim run` resolves it)

It builds the run spec's controller through its plug (tether_base.registry: a built-in name,
an entry point or 'package.module:attribute') exactly as the in-process loop does, and answers every TetherState with an ActuatorCommand
(tether_control.nodes.answer). So a controller of one's own becomes a node without writing
one: its plug's `nodes` returns `scenario_controller_node(...)` (see docs/architecture.md,
"Add a controller").

Parameters: run_spec | scenario_file (the run), controller_name (the `controller` field of the
commands; default: the controller's own `name`), command_topic (/tether/command),
history_depth; for output feedback (tether_control.nodes.platform_lqr): state_topic (the
TetherState topic it answers: /tether/state, /tether/measurement or /tether/estimate),
state_source (the node whose states it takes: '' = the sim; e.g. 'estimator') and stage
('' = the controller the plug builds; 'feedback' = only its feedback part, behind an
estimator node). use_sim_time is rclpy's own.
"""

from __future__ import annotations

import dataclasses

from tether_base.node_runtime import (DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION, HotLoop,
                                      NodeParameterError, declare, hot_qos, run_controller_node,
                                      stop_signals_held)
from tether_base.node_spec import run_spec_of
from tether_base.wiring import NodeSpec, controller_node
from tether_base.controller import Observation
from tether_control.nodes.answer import EstimateOut, StateAnswerer
from tether_msgs_py.cdr import CommandEncoder
from tether_msgs_py.qos import COMMAND_QOS, EVENTS_QOS, STATE_QOS, to_rclpy
from tether_msgs_py.topics import (COMMAND_TOPIC, ESTIMATE_TOPIC, EVENTS_TOPIC, MEASUREMENT_TOPIC,
                                   STATE_TOPIC)

__all__ = ["ScenarioControllerNode", "main", "NODE_NAME", "scenario_controller_node",
           "load_controller"]

NODE_NAME = "scenario_controller"


def scenario_controller_node(name: str, parameters: dict | None = None,
                             subscribes: str = STATE_TOPIC) -> NodeSpec:
    """NodeSpec of this node under `name` (for a plug's `nodes`); `subscribes`: the
    TetherState topic it answers (its `state_topic` parameter)."""
    values = {"controller_name": name, **(parameters or {})}
    if subscribes != STATE_TOPIC:
        values["state_topic"] = subscribes
    spec = controller_node(name, "tether_control", NODE_NAME, __name__, values)
    # on measurements the node estimates itself, and publishes its estimates (ScenarioControllerNode)
    extra = (ESTIMATE_TOPIC,) if subscribes == MEASUREMENT_TOPIC else ()
    return dataclasses.replace(spec, subscribes=(subscribes,), publishes=spec.publishes + extra)


def load_controller(node_name: str, spec):
    """(controller, model, initial state) of a run spec, built as in process."""
    try:
        model = spec.build_model()
        controller = spec.build_controller(model)
        if controller is None:
            raise ValueError("the run has no controller")
    except (ValueError, TypeError) as exc:
        raise NodeParameterError(node_name, "run_spec", spec.path or spec.name,
                                 f"a run with a controller this node can run ({exc})") from None
    return controller, model, model.initial_state(**spec.initial_state_si)


class ScenarioControllerNode(StateAnswerer):
    def __init__(self, node, executor):
        import numpy as np
        from tether_msgs.msg import ActuatorCommand, Event, TetherState

        self.node = node
        spec = run_spec_of(node)
        name = declare(node, "controller_name", "", "controller field of the commands; '' = "
                       "the controller's own name")
        topic = declare(node, "command_topic", COMMAND_TOPIC, "topic of the commands")
        depth = declare(node, "history_depth", DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION,
                        low=1, high=10_000_000)
        state_topic = declare(node, "state_topic", STATE_TOPIC, "TetherState topic answered: "
                              f"{STATE_TOPIC}, {MEASUREMENT_TOPIC} or {ESTIMATE_TOPIC}")
        if state_topic not in (STATE_TOPIC, MEASUREMENT_TOPIC, ESTIMATE_TOPIC):
            raise NodeParameterError(node.get_name(), "state_topic", state_topic,
                                     f"one of {STATE_TOPIC}, {MEASUREMENT_TOPIC}, {ESTIMATE_TOPIC}")
        self.state_source = declare(node, "state_source", "", "node whose states are taken; "
                                    "'' = the sim")
        stage = declare(node, "stage", "", "'' = the controller the plug builds; 'feedback' = "
                        "its feedback part (behind an estimator node)")
        if stage not in ("", "feedback"):
            raise NodeParameterError(node.get_name(), "stage", stage, "'' or 'feedback'")
        self.controller, model, x0 = load_controller(node.get_name(), spec)
        if stage == "feedback":
            if self.controller.observes != "measurement":
                raise NodeParameterError(node.get_name(), "stage", stage, "'' for controller "
                                         f"{self.controller.name}: it has no estimator in front")
            self.controller = self.controller.feedback
        # compile / design now, on a throwaway controller, not on state 0 (the sim waits for it)
        scratch, _, _ = load_controller(node.get_name(), spec)
        snap = model.snapshot(0, 0.0, x0, np.zeros(len(model.input_names)))
        with stop_signals_held():  # numba may compile here
            scratch.warm_up(Observation.of(snap))  # an estimator's prediction too
        self.name = name or self.controller.name
        self._Event = Event
        self.command_pub = node.create_publisher(ActuatorCommand, topic, hot_qos(COMMAND_QOS, depth))
        self.events_pub = node.create_publisher(Event, EVENTS_TOPIC, to_rclpy(EVENTS_QOS))
        # deep reader history: a flood from another process must not push the sim's state out
        self.state_sub = node.create_subscription(TetherState, state_topic, self.on_state,
                                                  hot_qos(STATE_QOS, depth), raw=True)
        self.loop = HotLoop(node, [(self.state_sub, self.on_state, True)], executor)
        self.encoder = CommandEncoder(self.name, self.controller.channel_names)
        self.source_name = self.name
        if state_topic == MEASUREMENT_TOPIC:  # the whole chain here: publish its estimates too
            self.estimate_out = EstimateOut(node.create_publisher(
                TetherState, ESTIMATE_TOPIC, hot_qos(STATE_QOS, depth)), model.name, model.input_names)
        node.get_logger().info(f"controller {self.name} on {model.name}, {state_topic} -> {topic}")


def main() -> None:
    run_controller_node(NODE_NAME, ScenarioControllerNode)


if __name__ == "__main__":
    main()
