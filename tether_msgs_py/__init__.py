"""The contract between TetherSim nodes: topic names, QoS, and message conversions.

`topics` and `qos` have no ROS import; `convert` imports the generated `tether_msgs` types
lazily, so the pure packages can use the dict conversions without ROS installed.
"""

from tether_msgs_py.topics import (
    CLOCK_TOPIC,
    COMMAND_TOPIC,
    EVENTS_TOPIC,
    STATE_TOPIC,
    TOPIC_TYPES,
    controller_command_topic,
)

__all__ = [
    "CLOCK_TOPIC",
    "COMMAND_TOPIC",
    "EVENTS_TOPIC",
    "STATE_TOPIC",
    "TOPIC_TYPES",
    "controller_command_topic",
]
