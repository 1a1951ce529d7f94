"""Baseline for bench/codec.py: the hand-written CDR codec as it was before tether_msgs_py/cdr.py
was derived from the .msg definitions (commit 9851ba6), kept verbatim below this docstring so
the two are timed in one run. Not used by any node.

Its docstring then:
A small CDR codec for the hot lock-step messages (TetherState, ActuatorCommand, Clock).

Why: turning a TetherState into a Python message object and back costs about 40 us per side
in rclpy (every field goes through a Python property), a third of a lock-step round trip.
The nodes publish and take these messages raw (bytes) and use this codec instead: encoding
is one struct.pack with a layout built once per run (the strings and array lengths of a
run's states do not change), decoding reads only the fields a node needs.

Format: what rmw_fastrtps puts on the wire for ROS 2 messages, plain CDR (XCDR1), little
endian: a 4-byte encapsulation header 00 01 00 00, then the fields in .msg order, each
aligned to its size (strings and sequences: a uint32 count first; strings with their
terminating NUL) relative to the first byte after the header. tests/test_ros_nodes.py checks
both directions against rclpy's serialize_message/deserialize_message.
"""

from __future__ import annotations

import struct
from typing import Sequence

__all__ = ["Layout", "StateEncoder", "CommandEncoder", "encode_clock", "decode_state_inputs",
           "decode_command", "CdrError"]

ENCAPSULATION_LE = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_STAMP = struct.Struct("<iI")
_CLOCK = struct.Struct("<4siI")


class CdrError(ValueError):
    """Bytes that are not the expected CDR message (big endian, truncated, wrong type)."""


class Layout:
    """A struct format for one message shape, built field by field with CDR alignment.

    Constant parts (strings, counts) are stored in the template; variable fields get a slot
    index, so `pack(values)` only has to fill the slots.
    """

    def __init__(self):
        self._fmt = ["<4s"]
        self._template: list = [ENCAPSULATION_LE]
        self._offset = 0  # relative to the end of the encapsulation header
        self.slots: dict[str, tuple[int, int]] = {}  # name -> (first template index, count)

    def _align(self, n: int) -> None:
        pad = (-self._offset) % n
        if pad:
            self._fmt.append(f"{pad}x")
            self._offset += pad

    def _const(self, code: str, size: int, value) -> None:
        self._align(size)
        self._fmt.append(code)
        self._template.append(value)
        self._offset += size

    def _var(self, name: str, code: str, size: int, count: int = 1) -> None:
        self._align(size)
        if count:
            self._fmt.append(f"{count}{code}" if count > 1 else code)
        self.slots[name] = (len(self._template), count)
        self._template.extend([0] * count)
        self._offset += size * count

    def string(self, text: str) -> "Layout":
        raw = text.encode("utf-8") + b"\x00"
        self._const("I", 4, len(raw))
        self._fmt.append(f"{len(raw)}s")
        self._template.append(raw)
        self._offset += len(raw)
        return self

    def strings(self, texts: Sequence[str]) -> "Layout":
        self._const("I", 4, len(texts))
        for text in texts:
            self.string(text)
        return self

    def int32(self, name: str) -> "Layout":
        self._var(name, "i", 4)
        return self

    def uint32(self, name: str) -> "Layout":
        self._var(name, "I", 4)
        return self

    def uint64(self, name: str) -> "Layout":
        self._var(name, "Q", 8)
        return self

    def float64(self, name: str) -> "Layout":
        self._var(name, "d", 8)
        return self

    def float64s(self, name: str, count: int) -> "Layout":
        self._const("I", 4, count)
        self._var(name, "d", 8, count)
        return self

    def bools(self, name: str, count: int) -> "Layout":
        self._const("I", 4, count)
        self._var(name, "?", 1, count)
        return self

    def build(self) -> tuple[struct.Struct, list]:
        return struct.Struct("".join(self._fmt)), list(self._template)


class StateEncoder:
    """TetherState bytes for a run's snapshots (names and array sizes fixed by the first one)."""

    def __init__(self, snap, frame_id: str = "lvlh"):
        lay = Layout().int32("sec").uint32("nanosec").string(frame_id).uint64("step")
        lay.string(snap.model).strings(list(snap.coordinate_names))
        lay.float64s("q", len(snap.q)).float64s("q_dot", len(snap.q_dot))
        lay.strings(list(snap.tether_names))
        for name in ("tension", "length", "unstretched_length", "length_rate"):
            lay.float64s(name, len(getattr(snap, name)))
        for name in ("orbit_radius", "true_anomaly", "semi_major_axis", "eccentricity", "energy",
                     "angular_momentum"):
            lay.float64(name)
        lay.strings(list(snap.output_names)).float64s("outputs", len(snap.outputs))
        self._struct, self._args = lay.build()
        s = lay.slots
        self._i_sec, self._i_nsec, self._i_step = s["sec"][0], s["nanosec"][0], s["step"][0]
        self._arrays = [(name, s[name][0], s[name][1]) for name in
                        ("q", "q_dot", "tension", "length", "unstretched_length", "length_rate",
                         "outputs")]
        self._scalars = [(name, s[name][0]) for name in
                         ("orbit_radius", "true_anomaly", "semi_major_axis", "eccentricity",
                          "energy", "angular_momentum")]
        self._shape = tuple(n for _, _, n in self._arrays)
        self._names = (snap.model, tuple(snap.coordinate_names), tuple(snap.tether_names),
                       tuple(snap.output_names))

    def matches(self, snap) -> bool:
        """True if `snap` has the strings and array sizes this layout was built for."""
        return (tuple(len(getattr(snap, n)) for n, _, _ in self._arrays) == self._shape
                and (snap.model, tuple(snap.coordinate_names), tuple(snap.tether_names),
                     tuple(snap.output_names)) == self._names)

    def encode(self, snap, sec: int, nanosec: int) -> bytes:
        a = self._args
        a[self._i_sec] = sec
        a[self._i_nsec] = nanosec
        a[self._i_step] = snap.step
        for name, i, n in self._arrays:
            a[i:i + n] = getattr(snap, name).tolist()
        for name, i in self._scalars:
            a[i] = float(getattr(snap, name))
        return self._struct.pack(*a)


class CommandEncoder:
    """ActuatorCommand bytes for one controller (controller name and channels fixed)."""

    def __init__(self, controller: str, channel_names: Sequence[str], frame_id: str = ""):
        self._controller, self._channels, self._frame_id = controller, tuple(channel_names), frame_id
        self._by_mode: dict[str, tuple[struct.Struct, list, int, int, int, int]] = {}

    def _layout(self, mode: str):
        n = len(self._channels)
        lay = Layout().int32("sec").uint32("nanosec").string(self._frame_id).uint64("step")
        lay.string(self._controller).string(mode).strings(list(self._channels))
        lay.float64s("values", n).bools("saturated", n)
        st, args = lay.build()
        s = lay.slots
        entry = (st, args, s["sec"][0], s["step"][0], s["values"][0], s["saturated"][0])
        self._by_mode[mode] = entry
        return entry

    def encode(self, sec: int, nanosec: int, step: int, mode: str, values, saturated) -> bytes:
        entry = self._by_mode.get(mode) or self._layout(mode)
        st, a, i_sec, i_step, i_val, i_sat = entry
        n = len(self._channels)
        if len(values) != n or len(saturated) != n:
            raise CdrError(f"command has {len(values)} values / {len(saturated)} flags for "
                           f"{n} channels {list(self._channels)}")
        a[i_sec] = sec
        a[i_sec + 1] = nanosec
        a[i_step] = step
        a[i_val:i_val + n] = [float(v) for v in values]
        a[i_sat:i_sat + n] = [bool(v) for v in saturated]
        return st.pack(*a)


def encode_clock(sec: int, nanosec: int) -> bytes:
    """rosgraph_msgs/Clock bytes."""
    return _CLOCK.pack(ENCAPSULATION_LE, sec, nanosec)


class _Reader:
    __slots__ = ("data", "pos")

    def __init__(self, data: bytes):
        if len(data) < 4 or data[1] != 1:
            raise CdrError("not little-endian CDR (encapsulation 00 01 expected)")
        self.data = data
        self.pos = 4

    def align(self, n: int) -> None:
        self.pos += (-(self.pos - 4)) % n

    def u32(self) -> int:
        self.align(4)
        (v,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return v

    def u64(self) -> int:
        self.align(8)
        (v,) = _U64.unpack_from(self.data, self.pos)
        self.pos += 8
        return v

    def stamp(self) -> tuple[int, int]:
        sec, nsec = _STAMP.unpack_from(self.data, self.pos)  # first field: offset 4, aligned
        self.pos += 8
        return sec, nsec

    def skip_string(self) -> None:
        n = self.u32()
        self.pos += n

    def string(self) -> str:
        n = self.u32()
        raw = self.data[self.pos:self.pos + n - 1] if n else b""
        self.pos += n
        return raw.decode("utf-8")

    def skip_strings(self) -> None:
        for _ in range(self.u32()):
            self.skip_string()

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.u32())]

    def f64s(self) -> tuple[float, ...]:
        n = self.u32()
        if n:
            self.align(8)
        v = struct.unpack_from(f"<{n}d", self.data, self.pos)
        self.pos += 8 * n
        return v

    def skip_f64s(self) -> None:
        n = self.u32()
        if n:
            self.align(8)
        self.pos += 8 * n

    def skip_f64(self, count: int) -> None:
        self.align(8)
        self.pos += 8 * count


def decode_state_inputs(data: bytes):
    """(sec, nanosec, step, q, q_dot, output_names, outputs) of TetherState bytes.

    Raises:
        CdrError: not little-endian CDR or too short.
    """
    try:
        r = _Reader(data)
        sec, nsec = r.stamp()
        r.skip_string()  # frame_id
        step = r.u64()
        r.skip_string()  # model
        r.skip_strings()  # coordinate_names
        q = r.f64s()
        q_dot = r.f64s()
        r.skip_strings()  # tether_names
        for _ in range(4):  # tension, length, unstretched_length, length_rate
            r.skip_f64s()
        r.skip_f64(6)  # orbit_radius .. angular_momentum
        output_names = r.strings()
        outputs = r.f64s()
    except struct.error as exc:
        raise CdrError(f"truncated TetherState ({len(data)} bytes): {exc}") from None
    return sec, nsec, step, q, q_dot, output_names, outputs


def decode_command(data: bytes, with_saturated: bool = False):
    """(step, channel_names, values) of ActuatorCommand bytes, plus the saturated flags as a
    fourth item when `with_saturated` (the hybrid switch passes them on).

    Raises:
        CdrError: not little-endian CDR or too short.
    """
    try:
        r = _Reader(data)
        r.pos += 8  # stamp
        r.skip_string()  # frame_id
        step = r.u64()
        r.skip_string()  # controller
        r.skip_string()  # mode
        names = r.strings()
        values = r.f64s()
        if not with_saturated:
            return step, names, values
        n = r.u32()
        saturated = tuple(bool(b) for b in data[r.pos:r.pos + n])
        if len(saturated) != n:
            raise struct.error("saturated flags cut short")
    except struct.error as exc:
        raise CdrError(f"truncated ActuatorCommand ({len(data)} bytes): {exc}") from None
    return step, names, values, saturated
