"""The `pumping` model (tether_sim.models.pumping): its equations against Newton's law on each
mass, its exact invariants, the orbital elements, the quasi-equilibrium laws, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tether_base.errors import ParameterError, ScenarioError
from tether_control.pumping import PumpingParams as LawParams
from tether_control.pumping import stage_law
from tether_sim.models.pumping.model import (I_L, I_NU, I_R, I_TH, Pumping, PumpingParams,
                                             end_gravity, orbit_elements)
from tether_base.scenario import parse_scenario

MU = 3.986004418e14


def _model(**kw) -> Pumping:
    return Pumping(PumpingParams(**kw))


def _positions(model: Pumping, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inertial positions of the upper and lower masses from the state (definition of the
    coordinates: C at (r, nu), the tether at the inertial angle nu + theta)."""
    pr = model.params
    r, nu, th, l = x[I_R], x[I_NU], x[I_TH], x[I_L]
    c_pos = r * np.array([math.cos(nu), math.sin(nu)])
    e = np.array([math.cos(nu + th), math.sin(nu + th)])
    return (c_pos + pr.lower_mass_kg / pr.total_mass_kg * l * e,
            c_pos - pr.upper_mass_kg / pr.total_mass_kg * l * e)


@pytest.mark.parametrize("mass_factor", [1.0, 0.25])
def test_equations_are_newtons_law_on_each_mass(mass_factor):
    """Each mass's inertial acceleration, by central differences of its position along an
    accurately integrated trajectory, equals exact point gravity plus the tension along the
    tether: m1 a1 = -mu m1 r1/|r1|^3 - T e, m2 a2 = -mu m2 r2/|r2|^3 + T e. This checks the
    rebuilt equations of motion and the reported tension independently of their derivation."""
    model = _model(mass_factor=mass_factor)
    pr = model.params
    x0 = model.initial_state(r_m=8.0e6, theta_rad=0.6, l_m=1.0e5, theta_dot_rad_s=2e-4,
                             l_dot_m_s=-40.0, r_dot_m_s=3.0)
    u = np.array([-50.0, 0.0])  # the reel accelerating: l_ddot = (u - l_dot)/tau != 0
    h = 0.5
    def state_at(t_s):
        sol = solve_ivp(lambda t, x: model.rhs(t, x, u), (0.0, t_s), x0, method="DOP853",
                        rtol=1e-13, atol=1e-12)
        return sol.y[:, -1]

    def second_difference(step):
        (p1m, p2m), (p1, p2), (p1p, p2p) = (_positions(model, x) for x in
                                            (state_at(-step), x0, state_at(step)))
        return (p1p - 2 * p1 + p1m) / step**2, (p2p - 2 * p2 + p2m) / step**2

    # Richardson: the O(h^2) truncation (the reel's jerk) cancels between h and h/2
    (a1h, a2h), (a1q, a2q) = second_difference(h), second_difference(h / 2)
    a1, a2 = (4 * a1q - a1h) / 3, (4 * a2q - a2h) / 3
    p1, p2 = _positions(model, x0)
    tension = model.tensions(x0, u)[0]
    e = (p1 - p2) / np.linalg.norm(p1 - p2)
    g1 = -MU * p1 / np.linalg.norm(p1) ** 3
    g2 = -MU * p2 / np.linalg.norm(p2) ** 3
    # left: round-off of 8e6 m positions over (h/2)^2 and the integrator's error (~3e-8 m/s^2)
    np.testing.assert_allclose(a1, g1 - tension / pr.upper_mass_kg * e, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a2, g2 + tension / pr.lower_mass_kg * e, rtol=0, atol=1e-7)
    assert tension > 0


def _run(model, x0, u, t_end, rtol=1e-12):
    return solve_ivp(lambda t, x: model.rhs(t, x, u), (0.0, t_end), x0, method="DOP853",
                     rtol=rtol, atol=1e-9, t_eval=np.linspace(0, t_end, 50))


def test_angular_momentum_is_conserved_while_the_reel_moves_and_energy_changes_by_its_work():
    """H about the Earth's centre is an exact invariant (central gravity on each mass, internal
    tension), and E - E0 equals the reel's work integrated by the model (-T l_dot)."""
    model = _model(mass_factor=0.5)
    x0 = model.initial_state(r_m=8.0e6, theta_rad=0.7, l_m=1.0e5, l_dot_m_s=-30.0)
    sol = _run(model, x0, np.array([-60.0, 0.0]), 3000.0)
    u = np.array([-60.0, 0.0])
    e0, h0 = model.energy(x0, u)
    for x in sol.y.T:
        e, h = model.energy(x, u)
        assert abs(h - h0) / abs(h0) < 1e-12
        assert abs((e - e0) - x[8]) / abs(e0) < 1e-12
    assert sol.y[I_L, -1] < 0.5 * x0[I_L]  # the reel did retrieve
    assert abs(sol.y[8, -1]) > 1e5  # and did work (J), so the balance is not 0 = 0


def test_a_couple_changes_h_by_its_impulse_and_e_by_its_work():
    model = _model()
    x0 = model.initial_state(r_m=8.0e6, theta_rad=0.1, l_m=2.0e4)
    u = np.array([0.0, 5.0e4])
    sol = _run(model, x0, u, 600.0)
    e0, h0 = model.energy(x0, u)
    e, h = model.energy(sol.y[:, -1], u)
    assert sol.y[9, -1] == pytest.approx(5.0e4 * 600.0, rel=1e-12)
    assert (h - h0) == pytest.approx(sol.y[9, -1], rel=1e-8)
    assert (e - e0) == pytest.approx(sol.y[8, -1], rel=1e-8)


def test_elements_of_a_keplerian_state():
    """Closed forms: circular r, v = sqrt(mu/r) -> a = r, e = 0; perigee of an ellipse with
    a = 9000 km, e = 0.1 -> r_p = a (1 - e), v_p = sqrt(mu (1 + e)/r_p), p = a (1 - e^2)."""
    el = orbit_elements(8.0e6, 0.0, math.sqrt(MU / 8.0e6**3), MU)
    assert el.semi_major_axis_m == pytest.approx(8.0e6, rel=1e-14)
    assert el.eccentricity == pytest.approx(0.0, abs=1e-14)
    a, ecc = 9.0e6, 0.1
    r_p = a * (1 - ecc)
    v_p = math.sqrt(MU * (1 + ecc) / r_p)
    el = orbit_elements(r_p, 0.0, v_p / r_p, MU)
    assert el.semi_major_axis_m == pytest.approx(a, rel=1e-12)
    assert el.eccentricity == pytest.approx(ecc, rel=1e-12)
    assert el.semi_latus_rectum_m == pytest.approx(a * (1 - ecc**2), rel=1e-12)
    # the same ellipse a quarter orbit later (r_dot != 0): elements unchanged
    nu = math.pi / 2
    p = a * (1 - ecc**2)
    h = math.sqrt(MU * p)
    r = p / (1 + ecc * math.cos(nu))
    el = orbit_elements(r, MU / h * ecc * math.sin(nu), h / r**2, MU)
    assert el.semi_major_axis_m == pytest.approx(a, rel=1e-12)
    assert el.eccentricity == pytest.approx(ecc, rel=1e-10)


def test_a_short_tether_leaves_the_mass_centre_keplerian():
    """As l -> 0 both masses are at C: its orbit is a Kepler ellipse and its elements hold."""
    model = _model()
    x0 = model.initial_state(r_m=8.0e6, l_m=1.0, nu_dot_rad_s=1.05 * math.sqrt(MU / 8.0e6**3))
    sol = _run(model, x0, np.zeros(2), 7000.0)
    el = model.elements_of_states(sol.y.T)
    # what moves them is the integrator's error (rtol 1e-12 over 7000 s; measured 1.2e-12 in a,
    # 1.03e-11 in e here, below 1e-11 on an earlier machine: the last digits follow the CPU's
    # floating-point paths); a 1 m tether's tidal effect is ~(l/r)^2 = 2e-14
    assert np.ptp(el.semi_major_axis_m) / el.semi_major_axis_m[0] < 1e-10
    assert np.ptp(el.eccentricity) < 1e-10


def test_second_order_law_matches_the_exact_quasi_equilibrium_rate():
    """The exact quasi-equilibrium rate (theta_dot = theta_ddot = nu_ddot = 0 in the libration
    equation) is l_dot = r sin(theta)(c1 - c2)/(2 nu_dot). The thesis's new law (eq. 35, second
    order in l/r) errs by O((l/r)^2), the classic law by O(l/r) when the masses differ: the
    ratio of the errors at 20 km and 100 km is (0.2)^2 and 0.2."""
    errors = {}
    for l in (1.0e5, 2.0e4):
        model = _model(mass_factor=0.25)
        x = model.initial_state(r_m=8.0e6, theta_rad=math.radians(45), l_m=l)
        c1, c2, _, _ = end_gravity(x, model.packed)
        exact = x[I_R] * math.sin(x[I_TH]) * (c1 - c2) / (2 * x[5])
        for law in ("mass_factor", "classic"):
            rate = stage_law(x[I_TH], 0.0, l, x[I_R], MU, 0.25, law).rate_m_s(0.0)
            errors[law, l] = abs(rate / exact - 1)
    assert errors["mass_factor", 1e5] < 1e-4 < errors["classic", 1e5]
    assert errors["mass_factor", 2e4] / errors["mass_factor", 1e5] == pytest.approx(0.04, rel=0.1)
    assert errors["classic", 2e4] / errors["classic", 1e5] == pytest.approx(0.2, rel=0.05)


def test_stage_law_solves_its_ode_and_equal_masses_make_both_laws_one():
    law = stage_law(math.radians(45), 100.0, 1.0e5, 8.0e6, MU, 0.25, "mass_factor")
    assert law.length_m(100.0) == 1.0e5
    for t in (500.0, 2000.0):
        dt = 1e-2
        numeric = (law.length_m(t + dt) - law.length_m(t - dt)) / (2 * dt)
        assert numeric == pytest.approx(law.rate_m_s(t), rel=1e-8)
        numeric = (law.rate_m_s(t + dt) - law.rate_m_s(t - dt)) / (2 * dt)
        assert numeric == pytest.approx(law.acceleration_m_s2(t), rel=1e-6)
    new = stage_law(math.radians(-1), 0.0, 1.5e4, 8.0e6, MU, 1.0, "mass_factor")
    classic = stage_law(math.radians(-1), 0.0, 1.5e4, 8.0e6, MU, 1.0, "classic")
    assert new.b_per_m_s == 0.0 and new == classic
    # Arnold's law: l = l0 exp(-3/2 n sin cos t)
    n = math.sqrt(MU / 8.0e6**3)
    assert classic.length_m(1.0e4) == pytest.approx(
        1.5e4 * math.exp(-1.5 * n * math.sin(math.radians(-1)) * math.cos(math.radians(-1)) * 1e4),
        rel=1e-12)


BASE = """
name: bad
model:
  name: pumping
  params: {params}
controller:
  name: pumping
  params: {controller}
initial_state: {initial}
run: {{duration_s: 100.0, control_period_s: 10.0}}
"""


@pytest.mark.parametrize("params,controller,initial,field", [
    ("{mass_factor: 0.0}", "{}", "{r_m: 8000000.0, l_m: 100000.0}", "mass_factor"),
    ("{mass_factor: -1.0}", "{}", "{r_m: 8000000.0, l_m: 100000.0}", "mass_factor"),
    ("{}", "{length_factor: 1.0}", "{r_m: 8000000.0, l_m: 100000.0}", "length_factor"),
    ("{}", "{length_factor: 0.0}", "{r_m: 8000000.0, l_m: 100000.0}", "length_factor"),
    ("{}", "{retrieval_angle_deg: 90.0}", "{r_m: 8000000.0, l_m: 100000.0}", "retrieval_angle_deg"),
    ("{}", "{retrieval_angle_deg: -10.0}", "{r_m: 8000000.0, l_m: 100000.0}",
     "retrieval_angle_deg"),
    ("{}", "{deployment_angle_deg: -90.0}", "{r_m: 8000000.0, l_m: 100000.0}",
     "deployment_angle_deg"),
    ("{}", "{deployment_angle_deg: 5.0}", "{r_m: 8000000.0, l_m: 100000.0}",
     "deployment_angle_deg"),
    ("{}", "{}", "{r_m: 6000000.0, l_m: 100000.0}", "r_m"),
    ("{}", "{}", "{r_m: 6400000.0, l_m: 100000.0}", "r_m"),  # C above, the lower mass inside
    ("{}", "{}", "{r_m: 8000000.0, l_m: 100000.0, theta_deg: 95.0}", "theta"),
])
def test_bad_input_is_a_clear_error(params, controller, initial, field):
    text = BASE.format(params=params, controller=controller, initial=initial)
    with pytest.raises((ParameterError, ScenarioError)) as err:
        parse_scenario(text)
    assert field in str(err.value)


def test_controller_params_defaults_are_the_thesis_mission():
    p = LawParams()
    assert (p.retrieval_angle_deg, p.deployment_angle_deg, p.length_factor) == (45.0, -1.0, 0.15)
