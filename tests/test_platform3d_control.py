"""platform3d control: the note's LQR, the Kalman estimator on its measurements and the sim's
sensors, in process (seed 002, "Application of the Linear Quadratic Regulator"); the same over
ROS 2 is tests/test_ros_platform.py.

Reference values are closed forms (the Riccati equation, the separation principle, the
subsystems' decoupling at h2 = 0) or statements of the note; numbers of our own design (Q = I,
R = I) are checked against an independent solution, not against themselves."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
import yaml

from tether_base.errors import ParameterError, ScenarioError
from tether_control.platform3d_lqr import (Platform3dLqr, Platform3dLqrParams,
                                           build_platform_controller, least_damped_mode)
from tether_sim.models.platform3d.metrics import platform3d_metrics
from tether_sim.analysis.run_data import RunData
from tether_sim.inprocess import run_inprocess
from tether_sim.models.platform3d import Platform3D, Platform3DParams
from tether_base.scenario import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]
LQR_SCENARIO = ROOT / "config" / "scenarios" / "platform_transient_lqr.yaml"
ESTIMATOR_SCENARIO = ROOT / "config" / "scenarios" / "platform_transient_estimator.yaml"


@pytest.fixture(scope="module")
def model():
    return Platform3D()


def _variant(path: Path, duration_s: float | None = None, **changes) -> str:
    data = yaml.safe_load(path.read_text())
    if duration_s is not None:
        data["run"]["duration_s"] = duration_s
    data.update(changes)
    return yaml.safe_dump(data, sort_keys=False)


# ---- LQR design ---------------------------------------------------------------------------------
def test_gains_solve_each_subsystems_riccati_equation(model):
    """K = R^-1 B^T S with S from scipy's CARE on the note's subsystem matrices (Q = R = I)."""
    c = Platform3dLqr(Platform3dLqrParams(), model)
    nl = model.note_linearization()
    for states, inputs, design in ((nl.in_plane_states, nl.in_plane_inputs, c.design.in_plane),
                                   (nl.out_of_plane_states, nl.out_of_plane_inputs,
                                    c.design.out_of_plane)):
        a = nl.a_nd[np.ix_(states, states)]
        b = nl.b_nd[np.ix_(states, inputs)]
        s = sla.solve_continuous_are(a, b, np.eye(6), np.eye(2))
        np.testing.assert_allclose(design.K, b.T @ s, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(c.design.gain_nd[np.ix_(inputs, states)], b.T @ s,
                                   rtol=1e-8, atol=1e-10)
        assert np.all(np.linalg.eigvals(a - b @ design.K).real < 0)


def test_full_loop_poles_are_the_subsystems_poles_when_h2_is_zero(model):
    """h2 = 0 decouples the subsystems (note), so A - B K of the 12-state model has exactly the
    poles of the two designs."""
    c = Platform3dLqr(Platform3dLqrParams(), model)
    both = np.concatenate((c.design.in_plane.closed_loop_poles,
                           c.design.out_of_plane.closed_loop_poles))
    key = lambda p: (round(p.real, 8), round(p.imag, 8))  # noqa: E731
    np.testing.assert_allclose(sorted(c.design.closed_loop_poles, key=key), sorted(both, key=key),
                               atol=1e-9)


def test_command_is_the_note_gain_mapped_to_si(model):
    """u_SI = U_s (-K_nd) S (x - x_eq).

    Tension modulation = -m l_c omega^2 u_T, torques I_xi omega^2 u."""
    c = Platform3dLqr(Platform3dLqrParams(), model)
    nl = model.note_linearization()
    rng = np.random.default_rng(3)
    dx = rng.normal(size=12) * np.r_[0.5, [1e-3] * 5, 1e-4, [1e-7] * 5]
    x = nl.x_eq + dx
    u = c.command_at(x[:6], x[6:], model.params.orbit_rate_rad_s).values
    p = model.params
    w, l_c = p.orbit_rate_rad_s, p.reference_length_m
    m, i_xi = p.subsatellite_mass_kg, p.roll_inertia_kg_m2
    x_nd = dx / np.r_[l_c, [1.0] * 5, l_c * w, [w] * 5]
    u_nd = -c.design.gain_nd @ x_nd
    np.testing.assert_allclose(u, u_nd * np.r_[-m * l_c * w**2, [i_xi * w**2] * 3], rtol=1e-12)


def test_in_plane_is_faster_than_out_of_plane(model):
    """The note: the out-of-plane subsystem takes much longer to reach equilibrium. Our Q = R = I
    design: its least-damped mode is 7 times slower."""
    c = Platform3dLqr(Platform3dLqrParams(), model)
    fast, slow = c.design.least_damped("in_plane"), c.design.least_damped("out_of_plane")
    assert slow.real > fast.real and fast.real / slow.real > 5


def test_least_damped_mode_picks_the_oscillatory_pole_with_largest_real_part():
    assert least_damped_mode([-3.0, -1 + 2j, -1 - 2j, -0.5 + 1j, -0.5 - 1j, -0.1]) == -0.5 + 1j
    assert least_damped_mode([-1.0, -2.0]) is None


def test_weight_study_tends_to_the_design_point(model):
    """The study's curve for R = I passes through the design's least-damped mode at Q = I."""
    c = Platform3dLqr(Platform3dLqrParams(), model)
    values = c.weight_study([0.1, 1.0, 10.0], [1.0], "out_of_plane")
    assert values[0, 1] == pytest.approx(c.design.least_damped("out_of_plane").real, rel=1e-12)
    assert values[0, 0] > values[0, 1] > values[0, 2]  # more state weight, more damping


def test_without_offset_the_out_of_plane_swing_is_out_of_reach():
    """Note, concluding remarks: with no attachment offset the platform's rotation does not
    affect the out-of-plane swing: the LQR refuses, naming the input set and the mode."""
    m0 = Platform3D(Platform3DParams(attachment_offset_roll_m=0.0))
    with pytest.raises(ParameterError, match="roll and yaw torques") as info:
        Platform3dLqr(Platform3dLqrParams(), m0)
    assert "unreachable" in str(info.value)


@pytest.mark.parametrize("field, value, words", [
    ("in_plane_state_weights",
     [[1, 2, 0, 0, 0, 0], [2, 1, 0, 0, 0, 0]]
     + [[0] * i + [1] + [0] * (5 - i) for i in range(2, 6)],
     "positive semidefinite"),
    ("out_of_plane_input_weights", [1.0, 0.0], "positive definite"),
    ("in_plane_state_weights", [1.0, 1.0], "6 numbers"),
    ("degree_of_stability", -1.0, ">= 0"),
    ("design", "joint", "subsystems"),
])
def test_bad_weights_are_named(model, field, value, words):
    with pytest.raises(ParameterError, match=words) as info:
        build_platform_controller({field: value}, model)
    assert field in str(info.value)


def test_coupled_design_for_an_offset_along_the_pitch_axis():
    """h2 != 0 couples the subsystems (note); the 12-state design stabilises the coupled model."""
    m2 = Platform3D(Platform3DParams(attachment_offset_pitch_m=5.0, roll_inertia_kg_m2=5.5e6))
    c = build_platform_controller({"design": "coupled"}, m2)
    assert c.design.coupled is not None and np.all(c.design.closed_loop_poles.real < 0)


# ---- estimator ----------------------------------------------------------------------------------
def test_estimator_refuses_an_unobservable_output_set(model):
    """Measuring the pitch alone sees nothing of the out-of-plane motion (h2 = 0 decouples it)."""
    with pytest.raises(ParameterError, match="unobservable") as info:
        build_platform_controller({"feedback": "estimate",
                                   "estimator": {"measured_coordinates": ["theta"]}}, model, 10.0)
    assert "measured_coordinates" in str(info.value)


def test_estimator_refuses_unknown_coordinates_and_bad_weights(model):
    with pytest.raises(ParameterError, match="unknown"):
        build_platform_controller({"feedback": "estimate",
                                   "estimator": {"measured_coordinates": ["l", "beta"]}},
                                  model, 10.0)
    with pytest.raises(ParameterError, match="positive definite"):
        build_platform_controller({"feedback": "estimate",
                                   "estimator": {"measurement_weights": [1e-6] * 7 + [0.0]}},
                                  model, 10.0)
    with pytest.raises(ParameterError, match="feedback: estimate"):
        build_platform_controller({"estimator": {}}, model)


def test_estimator_poles_are_inside_the_unit_circle(model):
    c = build_platform_controller({"feedback": "estimate"}, model, 10.0)
    d = c.estimator.design
    z = np.linalg.eigvals((np.eye(12) - d.gain @ d.c) @ d.a_d)
    assert np.abs(z).max() < 1.0
    # the default weights put every estimator pole left of the slowest LQR pole
    assert c.estimator.poles.real.max() < c.feedback.design.closed_loop_poles.real.max()


def test_measurement_coordinates_must_agree_with_the_estimator():
    text = _variant(ESTIMATOR_SCENARIO, measurement={"coordinates": ["l", "theta"]})
    with pytest.raises(ScenarioError, match="measured_coordinates"):
        parse_scenario(text)


def test_measurement_section_refuses_unknown_keys_and_negative_noise():
    with pytest.raises(ScenarioError, match="unknown"):
        parse_scenario(_variant(ESTIMATOR_SCENARIO, measurement={"noise": {}}))
    with pytest.raises(ParameterError, match="measurement.noise_std.l"):
        parse_scenario(_variant(ESTIMATOR_SCENARIO, measurement={"noise_std": {"l": -1.0}}))


@pytest.fixture(scope="module")
def runs():
    """The full-state and the estimator runs of the note's transient, in process (12 h)."""
    full = load_scenario(LQR_SCENARIO)
    est = load_scenario(ESTIMATOR_SCENARIO)
    return full, run_inprocess(full), est, run_inprocess(est)


def test_in_plane_settles_before_out_of_plane_in_the_nonlinear_run(runs):
    full, record, _, _ = runs
    metrics = platform3d_metrics(RunData.from_record(record), full, full.build_model())
    assert metrics["in_plane_settling_time_s"] < metrics["out_of_plane_settling_time_s"]
    assert metrics["settling_time_ratio"] > 2  # "much more time" (note)


def test_with_the_estimator_and_no_noise_the_response_converges_to_the_full_state_one(runs):
    full, record_full, est, record_est = runs
    q_full = np.array([s["q"] for s in record_full.states])
    q_est = np.array([s["q"] for s in record_est.states])
    eq = full.build_model().equilibrium.q
    scale = np.r_[100.0, [1.0] * 5]  # note's units: eps and angles
    gap = np.abs((q_est - q_full) / scale).max(axis=1)
    assert gap[0] == 0.0
    # the gap the estimation error opens closes again, as the slowest closed-loop mode decays
    # (out-of-plane, -0.052 omega: a factor exp(-0.052 omega 6 h) = 0.29 from 6 h to 12 h)
    assert gap[-1] < 0.02 * gap.max()
    assert gap[-1] < 0.5 * gap[len(gap) // 2]
    # and the estimate itself converges to the state (zero noise: the error dynamics are stable)
    data = RunData.from_record(record_est)
    metrics = platform3d_metrics(data, est, est.build_model())
    assert metrics["estimate_error_initial"] == pytest.approx(0.05, rel=1e-9)  # unmeasured swings
    assert metrics["estimate_error_final"] < 1e-9
    assert np.abs((q_full[-1] - eq) / scale).max() < 1e-3


def test_sensor_noise_has_the_configured_statistics(tmp_path):
    """The sim's noise: zero mean, the configured standard deviation, repeatable by seed."""
    text = _variant(ESTIMATOR_SCENARIO, duration_s=20000.0,
                    measurement={"coordinates": ["l", "theta", "phi", "psi"],
                                 "noise_std": {"l": 0.1, "theta": 1.0e-3},
                                 "rate_noise_std": {"psi": 1.0e-6}, "seed": 7})
    scenario = parse_scenario(text)
    a, b = run_inprocess(scenario), run_inprocess(scenario)
    q = np.array([s["q"] for s in a.states])
    m = np.array([s["q"] for s in a.measurements])
    rate = np.array([s["q_dot"] for s in a.states])
    m_rate = np.array([s["q_dot"] for s in a.measurements])
    n = len(m)  # 2001 samples: the sample std is within 3.2 % of the true one (2 sigma)
    err = m - q[:, [0, 1, 3, 4]]
    np.testing.assert_allclose(err.std(axis=0)[:2], [0.1, 1.0e-3], rtol=0.05)
    assert np.all(err[:, 2:] == 0.0)
    assert abs(err[:, 0].mean()) < 3 * 0.1 / np.sqrt(n)
    assert np.std(m_rate[:, 3] - rate[:, 4]) == pytest.approx(1.0e-6, rel=0.05)
    assert [s["q"] for s in a.measurements] == [s["q"] for s in b.measurements]
    # the noisy loop still converges (to the noise floor)
    metrics = platform3d_metrics(RunData.from_record(a), scenario, scenario.build_model())
    assert metrics["estimate_error_final"] < 0.05
