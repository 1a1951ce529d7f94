"""Read TetherSim MCAP logs without ROS: topics, decoded messages, metadata, scenario.

Messages are decoded with mcap-ros2-support from the ``ros2msg`` schemas in the file, so a log
is self-describing: fields are attributes (``msg.q``, ``msg.header.stamp.sec``); arrays of
numbers and strings are lists, ``uint8[]`` is ``bytes``.

A complete log (valid footer) is read through its index, messages in log-time order. A log
without a valid footer (writer killed with SIGKILL, a leftover ``*.mcap.part``) is read record
by record in file order up to the first incomplete record, with a :class:`TruncatedLogWarning`.
"""

from __future__ import annotations

import dataclasses
import os
import struct
import warnings
import zlib
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable, Iterable, Iterator, NamedTuple

from mcap.reader import SeekingReader
from mcap.records import Channel, DataEnd, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from tether_base.guarded_files import open_guarded
from tether_msgs_py.topics import COMMAND_TOPIC

from .errors import LogError, LogFormatError, LogNotFoundError, TruncatedLogWarning
from .command_publishers import COMMAND_PUBLISHERS_METADATA, CommandPublishers
from .writer import SCENARIO_METADATA_KEY, SCENARIO_METADATA_NAME

__all__ = ["open_log", "McapLog", "TopicInfo", "LogMessage", "RawLogMessage", "SequencedLogMessage",
           "message_to_dict"]

_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_AND_MAGIC = 1 + 8 + 20 + 8
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary_start, summary_offset_start, crc


class TopicInfo(NamedTuple):
    """One topic of a log; ``offered_qos_profiles`` is rosbag2's YAML ('' if unknown)."""

    type_name: str
    message_count: int
    offered_qos_profiles: str = ""
    message_encoding: str = ""  # the channel's: "cdr" in a ROS 2 log


class LogMessage(NamedTuple):
    topic: str
    log_time_ns: int
    message: Any


class SequencedLogMessage(NamedTuple):
    topic: str
    log_time_ns: int
    sequence: int
    message: Any


class RawLogMessage(NamedTuple):
    topic: str
    log_time_ns: int
    data: bytes
    type_name: str


def open_log(path: os.PathLike | str) -> "McapLog":
    """Open and check a log; see :class:`McapLog`.

    Raises:
        LogNotFoundError: no such file.
        LogFormatError: not a regular file (a directory, a FIFO, a device), empty, not MCAP,
            not the ``ros2`` profile, or header unreadable.
        LogError: the file cannot be opened (permissions, for instance).
    Warns:
        TruncatedLogWarning: no valid footer; only the readable part will be read.
    """
    return McapLog(path)


class McapLog:
    """A ROS 2 MCAP log on disk. Each query reopens the file, so queries may interleave.

    Attributes:
        path: the file.
        complete: False when the footer or summary is missing or damaged.
        profile, library: from the MCAP header.
    """

    def __init__(self, path: os.PathLike | str) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise LogNotFoundError(f"log {self.path} does not exist")
        if self.path.is_dir():
            raise LogFormatError(f"{self.path} is a directory, not an MCAP log file")
        with self._open() as f:
            size = os.fstat(f.fileno()).st_size
            head = f.read(len(_MAGIC))
            if not head:
                raise LogFormatError(f"{self.path} is empty (0 bytes), not an MCAP log")
            if head != _MAGIC:
                raise LogFormatError(
                    f"{self.path} is not an MCAP file: it starts with {head!r}, expected {_MAGIC!r}"
                )
            f.seek(0)
            reader = self._seeking_reader(f)
            try:
                header = reader.get_header()
            except Exception as err:
                raise LogFormatError(
                    f"{self.path} is truncated or damaged: "
                    f"its MCAP header record is unreadable ({err})"
                ) from None
            if header.profile != "ros2":
                raise LogFormatError(
                    f"{self.path} has MCAP profile {header.profile!r}; expected 'ros2' "
                    "(CDR messages with ros2msg schemas)"
                )
            self.profile, self.library = header.profile, header.library
            self.complete, self._summary, damage = False, None, ""
            f.seek(max(size - len(_MAGIC), 0))
            if size < 2 * len(_MAGIC) + _FOOTER_AND_MAGIC or f.read() != _MAGIC:
                damage = ("it does not end with a footer and the MCAP magic, so the writer did "
                          "not close it (killed?)")
            else:
                damage = self._summary_damage(f, size)
            if not damage:
                try:
                    self._summary = reader.get_summary()  # None: valid file without a summary
                    self.complete = True
                except Exception as err:
                    damage = f"its footer or summary is unreadable ({err})"
        if not self.complete:
            warnings.warn(
                TruncatedLogWarning(
                    f"{self.path}: {damage}; "
                    "reading records in file order up to the first incomplete one"
                ),
                stacklevel=3,
            )

    def __enter__(self) -> "McapLog":
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    # -- low level -----------------------------------------------------------------------------

    def _summary_damage(self, f, size: int) -> str:
        """'' when the footer's summary CRC matches the summary (or none was written), else
        what is wrong. The mcap library checks the chunks' CRCs, not this one: a byte flipped
        in a summary Schema record changed the schema every message was decoded with."""
        f.seek(size - _FOOTER_AND_MAGIC)
        opcode, length, start, _, crc = _FOOTER.unpack(f.read(_FOOTER.size))
        if opcode != 0x02 or length != _FOOTER.size - 9:
            return "its footer record is damaged"
        end = size - len(_MAGIC) - 4  # the CRC covers the summary and the footer up to itself
        if crc == 0 or start == 0:
            return ""
        if not len(_MAGIC) < start < end:
            return f"its footer points outside the file (summary at byte {start:,})"
        f.seek(start)
        value, left = 0, end - start
        while left > 0:
            block = f.read(min(left, 1 << 20))
            if not block:
                break
            value, left = zlib.crc32(block, value), left - len(block)
        if value != crc:
            return "its summary section does not match the footer's CRC (damaged)"
        return ""

    def _open(self):
        """The file for reading, if it is a regular file (tether_base.guarded_files: a FIFO
        must not block the open, /dev/zero is refused like it)."""
        if not self.path.exists():
            raise LogNotFoundError(f"log {self.path} does not exist")
        return open_guarded(self.path, "log", error=LogFormatError)

    def _seeking_reader(self, f) -> SeekingReader:
        # no record is longer than the file: a damaged length field must not make the mcap
        # library allocate up to its own 4 GiB limit
        return SeekingReader(f, validate_crcs=True,
                             record_size_limit=max(os.fstat(f.fileno()).st_size, 1))

    def _indexed(self) -> bool:
        return self.complete and self._summary is not None

    def _scan(self) -> Iterator[Any]:
        """Yield records in file order; stop quietly at the damage of an incomplete file."""
        with self._open() as f:
            size = max(os.fstat(f.fileno()).st_size, 1)
            records = StreamReader(f, validate_crcs=True, record_size_limit=size).records
            while True:
                try:
                    record = next(records)
                except StopIteration:
                    return
                except Exception as err:
                    if self.complete:
                        raise LogFormatError(
                            f"{self.path}: damaged record ({type(err).__name__}: {err})"
                        ) from None
                    return
                if isinstance(record, DataEnd):  # the summary after it repeats the schemas and
                    return  # channels, and is what may be damaged (_summary_damage)
                yield record

    def _iter_records(
        self, topics: set[str] | None
    ) -> Iterator[tuple[Schema | None, Channel, Message]]:
        if self._indexed():
            yielded = 0
            with self._open() as f:
                try:
                    for item in self._seeking_reader(f).iter_messages(
                        topics=topics, log_time_order=True
                    ):
                        yielded += 1
                        yield item
                except LogError:
                    raise
                except Exception as err:
                    raise LogFormatError(
                        f"{self.path}: damaged data ({type(err).__name__}: {err})"
                    ) from None
            self._check_count(topics, yielded)
            return
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        for record in self._scan():
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    raise LogFormatError(
                        f"{self.path}: message on unknown channel id {record.channel_id}"
                    )
                if topics is None or channel.topic in topics:
                    yield schemas.get(channel.schema_id), channel, record

    def _check_count(self, topics: set[str] | None, yielded: int) -> None:
        """A complete log's summary counts its messages: fewer read means damaged chunks
        the index still points at (zeroed bytes read as no message, not as an error)."""
        stats = self._summary.statistics if self._summary is not None else None
        if stats is None:
            return
        channels = self._summary.channels
        expected = sum(n for cid, n in stats.channel_message_counts.items()
                       if topics is None or (cid in channels and channels[cid].topic in topics))
        if yielded < expected:
            raise LogFormatError(f"{self.path}: damaged data: {yielded} of the {expected} "
                                 "messages its summary counts are readable")

    def _check_topics(self, topics: Iterable[str] | str | None) -> set[str] | None:
        if topics is None:
            return None
        wanted = {topics} if isinstance(topics, str) else set(topics)
        known = self.topics()
        unknown = wanted - set(known)
        if unknown:
            raise LogError(f"topic(s) {sorted(unknown)} not in {self.path}; it has {sorted(known)}")
        return wanted

    # -- queries ---------------------------------------------------------------------------------

    def topics(self) -> dict[str, TopicInfo]:
        """Return {topic: TopicInfo(type_name, message_count, offered_qos_profiles)}."""
        summary = self._summary
        if self._indexed() and summary.statistics is not None:
            counts = summary.statistics.channel_message_counts
            out: dict[str, TopicInfo] = {}
            for cid, channel in summary.channels.items():
                schema = summary.schemas.get(channel.schema_id)
                previous = out.get(channel.topic)
                out[channel.topic] = TopicInfo(
                    schema.name if schema else "",
                    counts.get(cid, 0) + (previous.message_count if previous else 0),
                    channel.metadata.get("offered_qos_profiles", ""),
                    channel.message_encoding,
                )
            return out
        found: dict[str, TopicInfo] = {}
        schemas: dict[int, Schema] = {}
        channel_topic: dict[int, str] = {}
        for record in self._scan():
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                schema = schemas.get(record.schema_id)
                channel_topic[record.id] = record.topic
                if record.topic not in found:
                    found[record.topic] = TopicInfo(
                        schema.name if schema else "",
                        0,
                        record.metadata.get("offered_qos_profiles", ""),
                        record.message_encoding,
                    )
            elif isinstance(record, Message) and record.channel_id in channel_topic:
                topic = channel_topic[record.channel_id]
                found[topic] = found[topic]._replace(message_count=found[topic].message_count + 1)
        return found

    def raw_messages(self, topics: Iterable[str] | str | None = None) -> Iterator[RawLogMessage]:
        """Yield RawLogMessage(topic, log_time_ns, cdr_bytes, type_name), e.g. for replay.

        Raises:
            LogError: a requested topic is not in the log.
            LogFormatError: damaged data in a complete log.
        """
        for schema, channel, message in self._iter_records(self._check_topics(topics)):
            yield RawLogMessage(
                channel.topic, message.log_time, message.data, schema.name if schema else ""
            )

    def messages(self, topics: Iterable[str] | str | None = None) -> Iterator[LogMessage]:
        """Yield LogMessage(topic, log_time_ns, decoded message), optionally for some topics.

        Raises:
            LogError: a requested topic is not in the log.
            LogFormatError: a message cannot be decoded with its schema, or damaged data.
        """
        for topic, log_time_ns, _, decoded in self._decoded(topics):
            yield LogMessage(topic, log_time_ns, decoded)

    def sequenced_messages(
        self, topics: Iterable[str] | str | None = None
    ) -> Iterator[SequencedLogMessage]:
        """As messages(), with each message's MCAP sequence number (per topic from 0, as the
        recorder writes them): what command_publishers() is keyed on."""
        for item in self._decoded(topics):
            yield SequencedLogMessage(*item)

    def command_publishers(self) -> CommandPublishers | None:
        """Who published each /tether/command (by sequence) and the node the sim integrated,
        from the recorder's metadata record; None for a log without it (in-process runs, a
        recorder stopped by SIGKILL, older logs)."""
        record = self.metadata().get(COMMAND_PUBLISHERS_METADATA)
        if record is None:
            return None
        commands = self.topics().get(COMMAND_TOPIC)
        try:
            return CommandPublishers.from_record(
                record, commands.message_count if commands is not None else 0)
        except ValueError as err:
            raise LogFormatError(f"{self.path}: {err}") from None
        except RecursionError:  # json.loads of a value nested thousands deep
            raise LogFormatError(
                f"{self.path}: metadata {COMMAND_PUBLISHERS_METADATA!r} does not parse: "
                "nested too deeply") from None

    def _decoded(self, topics) -> Iterator[tuple[str, int, int, Any]]:
        """(topic, log_time_ns, sequence, decoded message) in log-time order."""
        factory = DecoderFactory()
        decoders: dict[int, Callable[[bytes], Any]] = {}
        for schema, channel, message in self._iter_records(self._check_topics(topics)):
            decoder = decoders.get(channel.id)
            if decoder is None:
                try:
                    decoder = factory.decoder_for(channel.message_encoding, schema)
                except Exception as err:
                    raise LogFormatError(
                        f"{self.path}: schema of {channel.topic} does not parse: {err}"
                    ) from None
                if decoder is None:
                    raise LogFormatError(
                        f"{self.path}: topic {channel.topic} has message encoding "
                        f"{channel.message_encoding!r} / schema encoding "
                        f"{schema.encoding if schema else None!r}; expected 'cdr' / 'ros2msg'"
                    )
                decoders[channel.id] = decoder
            try:
                decoded = decoder(message.data)
            except Exception as err:
                raise LogFormatError(
                    f"{self.path}: message on {channel.topic} at log time {message.log_time} ns "
                    f"does not decode as {schema.name if schema else '?'}: {err}"
                ) from None
            yield channel.topic, message.log_time, message.sequence, decoded

    def metadata(self) -> dict[str, dict[str, str]]:
        """Return {record name: {key: value}}; a repeated name keeps the last record."""
        out: dict[str, dict[str, str]] = {}
        if self._indexed():
            with self._open() as f:
                try:
                    for record in self._seeking_reader(f).iter_metadata():
                        out[record.name] = dict(record.metadata)
                except Exception as err:
                    raise LogFormatError(f"{self.path}: damaged metadata ({err})") from None
            return out
        for record in self._scan():
            if isinstance(record, Metadata):
                out[record.name] = dict(record.metadata)
        return out

    def scenario_yaml(self) -> str:
        """Return the embedded scenario YAML text (metadata 'scenario', key 'yaml').

        Raises:
            LogFormatError: the log has no scenario record.
        """
        record = self.metadata().get(SCENARIO_METADATA_NAME)
        if record is None or SCENARIO_METADATA_KEY not in record:
            raise LogFormatError(
                f"{self.path} has no scenario: expected metadata record "
                f"{SCENARIO_METADATA_NAME!r} with key {SCENARIO_METADATA_KEY!r}"
            )
        return record[SCENARIO_METADATA_KEY]


def message_to_dict(message: Any) -> Any:
    """Convert a decoded message (mcap-ros2-support or rosbags) to plain dicts and lists."""
    if isinstance(message, SimpleNamespace) and hasattr(type(message), "__slots__"):
        return {name: message_to_dict(getattr(message, name)) for name in type(message).__slots__}
    if dataclasses.is_dataclass(message) and not isinstance(message, type):
        names = [  # rosbags: skip __msgtype__ and constants (UPPER_CASE names)
            f.name
            for f in dataclasses.fields(message)
            if not f.name.startswith("__") and not f.name.isupper()
        ]
        return {name: message_to_dict(getattr(message, name)) for name in names}
    if isinstance(message, (list, tuple)):
        return [message_to_dict(v) for v in message]
    if hasattr(message, "tolist") and not isinstance(message, (bytes, str)):
        return message.tolist()
    return message
