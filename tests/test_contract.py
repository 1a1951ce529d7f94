"""The wire contract (tether_msgs_py) on its own: what it imports, and that the CDR codec follows
the .msg definitions (a field added to a definition is on the wire without a code change).
No ROS needed: the independent decoder is rosbags'."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tether_msgs_py import cdr
from tether_msgs_py.msg_definitions import build_ros2msg_schema

REPO = Path(__file__).resolve().parents[1]
STATE_MSG = REPO / "tether_msgs" / "msg" / "TetherState.msg"


def test_contract_imports_nothing_of_the_sim_or_the_controllers():
    code = ("import sys, tether_msgs_py, tether_msgs_py.cdr, tether_msgs_py.qos, "
            "tether_msgs_py.convert, tether_msgs_py.msg_definitions, tether_msgs_py.errors; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & "
            "{'tether_sim', 'tether_control', 'tether_base', 'rclpy'}))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def _snapshot(**extra):
    """A StateSnapshot stand-in: the codec reads attributes by field name."""
    return SimpleNamespace(
        step=12, model="dumbbell3d", coordinate_names=("theta", "phi", "r"),
        q=np.array([0.1, -0.2, 1.0e5]), q_dot=np.array([1e-3, -0.0, -5.5]), tether_names=("main",),
        tension=np.array([350.0]), length=np.array([1.0e5]), unstretched_length=np.array([99990.0]),
        length_rate=np.array([-5.0]), orbit_radius=6.878e6, true_anomaly=0.25,
        semi_major_axis=6.878e6, eccentricity=0.0, energy=-1.0, angular_momentum=2.0,
        output_names=("orbit_rate_rad_s",), outputs=np.array([0.00113]),
        input_names=("tension_N", "thrust_out_of_plane_N"), run_id="0123abcd",
        applied_inputs=np.array([340.0, 0.0]), applied_command_step=11, **extra)


def _rosbags_decode(data: bytes, msg_dir: Path | None):
    typesys = pytest.importorskip("rosbags.typesys")
    store = typesys.get_typestore(typesys.Stores.EMPTY)
    schema = build_ros2msg_schema("tether_msgs/msg/TetherState", [msg_dir] if msg_dir else ())
    store.register(typesys.get_types_from_msg(schema, "tether_msgs/msg/TetherState"))
    return store.deserialize_cdr(data, "tether_msgs/msg/TetherState")


@pytest.fixture
def extended_msgs(tmp_path) -> Path:
    """A copy of TetherState.msg with two fields inserted: one before q, one before outputs."""
    text = STATE_MSG.read_text()
    text = text.replace("float64[] q  ", "float64[] extra_rates  # rad/s\nfloat64[] q  ", 1)
    text = text.replace("string[] output_names", "uint32 mode_flags\nstring[] output_names", 1)
    assert "extra_rates" in text and "mode_flags" in text
    d = tmp_path / "defs" / "tether_msgs" / "msg"
    d.mkdir(parents=True)
    (d / "TetherState.msg").write_text(text)
    return tmp_path / "defs"


def test_a_field_added_to_the_msg_is_encoded_and_decoded(extended_msgs):
    codec = cdr.codec("tether_msgs/msg/TetherState", [extended_msgs])
    assert "extra_rates" in codec.paths and "mode_flags" in codec.paths
    assert "extra_rates" not in cdr.codec("tether_msgs/msg/TetherState").paths
    snap = _snapshot(extra_rates=np.array([0.5, -1.5]), mode_flags=7)
    data = cdr.StateEncoder(snap, msg_dirs=[extended_msgs]).encode(snap, 3, 500)
    decoded = _rosbags_decode(data, extended_msgs)  # an independent decoder of the same text
    assert decoded.extra_rates.tolist() == [0.5, -1.5] and decoded.mode_flags == 7
    assert decoded.q.tolist() == snap.q.tolist() and decoded.outputs.tolist() == [0.00113]
    assert list(decoded.output_names) == ["orbit_rate_rad_s"] and decoded.step == 12
    # the decoder of the new definition finds the fields after the inserted ones
    got = codec.decoder(("extra_rates", "q", "mode_flags", "outputs"))(data)
    assert got == ((0.5, -1.5), tuple(snap.q.tolist()), 7, (0.00113,))
    # a snapshot without the new field: the encoder names it instead of writing a wrong layout
    with pytest.raises(cdr.CdrError, match="extra_rates"):
        cdr.StateEncoder(_snapshot(mode_flags=1), msg_dirs=[extended_msgs])


def test_the_shipped_definition_matches_an_independent_decoder():
    snap = _snapshot()
    data = cdr.StateEncoder(snap).encode(snap, 3, 500)
    decoded = _rosbags_decode(data, None)
    header = decoded.header
    assert (header.stamp.sec, header.stamp.nanosec, header.frame_id) == (3, 500, "lvlh")
    assert decoded.tension.tolist() == [350.0] and decoded.true_anomaly == 0.25
    assert decoded.run_id == "0123abcd" and decoded.applied_inputs.tolist() == [340.0, 0.0]
    assert decoded.applied_command_step == 11
    assert cdr.decode_state_inputs(data) == (3, 500, 12, "0123abcd", tuple(snap.q.tolist()),
                                             tuple(snap.q_dot.tolist()), ["orbit_rate_rad_s"],
                                             (0.00113,))
    assert cdr.header_stamp_ns(data) == 3_000_000_500
    assert cdr.run_id_of(data, "tether_msgs/msg/TetherState") == "0123abcd"
    assert cdr.run_id_of(data[:20], "tether_msgs/msg/TetherState") is None


def test_decoders_reject_foreign_and_short_bytes():
    snap = _snapshot()
    data = cdr.StateEncoder(snap).encode(snap, 3, 500)
    with pytest.raises(cdr.CdrError, match="little-endian"):
        cdr.decode_state_inputs(b"\x00\x00\x00\x00" + data[4:])
    for cut in (6, 30, len(data) - 1):
        with pytest.raises(cdr.CdrError, match="truncated"):
            cdr.decode_state_inputs(data[:cut])
    with pytest.raises(cdr.CdrError, match="no field 'nope'"):
        cdr.codec("tether_msgs/msg/TetherState").decoder(("nope",))
    with pytest.raises(cdr.CdrError, match="strings are constants"):
        cdr.codec("tether_msgs/msg/TetherState").layout(slots={"model": 1})
