"""Elevator scenarios (Modi, Bachmann & Misra 1993) meet their expect blocks, in process."""

from pathlib import Path

import pytest

from tether_sim.analysis import RunData, check_expectations, compute_metrics
from tether_sim.analysis.plots import write_figures
from tether_sim.inprocess import run_inprocess
from tether_sim.scenario import load_scenario

SCENARIOS = sorted(Path("config/scenarios").glob("elevator_*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_elevator_scenario_meets_expectations(path, tmp_path):
    scenario = load_scenario(path)
    data = RunData.from_record(run_inprocess(scenario), scenario.source_yaml)
    metrics = compute_metrics(data, scenario)
    rows = check_expectations(metrics, scenario.expect)
    assert rows and all(r["ok"] for r in rows), rows
    figures = write_figures(data, tmp_path, scenario, scenario.name)
    assert all(f.stat().st_size > 10_000 for f in figures)


def test_fast_retrieval_goes_slack_near_the_station():
    """At 5 m/s the elevator swings so far near the station that the rigid segment would have
    to push (negative constraint tension): the slack events say where the rigid model stops
    being physical (Modi et al. report tension peaks but no slack; see docs/elevator.md)."""
    scenario = load_scenario("config/scenarios/elevator_retrieval_uncontrolled_5ms.yaml")
    record = run_inprocess(scenario)
    slack = [e for e in record.events if e["kind"] == "slack"]
    assert slack
    period = scenario.build_model().params.orbit.period_s
    assert min(e["header"]["stamp"]["sec"] for e in slack) / period > 0.55  # only near the end
