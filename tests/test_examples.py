"""The examples of examples/: a user's own controller, over ROS 2 and in process.

- In process, the PD tension law runs through its plug (named by import path in the scenario).
- Over ROS 2, the same law in a plain rclpy node (examples/pd_tension_controller.py, started by
  the test as a user would) closes the loop as controller `external`; every state k+1 is the
  integration of the logged state k under the logged command k, and the run equals the
  in-process one.
- A scenario without a controller says so when a command arrives, instead of running open loop
  silently.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario, parse_scenario, with_external_controller

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
PEERS = REPO / "tests" / "peers"
RETRIEVAL = REPO / "config" / "scenarios" / "retrieval.yaml"
DURATION_S = 400.0


def _short_retrieval(controller: dict | None) -> str:
    data = yaml.safe_load(RETRIEVAL.read_text())
    data["run"].pop("duration_orbits", None)
    data["run"]["duration_s"] = DURATION_S
    if controller is None:
        data.pop("controller")
        data.pop("expect")  # they describe the controlled retrieval
    else:
        data["controller"] = controller
    return yaml.safe_dump(data, sort_keys=False)


@pytest.fixture
def examples_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.setenv("PYTHONPATH", str(EXAMPLES))  # for the nodes the runner starts
    yield
    for name in ("pd_tension_plug", "pd_tension_controller"):
        sys.modules.pop(name, None)


def test_pd_law_in_process_retrieves_toward_its_target(examples_on_path):
    from pd_tension_controller import KD, KP, MASS_KG, TARGET_M

    scenario = parse_scenario(_short_retrieval({"name": "pd_tension_plug:CONTROLLER"}))
    record = run_inprocess(scenario)
    r = np.array([s["q"][2] for s in record.states])
    r_dot = np.array([s["q_dot"][2] for s in record.states])
    tension = np.array([c["values"][0] for c in record.commands])
    assert {c["controller"] for c in record.commands} == {"pd_tension"}
    assert np.all(tension >= 0.0)
    # the first command is the law at the initial state (closed form, at rest: r_dot = 0)
    n = scenario.build_model().params.orbit.mean_motion_rad_s
    r0 = r[0]
    assert tension[0] == pytest.approx(MASS_KG * n * n * (3 * r0 + KP * (r0 - TARGET_M)), rel=1e-12)
    # the spring pulls the subsatellite in: the separation falls and its rate is negative
    assert r[-1] < r0 and r_dot[-1] < 0.0 and KD > 0


@pytest.mark.ros
def test_example_node_closes_the_loop_as_an_external_controller(examples_on_path, tmp_path,
                                                                request):
    pytest.importorskip("rclpy")
    from ros_helpers import group_alive

    from tether_sim.analysis import RunData
    from tether_sim.cli import analyze_log
    from tether_sim.core.plant import Plant

    scenario, result, _ = _run_with_peer(tmp_path, request, EXAMPLES / "pd_tension_controller.py")
    assert set(result.exit_codes) == {"sim", "recorder"}  # the runner started no controller
    n_steps = int(DURATION_S / scenario.run.control_period_s)
    assert (result.end_kind, result.steps) == ("run_complete", n_steps)
    data = RunData.from_log(result.mcap_path)
    assert data.controllers == ("pd_tension",)
    assert data.input_names == ("tension_N", "thrust_out_of_plane_N")
    assert list(data.command_step) == list(range(n_steps + 1))

    # state k+1 is state k integrated one period under command k (the sim's own plant)
    model = scenario.build_model()
    anomaly = _true_anomalies(result.mcap_path)
    for k in (0, 1, 57, n_steps - 1):
        x_k = np.concatenate([data.q[k], data.q_dot[k], [anomaly[k]]])  # theta, phi, r, rates, f
        plant = Plant(model, x_k, scenario.run.control_period_s, scenario.run.integrator,
                      t0=float(data.time_s[k]))
        plant.advance(data.command_values[k])
        np.testing.assert_allclose(plant.x[:3], data.q[k + 1], rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(plant.x[3:6], data.q_dot[k + 1], rtol=1e-12, atol=1e-12)

    # the same law in process, through its plug: the same numbers
    reference = run_inprocess(parse_scenario(
        _short_retrieval({"name": "pd_tension_plug:CONTROLLER"})))
    np.testing.assert_allclose(data.q, [s["q"] for s in reference.states], rtol=0, atol=1e-9)
    np.testing.assert_allclose(data.command_values, [c["values"] for c in reference.commands],
                               rtol=0, atol=1e-9)
    # the retrieval scenario's numbers belong to its Lyapunov controller: not graded here
    rows = analyze_log(result.mcap_path, tmp_path / "analysis")["expectations"]
    own = [r for r in rows if r["metric"] != "min_tension_N"]
    assert own and all(r["ok"] is None and "lyapunov" in r["not_applicable"] for r in own)
    # but a requirement on any controller (`controller: any`: a tether cannot push) is graded
    (tension,) = [r for r in rows if r["metric"] == "min_tension_N"]
    assert tension["ok"] is True and "not_applicable" not in tension
    assert not [n for n, pid in result.pids.items() if group_alive(pid)]


def _short_pd_retrieval():
    """The short retrieval, controlled by an external node named `pd_controller`."""
    return with_external_controller(
        parse_scenario(_short_retrieval(base_controller(load_scenario(RETRIEVAL)))),
        "pd_controller")


def _run_with_peer(tmp_path, request, script: Path, scenario=None):
    """`scenario` (default: _short_pd_retrieval) over ROS 2, controlled by the node that the
    Python script `script` starts; (the scenario, the run's result, the script's output), the
    run checked ok."""
    pytest.importorskip("rclpy")
    from ros_helpers import NodeProcesses, domain_for, ros_env

    from tether_sim.ros_runner import run_ros

    domain = domain_for(request.node.nodeid)
    scenario = scenario or _short_pd_retrieval()
    path = tmp_path / "scenario.yaml"
    path.write_text(scenario.source_yaml)
    with NodeProcesses(ros_env(domain), tmp_path / "user") as procs:
        procs.start_command("peer", [sys.executable, str(script)])
        result = run_ros(path, tmp_path / "run", domain_id=domain, timeout_s=120, progress=False)
        peer_log = procs.log("peer")
    assert result.ok, (result.problems, result.log_text("sim")[-1500:], peer_log[-1500:])
    return scenario, result, peer_log


@pytest.mark.ros
def test_a_controller_answering_twice_is_paired_with_the_answer_the_sim_integrated(
        examples_on_path, tmp_path, request):
    """Issue 19: with two answers per step (the second with half the tension) the sim
    integrated the first, but the DataFrame and `export` paired every row with the second
    (cmd_tension_N 139 N where 278 N was applied)."""
    from tether_sim.analysis import RunData

    scenario, result, _ = _run_with_peer(tmp_path, request, PEERS / "double_answer_controller.py")
    n_steps = int(DURATION_S / scenario.run.control_period_s)
    data = RunData.from_log(result.mcap_path)
    frame = data.to_dataframe()
    assert len(frame) == n_steps + 1 and (frame["answers"] == 2).all()
    assert (frame["mode"] == "retrieve").all()  # the first answer, never "second_answer"
    integrated = frame.iloc[:-1]
    np.testing.assert_array_equal(integrated["cmd_tension_N"], integrated["applied_tension_N"])
    assert integrated["applied_tension_N"].abs().max() > 0
    # and the sim counted every second answer as stale (the last one may come after its end)
    end = next(e for e in data.events if e["kind"] == "run_complete")
    stale = dict(zip(end["value_names"], end["values"]))["stale_commands"]
    assert n_steps <= stale <= n_steps + 1
    # the answering node, named from the graph: both answers of every state came from it
    from tether_sim.analysis.outcome import run_outcome

    answered = run_outcome(data.events)["answered_by"]
    assert list(answered) == ["pd_controller"] and 2 * n_steps <= answered["pd_controller"]


@pytest.mark.ros
def test_wrong_channels_a_short_array_and_another_node_s_commands_are_counted_and_recorded(
        examples_on_path, tmp_path, request):
    """Issue 19: commands with wrong channel names ran the run on fallbacks with exit 0 and no
    count; one with the wrong array length made the log unreadable (`ValueError: setting an
    array element with a sequence`); the recorder kept only the controller's commands and no
    publisher. Here the controller sends wrong channels at step 5 and one value too few at
    step 8, and a second node (rogue_commander) sends every step a command with the run's id
    first: the run is degraded with exactly those 2 fallback steps, the log reads, every
    command is in it with its publisher, and each row shows the controller's command."""
    from tether_sim.analysis import RunData
    from tether_sim.cli import analyze_log
    from tether_sim.core.command_admission import UNEXPECTED_PUBLISHER

    scenario, result, _ = _run_with_peer(tmp_path, request, PEERS / "bad_command_controller.py")
    n_steps = int(DURATION_S / scenario.run.control_period_s)
    outcome = analyze_log(result.mcap_path, tmp_path / "analysis")["outcome"]
    assert outcome["outcome"] == "degraded" and outcome["fallback_steps"] == 2, outcome
    assert outcome["answered_by"] == {"pd_controller": n_steps + 1}
    rogue_dropped = outcome["dropped_commands"][f"{UNEXPECTED_PUBLISHER}s"]
    assert n_steps <= rogue_dropped <= n_steps + 1  # the last may come after the sim's end

    data = RunData.from_log(result.mcap_path)  # readable, the two malformed ones counted
    assert data.malformed_commands == 2 and data.integrated_node == "pd_controller"
    assert data.logged_commands_by_node["pd_controller"] == n_steps + 1
    assert data.logged_commands_by_node["rogue_commander"] == rogue_dropped
    frame = data.to_dataframe().set_index("step")
    answers = frame["answers"].iloc[:-1]
    assert answers.drop([5, 8]).eq(2).all()  # the rogue's and the controller's
    assert answers[[5, 8]].eq(1).all()  # the malformed one is counted apart, not shown
    shown = frame.drop([5, 8])
    assert (shown["command_node"] == "pd_controller").all() and (shown["mode"] == "retrieve").all()
    # the malformed steps show no command (the rogue's is not the step's) and their fallback
    assert frame.loc[[5, 8], "cmd_tension_N"].isna().all()
    assert frame.loc[5, "applied_tension_N"] == frame.loc[4, "applied_tension_N"]  # hold_last
    integrated = shown.iloc[:-1]
    np.testing.assert_array_equal(integrated["cmd_tension_N"], integrated["applied_tension_N"])
    kinds = [e["kind"] for e in data.events]
    assert kinds.count("bad_command") == 2 and UNEXPECTED_PUBLISHER in kinds


@pytest.mark.ros
def test_a_platform3d_controller_from_the_docs_takes_its_operating_point_from_the_wire(
        examples_on_path, tmp_path, request):
    """Issue 19: a user's node had to hard-code theta_eq and T_eq of platform3d. The example
    (docs/protocol.md, "ModelDescription") reads them from /tether/model and closes the loop:
    every state answered, and the first command is the PD law about the stationkeeping
    equilibrium the model computes (tether_sim.models.platform3d.model)."""
    import platform3d_pd_controller as pd
    from tether_sim.analysis import RunData

    data = yaml.safe_load((REPO / "config" / "scenarios" / "platform_transient_lqr.yaml")
                          .read_text())
    data["run"]["duration_s"] = 2000.0
    data.pop("expect", None)
    scenario, result, user_log = _run_with_peer(
        tmp_path, request, EXAMPLES / "platform3d_pd_controller.py",
        with_external_controller(parse_scenario(yaml.safe_dump(data)), "platform_pd"))
    run = RunData.from_log(result.mcap_path)
    n_states = int(2000.0 / scenario.run.control_period_s) + 1
    assert list(run.command_step) == list(range(n_states)), user_log[-1500:]
    assert "holding stationkeeping equilibrium" in user_log
    # every pitch command is the law about theta_eq (-0.037 rad): had the node held theta = 0
    # the unclipped ones would be off by KP * 0.037 = 22 N m
    e = scenario.build_model().equilibrium
    raw = (-pd.KP_N_M_PER_RAD * (run.coordinate("theta") - e.theta_rad)
           - pd.KD_N_M_S_PER_RAD * run.rate("theta"))
    expected = np.clip(raw, -20.0, 20.0)  # torque_max_Nm (docs/protocol.md)
    np.testing.assert_allclose(run.channel("torque_pitch_Nm"), expected, rtol=1e-12, atol=1e-12)
    assert (np.abs(raw) < 20.0).sum() > n_states / 2  # most of them unclipped: the test bites
    assert (run.channel("tension_modulation_N") == 0.0).all()


@pytest.mark.ros
def test_commands_to_a_scenario_without_controller_are_reported(examples_on_path, tmp_path,
                                                                request):
    pytest.importorskip("rclpy")
    from ros_helpers import NodeProcesses, domain_for, ros_env

    from tether_sim.analysis import RunData
    from tether_sim.ros_runner import run_ros

    domain = domain_for(request.node.nodeid)
    path = tmp_path / "open_loop.yaml"
    data = yaml.safe_load(_short_retrieval(None))
    # paced (400 s of sim time in about 4 s), so the user's node is matched and answering
    # while the run goes on, even on a loaded machine (uncontrolled, the sim waits for nobody)
    data["run"].update(mode="free_run", real_time_factor=100.0)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with NodeProcesses(ros_env(domain), tmp_path / "user") as procs:
        procs.start_command("pd_controller_user",
                            [sys.executable, str(EXAMPLES / "pd_tension_controller.py")])
        time.sleep(2.0)  # let the user's node come up
        result = run_ros(path, tmp_path / "run", domain_id=domain, timeout_s=120, progress=False)
    assert result.ok, (result.exit_codes, result.log_text("sim")[-1500:])
    data = RunData.from_log(result.mcap_path)
    kinds = [e["kind"] for e in data.events]
    assert kinds.count("ignored_command") == 1, kinds  # said once, not per command
    assert "warning: a command arrived but the scenario has no controller" in result.log_text("sim")
    assert np.all(data.tension_N == 0.0)  # tension mode, zero input: nothing was integrated


def base_controller(scenario) -> dict:
    """The scenario's own controller section (the one --controller-node replaces)."""
    return {"name": scenario.controller_name, "params": dict(scenario.controller_params)}


def _true_anomalies(mcap_path) -> dict[int, float]:
    from tether_sim.logs import open_log

    return {int(m.message.step): float(m.message.true_anomaly)
            for m in open_log(mcap_path).messages("/tether/state")}


def test_analyze_script_runs_on_an_in_process_log(examples_on_path, tmp_path):
    pytest.importorskip("pandas")
    from tether_sim.recording import write_record_log

    scenario = parse_scenario(_short_retrieval({"name": "pd_tension_plug:CONTROLLER"}))
    log = tmp_path / "pd.mcap"
    write_record_log(run_inprocess(scenario), scenario, log)
    env = {**os.environ, "PYTHONPATH": str(REPO)}  # this source tree, not the installed copy
    out = subprocess.run([sys.executable, str(EXAMPLES / "analyze_run.py"), str(log)],
                         capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "controlled by pd_tension" in out.stdout
    assert (tmp_path / "pd.mcap.r.png").exists()


def test_protocol_page_lists_the_channels_of_every_model():
    """docs/protocol.md is the contract a user's node is written from: every model's input
    channels (and outputs) must be on it, for each reel mode."""
    from tether_base.registry import build_model
    from tether_sim.models import MODELS

    page = (REPO / "docs" / "protocol.md").read_text()
    models = [build_model("dumbbell3d", {"reel_mode": mode}) for mode in ("tension", "rate")]
    models += [build_model(name, {}) for name in MODELS if name != "dumbbell3d"]
    for model in models:
        for name in (*model.input_names, *model.output_names, *model.coordinate_names):
            assert f"`{name}`" in page, f"{model.name}: {name} is not on docs/protocol.md"
