"""The installed ROS 2 executables <prefix>/lib/<pkg>/<exe> (ros/bin/, installed by
scripts/setup.sh), run as `ros2 run` / `ros2 launch` of another ROS 2 installation runs them:
from a clean environment (`env -i`: a bare PATH whose python3 is not the project's, HOME,
AMENT_PREFIX_PATH = the prefix, the DDS variables), plus what such a ros2 CLI passes on: the
ROS wheels' bootstrap guard `_ROS_WHEELS_BOOTSTRAP_COMPLETE=1` and a PYTHONPATH with its own
rclpy (here a broken one). Each executable must start its node with the project's interpreter
and libraries (share/tether_sim/exec_node.sh) regardless.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from ros_helpers import REPO, NodeProcesses, domain_in, shortened_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PREFIX = Path(sys.prefix)  # the venv the tests run in, where scripts/setup.sh installed the project
EXECUTABLES = ["tether_sim/sim_node", "tether_sim/recorder", "tether_sim/replay",
               "tether_control/lyapunov_controller", "tether_control/lqr_controller",
               "tether_control/hybrid_switch", "tether_control/scenario_controller",
               "tether_control/estimator"]
SHARE = PREFIX / "share" / "tether_sim"


def _installed(exe: str) -> Path:
    path = PREFIX / "lib" / exe
    assert path.is_file(), f"{path} is not installed: run scripts/setup.sh"
    return path


def _foreign_env(domain_id: int, tmp_path: Path) -> dict:
    """What a ros2 CLI of another environment hands its child, and nothing of ours."""
    fake = tmp_path / "other_ros" / "site-packages"  # another installation's rclpy
    (fake / "rclpy").mkdir(parents=True, exist_ok=True)
    (fake / "rclpy" / "__init__.py").write_text(
        "raise ImportError('rclpy of another installation')\n")
    (fake / "my_plugins").mkdir(exist_ok=True)  # a user's own package directory: must stay
    return {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", str(tmp_path)),
            "AMENT_PREFIX_PATH": str(PREFIX), "ROS_DOMAIN_ID": str(domain_id),
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONUNBUFFERED": "1",
            "_ROS_WHEELS_BOOTSTRAP_COMPLETE": "1",
            "PYTHONPATH": f"{fake}:{tmp_path / 'other_ros' / 'my_plugins'}"}


class InstalledProcesses(NodeProcesses):
    """NodeProcesses (own session each, stopped and checked on exit) for executables."""

    def start_exe(self, name: str, exe: str, *args: str) -> subprocess.Popen:
        log = (self.log_dir / f"{name}.log").open("wb")
        try:
            proc = subprocess.Popen([str(_installed(exe)), *args], stdout=log,
                                    stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    env=self.env, start_new_session=True, cwd=str(self.log_dir))
        finally:
            log.close()
        self.procs[name] = proc
        return proc


_PROBE = textwrap.dedent("""
    import json, sys, time
    import rclpy
    timeout_s, wanted = float(sys.argv[1]), set(sys.argv[2:])
    rclpy.init()
    node = rclpy.create_node("installed_probe")
    seen, deadline = set(), time.monotonic() + timeout_s
    while time.monotonic() < deadline and not wanted <= seen:
        rclpy.spin_once(node, timeout_sec=0.1)
        seen = set(node.get_node_names()) | {
            "/tether/state@" + i.node_name
            for i in node.get_publishers_info_by_topic("/tether/state")}
    print(json.dumps(sorted(seen & wanted)))
    node.destroy_node()
    rclpy.shutdown()
    sys.exit(0 if wanted <= seen else 1)
""")


def _probe(domain_id: int, wanted: list[str], timeout_s: float = 30.0) -> list[str]:
    """The graph entries of `wanted` (node names, '/tether/state@<node>' publishers) seen
    within timeout_s, from a probe node of the project's interpreter."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    out = subprocess.run([sys.executable, "-c", _PROBE, str(timeout_s), *wanted], env=env,
                         capture_output=True, text=True, timeout=timeout_s + 30,
                         start_new_session=True)
    return json.loads(out.stdout.strip().splitlines()[-1]) if out.stdout.strip() else []


def test_installed_executables_are_the_wrappers_of_ros_bin():
    for exe in EXECUTABLES:
        path = _installed(exe)
        assert os.access(path, os.X_OK), path
        assert path.read_text() == (REPO / "ros" / "bin" / exe).read_text(), \
            f"{path} differs from ros/bin/{exe}: run scripts/setup.sh"
        assert path.read_text().startswith("#!/bin/sh\n")  # not the python3 on PATH
    assert (SHARE / "exec_node.sh").read_text() == (REPO / "ros" / "exec_node.sh").read_text()
    assert (PREFIX / "setup.bash").read_text() == (REPO / "ros" / "setup.bash").read_text()


def test_sim_without_arguments_runs_the_installed_retrieval_scenario(tmp_path, request):
    """No scenario_file: share/tether_sim/config/scenarios/retrieval.yaml, whose wiring makes
    the sim wait for the Lyapunov controller and the recorder (none here: start-up timeout)."""
    env = _foreign_env(domain_in(200, request.node.nodeid, 16), tmp_path)
    with InstalledProcesses(env, tmp_path / "logs") as procs:
        procs.start_exe("sim", "tether_sim/sim_node", "--ros-args", "-p", "startup_timeout_s:=2.0")
        code = procs.wait("sim", 90)
        out = procs.log("sim")
    assert code == 2, out  # EXIT_STARTUP_TIMEOUT, not 1 (parameter) nor an import error
    assert "start-up timeout after 2 s" in out and "'lyapunov_controller'" in out, out
    assert "Traceback" not in out, out


def test_sim_waits_for_peers_advertising_state_and_stops_on_sigint(tmp_path, request):
    domain = domain_in(200, request.node.nodeid, 16)
    env = _foreign_env(domain, tmp_path)
    with InstalledProcesses(env, tmp_path / "logs") as procs:
        procs.start_exe("sim", "tether_sim/sim_node")
        seen = _probe(domain, ["sim", "/tether/state@sim"])
        assert procs.procs["sim"].poll() is None, procs.log("sim")
        procs.signal("sim", signal.SIGINT)
        code = procs.wait("sim", 20)
        out = procs.log("sim")
    assert seen == ["/tether/state@sim", "sim"], out
    assert code == 130, out  # a sim stopped before its run completed (tether_base.node.runtime)
    assert "Traceback" not in out and "error" not in out, out


def test_sim_controller_recorder_and_replay_from_the_installed_executables(tmp_path, request):
    domain = domain_in(200, request.node.nodeid, 16)
    env = _foreign_env(domain, tmp_path)
    scenario = shortened_scenario(REPO / "config" / "scenarios" / "retrieval.yaml",
                                  tmp_path / "short.yaml", 60.0, drop_expect=True)
    log = tmp_path / "run.mcap"
    with InstalledProcesses(env, tmp_path / "logs") as procs:
        procs.start_exe("controller", "tether_control/lyapunov_controller", "--ros-args",
                        "--params-file",
                        str(SHARE / "config" / "params" / "lyapunov_controller.yaml"))
        procs.start_exe("recorder", "tether_sim/recorder", "--ros-args",
                        "-p", f"output_path:={log}", "-p", f"scenario_file:={scenario}")
        procs.start_exe("sim", "tether_sim/sim_node", "--ros-args",
                        "-p", f"scenario_file:={scenario}")
        sim_code = procs.wait("sim", 120)
        recorder_code = procs.wait("recorder", 60)
        # the controller stops by itself after the sim's end (RunPeer), else on SIGINT
        if procs.procs["controller"].poll() is None:
            procs.signal("controller", signal.SIGINT)
        controller_code = procs.wait("controller", 20)
        assert (sim_code, recorder_code, controller_code) == (0, 0, 0), \
            {n: procs.log(n)[-2000:] for n in procs.procs}
        assert "run_complete: 60 control steps" in procs.log("sim"), procs.log("sim")
        assert log.stat().st_size > 0

        procs.start_exe("replay", "tether_sim/replay", "--ros-args", "-p", f"mcap_path:={log}",
                        "-p", "wait_for_subscribers_s:=0.0")
        replay_code = procs.wait("replay", 60)
        assert replay_code == 0, procs.log("replay")


def test_other_controllers_start_and_exit_0_on_sigint(tmp_path, request):
    domain = domain_in(200, request.node.nodeid, 16)
    env = _foreign_env(domain, tmp_path)
    scenarios = REPO / "config" / "scenarios"
    with InstalledProcesses(env, tmp_path / "logs") as procs:
        procs.start_exe("lqr_controller", "tether_control/lqr_controller", "--ros-args", "-p",
                        f"scenario_file:={scenarios / 'elevator_stationkeeping_thruster_5km.yaml'}")
        procs.start_exe("hybrid_switch", "tether_control/hybrid_switch", "--ros-args", "-p",
                        f"scenario_file:={scenarios / 'elevator_retrieval_hybrid_1km.yaml'}")
        procs.start_exe("scenario_controller", "tether_control/scenario_controller", "--ros-args",
                        "-p", f"scenario_file:={SHARE / 'config' / 'scenarios' / 'retrieval.yaml'}",
                        "-r", "__node:=scenario_controller")
        wanted = ["lqr_controller", "hybrid_switch", "scenario_controller"]
        seen = _probe(domain, wanted, timeout_s=60.0)
        alive = {n: p.poll() for n, p in procs.procs.items()}
        for name in wanted:
            procs.signal(name, signal.SIGINT)
        codes = {name: procs.wait(name, 20) for name in wanted}
        logs = {n: procs.log(n)[-2000:] for n in wanted}
    assert seen == sorted(wanted), (alive, logs)
    assert codes == dict.fromkeys(wanted, 0), logs
