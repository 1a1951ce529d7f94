"""A run's processes live and die with its runner, and a run that lost a node is a failed run.

(a) `tethersim run` killed with SIGKILL mid-run: every node it started exits within seconds
(parent-death signal), and the `.partial` folder it left is marked failed by the next
`tethersim run` into the same --out folder; (b) the recorder stopped with SIGTERM mid-run:
`tethersim run` exits non-zero, the folder is `.failed`, metrics.json names the reason.
The node processes are found through /proc (their working directory is the run folder), so
the tests do not depend on the runner's own pid file. Each test uses private domains.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import TetherState  # noqa: F401
except ImportError:  # the interface package is built by scripts/setup.sh
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)
if not Path("/proc/self/cwd").exists():
    pytest.skip("needs /proc", allow_module_level=True)

from ros_helpers import REPO, domain_in, ros_env, write_scenario  # noqa: E402

pytestmark = pytest.mark.ros


def _state(pid: int) -> str | None:
    """The process's state letter, None when it is gone (a zombie counts as gone: 'Z')."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat[stat.rfind(")") + 2:].split()[0]


def _alive(pid: int) -> bool:
    return _state(pid) not in (None, "Z", "X")


def _processes_in(folder: Path) -> dict[int, str]:
    """pid -> command line of every live process whose working directory is `folder`."""
    found = {}
    target = str(folder.resolve())
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if os.readlink(entry / "cwd") != target:
                continue
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if _alive(int(entry.name)):
            found[int(entry.name)] = cmd
    return found


def _start_cli(args: list[str], env: dict, log: Path) -> subprocess.Popen:
    with log.open("wb") as out:
        return subprocess.Popen([sys.executable, "-m", "tether_sim.cli", *args], stdout=out,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env,
                                cwd=str(REPO), start_new_session=True)


def _wait_for_stepping(out: Path, runner: subprocess.Popen, log: Path,
                       timeout_s: float = 90.0) -> tuple[Path, dict[int, str]]:
    """Until the run's sim steps (its log file grows past 50 kB); the .partial folder and the
    node processes in it (recorder, controller, sim)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert runner.poll() is None, log.read_text(errors="replace")
        partial = next(iter(out.glob("*.partial")), None)
        if partial is not None:
            parts = list(partial.glob("*.mcap.part"))
            nodes = _processes_in(partial)
            if parts and parts[0].stat().st_size > 50_000 and len(nodes) >= 3:
                return partial, nodes
        time.sleep(0.1)
    raise AssertionError(f"the run did not start stepping: {log.read_text(errors='replace')}")


def _kill_left_over(pids) -> None:
    """SIGKILL the groups of node processes a failed test left (each is its group's leader)."""
    for pid in pids:
        if _alive(pid):
            try:
                os.killpg(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait(10)


def test_killed_runner_takes_its_nodes_along_and_the_next_run_marks_its_folder_failed(
        tmp_path, request):
    domain = domain_in(190, request.node.nodeid, 10)
    env = ros_env(domain)
    out = tmp_path / "runs"
    long_run = write_scenario(tmp_path / "long.yaml", 200000.0)
    log = tmp_path / "first.log"
    runner = _start_cli(["run", str(long_run), "--out", str(out), "--domain-id", str(domain),
                         "--quiet"], env, log)
    nodes: dict[int, str] = {}
    try:
        partial, nodes = _wait_for_stepping(out, runner, log)
        assert any("sim_node" in c for c in nodes.values()), nodes
        os.kill(runner.pid, signal.SIGKILL)  # the runner only, not its children's groups
        runner.wait(10)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and any(_alive(p) for p in nodes):
            time.sleep(0.1)
        left = {p: c for p, c in nodes.items() if _alive(p)}
        assert not left, f"node processes outlived their runner: {left}"
        assert partial.exists()  # nobody renamed it: the runner died

        # the next run into the same folder recognises the dead runner's folder
        short = write_scenario(tmp_path / "short.yaml", 20.0)
        second_domain = 190 + (domain - 190 + 5) % 10
        second = subprocess.run(
            [sys.executable, "-m", "tether_sim.cli", "run", str(short), "--out", str(out),
             "--domain-id", str(second_domain), "--timeout", "120", "--quiet"],
            env=ros_env(second_domain), cwd=str(REPO), capture_output=True, text=True,
            timeout=180, start_new_session=True)
        assert second.returncode == 0, second.stdout + second.stderr
        assert not partial.exists(), list(out.iterdir())
        failed = partial.with_name(partial.name[:-len(".partial")] + ".failed")
        assert failed.is_dir(), list(out.iterdir())
        reason = (failed / "failure.txt").read_text()
        assert "runner" in reason and str(runner.pid) in reason, reason
        assert "marked" in second.stderr and failed.name in second.stderr, second.stderr
        finals = [p for p in out.iterdir() if not p.name.endswith((".partial", ".failed"))]
        assert len(finals) == 1 and (finals[0] / "metrics.json").exists(), list(out.iterdir())
    finally:
        _stop(runner)
        _kill_left_over(nodes)


def test_recorder_stopped_mid_run_fails_the_run(tmp_path, request):
    domain = domain_in(190, request.node.nodeid, 10)
    env = ros_env(domain)
    out = tmp_path / "runs"
    scenario = write_scenario(tmp_path / "stopped.yaml", 30000.0)
    log = tmp_path / "run.log"
    runner = _start_cli(["run", str(scenario), "--out", str(out), "--domain-id", str(domain),
                         "--timeout", "240", "--quiet"], env, log)
    nodes: dict[int, str] = {}
    try:
        partial, nodes = _wait_for_stepping(out, runner, log)
        (recorder,) = [p for p, c in nodes.items() if "recorder_node" in c]
        os.kill(recorder, signal.SIGTERM)  # closes its log and exits 0: a normal stop for it
        code = runner.wait(240)
        text = log.read_text(errors="replace")
        assert code != 0, text
        assert not list(out.glob("*.partial")), list(out.iterdir())
        finals = [p for p in out.iterdir() if not p.name.endswith(".failed")]
        assert not finals, f"a final folder from part of a run: {finals}"
        (failed,) = list(out.glob("*.failed"))
        metrics = json.loads((failed / "metrics.json").read_text())
        assert metrics["failed"] is True and "metrics" not in metrics, metrics
        assert "recorder" in metrics["reason"], metrics
        assert "recorder" in text and "run failed" in text, text
        assert not [p for p in nodes if _alive(p)]
        # closed by the signal, the log still names the publisher of each command it holds
        from tether_sim.logs import open_log

        (mcap,) = list(failed.glob("*.mcap"))
        log_file = open_log(mcap)
        publishers = log_file.command_publishers()
        assert publishers is not None and publishers.integrated_node == "lyapunov_controller"
        sequences = [m.sequence for m in log_file.sequenced_messages("/tether/command")]
        assert sequences and {publishers.of(q) for q in sequences} == {"lyapunov_controller"}
    finally:
        _stop(runner)
        _kill_left_over(nodes)


def test_controller_stops_by_itself_once_the_sim_has_ended(tmp_path, request):
    """No runner to stop it: the controller exits 0 after the sim's run_complete."""
    from ros_helpers import CONTROLLER_MODULE, RECORDER_MODULE, SIM_MODULE, NodeProcesses

    from tether_sim.ros_runner import node_parameters, write_params_files
    from tether_base.scenario import load_scenario

    path = write_scenario(tmp_path / "short.yaml", 30.0)
    spec = load_scenario(path)
    params = node_parameters(spec, str(spec.write(tmp_path / "run_spec.json")),
                             str(tmp_path / "run.mcap"))
    files = write_params_files(params, tmp_path / "params")
    env = ros_env(domain_in(190, request.node.nodeid, 10))
    with NodeProcesses(env, tmp_path / "logs") as procs:
        procs.start("recorder", RECORDER_MODULE, "--params-file", str(files["recorder"]))
        procs.start("lyapunov_controller", CONTROLLER_MODULE, "--params-file",
                    str(files["lyapunov_controller"]))
        procs.start("sim", SIM_MODULE, "--params-file", str(files["sim"]))
        assert procs.wait("sim", 90) == 0, procs.log("sim")
        assert procs.wait("lyapunov_controller", 10) == 0, procs.log("lyapunov_controller")
        assert "run over" in procs.log("lyapunov_controller")


def test_stale_partial_folders_are_told_from_live_ones_and_analyze_marks_them(tmp_path, capsys):
    from tether_sim.cli import main
    from tether_sim.run_folders import (RUNNER_FILE, mark_stale_partials, stale_reason,
                                        write_runner_file)

    out = tmp_path / "runs"
    live, dead, reused, unknown = (out / f"{n}-20260101-000000.partial"
                                   for n in ("live", "dead", "reused", "unknown"))
    for folder in (live, dead, reused, unknown):
        (folder / "params").mkdir(parents=True)
    write_runner_file(live)  # this process: alive
    gone = subprocess.Popen(["true"])
    gone.wait()
    for folder, pid, ticks in ((dead, gone.pid, None), (reused, os.getppid(), 1)):
        info = json.loads((live / RUNNER_FILE).read_text())
        info.update(pid=pid, start_ticks=ticks)
        (folder / RUNNER_FILE).write_text(json.dumps(info))
    assert stale_reason(live) is None and stale_reason(unknown) is None
    assert str(gone.pid) in stale_reason(dead) and "another process" in stale_reason(reused)
    marked = mark_stale_partials(out)
    assert sorted(p.name for _, p, _ in marked) == ["dead-20260101-000000.failed",
                                                    "reused-20260101-000000.failed"]
    assert live.exists() and unknown.exists()
    assert "no longer running" in (out / "dead-20260101-000000.failed" / "failure.txt").read_text()
    # tethersim analyze of a dead runner's folder marks it too (it has no log: error 2)
    (live / RUNNER_FILE).write_text((out / "dead-20260101-000000.failed" / RUNNER_FILE).read_text())
    assert main(["analyze", str(live)]) == 2
    assert not live.exists() and (out / "live-20260101-000000.failed" / "failure.txt").exists()
    assert "marked live-20260101-000000.partial failed" in capsys.readouterr().err


def test_a_controller_stopped_mid_run_fails_the_run(tmp_path, request):
    """SIGTERM to the controller: it exits 0 (a normal stop for a node) and leaves the graph;
    the sim ends the run at its next timeout, naming it; the run is a failure, never a final
    folder (issue 9, honest outcomes; found by the fault campaign, H1)."""
    import json
    import os
    import signal
    import threading
    import time

    from ros_helpers import domain_for, write_scenario

    from tether_sim.ros_runner import run_ros

    scenario = write_scenario(tmp_path / "s.yaml", 20000.0, command_timeout_s=0.3)
    run_dir = tmp_path / "run"
    box = {}
    runner = threading.Thread(target=lambda: box.update(result=run_ros(
        scenario, run_dir, domain_id=domain_for(request.node.nodeid), timeout_s=180,
        progress=False)))
    runner.start()
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        log = run_dir / "logs" / "sim.log"
        if log.exists() and "step " in log.read_text(errors="replace"):
            break
        time.sleep(0.1)
    pid = json.loads((run_dir / "runner.pid").read_text())["nodes"]["lyapunov_controller"]
    os.killpg(pid, signal.SIGTERM)
    runner.join(200)
    result = box["result"]
    assert result.exit_codes["lyapunov_controller"] == 0  # a clean stop of the node itself
    assert result.end_kind == "run_aborted" and "controller lost" in result.end_detail
    assert not result.ok
    assert any("lyapunov_controller exited (code 0) before the sim's end" in p
               for p in result.problems), result.problems


def test_a_peer_killed_in_its_teardown_after_its_run_was_over_is_a_warning(tmp_path):
    """Twice in full-suite runs a controller hung in rclpy's destroy_node after its log said
    "run over (...), stopping" (its commands acknowledged) until the runner's SIGKILL: the run
    had completed and its log reconciled, yet it was reported failed. Now that is a warning
    naming the node; a peer killed without having said so, or in a run that did not complete,
    stays a problem."""
    from tether_sim.ros_runner import RosRunResult, _hung_after_run

    logs = {}
    for name, text in (("lyapunov_controller", "lyapunov_controller: run over (the sim's "
                        "run_complete), stopping\nTimeout (0:00:03)!\n"),
                       ("estimator", "estimator on platform3d\n")):
        logs[name] = tmp_path / f"{name}.log"
        logs[name].write_text(text)
    codes = {"recorder": 0, "lyapunov_controller": -9, "estimator": -9, "sim": 0}
    assert _hung_after_run(codes, logs, "run_complete") == {"lyapunov_controller": -9}
    assert _hung_after_run(codes, logs, "run_aborted") == {}
    result = RosRunResult(run_dir=tmp_path, mcap_path=tmp_path / "x.mcap", exit_codes=codes,
                          wall_time_s=1.0, steps=10, steps_per_s=10.0, domain_id=1,
                          end_kind="run_complete", recorded_states=None, recorded_end=None,
                          hung_after_run={"lyapunov_controller": -9})
    assert result.problems == ["not finished normally: estimator killed by signal 9"]
    assert result.warnings == ["lyapunov_controller hung in its teardown after saying its run "
                               "was over and was killed (exit -9); its log has the stack"]
