"""The `hybrid_switch` node: passes the thruster or the offset controller's command to
/tether/command.

Run:  python -m tether_control.nodes.hybrid_switch --ros-args --params-file hybrid_switch.yaml

Two lqr_controller nodes (e.g. lqr_thruster and lqr_offset, command_topic
/tether/command/{controller_name}) answer each state; this node joins, for each state step k,
the state k (time = its stamp, l1 = its coordinate 'l1') with both controllers' commands for
step k and publishes one ActuatorCommand for step k on /tether/command (controller =
`controller_name`, stamp = the state's, mode thruster | blend | offset) through
`tether_control.hybrid_switch.HybridSwitch` -- the code of the in-process HybridLqrController,
so the output is the same. At the switch it publishes the Event 'switch' (values l1_m, time_s)
on /tether/events. Steps are joined in increasing order; a message for a step already answered
(stale) or one already held (duplicate) is ignored and counted. No timers: it only reacts.

Start-up: the output publisher is created only once both command topics have a matched
publisher (bounded by `startup_timeout_s`, else exit 2), so a sim waiting for a publisher
from this node on /tether/command starts when the whole chain is connected.

Parameters (node-level only): run_spec | scenario_file (the switch's threshold and blend are
the spec's controller.params of controller hybrid; the model gives 'l1' and the channels),
thruster_topic (/tether/command/lqr_thruster), offset_topic (/tether/command/lqr_offset),
controller_name ("hybrid_switch"), startup_timeout_s (60 s), history_depth.
"""

from __future__ import annotations

import time

import numpy as np

from tether_base.controller import Command
from tether_msgs_py.cdr import CdrError, CommandEncoder, decode_command, decode_state_inputs
from tether_base.node.runtime import (DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION, HotLoop,
                                     NodeParameterError, PeerNode, StartupTimeout, declare,
                                     hot_qos, run_controller_node)
from tether_base.node.spec import run_spec_of
from tether_base.wiring import ControllerPlug
from tether_msgs_py.convert import dict_to_msg, event_to_dict
from tether_msgs_py.qos import qos_for_topic, to_rclpy
from tether_msgs_py.topics import (COMMAND_TOPIC, EVENTS_TOPIC, STATE_TOPIC,
                                   controller_command_topic)

__all__ = ["HybridSwitchNode", "main", "NODE_NAME", "build_hybrid", "LQR_NODES", "PLUG",
           "lqr_sections"]

NODE_NAME = "hybrid_switch"


class HybridSwitchNode(PeerNode):
    def __init__(self, node, executor):
        from tether_msgs.msg import ActuatorCommand, Event, TetherState

        from tether_control.hybrid_switch import HybridSwitch, HybridSwitchParams
        from tether_base.errors import ParameterError

        self.node = node
        name = node.get_name()
        spec = run_spec_of(node)
        if spec.controller_name != "hybrid":
            raise NodeParameterError(name, "run_spec", spec.path or spec.name,
                                     f"a run of controller hybrid, not {spec.controller_name!r}")
        model = spec.build_model()
        thruster_node, offset_node = LQR_NODES  # the plug's defaults (below)
        topics = {"thruster": declare(node, "thruster_topic",
                                      controller_command_topic(thruster_node),
                                      "commands of the thruster-set controller"),
                  "offset": declare(node, "offset_topic", controller_command_topic(offset_node),
                                    "commands of the offset-set controller")}
        self.name = declare(node, "controller_name", NODE_NAME, "controller field of the output")
        startup_timeout_s = declare(node, "startup_timeout_s", 60.0, "s to wait for both "
                                    "command publishers", low=0.0)
        depth = declare(node, "history_depth", DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION,
                        low=1, high=10_000_000)
        try:
            params = HybridSwitchParams(tether_length_m=float(model.params.tether_length_m),
                                        **_split_params(spec.controller_params)[0])
        except ParameterError as exc:
            raise NodeParameterError(name, "run_spec", spec.path or spec.name,
                                     f"a valid hybrid switch ({exc})") from None
        self.switch = HybridSwitch(params)
        self.channel_names = tuple(model.input_names)
        self._l1_index = list(model.coordinate_names).index("l1")
        self._Event = Event
        self.states: dict[int, tuple[int, int, float, float]] = {}  # step -> sec, nsec, t, l1
        self.commands = {"thruster": {}, "offset": {}}  # step -> (values, saturated)
        self.next_step = 0  # lowest step not answered yet
        self.ignored = 0  # stale or duplicate messages
        self.steps_published = 0
        qos = hot_qos(qos_for_topic(COMMAND_TOPIC), depth)  # deep: see the state subscription
        subs, handlers = {}, [(None, self.on_state)]
        for key, topic in topics.items():
            handlers.append((key, lambda data, info, key=key: self.on_command(key, data)))
            try:
                subs[key] = node.create_subscription(ActuatorCommand, topic, handlers[-1][1],
                                                     qos, raw=True)
            except Exception as exc:  # rclpy's InvalidTopicNameException and kin
                raise NodeParameterError(name, f"{key}_topic", topic,
                                         f"a valid topic name ({exc})") from None
        deadline = time.monotonic() + startup_timeout_s
        while any(s.get_publisher_count() < 1 for s in subs.values()):
            if time.monotonic() > deadline:
                missing = [topics[k] for k, s in subs.items() if s.get_publisher_count() < 1]
                raise StartupTimeout(f"start-up timeout after {startup_timeout_s:g} s "
                                     f"(startup_timeout_s): no publisher on {missing}")
            executor.spin_once(timeout_sec=0.05)
        # a deep reader history: a flood of states from another process (dropped here, but
        # queued first) pushed the sim's state out of a 100-deep one (a missed step)
        self.state_sub = node.create_subscription(TetherState, STATE_TOPIC, self.on_state,
                                                  hot_qos(qos_for_topic(STATE_TOPIC), depth),
                                                  raw=True)
        self.command_pub = self.output_publisher = node.create_publisher(
            ActuatorCommand, COMMAND_TOPIC, hot_qos(qos_for_topic(COMMAND_TOPIC), depth))
        self.output_readers = spec.wiring.readers_of(COMMAND_TOPIC)
        self.events_pub = node.create_publisher(Event, EVENTS_TOPIC,
                                                to_rclpy(qos_for_topic(EVENTS_TOPIC)))
        self.encoder = CommandEncoder(self.name, self.channel_names)
        self.loop = HotLoop(node, [(subs.get(k, self.state_sub), h, True) for k, h in handlers],
                            executor)
        node.get_logger().info(f"switch at l1 < {params.threshold_l1_m:g} m (blend "
                               f"{params.blend_time_s:g} s) from {topics['thruster']} to "
                               f"{topics['offset']}, output on {COMMAND_TOPIC}")

    def _hold(self, table: dict, step: int, entry) -> bool:
        if step < self.next_step or step in table:
            self.ignored += 1
            return False
        table[step] = entry
        return True

    def on_state(self, data: bytes, info) -> None:
        try:
            sec, nsec, step, run_id, q, _, _, _ = decode_state_inputs(data)
        except CdrError as exc:
            self.node.get_logger().error(f"state not decodable: {exc}")
            return
        if not self.run.accepts(run_id) or not self.run.from_sim(info):  # another run's, or
            return  # not the sim's (self.run: run_controller_node)
        if self._hold(self.states, step, (sec, nsec, (sec * 1_000_000_000 + nsec) / 1e9,
                                          float(q[self._l1_index]))):
            self._emit(step)

    def on_command(self, key: str, data: bytes) -> None:
        try:
            step, run_id, names, values, saturated = decode_command(data, with_saturated=True)
            names = tuple(names)
        except CdrError as exc:
            self.node.get_logger().error(f"{key} command not decodable: {exc}")
            return
        if not self.run.accepts(run_id):  # another run's controller on the same topic
            return
        if names != self.channel_names:
            self.node.get_logger().error(f"{key} command step {step}: channels {list(names)}, "
                                         f"expected {list(self.channel_names)}: ignored")
            return
        if self._hold(self.commands[key], step, (values, saturated)):
            self._emit(step)

    def _emit(self, step: int) -> None:
        thr, off = self.commands["thruster"].get(step), self.commands["offset"].get(step)
        state = self.states.get(step)
        if thr is None or off is None or state is None:
            return
        sec, nsec, time_s, l1_m = state
        C = Command
        cmd, events = self.switch.select(
            time_s, l1_m,
            C(self.channel_names, np.asarray(thr[0], float), np.asarray(thr[1], bool), "thruster"),
            C(self.channel_names, np.asarray(off[0], float), np.asarray(off[1], bool), "offset"))
        self.command_pub.publish(self.encoder.encode(sec, nsec, step, cmd.mode, cmd.values,
                                                     cmd.saturated, self.run.run_id))
        self.steps_published += 1
        self.next_step = step + 1
        for table in (self.states, *self.commands.values()):
            for k in [k for k in table if k <= step]:
                del table[k]
        for e in events:
            event = dict_to_msg(self._Event(), event_to_dict(step, time_s, e.kind, self.name,
                                                             e.detail, e.value_names, e.values))
            event.header.stamp.sec, event.header.stamp.nanosec = sec, nsec
            event.run_id = self.run.run_id
            self.events_pub.publish(event)
            self.node.get_logger().info(f"step {step}: {e.detail}")


# ---- the plug: controller 'hybrid' in one process and as three nodes ------------------------
# node name -> (section of controller.params, input set): the two LQR nodes behind the switch,
# each the one controller node (lqr_controller) of stage <section> under its own name, commands
# on /tether/command/<name>
LQR_NODES = {"lqr_thruster": ("thruster", "thruster"), "lqr_offset": ("offset", "offset_thruster")}
_SWITCH_KEYS = ("threshold_l1_m", "blend_time_s")
# controller.params.nodes: 'chain' = the two LQR nodes and this switch node (the paper's
# architecture, three processes); 'one' = the same HybridLqrController in one generic
# scenario_controller node (the lock-step chain is then as short as the spine's: 2.3x the
# steps per second of the chain in one bench run, README)
NODE_LAYOUTS = ("chain", "one")
ONE_NODE_NAME = "hybrid_controller"


def _split_params(params: dict) -> tuple[dict, dict[str, dict]]:
    """(switch params, {lqr node: its ElevatorLqrParams fields}) of controller.params
    {threshold_l1_m, blend_time_s, thruster: {...}, offset: {...}}."""
    from tether_base.errors import ScenarioError

    from tether_base.validation import choice

    params = dict(params)
    choice("controller.params.nodes", params.pop("nodes", "one"), NODE_LAYOUTS)
    lqr = {node: {"input_set": input_set, **dict(params.pop(section, None) or {})}
           for node, (section, input_set) in LQR_NODES.items()}
    unknown = sorted(set(params) - set(_SWITCH_KEYS))
    if unknown:
        raise ScenarioError(
            f"controller.params: unknown field(s) {unknown}; known: "
            f"{sorted(set(_SWITCH_KEYS) | {'nodes'} | {s for s, _ in LQR_NODES.values()})}")
    return params, lqr


def lqr_sections(params: dict) -> dict[str, dict]:
    """{section: ElevatorLqrParams fields} of controller.params: thruster and offset."""
    lqr = _split_params(params)[1]
    return {section: lqr[node] for node, (section, _) in LQR_NODES.items()}


def build_hybrid(params: dict, model, context=None):
    """The in-process equivalent of the three nodes (same pure components)."""
    from tether_control.hybrid_switch import HybridLqrController, HybridSwitchParams
    from tether_control.nodes.lqr_controller import build_lqr

    switch, lqr = _split_params(params)
    thruster, offset = (build_lqr(lqr[node], model) for node in LQR_NODES)
    return HybridLqrController(HybridSwitchParams(tether_length_m=model.params.tether_length_m,
                                                  **switch), thruster, offset, model)


def _lqr_stage(section: str):
    """Build one of the chain's LQRs (the generic node's stage `section`)."""
    def build(params: dict, model, context):
        from tether_control.nodes.lqr_controller import build_lqr

        return build_lqr(lqr_sections(params)[section], model)
    return build


def _nodes(params: dict, model, context) -> list:
    from tether_base.wiring import controller_node
    from tether_control.hybrid_switch import HybridLqrController
    from tether_control.nodes.lqr_controller import NODE_NAME as LQR_EXECUTABLE
    from tether_control.nodes.scenario_controller import scenario_controller_node

    if params.get("nodes", "one") == "one":
        return [scenario_controller_node(ONE_NODE_NAME,
                                         {"controller_name": HybridLqrController.name})]
    nodes = [scenario_controller_node(node, {"stage": section,
                                             "command_topic": "/tether/command/{controller_name}"},
                                      executable=LQR_EXECUTABLE,
                                      command_topic=controller_command_topic(node))
             for node, (section, _) in LQR_NODES.items()]
    thruster_node, offset_node = LQR_NODES
    values = {"thruster_topic": controller_command_topic(thruster_node),
              "offset_topic": controller_command_topic(offset_node)}
    nodes.append(controller_node(NODE_NAME, "tether_control", NODE_NAME, __name__, values,
                                 extra_subscribes=(values["thruster_topic"],
                                                   values["offset_topic"])))
    return nodes


# the registry entry of controller 'hybrid' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name="hybrid", build=build_hybrid, nodes=_nodes,
                      stages={section: _lqr_stage(section) for section, _ in LQR_NODES.values()})


def main() -> None:
    run_controller_node(NODE_NAME, HybridSwitchNode)


if __name__ == "__main__":
    main()
