"""Bare rclpy round trip between two processes: the floor under any Python lock-step loop.

The `pong` process echoes every Float64MultiArray it gets; the `ping` process sends one, waits
for the echo with rclpy.spin_once, and repeats (reliable
QoS, 13 doubles, the set-up DESIGN.md measured).

    python -m bench.rclpy_pingpong            # starts the pong process itself, prints round trips/s
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

PAYLOAD = 13


def _qos():
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def pong(max_wall_s: float = 120.0) -> None:
    import rclpy
    from std_msgs.msg import Float64MultiArray

    rclpy.init()
    node = rclpy.create_node("bench_pong")
    pub = node.create_publisher(Float64MultiArray, "bench/pong", _qos())
    node.create_subscription(Float64MultiArray, "bench/ping", pub.publish, _qos())
    end = time.monotonic() + max_wall_s  # bounded, whatever happens to the ping side
    from rclpy.executors import ExternalShutdownException

    try:
        while rclpy.ok() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):  # the ping side's stop (SIGINT)
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def ping(round_trips: int, warmup: int = 200, timeout_s: float = 30.0) -> float:
    """Round trips per second, measured after `warmup` trips."""
    import rclpy
    from std_msgs.msg import Float64MultiArray

    rclpy.init()
    node = rclpy.create_node("bench_ping")
    pub = node.create_publisher(Float64MultiArray, "bench/ping", _qos())
    got = []
    node.create_subscription(Float64MultiArray, "bench/pong", got.append, _qos())
    msg = Float64MultiArray(data=[float(i) for i in range(PAYLOAD)])
    deadline = time.monotonic() + timeout_s
    while pub.get_subscription_count() == 0 or node.count_publishers("bench/pong") == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise RuntimeError("pong process did not appear")
    try:
        return time_round_trips(lambda: pub.publish(msg),
                                lambda: rclpy.spin_once(node, timeout_sec=1.0),
                                got, warmup, round_trips, deadline + 60)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def time_round_trips(send, wait, got: list, warmup: int, round_trips: int,
                     give_up_at: float) -> float:
    """Round trips per second: send, then wait until the reply lands in `got`, repeated;
    the first `warmup` are not timed (shared by bench.wait_set)."""
    start = None
    for i in range(warmup + round_trips):
        if i == warmup:
            start = time.perf_counter()
        n = len(got)
        send()
        while len(got) == n:
            wait()
            if time.monotonic() > give_up_at:
                raise RuntimeError("round trip timed out")
    return round_trips / (time.perf_counter() - start)


def measure(round_trips: int = 3000) -> float:
    """Start the pong process, measure from this process, stop pong by its process group."""
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    proc = subprocess.Popen([sys.executable, "-m", "bench.rclpy_pingpong", "pong"], env=env,
                            start_new_session=True)
    try:
        code = ("import json,sys; from bench.rclpy_pingpong import ping; "
                f"print(json.dumps(ping({round_trips})))")
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                             timeout=180, check=True)
        return float(json.loads(out.stdout.strip().splitlines()[-1]))
    finally:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "pong":
        pong()
    else:
        rate = measure()
        print(f"bare rclpy round trips per second: {rate:,.0f} ({1e6 / rate:.0f} µs each)")
