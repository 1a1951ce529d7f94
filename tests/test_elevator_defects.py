"""Impulsive events of the `elevator` model (docs/elevator.md, "Impulsive events"): the crawl's
speed jumps and the trolley's end stops. Each test fails on the model before the fix (angle
rates kept continuous across the crawl stop; no travel limit on the trolley)."""

import dataclasses
import math

import numpy as np
import pytest

from tether_sim.core import IntegratorSettings, Plant
from tether_sim.inprocess import run_inprocess
from tether_sim.models.elevator import generated as gen
from tether_sim.models.elevator.crawl_profile import CrawlProfile
from tether_sim.models.elevator import Elevator, ElevatorParams, LengthProfile
from tether_base.scenario import parse_scenario

U0 = np.zeros(4)
FREE_ANGLES = [0, 1, 2]  # psi, alpha, gamma in the 6-coordinate order (x = 3, l1 = 4, l2 = 5)


def _full(model, x, length_rates):
    """(q, q_dot) over (psi, alpha, gamma, x, l1, l2) from the observed coordinates."""
    q, qd, _ = model.observe(x)
    idx = [0, 1, 2] + ([3] if model.offset_free else []) + [4, 5]
    q6, qd6 = np.zeros(6), np.zeros(6)
    q6[idx], qd6[idx] = q, qd
    qd6[4:] = length_rates
    return q6, qd6


def _mass(model, q6):
    return np.array(gen.mass_matrix(*q6, model.prm)).reshape(6, 6)


@pytest.mark.parametrize("offset", ["locked", "free"])
def test_crawl_stop_keeps_the_momenta_and_jumps_the_angle_rates(offset):
    """Fig. 9 stop: l1_dot jumps from -c l0 = -0.05 m/s to 0 (notes 1.2). The drive's impulse
    acts along l1, l2 only, so integrating Lagrange's equations over it leaves the momenta
    (M q_dot)_f of the free coordinates f unchanged, and their rates jump by
    -M_ff^-1 M_fl dl_dot (M_fl != 0 once the segments lean)."""
    prof = CrawlProfile(tether_length_m=10e3, max_speed_m_s=5.0).to_length_profile()
    t_stop = prof.phases[-1][0]
    params = ElevatorParams(offset=offset, length_profile=prof)
    # left limit: the same 3 s with the deceleration phase continued past the stop (no jump)
    before = dataclasses.replace(params, length_profile=LengthProfile(prof.phases[:-1]))
    start = dict(psi_rad=0.2, alpha_rad=0.8, gamma_rad=0.1, alpha_dot_rad_s=0.01,
                 time_s=t_stop - 3.0, **({"x_m": 2.0} if offset == "free" else {}))
    runs = []
    for p in (before, params):
        model = Elevator(p)
        plant = Plant(model, model.initial_state(**start), 3.0,
                      IntegratorSettings(rtol=1e-11, atol=1e-11))
        events = plant.advance(U0)
        runs.append((model, plant.x, events))
    (m_b, x_b, ev_b), (m_a, x_a, ev_a) = runs
    rates_b = np.take(LengthProfile(prof.phases[:-1]).evaluate(t_stop), [1, 4])
    rates_a = np.take(prof.evaluate(t_stop), [1, 4])
    assert rates_b == pytest.approx([-0.05, 0.05]) and rates_a == pytest.approx([0.0, 0.0])
    q_b, qd_b = _full(m_b, x_b, rates_b)
    q_a, qd_a = _full(m_a, x_a, rates_a)
    np.testing.assert_allclose(q_a, q_b, rtol=0, atol=1e-9)  # positions are continuous
    mm = _mass(m_a, q_a)
    f = FREE_ANGLES + ([3] if offset == "free" else [])
    p_b, p_a = mm[f] @ qd_b, mm[f] @ qd_a
    scale = np.abs(mm[f]) @ np.abs(qd_b)
    assert np.all(np.abs(p_a - p_b) <= 1e-9 * scale), (p_a - p_b) / scale
    assert not ev_b and [e.kind for e in ev_a] == ["length_rate_jump"]
    jump = np.linalg.solve(mm[np.ix_(f, f)], -mm[np.ix_(f, [4, 5])] @ (rates_a - rates_b))
    # keeping the rates instead (the model before) would miss the momenta by far more
    assert np.all(np.abs(mm[np.ix_(f, [4, 5])] @ (rates_a - rates_b)) > 1e-3 * scale)
    assert np.abs(jump[:3]).max() > 1e-5  # rad/s: the angle rates jump at this lean
    np.testing.assert_allclose(qd_a[f] - qd_b[f], jump, rtol=1e-6, atol=1e-12)


def test_crawl_stop_changes_no_rate_without_coupling():
    """Along the local vertical (all angles and the offset zero) the segments' pitch and
    length directions are orthogonal, M_fl = 0, so the stop leaves every rate unchanged."""
    prof = CrawlProfile(tether_length_m=10e3, max_speed_m_s=5.0).to_length_profile()
    model = Elevator(ElevatorParams(length_profile=prof))
    t_stop = prof.phases[-1][0]
    x = model.initial_state(psi_dot_rad_s=1e-3, alpha_dot_rad_s=2e-3, gamma_dot_rad_s=-1e-3,
                            x_dot_m_s=0.1, time_s=t_stop - 1.0)
    _, _, token = model.next_discontinuity(x, 2.0)
    x[-1] = t_stop
    x_new, notes = model.cross_discontinuity(x, token)
    nc = len(model.coordinate_names)
    np.testing.assert_allclose(x_new[nc:nc + 4], x[nc:nc + 4], rtol=1e-10, atol=0)  # round-off
    assert notes[0][0] == "length_rate_jump"


def _stamp_s(msg):
    return msg["header"]["stamp"]["sec"] + 1e-9 * msg["header"]["stamp"]["nanosec"]


def _trolley_scenario(action, duration_s=600.0):
    """Unforced, offset free, 5 km / 5 km, trolley displaced 0.1 m: the offset is unstable
    (the real root 27.22 n of sec. 4) and runs to the edge of the plate."""
    return parse_scenario(f"""
name: trolley_limit_{action}
description: unforced offset-free elevator, trolley displaced by 0.1 m
model:
  name: elevator
  params: {{offset: free, offset_limit_m: 50.0, offset_limit_action: {action}}}
initial_state: {{x_m: 0.1}}
run: {{duration_s: {duration_s}, control_period_s: 10.0}}
""")


def test_trolley_end_stop_holds_it_on_the_plate():
    scenario = _trolley_scenario("end_stop")
    model = scenario.build_model()
    record = run_inprocess(scenario)
    assert not record.aborted and record.events[-1]["kind"] == "run_complete"
    x = np.array([s["q"][3] for s in record.states])
    x_dot = np.array([s["q_dot"][3] for s in record.states])
    assert np.all(np.abs(x) <= 50.0)  # before: 1e5 m and more
    stops = [e for e in record.events if e["kind"] == "end_stop"]
    assert len(stops) == 1 and stops[0]["source"] == "sim"
    assert stops[0]["value_names"] == ["x_m", "x_dot_m_s", "offset_limit_m"]
    assert stops[0]["values"][0] == 50.0 and stops[0]["values"][1] > 0
    # time to the edge: 0.1 m grows like cosh(lambda t), lambda = 27.22 n (sec. 4, offset free;
    # the other modes make it 20 % at most)
    lam = 27.2212 * model.params.orbit.mean_motion_rad_s
    t_hit = _stamp_s(stops[0])
    assert t_hit == pytest.approx(math.acosh(50.0 / 0.1) / lam, rel=0.2)
    # the tilted tether keeps pushing the trolley outward: it rests on the stop afterwards
    after = np.array([_stamp_s(s) for s in record.states]) > t_hit
    assert np.all(x[after] == 50.0) and np.all(x_dot[after] == 0.0)


def test_end_stop_impact_keeps_the_other_momenta():
    """The stop's impulse acts along x only: (M q_dot) of psi, alpha, gamma is continuous,
    x_dot becomes 0, and the angle rates jump (M_x,angles != 0: the trolley carries the tether)."""
    model = Elevator(ElevatorParams())
    x = model.initial_state(psi_rad=-0.05, alpha_rad=0.05, gamma_rad=0.07, x_m=50.0,
                            psi_dot_rad_s=1e-3, alpha_dot_rad_s=-1e-3, x_dot_m_s=1.4)
    rates = np.zeros(2)  # constant lengths
    q6, qd6 = _full(model, x, rates)
    x_new, notes, stop = model.on_state_event(x, U0)
    _, qd6_new = _full(model, x_new, rates)
    mm = _mass(model, q6)
    f = FREE_ANGLES
    scale = np.abs(mm[f]) @ np.abs(qd6)
    assert np.all(np.abs(mm[f] @ qd6_new - mm[f] @ qd6) <= 1e-9 * scale)
    assert qd6_new[3] == 0.0 and not stop and notes[0][0] == "end_stop"
    jump = np.linalg.solve(mm[np.ix_(f, f)], -mm[f, 3] * (0.0 - qd6[3]))
    assert np.abs(jump).max() > 1e-5
    np.testing.assert_allclose(qd6_new[f] - qd6[f], jump, rtol=1e-9, atol=1e-15)


def test_trolley_limit_abort_ends_the_run_with_an_event():
    scenario = _trolley_scenario("abort")
    record = run_inprocess(scenario)
    assert record.aborted and len(record.states) < scenario.run.n_steps + 1
    limit = [e for e in record.events if e["kind"] == "offset_limit"]
    assert len(limit) == 1 and limit[0]["source"] == "sim"
    assert limit[0]["value_names"] == ["x_m", "x_dot_m_s", "offset_limit_m"]
    assert limit[0]["values"][0] == pytest.approx(50.0, abs=1e-6) and limit[0]["values"][2] == 50.0
    assert "offset_limit_m = +/-50 m" in limit[0]["detail"]
    last = record.events[-1]
    assert last["kind"] == "run_aborted" and "offset_limit" in last["detail"]


@pytest.mark.parametrize("kwargs", [{"offset_limit_m": 0.0}, {"offset_limit_m": math.inf},
                                    {"offset_limit_action": "bounce"}])
def test_bad_offset_limit_names_the_field(kwargs):
    from tether_base.errors import ParameterError

    with pytest.raises(ParameterError, match=next(iter(kwargs))):
        ElevatorParams(**kwargs)
    with pytest.raises(ParameterError, match="initial_state.x_m"):
        Elevator(ElevatorParams()).initial_state(x_m=50.5)
