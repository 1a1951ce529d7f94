"""QoS of each topic, as plain values (the nodes build rclpy QoSProfile objects from them).

Lock-step needs every state and command delivered: reliable, keep-last with a depth that
covers a burst. Events are reliable and transient-local so a late recorder still gets them.
The depths here are the subscribers'. Publishers at full lock-step speed keep a much deeper
history (`tether_base.node_runtime.DEFAULT_HISTORY_DEPTH`, 10,000): with depth 100 the recorder
lost up to 520 states per run, because Fast DDS repairs a lost sample only while it is still in
the writer's history. Depth is not part of QoS compatibility, so both sides still match.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["QosSpec", "STATE_QOS", "COMMAND_QOS", "EVENTS_QOS", "CLOCK_QOS", "to_rclpy", "to_rosbag2_yaml"]


@dataclass(frozen=True)
class QosSpec:
    depth: int
    reliable: bool = True
    transient_local: bool = False


STATE_QOS = QosSpec(depth=100)
COMMAND_QOS = QosSpec(depth=100)
EVENTS_QOS = QosSpec(depth=100, transient_local=True)
CLOCK_QOS = QosSpec(depth=100)


def to_rclpy(spec: QosSpec):
    """rclpy QoSProfile for a spec (imports rclpy)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else DurabilityPolicy.VOLATILE,
    )


def to_rosbag2_yaml(spec: QosSpec) -> str:
    """The `offered_qos_profiles` text rosbag2 stores in channel metadata."""
    return (
        f"- history: 1\n  depth: {spec.depth}\n  reliability: {1 if spec.reliable else 2}\n"
        f"  durability: {1 if spec.transient_local else 2}\n"
        "  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n"
        "  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n"
        "  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
        "  avoid_ros_namespace_conventions: false\n"
    )
