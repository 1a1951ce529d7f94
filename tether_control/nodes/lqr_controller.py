"""The `lqr_controller` node: the elevator LQR (tether_control.elevator_lqr) on /tether/state.

Run:  python -m tether_control.nodes.lqr_controller --ros-args -p run_spec:=<run>/run_spec.json
      (or -p scenario_file:=my.yaml)

The LQR is built from the run spec exactly as in process (tether_control.elevator_lqr): from
`controller.params` of controller `lqr`, or from one section of controller `hybrid`'s
(`section: thruster | offset`, the two LQR nodes of the hybrid chain). It answers every
TetherState with an ActuatorCommand (tether_control.nodes.answer). The first design is made
before the node subscribes, on a throwaway controller, so step 0 waits for no design.

Parameters (node-level only): run_spec | scenario_file, section ('' | thruster | offset),
controller_name ("lqr"), command_topic ("/tether/command"; "{controller_name}" in it is
replaced, e.g. "/tether/command/{controller_name}" behind a hybrid switch), history_depth.
use_sim_time is rclpy's own parameter (the clock follows /clock; stamps never come from it).
"""

from __future__ import annotations

import re

import numpy as np

from tether_base.controller import Observation
from tether_base.node_runtime import (DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION, HotLoop,
                                      NodeParameterError, declare, hot_qos,
                                      run_controller_node)
from tether_base.node_spec import run_spec_of
from tether_base.wiring import ControllerPlug, controller_node
from tether_control.nodes.answer import StateAnswerer
from tether_msgs_py.cdr import CommandEncoder
from tether_msgs_py.qos import qos_for_topic, to_rclpy
from tether_msgs_py.topics import COMMAND_TOPIC, EVENTS_TOPIC, STATE_TOPIC

__all__ = ["LqrControllerNode", "main", "NODE_NAME", "build_lqr", "lqr_of_spec", "PLUG",
           "SECTIONS"]

NODE_NAME = "lqr_controller"
SECTIONS = ("", "thruster", "offset")  # '' = controller lqr; else a section of hybrid's params
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def build_lqr(params: dict, model, context=None):
    """The elevator LQR of a scenario's controller.params (ElevatorLqrParams fields)."""
    from tether_base.errors import ScenarioError
    from tether_base.registry import construct
    from tether_control.elevator_lqr import ElevatorLqrController, ElevatorLqrParams

    if model.name != "elevator":
        raise ScenarioError(f"controller lqr is designed for the elevator model, not {model.name}")
    return ElevatorLqrController(construct(ElevatorLqrParams, params, "controller.params"), model)


def lqr_of_spec(node_name: str, spec, model, section: str):
    """The LQR a node runs: controller lqr's, or one section of controller hybrid's."""
    if section not in SECTIONS:
        raise NodeParameterError(node_name, "section", section, "'', thruster or offset")
    if section == "":
        if spec.controller_name != "lqr":
            raise NodeParameterError(node_name, "section", section, "thruster or offset for "
                                     f"controller {spec.controller_name!r} (or run controller lqr)")
        return build_lqr(dict(spec.controller_params), model)
    if spec.controller_name != "hybrid":
        raise NodeParameterError(node_name, "section", section,
                                 f"'' for controller {spec.controller_name!r}")
    from tether_control.nodes.hybrid_switch import lqr_sections

    return build_lqr(lqr_sections(spec.controller_params)[section], model)


def _nodes(params: dict, model, context) -> list:
    return [controller_node(NODE_NAME, "tether_control", NODE_NAME, __name__, {})]


# the registry entry of controller 'lqr' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name="lqr", build=build_lqr, nodes=_nodes)


class LqrControllerNode(StateAnswerer):
    def __init__(self, node, executor):
        from tether_msgs.msg import ActuatorCommand, Event, TetherState
        from tether_base.errors import ParameterError

        self.node = node
        name = node.get_name()
        spec = run_spec_of(node)
        p = {"section": declare(node, "section", "", "'' = controller lqr's params; thruster "
                                "or offset = that section of controller hybrid's"),
             "controller_name": declare(node, "controller_name", "lqr", "controller field of "
                                        "the commands, and {controller_name} in command_topic"),
             "command_topic": declare(node, "command_topic", COMMAND_TOPIC, "topic of the "
                                      "commands; '{controller_name}' is replaced"),
             "history_depth": declare(node, "history_depth", DEFAULT_HISTORY_DEPTH,
                                      HISTORY_DEPTH_DESCRIPTION, low=1, high=10_000_000)}
        self.name = p["controller_name"]
        if not _NAME.match(self.name):
            raise NodeParameterError(name, "controller_name", self.name,
                                     "a name of letters, digits and '_' (not starting with a digit)")
        model = spec.build_model()
        if model.name != "elevator":
            raise NodeParameterError(name, "run_spec", spec.path or spec.name,
                                     f"a run of the elevator model, not {model.name!r}")
        x0 = model.initial_state(**spec.initial_state_si)
        try:
            self.controller = lqr_of_spec(name, spec, model, p["section"])
            # the first design, on a throwaway controller: no schedule state is used up
            scratch = lqr_of_spec(name, spec, model, p["section"])
            snap = model.snapshot(0, float(x0[model.state_names.index("time_s")]), x0,
                                  np.zeros(len(model.input_names)))
            scratch.command(Observation.of(snap))
        except (ParameterError, ValueError) as exc:  # not positive definite, uncontrollable, ...
            if isinstance(exc, NodeParameterError):
                raise
            raise NodeParameterError(name, "run_spec", spec.path or spec.name,
                                     f"a controller this node can design ({exc})") from None
        topic = p["command_topic"].replace("{controller_name}", self.name)
        try:
            self.command_pub = node.create_publisher(ActuatorCommand, topic,
                                                     hot_qos(qos_for_topic(COMMAND_TOPIC), p["history_depth"]))
        except Exception as exc:  # rclpy's InvalidTopicNameException and kin
            raise NodeParameterError(name, "command_topic", topic, f"a valid topic name ({exc})") from None
        self._Event = Event
        self.events_pub = node.create_publisher(Event, EVENTS_TOPIC, to_rclpy(qos_for_topic(EVENTS_TOPIC)))
        # deep reader history: a flood from another process must not push the sim's state out
        self.state_sub = node.create_subscription(TetherState, STATE_TOPIC, self.on_state,
                                                  hot_qos(qos_for_topic(STATE_TOPIC),
                                                          p["history_depth"]), raw=True)
        self.loop = HotLoop(node, [(self.state_sub, self.on_state, True)], executor)
        self.encoder = CommandEncoder(self.name, self.controller.channel_names)
        self.source_name = self.name  # of the events this node publishes
        node.get_logger().info(f"{self.controller.params.input_set} LQR on {model.name}, "
                               f"commands on {topic}")


def main() -> None:
    run_controller_node(NODE_NAME, LqrControllerNode)


if __name__ == "__main__":
    main()
