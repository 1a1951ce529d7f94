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
from tether_sim.scenario import load_scenario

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
    assert metrics["n_commands"] == 11 and metrics["unmatched_commands"] == 1  # said in metrics.json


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
