"""RunData matches commands to states by step (issue 9, defect 6): a legal log with a command
for a step no state has (step 2^64-1, or more commands than states) is analysed and plotted,
the unmatched commands counted and left out, never an OverflowError or a shape mismatch."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from tether_sim.analysis import RunData, compute_metrics
from tether_sim.analysis.plots import write_figures
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "retrieval.yaml"


@pytest.fixture(scope="module")
def run():
    scenario = load_scenario(SCENARIO)
    return scenario, run_inprocess(scenario, n_steps=10)


def _command(record, step):
    cmd = copy.deepcopy(record.commands[-1])
    cmd["step"] = step
    return cmd


def test_command_step_beyond_int64_is_dropped_and_counted(run):
    scenario, record = run
    commands = list(record.commands) + [_command(record, 2**64 - 1)]
    with pytest.warns(RuntimeWarning, match="1 of 12 commands answer a step with no state"):
        data = RunData.from_messages(record.states, commands, record.events)
    assert data.unmatched_commands == 1
    np.testing.assert_array_equal(data.command_step, np.arange(11))
    metrics = compute_metrics(data, scenario)
    # said in metrics.json
    assert metrics["n_commands"] == 11 and metrics["unmatched_commands"] == 1


def test_more_commands_than_states_are_plotted_at_their_states(run, tmp_path):
    scenario, record = run
    # five extra commands: two for steps without a state, three more answers to known steps
    extra = [_command(record, s) for s in (50, 60, 3, 3, 7)]
    with pytest.warns(RuntimeWarning):
        data = RunData.from_messages(record.states, list(record.commands) + extra, record.events)
    assert data.unmatched_commands == 2
    assert data.command_step.size == 14 > data.step.size == 11
    k = data.command_state_index()
    np.testing.assert_array_equal(data.step[k], data.command_step)
    paths = write_figures(data, tmp_path / "figures", scenario, title="more commands than states")
    assert {p.name for p in paths} >= {"overview.png", "time_histories.png", "energy.png"}
    assert all(p.stat().st_size > 0 for p in paths)


def test_a_clean_log_drops_nothing(run):
    _, record = run
    data = RunData.from_record(record)
    assert data.unmatched_commands == 0
    np.testing.assert_array_equal(data.command_state_index(), np.arange(11))


def test_a_log_with_two_runs_states_is_refused_and_foreign_commands_are_left_out():
    """Before run identity a recorder in a shared domain logged both runs (issue 9, defect 1:
    plots crashed on 3002 vs 5976 rows); now RunData names the runs, or drops what is not the
    states' run."""
    from types import SimpleNamespace as NS

    import pytest

    from tether_sim.analysis.run_data import RunData

    def state(step, run_id):
        return NS(step=step, run_id=run_id, header=NS(stamp=NS(sec=step, nanosec=0)),
                  model="dumbbell3d", coordinate_names=["r"], tether_names=["main"], q=[1.0],
                  q_dot=[0.0], tension=[1.0], length=[1.0], unstretched_length=[1.0],
                  energy=0.0, angular_momentum=0.0, output_names=[], outputs=[],
                  input_names=["tension_N"])

    def command(step, run_id, value):
        return NS(step=step, run_id=run_id, header=NS(stamp=NS(sec=step, nanosec=0)),
                  channel_names=["tension_N"], values=[value], saturated=[False],
                  mode="m", controller="c")

    with pytest.raises(ValueError, match=r"states of 2 runs \(run_id 'a', 'b'\)"):
        RunData.from_messages([state(0, "a"), state(0, "b")], [], [])
    with pytest.warns(RuntimeWarning, match="2 commands or events of another run"):
        data = RunData.from_messages(
            [state(0, "a"), state(1, "a")],
            [command(0, "a", 1.0), command(0, "x", 1e12), command(1, "a", 2.0)],
            [NS(kind="slack", source="sim", detail="", step=0, run_id="x",
                header=NS(stamp=NS(sec=0, nanosec=0)))])
    assert data.run_id == "a" and data.foreign_messages == 2
    assert data.command_values[:, 0].tolist() == [1.0, 2.0] and data.events == []


@pytest.mark.parametrize("damage", ["values too long", "saturated too short", "other channels"])
def test_a_malformed_command_leaves_the_log_readable_and_is_counted(run, damage):
    """Issue 19: commands with the wrong array length made analyze, export and
    RunData.from_log fail ('setting an array element with a sequence')."""
    scenario, record = run
    bad = _command(record, 4)
    if damage == "values too long":
        bad["values"] = list(bad["values"]) + [1.0]
    elif damage == "saturated too short":
        bad["saturated"] = list(bad["saturated"])[:1]
    else:
        bad["channel_names"] = ["tension_N", "thrust_N"]
    with pytest.warns(RuntimeWarning, match="1 of 12 commands do not have the run's channels"):
        data = RunData.from_messages(record.states, list(record.commands) + [bad], record.events)
    assert data.malformed_commands == 1
    np.testing.assert_array_equal(data.command_step, np.arange(11))
    assert data.command_values.shape == (11, 2)
    metrics = compute_metrics(data, scenario)
    assert metrics["malformed_commands"] == 1 and metrics["n_commands"] == 11
