"""Controller `lqr` (the elevator LQR, tether_control.elevator_lqr): its plug, and the
`lqr_controller` executable, which is the one controller node (scenario_controller) under
this name.

Run:  ros2 run tether_control lqr_controller --ros-args -p run_spec:=<run>/run_spec.json
      (or -p scenario_file:=my.yaml of controller lqr)

The LQR is built from the run spec exactly as in process; the first design is made before the
node subscribes, on a throwaway controller, so step 0 waits for no design.
"""

from __future__ import annotations

from tether_base.wiring import ControllerPlug

__all__ = ["main", "NODE_NAME", "build_lqr", "PLUG"]

NODE_NAME = "lqr_controller"


def build_lqr(params: dict, model, context=None):
    """The elevator LQR of a scenario's controller.params (ElevatorLqrParams fields)."""
    from tether_base.errors import ScenarioError
    from tether_base.registry import construct
    from tether_control.elevator_lqr import ElevatorLqrController, ElevatorLqrParams

    if model.name != "elevator":
        raise ScenarioError(f"controller lqr is designed for the elevator model, not {model.name}")
    return ElevatorLqrController(construct(ElevatorLqrParams, params, "controller.params"), model)


def _nodes(params: dict, model, context) -> list:
    from tether_control.nodes.scenario_controller import scenario_controller_node

    return [scenario_controller_node(NODE_NAME, {"controller_name": "lqr"},
                                     executable=NODE_NAME)]


# the registry entry of controller 'lqr' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name="lqr", build=build_lqr, nodes=_nodes)


def main() -> None:
    from tether_control.nodes.scenario_controller import main_as

    main_as(NODE_NAME, ("lqr", "hybrid"))  # hybrid: the chain's LQR nodes (a stage each)


if __name__ == "__main__":
    main()
