"""Build a run's wiring (tether_base.wiring.RunWiring) from a scenario.

    wiring = build_wiring(scenario, scenario_file="runs/x/scenario.yaml", mcap_path="runs/x/x.mcap")
    wiring.nodes          recorder, the controller's nodes (upstream first), sim
    wiring.parameters()   {node: ros__parameters}, written to the run's params files
    print(wiring.describe())

The recorder and the sim are the simulator's own nodes; every controller node comes from the
scenario controller's `ControllerPlug` (tether_base.registry), so this module names no
controller. The sim is told which nodes to wait for on /tether/state (every node of the
wiring that subscribes to it, or to /tether/measurement) and whose commands to accept (the
plug's last node).
"""

from __future__ import annotations

import dataclasses

from tether_base.wiring import RECORDER_NODE, SIM_NODE, NodeSpec, RunWiring, WiringContext
from tether_msgs_py.topics import (CLOCK_TOPIC, COMMAND_TOPIC, EVENTS_TOPIC, MEASUREMENT_TOPIC,
                                   STATE_TOPIC)

__all__ = ["build_wiring", "controller_nodes"]


def controller_nodes(scenario, scenario_file: str, model=None) -> tuple[NodeSpec, ...]:
    """The nodes that stand for the scenario's controller (none when uncontrolled)."""
    plug = scenario.controller_plug
    if plug is None:
        return ()
    context = WiringContext(scenario_file=str(scenario_file),
                            control_period_s=float(scenario.run.control_period_s))
    nodes = tuple(plug.nodes(dict(scenario.controller_params or {}),
                             model if model is not None else scenario.build_model(), context))
    names = [n.name for n in nodes]
    if len(set(names)) != len(names) or {SIM_NODE, RECORDER_NODE} & set(names):
        raise ValueError(f"controller {plug.name!r} wires nodes {names}: names must be unique "
                         f"and not {SIM_NODE!r} or {RECORDER_NODE!r}")
    return nodes


def build_wiring(scenario, scenario_file: str = "", mcap_path: str = "", model=None) -> RunWiring:
    """The nodes of a run of `scenario` and their parameters (see the module docstring)."""
    run = scenario.run
    controllers = controller_nodes(scenario, scenario_file, model)
    command_node = controllers[-1].name if controllers else ""
    if scenario.controller_name is not None and not controllers:
        raise ValueError(f"controller {scenario.controller_name!r} wires no node")
    recorder = NodeSpec(
        name=RECORDER_NODE, package="tether_sim", executable="recorder",
        module="tether_sim.nodes.recorder_node",
        parameters={"output_path": str(mcap_path), "topics": list(scenario.record_topics),
                    "scenario_file": str(scenario_file), "command_node": command_node},
        subscribes=tuple(scenario.record_topics))
    # the sim waits for every node that takes its output: states, or measurements (an estimator)
    waits_for = tuple(n.name for n in controllers
                      if STATE_TOPIC in n.subscribes or MEASUREMENT_TOPIC in n.subscribes) + (RECORDER_NODE,)
    sim = NodeSpec(
        name=SIM_NODE, package="tether_sim", executable="sim_node",
        module="tether_sim.nodes.sim_node",
        parameters={
            "scenario_file": str(scenario_file),
            "mode": run.mode,
            "control_period_s": float(run.control_period_s),
            "duration_s": float(run.duration_s),
            "command_timeout_s": float(run.command_timeout_s),
            "real_time_factor": float(run.real_time_factor),
            "startup_timeout_s": float(run.startup_timeout_s),
            "fallback": run.fallback,
            "wait_for_subscribers": list(waits_for),
            "controller_node": command_node,
        },
        publishes=(CLOCK_TOPIC, STATE_TOPIC, EVENTS_TOPIC)
        + ((MEASUREMENT_TOPIC,) if scenario.measurement is not None else ()),
        subscribes=(COMMAND_TOPIC,) if command_node else ())
    # the controllers follow /clock (DESIGN: use_sim_time); the sim owns time
    controllers = tuple(dataclasses.replace(n, parameters={**n.parameters, "use_sim_time": True})
                        for n in controllers)
    return RunWiring(scenario_name=scenario.name, nodes=(recorder, *controllers, sim),
                     command_node=command_node, state_subscribers=waits_for)
