"""The pumping cycle over ROS 2: the sim node and the generic scenario_controller node (which
builds the pumping controller from the scenario file) give the in-process run's states,
commands and stage events, through a retrieval, a slew and the start of a deployment."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from tether_sim.inprocess import run_inprocess
from tether_base.scenario import parse_scenario

pytestmark = pytest.mark.ros
SCENARIO = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "pumping_mission.yaml"
N_STEPS = 330  # the retrieval ends near step 252, the slew lasts 60 steps


def test_pumping_cycle_over_ros_equals_in_process(tmp_path, request):
    pytest.importorskip("rclpy")
    from ros_helpers import domain_for

    from tether_sim.analysis import RunData
    from tether_sim.ros_runner import run_ros

    data = yaml.safe_load(SCENARIO.read_text())
    data["run"]["duration_s"] = 10.0 * N_STEPS
    path = tmp_path / "pumping.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_ros(path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=150, progress=False)
    assert result.ok, (result.exit_codes, result.end_detail, result.log_text("pumping")[-1500:],
                       result.log_text("sim")[-1500:])
    assert result.steps == N_STEPS
    reference = run_inprocess(parse_scenario(path.read_text()))
    log = RunData.from_log(result.mcap_path)
    # the same pure components on both paths, one process each: equal to round-off
    np.testing.assert_allclose(log.q, [s["q"] for s in reference.states], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(log.command_values, [c["values"] for c in reference.commands],
                               rtol=1e-12, atol=1e-6)
    assert log.command_modes == [c["mode"] for c in reference.commands]
    assert {"retrieval", "slew", "deployment"} <= set(log.command_modes)
    stages = [e["detail"] for e in log.events if e["kind"] == "stage"]
    assert stages == [e["detail"] for e in reference.events if e["kind"] == "stage"]
    assert len(stages) == 3
