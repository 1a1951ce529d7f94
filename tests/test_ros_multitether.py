"""multitether's prescribed radial scan over ROS 2 (sim, the prescribed_motion controller in
the generic scenario_controller node, recorder: separate processes, lock-step) gives the
in-process run's states and commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from tether_sim.inprocess import run_inprocess
from tether_base.scenario import parse_scenario

pytestmark = pytest.mark.ros
SCENARIO = (Path(__file__).resolve().parents[1] / "config" / "scenarios"
            / "multitether_radial_scan.yaml")
N_STEPS = 60


def test_prescribed_scan_over_ros_equals_in_process(tmp_path, request):
    pytest.importorskip("rclpy")
    from ros_helpers import domain_in

    from tether_sim.analysis import RunData
    from tether_sim.ros_runner import run_ros

    data = yaml.safe_load(SCENARIO.read_text())
    data["run"]["duration_s"] = 1.0 * N_STEPS
    data.pop("expect")  # the scan's bound is for the whole 600 s
    path = tmp_path / "scan.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    # a private domain in 60..79 (the range this test was written to use)
    result = run_ros(path, tmp_path / "run", domain_id=domain_in(60, request.node.nodeid, 20),
                     timeout_s=150, progress=False)
    assert result.ok, (result.exit_codes, result.end_detail,
                       result.log_text("prescribed_motion")[-1500:], result.log_text("sim")[-1500:])
    assert result.steps == N_STEPS
    reference = run_inprocess(parse_scenario(path.read_text()))
    log = RunData.from_log(result.mcap_path)
    assert log.controllers == ("prescribed_motion",)
    # float64 through CDR unchanged and the same compiled kernels: equal to round-off
    np.testing.assert_allclose(log.q, [s["q"] for s in reference.states], rtol=0, atol=1e-9)
    np.testing.assert_allclose(log.command_values, [c["values"] for c in reference.commands],
                               rtol=0, atol=1e-9)
    # the scan is followed: the tethers' lengths within 1 cm of l(t) = 110 - 10 cos(2 pi t/600)
    target = 110.0 - 10.0 * np.cos(2 * np.pi * log.time_s / 600.0)
    assert np.max(np.abs(log.length_m - target[:, None])) < 0.01
