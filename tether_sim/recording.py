"""Write an in-process run (RunRecord) to an MCAP log, exactly as the ROS recorder would.

Log times are the simulation stamps (ns): an in-process run has no wall clock worth keeping,
and it makes the log of a run reproducible byte for byte.
"""

from __future__ import annotations

from pathlib import Path

from tether_msgs_py.convert import clock_to_dict
from tether_msgs_py.qos import qos_for_topic, to_rosbag2_yaml
from tether_msgs_py.topics import (CLOCK_TOPIC, COMMAND_TOPIC, ESTIMATE_TOPIC, EVENTS_TOPIC,
                                   MEASUREMENT_TOPIC, MODEL_TOPIC, STATE_TOPIC, TOPIC_TYPES)

__all__ = ["write_record_log"]


def _stamp_ns(msg: dict) -> int:
    stamp = msg["header"]["stamp"]
    return stamp["sec"] * 1_000_000_000 + stamp["nanosec"]


def write_record_log(record, scenario, path: str | Path) -> Path:
    """Write the record's messages on the scenario's recorded topics; returns the path."""
    from tether_sim.logs import McapLogWriter

    path = Path(path)
    topics = [t for t in scenario.record_topics if t in TOPIC_TYPES]
    with McapLogWriter(path) as writer:
        writer.add_scenario(scenario.source_yaml)
        for topic in topics:
            writer.add_topic(topic, TOPIC_TYPES[topic], to_rosbag2_yaml(qos_for_topic(topic)))
        by_step_events: dict[int, list[dict]] = {}
        for ev in record.events:
            by_step_events.setdefault(ev["step"], []).append(ev)
        commands = iter(record.commands)
        # in publication order: state k, measurement k, estimate k, command k
        measurements = iter(record.measurements)
        estimates = iter(record.estimates)
        if MODEL_TOPIC in topics and record.model_description:  # first, as the sim does
            writer.write_message(MODEL_TOPIC, record.model_description,
                                 _stamp_ns(record.model_description))
        for state in record.states:
            t_ns = _stamp_ns(state)
            if CLOCK_TOPIC in topics:
                writer.write_message(CLOCK_TOPIC, clock_to_dict(t_ns * 1e-9), t_ns)
            if STATE_TOPIC in topics:
                writer.write_message(STATE_TOPIC, state, t_ns)
            for topic, stream in ((MEASUREMENT_TOPIC, measurements), (ESTIMATE_TOPIC, estimates)):
                msg = next(stream, None)
                if msg is not None and topic in topics:
                    writer.write_message(topic, msg, t_ns)
            command = next(commands, None)
            if command is not None and COMMAND_TOPIC in topics:
                writer.write_message(COMMAND_TOPIC, command, t_ns)
            if EVENTS_TOPIC in topics:
                for ev in by_step_events.pop(state["step"], []):
                    writer.write_message(EVENTS_TOPIC, ev, max(t_ns, _stamp_ns(ev)))
        if EVENTS_TOPIC in topics:  # anything stamped after the last state (run_complete)
            for step in sorted(by_step_events):
                for ev in by_step_events[step]:
                    writer.write_message(EVENTS_TOPIC, ev, _stamp_ns(ev))
    return path


