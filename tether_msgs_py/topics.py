"""Topic names and their message types (DESIGN.md, 'Topics')."""

from __future__ import annotations

__all__ = ["CLOCK_TOPIC", "STATE_TOPIC", "COMMAND_TOPIC", "EVENTS_TOPIC", "MEASUREMENT_TOPIC",
           "ESTIMATE_TOPIC", "TOPIC_TYPES",
           "controller_command_topic", "STATE_TYPE", "COMMAND_TYPE", "EVENT_TYPE", "CLOCK_TYPE",
           "MODEL_TOPIC", "MODEL_TYPE"]

CLOCK_TOPIC = "/clock"
STATE_TOPIC = "/tether/state"
COMMAND_TOPIC = "/tether/command"
EVENTS_TOPIC = "/tether/events"
# output feedback: the sim's measurements (a TetherState whose coordinates are the measured
# ones, noise included) and an estimator's estimate of the whole state (a TetherState)
MEASUREMENT_TOPIC = "/tether/measurement"
ESTIMATE_TOPIC = "/tether/estimate"
# what the run integrates: coordinates and their units, input limits, the operating point;
# once per run, transient-local (tether_msgs/msg/ModelDescription.msg)
MODEL_TOPIC = "/tether/model"

STATE_TYPE = "tether_msgs/msg/TetherState"
COMMAND_TYPE = "tether_msgs/msg/ActuatorCommand"
EVENT_TYPE = "tether_msgs/msg/Event"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
MODEL_TYPE = "tether_msgs/msg/ModelDescription"


def controller_command_topic(controller: str) -> str:
    """/tether/command/<controller>: where a controller publishes when a switch sits downstream."""
    if not controller or not controller.replace("_", "").isalnum():
        raise ValueError(f"controller name {controller!r} must be non-empty [A-Za-z0-9_]")
    return f"{COMMAND_TOPIC}/{controller}"


TOPIC_TYPES = {
    CLOCK_TOPIC: CLOCK_TYPE,
    STATE_TOPIC: STATE_TYPE,
    COMMAND_TOPIC: COMMAND_TYPE,
    EVENTS_TOPIC: EVENT_TYPE,
    MEASUREMENT_TOPIC: STATE_TYPE,
    ESTIMATE_TOPIC: STATE_TYPE,
    MODEL_TOPIC: MODEL_TYPE,
}
