"""platform3d's output-feedback chain over ROS 2: the sim's /tether/measurement, the estimator
node's /tether/estimate and the LQR node on it give the in-process run's numbers, in both node
layouts (the estimator as its own node, and estimator and LQR in one node)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from tether_sim.inprocess import run_inprocess
from tether_base.scenario import parse_scenario

pytestmark = pytest.mark.ros
SCENARIO = (Path(__file__).resolve().parents[1] / "config" / "scenarios"
            / "platform_transient_estimator.yaml")
N_STEPS = 300


@pytest.mark.parametrize("nodes", ["separate", "one"])
def test_estimator_chain_over_ros_equals_in_process(nodes, tmp_path, request):
    pytest.importorskip("rclpy")
    from ros_helpers import domain_for

    from tether_sim.analysis import RunData
    from tether_sim.logs import open_log
    from tether_sim.ros_runner import run_ros
    from tether_msgs_py.topics import ESTIMATE_TOPIC, MEASUREMENT_TOPIC

    data = yaml.safe_load(SCENARIO.read_text())
    data["run"]["duration_s"] = 10.0 * N_STEPS
    data["controller"]["params"]["nodes"] = nodes
    data["measurement"]["noise_std"] = {"l": 0.05, "theta": 1.0e-4}  # seeded: same on both paths
    path = tmp_path / "platform.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_ros(path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=150, progress=False)
    names = ("estimator", "platform_lqr") if nodes == "separate" else ("platform_lqr",)
    assert result.ok, (result.exit_codes, result.end_detail,
                       *(result.log_text(n)[-1500:] for n in names), result.log_text("sim")[-1500:])
    assert result.steps == N_STEPS
    reference = run_inprocess(parse_scenario(path.read_text()))
    log = RunData.from_log(result.mcap_path)
    # 1e-9, as tests/test_ros_lqr.py: the designs' LAPACK calls in this (test) process and in
    # the single-threaded nodes agree to round-off only; measured in a fresh clone, the states
    # differed by up to 4.2e-10 m (l ~ 105 m) after 300 steps, identically in both layouts
    np.testing.assert_allclose(log.q, [s["q"] for s in reference.states], rtol=0, atol=1e-9)
    np.testing.assert_allclose(log.command_values, [c["values"] for c in reference.commands],
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(log.estimate_q, [e["q"] for e in reference.estimates],
                               rtol=0, atol=1e-9)
    counts = {t: 0 for t in (MEASUREMENT_TOPIC, ESTIMATE_TOPIC)}
    for topic, _, msg in open_log(result.mcap_path).messages(topics=list(counts)):
        counts[topic] += 1
        if topic == MEASUREMENT_TOPIC:
            assert list(msg.coordinate_names) == ["l", "theta", "phi", "psi"]
    assert counts == {MEASUREMENT_TOPIC: N_STEPS + 1, ESTIMATE_TOPIC: N_STEPS + 1}
