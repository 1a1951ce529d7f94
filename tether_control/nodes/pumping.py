"""The plug of controller `pumping` (tether_control.pumping) and its ROS 2 wiring: one
scenario_controller node on /tether/state, which builds the controller from the scenario file
through this plug, as the in-process loop does."""

from __future__ import annotations

from tether_base.registry import construct
from tether_base.wiring import ControllerPlug

__all__ = ["PLUG", "build", "NODE_NAME"]

NODE_NAME = "pumping"


def build(params: dict, model, context=None):
    from tether_control.pumping import PumpingController, PumpingParams

    period = context.control_period_s if context is not None else 0.0
    return PumpingController(construct(PumpingParams, params, "controller.params"), model, period)


def _nodes(params: dict, model, context) -> list:
    from tether_control.nodes.scenario_controller import scenario_controller_node

    return [scenario_controller_node(NODE_NAME)]


# the registry entry of controller 'pumping' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name="pumping", build=build, nodes=_nodes)
