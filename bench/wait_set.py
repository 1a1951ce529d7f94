"""How a node waits for the next hot message: round trips per second between two processes.

The `pong` process echoes every message (raw CDR, through tether_base.node.hot_loop.HotLoop's wait
set); the `ping` process publishes one, waits for the echo and repeats, waiting with
- `executor`: rclpy's SingleThreadedExecutor.spin_once (public API),
- `events_executor`: rclpy.experimental.EventsExecutor.spin_once,
- `wait_set`: HotLoop with its private wait set (rclpy internals),
- `hot_loop_fallback`: HotLoop forced to its public fallback (the executor's spin_once).
Messages: std_msgs/Float64MultiArray with 13 doubles, reliable, raw bytes on both sides, so
only the waiting differs. All modes are measured in one run against the same pong process.

    python -m bench.wait_set
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

# the same message and QoS as the bare round trip
from bench.rclpy_pingpong import PAYLOAD, _qos, time_round_trips

MODES = ("executor", "events_executor", "wait_set", "hot_loop_fallback")


def pong(max_wall_s: float = 300.0) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float64MultiArray

    from tether_base.node.hot_loop import HotLoop

    rclpy.init()
    node = rclpy.create_node("bench_wait_pong")
    pub = node.create_publisher(Float64MultiArray, "bench/wait_pong", _qos())
    sub = node.create_subscription(Float64MultiArray, "bench/wait_ping", pub.publish, _qos(),
                                   raw=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    loop = HotLoop(node, [(sub, pub.publish, False)], executor)
    end = time.monotonic() + max_wall_s  # bounded, whatever happens to the ping side
    try:
        while rclpy.ok() and time.monotonic() < end:
            loop.wait(0.1)
    except (KeyboardInterrupt, RuntimeError):
        pass
    finally:
        loop.destroy()
        node.destroy_node()
        rclpy.try_shutdown()


def ping(mode: str, round_trips: int, warmup: int = 300, timeout_s: float = 60.0) -> float:
    """Round trips per second in `mode`, measured after `warmup` trips."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray

    from tether_base.node.hot_loop import HotLoop

    rclpy.init()
    node = rclpy.create_node(f"bench_wait_ping_{mode}")
    pub = node.create_publisher(Float64MultiArray, "bench/wait_ping", _qos())
    got = []
    sub = node.create_subscription(Float64MultiArray, "bench/wait_pong", got.append, _qos(),
                                   raw=True)
    if mode == "events_executor":
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor()
    else:
        executor = SingleThreadedExecutor()
    executor.add_node(node)
    if mode in ("wait_set", "hot_loop_fallback"):
        loop = HotLoop(node, [(sub, got.append, False)], executor,
                       use_internals=(mode == "wait_set"))
        if loop.uses_internals != (mode == "wait_set"):
            raise RuntimeError(f"{mode}: HotLoop did not take the requested path")
        wait = loop.wait
    else:
        def wait(timeout_s):
            executor.spin_once(timeout_sec=timeout_s)
    data = serialize_message(Float64MultiArray(data=[float(i) for i in range(PAYLOAD)]))
    deadline = time.monotonic() + timeout_s
    while pub.get_subscription_count() == 0 or sub.get_publisher_count() == 0:
        executor.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise RuntimeError("pong process did not appear")
    try:
        return time_round_trips(lambda: pub.publish(data), lambda: wait(1.0), got, warmup,
                                round_trips, deadline + 120)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def measure(round_trips: int = 3000) -> dict:
    """Start the pong process, measure each mode from a process of its own, stop pong."""
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.pop("TETHERSIM_HOT_LOOP", None)
    proc = subprocess.Popen([sys.executable, "-m", "bench.wait_set", "pong"], env=env,
                            start_new_session=True)
    out = {}
    try:
        for mode in MODES:
            code = ("import json; from bench.wait_set import ping; "
                    f"print(json.dumps(ping({mode!r}, {round_trips})))")
            res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                 text=True, timeout=300, check=True)
            last_line = res.stdout.strip().splitlines()[-1]
            out[f"wait_round_trips_per_s_{mode}"] = float(json.loads(last_line))
    finally:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return out


def main(argv=None) -> dict:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    out = measure()
    for k, v in out.items():
        print(f"{k:44s} {v:,.0f}")
    return out


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "pong":
        pong()
    else:
        main(sys.argv[1:])
