"""Replay an MCAP run log on its ROS 2 topics.

    python -m tether_sim.replay runs/retrieval/retrieval.mcap --rate 100
    ros2 run tether_sim replay --ros-args -p mcap_path:=run.mcap -p rate:=100.0

Every recorded message is published on its topic, in the log's order, as the CDR bytes that
were recorded (no (de)serialization), paced on the log's sim time by `rate` (0: as fast as
possible, after waiting for a subscriber to match). Pacing, the clock at rate 0, the wait for
subscribers and the ROS parameters: docs/usage.md ("Replay").
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

__all__ = ["replay", "ReplayStats", "replay_node", "main"]

NODE_NAME = "replay"
DEFAULT_WAIT_S = 10.0  # default wait for a subscriber at rate 0 (module docstring)
SETTLE_S = 0.5  # after the first matched topic, this long for the others


@dataclass
class ReplayStats:
    messages: int = 0
    per_topic: dict[str, int] = field(default_factory=dict)
    wall_time_s: float = 0.0
    matched_topics: list[str] = field(default_factory=list)  # topics with a subscriber at the start
    waited_s: float = 0.0  # wall time spent waiting for subscribers
    complete: bool = True  # False: the log was truncated, only what precedes the damage went out


def _publisher_qos(topic: str):
    from tether_base.node.runtime import DEFAULT_HISTORY_DEPTH, hot_qos
    from tether_msgs_py.qos import COMMAND_QOS, qos_for_topic

    try:
        spec = qos_for_topic(topic)
    except ValueError:  # a topic of another log: reliable, volatile
        spec = COMMAND_QOS
    return hot_qos(spec, DEFAULT_HISTORY_DEPTH)


def _say(text: str) -> None:
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def default_wait_s(rate: float) -> float:
    """The wait for subscribers when none is given: DEFAULT_WAIT_S at rate 0, else none."""
    return DEFAULT_WAIT_S if rate == 0 else 0.0


def wait_for_subscribers(pubs: dict, timeout_s: float, say=_say) -> list[str]:
    """Until at least one publisher has a matched subscriber, then up to SETTLE_S for the rest
    (bounded by timeout_s overall). Returns the topics matched; says so when none matched."""
    if timeout_s <= 0:
        return [t for t, p in pubs.items() if p.get_subscription_count() > 0]
    start = time.monotonic()
    deadline, first = start + timeout_s, None
    told = False
    while True:
        now = time.monotonic()
        matched = [t for t, p in pubs.items() if p.get_subscription_count() > 0]
        if matched and first is None:
            first = now
        if matched and (len(matched) == len(pubs) or now >= first + SETTLE_S):
            return matched
        if now >= deadline:
            break
        if not told and now - start >= 0.5:
            say(f"replay: waiting up to {timeout_s:g} s for a subscriber on "
                f"{', '.join(pubs)} (--no-wait: publish at once)")
            told = True
        time.sleep(0.02)
    if not matched:
        say(f"replay: no subscriber matched on {', '.join(pubs)} within {timeout_s:g} s; "
            "publishing anyway (nothing receives these messages unless it matches meanwhile)")
    return matched


def _check_rate(rate) -> None:
    """The rate of the API and the ROS parameter, by the command line's rule (cli_args)."""
    import math

    from tether_sim.cli_args import MAX_RATE, MIN_RATE

    if not (isinstance(rate, (int, float)) and not isinstance(rate, bool)
            and math.isfinite(rate) and (rate == 0 or MIN_RATE <= rate <= MAX_RATE)):
        raise ValueError(f"rate = {rate!r} is not allowed: must be 0 (as fast as possible) or "
                         f"a real-time factor of {MIN_RATE:g} to {MAX_RATE:g}")


def _open(mcap_path, topics):
    """(log, topics to replay, {topic: message class}); ValueError / LogError on bad input."""
    from tether_base.errors import ParameterError
    from tether_base.node.runtime import message_class
    from tether_sim.logs import LogFormatError, open_log

    log = open_log(mcap_path)
    known = log.topics()
    wanted = list(known) if topics is None else list(topics)
    unknown = sorted(set(wanted) - set(known))
    if unknown:  # a ParameterError (a ValueError): bad input, exit 2 from the command line
        raise ParameterError("--topics", unknown, f"topics of {mcap_path}: {sorted(known)}")
    classes = {}
    for topic in wanted:
        try:
            classes[topic] = message_class(known[topic].type_name)
        except (ImportError, ValueError) as exc:
            raise ValueError(f"topic {topic}: type {known[topic].type_name!r} is not importable "
                             f"here ({exc}); replay needs its generated Python package") from None
        _check_contract_type(mcap_path, topic, known[topic].type_name)
        if known[topic].message_encoding != "cdr":  # the bytes go out as they are: CDR only
            raise LogFormatError(f"{mcap_path}: topic {topic} is encoded as "
                                 f"{known[topic].message_encoding!r}, not the ROS 2 CDR the "
                                 "replay publishes: refused")
    return log, wanted, classes


def _check_contract_type(mcap_path, topic: str, type_name: str) -> None:
    """A TetherSim topic must carry its contract type: a foreign std_msgs/String on
    /tether/state would otherwise be republished as if it were a state."""
    from tether_msgs_py.msg_definitions import normalize_type_name
    from tether_msgs_py.topics import COMMAND_TOPIC, TOPIC_TYPES

    expected = TOPIC_TYPES.get(topic) or (TOPIC_TYPES[COMMAND_TOPIC]
                                          if topic.startswith(COMMAND_TOPIC + "/") else None)
    try:
        same = expected is None or normalize_type_name(type_name) == normalize_type_name(expected)
    except ValueError:
        same = False
    if not same:
        raise ValueError(f"{mcap_path}: topic {topic} carries {type_name!r}, not {expected!r}: "
                         "not a TetherSim log of that topic, refused")


class _Session:
    """A private rclpy context and one node in it, torn down on exit."""

    def __init__(self, name: str, ros_args: list[str] | None, domain_id: int | None):
        import rclpy

        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        self.context = rclpy.Context()
        rclpy.init(args=ros_args, context=self.context, domain_id=domain_id)
        try:
            self.node = rclpy.create_node(name, context=self.context,
                                          start_parameter_services=False)
        except BaseException:
            rclpy.try_shutdown(context=self.context)
            raise

    def __enter__(self):
        return self.node

    def __exit__(self, *exc):
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _publish(node, log, wanted, classes, rate, wait_s, linger_s, say) -> ReplayStats:
    from rclpy.duration import Duration

    from tether_msgs_py.cdr import header_stamp_ns

    stats = ReplayStats(per_topic=dict.fromkeys(wanted, 0))
    pubs = {t: node.create_publisher(classes[t], t, _publisher_qos(t)) for t in wanted}
    t0 = time.monotonic()
    stats.matched_topics = wait_for_subscribers(pubs, wait_s, say)
    stats.waited_s = time.monotonic() - t0
    started = time.monotonic()
    t_first = None
    for m in log.raw_messages(wanted):
        if rate > 0:
            stamp = header_stamp_ns(m.data)
            t_ns = stamp if stamp is not None else m.log_time_ns
            if t_first is None:
                t_first = t_ns
            delay = started + (t_ns - t_first) * 1e-9 / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        pubs[m.topic].publish(bytes(m.data))
        stats.per_topic[m.topic] += 1
        stats.messages += 1
    stats.wall_time_s = time.monotonic() - started
    stats.complete = bool(log.complete)
    if not stats.complete:
        say(f"the log is truncated: replayed the {stats.messages} message(s) before the damage")
    end = time.monotonic() + linger_s
    for pub in pubs.values():
        remaining = end - time.monotonic()
        if remaining > 0:
            pub.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9)))
    return stats


def replay(mcap_path: str | os.PathLike, rate: float = 0.0, topics: Iterable[str] | None = None,
           domain_id: int | None = None, *, wait_for_subscribers_s: float | None = None,
           linger_s: float = 3.0, ros_args: list[str] | None = None, say=_say) -> ReplayStats:
    """Republish a log; see the module docstring.

    wait_for_subscribers_s: wait up to this long (wall) before the first message for a matched
    subscriber (module docstring); None: default_wait_s(rate); 0: do not wait.
    say: where the replay's notices go (default: a line on stderr).

    Raises:
        ValueError: rate < 0 or not finite, a topic not in the log, a type not importable.
        tether_sim.logs.LogError: the file is not a readable log.
    """
    _check_rate(rate)
    log, wanted, classes = _open(mcap_path, topics)
    wait_s = (default_wait_s(rate) if wait_for_subscribers_s is None
              else float(wait_for_subscribers_s))
    with _Session(NODE_NAME + f"_{os.getpid()}", ros_args, domain_id) as node:
        return _publish(node, log, wanted, classes, rate, wait_s, linger_s, say)


def _node_parameters(node) -> dict:
    """The replay's ROS parameters (declared on the node: -p and --params-file reach them)."""
    from rclpy.parameter import Parameter

    from tether_base.node.runtime import declare

    return {
        "mcap_path": declare(node, "mcap_path", "", "the MCAP log to replay"),
        "rate": declare(node, "rate", 0.0, "real-time factor on the log's sim time; 0 = as "
                        "fast as possible", low=0.0),
        "topics": declare(node, "topics", [], "topics to replay (default: every topic of "
                          "the log)", ptype=Parameter.Type.STRING_ARRAY),
        "wait_for_subscribers_s": declare(
            node, "wait_for_subscribers_s", -1.0, "s to wait for a matched subscriber before "
            f"the first message; 0 = no wait; < 0 = {DEFAULT_WAIT_S:g} s at rate 0, else none"),
    }


def build_parser(prog: str = "python -m tether_sim.replay"):
    """The replay's options (also those of `tethersim replay`, which adds its own)."""
    from tether_sim.cli_args import CommandParser

    parser = CommandParser(prog=prog, description="Republish a TetherSim MCAP log on "
                                     "its topics (ROS parameters: see --ros-args in the module "
                                     "docstring)")
    add_replay_arguments(parser, positional_required=False)
    return parser


def add_replay_arguments(parser, positional_required: bool = True) -> None:
    """log, --rate, --topics, --domain-id, --wait-for-subscribers, --no-wait."""
    parser.add_argument("log", nargs=None if positional_required else "?", default=None,
                        help="the MCAP log to replay")
    from tether_sim.cli_args import domain_id, nonnegative_float, rate_factor, topic_name

    parser.add_argument("--rate", type=rate_factor, default=None,
                        help="real-time factor on the log's sim time; 0 = as fast as possible "
                             "(default 0)")
    parser.add_argument("--topics", nargs="*", default=None, type=topic_name,
                        help="topics to replay (default: every topic of the log)")
    parser.add_argument("--domain-id", type=domain_id, default=None,
                        help="ROS_DOMAIN_ID (default: the environment's)")
    wait = parser.add_mutually_exclusive_group()
    wait.add_argument("--wait-for-subscribers", type=nonnegative_float, default=None,
                      metavar="S",
                      help="before the first message, wait up to S s for a matched subscriber "
                           f"(default: {DEFAULT_WAIT_S:g} s at --rate 0, no wait at rate > 0)")
    wait.add_argument("--no-wait", action="store_true",
                      help="publish at once, matched or not (same as --wait-for-subscribers 0)")


def wait_from_args(args) -> float | None:
    """The wait_for_subscribers_s of parsed add_replay_arguments options (None: default)."""
    return 0.0 if args.no_wait else args.wait_for_subscribers


def replay_node(argv: list[str] | None = None) -> int:
    """Command line / ROS entry point (module docstring): options and ROS parameters."""
    import faulthandler

    from rclpy.utilities import remove_ros_args

    from tether_base.node.runtime import NodeParameterError
    from tether_sim.logs import LogError

    # SIGABRT (or a crash in native code) leaves every thread's stack on stderr
    faulthandler.enable()
    argv = list(sys.argv if argv is None else argv)
    args = build_parser().parse_args(remove_ros_args(argv)[1:])
    try:
        session = _Session(NODE_NAME, argv, args.domain_id)
    except Exception as exc:  # rclpy's argument errors (a params file that cannot be read, ...)
        sys.stderr.write(f"replay: error: ROS arguments: {exc}\n")
        return 1
    try:
        with session as node:
            p = _node_parameters(node)
            path = args.log or p["mcap_path"]
            if not path:
                sys.stderr.write("replay: error: parameter 'mcap_path' is required (positional "
                                 "or -p mcap_path:=...)\n")
                return 1
            rate = args.rate if args.rate is not None else p["rate"]
            topics = args.topics if args.topics is not None else (p["topics"] or None)
            wait = wait_from_args(args)
            if wait is None and p["wait_for_subscribers_s"] >= 0:
                wait = p["wait_for_subscribers_s"]
            _check_rate(rate)
            log, wanted, classes = _open(Path(path), topics)
            wait_s = default_wait_s(rate) if wait is None else float(wait)
            stats = _publish(node, log, wanted, classes, rate, wait_s, 3.0, _say)
    except KeyboardInterrupt:
        return 130
    except (ValueError, LogError, NodeParameterError) as exc:
        sys.stderr.write(f"replay: error: {exc}\n")
        return 1
    sys.stderr.write(f"replay: {stats.messages} messages in {stats.wall_time_s:.3f} s "
                     f"({', '.join(f'{t}: {n}' for t, n in stats.per_topic.items())})\n")
    return 0 if stats.complete else 1  # a truncated log was not replayed whole


def main() -> None:
    sys.exit(replay_node())


if __name__ == "__main__":
    main()
