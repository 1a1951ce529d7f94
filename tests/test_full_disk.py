"""A full disk during a run (issue 9, defect 10): the OS error is shown and filed.

A 200 KiB tmpfs holds the run folder; the recorder's log outgrows it within a second. The
run must fail (exit 1, `.failed`), the terminal and the folder's failure.txt / metrics.json
must carry "No space left on device" (the runner learns it from the recorder's node_error
Event: the recorder's own log is on the full disk), and no process may be left.
Needs `mount -t tmpfs` (root); skipped where that is not allowed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("tether_msgs.msg")

from ros_helpers import REPO, domain_for, group_alive, ros_env, write_scenario  # noqa: E402
from small_disk import small_tmpfs  # noqa: E402


@pytest.fixture
def small_disk(tmp_path):
    with small_tmpfs(tmp_path / "small", 200) as mount:
        yield mount


def test_a_full_disk_fails_the_run_with_the_os_error_in_the_terminal_and_the_folder(
        small_disk, tmp_path, request):
    scenario = write_scenario(tmp_path / "long.yaml", 4000.0)  # about 2.5 MB of log
    env = ros_env(domain_for(request.node.nodeid))
    proc = subprocess.Popen([sys.executable, "-m", "tether_sim.cli", "run", str(scenario),
                             "--out", str(small_disk), "--quiet"], cwd=str(REPO), env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 9)
            proc.wait()
    assert proc.returncode == 1, out
    assert "No space left on device" in out, out
    assert "Traceback" not in out, out
    folders = list(small_disk.iterdir())
    assert len(folders) == 1 and folders[0].name.endswith(".failed"), folders
    folder = folders[0]
    assert "No space left on device" in (folder / "failure.txt").read_text()
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["failed"] is True and "No space left on device" in metrics["reason"]
    assert not (folder / ".reserve").exists()
    nodes = json.loads((folder / "runner.pid").read_text())["nodes"]
    assert set(nodes) == {"recorder", "lyapunov_controller", "sim"}
    assert not [n for n, pid in nodes.items() if group_alive(pid)]
