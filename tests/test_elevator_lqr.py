"""Elevator LQR controller (Modi, Bachmann & Misra 1993, secs. 3-5): pole criterion, rank,
closed-loop stationkeeping (Fig. 4 case), gains against python-control, scheduling, bad input."""

import math

import control
import numpy as np
import pytest

from tether_control.elevator_lqr import (ElevatorLqrController, ElevatorLqrParams,
                                         theta_state_space)
from tether_control.lqr import diagonal_weights
from tether_sim.core import IntegratorSettings, Plant
from tether_base.errors import ParameterError
from tether_sim.models import build_model

DEG = math.pi / 180
STATION = [5000.0, 5000.0, 0.0, 0.0, 0.0, 0.0]  # l1, l2, l1', l2', l1'', l2''


def _model(offset, lengths=(5000.0, 5000.0)):
    return build_model("elevator",
                       {"offset": offset, "length_profile": {"constant": list(lengths)}})


@pytest.fixture(scope="module")
def locked():
    return _model("locked")


@pytest.fixture(scope="module")
def free():
    return _model("free")


@pytest.mark.parametrize("offset, input_set", [("locked", "thruster"), ("free", "hybrid")])
def test_closed_loop_poles_meet_paper_criterion(offset, input_set, locked, free):
    model = locked if offset == "locked" else free
    c = ElevatorLqrController(ElevatorLqrParams(input_set=input_set), model)
    c.redesign(STATION)
    p = c.closed_loop_poles()
    print(f"\n{input_set} ({offset}), h = {c.params.h}: poles/n =",
          np.array2string(p, precision=3), "; dominant:",
          np.array2string(c.design.dominant_poles(), precision=3))
    assert c.design.meets_criterion()  # left of -1, within +/-45 deg (tether_control.lqr)
    assert np.all(p.real < -c.params.h)


@pytest.mark.parametrize("offset, input_set", [("locked", "thruster"), ("free", "thruster"),
                                               ("free", "offset_thruster"), ("free", "hybrid")])
def test_controllability_rank_full(offset, input_set, locked, free):
    # paper sec. 3.1: rank [B AB ... A^(N-1) B] = N; columns scaled so units do not decide it
    a, b = theta_state_space(locked if offset == "locked" else free, input_set, *STATION)
    b = b / np.linalg.norm(b, axis=0)
    blocks, ab = [], b
    for _ in range(a.shape[0]):
        blocks.append(ab / np.linalg.norm(ab))
        ab = a @ ab
    assert np.linalg.matrix_rank(np.hstack(blocks), tol=1e-10) == a.shape[0]


def test_stationkeeping_thruster_control_damps_fig4_disturbance(locked):
    # notes 1.6: psi0 = alpha0 = 5 deg, gamma0 = alpha0 + delta0 = 10 deg, rates zero
    m = locked
    c = ElevatorLqrController(ElevatorLqrParams(input_set="thruster"), m)
    x0 = m.initial_state(psi_rad=5 * DEG, alpha_rad=5 * DEG, gamma_rad=10 * DEG)
    dt = 10.0
    plant = Plant(m, x0, dt, IntegratorSettings(rtol=1e-9, atol=1e-9, max_step_s=dt))
    period = m.params.orbit.period_s
    peak, impulse, t_min = np.zeros(4), np.zeros(4), math.inf
    settled_at = None
    for k in range(int(period / dt)):
        q, q_dot, w = m.observe(plant.x)
        cmd = c.command_at(q, q_dot, w)
        assert cmd.channel_names == m.input_names and cmd.mode == "thruster"
        assert cmd.values[3] == 0.0  # F_x is not in the thruster set
        t_min = min(t_min, *m.tensions(plant.x, cmd.values))
        peak = np.maximum(peak, np.abs(cmd.values))
        impulse += np.abs(cmd.values) * dt
        plant.advance(cmd.values)
        big = np.abs(plant.x[:3]).max() > 0.1 * 10 * DEG
        settled_at = None if big else (settled_at if settled_at is not None else (k + 1) * dt)
    print(f"\npeaks: T_alpha {peak[0]:.0f} N, T_gamma {peak[1]:.0f} N, M_psi {peak[2]:.0f} N m; "
          f"impulses {impulse[0] / 1e3:.1f}, {impulse[1] / 1e3:.1f} kN s, "
          f"{impulse[2] / 1e3:.1f} kN m s; min tension {t_min:.0f} N; "
          f"below 10 % after {settled_at / period:.3f} orbit; designs {c.schedule.n_designs}")
    # Paper Fig. 4 (notes sec. 5): impulses 33, 48 kN s, 13 kN m s, ~1 orbit to settle. Ours with
    # h = 3.75 (needed for the +/-45 deg criterion): ~74, ~134 kN s, ~17 kN m s, peaks ~1.2 kN,
    # ~1.4 kN, ~140 N m, settles in ~0.11 orbit: faster and costlier, as expected of the larger h.
    assert t_min > 0.0
    assert settled_at is not None and settled_at <= period
    assert c.schedule.n_designs == 1  # stationkeeping reuses the design


def test_gains_match_python_control(locked, free):
    for model, input_set in ((locked, "thruster"), (free, "hybrid")):
        p = ElevatorLqrParams(input_set=input_set)
        c = ElevatorLqrController(p, model)
        d = c.redesign(STATION)
        a, b = theta_state_space(model, input_set, *STATION)
        k = a.shape[0] // 2
        Q, R = diagonal_weights([1e10] * 3 + [1.0] * (k - 3) + [1e5] * 3 + [1.0] * (k - 3),
                                p.input_weights(model.input_sets[input_set]))
        k_pc, _, _ = control.lqr(a + p.h * np.eye(a.shape[0]), b, Q, R)
        # the Schur solver's relative Riccati residual decides how well conditioned this is
        if d.riccati_residual_rel < 1e-12:
            np.testing.assert_allclose(d.K, k_pc, rtol=1e-8, atol=1e-8 * np.abs(k_pc).max())
        else:
            np.testing.assert_allclose(d.K, k_pc, rtol=1e-6, atol=1e-6 * np.abs(k_pc).max())


def test_si_gain_conversion_equals_time_domain_model(locked):
    # u = -K_SI [q, q_dot] must give the theta-form closed loop: poles in rad/s = n * poles/n
    m = locked
    c = ElevatorLqrController(ElevatorLqrParams(), m)
    c.redesign(STATION)
    n = m.params.orbit.mean_motion_rad_s
    a_th, b_th = theta_state_space(m, "thruster", *STATION)
    # x_t = [q, q_dot] = D x_th, D = diag(I, n I); d/dt = n d/dtheta; u~ = u / n^2
    dd = np.diag(np.r_[np.ones(3), n * np.ones(3)])
    a_t = n * dd @ a_th @ np.linalg.inv(dd)
    b_t = dd @ b_th / n
    p_t = np.linalg.eigvals(a_t - b_t @ c.gains_si(n))
    np.testing.assert_allclose(np.sort_complex(p_t / n), np.sort_complex(c.closed_loop_poles()),
                               rtol=1e-8)


def test_schedule_redesigns_during_crawl():
    m = build_model("elevator", {"offset": "locked",
                                 "length_profile": {"crawl": {"max_speed_m_s": 5.0}}})
    c = ElevatorLqrController(ElevatorLqrParams(every_n_steps=3), m)
    x = m.initial_state(time_s=500.0)
    q, q_dot, w = m.observe(x)
    for _ in range(7):
        c.command_at(q, q_dot, w, time_s=500.0)
    assert c.schedule.n_designs == 3  # steps 0, 3, 6
    x = m.initial_state(time_s=m.params.profile.phases[2][0] + 10.0)  # exponential deceleration
    q, q_dot, w = m.observe(x)
    n0 = c.schedule.n_designs
    for _ in range(3):
        c.command_at(q, q_dot, w, time_s=x[-1])
    assert c.schedule.n_designs == n0 + 3  # fine phase: every step


@pytest.mark.parametrize("field, value", [("input_set", "wheel_only"), ("thruster_weight", 0.0),
                                          ("angle_weight", -1.0), ("degree_of_stability", math.nan),
                                          ("every_n_steps", 0), ("thrust_max_N", -5.0)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ParameterError, match=rf"^controller\.params\.{field} = "):
        ElevatorLqrParams(**{field: value})


def test_offset_input_set_needs_free_offset(locked):
    with pytest.raises(ParameterError, match=r"^controller\.params\.input_set = "):
        ElevatorLqrController(ElevatorLqrParams(input_set="hybrid"), locked)


def _linear_offset_peak_m(model, params):
    """Peak |x| of the linear theta-form closed loop from the Fig. 4 disturbances (1.5 orbits)."""
    from scipy.linalg import expm

    c = ElevatorLqrController(params, model)
    d = c.redesign(STATION)
    a, b = theta_state_space(model, params.input_set, *STATION)
    step = expm((a - b @ d.K) * (3 * math.pi / 3000))
    z = np.array([5 * DEG, 5 * DEG, 10 * DEG, 0, 0, 0, 0, 0])
    peak = 0.0
    for _ in range(3000):
        z = step @ z
        peak = max(peak, abs(z[3]))
    return peak


def test_offset_thruster_default_keeps_the_trolley_on_the_plate(free):
    """The plate's along-track side is 100 m (notes 1.1): the default offset-thruster design's
    linear response to the Fig. 4 disturbances stays well inside +/-50 m, while the thruster
    set's weights with h = 2.75 (the earlier default) swing the trolley kilometres."""
    assert _linear_offset_peak_m(free, ElevatorLqrParams(input_set="offset_thruster")) < 30.0
    old = ElevatorLqrParams(input_set="offset_thruster", thruster_weight=1e-6,
                            offset_force_weight=1e-9, degree_of_stability=2.75)
    assert _linear_offset_peak_m(free, old) > 1000.0


def test_yaml_text_number_gets_a_hint():
    with pytest.raises(ParameterError, match="decimal point"):
        ElevatorLqrParams(offset_force_weight="1e-9")
