"""QoS of each topic, as plain values (the nodes build rclpy QoSProfile objects from them).

Lock-step needs every state and command delivered: reliable, keep-last with a depth that
covers a burst. Events are reliable and transient-local so a late recorder still gets them.
The depths here are the subscribers'. Publishers at full lock-step speed keep a much deeper
history (`tether_base.node.runtime.DEFAULT_HISTORY_DEPTH`, 10,000): with depth 100 the recorder
lost up to 520 states per run, because Fast DDS repairs a lost sample only while it is still in
the writer's history. Depth is not part of QoS compatibility, so both sides still match.
"""

from __future__ import annotations

from dataclasses import dataclass

from tether_msgs_py.topics import (CLOCK_TOPIC, COMMAND_TOPIC, ESTIMATE_TOPIC, EVENTS_TOPIC,
                                   MODEL_TOPIC,
                                   MEASUREMENT_TOPIC, STATE_TOPIC)

__all__ = ["QosSpec", "STATE_QOS", "COMMAND_QOS", "EVENTS_QOS", "CLOCK_QOS", "MODEL_QOS",
           "TOPIC_QOS",
           "qos_for_topic", "to_rclpy", "to_rosbag2_yaml"]


@dataclass(frozen=True)
class QosSpec:
    depth: int
    reliable: bool = True
    transient_local: bool = False


STATE_QOS = QosSpec(depth=100)
COMMAND_QOS = QosSpec(depth=100)
EVENTS_QOS = QosSpec(depth=100, transient_local=True)
CLOCK_QOS = QosSpec(depth=100)
MODEL_QOS = QosSpec(depth=1, transient_local=True)  # latched: one per run, for late joiners

# The one topic -> QoS table: publishers and subscribers of the nodes, the recorder's offered
# QoS metadata and the in-process log all look topics up here.
TOPIC_QOS = {CLOCK_TOPIC: CLOCK_QOS, STATE_TOPIC: STATE_QOS, COMMAND_TOPIC: COMMAND_QOS,
             EVENTS_TOPIC: EVENTS_QOS, MEASUREMENT_TOPIC: STATE_QOS, ESTIMATE_TOPIC: STATE_QOS,
             MODEL_TOPIC: MODEL_QOS}


def qos_for_topic(topic: str) -> QosSpec:
    """QoS of a TetherSim topic; /tether/command/<controller> has the command QoS.

    Raises:
        ValueError: not a TetherSim topic.
    """
    spec = TOPIC_QOS.get(topic)
    if spec is not None:
        return spec
    if topic.startswith(COMMAND_TOPIC + "/") and len(topic) > len(COMMAND_TOPIC) + 1:
        return COMMAND_QOS
    raise ValueError(f"no QoS for topic {topic!r}: known {sorted(TOPIC_QOS)} and "
                     f"{COMMAND_TOPIC}/<controller>")


def to_rclpy(spec: QosSpec):
    """rclpy QoSProfile for a spec (imports rclpy)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local
                    else DurabilityPolicy.VOLATILE),
    )


# rmw's "infinite" duration (RMW_DURATION_INFINITE) as rosbag2 writes it
_INFINITE = "\n    sec: 9223372036\n    nsec: 854775807"


def to_rosbag2_yaml(spec: QosSpec) -> str:
    """The `offered_qos_profiles` text rosbag2 stores in channel metadata: a list of one profile,
    policies as strings (rosbag2's format since metadata version 9), keep-last history, durations
    infinite. The only writer of this text: the recorder's and the in-process logs' channels
    must be identical."""
    return (
        f"- history: keep_last\n  depth: {int(spec.depth)}\n"
        f"  reliability: {'reliable' if spec.reliable else 'best_effort'}\n"
        f"  durability: {'transient_local' if spec.transient_local else 'volatile'}\n"
        f"  deadline:{_INFINITE}\n  lifespan:{_INFINITE}\n  liveliness: automatic\n"
        f"  liveliness_lease_duration:{_INFINITE}\n  avoid_ros_namespace_conventions: false\n"
    )
