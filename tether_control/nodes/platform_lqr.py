"""The plug of controller `platform_lqr` (tether_control.platform3d_lqr) and its ROS 2 wiring.

    feedback: state                  one scenario_controller node on /tether/state
    feedback: estimate, nodes: separate (default)
                                     the `estimator` node (/tether/measurement -> /tether/estimate)
                                     and a scenario_controller node on /tether/estimate (the
                                     note's architecture: the LQR acts on the estimate)
    feedback: estimate, nodes: one   both in one scenario_controller node on /tether/measurement
                                     (the lock-step chain is as short as the full-state one's)

Every node builds its part from the run spec through this plug, as the in-process loop
does, so the commands are the same on every path.
"""

from __future__ import annotations

from tether_base.wiring import ControllerPlug
from tether_msgs_py.topics import ESTIMATE_TOPIC, MEASUREMENT_TOPIC

__all__ = ["PLUG", "build", "ESTIMATOR_NODE", "CONTROLLER_NODE"]

ESTIMATOR_NODE = "estimator"
CONTROLLER_NODE = "platform_lqr"


def build(params: dict, model, context):
    from tether_control.platform3d_lqr import build_platform_controller

    return build_platform_controller(params, model, context.control_period_s)


def _feedback(params: dict, model, context):
    """The LQR alone, for the node behind the estimator node (stage 'feedback')."""
    controller = build(params, model, context)
    if controller.observes != "measurement":
        raise ValueError("stage 'feedback' is the LQR behind an estimator: the scenario's "
                         "feedback must be 'estimate'")
    return controller.feedback


def _nodes(params: dict, model, context) -> list:
    from tether_control.nodes.estimator_node import estimator_node
    from tether_control.nodes.scenario_controller import scenario_controller_node

    if params.get("feedback", "state") != "estimate":  # validated by the resolver's build
        return [scenario_controller_node(CONTROLLER_NODE)]
    if params.get("nodes", "separate") == "one":
        return [scenario_controller_node(CONTROLLER_NODE, subscribes=MEASUREMENT_TOPIC)]
    return [estimator_node(ESTIMATOR_NODE),
            scenario_controller_node(CONTROLLER_NODE,
                                     {"stage": "feedback", "state_source": ESTIMATOR_NODE},
                                     subscribes=ESTIMATE_TOPIC)]


# the registry entry of controller 'platform_lqr' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name="platform_lqr", build=build, nodes=_nodes,
                      stages={"feedback": _feedback})
