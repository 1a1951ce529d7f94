"""A run's outcome (tether_sim.analysis.outcome): complete, degraded or failed, from the log,
in metrics.json, the summary and the exit code of `tethersim run`."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest
import yaml

from tether_sim.analysis.outcome import run_outcome
from tether_sim.cli import EXIT_DEGRADED, main

RETRIEVAL = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "retrieval.yaml"


def _end(kind, **values):
    return {"kind": kind, "detail": f"{kind} detail", "value_names": list(values),
            "values": [float(v) for v in values.values()]}


def test_outcome_from_the_end_events_counts():
    complete = run_outcome([_end("run_complete", steps=10, fallback_steps=0, timeouts=0)])
    assert complete["outcome"] == "complete" and complete["answered_steps"] == 11
    degraded = run_outcome([_end("run_complete", steps=10, fallback_steps=2, timeouts=2,
                                 undecodable_commands=5)])
    assert degraded["outcome"] == "degraded" and degraded["answered_steps"] == 9
    assert degraded["dropped_commands"] == {"undecodable_commands": 5}
    late = run_outcome([_end("run_complete", steps=3, stale_commands=2)])
    assert late["late_commands"] == 2
    assert "2 step(s) ran on the fallback" in degraded["why"]
    tolerated = run_outcome([_end("run_complete", steps=10, fallback_steps=2)], 2)
    assert tolerated["outcome"] == "complete"
    failed = run_outcome([_end("run_aborted", steps=4, fallback_steps=1)])
    assert failed["outcome"] == "failed" and failed["why"] == "run_aborted detail"
    assert run_outcome([])["outcome"] == "failed"


def test_a_log_that_does_not_hold_what_the_sim_counted_fails_with_both_numbers():
    """Issue 19: in 1 of 17 healthy runs the sim integrated all 143 commands and the recorder
    logged 0 of them; the run read as uncontrolled, exit 0."""
    end = _end("run_complete", steps=142, fallback_steps=0, **{
        "commands_from_node:lyapunov_controller": 143})
    ok = run_outcome([end], logged={"states": 143, "commands": 143})
    assert ok["outcome"] == "complete"
    assert ok["answered_by"] == {"lyapunov_controller": 143}
    lost = run_outcome([end], logged={"states": 143, "commands": 0})
    assert lost["outcome"] == "failed"
    assert "the log holds 0 commands, the sim admitted 143" in lost["why"]
    short = run_outcome([end], logged={"states": 100, "commands": 150})  # later answers: more
    assert short["why"].startswith("the log holds 100 states, the sim published 143")
    # the recorder names each command's publisher: another node's commands do not make up for
    # the controller's lost ones (150 in the log, 143 admitted from the controller, 7 logged)
    mixed = run_outcome([end], logged={"states": 143, "commands": 150, "commands_by_node": {
        "lyapunov_controller": 7, "rogue": 143}})
    assert mixed["outcome"] == "failed"
    assert "the log holds 7 commands from lyapunov_controller, the sim admitted 143" \
        in mixed["why"]
    named = run_outcome([end], logged={"states": 143, "commands": 150, "commands_by_node": {
        "lyapunov_controller": 143, "rogue": 7}})
    assert named["outcome"] == "complete"
    # in process there is no admission count: only the states are reconciled
    inproc = run_outcome([_end("run_complete", steps=5)], logged={"states": 6, "commands": 0})
    assert inproc["outcome"] == "complete"


CONTROLLER = '''
    """A constant tension, and NaN (never integrated: the fallback acts) at some steps."""
    import numpy as np

    from tether_base.controller import Command, ControllerBase
    from tether_base.wiring import ControllerPlug
    from tether_control.nodes.scenario_controller import scenario_controller_node


    class Flaky(ControllerBase):
        name = "flaky"
        channel_names = ("tension_N", "thrust_out_of_plane_N")

        def __init__(self, nan_steps, late_steps=(), late_s=0.0):
            self.nan_steps, self.late_steps, self.late_s = set(nan_steps), set(late_steps), late_s

        def command(self, observation):
            if observation.step in self.late_steps:
                import time

                time.sleep(self.late_s)  # answers, but after the sim's timeout
            t = float("nan") if observation.step in self.nan_steps else 50.0
            return Command(self.channel_names, np.array([t, 0.0]), np.zeros(2, bool), "x")


    CONTROLLER = ControllerPlug(
        name="flaky", build=lambda params, model, context: Flaky(
            params["nan_steps"], params.get("late_steps", ()), params.get("late_s", 0.0)),
        nodes=lambda params, model, context: [scenario_controller_node("flaky")])
'''


def _run(tmp_path, monkeypatch, nan_steps, **run):
    (tmp_path / "flaky_controller.py").write_text(textwrap.dedent(CONTROLLER))
    monkeypatch.syspath_prepend(str(tmp_path))
    data = yaml.safe_load(RETRIEVAL.read_text())
    data["controller"] = {"name": "flaky_controller:CONTROLLER",
                          "params": {"nan_steps": list(nan_steps)}}
    data["run"].pop("duration_orbits", None)
    data["run"].update(duration_s=20.0, **run)
    data.pop("expect", None)
    path = tmp_path / "flaky.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "runs"
    code = main(["run", str(path), "--inprocess", "--quiet", "--out", str(out)])
    (folder,) = list(out.iterdir())
    return code, folder, json.loads((folder / "metrics.json").read_text())


def test_steps_on_the_fallback_make_the_run_degraded_with_exit_3(tmp_path, monkeypatch, capsys):
    code, folder, metrics = _run(tmp_path, monkeypatch, nan_steps=[5, 6, 7])
    assert code == EXIT_DEGRADED == 3 and not folder.name.endswith((".partial", ".failed"))
    o = metrics["outcome"]
    assert (o["outcome"], o["fallback_steps"], o["answered_steps"], o["steps"]) == (
        "degraded", 3, 18, 20)
    assert "outcome                  degraded: 3 step(s) ran on the fallback" in \
        capsys.readouterr().out


def test_tolerated_fallback_steps_keep_the_run_complete(tmp_path, monkeypatch):
    code, _, metrics = _run(tmp_path, monkeypatch, nan_steps=[5, 6, 7], max_fallback_steps=3)
    assert code == 0 and metrics["outcome"]["outcome"] == "complete"
    assert metrics["outcome"]["tolerated_fallback_steps"] == 3


def test_an_aborted_run_in_process_fails_with_its_reason(tmp_path, monkeypatch):
    code, folder, metrics = _run(tmp_path, monkeypatch, nan_steps=[5], fallback="abort")
    assert code == 1 and folder.name.endswith(".failed")
    assert metrics["failed"] and "fallback policy abort at step 5" in metrics["reason"]


@pytest.mark.parametrize("value", [-1, 1.5, True])
def test_max_fallback_steps_is_a_count(tmp_path, value):
    from tether_base.errors import ParameterError
    from tether_base.scenario import parse_scenario

    data = yaml.safe_load(RETRIEVAL.read_text())
    data["run"]["max_fallback_steps"] = value
    with pytest.raises(ParameterError, match="run.max_fallback_steps"):
        parse_scenario(yaml.safe_dump(data))


@pytest.mark.ros
def test_a_failed_ros_run_names_its_final_folder_and_how_far_the_sim_got(tmp_path, capsys,
                                                                         request):
    """Issue 19: the message and failure.txt pointed to <run>.partial/logs, renamed .failed by
    then, and said 'the run had 1 (steps 0..0)' of a sim that had stepped on."""
    pytest.importorskip("rclpy")
    from ros_helpers import domain_for, write_scenario

    scenario = write_scenario(tmp_path / "long.yaml", 200000.0)
    out = tmp_path / "runs"
    code = main(["run", str(scenario), "--out", str(out), "--quiet", "--timeout", "12",
                 "--domain-id", str(domain_for(request.node.nodeid))])
    assert code == 1
    (folder,) = list(out.iterdir())
    assert folder.name.endswith(".failed")
    reason = (folder / "failure.txt").read_text()
    assert f"node logs in {folder / 'logs'}" in reason and (folder / "logs").is_dir()
    assert "the sim had reached step" in reason and "(steps 0..0)" not in reason
    assert json.loads((folder / "metrics.json").read_text())["failed"]


@pytest.mark.ros
def test_a_free_run_whose_commands_lag_is_degraded_with_their_ages(tmp_path, capsys, request):
    """Issue 19: at real_time_factor 0 the sim finished in 0.094 s while the commands lagged up
    to 97 steps (an open loop in effect) and the run said "0 fallback step(s)", exit 0."""
    pytest.importorskip("rclpy")
    from ros_helpers import domain_for, write_scenario

    scenario = write_scenario(tmp_path / "free.yaml", 2000.0, mode="free_run",
                              real_time_factor=0.0)
    out = tmp_path / "runs"
    code = main(["run", str(scenario), "--out", str(out), "--quiet", "--timeout", "60",
                 "--domain-id", str(domain_for(request.node.nodeid))])
    printed = capsys.readouterr().out
    assert code == 3, printed
    (folder,) = list(out.iterdir())
    outcome = json.loads((folder / "metrics.json").read_text())["outcome"]
    assert outcome["outcome"] == "degraded" and "open in effect" in outcome["why"]
    # who answered, from the graph (the sim's admission), not from the commands' own field
    assert list(outcome["answered_by"]) == ["lyapunov_controller"]
    assert 0 < outcome["answered_by"]["lyapunov_controller"] <= outcome["steps"] + 1
    free = outcome["free_run"]
    steps = outcome["steps"]
    # the periods after states 1..steps-1 each counted once (state 0 goes out before any
    # answer can arrive; the last state is never integrated)
    assert (free["command_age_0_steps"] + free["command_age_1_steps"] + free["old_command_steps"]
            + free["uncommanded_steps"] + outcome["fallback_steps"]) == steps - 1
    assert free["old_command_steps"] > steps / 10 and free["command_age_max_steps"] > 1
    assert "free-run steps per wall second" in printed and "lock-step" not in printed
    assert "free run, command age in steps" in printed
    # and per step, in the log: which step's command each period integrated, and its age
    from tether_sim.analysis import RunData

    (log,) = folder.glob("*.mcap")
    ages = RunData.from_log(log).to_dataframe()["command_age_steps"].dropna()
    assert int((ages > 1).sum()) == free["old_command_steps"]
    assert int(ages.max()) == free["command_age_max_steps"]


@pytest.mark.ros
def test_a_late_answer_and_nan_commands_over_ros_degrade_the_run_counted(tmp_path, monkeypatch,
                                                                         request):
    """Issue 19: one answer 2.5 s late against a 2 s timeout made the sim stop waiting (582
    steps on the held command in 0.4 s); NaN commands were a fallback on every step with exit
    0 and no count. Here (timeout 0.4 s, the answer to state 5 after 0.6 s, NaN at 9 and 10)
    the run is lock-step again at step 6, degraded, every fallback step counted."""
    pytest.importorskip("rclpy")
    from ros_helpers import domain_for

    (tmp_path / "flaky_controller.py").write_text(textwrap.dedent(CONTROLLER))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # for the nodes the runner starts
    data = yaml.safe_load(RETRIEVAL.read_text())
    data["controller"] = {"name": "flaky_controller:CONTROLLER",
                          "params": {"nan_steps": [9, 10], "late_steps": [5], "late_s": 0.6}}
    data["run"].pop("duration_orbits", None)
    data["run"].update(duration_s=60.0, command_timeout_s=0.4, fallback="hold_last")
    data.pop("expect", None)
    path = tmp_path / "flaky.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "runs"
    code = main(["run", str(path), "--quiet", "--out", str(out), "--timeout", "90",
                 "--domain-id", str(domain_for(request.node.nodeid))])
    (folder,) = list(out.iterdir())
    o = json.loads((folder / "metrics.json").read_text())["outcome"]
    assert code == EXIT_DEGRADED, o
    # step 5 timed out (its late answer is counted late), 9 and 10 were NaN: 3 fallback steps,
    # the other 58 of 61 states answered in lock-step
    assert (o["outcome"], o["steps"], o["fallback_steps"], o["timeouts"]) == (
        "degraded", 60, 3, 1), o
    assert o["answered_steps"] == 58 and o["late_commands"] == 1
    assert list(o["answered_by"]) == ["flaky"]
