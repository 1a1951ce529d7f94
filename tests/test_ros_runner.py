"""Runs over ROS 2 with sim, controller and recorder as separate processes.

(a) a lock-step run reproduces the in-process run (DESIGN.md, "Time and lock-step") and the
log holds exactly one state and one command per step; (b) a controller killed mid-run: the sim
applies its fallback and finishes, the log is valid; (c) the recorder stopped by SIGTERM or
SIGINT mid-run leaves a readable log; (e) no process started by a test outlives it.
Each test uses its own ROS_DOMAIN_ID and DDS on loopback.
"""

from __future__ import annotations

import signal
import sys
import time
import warnings

import numpy as np
import pytest

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import TetherState  # noqa: F401
except ImportError:  # the interface package is built by scripts/setup.sh
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)

from ros_helpers import (CONTROLLER_MODULE, RECORDER_MODULE, SIM_MODULE, NodeProcesses,  # noqa: E402
                         domain_for, group_alive, read_log, ros_env, run_failure,
                         write_scenario)

from tether_sim.inprocess import run_inprocess  # noqa: E402
from tether_sim.ros_runner import node_parameters, run_ros, write_params_files  # noqa: E402
from tether_base.scenario import load_scenario  # noqa: E402

pytestmark = pytest.mark.ros


def _by_step(messages) -> dict[int, object]:
    return {int(m.step): m for m in messages}


def test_lockstep_run_reproduces_inprocess_run(tmp_path, request):
    scenario_path = write_scenario(tmp_path / "short.yaml", 400.0)
    scenario = load_scenario(scenario_path)
    n = scenario.run.n_steps
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=120, progress=False)
    try:
        assert result.ok, (result.exit_codes, result.log_text("sim")[-2000:])
        assert result.end_kind == "run_complete" and result.steps == n
        log = read_log(result.mcap_path)
        states, commands = log["/tether/state"], log["/tether/command"]
        # exactly one state and one command per step 0..N
        assert sorted(int(m.step) for m in states) == list(range(n + 1))
        assert sorted(int(m.step) for m in commands) == list(range(n + 1))
        assert len(log["/clock"]) == n + 1
        reference = run_inprocess(scenario)
        assert len(reference.states) == n + 1
        got = _by_step(states)
        for ref in reference.states:
            msg = got[ref["step"]]
            for name in ("q", "q_dot", "tension"):
                np.testing.assert_allclose(np.asarray(getattr(msg, name)), ref[name], rtol=0,
                                           atol=1e-9, err_msg=f"{name} at step {ref['step']}")
            assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (
                ref["header"]["stamp"]["sec"], ref["header"]["stamp"]["nanosec"])
        got_cmd = _by_step(commands)
        for ref in reference.commands:
            np.testing.assert_allclose(np.asarray(got_cmd[ref["step"]].values), ref["values"],
                                       rtol=0, atol=1e-9)
        kinds = [e.kind for e in log["/tether/events"]]
        assert kinds.count("run_complete") == 1
        assert "command_timeout" not in kinds and "fallback" not in kinds
        # the scenario is embedded, the run folder holds params files for every node
        from tether_sim.logs import open_log

        assert open_log(result.mcap_path).scenario_yaml() == scenario_path.read_text()
        assert {p.name for p in (result.run_dir / "params").iterdir()} == {
            "sim.yaml", "lyapunov_controller.yaml", "recorder.yaml"}
    finally:
        # (e) nothing the runner started is left
        assert not [n for n, pid in result.pids.items() if group_alive(pid)]


def _start_run(procs: NodeProcesses, tmp_path, scenario_path, **sim_overrides):
    scenario = load_scenario(scenario_path)
    mcap = tmp_path / "run.mcap"
    params = node_parameters(scenario, str(scenario.write(tmp_path / "run_spec.json")), str(mcap))
    params["sim"].update(progress_period_s=0.0001, **sim_overrides)
    files = write_params_files(params, tmp_path / "params")
    procs.start("recorder", RECORDER_MODULE, "--params-file", str(files["recorder"]))
    procs.start("lyapunov_controller", CONTROLLER_MODULE, "--params-file",
                str(files["lyapunov_controller"]))
    procs.start("sim", SIM_MODULE, "--params-file", str(files["sim"]))
    return scenario, mcap


def _wait_for_step(procs: NodeProcesses, step: int, timeout_s: float = 60.0) -> None:
    """Until the sim's progress lines pass `step` (they come every 256 steps)."""
    import re

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = re.findall(r"step (\d+)/", procs.log("sim"))
        if found and int(found[-1]) >= step:
            return
        assert procs.procs["sim"].poll() is None, procs.log("sim")
        time.sleep(0.01)
    raise AssertionError(f"sim did not reach step {step}: {procs.log('sim')[-1000:]}")


def test_killed_controller_ends_the_run_as_lost_once_it_leaves_the_graph(tmp_path, request):
    """SIGKILL: the sim waits out the timeout at every step (never on held inputs without
    waiting) until the graph shows the controller gone, then ends the run naming it."""
    scenario_path = write_scenario(tmp_path / "kill.yaml", 8000.0, command_timeout_s=0.3,
                                   fallback="hold_last")
    env = ros_env(domain_for(request.node.nodeid))
    with NodeProcesses(env, tmp_path / "logs") as procs:
        scenario, mcap = _start_run(procs, tmp_path, scenario_path)
        _wait_for_step(procs, 512)
        procs.signal("lyapunov_controller", signal.SIGKILL)
        assert procs.wait("sim", 120) == 3, procs.log("sim")  # EXIT_ABORTED
        assert procs.wait("recorder", 30) == 0, procs.log("recorder")
    log = read_log(mcap)
    events = log["/tether/events"]
    kinds = [e.kind for e in events]
    assert "command_timeout" in kinds and "fallback" in kinds and "run_complete" not in kinds
    fallback = next(e for e in events if e.kind == "fallback")
    assert fallback.source == "sim" and "hold_last" in fallback.detail
    aborted = next(e for e in events if e.kind == "run_aborted")
    assert "controller lost" in aborted.detail and "'lyapunov_controller'" in aborted.detail
    values = dict(zip(aborted.value_names, aborted.values))
    # every fallback step was waited for: one timeout each
    assert values["timeouts"] == values["fallback_steps"] >= 1
    steps = int(values["steps"])
    assert 512 <= steps < scenario.run.n_steps
    assert sorted(int(m.step) for m in log["/tether/state"]) == list(range(steps + 1))
    # readable by an independent reader (rosbags), not only by ours
    from rosbags.highlevel import AnyReader

    with AnyReader([mcap]) as reader:
        count = sum(1 for _ in reader.messages())
        assert count == sum(len(v) for v in log.values())


def test_a_paused_controller_costs_a_step_per_timeout_and_is_in_lock_step_after_sigcont(
        tmp_path, request):
    """Issue 19: a SIGSTOP of the controller for 10 s let 3,457 steps run on hold_last without
    waiting (exit 0). Now every step waits out the timeout while the controller is stopped (one
    fallback step each), and the first step after SIGCONT is answered again; the run completes
    degraded (its end event counts the fallback steps)."""
    timeout_s, paused_s = 0.5, 5.0
    scenario_path = write_scenario(tmp_path / "pause.yaml", 6000.0, command_timeout_s=timeout_s,
                                   fallback="hold_last")
    env = ros_env(domain_for(request.node.nodeid))
    with NodeProcesses(env, tmp_path / "logs") as procs:
        scenario, mcap = _start_run(procs, tmp_path, scenario_path)
        _wait_for_step(procs, 512)
        procs.signal("lyapunov_controller", signal.SIGSTOP)
        time.sleep(paused_s)
        procs.signal("lyapunov_controller", signal.SIGCONT)
        assert procs.wait("sim", 120) == 0, procs.log("sim")
        assert procs.wait("recorder", 30) == 0, procs.log("recorder")
        assert procs.wait("lyapunov_controller", 30) == 0, procs.log("lyapunov_controller")
        procs_logs = {"lyapunov_controller": procs.log("lyapunov_controller")}
    events = read_log(mcap)["/tether/events"]
    kinds = [e.kind for e in events]
    # one streak: timed out, held, resumed; never a second one
    assert (kinds.count("command_timeout"), kinds.count("command_resumed")) == (1, 1), kinds
    end = next(e for e in events if e.kind == "run_complete")
    counts = dict(zip(end.value_names, end.values))
    assert counts["steps"] == scenario.run.n_steps
    # every step of the pause was waited for (0.5 s each): about paused_s / timeout_s of them,
    # plus the steps a loaded machine takes to schedule the woken controller: measured 10 when
    # idle, 13 beside two CPU hogs, 15 once in a full-suite run; the bound allows 3 s of it
    expected = paused_s / timeout_s
    wake_up_steps = 3.0 / timeout_s
    assert counts["timeouts"] == counts["fallback_steps"]
    assert expected - 2 <= counts["fallback_steps"] <= expected + wake_up_steps + 2, counts
    # on SIGCONT the controller took the states queued meanwhile at once and answered only the
    # newest (the one the sim waits for); before, it answered every queued state in order
    # (about one stale answer per paused step). Stale answers left: the one in work when
    # SIGSTOP came, one per step the sim moved on while the woken controller was being
    # scheduled (the fallback steps beyond the pause's), and one for the pause's rounding
    # (measured 0-1 idle, 2 once in CI with 11 fallback steps)
    wake_up_moves = max(0.0, counts["fallback_steps"] - expected)
    assert counts["stale_commands"] <= 2 + wake_up_moves, counts
    assert "fell behind: state" in procs_logs["lyapunov_controller"]
    resumed = next(e for e in events if e.kind == "command_resumed")
    timed_out = next(e for e in events if e.kind == "command_timeout")
    assert resumed.step - timed_out.step == counts["fallback_steps"]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_recorder_stopped_mid_run_leaves_a_valid_log(tmp_path, request, sig):
    scenario_path = write_scenario(tmp_path / "stop.yaml", 8000.0)
    env = ros_env(domain_for(request.node.nodeid))
    with NodeProcesses(env, tmp_path / "logs") as procs:
        scenario, mcap = _start_run(procs, tmp_path, scenario_path)
        _wait_for_step(procs, 512)
        procs.signal("recorder", sig)
        assert procs.wait("recorder", 30) == 0, procs.log("recorder")
        assert procs.procs["sim"].poll() is None  # stopped mid-run
        assert procs.wait("sim", 120) == 0, procs.log("sim")
    from tether_sim.logs import open_log

    assert mcap.exists() and not mcap.with_name(mcap.name + ".part").exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a truncated log would warn
        log = open_log(mcap)
        assert log.complete
        topics = log.topics()
    n_states = topics["/tether/state"].message_count
    assert 0 < n_states < scenario.run.n_steps + 1
    steps = [int(m.message.step) for m in log.messages("/tether/state")]
    assert steps == list(range(len(steps)))  # no gap before the stop
    from rosbags.highlevel import AnyReader

    with AnyReader([mcap]) as reader:
        assert sum(1 for _ in reader.messages()) == sum(t.message_count for t in topics.values())


def test_abort_policy_ends_the_run_with_exit_3(tmp_path, request):
    scenario_path = write_scenario(tmp_path / "abort.yaml", 8000.0, command_timeout_s=0.3,
                                   fallback="abort")
    env = ros_env(domain_for(request.node.nodeid))
    with NodeProcesses(env, tmp_path / "logs") as procs:
        scenario, mcap = _start_run(procs, tmp_path, scenario_path)
        _wait_for_step(procs, 256)
        procs.signal("lyapunov_controller", signal.SIGKILL)
        assert procs.wait("sim", 60) == 3, procs.log("sim")
        assert procs.wait("recorder", 30) == 0, procs.log("recorder")
    events = read_log(mcap)["/tether/events"]
    kinds = [e.kind for e in events]
    assert "command_timeout" in kinds and "run_aborted" in kinds and "run_complete" not in kinds
    assert len(read_log(mcap)["/tether/state"]) < scenario.run.n_steps + 1


def test_free_run_as_fast_as_possible_completes(tmp_path, request):
    scenario_path = write_scenario(tmp_path / "free.yaml", 300.0, mode="free_run",
                                   real_time_factor=0.0)
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=120, progress=False)
    assert result.ok, (result.exit_codes, result.log_text("sim")[-2000:])
    assert (result.end_kind, result.steps) == ("run_complete", 300), result.end_detail
    log = read_log(result.mcap_path)
    assert [int(m.step) for m in log["/tether/state"]] == list(range(301))
    assert len(log["/tether/command"]) > 0  # the controller answered, one period or more late
    assert not [n for n, pid in result.pids.items() if group_alive(pid)]


def test_free_run_paced_to_the_real_time_factor(tmp_path, request):
    # 50 steps of 1 s at 100x real time: 0.5 s wall for the stepping loop
    scenario_path = write_scenario(tmp_path / "paced.yaml", 50.0, mode="free_run",
                                   real_time_factor=100.0)
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=120, progress=False)
    assert result.ok, (result.exit_codes, result.log_text("sim")[-2000:])
    assert 0.45 <= result.wall_time_s < 3.0


def test_runner_timeout_stops_every_process_and_keeps_the_log(tmp_path, request):
    scenario_path = write_scenario(tmp_path / "long.yaml", 200000.0)
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=15.0, progress=False)
    assert result.timed_out and not result.ok
    assert not [n for n, pid in result.pids.items() if group_alive(pid)]
    assert result.exit_codes["sim"] != 0  # stopped mid-run
    # no end event: the failure says how far the sim had got, not "the run had 1 (steps 0..0)"
    assert result.end_kind == "" and result.last_step_seen > 0
    assert any(f"the sim had reached step {result.last_step_seen}" in p
               for p in result.problems), result.problems
    assert result.exit_codes["recorder"] == 0  # SIGINT is its normal stop: the log is closed
    from tether_sim.logs import open_log

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert open_log(result.mcap_path).complete


def test_startup_timeout_reaches_the_runner_as_an_event_naming_the_missing_node(tmp_path, request):
    """Controller `external` names a node nobody starts: the sim gives up after
    startup_timeout_s and says so on /tether/events; the runner reads it there."""
    import yaml

    path = write_scenario(tmp_path / "external.yaml", 10.0, startup_timeout_s=3.0)
    data = yaml.safe_load(path.read_text())
    data["controller"] = {"name": "external", "params": {"node_name": "nobody_home"}}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_ros(path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=60, progress=False)
    assert set(result.exit_codes) == {"sim", "recorder"}  # the runner never starts the user's node
    assert result.exit_codes["sim"] == 2  # EXIT_STARTUP_TIMEOUT
    assert result.end_kind == "run_aborted" and "nobody_home" in result.end_detail
    assert not [n for n, pid in result.pids.items() if group_alive(pid)]


def test_scenario_without_controller_runs_sim_and_recorder_only(tmp_path, request):
    import yaml

    path = write_scenario(tmp_path / "free_tether.yaml", 100.0)
    data = yaml.safe_load(path.read_text())
    del data["controller"]
    del data["expect"]  # its metrics are about the controlled retrieval
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_ros(path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=120, progress=False)
    assert result.ok and set(result.exit_codes) == {"sim", "recorder"}, result.exit_codes
    log = read_log(result.mcap_path)
    assert "/tether/command" not in log or not log["/tether/command"]
    reference = run_inprocess(load_scenario(path))
    got = _by_step(log["/tether/state"])
    assert len(got) == len(reference.states) == 101
    for ref in reference.states:
        assert list(got[ref["step"]].q) == ref["q"]


# stops itself (SIGSTOP) on the sim's run_waiting (transient-local: it comes on matching): matched
# both ways by then, it acknowledges nothing after it
STALLED_LISTENER = """
import os, signal
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tether_msgs.msg import Event
def on_event(msg):
    if msg.kind == "run_waiting":
        print("stalling", flush=True)
        os.kill(os.getpid(), signal.SIGSTOP)
rclpy.init()
node = rclpy.create_node("stalled_listener")
node.create_subscription(Event, "/tether/events", on_event,
                         QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                    durability=DurabilityPolicy.TRANSIENT_LOCAL))
print("listening", flush=True)
rclpy.spin(node)
"""


def test_end_event_that_reached_the_recorder_but_not_the_runner_is_not_an_early_stop(
        tmp_path, request, monkeypatch):
    """Seen once in CI: the sim's run_complete reached the recorder (which closed its log and exited
    0) but not the runner, and the sim, lingering for an acknowledgement, was killed as if the
    recorder had died mid-run. Made here: the runner's monitor ignores end events, and a subscriber
    of /tether/events that stops itself holds the sim in its linger (linger_s, 10 s)."""
    import yaml

    from tether_sim import run_monitor

    # paced (free run, 4 s of sim a second): the listener has 5 s to match the sim before the end
    path = write_scenario(tmp_path / "free_tether.yaml", 20.0, mode="free_run",
                          real_time_factor=4.0)
    data = yaml.safe_load(path.read_text())
    del data["controller"], data["expect"]
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    on_event = run_monitor.RunMonitor._on_event
    monkeypatch.setattr(run_monitor.RunMonitor, "_on_event", lambda self, msg: None
                        if msg.kind in run_monitor.END_KINDS else on_event(self, msg))
    domain = domain_for(request.node.nodeid)
    with NodeProcesses(ros_env(domain), tmp_path / "listener") as procs:
        procs.start_command("stalled_listener", [sys.executable, "-c", STALLED_LISTENER])
        try:
            assert procs.wait_for_log("stalled_listener", "listening", 30.0)
            started = time.monotonic()
            result = run_ros(path, tmp_path / "run", domain_id=domain, timeout_s=90, progress=False)
            took_s = time.monotonic() - started
        finally:
            procs.signal("stalled_listener", signal.SIGCONT)
    assert "stalling" in procs.log("stalled_listener")
    assert result.ok, run_failure(result)
    assert result.exit_codes == {"sim": 0, "recorder": 0} and not result.stopped_early
    assert result.end_kind == "run_complete" and result.steps == 20  # from the closed log
    assert took_s > 8.0  # the sim did linger (without the listener's stall the run is short)


def test_node_environment_is_loopback_private_and_single_threaded_math():
    """Children get DDS on loopback, their own domain, one BLAS thread (tether_base.threads);
    what the user set wins."""
    from tether_sim.ros_runner import ros_environment

    env, domain = ros_environment(domain_id=57, base={"PATH": "/usr/bin"})
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and domain == 57
    assert env["ROS_DOMAIN_ID"] == "57"
    assert env["OPENBLAS_NUM_THREADS"] == env["OMP_NUM_THREADS"] == "1"
    env, _ = ros_environment(domain_id=57, base={"OPENBLAS_NUM_THREADS": "4",
                                                 "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert env["OPENBLAS_NUM_THREADS"] == "4"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"  # a user's override is kept
