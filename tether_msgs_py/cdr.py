"""A CDR codec for the hot lock-step messages, derived from their .msg definitions.

Why: an rclpy message object costs far more than the bytes (about 10 x per TetherState,
bench/codec.py; docs/benchmarks.md), so the nodes publish and take these messages raw (bytes).
Nothing here is hand-written per message: the field list comes from the .msg files
(tether_msgs_py.msg_definitions, nested types such as std_msgs/Header flattened to dotted
paths like 'header.stamp.sec'), so a field added to a .msg is on the wire without a change here.

- Encoding (`MessageCodec.layout`): one struct format per message shape, compiled once. The
  strings and array lengths of a run do not change, so they are constants of the layout and
  `Layout.pack` is one struct.pack of the slots' values.
- Decoding (`MessageCodec.decoder`): a function generated from the field list that reads the
  requested fields by name and skips the rest (runs of fixed-size fields are one unpack).

Format: plain CDR (XCDR1) as rmw_fastrtps puts it on the wire, little endian; the layout
rules are in docs/protocol.md ("The wire format"). Arrays of nested messages and wstring are not
supported (no hot message has them). tests/test_ros_nodes.py checks both directions against
rclpy's serialize/deserialize_message.
"""

from __future__ import annotations

import functools
import os
import struct
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

from tether_msgs_py.errors import MessageDefinitionError
from tether_msgs_py.msg_definitions import load_msg_text, normalize_type_name, parse_fields
from tether_msgs_py.topics import CLOCK_TYPE, COMMAND_TYPE, EVENT_TYPE, STATE_TYPE

__all__ = ["CdrError", "WireField", "Layout", "MessageCodec", "codec", "StateEncoder",
           "CommandEncoder", "encode_clock", "decode_state_inputs", "decode_measurement",
           "decode_command", "run_id_of", "header_stamp_ns", "ENCAPSULATION_LE"]

ENCAPSULATION_LE = b"\x00\x01\x00\x00"

# primitive -> (struct code, size); ROS 2 'char' and 'byte' are 8-bit unsigned on the wire
_PRIMITIVES = {
    "bool": ("?", 1), "byte": ("B", 1), "char": ("B", 1), "int8": ("b", 1), "uint8": ("B", 1),
    "int16": ("h", 2), "uint16": ("H", 2), "int32": ("i", 4), "uint32": ("I", 4),
    "int64": ("q", 8), "uint64": ("Q", 8), "float32": ("f", 4), "float64": ("d", 8),
}
_U32 = struct.Struct("<I")


class CdrError(ValueError):
    """Bytes that are not the expected CDR message (big endian, truncated, wrong type), or a
    message definition / layout the codec cannot handle."""


@dataclass(frozen=True)
class WireField:
    """One primitive field on the wire: `path` is dotted ('header.stamp.sec').

    kind: 'scalar', 'string', 'sequence' (count first; strings too when type is 'string') or
    'array' (fixed `length`, no count).
    """

    path: str
    type_name: str
    kind: str
    length: int | None = None

    @property
    def is_string(self) -> bool:
        return self.type_name == "string"


def _flatten(type_name: str, prefix: str, msg_dirs: tuple, seen: tuple) -> list[WireField]:
    if type_name in seen:
        raise CdrError(f"{type_name} contains itself")
    package = type_name.split("/")[0]
    out: list[WireField] = []
    for f in parse_fields(load_msg_text(type_name, msg_dirs), package):
        path = prefix + f.name
        if f.type_name == "wstring":
            raise CdrError(f"{path}: wstring is not supported by the hot-path codec")
        if not f.is_primitive:
            if f.is_array:
                raise CdrError(f"{path}: arrays of messages ({f.type_name}[]) are not supported "
                               "by the hot-path codec")
            out += _flatten(f.type_name, path + ".", msg_dirs, seen + (type_name,))
        elif f.array_length is not None:
            if f.type_name == "string":
                raise CdrError(f"{path}: fixed-size string arrays are not supported")
            out.append(WireField(path, f.type_name, "array", f.array_length))
        elif f.is_array:
            out.append(WireField(path, f.type_name, "sequence"))
        else:
            kind = "string" if f.type_name == "string" else "scalar"
            out.append(WireField(path, f.type_name, kind))
    return out


def _default(field: WireField):
    if field.kind == "string":
        return ""
    if field.kind == "sequence":
        return []
    zero = (False if field.type_name == "bool"
            else 0.0 if field.type_name.startswith("float") else 0)
    return [zero] * field.length if field.kind == "array" else zero


class Layout:
    """The struct of one message shape (strings and array lengths fixed).

    `template` holds the constants (encapsulation, counts, strings, fixed values) and a
    placeholder per slot value; `slots[path] = (first index, count)`. Fill the slots of a
    copy (or of `template` itself, as the encoders do) and call `pack`.
    """

    def __init__(self, fmt: str, template: list, slots: dict[str, tuple[int, int]]):
        self.struct = struct.Struct(fmt)
        self.template = template
        self.slots = slots
        self.size = self.struct.size

    def pack(self, args: Sequence) -> bytes:
        return self.struct.pack(*args)


class MessageCodec:
    """The wire fields of one message type, and layouts and decoders built from them.

    msg_dirs: extra directories searched first for '<pkg>/msg/<Name>.msg' (a modified copy
    of a definition, for instance).
    """

    def __init__(self, type_name: str, msg_dirs: Iterable[os.PathLike | str] = ()):
        self.type_name = normalize_type_name(type_name)
        self.msg_dirs = tuple(str(d) for d in msg_dirs)
        try:
            self.fields = tuple(_flatten(self.type_name, "", self.msg_dirs, ()))
        except MessageDefinitionError as exc:
            raise CdrError(f"no codec for {self.type_name}: {exc}") from None
        self._by_path = {f.path: f for f in self.fields}
        self._decoders: dict[tuple[str, ...], Callable[[bytes], tuple]] = {}

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(f.path for f in self.fields)

    def field(self, path: str) -> WireField:
        try:
            return self._by_path[path]
        except KeyError:
            raise CdrError(f"{self.type_name} has no field {path!r}; fields: "
                           f"{list(self._by_path)}") from None

    # -- encoding --------------------------------------------------------------------------

    def layout(self, fixed: Mapping[str, Any] | None = None,
               slots: Mapping[str, int] | None = None) -> Layout:
        """Compile the struct of one shape.

        fixed: path -> constant value (strings and string sequences must be given here or
            take their default ''/[]; numbers may be constants too).
        slots: path -> number of values the caller fills per message (1 for a scalar, the
            length for a sequence, the fixed length for an array); strings cannot be slots.
        Fields in neither take their ROS defaults (0, false, '', empty).

        Raises:
            CdrError: an unknown path, a string slot, a path in both, a wrong array length.
        """
        fixed = dict(fixed or {})
        slots = dict(slots or {})
        for path in (*fixed, *slots):
            self.field(path)
        both = set(fixed) & set(slots)
        if both:
            raise CdrError(f"{sorted(both)} are both fixed and slots")
        builder = _LayoutBuilder(self.type_name)
        for f in self.fields:
            if f.path in slots:
                builder.slot(f, slots[f.path])
            else:
                builder.constant(f, fixed[f.path] if f.path in fixed else _default(f))
        return Layout("".join(builder.fmt), builder.template, builder.where)

    # -- decoding --------------------------------------------------------------------------

    def decoder(self, names: Sequence[str]) -> Callable[[bytes], tuple]:
        """A function bytes -> tuple of the named fields' values, in the order of `names`.

        Values: numbers as Python numbers, numeric sequences and arrays as tuples, strings as
        str, string sequences as lists. The function raises CdrError for bytes that are not
        little-endian CDR, are too short or hold invalid UTF-8.
        """
        key = tuple(names)
        fn = self._decoders.get(key)
        if fn is None:
            for name in key:
                self.field(name)
            if len(set(key)) != len(key):
                raise CdrError(f"repeated field in {list(key)}")
            fn = self._decoders[key] = _compile_decoder(self.type_name, self.fields, key)
        return fn


class _LayoutBuilder:
    """The struct format and template of one layout, field by field (MessageCodec.layout).

    `offset` counts from the end of the encapsulation header, where CDR alignment starts.
    """

    def __init__(self, type_name: str):
        self.type_name = type_name
        self.fmt = ["<4s"]
        self.template: list = [ENCAPSULATION_LE]
        self.where: dict[str, tuple[int, int]] = {}
        self.offset = 0

    def align(self, n: int) -> None:
        pad = (-self.offset) % n
        if pad:
            self.fmt.append(f"{pad}x")
            self.offset += pad

    def put(self, code: str, size: int, values: list) -> None:
        if not values:
            return  # an empty sequence is not aligned (Fast CDR)
        self.align(size)
        self.fmt.append(f"{len(values)}{code}" if len(values) > 1 else code)
        self.template.extend(values)
        self.offset += size * len(values)

    def put_string(self, text: str) -> None:
        if not isinstance(text, str):
            raise CdrError(f"{self.type_name}: string value expected, got {text!r}")
        raw = text.encode("utf-8") + b"\x00"
        self.put("I", 4, [len(raw)])
        self.fmt.append(f"{len(raw)}s")
        self.template.append(raw)
        self.offset += len(raw)

    def slot(self, f: WireField, count) -> None:
        """`count` values the caller fills per message (placeholders in the template)."""
        if f.kind == "string" or f.is_string:
            raise CdrError(f"{f.path}: strings are constants of a layout, not slots")
        count = int(count)
        if f.kind == "scalar" and count != 1:
            raise CdrError(f"{f.path} is a scalar: 1 slot, not {count}")
        if f.kind == "array" and count != f.length:
            raise CdrError(f"{f.path} is a {f.type_name}[{f.length}]: {f.length} slots")
        if f.kind == "sequence":
            self.put("I", 4, [count])
        code, size = _PRIMITIVES[f.type_name]
        if count:
            self.align(size)
        self.fmt.append(f"{count}{code}" if count != 1 else code)
        self.where[f.path] = (len(self.template), count)
        self.template.extend([_default(WireField("", f.type_name, "scalar"))] * count)
        self.offset += size * count

    def constant(self, f: WireField, value: Any) -> None:
        """A value fixed in the layout (a string, a string sequence, numbers)."""
        if f.kind == "string":
            self.put_string(value)
        elif f.is_string:  # string sequence
            texts = list(value)
            self.put("I", 4, [len(texts)])
            for text in texts:
                self.put_string(text)
        else:
            code, size = _PRIMITIVES[f.type_name]
            if f.kind == "scalar":
                self.put(code, size, [value])
            else:
                values = list(value)
                if f.kind == "array" and len(values) != f.length:
                    raise CdrError(
                        f"{f.path} is a {f.type_name}[{f.length}], got {len(values)}")
                if f.kind == "sequence":
                    self.put("I", 4, [len(values)])
                self.put(code, size, values)


def _compile_decoder(type_name: str, fields: Sequence[WireField], names: tuple) -> Callable:
    """Generate straight-line Python for one message type and one set of wanted fields.

    Alignment is tracked statically where it can be (pos - 4 == r mod g): padding is then a
    constant or nothing; after a string it is computed at run time.
    """
    want = {name: f"v{i}" for i, name in enumerate(names)}
    builder = _DecoderBuilder()
    for f in fields:
        var = want.get(f.path)
        if f.kind in ("scalar", "array"):
            builder.fixed_size(f, var)
            continue
        # variable-size fields: the run ends here
        builder.align(4)
        builder.flush()
        if f.kind == "string":
            builder.string(var)
        elif f.is_string:
            builder.string_sequence(var)
        else:
            builder.numeric_sequence(f, var)
    builder.flush()
    result = ", ".join(want[name] for name in names) + ("," if len(names) == 1 else "")
    code = _decoder_source(type_name.rsplit("/", 1)[-1], builder.body, result)
    env = builder.env
    exec(compile(code, f"<cdr decoder {type_name}>", "exec"), env)
    decode = env["decode"]
    decode.source = code  # for reading what was generated
    return decode


class _DecoderBuilder:
    """The body of a generated decoder, field by field, and the names it uses (`env`).

    Fixed-size fields in a row are unpacked by one struct (a run); `g, r` is what is known of
    the alignment: pos - 4 == r (mod g).
    """

    def __init__(self):
        self.env: dict[str, Any] = {"U32": _U32.unpack_from, "Struct": struct.Struct,
                                    "CdrError": CdrError, "struct_error": struct.error}
        self.body: list[str] = []
        self.g, self.r = 8, 0
        self.run_fmt: list[str] = []  # a run of fixed-size fields, unpacked together
        self.run_vars: list[str] = []
        self.run_size = 0

    def _struct(self, fmt: str) -> str:
        """Name (in env) of the unpack_from of a new struct of `fmt`."""
        name = f"S{len(self.env)}"
        self.env[name] = struct.Struct(fmt).unpack_from
        return name

    def flush(self) -> None:
        """End the current run: unpack what it wants and step over it."""
        if self.run_size:
            if self.run_vars:
                name = self._struct("<" + "".join(self.run_fmt))
                targets = ", ".join(self.run_vars) + ("," if len(self.run_vars) == 1 else "")
                self.body.append(f"{targets} = {name}(data, pos)")
            self.body.append(f"pos += {self.run_size}")
        self.run_fmt, self.run_vars, self.run_size = [], [], 0

    def align(self, n: int) -> None:
        """Align pos to n, statically inside a run when the alignment is known."""
        if n == 1:
            return
        if self.g >= n:
            pad = (-self.r) % n
            if pad:
                self.run_fmt.append(f"{pad}x")
                self.run_size += pad
            self.r = (self.r + pad) % self.g
        else:
            self.flush()
            self.body.append(f"pos += (4 - pos) & {n - 1}")
            self.g, self.r = n, 0

    def advance(self, size: int) -> None:
        self.r = (self.r + size) % self.g

    def fixed_size(self, f: WireField, var: str | None) -> None:
        """A scalar or an array: part of the run, or (a wanted array) a tuple of its own."""
        code, size = _PRIMITIVES[f.type_name]
        count = 1 if f.kind == "scalar" else f.length
        if count == 0:
            if var:
                self.body.append(f"{var} = ()")
            return
        self.align(size)
        if var and f.kind == "scalar":
            self.run_fmt.append(code)
            self.run_vars.append(var)
        elif var:
            self.flush()  # a tuple of its own: unpack it alone
            name = self._struct(f"<{count}{code}")
            self.body.append(f"{var} = {name}(data, pos)")
            self.body.append(f"pos += {size * count}")
            self.advance(size * count)
            return
        else:
            self.run_fmt.append(f"{size * count}x")
        self.run_size += size * count
        self.advance(size * count)

    def string(self, var: str | None) -> None:
        if var:
            self.body.append(f"n = U32(data, pos)[0]; "
                             f"{var} = str(data[pos + 4:pos + 3 + n], 'utf-8') if n else ''; "
                             f"pos += 4 + n")
        else:
            self.body.append("pos += 4 + U32(data, pos)[0]")
        self.g, self.r = 1, 0

    def string_sequence(self, var: str | None) -> None:
        self.body.append("n = U32(data, pos)[0]; pos += 4")
        if var:
            self.body.append(f"{var} = []")
            self.body.append("for _ in range(n):")
            self.body.append("    pos += (4 - pos) & 3; m = U32(data, pos)[0]")
            self.body.append(f"    {var}.append(str(data[pos + 4:pos + 3 + m], 'utf-8') "
                             f"if m else ''); pos += 4 + m")
        else:
            self.body.append("for _ in range(n):")
            self.body.append(
                "    pos += ((4 - pos) & 3) + 4 + U32(data, pos + ((4 - pos) & 3))[0]")
        self.g, self.r = 1, 0

    def numeric_sequence(self, f: WireField, var: str | None) -> None:
        code, size = _PRIMITIVES[f.type_name]
        self.body.append("n = U32(data, pos)[0]; pos += 4")
        if size > 4:
            self.body.append(f"if n: pos += (4 - pos) & {size - 1}")
        if var:
            cache = f"C{ord(code)}"
            self.env.setdefault(cache, {})
            self.env["mk"] = _sequence_struct
            self.body.append(f"{var} = ({cache}.get(n) or mk({cache}, '{code}', n))"
                             f".unpack_from(data, pos)")
        self.body.append(f"pos += n * {size}" if size > 1 else "pos += n")
        self.g, self.r = min(size, 4), 0


def _decoder_source(name: str, body: list[str], result: str) -> str:
    """The decoder function around its body: the header check, the errors, the result."""
    src = ["def decode(data):",
           "    if len(data) < 4 or data[1] != 1:",
           f"        raise CdrError('{name}: not little-endian CDR "
           "(encapsulation 00 01 expected)')",
           "    pos = 4",
           "    try:"]
    src += [f"        {line}" for line in body]
    src += ["    except (struct_error, IndexError) as exc:",
            f"        raise CdrError(f'truncated {name} ({{len(data)}} bytes): {{exc}}') from None",
            "    except UnicodeDecodeError as exc:",
            f"        raise CdrError(f'{name}: a string is not UTF-8: {{exc}}') from None",
            "    if pos > len(data):",
            f"        raise CdrError(f'truncated {name} ({{len(data)}} bytes, {{pos}} needed)')",
            f"    return ({result})"]
    return "\n".join(src)


def _sequence_struct(cache: dict, code: str, n: int) -> struct.Struct:
    st = cache[n] = struct.Struct(f"<{n}{code}")
    if len(cache) > 64:  # lengths are fixed within a run; do not grow without bound
        cache.clear()
        cache[n] = st
    return st


@functools.lru_cache(maxsize=32)
def _codec(type_name: str, msg_dirs: tuple) -> MessageCodec:
    return MessageCodec(type_name, msg_dirs)


def codec(type_name: str, msg_dirs: Iterable[os.PathLike | str] = ()) -> MessageCodec:
    """The (cached) codec of a message type."""
    return _codec(normalize_type_name(type_name), tuple(str(d) for d in msg_dirs))


# -- the node-facing encoders and decoders ---------------------------------------------------

_STAMP = ("header.stamp.sec", "header.stamp.nanosec")


class StateEncoder:
    """TetherState bytes of a run's snapshots (strings and array sizes fixed by the first).

    Every TetherState field but the header comes from the snapshot attribute of the same
    name, so a field added to TetherState.msg needs a StateSnapshot attribute, not a change
    here (CdrError names the field when it is missing).
    """

    def __init__(self, snap, frame_id: str = "lvlh", msg_dirs: Iterable[os.PathLike | str] = ()):
        c = codec(STATE_TYPE, msg_dirs)
        fixed: dict[str, Any] = {"header.frame_id": frame_id}
        slots: dict[str, int] = {_STAMP[0]: 1, _STAMP[1]: 1}
        values: dict[str, Any] = {}
        for f in c.fields:
            if f.path.startswith("header."):
                if f.path not in fixed and f.path not in slots:
                    raise CdrError(f"TetherState {f.path}: no source for this header field")
                continue
            if "." in f.path:
                raise CdrError(f"TetherState {f.path}: nested fields other than the header "
                               "have no snapshot attribute")
            if not hasattr(snap, f.path):
                raise CdrError(f"TetherState field {f.path!r} has no attribute on "
                               f"{type(snap).__name__}")
            value = values[f.path] = getattr(snap, f.path)
            if f.kind == "string" or f.is_string:
                fixed[f.path] = value if f.kind == "string" else [str(v) for v in value]
            else:
                slots[f.path] = 1 if f.kind == "scalar" else len(value)
        lay = c.layout(fixed, slots)
        self._struct, self._args = lay.struct, lay.template
        s = lay.slots
        self._i_sec, self._i_nsec = s[_STAMP[0]][0], s[_STAMP[1]][0]
        self._arrays = []
        self._scalars = []
        for f in c.fields:
            if f.path not in s or f.path in _STAMP:
                continue
            if f.kind == "scalar":
                conv = (float if f.type_name.startswith("float")
                        else bool if f.type_name == "bool" else int)
                self._scalars.append((f.path, s[f.path][0], conv))
            else:
                self._arrays.append((f.path, s[f.path][0], s[f.path][1]))
        self._shape = tuple(n for _, _, n in self._arrays)
        self._encode = self._compile()
        self._strings = tuple((p, fixed[p]) for p in fixed if p != "header.frame_id")

    def matches(self, snap) -> bool:
        """True if `snap` has the strings and array sizes this layout was built for."""
        return (tuple(len(getattr(snap, n)) for n, _, _ in self._arrays) == self._shape
                and all((getattr(snap, p) if isinstance(v, str)
                         else [str(x) for x in getattr(snap, p)]) == v
                        for p, v in self._strings))

    def encode(self, snap, sec: int, nanosec: int) -> bytes:
        """Bytes of `snap` stamped (sec, nanosec).

        Raises:
            struct.error: an array of `snap` has another length than the layout's (build a
                new encoder; this one is then unusable).
        """
        return self._encode(snap, sec, nanosec)

    def _compile(self):
        """Straight-line filling of the slots (a loop over the fields costs 10 % more)."""
        lines = ["def encode(snap, sec, nanosec):", "    a = args",
                 f"    a[{self._i_sec}] = sec", f"    a[{self._i_nsec}] = nanosec"]
        for name, i, n in self._arrays:
            lines.append(f"    a[{i}:{i + n}] = snap.{name}.tolist()")
        for name, i, conv in self._scalars:
            lines.append(f"    a[{i}] = {conv.__name__}(snap.{name})")
        lines.append("    return pack(*a)")
        env = {"args": self._args, "pack": self._struct.pack}
        exec(compile("\n".join(lines), "<cdr TetherState encoder>", "exec"), env)
        return env["encode"]


class CommandEncoder:
    """ActuatorCommand bytes for one controller (controller name and channels fixed).

    Fields of ActuatorCommand.msg this encoder does not know take their ROS defaults.
    """

    def __init__(self, controller: str, channel_names: Sequence[str], frame_id: str = "",
                 msg_dirs: Iterable[os.PathLike | str] = ()):
        self._codec = codec(COMMAND_TYPE, msg_dirs)
        self._controller, self._channels = controller, tuple(channel_names)
        self._frame_id = frame_id
        self._by_mode: dict[tuple[str, str],
                            tuple[struct.Struct, list, int, int, int, int, int]] = {}

    def _layout(self, mode: str, run_id: str):
        n = len(self._channels)
        lay = self._codec.layout(
            {"header.frame_id": self._frame_id, "controller": self._controller, "mode": mode,
             "run_id": run_id, "channel_names": list(self._channels)},
            {_STAMP[0]: 1, _STAMP[1]: 1, "step": 1, "values": n, "saturated": n})
        s = lay.slots
        entry = (lay.struct, lay.template, s[_STAMP[0]][0], s[_STAMP[1]][0], s["step"][0],
                 s["values"][0], s["saturated"][0])
        if len(self._by_mode) > 64:  # a layout per (mode, run): a node serves one run at a time
            self._by_mode.clear()
        self._by_mode[(mode, run_id)] = entry
        return entry

    def encode(self, sec: int, nanosec: int, step: int, mode: str, values, saturated,
               run_id: str = "") -> bytes:
        """run_id: TetherState.run_id of the state answered (the sim drops other runs')."""
        entry = self._by_mode.get((mode, run_id)) or self._layout(mode, run_id)
        st, a, i_sec, i_nsec, i_step, i_val, i_sat = entry
        n = len(self._channels)
        if len(values) != n or len(saturated) != n:
            raise CdrError(f"command has {len(values)} values / {len(saturated)} flags for "
                           f"{n} channels {list(self._channels)}")
        a[i_sec] = sec
        a[i_nsec] = nanosec
        a[i_step] = step
        a[i_val:i_val + n] = [float(v) for v in values]
        a[i_sat:i_sat + n] = [bool(v) for v in saturated]
        return st.pack(*a)


_clock_pack = None  # Struct.pack of Clock, built on first use (needs the .msg files)


def _build_clock_pack():
    global _clock_pack
    lay = codec(CLOCK_TYPE).layout(slots={"clock.sec": 1, "clock.nanosec": 1})
    if lay.template != [ENCAPSULATION_LE, 0, 0]:
        raise CdrError(f"rosgraph_msgs/Clock is not just a stamp: fields {codec(CLOCK_TYPE).paths}")
    _clock_pack = lay.struct.pack
    return _clock_pack


def encode_clock(sec: int, nanosec: int) -> bytes:
    """rosgraph_msgs/Clock bytes."""
    return (_clock_pack or _build_clock_pack())(ENCAPSULATION_LE, sec, nanosec)


_STATE_INPUTS = (*_STAMP, "step", "run_id", "q", "q_dot", "output_names", "outputs")
_COMMAND = ("step", "run_id", "channel_names", "values")
_COMMAND_SATURATED = (*_COMMAND, "saturated")


_decoders: dict = {}  # built on first use (they need the .msg files)


def _decoder(type_name: str, names: tuple):
    fn = _decoders[names] = codec(type_name).decoder(names)
    return fn


def decode_state_inputs(data: bytes):
    """(sec, nanosec, step, run_id, q, q_dot, output_names, outputs) of TetherState bytes.

    Raises:
        CdrError: not little-endian CDR or too short.
    """
    return (_decoders.get(_STATE_INPUTS) or _decoder(STATE_TYPE, _STATE_INPUTS))(data)


_MEASUREMENT = ("header.stamp.sec", "header.stamp.nanosec", "step", "run_id", "coordinate_names",
                "q", "q_dot", "output_names", "outputs", "applied_inputs")


def decode_measurement(data: bytes):
    """(sec, nanosec, step, run_id, coordinate_names, q, q_dot, output_names, outputs,
    applied_inputs) of TetherState bytes: what an estimator needs of /tether/measurement.

    Raises:
        CdrError: not little-endian CDR or too short.
    """
    return (_decoders.get(_MEASUREMENT) or _decoder(STATE_TYPE, _MEASUREMENT))(data)


def decode_command(data: bytes, with_saturated: bool = False):
    """(step, run_id, channel_names, values) of ActuatorCommand bytes, plus the saturated
    flags as a fifth item when `with_saturated` (the hybrid switch passes them on).

    Raises:
        CdrError: not little-endian CDR or too short.
    """
    names = _COMMAND_SATURATED if with_saturated else _COMMAND
    return (_decoders.get(names) or _decoder(COMMAND_TYPE, names))(data)


_EVENT_IDENTITY = ("run_id", "kind", "source")


def decode_event_identity(data: bytes):
    """(run_id, kind, source) of Event bytes: what the start-up handshake reads.

    Raises:
        CdrError: not little-endian CDR or too short.
    """
    return (_decoders.get(_EVENT_IDENTITY) or _decoder(EVENT_TYPE, _EVENT_IDENTITY))(data)


def run_id_of(data: bytes, type_name: str) -> str | None:
    """The run_id field of TetherState, ActuatorCommand or Event bytes (`type_name` such as
    "tether_msgs/msg/Event"); None when the bytes are not a decodable message of that type."""
    try:
        (run_id,) = codec(type_name).decoder(("run_id",))(data)
    except CdrError:
        return None
    return run_id


def header_stamp_ns(cdr: bytes) -> int | None:
    """Stamp (ns) of a CDR message whose first field is a builtin_interfaces/Time.

    True for std_msgs/Header first (TetherState, ActuatorCommand, Event) and for
    rosgraph_msgs/Clock. Reads 8 bytes after the 4-byte encapsulation header, so recording
    and replay need no deserialization. None when the bytes are too short or the stamp is not
    plausible (negative seconds, nanoseconds >= 1e9).
    """
    if len(cdr) < 12:
        return None
    little = cdr[1] & 1  # encapsulation id 0x0001 CDR_LE / 0x0000 CDR_BE
    order = "little" if little else "big"
    sec = int.from_bytes(cdr[4:8], order, signed=True)
    nanosec = int.from_bytes(cdr[8:12], order, signed=False)
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec
