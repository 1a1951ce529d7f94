"""The ROS 2 nodes one at a time: the hot-path CDR codec, parameter errors, start-up timeout,
replay. Every process a test starts is stopped and checked gone (tests/ros_helpers.py).
"""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import ActuatorCommand, TetherState
except ImportError:
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from ros_helpers import (CONTROLLER_MODULE, RECORDER_MODULE, REPO, RETRIEVAL, SIM_MODULE,  # noqa: E402
                         NodeProcesses, domain_for, ros_env, write_scenario, write_small_log)

from tether_sim.core.plant import build_plant
from tether_msgs_py import cdr  # noqa: E402
from tether_msgs_py.cdr import header_stamp_ns  # noqa: E402
from tether_base.scenario import load_scenario  # noqa: E402
from tether_msgs_py.convert import command_to_msg, state_to_msg, time_to_ns  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def snapshot():
    scenario = load_scenario(RETRIEVAL)
    plant = build_plant(scenario, run_id="3b1f0c")
    plant.advance(np.array([3000.0, 0.25]))
    snap = plant.snapshot()
    assert snap.run_id == "3b1f0c" and snap.applied_inputs.tolist() == [3000.0, 0.25]
    return snap


# ---- the CDR codec against rclpy's own serialization (decoded fields, not bytes: the padding
# bytes rclpy leaves are not zeroed) ---------------------------------------------------------

def test_state_encoder_matches_rclpy(snapshot):
    sec, nsec = divmod(time_to_ns(snapshot.time_s), 1_000_000_000)
    mine = deserialize_message(cdr.StateEncoder(snapshot).encode(snapshot, sec, nsec), TetherState)
    ref = state_to_msg(snapshot)
    for name in TetherState.get_fields_and_field_types():
        a, b = getattr(mine, name), getattr(ref, name)
        if name == "header":
            assert ((a.stamp.sec, a.stamp.nanosec, a.frame_id)
                    == (b.stamp.sec, b.stamp.nanosec, b.frame_id))
        else:
            assert list(a) == list(b) if not isinstance(a, (str, int, float)) else a == b, name


def test_state_decoder_matches_rclpy(snapshot):
    data = serialize_message(state_to_msg(snapshot))
    sec, nsec, step, run_id, q, q_dot, names, outputs = cdr.decode_state_inputs(data)
    ns = time_to_ns(snapshot.time_s)
    assert (sec, nsec, step, run_id) == (ns // 10**9, ns % 10**9, snapshot.step, snapshot.run_id)
    assert list(q) == snapshot.q.tolist() and list(q_dot) == snapshot.q_dot.tolist()
    assert names == list(snapshot.output_names) and list(outputs) == snapshot.outputs.tolist()
    assert header_stamp_ns(data) == ns


def test_command_codec_matches_rclpy():
    from tether_base.controller import Command

    cmd = Command(("tension_N", "thrust_out_of_plane_N"), np.array([12.5, -0.03125]),
                  np.array([False, True]), "retrieve")
    ref = command_to_msg(42, 42.5, "lyapunov", cmd)
    ref.run_id = "run-7"
    mine = deserialize_message(cdr.CommandEncoder("lyapunov", cmd.channel_names).encode(
        42, 500_000_000, 42, "retrieve", cmd.values, cmd.saturated, "run-7"), ActuatorCommand)
    for name in ("step", "run_id", "controller", "mode"):
        assert getattr(mine, name) == getattr(ref, name)
    assert (mine.header.stamp.sec, mine.header.stamp.nanosec) == (42, 500_000_000)
    assert list(mine.channel_names) == list(ref.channel_names)
    assert list(mine.values) == list(ref.values) and list(mine.saturated) == list(ref.saturated)
    assert cdr.decode_command(serialize_message(ref)) == (42, "run-7", list(ref.channel_names),
                                                          tuple(ref.values))


def test_clock_encoding_matches_rclpy():
    from rosgraph_msgs.msg import Clock

    msg = deserialize_message(cdr.encode_clock(7, 123), Clock)
    assert (msg.clock.sec, msg.clock.nanosec) == (7, 123)


def test_decoders_reject_foreign_bytes():
    with pytest.raises(cdr.CdrError, match="little-endian"):
        cdr.decode_command(b"\x00\x00\x00\x00" + bytes(40))
    with pytest.raises(cdr.CdrError, match="truncated"):
        cdr.decode_state_inputs(serialize_message(TetherState())[:20])


def _all_fields(msg, codec) -> dict:
    """{dotted path: value} of a generated message, for every wire field of the codec."""
    out = {}
    for path in codec.paths:
        value = msg
        for part in path.split("."):
            value = getattr(value, part)
        out[path] = value
    return out


def _same(a, b) -> bool:
    """Equal values, doubles compared by their bits (NaN, -0.0)."""
    import struct

    if isinstance(a, float) or isinstance(b, float):
        return struct.pack("<d", a) == struct.pack("<d", b)
    if isinstance(a, (str, int, bool)):
        return a == b
    a, b = list(a), list(b)
    return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))


def _awkward_messages():
    """Every hot message type with awkward values: NaN, -0.0, subnormals, empty and one-element
    arrays next to each other (an empty sequence is not padded), non-ASCII strings."""
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Header
    from tether_msgs.msg import Event

    header = Header(stamp=Time(sec=2**31 - 1, nanosec=999_999_999), frame_id="lvlh \u00b5")
    state = TetherState(header=header, step=2**64 - 1, model="abcd",
                        coordinate_names=["\u03b8", "r"],
                        q=[], q_dot=[math.nan, -0.0], tether_names=[], tension=[5e-324],
                        length=[], unstretched_length=[1.0, 2.0, 3.0], length_rate=[-math.inf],
                        orbit_radius=6.878e6, true_anomaly=-0.0, semi_major_axis=math.inf,
                        eccentricity=math.nan, energy=-1.25e9, angular_momentum=1e-300,
                        output_names=["x"], outputs=[])
    command = ActuatorCommand(header=header, step=3, controller="c", mode="", channel_names=["a"],
                              values=[], saturated=[True, False, True])
    event = Event(header=header, step=1, kind="slack", source="sim", detail="",
                  value_names=[], values=[1.0 / 3.0])
    return [state, command, event, Clock(clock=Time(sec=7, nanosec=123))]


@pytest.mark.parametrize("index", range(4),
                         ids=["TetherState", "ActuatorCommand", "Event", "Clock"])
def test_generic_codec_both_directions_against_rclpy(index):
    """The layout and the decoder built from the .msg field list agree with rclpy on every
    field of every hot message type (rclpy's bytes are decoded, ours deserialized by rclpy)."""
    msg = _awkward_messages()[index]
    full = f"{type(msg).__module__.split('.')[0]}/msg/{type(msg).__name__}"
    codec = cdr.codec(full)
    values = _all_fields(msg, codec)
    decoded = codec.decoder(codec.paths)(serialize_message(msg))
    for path, got in zip(codec.paths, decoded):
        assert _same(got, values[path]), path
    # every field fixed (constants) and every number a slot give the same message
    constants = codec.layout(fixed=values)
    mine = deserialize_message(constants.pack(constants.template), type(msg))
    assert all(_same(v, _all_fields(mine, codec)[p]) for p, v in values.items())
    numbers = {f.path: (1 if f.kind == "scalar" else len(values[f.path])) for f in codec.fields
               if f.kind != "string" and not f.is_string}
    lay = codec.layout(fixed={p: v for p, v in values.items() if p not in numbers}, slots=numbers)
    args = list(lay.template)
    for path, (i, n) in lay.slots.items():
        args[i:i + n] = [values[path]] if codec.field(path).kind == "scalar" else list(values[path])
    mine = deserialize_message(lay.pack(args), type(msg))
    assert all(_same(v, _all_fields(mine, codec)[p]) for p, v in values.items())


# ---- parameter errors and start-up ---------------------------------------------------------

def _run_node(tmp_path, request, module: str, *ros_args: str, timeout_s: float = 60.0):
    env = ros_env(domain_for(request.node.nodeid))
    with NodeProcesses(env, tmp_path / "logs") as procs:
        procs.start("node", module, *ros_args)
        code = procs.wait("node", timeout_s)
        return code, procs.log("node")


def test_a_node_without_a_run_takes_the_installed_scenario_or_names_the_parameter(request):
    import rclpy

    from tether_base.node.runtime import NodeParameterError
    from tether_base.node.spec import installed_scenario, run_spec_of

    installed = installed_scenario()  # scripts/setup.sh installed the share
    assert installed.endswith("share/tether_sim/config/scenarios/retrieval.yaml")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_for(request.node.nodeid))
    try:
        node = rclpy.create_node("sim", context=context)
        assert run_spec_of(node, default_scenario=installed_scenario).name == "retrieval"
        # issue 19: `ros2 param get /sim scenario_file` was '' while it ran the default
        assert node.get_parameter("scenario_file").value == installed
        node.destroy_node()
        node = rclpy.create_node("sim", context=context)
        with pytest.raises(NodeParameterError) as err:
            run_spec_of(node, default_scenario=lambda: "")  # no installed share
        assert "parameter 'scenario_file'" in str(err.value) and "required" in str(err.value)
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    # running the executables with no arguments: tests/test_installed_executables.py


@pytest.mark.parametrize("content", [None, "name: [unclosed\n", "name: x\nmodel: {name: nope}\n"],
                         ids=["missing", "malformed", "invalid"])
def test_sim_with_bad_scenario_file_names_the_parameter(tmp_path, request, content):
    path = tmp_path / "bad.yaml"
    if content is not None:
        path.write_text(content)
    code, out = _run_node(tmp_path, request, SIM_MODULE, "-p", f"scenario_file:={path}")
    assert code == 2
    assert "parameter 'scenario_file'" in out and str(path) in out


@pytest.mark.parametrize("kind", ["missing", "directory", "malformed"])
def test_a_params_file_rclpy_cannot_read_is_one_line_naming_it(tmp_path, request, kind):
    path = {"missing": tmp_path / "nope.yaml", "directory": tmp_path,
            "malformed": tmp_path / "bad.yaml"}[kind]
    if kind == "malformed":
        path.write_text("sim: [unclosed\n")
    code, out = _run_node(tmp_path, request, SIM_MODULE, "--params-file", str(path))
    assert code == 2 and "Traceback" not in out, out
    said = {"missing": "this one is missing", "directory": "this one is a directory",
            "malformed": "this one is not a ROS 2 params file"}[kind]
    assert f"parameter '--params-file' = '{path}'" in out and said in out, out


def test_sim_rejects_an_out_of_range_number(tmp_path, request):
    code, out = _run_node(tmp_path, request, SIM_MODULE, "-p", f"scenario_file:={RETRIEVAL}",
                          "-p", "startup_settle_s:=-3.0")
    assert code == 2 and "parameter 'startup_settle_s'" in out


def test_sim_and_spec_from_two_sources_names_the_parameter(tmp_path, request):
    spec = load_scenario(RETRIEVAL).write(tmp_path / "run_spec.json")
    code, out = _run_node(tmp_path, request, SIM_MODULE, "-p", f"scenario_file:={RETRIEVAL}",
                          "-p", f"run_spec:={spec}")
    assert code == 2 and "parameter 'scenario_file'" in out and "one source" in out


def test_startup_timeout_names_the_missing_nodes(tmp_path, request):
    scenario = write_scenario(tmp_path / "s.yaml", 10.0)
    t0 = time.monotonic()
    code, out = _run_node(tmp_path, request, SIM_MODULE, "-p", f"scenario_file:={scenario}",
                          "-p", "startup_timeout_s:=1.0")
    assert code == 2
    assert "start-up timeout" in out
    assert "'recorder'" in out and "'lyapunov_controller'" in out
    assert time.monotonic() - t0 < 30


def test_controller_with_a_stage_its_law_has_not_names_the_parameter(tmp_path, request):
    code, out = _run_node(tmp_path, request, CONTROLLER_MODULE, "-p",
                          f"scenario_file:={RETRIEVAL}", "-p", "stage:=thruster")
    assert code == 2 and "parameter 'stage'" in out and "'lyapunov'" in out


def test_controller_of_an_uncontrolled_run_names_the_parameter(tmp_path, request):
    scenario = REPO / "config" / "scenarios" / "elevator_retrieval_uncontrolled_5ms.yaml"
    code, out = _run_node(tmp_path, request, "tether_control.nodes.scenario_controller", "-p",
                          f"scenario_file:={scenario}")
    assert code == 2 and "parameter 'scenario_file'" in out and "uncontrolled" in out


def test_lqr_node_on_another_law_names_the_parameter(tmp_path, request):
    """An executable of one law (lqr_controller) refuses a run of another; the generic
    scenario_controller runs any."""
    code, out = _run_node(tmp_path, request, "tether_control.nodes.lqr_controller", "-p",
                          f"scenario_file:={RETRIEVAL}")
    assert code == 2 and "parameter 'scenario_file'" in out and "controller lqr" in out


def test_recorder_without_output_path_names_the_parameter(tmp_path, request):
    code, out = _run_node(tmp_path, request, RECORDER_MODULE)
    assert code == 2 and "parameter 'output_path'" in out


def test_shipped_params_files_load(tmp_path, request):
    """config/params/*.yaml parse and pass validation (the sim then waits for its peers)."""
    params = REPO / "config" / "params"
    scenario = write_scenario(tmp_path / "s.yaml", 10.0)
    code, out = _run_node(tmp_path, request, SIM_MODULE, "--params-file", str(params / "sim.yaml"),
                          "-p", f"scenario_file:={scenario}", "-p", "startup_timeout_s:=0.5")
    assert code == 2 and "start-up timeout" in out
    import yaml

    flat = yaml.safe_load((params / "lyapunov_controller.yaml").read_text())
    p = flat["lyapunov_controller"]["ros__parameters"]
    assert set(p) <= {"use_sim_time", "scenario_file", "controller_name", "command_topic"}
    code, out = _run_node(tmp_path, request, CONTROLLER_MODULE, "--params-file",
                          str(params / "lyapunov_controller.yaml"), "-p", "stage:=nope")
    assert code == 2 and "parameter 'stage'" in out  # the file loaded; the run resolved


# ---- replay --------------------------------------------------------------------------------

def _small_log(path: Path) -> dict:
    return {"states": write_small_log(path).states}


def test_replay_republishes_every_message_in_order(tmp_path, request):
    import rclpy

    from tether_sim.replay import replay

    log_path = tmp_path / "small.mcap"
    expected = _small_log(log_path)["states"]
    domain = domain_for(request.node.nodeid)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    got, result = [], {}
    try:
        node = rclpy.create_node("replay_listener", context=context)
        from tether_msgs_py.qos import STATE_QOS, to_rclpy

        node.create_subscription(TetherState, "/tether/state", got.append, to_rclpy(STATE_QOS))
        from rclpy.executors import SingleThreadedExecutor

        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)

        def run():
            result["stats"] = replay(log_path, rate=0.0, topics=["/clock", "/tether/state"],
                                     domain_id=domain, wait_for_subscribers_s=10.0)

        thread = threading.Thread(target=run)
        thread.start()
        deadline = time.monotonic() + 30
        while (thread.is_alive() or len(got) < len(expected)) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        thread.join(10)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    stats = result["stats"]
    assert stats.per_topic == {"/clock": 21, "/tether/state": 21}
    assert [m.step for m in got] == [s["step"] for s in expected]
    assert [list(m.q) for m in got] == [s["q"] for s in expected]


def test_replay_rejects_unknown_topics_and_bad_rate(tmp_path):
    from tether_sim.replay import replay

    log_path = tmp_path / "small.mcap"
    _small_log(log_path)
    with pytest.raises(ValueError, match="/nope"):
        replay(log_path, topics=["/nope"])
    with pytest.raises(ValueError, match="rate"):
        replay(log_path, rate=-1.0)


# ---- the ROS-native launchers (ros/bin/<pkg>/<exe>, installed to lib/<pkg>/): run installed,
# from a foreign environment, by tests/test_installed_executables.py -------------------------

def test_package_manifests_and_index_markers():
    import xml.etree.ElementTree as ET

    for pkg in ("tether_sim", "tether_control"):
        root = ET.parse(REPO / "ros" / pkg / "package.xml").getroot()
        assert root.get("format") == "3" and root.findtext("name") == pkg
        assert root.find("export/build_type").text == "ament_python"
        marker = REPO / "ros" / "ament_index" / pkg
        assert marker.exists() and marker.stat().st_size == 0
    compile((REPO / "launch" / "retrieval.launch.py").read_text(), "retrieval.launch.py", "exec")


def test_replay_refuses_a_foreign_type_on_a_tethersim_topic(tmp_path):
    """A std_msgs/String on /tether/state would be republished as if it were a state."""
    from tether_sim.logs import McapLogWriter
    from tether_sim.replay import replay

    path = tmp_path / "foreign.mcap"
    with McapLogWriter(path) as w:
        w.add_topic("/tether/state", "std_msgs/msg/String")
        w.write_message("/tether/state", {"data": "not a state"}, 1)
    with pytest.raises(ValueError, match="not 'tether_msgs/msg/TetherState'"):
        replay(path, wait_for_subscribers_s=0.0)


def test_replay_of_a_truncated_log_says_so_and_fails(tmp_path, request):
    from tether_sim.replay import replay

    whole = tmp_path / "small.mcap"
    _small_log(whole)
    data = whole.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    said = []
    stats = replay(cut, wait_for_subscribers_s=0.0, linger_s=0.0, say=said.append,
                   domain_id=domain_for(request.node.nodeid))
    # the messages before the cut still go out; the replay says the log was not whole
    assert not stats.complete and any("truncated" in line for line in said)
    proc = subprocess.run([sys.executable, "-m", "tether_sim.cli", "replay", str(cut), "--no-wait"],
                          capture_output=True, text=True, timeout=60,
                          env=ros_env(domain_for(request.node.nodeid)))
    assert proc.returncode == 1 and "truncated" in proc.stderr, proc.stderr
