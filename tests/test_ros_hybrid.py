"""Hybrid control over ROS 2: sim, lqr_thruster, lqr_offset, hybrid_switch and recorder.

A shortened hybrid retrieval (1150 s: the switch at ~1053 s, l1 < 80 m, and its 60 s blend) in
lock-step equals the in-process run (HybridLqrController) with one state and one command per step
and exactly one switch Event; a threshold off the tether stops the node with exit 1 naming the
parameter; no process outlives its test. Each test uses its own ROS_DOMAIN_ID (180..189) and DDS on
loopback.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import ActuatorCommand  # noqa: F401
except ImportError:  # the interface package is built by scripts/setup.sh
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)

from ros_helpers import (REPO, NodeProcesses, domain_in, group_alive, ros_env,  # noqa: E402
                         run_failure, shortened_scenario)

from tether_sim.analysis import RunData  # noqa: E402
from tether_sim.inprocess import run_inprocess  # noqa: E402
from tether_sim.logs import open_log  # noqa: E402
from tether_sim.ros_runner import run_ros  # noqa: E402
from tether_base.scenario import load_scenario, parse_scenario  # noqa: E402

pytestmark = pytest.mark.ros

HYBRID = REPO / "config" / "scenarios" / "elevator_retrieval_hybrid_1km.yaml"
SWITCH_MODULE = "tether_control.nodes.hybrid_switch"


def domain_for(name: str) -> int:
    """A private ROS_DOMAIN_ID in 180..189 (this file's range)."""
    return domain_in(180, name)


def _short_hybrid(path, duration_s: float = 1150.0, nodes: str | None = None):
    path = shortened_scenario(HYBRID, path, duration_s, drop_expect=True)
    if nodes is not None:
        data = yaml.safe_load(path.read_text())
        data["controller"]["params"]["nodes"] = nodes
        path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# the node files of each layout of controller hybrid (tether_control/nodes/hybrid_switch.py)
LAYOUT_PARAMS = {"chain": {"sim.yaml", "lqr_thruster.yaml", "lqr_offset.yaml", "hybrid_switch.yaml",
                           "recorder.yaml"},
                 "one": {"sim.yaml", "hybrid_controller.yaml", "recorder.yaml"}}


@pytest.mark.parametrize("nodes", ["chain", "one"])
def test_hybrid_lockstep_run_equals_inprocess_run(tmp_path, request, nodes):  # ~35 s, ~15 s
    scenario_path = _short_hybrid(tmp_path / "hybrid_short.yaml", nodes=nodes)
    scenario = load_scenario(scenario_path)
    n = scenario.run.n_steps
    assert n == 1150
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=120, progress=False)
    try:
        controllers = (("hybrid_switch", "lqr_thruster", "lqr_offset") if nodes == "chain"
                       else ("hybrid_controller",))
        assert result.ok, run_failure(result, "sim", *controllers)
        assert result.end_kind == "run_complete" and result.steps == n
        assert {p.name for p in (result.run_dir / "params").iterdir()} == LAYOUT_PARAMS[nodes]
        for node, topic in (("lqr_thruster", "/tether/command/lqr_thruster"),
                            ("lqr_offset", "/tether/command/lqr_offset")):
            if nodes == "chain":
                assert f"[{node}]" in result.log_text(node) and topic in result.log_text(node)
        log = open_log(result.mcap_path)
        states = [m.message for m in log.messages("/tether/state")]
        commands = [m.message for m in log.messages("/tether/command")]
        assert sorted(int(m.step) for m in states) == list(range(n + 1))
        assert sorted(int(m.step) for m in commands) == list(range(n + 1))
        assert {m.controller for m in commands} == {"hybrid_switch"}
        events = [m.message for m in log.messages("/tether/events")]
        kinds = [e.kind for e in events]
        assert kinds.count("run_complete") == 1
        assert "command_timeout" not in kinds and "fallback" not in kinds
        switches = [e for e in events if e.kind == "switch"]
        assert len(switches) == 1 and switches[0].source == "hybrid_switch"

        ref = run_inprocess(scenario)
        ref_switch = [e for e in ref.events if e["kind"] == "switch"]
        assert len(ref_switch) == 1 and int(switches[0].step) == ref_switch[0]["step"]
        assert list(switches[0].value_names) == ["l1_m", "time_s"]
        # the in-process log says the same: source, value names and values
        assert ref_switch[0]["source"] == "hybrid_switch"
        assert ref_switch[0]["value_names"] == ["l1_m", "time_s"]
        assert list(switches[0].values) == ref_switch[0]["values"]
        assert switches[0].values[1] == float(ref_switch[0]["step"]) * scenario.run.control_period_s
        data = RunData.from_log(result.mcap_path)
        ref_q = np.array([s["q"] for s in ref.states])
        assert list(data.step) == list(range(n + 1))
        assert data.q.shape == ref_q.shape == (n + 1, 6)  # offset free: 6 coordinates
        np.testing.assert_allclose(data.q, ref_q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(data.q_dot, np.array([s["q_dot"] for s in ref.states]),
                                   rtol=0, atol=1e-9)
        np.testing.assert_allclose(data.tension_N, np.array([s["tension"] for s in ref.states]),
                                   rtol=0, atol=1e-9)
        by_step = {int(m.step): m for m in commands}
        for c in ref.commands:
            got = by_step[c["step"]]
            assert got.mode == c["mode"] and list(got.channel_names) == list(c["channel_names"])
            np.testing.assert_allclose(np.asarray(got.values), c["values"], rtol=0, atol=1e-9)
            assert list(got.saturated) == list(c["saturated"])
            assert (got.header.stamp.sec, got.header.stamp.nanosec) == (
                c["header"]["stamp"]["sec"], c["header"]["stamp"]["nanosec"])
        assert {m.mode for m in commands} == {"thruster", "blend", "offset"}
        print(f"hybrid lock-step over ROS 2 ({nodes}): {result.steps_per_s:.0f} steps/s")
    finally:
        assert not [k for k, pid in result.pids.items() if group_alive(pid)]


def test_threshold_off_the_tether_is_named(tmp_path, request):
    """The resolver refuses it; a run spec written by hand past the resolver is refused by the
    switch node, naming the parameter that gave the spec and the field."""
    import dataclasses

    from tether_base.errors import ParameterError

    scenario_path = _short_hybrid(tmp_path / "hybrid_short.yaml", nodes="chain")
    spec = load_scenario(scenario_path)
    data = yaml.safe_load(scenario_path.read_text())
    data["controller"]["params"]["threshold_l1_m"] = 2000.0  # the tether is 1 km
    with pytest.raises(ParameterError, match="threshold_l1_m"):
        parse_scenario(yaml.safe_dump(data))
    forged = dataclasses.replace(spec, controller_params={**spec.controller_params,
                                                          "threshold_l1_m": 2000.0})
    spec_file = forged.write(tmp_path / "run_spec.json")
    with NodeProcesses(ros_env(domain_for(request.node.nodeid)), tmp_path / "logs") as procs:
        procs.start("switch", SWITCH_MODULE, "-p", f"run_spec:={spec_file}")
        assert procs.wait("switch", 60) == 2  # a bad parameter: the node could not start
        log = procs.log("switch")
    assert "parameter 'run_spec'" in log and "threshold_l1_m" in log, log


def test_launcher_and_command_decoder():
    from rclpy.serialization import serialize_message

    from tether_msgs_py.cdr import decode_command

    path = REPO / "ros" / "bin" / "tether_control" / "hybrid_switch"
    # the launcher runs the project's interpreter on its module (tests/test_installed_executables.py
    # starts the installed copies from a clean environment)
    assert os.access(path, os.X_OK) and "tether_control.nodes.hybrid_switch" in path.read_text()
    msg = ActuatorCommand(step=7, run_id="r7", controller="lqr_offset", mode="offset_thruster",
                          channel_names=["a", "b", "c"], values=[1.5, -2.0, 0.25],
                          saturated=[False, True, False])
    decoded = decode_command(serialize_message(msg), with_saturated=True)
    assert decoded == (7, "r7", ["a", "b", "c"], (1.5, -2.0, 0.25), (False, True, False))
