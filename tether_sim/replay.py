"""Replay an MCAP run log on its ROS 2 topics.

    python -m tether_sim.replay runs/retrieval/retrieval.mcap --rate 100
    ros2 run tether_sim replay --ros-args -p mcap_path:=run.mcap -p rate:=100.0

Every recorded message is published on its topic with its type, in the log's order, as the
CDR bytes that were recorded (rclpy publishes `bytes` as a serialized message), so a replay
costs no (de)serialization and republishes exactly what the recorder got.

Pacing: `rate` = 0 publishes as fast as possible; rate > 0 is a real-time factor on the log's
clock, i.e. sim time: a message stamped t is published at wall time
start + (t - t_first) / rate. The stamp is the message's header stamp (the /clock value for
rosgraph_msgs/Clock), which the recorder also stores as the MCAP publish_time; messages
without a readable stamp use their log time. /clock is replayed too, so nodes with
use_sim_time follow the replayed time.

The replay runs in a private rclpy context (safe inside a process that uses rclpy itself),
with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless the caller's environment sets it.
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


@dataclass
class ReplayStats:
    messages: int = 0
    per_topic: dict[str, int] = field(default_factory=dict)
    wall_time_s: float = 0.0


def _publisher_qos(topic: str):
    from tether_base.node_runtime import DEFAULT_HISTORY_DEPTH, hot_qos
    from tether_msgs_py.qos import COMMAND_QOS, qos_for_topic

    try:
        spec = qos_for_topic(topic)
    except ValueError:  # a topic of another log: reliable, volatile
        spec = COMMAND_QOS
    return hot_qos(spec, DEFAULT_HISTORY_DEPTH)


def replay(mcap_path: str | os.PathLike, rate: float = 0.0, topics: Iterable[str] | None = None,
           domain_id: int | None = None, *, wait_for_subscribers_s: float = 0.0,
           linger_s: float = 3.0, ros_args: list[str] | None = None) -> ReplayStats:
    """Republish a log; see the module docstring.

    wait_for_subscribers_s: wait up to this long (wall) before the first message until every
    replayed topic has a matched subscriber (0: do not wait).

    Raises:
        ValueError: rate < 0 or not finite, a topic not in the log, a type not importable.
        tether_sim.logs.LogError: the file is not a readable log.
    """
    import math

    import rclpy
    from rclpy.duration import Duration

    from tether_sim.logs import open_log
    from tether_base.node_runtime import message_class
    from tether_msgs_py.cdr import header_stamp_ns

    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate >= 0):
        raise ValueError(f"rate = {rate!r} is not allowed: must be a finite number >= 0 "
                         "(0 = as fast as possible, else a real-time factor)")
    log = open_log(mcap_path)
    known = log.topics()
    wanted = list(known) if topics is None else list(topics)
    unknown = sorted(set(wanted) - set(known))
    if unknown:
        raise ValueError(f"topic(s) {unknown} are not in {mcap_path}; it has {sorted(known)}")
    classes = {}
    for topic in wanted:
        try:
            classes[topic] = message_class(known[topic].type_name)
        except (ImportError, ValueError) as exc:
            raise ValueError(f"topic {topic}: type {known[topic].type_name!r} is not importable "
                             f"here ({exc}); replay needs its generated Python package") from None
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.Context()
    rclpy.init(args=ros_args, context=context, domain_id=domain_id)
    stats = ReplayStats(per_topic=dict.fromkeys(wanted, 0))
    node = None
    try:
        node = rclpy.create_node(NODE_NAME + f"_{os.getpid()}", context=context,
                                 start_parameter_services=False)
        pubs = {t: node.create_publisher(classes[t], t, _publisher_qos(t)) for t in wanted}
        deadline = time.monotonic() + wait_for_subscribers_s
        while wait_for_subscribers_s > 0 and time.monotonic() < deadline and \
                not all(p.get_subscription_count() > 0 for p in pubs.values()):
            time.sleep(0.02)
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
        end = time.monotonic() + linger_s
        for pub in pubs.values():
            remaining = end - time.monotonic()
            if remaining > 0:
                pub.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9)))
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return stats


def replay_node(argv: list[str] | None = None) -> int:
    """Command line / ROS entry point.

    python -m tether_sim.replay LOG [--rate R] [--topics T ...] [--domain-id N]
        [--ros-args -p mcap_path:=... -p rate:=... -p topics:=[...]]
    ROS parameters (read from --ros-args without creating a node): mcap_path, rate, topics,
    wait_for_subscribers_s; command-line options win.
    """
    import argparse

    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv if argv is None else argv)
    ros_params = _ros_args_parameters(argv)
    parser = argparse.ArgumentParser(prog="python -m tether_sim.replay",
                                     description="Republish a TetherSim MCAP log on its topics")
    parser.add_argument("mcap_path", nargs="?", default=ros_params.get("mcap_path"))
    parser.add_argument("--rate", type=float, default=float(ros_params.get("rate", 0.0)),
                        help="real-time factor on the log's sim time; 0 = as fast as possible")
    parser.add_argument("--topics", nargs="*", default=ros_params.get("topics"))
    parser.add_argument("--domain-id", type=int, default=None)
    parser.add_argument("--wait-for-subscribers", type=float,
                        default=float(ros_params.get("wait_for_subscribers_s", 0.0)),
                        help="s to wait for subscribers before the first message")
    args = parser.parse_args(remove_ros_args(argv)[1:])
    if not args.mcap_path:
        sys.stderr.write("replay: error: parameter 'mcap_path' is required (positional or "
                         "-p mcap_path:=...)\n")
        return 1
    try:
        stats = replay(Path(args.mcap_path), args.rate, args.topics, args.domain_id,
                       wait_for_subscribers_s=args.wait_for_subscribers)
    except KeyboardInterrupt:
        return 130
    except ValueError as exc:
        sys.stderr.write(f"replay: error: {exc}\n")
        return 1
    sys.stderr.write(f"replay: {stats.messages} messages in {stats.wall_time_s:.3f} s "
                     f"({', '.join(f'{t}: {n}' for t, n in stats.per_topic.items())})\n")
    return 0


def _ros_args_parameters(argv: list[str]) -> dict:
    """`-p name:=value` pairs after --ros-args (YAML values), without an rclpy node."""
    import yaml

    out, in_ros, i = {}, False, 0
    while i < len(argv):
        arg = argv[i]
        if arg == "--ros-args":
            in_ros = True
        elif arg == "--":
            in_ros = False
        elif in_ros and arg in ("-p", "--param") and i + 1 < len(argv):
            name, _, value = argv[i + 1].partition(":=")
            out[name] = yaml.safe_load(value) if value else ""
            i += 1
        i += 1
    return out


def main() -> None:
    sys.exit(replay_node())


if __name__ == "__main__":
    main()
