"""The pumping scenarios (Ferro Ardanuy 2017, seed 003) in process: the thesis's validation
cases behave as it describes, the mission's per-stage changes obey the angular-momentum
bookkeeping, and the figures are written."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from tether_sim.analysis import RunData
from tether_sim.analysis.metrics import compute_metrics
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"


@lru_cache(maxsize=None)
def _run(name: str):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    record = run_inprocess(scenario)
    data = RunData.from_record(record, scenario.source_yaml)
    return scenario, record, data, compute_metrics(data, scenario)


def test_classic_law_loses_the_quasi_equilibrium_the_new_law_holds():
    """Thesis sec. 3.1.2, Fig. 8 (mass factor 0.25, 45 deg, 100 km, r = 8000 km): the classic
    law loses the equilibrium around 0.8 periods, the new law holds it. Measured here (5 deg
    band, ours): classic 0.36 periods, new 1.14."""
    classic = _run("pumping_quasi_equilibrium_classic")[3]
    new = _run("pumping_quasi_equilibrium")[3]
    assert classic["equilibrium_lost_time_orbits"] < 0.8
    assert new["equilibrium_lost_time_orbits"] > 1.0
    assert new["equilibrium_lost_time_orbits"] > 2.5 * classic["equilibrium_lost_time_orbits"]


def test_linear_deployment_settles_at_a_small_negative_angle_the_faster_first():
    """Thesis sec. 3.1.1 (after Mantri), GEO radius, equal masses, zero initial libration:
    the angle swings out (negative: the tether lags as it lengthens) and settles near a small
    negative value, the faster deployment first."""
    slow = _run("pumping_linear_deployment_1ms")
    fast = _run("pumping_linear_deployment_10ms")
    for _, _, data, m in (slow, fast):
        assert -5.0 < m["final_mean_theta_deg"] < 0.0
        theta = np.degrees(data.coordinate("theta"))
        assert theta[np.argmax(np.abs(theta))] < -5.0  # it swung out, backwards
    assert fast[3]["libration_settled_time_s"] < slow[3]["libration_settled_time_s"]
    # the faster deployment's stronger Coriolis push swings it further out
    assert fast[3]["max_swing_deg"] > slow[3]["max_swing_deg"]


def test_mission_stages_obey_the_angular_momentum_bookkeeping():
    """pumping_mission (thesis sec. 3.4, two cycles, slews between stages): H is conserved to
    1e-10 (it changes only by the couple's impulse), E changes only by the actuators' work,
    each retrieval's delta a is the closed form 2 (m_r/M)(l0^2 - l1^2)/a of the length
    exchange, and over the cycles the reel gains nothing: the mean rate less the couple's part
    is 0, not the thesis's 6.14 m/h."""
    scenario, record, data, m = _run("pumping_mission")
    assert m["angular_momentum_error_rel"] < 1e-10
    assert m["energy_balance_error_rel"] < 1e-10
    assert m["min_tension_after_start_N"] > 0
    assert m["complete_cycles"] == 2
    kinds = [s["stage"] for s in m["stages"]]
    assert kinds == ["retrieval", "slew", "deployment", "slew", "retrieval", "slew", "deployment",
                     "hold"]
    model = scenario.build_model()
    mr_over_m = model.params.reduced_mass_kg / model.params.total_mass_kg
    assert mr_over_m == 0.25
    for stage in (s for s in m["stages"] if s["stage"] == "retrieval"):
        closed = 2 * mr_over_m * (stage["start_length_m"] ** 2 - stage["end_length_m"] ** 2) / 8.0e6
        assert stage["delta_a_m"] == pytest.approx(closed, abs=20.0)
        # and the bookkeeping's terms add up to the measured change within 1 m
        assert abs(stage["delta_a_residual_m"]) < 1.0
    first = m["stages"][0]
    assert first["delta_a_m"] == pytest.approx(first["delta_a_closed_form_m"], abs=1.0)
    assert abs(m["mean_reel_rate_m_h"]) < 0.5
    # what a cycle gains comes from the couple's external impulse (the slew at 100 km)
    c1 = m["cycles"][0]
    assert c1["delta_a_from_couple_m"] > 100.0
    assert abs(c1["delta_a_m"] - c1["delta_a_from_couple_m"]) < 25.0
    # every stage switch is an Event with the orbital elements at the switch
    stage_events = [e for e in record.events if e["kind"] == "stage"]
    assert len(stage_events) == len(kinds)
    assert "semi_latus_rectum_m" in stage_events[0]["value_names"]


def test_reel_only_cycle_gain_is_the_libration_rates_loan():
    """With the reel alone and the thesis's open-loop law the cycle ends with a gain (here
    +124 m, 5.2 m/h), which the bookkeeping explains to 2 m: the tether librates at the end, and
    m_r l^2 theta_dot is on loan to the orbit; in the hold that follows a falls back."""
    _, _, data, m = _run("pumping_mission_reel_only")
    cycle = m["cycles"][0]
    assert cycle["delta_a_m"] > 50.0
    assert abs(cycle["delta_a_residual_m"]) < 2.0
    assert abs(cycle["delta_a_length_exchange_m"]) < 2.0
    assert cycle["delta_a_from_libration_rate_m"] == pytest.approx(cycle["delta_a_m"], abs=2.0)
    a = data.output("semi_major_axis_m")
    assert a[-1] - a[0] < cycle["delta_a_m"] - 100.0


def test_figures_are_written(tmp_path):
    from tether_sim.models.pumping.plots import write_pumping_figures

    scenario, _, data, _ = _run("pumping_quasi_equilibrium")
    paths = write_pumping_figures(data, tmp_path, scenario, scenario.build_model().orbit_period_s,
                                  "qe")
    names = {p.name for p in paths}
    assert {"qe_cycle.png", "qe_bookkeeping.png", "qe_libration.png"} <= names
    assert all(p.stat().st_size > 10_000 for p in paths)


@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIOS.glob("pumping_*.yaml")))
def test_every_pumping_scenario_meets_its_expect_block(name):
    from tether_sim.analysis.metrics import check_expectations

    scenario, _, _, metrics = _run(name)
    rows = check_expectations(metrics, scenario.expect, scenario.controller_name)
    assert rows and all(r["ok"] for r in rows), [r for r in rows if not r["ok"]]
