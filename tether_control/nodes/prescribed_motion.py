"""The plug of controller `prescribed_motion` (tether_control.prescribed_motion) and its ROS 2
wiring: one scenario_controller node on /tether/state (full-state feedback), which builds the
controller from the run spec through this plug exactly as the in-process loop does."""

from __future__ import annotations

from tether_base.wiring import ControllerPlug

__all__ = ["PLUG", "build", "CONTROLLER_NODE"]

CONTROLLER_NODE = "prescribed_motion"


def build(params: dict, model, context=None):
    from tether_control.prescribed_motion import build_prescribed_motion

    return build_prescribed_motion(params, model)


def _nodes(params: dict, model, context) -> list:
    from tether_control.nodes.scenario_controller import scenario_controller_node

    return [scenario_controller_node(CONTROLLER_NODE)]


# the registry entry of controller 'prescribed_motion' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name="prescribed_motion", build=build, nodes=_nodes)
