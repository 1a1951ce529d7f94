"""tether_base/node/hot_loop.py: the version check that guards rclpy's internals, and the public
executor fallback, forced, carrying a whole lock-step run (sim, controller and recorder
processes; private ROS_DOMAIN_ID, DDS on loopback, every process stopped by the runner)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import TetherState  # noqa: F401
except ImportError:
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)

from ros_helpers import domain_for, group_alive, read_log, write_scenario  # noqa: E402

from tether_base.node import hot_loop  # noqa: E402

pytestmark = pytest.mark.ros


def test_version_check(monkeypatch):
    version = hot_loop.rclpy_version()
    xml = Path(sys.prefix) / "share" / "rclpy" / "package.xml"
    if xml.is_file():  # the wheel's metadata and rclpy's manifest agree
        assert f"<version>{version}</version>" in xml.read_text()
    checked = version.split(".")[0] == str(hot_loop.CHECKED_RCLPY_MAJOR)
    assert hot_loop.internals_usable()[0] is checked
    monkeypatch.setattr(hot_loop, "rclpy_version", lambda: "10.0.0")
    ok, why = hot_loop.internals_usable()
    assert not ok and "10.0.0" in why
    monkeypatch.setattr(hot_loop, "rclpy_version", lambda: None)
    assert hot_loop.internals_usable() == (False, "rclpy version unknown")
    monkeypatch.undo()
    monkeypatch.setenv(hot_loop.FORCE_ENV, "executor")
    assert hot_loop.internals_usable()[0] is False


def test_forced_executor_fallback_runs_a_lockstep_run(tmp_path, request, monkeypatch):
    from tether_sim.inprocess import run_inprocess
    from tether_sim.ros_runner import run_ros
    from tether_base.scenario import load_scenario

    monkeypatch.setenv(hot_loop.FORCE_ENV, "executor")  # the node processes inherit it
    scenario_path = write_scenario(tmp_path / "short.yaml", 150.0)
    scenario = load_scenario(scenario_path)
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=120, progress=False)
    try:
        assert result.ok, (result.exit_codes, result.log_text("sim")[-2000:])
        for node in ("sim", "recorder"):
            assert re.search(r"hot loop through the rclpy executor \(TETHERSIM_HOT_LOOP=executor\)",
                             result.log_text(node)), result.log_text(node)[-1000:]
        n = scenario.run.n_steps
        assert result.end_kind == "run_complete" and result.steps == n
        log = read_log(result.mcap_path)
        got = {int(m.step): m for m in log["/tether/state"]}
        assert sorted(got) == list(range(n + 1))
        assert sorted(int(m.step) for m in log["/tether/command"]) == list(range(n + 1))
        kinds = [e.kind for e in log["/tether/events"]]
        assert "command_timeout" not in kinds and "fallback" not in kinds
        for ref in run_inprocess(scenario).states:  # the same run as without the fallback
            np.testing.assert_allclose(np.asarray(got[ref["step"]].q), ref["q"], rtol=0, atol=1e-9)
    finally:
        assert not [name for name, pid in result.pids.items() if group_alive(pid)]
