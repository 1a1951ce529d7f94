"""dumbbell3d against closed forms: libration frequencies, integrals of motion, Lagrange's
equations from Abel's Lagrangian (eq. 4.4), Kepler's orbit, drag loads."""

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from tether_sim.core import IntegratorSettings, Plant
from tether_base.errors import ParameterError, ScenarioError
from tether_sim.models import build_model
from tether_sim.models.dumbbell3d.model import (
    DragParams, Dumbbell3D, Dumbbell3DParams, OrbitParams, _GL_NODES, _GL_WEIGHTS,
    drag_force_on_subsatellite,
)

R_M = 1.0e5


def equilibrium_rate_mode(model, r=R_M):
    """Radial equilibrium on a circular orbit: EA (r - l)/l = 3 m n^2 r (Abel eq. 4.1 at rest)."""
    n = model.params.orbit.mean_motion_rad_s
    tension = 3 * model.params.subsatellite_mass_kg * n**2 * r
    ea = model.params.tether_axial_stiffness_N
    return model.initial_state(r_m=r, unstretched_length_m=ea * r / (ea + tension))


def zero_crossing_period(t, y):
    idx = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    return np.mean(np.diff(tc))


@pytest.fixture(scope="module")
def rate_model():
    return Dumbbell3D(Dumbbell3DParams(reel_mode="rate"))


def test_linearized_libration_frequencies(rate_model):
    # closed form (Abel eq. 4.1 linearized): theta'' + 3 theta = 0, phi'' + 4 phi = 0
    n = rate_model.params.orbit.mean_motion_rad_s
    x0 = equilibrium_rate_mode(rate_model)
    a, b = rate_model.linearize(x0, np.zeros(2))
    assert np.allclose(rate_model.rhs(0.0, x0, np.zeros(2))[:6], 0.0, atol=1e-12)
    idx = [0, 1, 3, 4]  # theta, phi, theta_dot, phi_dot decouple from r at equilibrium
    freqs = np.sort(np.abs(np.linalg.eigvals(a[np.ix_(idx, idx)]).imag)) / n
    assert freqs[[0, 2]] == pytest.approx([math.sqrt(3), 2.0], rel=1e-6)


def test_simulated_libration_periods_within_half_percent(rate_model):
    n = rate_model.params.orbit.mean_motion_rad_s
    period = 2 * math.pi / n
    x0 = equilibrium_rate_mode(rate_model)
    x0[0], x0[1] = 0.01, 0.01  # small in-plane and out-of-plane angles
    plant = Plant(rate_model, x0, 20.0, IntegratorSettings(rtol=1e-10, atol=1e-12, max_step_s=20.0))
    t, th, ph = [], [], []
    for _ in range(int(4 * period / 20.0)):
        plant.advance(np.zeros(2))
        t.append(plant.t)
        th.append(plant.x[0])
        ph.append(plant.x[1])
    t, th, ph = map(np.array, (t, th, ph))
    assert 2 * math.pi / zero_crossing_period(t, th) / n == pytest.approx(math.sqrt(3), rel=5e-3)
    assert 2 * math.pi / zero_crossing_period(t, ph) / n == pytest.approx(2.0, rel=5e-3)


def test_jacobi_integral_conserved_over_ten_orbits_elastic(rate_model):
    # conservative: circular orbit, no drag, no thrust, reel stopped; large angles, stretched
    period = rate_model.params.orbit.period_s
    x0 = equilibrium_rate_mode(rate_model)
    x0[0], x0[1], x0[2] = 0.4, 0.3, x0[2] * 1.0001
    plant = Plant(rate_model, x0, 100.0,
                  IntegratorSettings(rtol=1e-12, atol=1e-12, max_step_s=100.0))
    h0 = rate_model.energy(x0, np.zeros(2))[0]
    worst = 0.0
    for _ in range(int(10 * period / 100.0)):
        plant.advance(np.zeros(2))
        worst = max(worst, abs(rate_model.energy(plant.x, np.zeros(2))[0] - h0) / abs(h0))
    assert worst < 1e-8


def test_jacobi_integral_changes_by_thrust_work(rate_model):
    # dH/dt = Q . q_dot: with an out-of-plane force F the power is F r phi_dot
    x = equilibrium_rate_mode(rate_model)
    x[4] = 1e-4
    u = np.array([0.0, 2.0])
    grad = np.array([(rate_model.energy(x + dx, u)[0] - rate_model.energy(x - dx, u)[0])
                     / (2 * dx.max())
                     for dx in np.eye(x.size) * np.maximum(1e-6, 1e-7 * np.abs(x))])
    h_dot = grad @ rate_model.rhs(0.0, x, u)
    assert h_dot == pytest.approx(2.0 * x[2] * x[4], rel=1e-5)


def test_equations_match_lagrange_from_abel_lagrangian():
    """Symbolic Euler-Lagrange equations of Abel's Lagrangian (eq. 4.4, dimensional, elliptic)."""
    t = sp.symbols("t")
    m, mu, p, e, ea = sp.symbols("m mu p e EA", positive=True)
    th, ph, r, f = (sp.Function(s)(t) for s in ("theta", "phi", "r", "f"))
    f_dot = sp.sqrt(mu / p**3) * (1 + e * sp.cos(f)) ** 2
    mu_r3 = mu / p**3 * (1 + e * sp.cos(f)) ** 3
    lag = (sp.Rational(1, 2) * m * (r.diff(t) ** 2 + r**2 * ph.diff(t) ** 2
                                    + r**2 * sp.cos(ph) ** 2 * (th.diff(t) + f_dot) ** 2)
           + sp.Rational(1, 2) * m * mu_r3 * r**2 * (3 * sp.cos(th) ** 2 * sp.cos(ph) ** 2 - 1))
    tension, thrust = sp.symbols("T F")
    forces = {r: -tension, th: 0, ph: thrust * r}
    acc = {}
    for q in (th, ph, r):
        eq = sp.diff(lag.diff(q.diff(t)), t) - lag.diff(q) - forces[q]
        eq = eq.subs(sp.Derivative(f, t), f_dot)
        # each equation is linear in its own second derivative and has no other one (the
        # kinetic energy is diagonal), so q'' = -eq(q''=0) / (d eq / d q''): what sp.solve
        # finds, in 0.2 s instead of 80 s
        q_dd = q.diff(t, 2)
        assert sp.diff(eq, q_dd, 2) == 0
        assert not eq.has(*(c.diff(t, 2) for c in (th, ph, r) if c is not q))
        acc[q] = -eq.subs(q_dd, 0) / eq.diff(q_dd)
    syms = sp.symbols("th ph r thd phd rd f")
    subs_order = lambda ex: ex.subs(  # noqa: E731
        {th.diff(t): syms[3], ph.diff(t): syms[4], r.diff(t): syms[5]}).subs(
        {th: syms[0], ph: syms[1], r: syms[2], f: syms[6]})
    fns = {q: sp.lambdify((*syms, m, mu, p, e, tension, thrust), subs_order(acc[q])) for q in acc}
    model = Dumbbell3D(Dumbbell3DParams(
        orbit=OrbitParams(semi_major_axis_m=8.0e6, eccentricity=0.1)))
    rng = np.random.default_rng(1)
    for _ in range(5):
        x = np.array([rng.uniform(-1, 1), rng.uniform(-0.8, 0.8), rng.uniform(1e3, 1e5),
                      rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3), rng.uniform(-5, 5),
                      rng.uniform(0, 2 * math.pi)])
        u = np.array([rng.uniform(0, 300), rng.uniform(-5, 5)])
        xdot = model.rhs(0.0, x, u)
        pk = model.packed
        args = (*x, pk[0], pk[2], pk[3], pk[4], u[0], u[1])
        assert xdot[3] == pytest.approx(float(fns[th](*args)), rel=1e-9, abs=1e-15)
        assert xdot[4] == pytest.approx(float(fns[ph](*args)), rel=1e-9, abs=1e-15)
        assert xdot[5] == pytest.approx(float(fns[r](*args)), rel=1e-9, abs=1e-12)


def test_true_anomaly_follows_kepler_over_one_orbit():
    # closed form: after one period the true anomaly has advanced by exactly 2 pi
    model = Dumbbell3D(Dumbbell3DParams(
        orbit=OrbitParams(semi_major_axis_m=9.0e6, eccentricity=0.2)))
    period = model.params.orbit.period_s
    x0 = model.initial_state(r_m=1e3)
    steps = 1000
    plant = Plant(model, x0, period / steps, IntegratorSettings(rtol=1e-12, atol=1e-12))
    for _ in range(steps):
        plant.advance(np.array([0.0, 0.0]))
    assert plant.x[6] == pytest.approx(2 * math.pi, abs=1e-9)


def test_drag_on_subsatellite_and_tether_matches_quadrature():
    drag = DragParams()
    model = Dumbbell3D(Dumbbell3DParams(drag=drag))
    o = model.params.orbit
    n = o.mean_motion_rad_s
    r = 20e3
    x = model.initial_state(r_m=r)
    force = drag_force_on_subsatellite(x, model.packed, _GL_NODES, _GL_WEIGHTS)
    big_r = o.semi_major_axis_m

    def rho(h):  # Abel eq. (4.34)
        return drag.reference_density_kg_m3 * math.exp(
            (drag.reference_altitude_m - h) / drag.scale_height_m)

    # the subsatellite, straight below at rest in the orbiting frame, moves at n (R - r)
    v_sub = n * (big_r - r)
    expected = -0.5 * drag.subsatellite_drag_coefficient * drag.subsatellite_area_m2 * rho(
        big_r - r - o.earth_radius_m) * v_sub**2
    tether, _ = quad(lambda s: (s / r) * 0.5 * drag.tether_drag_coefficient * drag.tether_diameter_m
                     * rho(big_r - s - o.earth_radius_m) * (n * (big_r - s)) ** 2,
                     0, r, epsrel=1e-12)
    assert force[1] == pytest.approx(expected - tether, rel=1e-8)
    assert abs(force[0]) < 1e-12 * abs(force[1]) and abs(force[2]) < 1e-12 * abs(force[1])


@pytest.mark.parametrize("params, field", [
    ({"subsatellite_mass_kg": -1.0}, "subsatellite_mass_kg"),
    ({"tether_axial_stiffness_N": 0.0}, "tether_axial_stiffness_N"),
    ({"reel_mode": "winch"}, "reel_mode"),
    ({"orbit": {"eccentricity": 1.2}}, "orbit.eccentricity"),
    ({"orbit": {"semi_major_axis_m": 6.0e6}}, "orbit.semi_major_axis_m"),
])
def test_bad_parameters_name_the_field(params, field):
    with pytest.raises(ParameterError, match=field.replace(".", r"\.")):
        build_model("dumbbell3d", params)


def test_unknown_parameter_and_model_are_named():
    with pytest.raises(ScenarioError, match="mass_kg"):
        build_model("dumbbell3d", {"mass_kg": 1.0})
    with pytest.raises(ScenarioError, match="dumbell3d.*known: .*'dumbbell3d'"):
        build_model("dumbell3d", {})


def test_tension_mode_reports_the_length_that_gives_the_tension():
    model = build_model("dumbbell3d", {})
    x = model.initial_state(r_m=5e4)
    tension, l = model.tension_and_unstretched_length(x, np.array([100.0, 0.0]))
    ea = model.params.tether_axial_stiffness_N
    assert tension == 100.0
    assert ea * (5e4 - l) / l == pytest.approx(100.0, rel=1e-12)
    assert model.tensions(x, np.array([-5.0, 0.0]))[0] == 0.0  # a tether cannot push
