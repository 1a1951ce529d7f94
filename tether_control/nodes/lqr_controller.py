"""The `lqr_controller` node: the elevator LQR (tether_control.elevator_lqr) on /tether/state.

Run:  python -m tether_control.nodes.lqr_controller --ros-args --params-file lqr_controller.yaml

The LQR design needs the model's linearization, so the node builds the model from
`scenario_file` (only its model section is used; the controller settings are the node's
parameters). It reacts to state messages only: for each TetherState it calls
`ElevatorLqrController.command_at(q, q_dot, orbit_rate_rad_s, time_s)` with time_s = the state's
stamp (s) and publishes an ActuatorCommand with step = state.step, header.stamp = the state's
stamp and controller = `controller_name`; mode is the input set. The first design is made
before the node subscribes (a throwaway controller on the scenario's initial state), so step 0
waits for no library loading.

Parameters (flat ElevatorLqrParams fields; defaults are ElevatorLqrParams'):
    scenario_file (required), input_set (thruster | offset_thruster | hybrid),
    angle_weight, angle_rate_weight, offset_weight, offset_rate_weight, thruster_weight,
    wheel_weight, offset_force_weight (these three and degree_of_stability: negative = the input
    set's default), sample_period_s (negative: continuous design), every_n_steps, fine_below_l1_m (negative: tether length / 10), length_tolerance_m,
    schedule (exact | interpolated), schedule_rtol, schedule_max_spacing_s, schedule_min_spacing_s,
    thrust_max_N, torque_max_Nm, offset_force_max_N (0: unlimited),
    controller_name ("lqr"), command_topic ("/tether/command"; "{controller_name}" in it is
    replaced, e.g. "/tether/command/{controller_name}" behind a hybrid switch), history_depth.

use_sim_time is rclpy's own parameter (the clock follows /clock; stamps never come from it).
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np

from tether_base.controller import Observation
from tether_control.nodes.answer import StateAnswerer
from tether_msgs_py.cdr import CommandEncoder
from tether_base.node_runtime import (DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION, HotLoop,
                                     NodeParameterError, declare, hot_qos,
                                     run_controller_node)
from tether_base.wiring import ControllerPlug
from tether_msgs_py.qos import qos_for_topic, to_rclpy
from tether_msgs_py.topics import COMMAND_TOPIC, EVENTS_TOPIC, STATE_TOPIC

__all__ = ["LqrControllerNode", "main", "NODE_NAME", "controller_from_parameters", "build_lqr",
           "node_parameters", "load_model", "PLUG"]

NODE_NAME = "lqr_controller"
_WEIGHTS = ("angle_weight", "angle_rate_weight", "offset_weight", "offset_rate_weight",
            "thruster_weight", "wheel_weight", "offset_force_weight")
_LIMITS = ("thrust_max_N", "torque_max_Nm", "offset_force_max_N")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _declare_parameters(node) -> dict:
    from tether_control.elevator_lqr import ElevatorLqrParams

    d = ElevatorLqrParams()
    p = {"scenario_file": declare(node, "scenario_file", "", "scenario YAML file whose model "
                                  "the LQR is designed for (required)")}
    p["input_set"] = declare(node, "input_set", d.input_set, "thruster, offset_thruster or hybrid")
    for name in _WEIGHTS:
        default = getattr(d, name)  # None for the R weights: the input set's default
        if default is None:
            p[name] = declare(node, name, -1.0, "diagonal LQR weight (tether_control."
                              "elevator_lqr); negative = the input set's default", low=-1.0)
        else:
            p[name] = declare(node, name, float(default), "diagonal LQR weight (tether_control."
                              "elevator_lqr)", low=0.0)
    p["degree_of_stability"] = declare(node, "degree_of_stability", -1.0, "h in units of the "
                                       "orbit rate; negative = the input set's default", low=-1.0)
    p["sample_period_s"] = declare(node, "sample_period_s", -1.0, "s, design for a zero-order "
                                   "hold of this period (the run's control period); negative = "
                                   "continuous design", low=-1.0)
    p["every_n_steps"] = declare(node, "every_n_steps", d.every_n_steps,
                                 "commands between gain updates while the lengths change", low=1)
    p["fine_below_l1_m"] = declare(node, "fine_below_l1_m", -1.0, "m, l1 below which the gains "
                                   "are updated every command; negative = tether length / 10",
                                   low=-1.0)
    p["length_tolerance_m"] = declare(node, "length_tolerance_m", d.length_tolerance_m,
                                      "m, lengths within this of the last design's reuse it (> 0)",
                                      low=0.0)
    p["schedule"] = declare(node, "schedule", d.schedule, "gain updates: exact (design every "
                            "update) or interpolated (precomputed table along the length profile)")
    p["schedule_rtol"] = declare(node, "schedule_rtol", d.schedule_rtol, "relative gain error "
                                 "of the interpolated table, checked at every interval midpoint "
                                 "(> 0)", low=0.0)
    p["schedule_max_spacing_s"] = declare(node, "schedule_max_spacing_s", d.schedule_max_spacing_s,
                                          "s, first knot spacing of the interpolated table (> 0)",
                                          low=0.0)
    p["schedule_min_spacing_s"] = declare(node, "schedule_min_spacing_s", d.schedule_min_spacing_s,
                                          "s, finest interval of the interpolated table; narrower "
                                          "misses stay exact (> 0)", low=0.0)
    for name in _LIMITS:
        p[name] = declare(node, name, 0.0, "limit of the channel(s); 0 = unlimited", low=0.0)
    p["controller_name"] = declare(node, "controller_name", "lqr", "controller field of the "
                                   "commands, and {controller_name} in command_topic")
    p["command_topic"] = declare(node, "command_topic", COMMAND_TOPIC, "topic of the commands; "
                                 "'{controller_name}' is replaced (e.g. /tether/command/"
                                 "{controller_name} behind a hybrid switch)")
    p["history_depth"] = declare(node, "history_depth", DEFAULT_HISTORY_DEPTH,
                                 HISTORY_DEPTH_DESCRIPTION, low=1, high=10_000_000)
    return p


def load_model(node_name: str, path: str):
    """(elevator model, initial state) of scenario_file (errors name the parameter)."""
    from tether_base.model_file import load_model_from_scenario

    if not path:
        raise NodeParameterError(node_name, "scenario_file", path,
                                 "required: the path of a scenario YAML file with an elevator model")
    try:
        model, x0 = load_model_from_scenario(path)
    except (ValueError, OSError) as exc:
        raise NodeParameterError(node_name, "scenario_file", path,
                                 f"must name a valid scenario file ({exc})") from None
    if model.name != "elevator":
        raise NodeParameterError(node_name, "scenario_file", path,
                                 f"its model must be 'elevator', not {model.name!r}")
    return model, x0


def _reraise(node_name: str, exc, default: str):
    field = getattr(exc, "field", "") or ""
    name = field.rsplit(".", 1)[-1] if field else default
    name = name.split("..")[0].split("/")[0]  # the schedule names Q and R by their first field
    raise NodeParameterError(node_name, name, getattr(exc, "value", None), str(exc)) from None


def controller_from_parameters(node_name: str, p: dict, model):
    """ElevatorLqrController for `model` from the flat node parameters."""
    from tether_control.elevator_lqr import ElevatorLqrController, ElevatorLqrParams
    from tether_base.errors import ParameterError

    flat = {name: float(p[name]) for name in _WEIGHTS + ("length_tolerance_m",)}
    for name in _WEIGHTS:
        if flat[name] < 0:
            flat[name] = None  # the input set's default
    flat["sample_period_s"] = float(p["sample_period_s"]) if p["sample_period_s"] > 0 else None
    flat.update({name: float(p[name]) if p[name] > 0 else math.inf for name in _LIMITS})
    flat["input_set"] = p["input_set"]
    flat["every_n_steps"] = int(p["every_n_steps"])
    flat["degree_of_stability"] = (float(p["degree_of_stability"])
                                   if p["degree_of_stability"] >= 0 else None)
    flat["fine_below_l1_m"] = float(p["fine_below_l1_m"]) if p["fine_below_l1_m"] >= 0 else None
    flat["schedule"] = p["schedule"]
    for name in ("schedule_rtol", "schedule_max_spacing_s", "schedule_min_spacing_s"):
        flat[name] = float(p[name])
    try:
        return ElevatorLqrController(ElevatorLqrParams(**flat), model)
    except ParameterError as exc:
        _reraise(node_name, exc, "input_set")


def build_lqr(params: dict, model):
    """The in-process elevator LQR of a scenario's controller.params (ElevatorLqrParams fields)."""
    from tether_base.errors import ScenarioError
    from tether_base.registry import construct
    from tether_control.elevator_lqr import ElevatorLqrController, ElevatorLqrParams

    if model.name != "elevator":
        raise ScenarioError(f"controller lqr is designed for the elevator model, not {model.name}")
    return ElevatorLqrController(construct(ElevatorLqrParams, params, "controller.params"), model)


def node_parameters(params: dict, scenario_file: str) -> dict:
    """Flat node parameters of ElevatorLqrParams fields (the inverse of
    controller_from_parameters: None -> -1 = the node's default, inf -> 0 = unlimited)."""
    from tether_base.registry import construct
    from tether_control.elevator_lqr import ElevatorLqrParams

    lp = construct(ElevatorLqrParams, params, "controller.params")
    out: dict = {"scenario_file": scenario_file}
    for f in dataclasses.fields(lp):
        v = getattr(lp, f.name)
        if isinstance(v, str) or (isinstance(v, int) and not isinstance(v, bool)):
            out[f.name] = v
        elif v is None:
            out[f.name] = -1.0
        else:
            out[f.name] = float(v) if math.isfinite(v) else 0.0
    return out


def _nodes(params: dict, model, context) -> list:
    from tether_base.wiring import controller_node

    return [controller_node(NODE_NAME, "tether_control", NODE_NAME, __name__,
                            node_parameters(params, context.scenario_file))]


# the registry entry of controller 'lqr' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name="lqr", build=build_lqr, nodes=_nodes)


class LqrControllerNode(StateAnswerer):
    def __init__(self, node, executor):
        from tether_msgs.msg import ActuatorCommand, Event, TetherState
        from tether_base.errors import ParameterError

        self.node = node
        name = node.get_name()
        p = _declare_parameters(node)
        self.name = p["controller_name"]
        if not _NAME.match(self.name):
            raise NodeParameterError(name, "controller_name", self.name,
                                     "a name of letters, digits and '_' (not starting with a digit)")
        model, x0 = load_model(name, p["scenario_file"])
        self.controller = controller_from_parameters(name, p, model)
        try:  # the first design, on a throwaway controller: no schedule state is used up
            scratch = controller_from_parameters(name, p, model)
            snap = model.snapshot(0, float(x0[model.state_names.index("time_s")]), x0,
                                  np.zeros(len(model.input_names)))
            scratch.command(Observation.of(snap))
        except ParameterError as exc:  # weights not positive definite, uncontrollable set, ...
            _reraise(name, exc, "input_set")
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
