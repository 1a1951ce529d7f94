"""SIGINT/SIGTERM held while numba compiles (tether_base.node.runtime.stop_signals_held).

A signal raised inside llvmlite's ctypes callbacks is printed as "Exception ignored" and lost:
CI once saw that traceback from a sim stopped during its warm-up compile.
"""
import signal
import subprocess
import sys
import textwrap

import pytest

_CHILD = textwrap.dedent("""
    import os, signal, sys
    from tether_base.node.runtime import install_sigterm_exit, stop_signals_held
    install_sigterm_exit()
    reached = []
    try:
        with stop_signals_held():
            os.kill(os.getpid(), signal.{name})
            for _ in range(1000):  # bytecode runs here: an unheld handler would raise in it
                pass
            reached.append("end of block")
    except {exc} as exc:
        print("raised after", reached, getattr(exc, "code", None))
        sys.exit(0)
    print("not raised")
    sys.exit(3)
""")


@pytest.mark.parametrize("name, exc, code", [("SIGINT", "KeyboardInterrupt", None),
                                             ("SIGTERM", "SystemExit", 143)])
def test_a_stop_signal_inside_the_block_is_raised_when_it_ends(name, exc, code):
    out = subprocess.run([sys.executable, "-c", _CHILD.format(name=name, exc=exc)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip() == f"raised after ['end of block'] {code}", out.stdout


def test_without_the_block_sigint_raises_at_once():
    child = textwrap.dedent("""
        import os, signal
        from tether_base.node.runtime import install_sigterm_exit
        install_sigterm_exit()
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10**7):
                pass
            print("not raised")
        except KeyboardInterrupt:
            print("raised")
    """)
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "raised", out.stdout + out.stderr


def test_sigint_ignored_by_the_parent_still_stops_a_node():
    """`tethersim run S &` in a script starts the nodes with SIGINT ignored; a node must still
    stop on the runner's SIGINT (issue 9, defect 5)."""
    child = textwrap.dedent("""
        import os, signal, time
        from tether_base.node.runtime import install_sigterm_exit
        install_sigterm_exit()
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
            print("not raised")
        except KeyboardInterrupt:
            print("raised")
    """)
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=60,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert out.stdout.strip() == "raised", out.stdout + out.stderr


@pytest.mark.ros
def test_a_run_started_from_a_script_in_the_background_stops_cleanly(tmp_path, request):
    """`tethersim run S &` in a script: the runner and its nodes start with SIGINT ignored.
    SIGTERM to the runner must stop every node by its own handler (the recorder once ignored
    the runner's SIGINT, was killed by the SIGTERM that followed: exit -15)."""
    import json
    import os
    import signal
    import time

    pytest.importorskip("rclpy")
    pytest.importorskip("tether_msgs.msg")
    from ros_helpers import REPO, domain_for, group_alive, ros_env, write_scenario

    scenario = write_scenario(tmp_path / "long.yaml", 30000.0, real_time_factor=0.0)
    pid_file, out = tmp_path / "runner.pid", tmp_path / "runs"
    script = (f"{sys.executable} -m tether_sim.cli run {scenario} --out {out} --quiet "
              f"> {tmp_path / 'runner.log'} 2>&1 & echo $! > {pid_file}; wait")
    shell = subprocess.Popen(["bash", "-c", script], cwd=str(REPO),
                             env=ros_env(domain_for(request.node.nodeid)), start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:  # until the sim is stepping
            logs = list(out.glob("*.partial/logs/sim.log"))
            if logs and "step " in logs[0].read_text(errors="replace"):
                break
            time.sleep(0.2)
        else:
            pytest.fail("the run did not start stepping")
        with open(f"/proc/{int(pid_file.read_text())}/status") as f:
            ignored = int(next(line for line in f if line.startswith("SigIgn")).split()[1], 16)
        assert ignored & (1 << (signal.SIGINT - 1)), "the runner does not ignore SIGINT here"
        os.kill(int(pid_file.read_text()), signal.SIGTERM)
        assert shell.wait(60) == 0
    finally:
        if shell.poll() is None or group_alive(shell.pid):
            os.killpg(shell.pid, signal.SIGKILL)
            shell.wait()
    (folder,) = out.glob("*.failed")
    codes = json.loads((folder / "logs" / "exit_codes.json").read_text())
    assert codes == {"recorder": 0, "lyapunov_controller": 0, "sim": 130}, codes
    assert "stopped by SIGTERM (exit 143)" in (folder / "failure.txt").read_text()
    assert (folder / "retrieval.mcap").exists()  # closed, not a .part


def test_sigterm_outside_the_ros_runner_still_fails_the_run_folder(tmp_path):
    """SIGTERM during an in-process run (no ROS runner and its own handler around it): exit
    143 and a `.failed` folder with the reason, not the default action's dead `.partial`
    (found by the fault campaign, T1)."""
    import os
    import signal
    import time

    import yaml

    from ros_helpers import REPO

    data = yaml.safe_load((REPO / "config" / "scenarios" / "retrieval.yaml").read_text())
    data["run"].pop("duration_orbits", None)
    data["run"]["duration_s"] = 2.0e6  # minutes of in-process stepping
    data.pop("expect", None)
    scenario = tmp_path / "long.yaml"
    scenario.write_text(yaml.safe_dump(data))
    out = tmp_path / "runs"
    proc = subprocess.Popen([sys.executable, "-m", "tether_sim.cli", "run", str(scenario),
                             "--inprocess", "--out", str(out)], cwd=str(REPO),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not list(out.glob("*.partial/scenario.yaml")) and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)  # stepping now
        os.kill(proc.pid, signal.SIGTERM)
        output, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 143, output
    (folder,) = out.iterdir()
    assert folder.name.endswith(".failed"), folder
    assert (folder / "failure.txt").read_text().strip() == "stopped by SIGTERM (exit 143)"


@pytest.mark.parametrize("normal_stop, expected", [(True, 0), (False, 143)])
def test_a_stop_wrapped_by_native_code_is_still_a_stop(normal_stop, expected):
    """pybind11 wraps the SystemExit a signal handler raised inside a callback from native code
    in a TypeError (seen with the recorder's SIGTERM): run_main still exits as for the signal."""
    from tether_base.node.runtime import run_main

    def body():
        try:
            raise SystemExit(143)  # what tether_sim.logs' signal close raises for SIGTERM
        except SystemExit as stop:
            raise TypeError("Unable to convert function return value to a Python type!") from stop

    with pytest.raises(SystemExit) as exit_info:
        run_main("probe", body, signal_is_normal_stop=normal_stop)
    assert exit_info.value.code == expected


def test_other_errors_are_still_errors(capfd):
    from tether_base.node.runtime import EXIT_ERROR, run_main

    def body():
        raise TypeError("a real bug")

    with pytest.raises(SystemExit) as exit_info:
        run_main("probe", body, signal_is_normal_stop=True)
    assert exit_info.value.code == EXIT_ERROR
    assert "probe: error: TypeError: a real bug" in capfd.readouterr().err
