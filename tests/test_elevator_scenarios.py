"""Elevator scenarios (Modi, Bachmann & Misra 1993) meet their expect blocks, in process."""

from pathlib import Path

import numpy as np
import pytest

from tether_sim.analysis import RunData, check_expectations, compute_metrics
from tether_sim.analysis.plots import write_figures
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario

SCENARIOS = sorted(Path("config/scenarios").glob("elevator_*.yaml"))


def _run(path):
    """(scenario, RunData, metrics) of an in-process run of a scenario file."""
    scenario = load_scenario(path)
    data = RunData.from_record(run_inprocess(scenario), scenario.source_yaml)
    return scenario, data, compute_metrics(data, scenario)


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_elevator_scenario_meets_expectations(path, tmp_path):
    scenario, data, metrics = _run(path)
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


def test_hybrid_retrieval_tension_dips_only_where_the_crawl_forces_it():
    """Fig. 13 run: T1 < 0 only inside the closed-form slack window of the deceleration onset
    (crawl_tensions at zero angles < 0, l1 in (87, 100] m), and its minimum is the closed-form
    value there: the controllers do not unload the tether themselves."""
    from tether_sim.models.elevator import crawl_tensions

    scenario = load_scenario("config/scenarios/elevator_retrieval_hybrid_1km.yaml")
    record = run_inprocess(scenario)
    model = scenario.build_model()
    data = RunData.from_record(record)
    t1, t = data.tension_N[:, 0], data.time_s
    closed = np.array([crawl_tensions(model.params, *np.take(model.params.profile.evaluate(ti),
                                                             [0, 3, 2, 5]))[0] for ti in t])
    window = closed < 0
    assert 10 <= window.sum() <= 16  # 13 s at 1 s steps
    assert np.all(t1[~window] > 0)
    assert t1.min() == pytest.approx(closed.min(), abs=0.5)
    switch = [e for e in record.events if e["kind"] == "switch"]
    assert len(switch) == 1 and switch[0]["values"][0] < 80.0
    assert not window[switch[0]["step"]:].any()  # the switch comes after the window


def test_offset_control_trends_of_figs_6_to_8():
    """Modi et al. 1993 sec. 5.1.2: with the 1 km tether (Fig. 7) T_gamma and F_x are smaller
    than with 10 km (Fig. 6); with the light elevator and platform (Fig. 8) the efforts drop
    again and the offset amplitude grows (the paper: beyond 20 m)."""
    f6, f7, f8 = (_run(f"config/scenarios/{n}.yaml")[2]
                  for n in ("elevator_stationkeeping_offset_5km",
                            "elevator_stationkeeping_offset_500m",
                            "elevator_stationkeeping_offset_500m_light"))
    for key in ("impulse_T_gamma_Ns", "impulse_F_x_Ns"):
        assert f7[key] < 0.3 * f6[key] and f8[key] < 0.5 * f7[key], key
    assert f8["max_abs_x_m"] > 3 * f7["max_abs_x_m"] and f8["max_abs_x_m"] > 15.0
    assert f8["min_tension_N"] < 0 < f7["min_tension_N"]  # the light system goes slack (docs)


@pytest.mark.parametrize("reference", ["orbit", "station"])
def test_nutation_damper_only_dissipates(reference):
    """After the crawl (constant lengths, circular orbit) the only non-conservative force is the
    damper, whose power is -C (rate)^2 <= 0 in either reading: the Jacobi integral must not rise
    (K = 0, Fig. 11 set-up)."""
    import yaml

    raw = yaml.safe_load(Path("config/scenarios/elevator_retrieval_damper_5ms.yaml").read_text())
    raw["model"]["params"]["nutation_damper"]["reference"] = reference
    raw["run"]["duration_orbits"] = 1.5
    raw.pop("expect")
    from tether_base.scenario import parse_scenario

    scenario = parse_scenario(yaml.safe_dump(raw))
    record = run_inprocess(scenario)
    end_s = scenario.build_model().params.profile.phases[-1][0]
    energy = np.array([s["energy"] for s in record.states
                       if s["header"]["stamp"]["sec"] > end_s + 10])
    assert energy.size > 100
    rises = np.diff(energy)
    assert rises.max() <= 1e-9 * np.abs(energy).max()
    assert energy[-1] < energy[0]  # and it does dissipate


def test_impulse_metric_is_the_held_command_integral():
    """impulse_<channel>s = sum |u_k| * hold: constant commands over 10 holds of 10 s give
    |u| * 100 s (closed form); the command answering the final state is never applied."""
    scenario = load_scenario("config/scenarios/elevator_stationkeeping_thruster_5km.yaml")
    record = run_inprocess(scenario, n_steps=10)
    for c in record.commands:
        c["values"] = [2.0, -3.0, 0.5, 0.0]
    m = compute_metrics(RunData.from_record(record, scenario.source_yaml), scenario)
    assert (m["impulse_T_alpha_Ns"], m["impulse_T_gamma_Ns"], m["impulse_M_psi_Nms"],
            m["impulse_F_x_Ns"]) == pytest.approx((200.0, 300.0, 50.0, 0.0), rel=1e-12)


def test_fig_10a_swing_and_tension_peaks_follow_the_manoeuvre():
    """Modi et al. 1993 sec. 5.2.1 (Fig. 10a, 0-2 orbits): the elevator swings to +/-100 deg and
    the tensions peak at 2.8 kN *following* the manoeuvre, while the end platform's swing 'with
    respect to the vertical' (psi + gamma; gamma itself is measured from the station) stays
    near 8 deg. Before the scenario covered the figure's window it ended at 0.7 orbit and
    missed the peaks (docs/elevator.md)."""
    scenario, data, metrics = _run("config/scenarios/elevator_retrieval_uncontrolled_5ms.yaml")
    t_end = scenario.build_model().params.profile.phases[-1][0]
    assert data.time_s[-1] >= 2.0 * scenario.build_model().params.orbit.period_s - 1e-6
    after = data.time_s > t_end
    t1, alpha = data.tension_N[:, 0], np.degrees(data.coordinate("alpha"))
    assert data.time_s[np.argmax(t1)] > t_end
    assert np.abs(alpha[after]).max() > np.abs(alpha[~after]).max()
    assert alpha[after].min() < -90.0 and alpha[after].max() > 90.0  # both ways
    platform_pitch = np.degrees(np.abs(data.coordinate("psi") + data.coordinate("gamma")))
    assert platform_pitch.max() == pytest.approx(8.0, abs=1.0)
