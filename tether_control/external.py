"""Controller `external`: a node of the user's own answers the states (no node is started).

    controller:
      name: external
      params: {node_name: my_controller}     # the node that publishes on /tether/command

The sim waits for `node_name` on /tether/state and /tether/command and accepts its commands;
the runner starts only the sim and the recorder, and the user starts their node (in any
language) with `use_sim_time` true. There is no in-process form: run such scenarios over ROS 2.
The protocol the node must follow is in docs/protocol.md.
"""

from __future__ import annotations

import re

from tether_base.errors import ScenarioError
from tether_base.wiring import ControllerPlug, NodeSpec
from tether_msgs_py.topics import COMMAND_TOPIC, STATE_TOPIC

__all__ = ["PLUG", "node_name_of"]

_NODE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def node_name_of(params: dict) -> str:
    unknown = sorted(set(params) - {"node_name"})
    if unknown:
        raise ScenarioError(f"controller.params: unknown field(s) {unknown}; known: ['node_name']")
    name = params.get("node_name")
    if not isinstance(name, str) or not _NODE_NAME.match(name):
        raise ScenarioError(f"controller.params.node_name = {name!r}: must be a ROS node name "
                            "(a letter, then letters, digits and '_')")
    return name


def _nodes(params: dict, model, context) -> list[NodeSpec]:
    # started by the user, not by the runner: an empty module marks it (NodeSpec.external)
    return [NodeSpec(name=node_name_of(params), package="", executable="", module="",
                     publishes=(COMMAND_TOPIC,), subscribes=(STATE_TOPIC,))]


PLUG = ControllerPlug(name="external", build=None, nodes=_nodes)
