"""Controller `lyapunov` (Abel's Lyapunov tension/thrust law, tether_control.lyapunov): its
plug, and the `lyapunov_controller` executable, which is the one controller node
(scenario_controller) under this name.

Run:  ros2 run tether_control lyapunov_controller --ros-args -p run_spec:=<run>/run_spec.json
      (or -p scenario_file:=my.yaml; started with neither, the installed retrieval scenario)

The law is built from the run spec exactly as in process (its gains, limits and the model's
mass and mean motion); the node's parameters are node-level only. Events of the law
(manoeuvre_complete) go to /tether/events.
"""

from __future__ import annotations

from tether_base.wiring import ControllerPlug

__all__ = ["main", "NODE_NAME", "PLUG"]

NODE_NAME = "lyapunov_controller"


def _nodes(params: dict, model, context) -> list:
    from tether_control.nodes.scenario_controller import scenario_controller_node

    return [scenario_controller_node(NODE_NAME, {"controller_name": "lyapunov"},
                                     executable=NODE_NAME)]


def _build(params: dict, model, context):
    from tether_control.lyapunov import build_lyapunov

    return build_lyapunov(params, model)


# the registry entry of controller 'lyapunov' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name="lyapunov", build=_build, nodes=_nodes)


def main() -> None:
    from tether_control.nodes.scenario_controller import main_as

    main_as(NODE_NAME, ("lyapunov",), default_scenario="retrieval.yaml")  # the law's scenario


if __name__ == "__main__":
    main()
