"""The elevator LQR over ROS 2: sim, lqr_controller and recorder as separate processes.

A short lock-step run of the Fig. 4 stationkeeping scenario equals the in-process run and
holds one state and one command per step; the node's parameter errors name the parameter;
no process outlives its test. Each test uses its own ROS_DOMAIN_ID and DDS on loopback.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import TetherState  # noqa: F401
except ImportError:  # the interface package is built by scripts/setup.sh
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)

from ros_helpers import (REPO, NodeProcesses, domain_in, group_alive, ros_env, run_failure,  # noqa: E402
                         shortened_scenario)

from tether_sim.core.plant import build_plant
from tether_sim.analysis import RunData  # noqa: E402
from tether_sim.inprocess import run_inprocess  # noqa: E402
from tether_sim.logs import open_log  # noqa: E402
from tether_sim.ros_runner import run_ros  # noqa: E402
from tether_base.scenario import load_scenario  # noqa: E402

pytestmark = pytest.mark.ros

ELEVATOR = REPO / "config" / "scenarios" / "elevator_stationkeeping_thruster_5km.yaml"
# offset free, offset-thruster set, sampled-data design: the node must get sample_period_s too
ELEVATOR_OFFSET = REPO / "config" / "scenarios" / "elevator_stationkeeping_offset_5km.yaml"
LQR_MODULE = "tether_control.nodes.lqr_controller"


def domain_for(name: str) -> int:
    """A private ROS_DOMAIN_ID in 170..179 (this file's range)."""
    return domain_in(170, name)


def _short_elevator(path, duration_s: float = 300.0, source=ELEVATOR):
    return shortened_scenario(source, path, duration_s, drop_expect=False)


@pytest.mark.parametrize("source", [ELEVATOR, ELEVATOR_OFFSET], ids=["thruster", "offset_sampled"])
def test_elevator_lockstep_run_equals_inprocess_run(tmp_path, request, source):
    scenario_path = _short_elevator(tmp_path / "elevator_short.yaml", source=source)
    scenario = load_scenario(scenario_path)
    n = scenario.run.n_steps
    assert n == 30
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=90, progress=False)
    try:
        assert result.ok, run_failure(result, "sim", "lqr_controller")
        assert result.end_kind == "run_complete" and result.steps == n
        assert {p.name for p in (result.run_dir / "params").iterdir()} == {
            "sim.yaml", "lqr_controller.yaml", "recorder.yaml"}
        log = open_log(result.mcap_path)
        states = [m.message for m in log.messages("/tether/state")]
        commands = [m.message for m in log.messages("/tether/command")]
        assert sorted(int(m.step) for m in states) == list(range(n + 1))
        assert sorted(int(m.step) for m in commands) == list(range(n + 1))
        assert {m.controller for m in commands} == {"lqr"}
        kinds = [m.message.kind for m in log.messages("/tether/events")]
        assert kinds.count("run_complete") == 1
        assert "command_timeout" not in kinds and "fallback" not in kinds

        ref = run_inprocess(scenario)
        data = RunData.from_log(result.mcap_path)
        ref_q = np.array([s["q"] for s in ref.states])
        ref_qd = np.array([s["q_dot"] for s in ref.states])
        ref_t = np.array([s["tension"] for s in ref.states])
        assert list(data.step) == list(range(n + 1))
        n_q = 5 + scenario.build_model().offset_free
        assert data.q.shape == ref_q.shape == (n + 1, n_q)
        np.testing.assert_allclose(data.q, ref_q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(data.q_dot, ref_qd, rtol=0, atol=1e-9)
        np.testing.assert_allclose(data.tension_N, ref_t, rtol=0, atol=1e-9)
        by_step = {int(m.step): m for m in commands}
        for c in ref.commands:
            got = by_step[c["step"]]
            assert list(got.channel_names) == list(c["channel_names"])
            np.testing.assert_allclose(np.asarray(got.values), c["values"], rtol=0, atol=1e-9)
            assert (got.header.stamp.sec, got.header.stamp.nanosec) == (
                c["header"]["stamp"]["sec"], c["header"]["stamp"]["nanosec"])
        assert np.any(np.abs(ref_q[:, :3]) > 0) and np.any(ref.commands[0]["values"])
        print(f"elevator lock-step over ROS 2: {result.steps_per_s:.0f} steps/s")
    finally:
        assert not [k for k, pid in result.pids.items() if group_alive(pid)]


def test_lqr_node_without_scenario_file_names_the_parameter(tmp_path, request):
    path = REPO / "ros" / "bin" / "tether_control" / "lqr_controller"
    assert os.access(path, os.X_OK) and LQR_MODULE in path.read_text()  # its launcher
    env = ros_env(domain_for(request.node.nodeid))
    proc = subprocess.Popen([sys.executable, "-m", LQR_MODULE], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 9)
            proc.wait()
    assert proc.returncode == 2 and "parameter 'scenario_file'" in stderr, stderr
    assert not group_alive(proc.pid)


@pytest.mark.parametrize("override, needle", [
    ({"stage": "bogus"}, "parameter 'stage'"),
    ({"scenario_file": str(REPO / "config" / "scenarios" / "retrieval.yaml")},
     "parameter 'scenario_file'"),
])
def test_lqr_node_bad_parameter_is_named(tmp_path, request, override, needle):
    params = {"scenario_file": str(ELEVATOR), **override}
    pf = tmp_path / "lqr.yaml"
    pf.write_text(yaml.safe_dump({"lqr_controller": {"ros__parameters": params}}))
    with NodeProcesses(ros_env(domain_for(request.node.nodeid)), tmp_path / "logs") as procs:
        procs.start("lqr", LQR_MODULE, "--params-file", str(pf))
        assert procs.wait("lqr", 60) == 2  # a bad parameter: the node could not start
        assert needle in procs.log("lqr"), procs.log("lqr")


def test_cdr_codec_handles_the_elevator_messages():
    """5 coordinates, 2 tethers, 4 outputs and a 4-channel command, both directions."""
    from rclpy.serialization import deserialize_message, serialize_message
    from tether_msgs.msg import ActuatorCommand

    from tether_msgs_py import cdr
    from tether_msgs_py.convert import command_to_msg, state_to_msg, time_to_ns

    scenario = load_scenario(ELEVATOR)
    model = scenario.build_model()
    plant, ctl = build_plant(scenario, model), scenario.build_controller(model)
    s = plant.snapshot()
    plant.advance(ctl.command_at(s.q, s.q_dot, s.output("orbit_rate_rad_s"),
                                 time_s=s.time_s).values)
    s = plant.snapshot()
    assert (len(s.q), len(s.tether_names)) == (5, 2)
    sec, nsec = divmod(time_to_ns(s.time_s), 1_000_000_000)
    mine = deserialize_message(cdr.StateEncoder(s).encode(s, sec, nsec), TetherState)
    ref = state_to_msg(s)
    for name in TetherState.get_fields_and_field_types():
        a, b = getattr(mine, name), getattr(ref, name)
        if name == "header":
            assert ((a.stamp.sec, a.stamp.nanosec, a.frame_id)
                    == (b.stamp.sec, b.stamp.nanosec, b.frame_id))
        else:
            assert (list(a) == list(b)) if not isinstance(a, (str, int, float)) else a == b, name
    got = cdr.decode_state_inputs(serialize_message(ref))
    assert got == (sec, nsec, s.step, s.run_id, tuple(s.q.tolist()), tuple(s.q_dot.tolist()),
                   list(s.output_names), tuple(s.outputs.tolist()))
    cmd = ctl.command_at(s.q, s.q_dot, s.output("orbit_rate_rad_s"), time_s=s.time_s)
    assert len(cmd.channel_names) == 4
    refc = command_to_msg(s.step, s.time_s, "lqr", cmd)
    m = deserialize_message(cdr.CommandEncoder("lqr", cmd.channel_names).encode(
        sec, nsec, s.step, cmd.mode, cmd.values, cmd.saturated), ActuatorCommand)
    for name in ("step", "controller", "mode"):
        assert getattr(m, name) == getattr(refc, name)
    for name in ("channel_names", "values", "saturated"):
        assert list(getattr(m, name)) == list(getattr(refc, name)), name
    assert cdr.decode_command(serialize_message(refc)) == (s.step, "", list(refc.channel_names),
                                                          tuple(refc.values))


def test_runner_params_for_lqr_build_the_scenario_controller(tmp_path):
    """The params file the runner writes names the run spec; the node's LQR is built from
    the spec exactly as in process (no law value travels as a node parameter)."""
    from tether_base.run_spec import RunSpec
    from tether_control.nodes.scenario_controller import load_controller
    from tether_sim.ros_runner import node_parameters

    data = yaml.safe_load(ELEVATOR.read_text())
    data["controller"]["params"].update(degree_of_stability=3.0, thrust_max_N=500.0,
                                        every_n_steps=3)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    scenario = load_scenario(path)
    spec_file = scenario.write(tmp_path / "run_spec.json")
    params = node_parameters(scenario, str(spec_file), str(tmp_path / "x.mcap"))
    p = params["lqr_controller"]
    assert scenario.wiring.command_node == "lqr_controller"
    assert "lqr_controller" in scenario.wiring.state_subscribers
    assert p == {"use_sim_time": True, "run_spec": str(spec_file), "run_id": scenario.run_id,
                 "controller_name": "lqr"}
    model = scenario.build_model()
    node_ctl, _, _ = load_controller("lqr_controller", RunSpec.read(p["run_spec"]))
    assert node_ctl.params == scenario.build_controller(model).params
    assert node_ctl.params.degree_of_stability == 3.0 and node_ctl.params.every_n_steps == 3
