"""The log's record of who published each command (tether_sim.logs.command_publishers)."""

from __future__ import annotations

import pytest

from tether_sim.logs import McapLogWriter, open_log
from tether_sim.logs.command_publishers import (COMMAND_PUBLISHERS_METADATA, CommandPublishers,
                                                PublisherRuns)


def test_runs_name_every_sequence_and_merge_one_node_s_publishers():
    runs = PublisherRuns()
    for gid in [b"a"] * 3 + [b"r"] + [b"a"] * 2 + [b"b"] * 2 + [None]:
        runs.add(gid)
    names = {b"a": "ctrl", b"r": "rogue", b"b": "ctrl"}  # b: the controller restarted
    record = runs.record(names.get, "ctrl")
    assert record["integrated_node"] == "ctrl"
    publishers = CommandPublishers.from_record(record)
    assert [publishers.of(q) for q in range(9)] == (
        ["ctrl"] * 3 + ["rogue"] + ["ctrl"] * 4 + ["(unknown)"])
    assert record["runs"] == "[[0,3,0],[3,1,1],[4,4,0],[8,1,2]]"  # a and b merged
    assert publishers.of(99) == "(unknown)"


def test_a_damaged_record_is_an_error_naming_it():
    with pytest.raises(ValueError, match=COMMAND_PUBLISHERS_METADATA):
        CommandPublishers.from_record({"nodes": "[", "runs": "[]"})


def _command(step: int) -> dict:
    return {"header": {"stamp": {"sec": step, "nanosec": 0}, "frame_id": ""}, "step": step,
            "run_id": "r", "controller": "c", "mode": "m", "channel_names": ["tension_N"],
            "values": [1.0], "saturated": [False]}


@pytest.mark.parametrize("by_signal", [False, True])
def test_the_writer_adds_the_record_when_it_closes(tmp_path, by_signal):
    """Written at close, also by the signal path (the recorder's usual end is SIGTERM or its
    own close); the reader returns it keyed on MCAP sequence."""
    runs = PublisherRuns()
    path = tmp_path / "log.mcap"
    writer = McapLogWriter(path)
    writer.add_topic("/tether/command", "tether_msgs/msg/ActuatorCommand")
    writer.add_closing_metadata(COMMAND_PUBLISHERS_METADATA,
                                lambda: runs.record({b"g": "ctrl"}.get, "ctrl"))
    for step in range(3):
        writer.write_message("/tether/command", _command(step), step, step)
        runs.add(b"g" if step != 1 else b"x")
    if by_signal:
        writer._close_on_signal(15, lambda: None)
    else:
        writer.close()
    log = open_log(path)
    publishers = log.command_publishers()
    assert publishers.integrated_node == "ctrl"
    seen = [(m.sequence, publishers.of(m.sequence)) for m in log.sequenced_messages()]
    assert seen == [(0, "ctrl"), (1, "(unknown)"), (2, "ctrl")]


def test_a_failing_provider_loses_its_record_not_the_log(tmp_path):
    path = tmp_path / "log.mcap"
    writer = McapLogWriter(path)
    writer.add_closing_metadata(COMMAND_PUBLISHERS_METADATA, lambda: 1 / 0)
    writer.close()
    assert open_log(path).command_publishers() is None
