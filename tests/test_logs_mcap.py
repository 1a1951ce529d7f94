"""MCAP logs tested like a file format (STYLE 8): write, read back with independent readers
(rosbags, mcap-ros2-support) and compare decoded field values, never bytes."""

from __future__ import annotations

import dataclasses
import os
import selectors
import signal
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # tests run without an installed tethersim
    sys.path.insert(0, str(REPO))

from tether_sim.logs import (  # noqa: E402
    LogError,
    LogExistsError,
    LogFormatError,
    LogNotFoundError,
    LogWriteError,
    McapLogWriter,
    MessageDefinitionError,
    TruncatedLogWarning,
    build_ros2msg_schema,
    find_msg_file,
    install_signal_close,
    message_to_dict,
    open_log,
)
from tether_msgs_py.qos import QosSpec, to_rosbag2_yaml  # noqa: E402

STATE, COMMAND, EVENTS, CLOCK = "/tether/state", "/tether/command", "/tether/events", "/clock"
TYPES = {
    STATE: "tether_msgs/msg/TetherState",
    COMMAND: "tether_msgs/msg/ActuatorCommand",
    EVENTS: "tether_msgs/msg/Event",
    CLOCK: "rosgraph_msgs/msg/Clock",
}
SCENARIO_YAML = textwrap.dedent(
    """\
    # dumbbell3d retrieval, Abel 2006 (001)
    model: dumbbell3d
    parameters: {mass_kg: [1000.0, 50.0], EA_N: 1.0e5}
    initial: {theta_rad: 0.1, phi_rad: -0.05, r_m: 2.0e4}
    note: "θ, φ in rad; trailing spaces kept   "
    """
)
DT_NS = 500_000_000  # control period 0.5 s


def stamp(step: int, base_sec: int = 0) -> dict:
    ns = step * DT_NS
    return {"stamp": {"sec": base_sec + ns // 10**9, "nanosec": ns % 10**9},
            "frame_id": "orbit_lvlh"}


def state_msg(step: int) -> dict:
    """A fully populated TetherState (every field set, so decoded == written exactly)."""
    return {
        "header": stamp(step, base_sec=-2),  # negative seconds: int32 sec must survive
        "step": step if step != 3 else 2**64 - 1,
        "run_id": "5f2b9c4e0a1d4e7f9a3b6c8d0e2f4a6b",
        "model": "dumbbell3d",
        "coordinate_names": ["theta", "phi", "r"],
        "q": [0.1 - 1e-3 * step, -0.05, 2.0e4 + step],
        "q_dot": [1e-300, -1.2345678901234567e5, 5e-324],
        "tether_names": ["main"],
        "tension": [1.5e3 * step],
        "length": [20000.000000000004],
        "unstretched_length": [19999.5],
        "length_rate": [-0.25],
        "orbit_radius": 6.878137e6,
        "true_anomaly": 0.0011313 * step,
        "semi_major_axis": 6.878137e6,
        "eccentricity": 0.01,
        "energy": -1.2345678901234567e5,
        "angular_momentum": 3.5e12,
        "output_names": ["orbit_rate_rad_s", "slack_flag"],
        "outputs": [0.0011313, -0.0],
        "input_names": ["tension_N", "thrust_out_of_plane_N"],
        "applied_inputs": [1.5e3 * max(step - 1, 0), -0.0],
        "applied_command_step": step - 1,
    }


def command_msg(step: int) -> dict:
    return {
        "header": stamp(step),
        "step": step,
        "run_id": "5f2b9c4e0a1d4e7f9a3b6c8d0e2f4a6b",
        "controller": "lyapunov",
        "mode": "retrieve",
        "channel_names": ["tension_N", "thrust_out_of_plane_N"],
        "values": [12.5 + step, -0.25],
        "saturated": [step % 2 == 0, True],
    }


def event_msg(step: int) -> dict:
    return {
        "header": stamp(step),
        "step": step,
        "run_id": "5f2b9c4e0a1d4e7f9a3b6c8d0e2f4a6b",
        "kind": "slack",
        "source": "sim",
        "detail": "tether 'main' went slack",
        "value_names": ["tension_N"],
        "values": [0.0],
    }


def clock_msg(step: int) -> dict:
    return {"clock": stamp(step)["stamp"]}


def expected_messages(n_steps: int = 8) -> list[tuple[str, int, dict]]:
    out = []
    for k in range(n_steps):
        t = k * DT_NS
        out += [(CLOCK, t, clock_msg(k)), (STATE, t, state_msg(k)),
                (COMMAND, t + 1000, command_msg(k))]
        if k == 5:
            out.append((EVENTS, t + 2000, event_msg(k)))
    return out


def write_log(path: Path, messages, **kwargs) -> None:
    metadata = {"run": {"id": "test-001", "git": "c5491da"}}
    with McapLogWriter(path, metadata=metadata, **kwargs) as writer:
        for topic, type_name in TYPES.items():
            qos = to_rosbag2_yaml(QosSpec(depth=100)) if topic == STATE else None
            writer.add_topic(topic, type_name, qos)
        writer.add_scenario(SCENARIO_YAML)
        for topic, t, msg in messages:
            writer.write_message(topic, msg, t)


def plain(value):
    """rosbags/mcap decoded message -> dicts and lists (independent of tether_sim.logs)."""
    if dataclasses.is_dataclass(value):
        fields = [  # rosbags adds __msgtype__ and constants (UPPER_CASE) as dataclass fields
            f.name for f in dataclasses.fields(value)
            if not f.name.startswith("__") and not f.name.isupper()
        ]
        return {name: plain(getattr(value, name)) for name in fields}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, list):
        return [plain(v) for v in value]
    if hasattr(type(value), "__slots__") and hasattr(value, "__dict__"):
        return {name: plain(getattr(value, name)) for name in type(value).__slots__}
    return value


@pytest.fixture
def log_path(tmp_path) -> Path:
    path = tmp_path / "run.mcap"
    write_log(path, expected_messages(), chunk_size=2048)  # several chunks
    return path


# -- schema --------------------------------------------------------------------------------------


def test_schema_is_msg_text_with_dependencies_appended():
    text = build_ros2msg_schema("tether_msgs/msg/TetherState")
    own = (REPO / "tether_msgs/msg/TetherState.msg").read_text()
    sep = "\n" + "=" * 80 + "\n"
    assert text.startswith(own)
    assert text.count(sep) == 2
    assert sep + "MSG: std_msgs/Header\n" in text
    assert sep + "MSG: builtin_interfaces/Time\n" in text
    assert "int32 sec" in text.split("MSG: builtin_interfaces/Time\n")[1]
    clock = build_ros2msg_schema("rosgraph_msgs/Clock")
    assert clock.count(sep) == 1 and "MSG: builtin_interfaces/Time" in clock


def test_search_order_repo_first_then_share_then_builtin(tmp_path, monkeypatch):
    assert find_msg_file("tether_msgs/msg/TetherState") == REPO / "tether_msgs/msg/TetherState.msg"
    assert find_msg_file("std_msgs/Header") == Path(sys.prefix) / "share/std_msgs/msg/Header.msg"
    monkeypatch.setattr(sys, "prefix", str(tmp_path))  # no share dir, no ament index
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    assert find_msg_file("std_msgs/Header") is None
    assert build_ros2msg_schema("rosgraph_msgs/msg/Clock") == (
        "builtin_interfaces/Time clock\n\n" + "=" * 80 + "\nMSG: builtin_interfaces/Time\n"
        "int32 sec\nuint32 nanosec\n"
    )


def test_extra_msg_dirs_and_same_package_types(tmp_path):
    from rosbags.highlevel import AnyReader

    msg_dir = tmp_path / "defs/demo_msgs/msg"
    msg_dir.mkdir(parents=True)
    (msg_dir / "Sample.msg").write_text("float64 t  # s\nstring label 'a # not a comment'\n")
    (msg_dir / "Probe.msg").write_text(
        "int32 LIMIT=3  # constant, not a field\n"
        "std_msgs/Header header\nSample[] samples\nSample best\n"
    )
    probe = {
        "header": stamp(1),
        "samples": [{"t": 0.5, "label": "x"}, {"t": -1e-300, "label": "y # z"}],
        "best": {"t": 2.0, "label": ""},
    }
    path = tmp_path / "probe.mcap"
    with McapLogWriter(path, msg_dirs=[tmp_path / "defs"]) as writer:
        writer.add_topic("/probe", "demo_msgs/Probe")
        writer.write_message("/probe", probe, 7)
    assert [message_to_dict(m) for _, _, m in open_log(path).messages()] == [probe]
    with AnyReader([path]) as reader:
        assert [plain(reader.deserialize(raw, c.msgtype))
                for c, _, raw in reader.messages()] == [probe]


# -- round trips -----------------------------------------------------------------------------------


def test_own_reader_roundtrip(log_path):
    expected = expected_messages()
    log = open_log(log_path)
    assert log.complete and log.profile == "ros2" and log.library.startswith("tethersim/")
    topics = log.topics()
    assert {t: info.type_name for t, info in topics.items()} == TYPES
    assert {t: info.message_count for t, info in topics.items()} == {
        STATE: 8, COMMAND: 8, EVENTS: 1, CLOCK: 8
    }
    assert "reliability: reliable" in topics[STATE].offered_qos_profiles
    got = [(topic, t, message_to_dict(msg)) for topic, t, msg in log.messages()]
    assert got == expected
    first_state = next(m for _, _, m in log.messages(STATE))
    assert first_state.header.stamp.sec == -2 and first_state.q[2] == 2.0e4
    assert [t for t, _, _ in log.messages([EVENTS])] == [EVENTS]


def test_rosbags_reads_and_decodes_from_embedded_schemas(log_path):
    from rosbags.highlevel import AnyReader
    from rosbags.interfaces import QosReliability

    with AnyReader([log_path]) as reader:  # types come from the file: EMPTY typestore
        assert "tether_msgs/msg/TetherState" in reader.typestore.fielddefs
        got = [
            (conn.topic, t, plain(reader.deserialize(raw, conn.msgtype)))
            for conn, t, raw in reader.messages()
        ]
        state_conn = next(c for c in reader.connections if c.topic == STATE)
        assert state_conn.ext.offered_qos_profiles[0].reliability == QosReliability.RELIABLE
        assert state_conn.ext.offered_qos_profiles[0].depth == 100
    assert sorted(got, key=lambda m: m[1]) == sorted(expected_messages(), key=lambda m: m[1])


def test_mcap_ros2_reader_decodes(log_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the module warns on import
        from mcap_ros2.reader import read_ros2_messages
    got = [(m.channel.topic, m.log_time_ns, plain(m.ros_msg))
           for m in read_ros2_messages(str(log_path))]
    assert got == expected_messages()


def test_numpy_input_and_raw_cdr_path_decode_equal(tmp_path):
    path = tmp_path / "np.mcap"
    msg = state_msg(1)
    as_numpy = {**msg, "q": np.array(msg["q"]), "q_dot": np.asarray(msg["q_dot"]),
                "step": np.uint64(1)}
    with McapLogWriter(path, metadata=None) as writer:
        writer.add_topic(STATE, TYPES[STATE])
        writer.write_message(STATE, as_numpy, 1)
        writer.write(STATE, writer.encode(STATE, msg), 2, publish_time_ns=1)
    decoded = [message_to_dict(m) for _, _, m in open_log(path).messages()]
    assert decoded == [msg, msg]


def test_metadata_roundtrip(log_path):
    log = open_log(log_path)
    assert log.scenario_yaml() == SCENARIO_YAML
    assert log.metadata() == {
        "run": {"id": "test-001", "git": "c5491da"}, "scenario": {"yaml": SCENARIO_YAML}
    }


# -- robustness: signals, kill, truncation ---------------------------------------------------------

CHILD = textwrap.dedent(
    """
    import signal, sys
    sys.path.insert(0, {repo!r})
    from tether_sim.logs import McapLogWriter, install_signal_close
    signal.signal(signal.SIGINT, signal.default_int_handler)  # even if started with SIGINT ignored
    writer = McapLogWriter(sys.argv[1], chunk_size=4096)
    writer.add_topic("/tether/state", "tether_msgs/msg/TetherState")
    writer.add_scenario("model: dumbbell3d\\n")
    if sys.argv[2] == "signal":
        install_signal_close(writer)
    step = 0
    try:
        while True:
            writer.write_message("/tether/state",
                                 {{"step": step, "q": [0.1, -2.5e-7, step * 1.5]}}, step)
            step += 1
            if step % 100 == 0 and sys.argv[2] == "flush":
                writer.flush()
                print("flushed", writer.message_count, flush=True)
            elif step == 300:
                print("ready", flush=True)
    finally:
        print("written", writer.message_count, flush=True)
    """
)


def _spawn(tmp_path: Path, out: Path, mode: str) -> subprocess.Popen:
    script = tmp_path / "child.py"
    script.write_text(CHILD.format(repo=str(REPO)))
    return subprocess.Popen(
        [sys.executable, str(script), str(out), mode],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )


def _wait_for_line(proc: subprocess.Popen, prefix: str, timeout_s: float = 60.0) -> str:
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    while sel.select(timeout_s):
        line = proc.stdout.readline()
        if not line:
            break
        if line.startswith(prefix):
            return line
    stderr = proc.stderr.read() if proc.poll() is not None else ""
    raise AssertionError(f"child never printed {prefix!r}; stderr: {stderr}")


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=10)


@pytest.mark.parametrize(
    "signum, returncode", [(signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGINT, None)]
)
def test_signal_leaves_complete_file_rosbags_reads_fully(tmp_path, signum, returncode):
    from rosbags.highlevel import AnyReader

    out = tmp_path / "rec.mcap"
    proc = _spawn(tmp_path, out, "signal")
    try:
        _wait_for_line(proc, "ready")
        os.kill(proc.pid, signum)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        _kill_group(proc)
    if returncode is not None:
        assert proc.returncode == returncode, stderr
    else:  # SIGINT: KeyboardInterrupt, Python then exits by SIGINT or with status 130
        assert proc.returncode in (-signal.SIGINT, 130), stderr
    written = int(stdout.split("written")[-1])
    assert written >= 300
    assert out.exists() and not out.with_name("rec.mcap.part").exists()
    with AnyReader([out]) as reader:
        steps = [reader.deserialize(raw, c.msgtype).step for c, _, raw in reader.messages()]
    assert steps == list(range(written))
    assert open_log(out).scenario_yaml() == "model: dumbbell3d\n"


def test_signal_inside_a_writer_call_is_deferred_to_its_end(tmp_path):
    path = tmp_path / "d.mcap"
    writer = McapLogWriter(path)
    writer.add_topic(CLOCK, TYPES[CLOCK])
    writer.write_message(CLOCK, clock_msg(1), 1)
    restore = install_signal_close(writer, signals=(signal.SIGUSR1,))  # previous: SIG_DFL
    try:
        with pytest.raises(SystemExit) as exc:
            with writer._guard():  # stands in for a write() the signal interrupts
                signal.raise_signal(signal.SIGUSR1)
                assert not writer.closed  # the record in progress is not cut
        assert exc.value.code == 128 + signal.SIGUSR1
        assert writer.closed and writer.closed_by_signal == signal.SIGUSR1
        writer.write_message(CLOCK, clock_msg(2), 2)  # late writes from other threads: dropped
        assert writer.dropped_after_close == 1
    finally:
        restore()
    assert [t for _, t, _ in open_log(path).messages()] == [1]
    assert signal.getsignal(signal.SIGUSR1) == signal.SIG_DFL
    other = McapLogWriter(tmp_path / "e.mcap")
    with other._guard():  # a hand-written handler calling close() mid-call
        other.close()
        assert not other.closed
    assert other.closed and open_log(tmp_path / "e.mcap").complete


def test_sigkill_leaves_part_file_read_up_to_damage(tmp_path):
    out = tmp_path / "rec.mcap"
    proc = _spawn(tmp_path, out, "flush")
    try:
        flushed = int(_wait_for_line(proc, "flushed").split()[1])
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        _kill_group(proc)
    part = out.with_name("rec.mcap.part")
    assert part.exists() and not out.exists()
    with pytest.warns(TruncatedLogWarning, match="did not close"):
        log = open_log(part)
    assert not log.complete
    steps = [m.step for _, _, m in log.messages()]
    assert len(steps) >= flushed and steps == list(range(len(steps)))
    assert log.topics()["/tether/state"].message_count == len(steps)
    assert log.scenario_yaml() == "model: dumbbell3d\n"


@pytest.mark.parametrize("fraction", [0.3, 0.6, 0.97, 1.1])
def test_truncated_copy_yields_a_correct_prefix(tmp_path, fraction):
    expected = expected_messages(40)
    full = tmp_path / "full.mcap"
    write_log(full, expected, chunk_size=1024, compression="none")
    data = full.read_bytes()
    summary_start = int.from_bytes(data[-28:-20], "little")  # Footer: opcode, length, summary_start
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(summary_start * fraction)])
    with pytest.warns(TruncatedLogWarning, match="does not end with a footer"):
        log = open_log(cut)
    got = [(topic, t, message_to_dict(m)) for topic, t, m in log.messages()]
    if fraction < 1:  # cut in the data section: a strict prefix
        assert 0 < len(got) < len(expected) and got == expected[: len(got)]
    else:  # cut in the summary: every message is still there
        assert got == expected
    assert sum(info.message_count for info in log.topics().values()) == len(got)


# -- errors ----------------------------------------------------------------------------------------


def test_reader_errors(tmp_path, log_path):
    with pytest.raises(LogNotFoundError, match="does not exist"):
        open_log(tmp_path / "missing.mcap")
    assert issubclass(LogNotFoundError, FileNotFoundError)
    assert issubclass(LogFormatError, ValueError)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(LogFormatError, match="empty"):
        open_log(empty)
    text = tmp_path / "notes.mcap"
    text.write_text("model: dumbbell3d\n")
    with pytest.raises(LogFormatError, match="not an MCAP file"):
        open_log(text)
    stub = tmp_path / "stub.mcap"
    stub.write_bytes(log_path.read_bytes()[:12])
    with pytest.raises(LogFormatError, match="header record is unreadable"):
        open_log(stub)
    with pytest.raises(LogFormatError, match="is a directory"):
        open_log(tmp_path)
    with pytest.raises(LogError, match=r"\['/nope'\] not in"):
        list(open_log(log_path).messages(["/nope"]))



def _in_a_thread(fn, timeout_s: float = 10.0):
    """fn() in a daemon thread: ('ok', value) / ('raised', exception), or ('hung', None)."""
    import threading

    out = []

    def call():
        try:
            out.append(("ok", fn()))
        except BaseException as exc:  # reported to the test, not handled
            out.append(("raised", exc))

    thread = threading.Thread(target=call, daemon=True)
    thread.start()
    thread.join(timeout_s)
    return out[0] if out else ("hung", None)


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_reader_refuses_files_that_are_not_regular(tmp_path, kind):
    """A FIFO as the log hung open_log (and analyze, export, replay) in open(); /dev/zero was
    read as a file. Both are refused at once (found by tests/test_fuzz.py, the mcap target)."""
    if kind == "fifo":
        path = tmp_path / "run.mcap"
        os.mkfifo(path)
    else:
        path = Path("/dev/zero")
    outcome, value = _in_a_thread(lambda: open_log(path))
    if outcome == "hung":  # let the hung open() return, so the thread ends
        with open(path, "wb"):
            pass
    assert outcome == "raised" and isinstance(value, LogFormatError), (outcome, value)
    assert "not a regular file" in str(value)


def test_reader_command_publishers_record_nested_too_deep(tmp_path):
    """A command-publishers record of JSON nested 3,000 deep raised RecursionError from
    command_publishers(), not LogFormatError (found by the mcap fuzz target)."""
    from mcap.writer import Writer

    from tether_sim.logs.command_publishers import COMMAND_PUBLISHERS_METADATA

    path = tmp_path / "deep.mcap"
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library="test")
        writer.add_metadata(COMMAND_PUBLISHERS_METADATA,
                            {"integrated_node": "x", "nodes": '["x"]', "runs": "[" * 3000})
        writer.finish()
    with pytest.raises(LogFormatError, match="does not parse"):
        open_log(path).command_publishers()



def test_reader_checks_the_summary_crc(tmp_path, log_path):
    """A byte flipped in a Schema record of the summary (which the mcap library does not check
    against the footer's CRC) changed the schema every message was decoded with: events had no
    `source` (AttributeError in RunData; found by the mcap fuzz target). The log is now read as
    damaged, in file order with the data section's own schemas."""
    data = bytearray(log_path.read_bytes())
    at = data.rindex(b"string source")  # the last: the summary's copy of the Event schema
    data[at + len("string ")] ^= 0x01  # 'source' -> 'rource'
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    with pytest.warns(TruncatedLogWarning, match="does not match the footer's CRC"):
        log = open_log(damaged)
    assert not log.complete
    assert log.topics()[EVENTS].message_count == 1
    events = [m for _, _, m in log.messages([EVENTS])]
    assert [e.source for e in events] == ["sim"]
    assert [(t, ns, message_to_dict(m)) for t, ns, m in log.messages()] == expected_messages()


def test_reader_rejects_other_profile_and_missing_scenario(tmp_path):
    from mcap.writer import Writer

    other = tmp_path / "json.mcap"
    with open(other, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="test")
        w.finish()
    with pytest.raises(LogFormatError, match="profile ''; expected 'ros2'"):
        open_log(other)
    bare = tmp_path / "bare.mcap"
    McapLogWriter(bare).close()
    with pytest.raises(LogFormatError, match="has no scenario"):
        open_log(bare).scenario_yaml()


def test_writer_rejects_bad_input_and_writes_nothing_of_it(tmp_path):
    path = tmp_path / "w.mcap"
    writer = McapLogWriter(path)
    writer.add_topic(STATE, TYPES[STATE])
    writer.write_message(STATE, state_msg(0), 0)
    bad = [
        (dict(state_msg(1), tensions=[1.0]), r"unknown field\(s\) \['tensions'\]"),
        (dict(state_msg(1), step=-1), r"step = -1 is out of range for uint64"),
        (dict(state_msg(1), q=[0.1, "x"]), r"q\[1\] = 'x' \(str\) is not a valid float64"),
        (dict(state_msg(1), step=1.5), r"step = 1.5 \(float\) is not a valid uint64"),
        (dict(state_msg(1), coordinate_names="theta"), r"coordinate_names must be a sequence"),
        (dict(state_msg(1), header={"stamp": {"sec": 2**31}}),
         r"stamp.sec = 2147483648 is out of range"),
    ]
    for msg, match in bad:
        with pytest.raises(LogWriteError, match=match):
            writer.write_message(STATE, msg, 1)
    with pytest.raises(LogWriteError, match="call add_topic first"):
        writer.write_message(COMMAND, command_msg(0), 1)
    with pytest.raises(LogWriteError, match="already has type"):
        writer.add_topic(STATE, TYPES[COMMAND])
    with pytest.raises(LogWriteError, match="absolute ROS name"):
        writer.add_topic("tether/state", TYPES[STATE])
    with pytest.raises(MessageDefinitionError, match="not of the form 'pkg/msg/Name'"):
        writer.add_topic("/x", "TetherState")
    with pytest.raises(MessageDefinitionError,
                       match="no .msg definition for 'tether_msgs/msg/Nope'"):
        writer.add_topic("/x", "tether_msgs/msg/Nope")
    with pytest.raises(LogWriteError, match="log_time_ns = -5"):
        writer.write(STATE, writer.encode(STATE, state_msg(1)), -5)
    with pytest.raises(LogWriteError, match="must be CDR bytes"):
        writer.write(STATE, b"\x00", 5)
    with pytest.raises(LogWriteError, match="mapping of str to str"):
        writer.add_metadata("run", {"id": 1})
    writer.close()
    writer.close()  # idempotent
    with pytest.raises(LogWriteError, match="is closed"):
        writer.write_message(STATE, state_msg(1), 1)
    log = open_log(path)
    assert log.topics()[STATE].message_count == 1
    assert [message_to_dict(m) for _, _, m in log.messages()] == [state_msg(0)]


def test_writer_refuses_to_clobber(tmp_path, log_path):
    with pytest.raises(LogExistsError, match="already exists"):
        McapLogWriter(log_path)
    part = tmp_path / "p.mcap.part"
    part.write_bytes(b"partial")
    with pytest.raises(LogExistsError, match="partial log from an interrupted recording"):
        McapLogWriter(tmp_path / "p.mcap")
    with pytest.raises(LogWriteError, match="compression = 'gzip'"):
        McapLogWriter(tmp_path / "c.mcap", compression="gzip")
    assert not (tmp_path / "c.mcap.part").exists()
    McapLogWriter(log_path, overwrite=True, compression="lz4").close()
    assert open_log(log_path).topics() == {}


def test_abort_leaves_nothing(tmp_path):
    writer = McapLogWriter(tmp_path / "a.mcap")
    writer.add_topic(CLOCK, TYPES[CLOCK])
    writer.write_message(CLOCK, clock_msg(1), 1)
    writer.abort()
    assert list(tmp_path.iterdir()) == []


# -- the ROS path: rclpy-serialized CDR written raw ------------------------------------------------


def test_rclpy_serialized_bytes_decode_equal(tmp_path):
    pytest.importorskip("rclpy")
    from rclpy.serialization import serialize_message
    from rosbags.highlevel import AnyReader
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    arr = Float64MultiArray()
    arr.layout.dim = [MultiArrayDimension(label="coord", size=3, stride=3)]
    arr.layout.data_offset = 1
    arr.data = [1e-300, -1.2345678901234567e5, 2.0e4]
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = -3, 999_999_999
    expected = {
        "/array": {"layout": {"dim": [{"label": "coord", "size": 3, "stride": 3}],
                              "data_offset": 1},
                   "data": [1e-300, -1.2345678901234567e5, 2.0e4]},
        CLOCK: {"clock": {"sec": -3, "nanosec": 999_999_999}},
    }
    path = tmp_path / "ros.mcap"
    with McapLogWriter(path) as writer:
        writer.add_topic("/array", "std_msgs/msg/Float64MultiArray")
        writer.add_topic(CLOCK, TYPES[CLOCK])
        writer.write("/array", serialize_message(arr), 1)
        writer.write(CLOCK, serialize_message(clock), 2)
        writer.write_message("/array", expected["/array"], 3)  # in-process encoder, same topic
    with AnyReader([path]) as reader:
        got = [(c.topic, plain(reader.deserialize(raw, c.msgtype)))
               for c, _, raw in reader.messages()]
    assert got == [("/array", expected["/array"]), (CLOCK, expected[CLOCK]),
                   ("/array", expected["/array"])]

    try:
        from tether_msgs.msg import TetherState
    except ImportError:
        pytest.skip("tether_msgs is not built: TetherState via rclpy not checked")
    ros_state = TetherState()
    msg = state_msg(3)
    for name, value in msg.items():
        if name != "header":
            setattr(ros_state, name, value)
    ros_state.header.stamp.sec = msg["header"]["stamp"]["sec"]
    ros_state.header.stamp.nanosec = msg["header"]["stamp"]["nanosec"]
    ros_state.header.frame_id = msg["header"]["frame_id"]
    path2 = tmp_path / "ros_state.mcap"
    with McapLogWriter(path2) as writer:
        writer.add_topic(STATE, TYPES[STATE])
        writer.write(STATE, serialize_message(ros_state), 1)
        writer.write_message(STATE, msg, 2)
    with AnyReader([path2]) as reader:
        decoded = [plain(reader.deserialize(raw, c.msgtype)) for c, _, raw in reader.messages()]
    assert decoded == [msg, msg]
