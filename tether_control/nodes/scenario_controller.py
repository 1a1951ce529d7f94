"""The one controller node: any control law of a run spec, as a ROS 2 node.

Run:  ros2 run tether_control scenario_controller --ros-args -p run_spec:=<run>/run_spec.json
      (or -p scenario_file:=my.yaml, resolved here as `tethersim run` resolves it)

It builds the spec's controller through its plug (tether_base.registry: a built-in name, an
entry point or 'package.module:attribute') exactly as the in-process loop does, and answers
every TetherState with an ActuatorCommand (tether_control.nodes.answer). A law of one's own
becomes a node without node code: its plug's `nodes` returns `scenario_controller_node(...)`.
The executables users know (lyapunov_controller, lqr_controller) are this node under
their own name (docs/architecture.md, "One controller node").

Parameters (node-level only): run_spec | scenario_file (the run), stage ('' = the whole
controller; else one of the plug's `stages`, e.g. thruster | offset of the hybrid chain,
feedback behind an estimator node), controller_name (the `controller` field of the commands;
'' = the law's own name), command_topic (/tether/command; "{controller_name}" in it is
replaced), state_topic (/tether/state, /tether/measurement or /tether/estimate), state_source
(the node whose states it takes: '' = the sim), history_depth. use_sim_time is rclpy's own.
"""

from __future__ import annotations

import dataclasses
import re

from tether_base.node.runtime import (DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION, HotLoop,
                                      NodeParameterError, declare, hot_qos, run_controller_node,
                                      stop_signals_held)
from tether_base.node.spec import installed_scenario, run_spec_of
from tether_base.wiring import (RUN_SPEC_PARAMETER, SCENARIO_FILE_PARAMETER, NodeSpec,
                                 controller_node)
from tether_base.controller import Observation
from tether_control.nodes.answer import EstimateOut, StateAnswerer
from tether_msgs_py.cdr import CommandEncoder
from tether_msgs_py.qos import COMMAND_QOS, EVENTS_QOS, STATE_QOS, to_rclpy
from tether_msgs_py.topics import (COMMAND_TOPIC, ESTIMATE_TOPIC, EVENTS_TOPIC, MEASUREMENT_TOPIC,
                                   STATE_TOPIC)

__all__ = ["ScenarioControllerNode", "main", "NODE_NAME", "scenario_controller_node",
           "load_controller", "main_as"]

NODE_NAME = "scenario_controller"
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def scenario_controller_node(name: str, parameters: dict | None = None,
                             subscribes: str = STATE_TOPIC, executable: str = NODE_NAME,
                             command_topic: str = COMMAND_TOPIC) -> NodeSpec:
    """NodeSpec of this node under `name` (for a plug's `nodes`); `subscribes`: the
    TetherState topic it answers (its `state_topic` parameter); `executable`: one of the
    node's entry points (tether_control's lib/ executables run the same node)."""
    values = {"controller_name": name, **(parameters or {})}
    if subscribes != STATE_TOPIC:
        values["state_topic"] = subscribes
    module = __name__ if executable == NODE_NAME else f"tether_control.nodes.{executable}"
    spec = controller_node(name, "tether_control", executable, module, values,
                           command_topic=command_topic)
    # on measurements the node estimates itself, and publishes its estimates
    # (ScenarioControllerNode)
    extra = (ESTIMATE_TOPIC,) if subscribes == MEASUREMENT_TOPIC else ()
    return dataclasses.replace(spec, subscribes=(subscribes,), publishes=spec.publishes + extra)


def load_controller(node_name: str, spec, stage: str = "", source: str = RUN_SPEC_PARAMETER):
    """(controller, model, initial state) of a run spec, built as in process; `stage`: one
    of the plug's stages ('' = the whole controller); `source`: the parameter that named the
    run (errors name it)."""
    if spec.controller_name is None:
        raise NodeParameterError(node_name, source, spec.path or spec.name,
                                 "a run with a controller (this one is uncontrolled)")
    plug = spec.controller_plug
    if stage and stage not in plug.stages:
        raise NodeParameterError(node_name, "stage", stage, f"one of {['', *plug.stages]} for "
                                 f"controller {spec.controller_name!r}")
    try:
        model = spec.build_model()
        controller = plug.build_stage(stage, dict(spec.controller_params or {}), model,
                                      spec.wiring_context())
    except (ValueError, TypeError) as exc:  # also a design that fails (not controllable, ...)
        raise NodeParameterError(node_name, source, spec.path or spec.name,
                                 f"a run with a controller this node can run ({exc})") from None
    return controller, model, model.initial_state(**spec.initial_state_si)


class ScenarioControllerNode(StateAnswerer):
    def __init__(self, node, executor, default_scenario: str = "", laws: tuple[str, ...] = ()):
        import numpy as np
        from tether_msgs.msg import ActuatorCommand, Event, TetherState

        self.node = node
        spec = run_spec_of(node, (lambda: installed_scenario(default_scenario))
                           if default_scenario else None)
        source = (RUN_SPEC_PARAMETER if node.get_parameter(RUN_SPEC_PARAMETER).value
                  else SCENARIO_FILE_PARAMETER)
        if laws and spec.controller_name not in laws:  # an entry point of one law
            raise NodeParameterError(node.get_name(), source, spec.path or spec.name,
                                     f"a run of controller {' or '.join(laws)} (this one's is "
                                     f"{spec.controller_name!r}; scenario_controller runs any)")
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
        stage = declare(node, "stage", "", "'' = the whole controller; else one of its plug's "
                        "stages (a part of a chain of nodes)")
        self.controller, model, x0 = load_controller(node.get_name(), spec, stage, source)
        # compile / design now, on a throwaway controller, not on state 0 (the sim waits for it)
        scratch, _, _ = load_controller(node.get_name(), spec, stage, source)
        snap = model.snapshot(0, 0.0, x0, np.zeros(len(model.input_names)))
        with stop_signals_held():  # numba may compile here
            scratch.warm_up(Observation.of(snap))  # an estimator's prediction too
        self.name = name or self.controller.name
        if not _NAME.match(self.name):
            raise NodeParameterError(node.get_name(), "controller_name", self.name, "a name of "
                                     "letters, digits and '_' (not starting with a digit)")
        topic = topic.replace("{controller_name}", self.name)
        self.output_readers = spec.wiring.readers_of(topic)
        self._Event = Event
        try:
            self.command_pub = node.create_publisher(ActuatorCommand, topic,
                                                     hot_qos(COMMAND_QOS, depth))
        except Exception as exc:  # rclpy's InvalidTopicNameException and kin
            raise NodeParameterError(node.get_name(), "command_topic", topic,
                                     f"a valid topic name ({exc})") from None
        self.events_pub = node.create_publisher(Event, EVENTS_TOPIC, to_rclpy(EVENTS_QOS))
        # deep reader history: a flood from another process must not push the sim's state out
        self.state_sub = node.create_subscription(TetherState, state_topic, self.on_state,
                                                  hot_qos(STATE_QOS, depth), raw=True)
        self.loop = HotLoop(node, [(self.state_sub, self.on_state, True)], executor)
        self.encoder = CommandEncoder(self.name, self.controller.channel_names)
        self.source_name = self.name
        if state_topic == MEASUREMENT_TOPIC:  # the whole chain here: publish its estimates too
            self.estimate_out = EstimateOut(node.create_publisher(
                TetherState, ESTIMATE_TOPIC, hot_qos(STATE_QOS, depth)),
                model.name, model.input_names)
        node.get_logger().info(f"controller {self.name} on {model.name}, {state_topic} -> {topic}")


def main_as(node_name: str, laws: tuple[str, ...], default_scenario: str = "") -> None:
    """`main` of an entry point of this node under its own default node name, for a run of
    one of the controllers `laws`; `default_scenario`: the installed scenario (a file name) it
    runs when started with neither run_spec nor scenario_file."""
    run_controller_node(node_name, lambda node, executor: ScenarioControllerNode(
        node, executor, default_scenario, laws))


def main() -> None:
    run_controller_node(NODE_NAME, ScenarioControllerNode)  # any controller of the run


if __name__ == "__main__":
    main()
