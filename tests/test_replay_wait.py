"""Replay waits for subscribers (issue 8, item 7): a subscriber process that runs before
`tethersim replay --rate 0` starts receives every message of the log; ROS parameters reach
`python -m tether_sim.replay` through rclpy (-p and --params-file)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import TetherState  # noqa: F401
except ImportError:  # the interface package is built by scripts/setup.sh
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)

from ros_helpers import domain_in, group_alive, ros_env, write_small_log  # noqa: E402

from tether_sim.ros_runner import stop_process  # noqa: E402

pytestmark = pytest.mark.ros

TOPICS = ("/clock", "/tether/state", "/tether/command")

LISTENER = '''
"""Counts what arrives on the replayed topics until `expected` of them or 40 s; prints JSON."""
import json, sys, time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from tether_base.node.runtime import hot_qos, message_class
from tether_msgs_py.qos import qos_for_topic

expected = json.loads(sys.argv[1])
rclpy.init()
node = rclpy.create_node("replay_listener")
counts = dict.fromkeys(expected, 0)
types = {"/clock": "rosgraph_msgs/msg/Clock", "/tether/state": "tether_msgs/msg/TetherState",
         "/tether/command": "tether_msgs/msg/ActuatorCommand"}
def counter(topic):
    def on_message(msg):
        counts[topic] += 1
    return on_message
for topic in expected:
    node.create_subscription(message_class(types[topic]), topic, counter(topic),
                             hot_qos(qos_for_topic(topic), 10000))
executor = SingleThreadedExecutor()
executor.add_node(node)
print("ready", flush=True)
deadline = time.monotonic() + 40
while time.monotonic() < deadline and any(counts[t] < n for t, n in expected.items()):
    executor.spin_once(timeout_sec=0.05)
end = time.monotonic() + 0.5  # anything beyond what was expected
while time.monotonic() < end:
    executor.spin_once(timeout_sec=0.05)
print("counts " + json.dumps(counts), flush=True)
node.destroy_node()
rclpy.try_shutdown()
'''


def _small_log(path: Path) -> dict[str, int]:
    """A log of 21 steps (/clock, /tether/state, /tether/command); {topic: messages}."""
    record = write_small_log(path)
    return {t: len(record.states) for t in TOPICS}


def _run(cmd: list[str], env: dict, timeout_s: float = 90.0) -> subprocess.CompletedProcess:
    """A command in its own process group, stopped (group) if it outlives timeout_s."""
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        # once in a fresh-clone run the replay printed nothing for 90 s: SIGABRT first, so its
        # faulthandler writes where every thread is (tether_sim.replay), then the usual stop
        os.killpg(proc.pid, signal.SIGABRT)
        try:
            out, err = proc.communicate(timeout=10.0)
        except subprocess.TimeoutExpired:
            stop_process(proc)
            out, err = proc.communicate()
        raise AssertionError(f"{cmd} did not end in {timeout_s} s: {err[-6000:]}")
    finally:
        if proc.poll() is None:
            stop_process(proc)
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def _listen_while(tmp_path, env, expected: dict[str, int], replay_cmd: list[str]):
    """Start the listener, let it run 2 s, run the replay; (replay result, counts received).
    The listener runs in its own process group, stopped and checked gone on the way out."""
    logs = tmp_path / "logs"
    logs.mkdir(exist_ok=True)
    (logs / "replay_listener.py").write_text(LISTENER)
    out_path = logs / "listener.out"
    with out_path.open("w") as out_file:
        listener = subprocess.Popen([sys.executable, "replay_listener.py", json.dumps(expected)],
                                    cwd=logs, env=env, stdout=out_file, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while "ready" not in out_path.read_text() and time.monotonic() < deadline:
            assert listener.poll() is None, out_path.read_text()
            time.sleep(0.05)
        time.sleep(2.0)  # the subscriber has been running for 2 s, as in the issue
        result = _run(replay_cmd, env)
        listener.wait(60)
    finally:
        stop_process(listener)
        assert not group_alive(listener.pid)
    out = out_path.read_text()
    line = next((x for x in out.splitlines() if x.startswith("counts ")), None)
    assert line, out
    return result, json.loads(line[len("counts "):])


def test_tethersim_replay_at_rate_0_waits_and_a_running_subscriber_gets_every_message(
        tmp_path, request):
    log = tmp_path / "small.mcap"
    expected = _small_log(log)
    env = ros_env(domain_in(216, request.node.nodeid, 14))
    result, counts = _listen_while(tmp_path, env, expected, [
        sys.executable, "-m", "tether_sim.cli", "replay", str(log), "--rate", "0"])
    assert result.returncode == 0, result.stderr
    assert counts == expected, (counts, result.stdout, result.stderr)


def test_replay_module_takes_ros_parameters_from_a_params_file(tmp_path, request):
    log = tmp_path / "small.mcap"
    n = _small_log(log)["/tether/state"]
    params = tmp_path / "replay.yaml"
    params.write_text(yaml.safe_dump({"replay": {"ros__parameters": {
        "mcap_path": str(log), "topics": ["/tether/state"], "rate": 0.0,
        "wait_for_subscribers_s": 20.0}}}))
    env = ros_env(domain_in(216, request.node.nodeid, 14))
    result, counts = _listen_while(tmp_path, env, {"/tether/state": n}, [
        sys.executable, "-m", "tether_sim.replay", "--ros-args", "--params-file", str(params)])
    assert result.returncode == 0, result.stderr
    assert f"replay: {n} messages" in result.stderr and "/tether/state: " in result.stderr
    assert counts == {"/tether/state": n}, (counts, result.stderr)


def test_wait_is_bounded_and_says_so_and_no_wait_does_not_wait(tmp_path, request):
    log = tmp_path / "small.mcap"
    _small_log(log)
    env = ros_env(domain_in(216, request.node.nodeid, 14))
    t0 = time.monotonic()
    result = _run([sys.executable, "-m", "tether_sim.cli", "replay", str(log),
                   "--wait-for-subscribers", "1.5", "--topics", "/tether/state"], env)
    waited = time.monotonic() - t0
    assert result.returncode == 0, result.stderr
    assert "no subscriber matched on /tether/state within 1.5 s; publishing anyway" in result.stderr
    assert "replayed 21 messages" in result.stdout
    assert waited >= 1.5
    result = _run([sys.executable, "-m", "tether_sim.cli", "replay", str(log), "--no-wait",
                   "--topics", "/tether/state"], env)
    assert result.returncode == 0 and "no subscriber matched" not in result.stderr, result.stderr
    bad = _run([sys.executable, "-m", "tether_sim.cli", "replay", str(log), "--no-wait",
                "--wait-for-subscribers", "3"], env)
    assert bad.returncode == 2 and "not allowed with argument" in bad.stderr
