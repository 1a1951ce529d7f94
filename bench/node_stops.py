"""Stop controller nodes many times, idle and right after answering states; count the exits.

    .venv/bin/python -m bench.node_stops --stops 200        (about 2 s a stop)

Each cycle starts a lyapunov_controller (config/params/lyapunov_controller.yaml), optionally feeds
it a burst of TetherStates from this process and waits for its commands, then sends SIGINT to its
process group and records the exit code (0 = a clean stop; -11, a segmentation fault, is librcl's
crash when a guard condition is destroyed under rclpy's signal thread). Loopback only, a domain of
its own, every process stopped by its group, bounded waits.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from tether_base.dds import apply_dds_defaults

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / "config" / "params" / "lyapunov_controller.yaml"


def _states(node, publisher, n: int) -> None:
    from tether_msgs.msg import TetherState

    for k in range(n):
        s = TetherState(step=k, run_id="stop-bench", model="dumbbell3d",
                        coordinate_names=["theta", "phi", "r"],
                        q=[0.05, 0.05, 1.0e5 - k], q_dot=[0.0, 0.0, -1.0], tether_names=["tether"],
                        tension=[0.0], length=[1e5], unstretched_length=[1e5], length_rate=[-1.0],
                        output_names=["orbit_rate_rad_s"], outputs=[0.00118],
                        input_names=["tension_N", "thrust_out_of_plane_N"])
        s.header.stamp.sec = k
        publisher.publish(s)


def run(stops: int, domain: int, burst: int = 200) -> dict:
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from tether_msgs.msg import ActuatorCommand, TetherState

    env = apply_dds_defaults(dict(os.environ))
    env.update(ROS_DOMAIN_ID=str(domain), PYTHONPATH=str(REPO), PYTHONFAULTHANDLER="1")
    os.environ.update(ROS_DOMAIN_ID=str(domain))
    apply_dds_defaults()
    rclpy.init()
    node = rclpy.create_node("stop_bench_feeder")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(TetherState, "/tether/state", qos)
    got = []
    node.create_subscription(ActuatorCommand, "/tether/command", lambda m: got.append(m.step), qos)
    codes: collections.Counter = collections.Counter()
    crashes = []
    answered = []  # commands received per busy cycle (the node was really working)
    try:
        for i in range(stops):
            busy = i % 2 == 1  # alternate idle stops and stops right after a burst
            proc = subprocess.Popen([sys.executable, "-m",
                                     "tether_control.nodes.lyapunov_controller",
                                     "--ros-args", "--params-file", str(PARAMS)],
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env,
                                    start_new_session=True)
            try:
                deadline = time.monotonic() + 15
                while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
                    rclpy.spin_once(node, timeout_sec=0.05)
                if busy:
                    got.clear()
                    _states(node, pub, burst)
                    end = time.monotonic() + 5
                    while len(got) < burst and time.monotonic() < end:
                        rclpy.spin_once(node, timeout_sec=0.01)
                    answered.append(len(got))
                os.killpg(proc.pid, signal.SIGINT)
                out, _ = proc.communicate(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                out, _ = proc.communicate()
            codes[proc.returncode] += 1
            if proc.returncode != 0:
                crashes.append({"stop": i, "busy": busy, "exit": proc.returncode,
                                "tail": out.decode(errors="replace")[-600:]})
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return {"node_stops": stops, "node_stop_exit_codes": dict(codes), "node_stop_failures": crashes,
            "node_stop_busy_commands_min": min(answered, default=0)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stops", type=int, default=200, help="number of start-stop cycles")
    parser.add_argument("--domain-id", type=int, default=203, help="ROS_DOMAIN_ID (0-232)")
    args = parser.parse_args(argv)
    result = run(args.stops, args.domain_id)
    print(json.dumps(result, indent=1))
    return 0 if not result["node_stop_failures"] else 1


if __name__ == "__main__":
    sys.exit(main())
