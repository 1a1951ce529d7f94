"""Stream ROS 2 messages to an MCAP log with rosbag2 conventions, with or without ROS.

Format: MCAP profile ``ros2``, chunked and compressed (zstd by default), one schema per type
(encoding ``ros2msg``, text from :mod:`tether_msgs_py.msg_definitions`), one channel per topic
(message encoding ``cdr``, channel metadata ``offered_qos_profiles`` as rosbag2 writes it), the
scenario as the metadata record ``scenario`` with key ``yaml``. Readable by ``rosbags`` and
``mcap-ros2-support``.

Two ways in:

- ``write(topic, cdr_bytes, log_time_ns)``: bytes already CDR-encoded, e.g. from an rclpy
  subscription created with ``raw=True`` (the recorder node);
- ``write_message(topic, msg, log_time_ns)``: a dict (or any object with the fields as
  attributes), encoded here without rclpy (the in-process batch run). Numpy arrays are accepted;
  unknown fields, wrong types and out-of-range integers are rejected before anything is written.

File life cycle (chosen so that a file at the final path is always complete): data is streamed
to ``<path>.part``; ``close()`` writes the summary and footer, fsyncs and renames the file to
``<path>``. A ``.part`` left behind means the writer died without closing (SIGKILL, power loss);
:func:`tether_sim.logs.open_log` reads such a file up to the damage and warns. Everything in
completed chunks is on disk; at most one chunk (``chunk_size`` bytes) is lost, fewer if the
caller calls ``flush()``.

Signals: :func:`install_signal_close` makes SIGINT/SIGTERM close the log cleanly, then continue
with the previous handler (SIGINT: KeyboardInterrupt; SIGTERM left at its default: SystemExit
with status 128 + 15 = 143, so ``finally`` blocks still run). A signal arriving while the same
thread is inside a writer call is deferred to the end of that call, so a record is never cut in
half; writes arriving from other threads after the signal close are dropped silently.
"""

from __future__ import annotations

import array
import atexit
import os
import signal
import sys
import threading
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import metadata as _importlib_metadata
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as _McapWriter

# Private module of mcap-ros2-support, on purpose: its public API (mcap_ros2.writer.Writer,
# register_msgdef / write_message) registers each channel itself without metadata, so the
# log would lose offered_qos_profiles, which the ros2 profile requires and which the
# recorder's and in-process logs must share (tests/test_log_metadata.py). Measured with
# bench/mcap_writer.py (bench/run_all.py, 2026-12-15 14:08 UTC): public Writer 38 us per
# TetherState and channel metadata keys [], this writer 81 us (most of it the field checks of
# _plain, which the public Writer does not do).
try:
    from mcap_ros2._dynamic import serialize_dynamic
except ImportError as _err:  # a release that moved it: say so instead of a bare ImportError
    raise ImportError(f"mcap-ros2-support no longer has _dynamic.serialize_dynamic ({_err}); "
                      "tether_sim.logs.writer needs a dict -> CDR encoder") from _err

from tether_msgs_py.errors import MessageDefinitionError as _ContractDefinitionError
from tether_msgs_py.msg_definitions import (
    FieldSpec,
    build_ros2msg_schema,
    normalize_type_name,
    parse_ros2msg_schema,
)

from .errors import LogExistsError, LogWriteError, MessageDefinitionError

__all__ = [
    "McapLogWriter",
    "install_signal_close",
    "SCENARIO_METADATA_NAME",
    "SCENARIO_METADATA_KEY",
]

SCENARIO_METADATA_NAME = "scenario"
SCENARIO_METADATA_KEY = "yaml"

_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
_INT_RANGES = {
    "byte": (0, 2**8 - 1), "char": (-(2**7), 2**7 - 1),
    "int8": (-(2**7), 2**7 - 1), "uint8": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1), "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1), "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1), "uint64": (0, 2**64 - 1),
}


def _library_identifier() -> str:
    def ver(dist: str) -> str:
        try:
            return _importlib_metadata.version(dist)
        except _importlib_metadata.PackageNotFoundError:
            return "unknown"

    return " ".join(f"{dist}/{ver(dist)}" for dist in ("tethersim", "mcap", "mcap-ros2-support"))


@dataclass
class _Topic:
    channel_id: int
    type_name: str
    sequence: int = 0


@dataclass
class _Schema:
    schema_id: int
    text: str
    fields: dict[str, list[FieldSpec]]
    encoder: Callable[[Any], bytes]


def _check_scalar(value: Any, type_name: str, where: str) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if type_name in ("string", "wstring"):
        if isinstance(value, str):
            return value
    elif type_name == "bool":
        if isinstance(value, bool):
            return value
    elif type_name in ("float32", "float64"):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif isinstance(value, int) and not isinstance(value, bool):
        low, high = _INT_RANGES[type_name]
        if not low <= value <= high:
            raise LogWriteError(
                f"{where} = {value} is out of range for {type_name}: [{low}, {high}]"
            )
        return value
    raise LogWriteError(f"{where} = {value!r} ({type(value).__name__}) is not a valid {type_name}")


class McapLogWriter:
    """Write one MCAP log. See the module docstring for the format and the file life cycle.

    Args:
        path: final file path (conventionally ``*.mcap``); parent directories are created.
        metadata: records written at the start, {name: {key: value}} (strings only).
        compression: "zstd", "lz4" or "none" (per chunk).
        chunk_size: uncompressed bytes per chunk, > 0.
        overwrite: replace an existing file (and a stale ``.part``) instead of failing.
        msg_dirs: extra directories searched first for ``<pkg>/msg/<Name>.msg``.

    Attributes:
        path, part_path: final file and the file written until ``close()``.
        closed: True after ``close()``/``abort()``; ``closed_by_signal``: the signal number
            if a signal closed it (later writes are then dropped and counted in
            ``dropped_after_close`` instead of raising).
        message_count: messages written so far (compare with messages received: 0 lost).

    Raises:
        LogExistsError: ``path`` or ``path.part`` exists and ``overwrite`` is False.
        LogWriteError: bad compression, chunk size or metadata.
    """

    def __init__(
        self,
        path: os.PathLike | str,
        *,
        metadata: Mapping[str, Mapping[str, str]] | None = None,
        compression: str = "zstd",
        chunk_size: int = 1 << 20,
        overwrite: bool = False,
        msg_dirs: Iterable[os.PathLike | str] = (),
    ) -> None:
        if compression not in _COMPRESSION:
            raise LogWriteError(
                f"compression = {compression!r} is not allowed: "
                f"must be one of {sorted(_COMPRESSION)}"
            )
        if not isinstance(chunk_size, int) or chunk_size <= 0:
            raise LogWriteError(
                f"chunk_size = {chunk_size!r} is not allowed: must be an int > 0 (bytes)"
            )
        initial = [
            (name, self._check_metadata(name, data)) for name, data in (metadata or {}).items()
        ]
        self.path = Path(path)
        self.part_path = self.path.with_name(self.path.name + ".part")
        if self.path.exists() and not overwrite:
            raise LogExistsError(
                f"log {self.path} already exists; pass overwrite=True to replace it"
            )
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._stream = open(self.part_path, "wb" if overwrite else "xb")
        except FileExistsError:
            raise LogExistsError(
                f"{self.part_path} exists: a partial log from an interrupted recording, or another "
                "writer is writing it; remove it or pass overwrite=True"
            ) from None
        self._mcap = _McapWriter(
            self._stream, chunk_size=chunk_size, compression=_COMPRESSION[compression]
        )
        self._mcap.start(profile="ros2", library=_library_identifier())
        self._msg_dirs = tuple(msg_dirs)
        self._schemas: dict[str, _Schema] = {}
        self._topics: dict[str, _Topic] = {}
        self._lock = threading.Lock()
        self._tls = threading.local()
        self.closed = False
        self.closed_by_signal: int | None = None
        self.dropped_after_close = 0
        self.message_count = 0
        self._closing_metadata: dict[str, Callable[[], Mapping[str, str]]] = {}
        for name, data in initial:
            self._mcap.add_metadata(name, data)

    # -- guarding against signals and threads -------------------------------------------------

    def _in_call(self) -> bool:
        return getattr(self._tls, "depth", 0) > 0

    @contextmanager
    def _guard(self) -> Iterator[None]:
        """Hold the writer lock; on leaving the outermost call run a deferred close."""
        tls = self._tls
        if self._in_call():  # only a signal handler can re-enter in the same thread
            raise LogWriteError(
                "writer re-entered from a signal handler during another writer call; "
                "only close() may be called there (use install_signal_close)"
            )
        tls.depth = 1
        try:
            with self._lock:
                yield
        finally:
            tls.depth = 0
            then = getattr(tls, "pending_signal", None)
            if then is not None or getattr(tls, "pending_close", False):
                tls.pending_signal, tls.pending_close = None, False
                self.close()
                if then is not None:
                    then()

    def _close_on_signal(self, signum: int, then: Callable[[], None]) -> None:
        """Close now, or at the end of the writer call this thread is in; then run ``then``."""
        self.closed_by_signal = signum
        if self._in_call():
            self._tls.pending_signal = then
            return
        self.close()
        then()

    def _writable(self) -> bool:
        if not self.closed:
            return True
        if self.closed_by_signal is not None:
            self.dropped_after_close += 1
            return False
        raise LogWriteError(f"log {self.path} is closed; no more writes")

    # -- topics and metadata -----------------------------------------------------------------

    def _schema(self, type_name: str) -> _Schema:
        schema = self._schemas.get(type_name)
        if schema is None:
            text = build_ros2msg_schema(type_name, self._msg_dirs)
            fields = parse_ros2msg_schema(text, type_name)
            encoder = serialize_dynamic(type_name, text)[type_name]
            schema_id = self._mcap.register_schema(type_name, "ros2msg", text.encode("utf-8"))
            schema = self._schemas[type_name] = _Schema(schema_id, text, fields, encoder)
        return schema

    def add_topic(self, topic: str, type_name: str, qos_profile_yaml: str | None = None) -> None:
        """Register ``topic`` (absolute ROS name) with message type 'pkg/msg/Name'.

        ``qos_profile_yaml`` is the publishers' offered QoS in rosbag2 YAML (written by
        :func:`tether_msgs_py.qos.to_rosbag2_yaml`, the one writer of it, so the recorder's and the
        in-process logs' channels are identical); None records it as unknown (empty string). Adding
        a topic again with the same type is a no-op.

        Raises:
            LogWriteError: bad topic name, or the topic exists with another type.
            MessageDefinitionError: no ``.msg`` definition for the type or a dependency.
        """
        if not isinstance(topic, str) or not topic.startswith("/") or len(topic) < 2:
            raise LogWriteError(
                f"topic = {topic!r} is not allowed: "
                "must be an absolute ROS name like '/tether/state'"
            )
        try:
            full = normalize_type_name(type_name)
        except _ContractDefinitionError as err:
            raise MessageDefinitionError(str(err)) from None
        with self._guard():
            if not self._writable():
                return
            known = self._topics.get(topic)
            if known is not None:
                if known.type_name != full:
                    raise LogWriteError(
                        f"topic {topic} already has type {known.type_name}, not {full}"
                    )
                return
            try:
                schema = self._schema(full)
            except _ContractDefinitionError as err:
                raise MessageDefinitionError(str(err)) from None
            channel_id = self._mcap.register_channel(
                topic, "cdr", schema.schema_id, {"offered_qos_profiles": qos_profile_yaml or ""}
            )
            self._topics[topic] = _Topic(channel_id, full)

    @staticmethod
    def _check_metadata(name: str, data: Mapping[str, str]) -> dict[str, str]:
        if not isinstance(name, str) or not name:
            raise LogWriteError(
                f"metadata name = {name!r} is not allowed: must be a non-empty string"
            )
        if not isinstance(data, Mapping) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in data.items()
        ):
            raise LogWriteError(f"metadata {name!r} must be a mapping of str to str")
        return dict(data)

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Write a metadata record {key: value} (strings) named ``name``."""
        data = self._check_metadata(name, data)
        with self._guard():
            if self._writable():
                self._mcap.add_metadata(name, data)

    def add_closing_metadata(self, name: str, provider: Callable[[], Mapping[str, str]]) -> None:
        """Write the metadata record ``provider()`` returns when the log is closed (also by a
        signal): for what is known only at the end. A provider that fails loses its record,
        never the log."""
        self._closing_metadata[name] = provider

    def add_scenario(self, scenario_yaml: str) -> None:
        """Embed the scenario YAML text as metadata record 'scenario', key 'yaml' (verbatim)."""
        if not isinstance(scenario_yaml, str):
            raise LogWriteError(
                f"scenario_yaml must be the YAML text (str), got {type(scenario_yaml).__name__}"
            )
        self.add_metadata(SCENARIO_METADATA_NAME, {SCENARIO_METADATA_KEY: scenario_yaml})

    # -- messages ------------------------------------------------------------------------------

    def _topic(self, topic: str) -> _Topic:
        info = self._topics.get(topic)
        if info is None:
            raise LogWriteError(
                f"topic {topic!r} was not added; call add_topic first "
                f"(known: {sorted(self._topics)})"
            )
        return info

    def write(
        self,
        topic: str,
        cdr_bytes: bytes | bytearray | memoryview,
        log_time_ns: int,
        publish_time_ns: int | None = None,
        sequence: int | None = None,
    ) -> None:
        """Write one CDR-encoded message (with its 4-byte encapsulation header).

        Times are integer nanoseconds (``log_time_ns``: when recorded; ``publish_time_ns``
        defaults to it). ``sequence`` defaults to a per-topic counter from 0.

        Raises:
            LogWriteError: unknown topic, bad times, data not bytes or shorter than 4 bytes.
        """
        if not isinstance(cdr_bytes, (bytes, bytearray, memoryview)) or len(cdr_bytes) < 4:
            raise LogWriteError(
                f"message on {topic}: data must be CDR bytes (>= 4 bytes), "
                f"got {type(cdr_bytes).__name__}"
            )
        publish_time_ns = log_time_ns if publish_time_ns is None else publish_time_ns
        for name, value in (("log_time_ns", log_time_ns), ("publish_time_ns", publish_time_ns)):
            is_int = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
            if not is_int or not 0 <= value < 2**64:
                raise LogWriteError(
                    f"{name} = {value!r} is not allowed: must be an int in [0, 2**64) ns"
                )
        with self._guard():
            if not self._writable():
                return
            info = self._topic(topic)
            seq = info.sequence if sequence is None else int(sequence)
            self._mcap.add_message(
                info.channel_id, int(log_time_ns), bytes(cdr_bytes), int(publish_time_ns), seq
            )
            info.sequence = seq + 1
            self.message_count += 1

    def encode(self, topic: str, message: Any) -> bytes:
        """Return the CDR bytes of ``message`` (dict or object) for ``topic``'s type.

        Raises:
            LogWriteError: unknown topic, unknown field, wrong type or out-of-range value.
        """
        with self._guard():
            info = self._topic(topic)
            schema = self._schemas[info.type_name]
        plain = _plain(message, info.type_name, schema.fields, topic)
        try:
            return schema.encoder(plain)
        except Exception as err:  # the dynamic encoder's own errors (struct, ValueError, ...)
            raise LogWriteError(
                f"message on {topic} cannot be encoded as {info.type_name}: {err}"
            ) from err

    def write_message(
        self, topic: str, message: Any, log_time_ns: int, publish_time_ns: int | None = None
    ) -> None:
        """Encode ``message`` (dict or object, numpy arrays allowed) and write it.

        Missing fields take their ROS defaults (0, "", empty array). Nothing is written if
        the message is invalid.

        Raises:
            LogWriteError: see :meth:`encode` and :meth:`write`.
        """
        self.write(topic, self.encode(topic, message), log_time_ns, publish_time_ns)

    # -- end of file ---------------------------------------------------------------------------

    def flush(self, fsync: bool = False) -> None:
        """Write the chunk in progress to disk (costs compression ratio if done often)."""
        with self._guard():
            if self.closed:
                return
            self._mcap.flush()
            if fsync:
                os.fsync(self._stream.fileno())

    def close(self) -> None:
        """Finish the file (summary, footer), fsync, rename ``.part`` to the final path.

        Idempotent. If finishing fails, the ``.part`` file is left and the error propagates.
        Called from a signal handler that interrupted another writer call of this thread, the
        close is deferred to the end of that call.
        """
        if self._in_call():
            self._tls.pending_close = True
            return
        with self._guard():
            if self.closed:
                return
            self.closed = True
            try:
                self._write_closing_metadata()
                self._mcap.finish()
                self._stream.flush()
                os.fsync(self._stream.fileno())
            finally:
                self._stream.close()
            os.replace(self.part_path, self.path)

    def _write_closing_metadata(self) -> None:
        for name, provider in self._closing_metadata.items():
            try:
                data = self._check_metadata(name, provider())
            except Exception:  # e.g. the ROS context already gone in a signal stop
                continue
            self._mcap.add_metadata(name, data)

    def abort(self) -> None:
        """Stop without finishing: close and delete the ``.part`` file (nothing is left)."""
        with self._guard():
            if self.closed:
                return
            self.closed = True
            self._stream.close()
            self.part_path.unlink(missing_ok=True)

    def __enter__(self) -> "McapLogWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the file, also when the body raised (the log up to the error is kept)."""
        self.close()

    @property
    def topics(self) -> dict[str, str]:
        """{topic: 'pkg/msg/Name'} registered so far."""
        return {topic: info.type_name for topic, info in self._topics.items()}


def _plain(
    message: Any, type_name: str, defs: dict[str, list[FieldSpec]], where: str
) -> dict[str, Any]:
    """Convert a dict or object of ``type_name`` to plain dicts/lists of checked Python values."""
    fields = defs[type_name]
    if isinstance(message, Mapping):
        unknown = set(message) - {f.name for f in fields}
        if unknown:
            raise LogWriteError(
                f"{where}: unknown field(s) {sorted(unknown)} for {type_name}; "
                f"fields are {[f.name for f in fields]}"
            )
        get = message.get
    else:
        def get(name: str) -> Any:
            return getattr(message, name, None)

    out: dict[str, Any] = {}
    for field in fields:
        value = get(field.name)
        if value is None:
            continue
        at = f"{where}.{field.name}"
        if not field.is_array:
            out[field.name] = (
                _check_scalar(value, field.type_name, at)
                if field.is_primitive
                else _plain(value, field.type_name, defs, at)
            )
            continue
        if isinstance(value, (bytes, bytearray)) and field.type_name in ("uint8", "byte"):
            out[field.name] = bytes(value)
            continue
        if isinstance(value, (np.ndarray, array.array)):
            value = value.tolist()
        if not isinstance(value, (list, tuple)):
            raise LogWriteError(
                f"{at} must be a sequence of {field.type_name}, got {type(value).__name__}"
            )
        if field.is_primitive:
            out[field.name] = [
                _check_scalar(v, field.type_name, f"{at}[{i}]") for i, v in enumerate(value)
            ]
        else:
            out[field.name] = [
                _plain(v, field.type_name, defs, f"{at}[{i}]") for i, v in enumerate(value)
            ]
    return out


def install_signal_close(
    writer: McapLogWriter, signals: Iterable[int] = (signal.SIGINT, signal.SIGTERM)
) -> Callable[[], None]:
    """Close ``writer`` cleanly on the given signals; return a function that undoes this.

    On the first signal the previous handlers are restored, the log is closed (deferred to the
    end of a writer call in progress in this thread), then the previous handler runs: a Python
    handler is called (SIGINT's default raises KeyboardInterrupt), SIG_IGN does nothing, SIG_DFL
    raises ``SystemExit(128 + signum)``. Also registers ``writer.close`` with :mod:`atexit`.

    Call it from the main thread. In an rclpy process call it BEFORE ``rclpy.init()``: rclpy's
    own C handlers then run first (waking the executor) and chain to this one, and ``spin()``
    ends with SystemExit/KeyboardInterrupt. Installed after ``rclpy.init()`` it replaces
    rclpy's handlers and an idle executor never wakes up (checked here with rclpy Kilted), so
    that order triggers a RuntimeWarning.
    """
    rclpy = sys.modules.get("rclpy")
    if rclpy is not None and getattr(rclpy, "ok", lambda: False)():
        warnings.warn(
            "install_signal_close() called after rclpy.init(): an idle executor will not wake up "
            "on SIGINT/SIGTERM; call it before rclpy.init()",
            RuntimeWarning,
            stacklevel=2,
        )
    previous = {sig: signal.getsignal(sig) for sig in signals}

    def restore() -> None:
        for sig, handler in previous.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
        atexit.unregister(writer.close)

    def on_signal(signum: int, frame: Any) -> None:
        restore()
        prev = previous.get(signum)

        def then() -> None:
            if callable(prev):
                prev(signum, frame)
            elif prev != signal.SIG_IGN:
                raise SystemExit(128 + signum)

        writer._close_on_signal(signum, then)

    for sig in previous:
        signal.signal(sig, on_signal)
    atexit.register(writer.close)
    return restore
