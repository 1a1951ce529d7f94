"""The description of a run's wiring: which nodes run, their parameters, the topics between them.

One `RunWiring` is decided when a scenario is resolved (`build_wiring`, part of the RunSpec)
and drives every way of running it: the in-process loop builds the controller through the
same plug, the ROS runner starts one process per `NodeSpec`, and the launch file turns the
same specs into launch_ros Node actions. It is plain data, so it can be printed, tested and
written out. Node parameters are node-level settings only (names, topics, which stage of a
law a node runs); every node gets the run itself from the spec (`run_spec`), which whoever
starts the nodes adds (`RunWiring.parameters`).

A controller enters the wiring through a `ControllerPlug`, which lives next to the controller
(its node module) and says, in one place, how the controller is built in one process and
which ROS 2 nodes, with which parameters, stand for it. The last node a plug returns is the
one whose commands on /tether/command the simulator accepts.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

from tether_msgs_py.topics import (CLOCK_TOPIC, COMMAND_TOPIC, EVENTS_TOPIC, MEASUREMENT_TOPIC,
                                   STATE_TOPIC)

__all__ = ["NodeSpec", "RunWiring", "ControllerPlug", "WiringContext", "controller_node",
           "build_wiring", "SIM_NODE", "RECORDER_NODE", "RUN_SPEC_PARAMETER",
           "SCENARIO_FILE_PARAMETER"]

RUN_SPEC_PARAMETER = "run_spec"  # path of the run's run_spec.json (what the runner gives)
SCENARIO_FILE_PARAMETER = "scenario_file"  # or a scenario YAML, resolved by the node itself

SIM_NODE = "sim"
RECORDER_NODE = "recorder"


@dataclass(frozen=True)
class NodeSpec:
    """One ROS 2 node of a run.

    name: node name (the runner and the launch file start it under this name);
    package, executable: what `ros2 run <package> <executable>` starts (lib/<package>/);
    module: the Python module with `main`, for `python -m` (the project's own runner);
    parameters: its ros__parameters (plain values: str, bool, int, float, lists of those);
    publishes / subscribes: the topics it uses, for the wiring's topic table.
    """

    name: str
    package: str
    executable: str
    module: str
    parameters: Mapping[str, Any] = field(default_factory=dict)
    publishes: tuple[str, ...] = ()
    subscribes: tuple[str, ...] = ()

    @property
    def started_by_runner(self) -> bool:
        """False for a node the user starts (controller `external`: no module given)."""
        return bool(self.module)


@dataclass(frozen=True)
class WiringContext:
    """What a plug may need besides its parameters and the model."""

    control_period_s: float


@dataclass(frozen=True)
class ControllerPlug:
    """How one controller of a scenario's `controller.name` is built and wired.

    build(params, model, context) -> controller: the pure controller, for the in-process loop
        and the controller nodes (None: this controller exists only as ROS nodes, e.g.
        `external`);
    nodes(params, model, context) -> [NodeSpec]: the nodes that stand for it over ROS 2,
        upstream first; the last one answers on /tether/command.
    stages: {stage: build(params, model, context) -> controller}: the parts of the controller
        a node of a chain runs (the generic controller node's `stage` parameter), e.g. the
        two LQRs of a chain behind a switch node, a feedback law behind an estimator node.
    """

    name: str
    build: Callable[[dict, Any, WiringContext], Any] | None
    nodes: Callable[[dict, Any, WiringContext], Sequence[NodeSpec]]
    stages: Mapping[str, Callable[[dict, Any, WiringContext], Any]] = field(default_factory=dict)

    def build_stage(self, stage: str, params: dict, model, context: WiringContext):
        """The controller a node of stage `stage` runs ('' = the whole controller)."""
        if stage == "":
            if self.build is None:
                raise ValueError(f"controller {self.name!r} has no pure controller to run")
            return self.build(params, model, context)
        if stage not in self.stages:
            raise ValueError(f"controller {self.name!r} has no stage {stage!r} (stages: "
                             f"{['', *self.stages]})")
        return self.stages[stage](params, model, context)


@dataclass(frozen=True)
class RunWiring:
    """Every node of a run, in start order (recorder, controllers upstream first, sim last)."""

    scenario_name: str
    nodes: tuple[NodeSpec, ...]
    command_node: str  # node whose /tether/command the sim accepts ('' when uncontrolled)
    state_subscribers: tuple[str, ...]  # nodes the sim waits for on /tether/state or /measurement

    def readers_of(self, topic: str) -> int:
        """How many of the run's nodes subscribe to `topic` (the sim and the recorder for
        /tether/command): a publisher's peer_ready waits for that many matched readers."""
        return sum(topic in n.subscribes for n in self.nodes)

    def node(self, name: str) -> NodeSpec:
        for spec in self.nodes:
            if spec.name == name:
                return spec
        raise KeyError(f"no node {name!r} in the wiring of {self.scenario_name}; "
                       f"nodes: {[n.name for n in self.nodes]}")

    @property
    def node_names(self) -> tuple[str, ...]:
        return tuple(n.name for n in self.nodes)

    @property
    def ready_peers(self) -> tuple[str, ...]:
        """Nodes the sim waits for a peer_ready of its run from (tether_base.run_identity):
        the state subscribers the runner starts. A node you start yourself (`external`) is
        waited for on the graph only; its commands still need the run's id."""
        return tuple(n.name for n in self.nodes
                     if n.started_by_runner and n.name in self.state_subscribers)

    def parameters(self) -> dict[str, dict]:
        """{node name: ros__parameters} of every node the runner starts."""
        return {n.name: dict(n.parameters) for n in self.nodes if n.started_by_runner}

    def with_run(self, run_source: Mapping[str, Any], mcap_path: str = "") -> "RunWiring":
        """This wiring with the run added to the parameters of every node the runner starts:
        `run_source` is {"run_spec": path, "run_id": id} from the runner, or
        {"scenario_file": path} from a launch file; `mcap_path` is the recorder's output."""
        def added(n: NodeSpec) -> NodeSpec:
            if not n.started_by_runner:
                return n
            extra = {"output_path": str(mcap_path)} if n.name == RECORDER_NODE else {}
            return replace(n, parameters={**n.parameters, **run_source, **extra})

        return replace(self, nodes=tuple(added(n) for n in self.nodes))

    def topics(self) -> dict[str, dict[str, list[str]]]:
        """{topic: {"publishers": [...], "subscribers": [...]}} over every node."""
        table: dict[str, dict[str, list[str]]] = {}
        for spec in self.nodes:
            for topic in spec.publishes:
                (table.setdefault(topic, {"publishers": [], "subscribers": []})
                 ["publishers"].append(spec.name))
            for topic in spec.subscribes:
                (table.setdefault(topic, {"publishers": [], "subscribers": []})
                 ["subscribers"].append(spec.name))
        return table

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-ready): what the launch file turns into launch_ros Node actions."""
        return {"scenario_name": self.scenario_name, "command_node": self.command_node,
                "state_subscribers": list(self.state_subscribers),
                "ready_peers": list(self.ready_peers),
                "nodes": [{"name": n.name, "package": n.package, "executable": n.executable,
                           "module": n.module, "parameters": dict(n.parameters),
                           "publishes": list(n.publishes), "subscribes": list(n.subscribes),
                           "started_by_runner": n.started_by_runner} for n in self.nodes]}

    def describe(self) -> str:
        """Human-readable table of nodes and topics (`tethersim wiring`)."""
        lines = [f"wiring of {self.scenario_name}:"]
        for n in self.nodes:
            how = (f"ros2 run {n.package} {n.executable}  (python -m {n.module})"
                   if n.started_by_runner else "started by you (controller external)")
            lines.append(f"  node {n.name:<20} {how}")
        for topic, ends in sorted(self.topics().items()):
            lines.append(f"  topic {topic:<28} {', '.join(ends['publishers']) or '-'} -> "
                         f"{', '.join(ends['subscribers']) or '-'}")
        lines.append(f"  sim accepts commands from: {self.command_node or '(uncontrolled)'}")
        return "\n".join(lines)


def controller_node(name: str, package: str, executable: str, module: str,
                    parameters: Mapping[str, Any], command_topic: str = COMMAND_TOPIC,
                    extra_subscribes: tuple[str, ...] = ()) -> NodeSpec:
    """NodeSpec of a node that reads states and publishes commands on `command_topic`."""
    return NodeSpec(name=name, package=package, executable=executable, module=module,
                    parameters=dict(parameters), publishes=(command_topic, EVENTS_TOPIC),
                    subscribes=(STATE_TOPIC,) + tuple(extra_subscribes))


def build_wiring(spec, model=None, mcap_path: str = "") -> RunWiring:
    """The nodes of a run of `spec` (a RunSpec) in start order: recorder, the controller's
    nodes (from its plug, upstream first), sim. The sim waits for every node that takes its
    output (states, or measurements: an estimator) and accepts the plug's last node's
    commands."""
    controllers = _controller_nodes(spec, model)
    command_node = controllers[-1].name if controllers else ""
    if spec.controller_name is not None and not controllers:
        raise ValueError(f"controller {spec.controller_name!r} wires no node")
    recorder = NodeSpec(
        name=RECORDER_NODE, package="tether_sim", executable="recorder",
        module="tether_sim.nodes.recorder_node",
        parameters={"output_path": str(mcap_path), "topics": list(spec.record_topics),
                    "command_node": command_node},
        subscribes=tuple(spec.record_topics))
    waits_for = tuple(n.name for n in controllers
                      if STATE_TOPIC in n.subscribes or MEASUREMENT_TOPIC in n.subscribes)
    sim = NodeSpec(
        name=SIM_NODE, package="tether_sim", executable="sim_node",
        module="tether_sim.nodes.sim_node",
        publishes=(CLOCK_TOPIC, STATE_TOPIC, EVENTS_TOPIC)
        + ((MEASUREMENT_TOPIC,) if spec.measurement is not None else ()),
        subscribes=(COMMAND_TOPIC,) if command_node else ())
    # the controllers follow /clock (use_sim_time); the sim owns time
    controllers = tuple(replace(n, parameters={**n.parameters, "use_sim_time": True})
                        for n in controllers)
    return RunWiring(scenario_name=spec.name, nodes=(recorder, *controllers, sim),
                     command_node=command_node, state_subscribers=waits_for + (RECORDER_NODE,))


def _controller_nodes(spec, model) -> tuple[NodeSpec, ...]:
    plug = spec.controller_plug
    if plug is None:
        return ()
    nodes = tuple(plug.nodes(dict(spec.controller_params or {}),
                             model if model is not None else spec.build_model(),
                             spec.wiring_context()))
    names = [n.name for n in nodes]
    if len(set(names)) != len(names) or {SIM_NODE, RECORDER_NODE} & set(names):
        raise ValueError(f"controller {plug.name!r} wires nodes {names}: names must be unique "
                         f"and not {SIM_NODE!r} or {RECORDER_NODE!r}")
    return nodes
