"""The `recorder` node: streams the run's topics to an MCAP log, without deserializing them.

Run:  python -m tether_sim.nodes.recorder_node --ros-args --params-file recorder.yaml

Subscriptions are raw (CDR bytes straight from the middleware) and taken through a private
wait set (tether_base.node.runtime.HotLoop); each message goes to `McapLogWriter.write` as is.

Times (rosbag2's meaning, so other tools read the log as they expect):
    log_time     = receive time, ns of the system clock (the middleware's received_timestamp;
                   time.time_ns() where the rmw gives none);
    publish_time = the message's header stamp = sim time (/clock for rosgraph_msgs/Clock),
                   read from the first 8 CDR bytes; a replay paced on it is deterministic.
Sequence numbers count per topic from 0.

No loss at full lock-step speed: reliable subscriptions with a deep reader history
(`queue_depth`, default 10,000 messages per topic, about 3 MB for TetherState), so a
scheduling hiccup of the recorder is absorbed by the middleware instead of dropping samples;
events also transient-local, like their publishers (tether_msgs_py.qos).

CPU: after taking what is queued the recorder sleeps `batch_s` (5 ms) so it wakes once per
batch, not per message: a third less CPU taken from the lock-step loop on a two-core machine
(measured: 3.3 s instead of 5.1 s for 20,000 steps), nothing lost (the reader history holds
the 5 ms of messages).

One run only (tether_base.run_identity): the `run_id` parameter (the runner sets it), or the
first run heard of. States, commands and events of other runs are not written (counted, said
once). Every command of the run is written, whichever node sent it, and its publisher is kept
(the middleware's publisher id, named by the graph): on closing, the metadata record
`tethersim_command_publishers` (tether_sim.logs.command_publishers) names the node of each
command and `command_node`, the one the sim integrates; /clock, which carries no id, is
written only from the
participant (process) that published the run's first state (the first 12 bytes of a DDS
publisher id are its participant's), and held until that state is seen. The recorder answers
the sim's start-up handshake with peer_ready once its subscriptions exist.

Stops by itself once it has seen the sim's run_complete or run_aborted Event and no message
arrived for `quiet_s` (at most `linger_s` after the event); on SIGINT/SIGTERM it closes the
file (tether_sim.logs.install_signal_close), which is then valid, and exits 0.
"""

from __future__ import annotations

import os
import sys
import time
import warnings

from tether_base.node.runtime import (EXIT_ERROR, EXIT_OK, HotLoop, NodeParameterError, declare,
                                      node_session, message_class, run_main)
from tether_base.node.publisher_names import PublisherNames, gid_of, participant_of
from tether_base.node.run_peer import RunPeer
from tether_msgs_py.cdr import header_stamp_ns, run_id_of
from tether_sim.logs.command_publishers import (COMMAND_PUBLISHERS_METADATA, CommandPublishers,
                                                PublisherRuns)
from tether_msgs_py.qos import qos_for_topic, to_rosbag2_yaml
from tether_msgs_py.topics import (CLOCK_TOPIC, CLOCK_TYPE, COMMAND_TOPIC, EVENT_TYPE,
                                   COMMAND_TYPE, EVENTS_TOPIC, MEASUREMENT_TOPIC, MODEL_TOPIC,
                                   STATE_TOPIC, TOPIC_TYPES)

__all__ = ["RecorderNode", "main", "NODE_NAME", "topic_type", "END_EVENT_KINDS"]

NODE_NAME = "recorder"
END_EVENT_KINDS = ("run_complete", "run_aborted")
DEFAULT_TOPICS = [CLOCK_TOPIC, STATE_TOPIC, COMMAND_TOPIC, EVENTS_TOPIC]


def topic_type(topic: str) -> str:
    """Message type of a TetherSim topic ('pkg/msg/Name'); ValueError for an unknown topic."""
    if topic in TOPIC_TYPES:
        return TOPIC_TYPES[topic]
    if topic.startswith(COMMAND_TOPIC + "/"):
        return COMMAND_TYPE  # /tether/command/<controller>
    raise ValueError(f"unknown topic {topic!r}: known {sorted(TOPIC_TYPES)} and "
                     f"{COMMAND_TOPIC}/<controller>")


def _scenario_text(name: str, spec_file: str, scenario_file: str) -> tuple[str | None, str]:
    """(the scenario YAML to embed, the file it came from) of the node's run_spec or
    scenario_file parameter; errors name the parameter."""
    if spec_file:
        from tether_base.run_spec import RunSpec

        try:
            spec = RunSpec.read(spec_file)
        except ValueError as exc:
            raise NodeParameterError(name, "run_spec", spec_file,
                                     f"a run spec file ({exc})") from None
        return spec.source_yaml, spec_file
    if scenario_file:
        try:
            with open(scenario_file, encoding="utf-8") as f:
                return f.read(), scenario_file
        except OSError as exc:
            raise NodeParameterError(name, "scenario_file", scenario_file,
                                     f"a readable file ({exc.strerror})") from None
    return None, ""


class RecorderNode:
    def __init__(self, node, executor):
        from rclpy.parameter import Parameter

        self.node = node
        name = node.get_name()
        output_path = declare(node, "output_path", "", "MCAP file to write (required)")
        topics = declare(node, "topics", None, "topics to record (default: all four)",
                         ptype=Parameter.Type.STRING_ARRAY)
        spec_file = declare(node, "run_spec", "", "the run's run_spec.json: its scenario is "
                            "embedded as metadata")
        scenario_file = declare(node, "scenario_file", "", "or a scenario YAML embedded as "
                                "metadata (as it is: the recorder does not resolve it)")
        overwrite = declare(node, "overwrite", False, "replace an existing output file")
        command_node = declare(node, "command_node", "", "the node whose /tether/command "
                               "messages the sim integrates (the wiring's controller), named "
                               "in the log beside every command's publisher; '' = any node")
        depth = declare(node, "queue_depth", 10000, "reader history per topic (messages)",
                        low=1, high=10_000_000)
        self.quiet_s = declare(node, "quiet_s", 0.3, "s without messages after the run's end "
                               "event before stopping", low=0.0, high=60.0)
        self.linger_s = declare(node, "linger_s", 10.0, "s at most after the run's end event "
                                "(waited only while states or clocks are missing)",
                                low=0.0, high=600.0)
        self.batch_s = declare(node, "batch_s", 0.005, "s to let messages queue up between "
                               "takes (fewer wake-ups, less CPU taken from the lock-step loop)",
                               low=0.0, high=1.0)
        if not output_path:
            raise NodeParameterError(name, "output_path", output_path,
                                     "required: the MCAP file to write")
        self.topics = [t for t in (topics if topics is not None else DEFAULT_TOPICS) if t]
        if not self.topics:
            raise NodeParameterError(name, "topics", topics, "at least one topic")
        types = {}
        for topic in self.topics:
            try:
                types[topic] = topic_type(topic)
            except ValueError as exc:
                raise NodeParameterError(name, "topics", topic, str(exc)) from None
        scenario_yaml, scenario_file = _scenario_text(name, spec_file, scenario_file)
        self._open_writer(name, output_path, overwrite, scenario_file, scenario_yaml)
        self.counts = dict.fromkeys(self.topics, 0)
        self.foreign = dict.fromkeys(self.topics, 0)  # other runs' messages, not written
        self._clock_unfiltered = STATE_TOPIC not in self.topics  # no state tells the sim apart
        self.command_node = command_node
        self.publishers = PublisherNames(node, COMMAND_TOPIC)
        self.command_publishers = PublisherRuns()  # publisher gid of each written command
        self._unnamed: set = set()  # gids the graph has not named yet (asked again each wake)
        self.publisher_record: dict[str, str] = {}  # as written when the log closed
        if COMMAND_TOPIC in self.topics:
            self.writer.add_closing_metadata(COMMAND_PUBLISHERS_METADATA, self._publisher_record)
        self._held_clock: list[tuple[bytes, bytes, int, int]] = []  # before the first state
        self.end_seen_at = None
        self.end_kind = None
        self.write_error = ""  # the OS error that stopped the recording
        self.expected: dict[str, int] = {}  # messages per topic a whole run has (from its end)
        self.loop = HotLoop(node, self._subscribe(types, depth), executor)
        # after the subscriptions: peer_ready means "recording"
        self.run = RunPeer(node, executor=executor)

    def _open_writer(self, name, output_path, overwrite, scenario_file, scenario_yaml) -> None:
        """The MCAP writer, closed by a stop signal; the scenario embedded as metadata."""
        from tether_sim.logs import LogExistsError, McapLogWriter, install_signal_close

        try:
            self.writer = McapLogWriter(output_path, overwrite=overwrite, metadata={
                "tethersim_recorder": {
                    "log_time": "receive time (system clock, ns)",
                    "publish_time": "header stamp (sim time, ns)",
                    "scenario_file": os.path.abspath(scenario_file) if scenario_file else "",
                }})
        except LogExistsError as exc:
            raise NodeParameterError(name, "output_path", output_path,
                                     "a file that does not exist yet, or -p overwrite:=true "
                                     f"({str(exc).split(': pass overwrite')[0]})") from None
        with warnings.catch_warnings():
            # it warns when rclpy is initialized: here rclpy installed no handlers of its own
            # (SignalHandlerOptions.NO) and the loop wakes every 50 ms, so the handler runs
            warnings.simplefilter("ignore", RuntimeWarning)
            self._restore_signals = install_signal_close(self.writer)
        if scenario_yaml is not None:
            self.writer.add_scenario(scenario_yaml)

    def _subscribe(self, types: dict[str, str], depth: int) -> list:
        """A raw subscription per topic, with the QoS its publishers offer (the contract's
        table) and a deep reader history; each topic registered in the log first."""
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        entries = []
        for topic in self.topics:
            spec = qos_for_topic(topic)
            self.writer.add_topic(topic, types[topic], to_rosbag2_yaml(spec))
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=(DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local
                                         else DurabilityPolicy.VOLATILE))
            handler = self._handler(topic, types[topic])
            sub = self.node.create_subscription(message_class(types[topic]), topic, handler, qos,
                                                raw=True)
            entries.append((sub, handler, True))
        return entries

    def _handler(self, topic: str, type_name: str):
        write = self.writer.write
        counts = self.counts
        now_ns = time.time_ns
        # the sim's own topics (its states, its model description): their publisher must be
        # the run's sim
        is_events = type_name == EVENT_TYPE
        is_state = topic in (STATE_TOPIC, MEASUREMENT_TOPIC, MODEL_TOPIC)
        is_command = topic == COMMAND_TOPIC
        has_run_id = type_name != CLOCK_TYPE

        def on_message(data: bytes, info) -> None:
            log_ns = info.get("received_timestamp", 0) if isinstance(info, dict) else 0
            if not log_ns:
                log_ns = now_ns()
            stamp = header_stamp_ns(data)
            stamp = log_ns if stamp is None else stamp
            if has_run_id:
                if not self.run.accepts(run_id_of(data, type_name) or ""):
                    self._foreign(topic)
                    return
                if is_command:
                    self._note_publisher(info)
                if is_state and not self.run.from_sim(info):
                    self._foreign(topic)  # the run's id from another process
                    return
                if topic == STATE_TOPIC and self._held_clock:  # the run's sim is known now
                    self._flush_held_clock()
            elif not self._clock_of_run(data, info, log_ns, stamp):
                return
            write(topic, data, log_ns, stamp)
            counts[topic] += 1
            if is_events:
                self._check_end(data)

        return on_message

    def _note_publisher(self, info) -> None:
        gid = gid_of(info)
        if gid not in self.command_publishers.keys and self.publishers.name_of(gid) is None:
            self._unnamed.add(gid)
        self.command_publishers.add(gid)

    def _name_new_publishers(self) -> None:
        """Ask the graph for the publishers not named yet, while they are still in it."""
        for gid in list(self._unnamed):
            if gid is None or self.publishers.name_of(gid) is not None:
                self._unnamed.discard(gid)

    def _publisher_record(self) -> dict[str, str]:
        """The log's command-publisher record (written when the log closes)."""
        if self._unnamed:
            try:
                self.publishers.refresh()
            except Exception:  # a signal stop: the context may be gone; unnamed stays unknown
                pass
        self.publisher_record = self.command_publishers.record(
            lambda gid: None if gid is None else self.publishers.name_of(gid),
            self.command_node)
        return self.publisher_record

    def _foreign(self, topic: str) -> None:
        self.foreign[topic] += 1
        if sum(self.foreign.values()) == 1:
            self.node.get_logger().warning(
                f"a message of another run or publisher on {topic} not recorded: this recorder "
                f"records run {self.run.run_id!r} (said once; counts at the end)")

    def _clock_of_run(self, data: bytes, info, log_ns: int, stamp: int) -> bool:
        """True to write this /clock message now: it comes from the run's sim (the participant
        RunPeer knows from run_waiting or the first state); held (False) until that is known."""
        if self._clock_unfiltered:
            return True
        sim = self.run.sim_participant
        if participant_of(info) is None:  # no publisher ids from this middleware: cannot tell
            return True
        if sim is None:
            if len(self._held_clock) < 100_000:
                self._held_clock.append((data, participant_of(info), log_ns, stamp))
            return False
        if self._held_clock:
            self._flush_held_clock()
        if participant_of(info) in (sim, None):
            return True
        self._foreign(CLOCK_TOPIC)
        return False

    def _flush_held_clock(self) -> None:
        held, self._held_clock = self._held_clock, []
        if CLOCK_TOPIC not in self.counts:
            return
        for data, participant, log_ns, stamp in held:
            if participant in (self.run.sim_participant, None):
                self.writer.write(CLOCK_TOPIC, data, log_ns, stamp)
                self.counts[CLOCK_TOPIC] += 1
            else:
                self.foreign[CLOCK_TOPIC] += 1

    def _check_end(self, data: bytes) -> None:
        from rclpy.serialization import deserialize_message
        from tether_msgs.msg import Event

        event = deserialize_message(data, Event)  # events are rare: decoding them is cheap
        if event.kind in END_EVENT_KINDS and self.end_seen_at is None and event.source == "sim":
            self.end_seen_at = time.monotonic()
            self.end_kind = event.kind
            steps = dict(zip(event.value_names, event.values)).get("steps")
            if steps is not None:  # states 0..steps, one /clock each: what a whole log holds
                self.expected = {t: int(steps) + 1
                                 for t in (STATE_TOPIC, CLOCK_TOPIC, MEASUREMENT_TOPIC)
                                 if t in self.counts}

    def spin(self) -> int:
        """Record until the run is over; an OS error of the log file (a full disk) ends the
        recording with exit 1, said on stderr and in a node_error Event (the node's own log
        may be on the same full disk: the runner shows the event and files it)."""
        try:
            return self._record()
        except OSError as exc:
            self.write_error = f"cannot write {self.writer.path}: {exc.strerror or exc} " \
                               f"(errno {exc.errno})"
            try:  # first the event: stderr may be a file on the same full disk
                self.run.report_error(self.write_error)
            except Exception:  # the context is gone too: the exit code still tells
                pass
            _say(f"{self.node.get_name()}: error: {self.write_error}")
            return EXIT_ERROR

    def _record(self) -> int:
        loop = self.loop
        batch_s = self.batch_s
        last_message = time.monotonic()
        while True:
            n = loop.wait(0.05)
            now = time.monotonic()
            if self._unnamed:
                self._name_new_publishers()
            if n:
                last_message = now
                if batch_s:
                    time.sleep(batch_s)  # the reader history (queue_depth) holds what arrives
            if self.end_seen_at is not None and (
                    (now - last_message >= self.quiet_s and self._complete())
                    or now - self.end_seen_at >= self.linger_s):
                return EXIT_OK

    def _complete(self) -> bool:
        """Every state and clock of the run is in: samples the transport dropped under load are
        re-sent by reliability a little later, so the recorder waits for them (up to
        linger_s) instead of leaving on the first quiet moment."""
        return all(self.counts[t] >= n for t, n in self.expected.items())

    def close(self) -> None:
        try:
            self.writer.close()
        except OSError as exc:  # the footer did not fit either: the .part stays, readable
            # up to its last complete record (tethersim analyze / replay say so)
            if not self.write_error:
                self.write_error = f"cannot close {self.writer.path}: {exc.strerror or exc}"
                _say(f"{self.node.get_name()}: error: {self.write_error}")
        self._restore_signals()
        total = sum(self.counts.values())
        foreign = sum(self.foreign.values())
        _say(f"{self.node.get_name()}: wrote {total} messages of run "
                         f"{self.run.run_id} to {self.writer.path} "
                         f"({', '.join(f'{t}: {n}' for t, n in self.counts.items())})"
                         f"{', run ended: ' + self.end_kind if self.end_kind else ''}"
                         + (f"; {foreign} message(s) of other runs or publishers not recorded "
                            f"({', '.join(f'{t}: {n}' for t, n in self.foreign.items() if n)})"
                            if foreign else "")
             + self._other_publishers_said())

    def _other_publishers_said(self) -> str:
        """'; N commands from other nodes than <command_node> (...)' or ''."""
        if not self.publisher_record or not self.command_node:
            return ""
        per_node: dict[str, int] = {}
        for node in CommandPublishers.from_record(self.publisher_record).by_sequence.values():
            if node != self.command_node:
                per_node[node] = per_node.get(node, 0) + 1
        if not per_node:
            return ""
        return (f"; {sum(per_node.values())} command(s) from other nodes than "
                f"{self.command_node}, recorded, not integrated by the sim ("
                + ", ".join(f"{n}: {c}" for n, c in per_node.items()) + ")")


def _say(line: str) -> None:
    """A line on stderr, which may be a log file on a full disk: then it is lost, not raised."""
    try:
        sys.stderr.write(line + "\n")
        sys.stderr.flush()
    except OSError:
        pass


def _main() -> int:
    # no rclpy signal handlers: install_signal_close owns SIGINT/SIGTERM once the file is open
    # (the wait loop wakes at least every 50 ms, so the Python handler runs promptly)
    with node_session(NODE_NAME, rclpy_signal_handlers=False) as (node, executor):
        rec = RecorderNode(node, executor)
        try:
            return rec.spin()
        finally:
            rec.close()
            rec.loop.destroy()
            rec.run.destroy()


def main() -> None:
    run_main(NODE_NAME, _main, signal_is_normal_stop=True)


if __name__ == "__main__":
    main()
