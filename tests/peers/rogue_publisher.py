"""A process that is no peer of any run: it puts garbage on the run's topics (issue 19, item 4).

    python rogue_publisher.py TOPIC[,TOPIC...] DURATION_S

Topics: `clock` (a rosgraph_msgs/Clock of -1 s, which rclpy's Time refuses), `events`,
`state` and `command` (bytes of the topic's type that do not decode: a CDR header and noise).
It publishes bursts of 150 every 50 ms (3,000 a second at most), deeper than the contract's
history of 100 (a burst stops early when a reliable writer's history is full), says "rogue:
publishing" when it starts and "rogue: matched <kind>" when that publisher first matched a
subscriber.
"""

import os
import sys
import time

import rclpy
from rosgraph_msgs.msg import Clock
from tether_msgs.msg import ActuatorCommand, Event, TetherState

from tether_msgs_py.qos import qos_for_topic, to_rclpy

BURST, PERIOD_S = 150, 0.05
CDR_LE = b"\x00\x01\x00\x00"


def _garbage() -> bytes:
    # a string length far beyond the message: no decoder can take it
    return CDR_LE + b"\xff\xff\xff\x7f" + os.urandom(40)


def main() -> None:
    kinds, duration_s = sys.argv[1].split(","), float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("rogue")
    types = {"clock": (Clock, "/clock"), "events": (Event, "/tether/events"),
             "state": (TetherState, "/tether/state"),
             "command": (ActuatorCommand, "/tether/command")}
    pubs = {k: node.create_publisher(types[k][0], types[k][1], to_rclpy(qos_for_topic(types[k][1])))
            for k in kinds}
    bad_clock = Clock()
    bad_clock.clock.sec = -1
    unmatched = set(pubs)
    print("rogue: publishing", flush=True)
    end = time.monotonic() + duration_s
    while time.monotonic() < end:
        for kind in [k for k in unmatched if pubs[k].get_subscription_count()]:
            print(f"rogue: matched {kind}", flush=True)
            unmatched.discard(kind)
        for _ in range(BURST):
            for kind, pub in pubs.items():
                try:
                    pub.publish(bad_clock if kind == "clock" else _garbage())
                except Exception:  # the writer's history is full (reliable): try next burst
                    break
        time.sleep(PERIOD_S)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
