"""The tether_msgs interface package, as built by rosidl and installed by scripts/setup.sh.

Checks the message classes against the contract in docs (DESIGN.md, tether_msgs/msg/*.msg),
CDR round trips through rclpy, the ament index entries that tools and the MCAP writer rely on,
and a publish/subscribe between two processes over DDS on loopback.
"""

from __future__ import annotations

import array
import math
import os
import signal
import struct
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

from ament_index_python.packages import get_package_share_directory  # noqa: E402
from ament_index_python.resources import get_resource  # noqa: E402
from builtin_interfaces.msg import Time  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from std_msgs.msg import Header  # noqa: E402
from tether_msgs.msg import ActuatorCommand, Event, TetherState  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
MSG_SRC = REPO / "tether_msgs" / "msg"

# The contract: field name -> rosidl type, in declaration order.
TETHER_STATE_FIELDS = {
    "header": "std_msgs/Header",
    "step": "uint64",
    "run_id": "string",
    "model": "string",
    "coordinate_names": "sequence<string>",
    "q": "sequence<double>",
    "q_dot": "sequence<double>",
    "tether_names": "sequence<string>",
    "tension": "sequence<double>",
    "length": "sequence<double>",
    "unstretched_length": "sequence<double>",
    "length_rate": "sequence<double>",
    "orbit_radius": "double",
    "true_anomaly": "double",
    "semi_major_axis": "double",
    "eccentricity": "double",
    "energy": "double",
    "angular_momentum": "double",
    "output_names": "sequence<string>",
    "outputs": "sequence<double>",
    "input_names": "sequence<string>",
    "applied_inputs": "sequence<double>",
    "applied_command_step": "int64",
}
ACTUATOR_COMMAND_FIELDS = {
    "header": "std_msgs/Header",
    "step": "uint64",
    "run_id": "string",
    "controller": "string",
    "mode": "string",
    "channel_names": "sequence<string>",
    "values": "sequence<double>",
    "saturated": "sequence<boolean>",
}
EVENT_FIELDS = {
    "header": "std_msgs/Header",
    "step": "uint64",
    "run_id": "string",
    "kind": "string",
    "source": "string",
    "detail": "string",
    "value_names": "sequence<string>",
    "values": "sequence<double>",
}

# Doubles whose bit patterns a careless conversion would lose.
AWKWARD_DOUBLES = [
    0.0,
    -0.0,
    1.0 / 3.0,
    -math.pi,
    5e-324,  # smallest subnormal
    2.2250738585072014e-308,  # smallest normal
    1.7976931348623157e308,
    math.inf,
    -math.inf,
    math.nan,
    6.378137e6,
]


def _bits(values) -> bytes:
    return struct.pack(f"<{len(values)}d", *values)


def _bits1(value: float) -> bytes:
    return struct.pack("<d", value)


def _full_state() -> TetherState:
    m = TetherState()
    m.header = Header(stamp=Time(sec=123, nanosec=456_789_012), frame_id="orbit")
    m.step = 2**64 - 1
    m.model = "dumbbell3d"
    m.coordinate_names = ["theta", "phi", "r"]
    m.q = AWKWARD_DOUBLES[:3]
    m.q_dot = AWKWARD_DOUBLES[3:6]
    m.tether_names = ["main", "sub-satellite \u00b5"]
    m.tension = [AWKWARD_DOUBLES[6], AWKWARD_DOUBLES[7]]
    m.length = [AWKWARD_DOUBLES[8], 20_000.0]
    m.unstretched_length = [19_999.5, 1e-9]
    m.length_rate = [-2.5, 0.0]
    m.orbit_radius = AWKWARD_DOUBLES[10]
    m.true_anomaly = -0.0
    m.semi_major_axis = math.inf
    m.eccentricity = math.nan
    m.energy = -1.2345678901234567e9
    m.angular_momentum = 5e-324
    m.output_names = ["orbit_rate_rad_s"]
    m.outputs = AWKWARD_DOUBLES
    m.input_names = ["tension_N", "thrust_out_of_plane_N"]
    m.run_id = "9f86d081884c7d659a2feaa0c55ad015"
    m.applied_inputs = AWKWARD_DOUBLES[:2]
    return m


def _assert_same_state(a: TetherState, b: TetherState) -> None:
    for name, kind in TETHER_STATE_FIELDS.items():
        va, vb = getattr(a, name), getattr(b, name)
        if kind == "sequence<double>":
            assert _bits(va) == _bits(vb), name
        elif kind == "double":
            assert _bits1(va) == _bits1(vb), name
        elif kind == "std_msgs/Header":
            assert (va.stamp.sec, va.stamp.nanosec, va.frame_id) == (
                vb.stamp.sec,
                vb.stamp.nanosec,
                vb.frame_id,
            )
        else:
            assert list(va) == list(vb) if kind.startswith("sequence") else va == vb, name


# --------------------------------------------------------------------------- fields


@pytest.mark.parametrize(
    ("cls", "fields"),
    [
        (TetherState, TETHER_STATE_FIELDS),
        (ActuatorCommand, ACTUATOR_COMMAND_FIELDS),
        (Event, EVENT_FIELDS),
    ],
    ids=["TetherState", "ActuatorCommand", "Event"],
)
def test_fields_and_types_match_contract(cls, fields):
    assert cls.get_fields_and_field_types() == fields
    assert list(cls.get_fields_and_field_types()) == list(fields)  # declaration order
    m = cls()
    assert isinstance(m.header, Header)
    assert isinstance(m.header.stamp, Time)
    assert m.step == 0


def test_tether_state_value_types():
    m = TetherState()
    # float64[] fields are array('d') sequences and accept lists and numpy arrays
    for name in ("q", "q_dot", "tension", "length", "unstretched_length", "length_rate", "outputs"):
        value = getattr(m, name)
        assert isinstance(value, array.array) and value.typecode == "d", name
        assert len(value) == 0
    np = pytest.importorskip("numpy")
    m.q = np.array([0.1, -0.2, 7000e3])
    assert isinstance(m.q, array.array) and m.q.typecode == "d"
    assert list(m.q) == [0.1, -0.2, 7000e3]
    m.tension = [1.5, 0.0]
    assert m.tension.tolist() == [1.5, 0.0]
    # scalars
    assert isinstance(m.orbit_radius, float) and m.orbit_radius == 0.0
    assert m.model == "" and list(m.coordinate_names) == []
    # uint64 step: full range, and nothing outside it. rosidl_generator_py checks
    # field values only with check_fields=True (or ROS_PYTHON_CHECK_FIELDS=1).
    checked = TetherState(check_fields=True)
    checked.step = 2**64 - 1
    assert checked.step == 2**64 - 1
    with pytest.raises(AssertionError):
        checked.step = -1
    with pytest.raises(AssertionError):
        checked.step = 2**64
    with pytest.raises(AssertionError):
        checked.q = ["not a number"]
    with pytest.raises(AssertionError):
        checked.orbit_radius = "far"


def test_actuator_command_saturated_is_bool_sequence():
    c = ActuatorCommand(
        channel_names=["tension_N"], values=[12.5], saturated=[True], check_fields=True
    )
    assert list(c.saturated) == [True]
    assert isinstance(c.values, array.array) and c.values.typecode == "d"
    with pytest.raises(AssertionError):
        c.saturated = [1.0]


# --------------------------------------------------------------------------- CDR


def test_tether_state_roundtrip_is_bit_exact():
    m = _full_state()
    data = serialize_message(m)
    back = deserialize_message(data, TetherState)
    _assert_same_state(m, back)
    # again from the copy; not byte equality: the middleware leaves CDR alignment padding
    # (e.g. the 6 bytes after header.frame_id "orbit") uninitialised, it differed once
    _assert_same_state(m, deserialize_message(serialize_message(back), TetherState))


def test_actuator_command_and_event_roundtrip():
    c = ActuatorCommand(
        header=Header(stamp=Time(sec=7, nanosec=1), frame_id=""),
        step=42,
        run_id="r-1",
        controller="lyapunov",
        mode="retrieve",
        channel_names=["tension_N", "thrust_out_of_plane_N"],
        values=[math.nextafter(1.0, 2.0), -0.0],
        saturated=[False, True],
    )
    c2 = deserialize_message(serialize_message(c), ActuatorCommand)
    assert (c2.step, c2.run_id, c2.controller, c2.mode) == (42, "r-1", "lyapunov", "retrieve")
    assert list(c2.channel_names) == ["tension_N", "thrust_out_of_plane_N"]
    assert _bits(c2.values) == _bits(c.values)
    assert list(c2.saturated) == [False, True]
    assert (c2.header.stamp.sec, c2.header.stamp.nanosec) == (7, 1)

    e = Event(
        step=3,
        kind="slack",
        source="sim",
        detail="tether 0 went slack",
        value_names=["t_s"],
        values=[1.0 / 3.0],
    )
    e2 = deserialize_message(serialize_message(e), Event)
    assert (e2.step, e2.kind, e2.source, e2.detail) == (3, "slack", "sim", "tether 0 went slack")
    assert list(e2.value_names) == ["t_s"] and _bits(e2.values) == _bits(e.values)


def test_installed_msg_text_decodes_rclpy_cdr():
    """The .msg text in share/ (what the MCAP writer embeds) describes rclpy's bytes."""
    typesys = pytest.importorskip("rosbags.typesys")
    share = Path(get_package_share_directory("tether_msgs"))
    store = typesys.get_typestore(typesys.Stores.ROS2_KILTED)
    types = {}
    for name in ("TetherState", "ActuatorCommand", "Event"):
        text = (share / "msg" / f"{name}.msg").read_text()
        types.update(typesys.get_types_from_msg(text, f"tether_msgs/msg/{name}"))
    store.register(types)
    m = _full_state()
    decoded = store.deserialize_cdr(serialize_message(m), "tether_msgs/msg/TetherState")
    assert decoded.step == m.step
    assert decoded.model == m.model
    assert list(decoded.tether_names) == list(m.tether_names)
    assert _bits(decoded.outputs) == _bits(m.outputs)
    assert _bits1(decoded.eccentricity) == _bits1(m.eccentricity)
    assert decoded.header.stamp.nanosec == m.header.stamp.nanosec


# --------------------------------------------------------------------------- ament index


def test_ament_index_has_tether_msgs():
    share = Path(get_package_share_directory("tether_msgs"))
    content, prefix = get_resource("packages", "tether_msgs")
    marker = Path(prefix) / "share" / "ament_index" / "resource_index" / "packages" / "tether_msgs"
    assert marker.is_file()
    assert share == Path(prefix) / "share" / "tether_msgs"
    assert (share / "package.xml").is_file()
    assert "<name>tether_msgs</name>" in (share / "package.xml").read_text()
    # the installed .msg files are the ones in this checkout (a stale install fails here)
    for name in ("TetherState", "ActuatorCommand", "Event"):
        installed = share / "msg" / f"{name}.msg"
        assert installed.is_file(), installed
        assert installed.read_text() == (MSG_SRC / f"{name}.msg").read_text(), name
    interfaces, _ = get_resource("rosidl_interfaces", "tether_msgs")
    assert "msg/TetherState.msg" in interfaces.split()
    # the dependencies' definitions sit in the same kind of place
    assert (Path(get_package_share_directory("std_msgs")) / "msg" / "Header.msg").is_file()
    assert (Path(get_package_share_directory("builtin_interfaces")) / "msg" / "Time.msg").is_file()


# --------------------------------------------------------------------------- pub/sub

_PUBLISHER = textwrap.dedent(
    """
    import sys, time
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    from tether_msgs.msg import TetherState

    topic = sys.argv[1]
    rclpy.init()
    node = rclpy.create_node("interface_test_publisher")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     history=HistoryPolicy.KEEP_LAST)
    pub = node.create_publisher(TetherState, topic, qos)
    deadline = time.monotonic() + 60.0   # never outlives a hung test for long
    step = 0
    while time.monotonic() < deadline:
        m = TetherState()
        m.step = step
        m.model = "dumbbell3d"
        m.coordinate_names = ["theta", "phi", "r"]
        m.q = [0.5, -0.25, 1.0e4]
        m.tension = [12.75]
        m.orbit_radius = 6.778137e6
        pub.publish(m)
        step += 1
        time.sleep(0.05)
    node.destroy_node()
    rclpy.shutdown()
    """
)


def _private_domain_id() -> int:
    env = os.environ.get("ROS_DOMAIN_ID", "")
    if env.isdigit():
        return int(env)
    return 160 + os.getpid() % 40


@pytest.mark.ros
def test_tether_state_crosses_processes(monkeypatch):
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    domain = _private_domain_id()
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    topic = f"/test_interface_package/state_{os.getpid()}"
    env = dict(os.environ)

    received: list[TetherState] = []
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    proc = None
    try:
        node = rclpy.create_node("interface_test_subscriber", context=context)
        qos = QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST
        )
        node.create_subscription(TetherState, topic, received.append, qos)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)

        proc = subprocess.Popen(
            [sys.executable, "-c", _PUBLISHER, topic],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
        deadline = time.monotonic() + 30.0
        while not received and time.monotonic() < deadline and proc.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        if not received:
            err = b""
            if proc.poll() is not None:
                err = proc.stderr.read()
            pytest.fail(
                f"no TetherState on {topic} (domain {domain}) within 30 s; "
                f"publisher exit={proc.poll()} stderr={err.decode(errors='replace')[-2000:]}"
            )
        m = received[0]
        assert isinstance(m, TetherState)
        assert m.model == "dumbbell3d"
        assert list(m.coordinate_names) == ["theta", "phi", "r"]
        assert _bits(m.q) == _bits([0.5, -0.25, 1.0e4])
        assert list(m.tension) == [12.75]
        assert m.orbit_radius == 6.778137e6
        executor.shutdown()
        node.destroy_node()
    finally:
        if proc is not None:
            try:
                os.killpg(proc.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)
            proc.stderr.close()
        context.try_shutdown()
