"""elevator model (Modi, Bachmann & Misra 1993, seed 000) against the paper's printed poles and
Appendix III entries (as transcribed in docs/elevator_source_notes.md), closed forms, and its own
integrals. The sympy generator is not run here (too slow); its hash is checked instead."""

import hashlib
import math
import pathlib

import numpy as np
import pytest

from tether_sim.core import IntegratorSettings, Plant
from tether_base.errors import ParameterError
from tether_sim.models.elevator import generated as gen
from tether_sim.models.elevator import (
    Elevator, ElevatorParams, LengthProfile, crawl_tensions, equilibrium_tensions)

U0 = np.zeros(4)


@pytest.fixture(scope="module")
def free():
    return Elevator(ElevatorParams())


@pytest.fixture(scope="module")
def locked():
    return Elevator(ElevatorParams(offset="locked"))


def test_generated_code_is_up_to_date():
    src = pathlib.Path(gen.__file__).with_name("derivation.py").read_bytes()
    assert hashlib.sha256(src).hexdigest() == gen.GENERATOR_SHA256, (
        "rerun: python -m tether_sim.models.elevator.derivation")


def _distinct(poles):
    """Distinct magnitudes, split into oscillatory (imag) and real roots, in units of n."""
    im = sorted({round(abs(z.imag), 6) for z in poles if abs(z.imag) > 1e-6})
    re = sorted({round(abs(z.real), 6) for z in poles if abs(z.real) > 1e-6})
    return im, re


def test_open_loop_poles_at_5km(free, locked):
    # paper sec. 4 (notes 1.4): locked +/-1.732j, +/-5.303j, +/-27.257j;
    # free +/-1.732j, +/-5.312j, +/-28.816j, +/-27.223 (real)
    im, re = _distinct(locked.open_loop_poles(5e3, 5e3))
    assert im[0] == pytest.approx(1.732, abs=6e-4)
    assert im[1] == pytest.approx(5.303, abs=6e-4)
    # The paper's third locked pole 27.257j does not come out: the model gives 7.280j (notes 1.4,
    # 6 item 1: no attachment distance reproduces 27.257 while keeping 5.303; most likely a
    # misprint of 7.257j). Asserted as the model gives it, not adjusted.
    assert im[2] == pytest.approx(7.2797, abs=1e-3)
    assert re == []
    im, re = _distinct(free.open_loop_poles(5e3, 5e3))
    assert im == pytest.approx([1.732, 5.312, 28.816], rel=2e-4)
    assert re == pytest.approx([27.223], rel=2e-4)


def test_unstable_root_grows_with_length_and_elevator_mass(free):
    # paper sec. 4: the real pair "moves further to the right as the tether length or elevator
    # mass is increased"
    def real_root(model, l):
        return max(model.open_loop_poles(l / 2, l / 2).real)
    roots = [real_root(free, l) for l in (1e3, 5e3, 10e3)]
    assert roots[0] < roots[1] < roots[2]
    heavy = Elevator(ElevatorParams(elevator_mass_kg=10000.0))
    assert real_root(heavy, 10e3) > roots[2]
    # notes 7.1 (ours): 500 m/500 m gives 6.846, 5 km/5 km with m2 = 10 t gives 29.480
    assert roots[0] == pytest.approx(6.846, abs=2e-3)
    assert real_root(heavy, 10e3) == pytest.approx(29.480, abs=2e-3)


def test_mass_matrix_symmetric_positive_definite_at_random_states(free):
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = np.r_[rng.uniform(-math.pi, math.pi, 3), rng.uniform(-50, 50), rng.uniform(5, 9e3, 2)]
        m = np.array(gen.mass_matrix(*q, free.prm)).reshape(6, 6)
        assert np.allclose(m, m.T, rtol=1e-12, atol=0)
        assert np.all(np.linalg.eigvalsh(m) > 0)


def test_gyroscopic_matrix_vanishes_in_stationkeeping(free):
    # notes 4.2 and 6 item 16: every C entry is proportional to l', so in stationkeeping C = 0,
    # which is (trivially) the skew-symmetric matrix sec. 2.4 mentions
    _, c, _, _, _ = free.theta_form(5e3, 5e3)
    assert np.all(c == 0.0)
    _, c, _, _, _ = free.theta_form(5e3, 5e3, -4.4, 4.4)
    assert not np.allclose(c, -c.T)  # with crawl it is not skew (notes 6 item 16)


def test_finite_difference_linearization_equals_generated_matrices(free):
    # stationkeeping: the nonlinear right-hand side, differenced, equals the state-space form of
    # the generated theta-form M q'' + K q = B~ u~ (q' = q_dot/n, q'' = q_ddot/n^2, u~ = u/n^2)
    n = free.params.orbit.mean_motion_rad_s
    x0 = free.initial_state()
    a, b = free.linearize(x0, U0)
    mm, cc, kk, pp, bb = free.theta_form(5e3, 5e3)
    minv = np.linalg.inv(mm)
    rows = slice(6, 10)  # accelerations of psi, alpha, gamma, x
    assert np.allclose(a[rows, 0:4], -minv @ kk * n**2, rtol=1e-6, atol=1e-9 * n**2)
    assert np.allclose(a[rows, 6:10], 0.0, atol=1e-9 * n)
    assert np.allclose(b[rows], minv @ bb, rtol=1e-6, atol=1e-14)
    assert np.allclose(free.rhs(0.0, x0, U0)[rows], 0.0, atol=1e-16)


def test_crawl_linearization_equals_differenced_nonlinear_equations(free):
    # with a crawl, q = 0 is no equilibrium (P != 0), so difference the generated nonlinear
    # residual E = M_fl l'' + h_f (theta form: thetadot = grav = 1, free q_ddot = 0) directly
    prm = free.prm
    l, lp, lpp = np.array([4e3, 6e3]), np.array([-4.4, 4.4]), np.array([0.3, -0.3])
    mm, cc, kk, pp, _ = free.theta_form(*l, *lp, *lpp)

    def residual(q4, qp4):
        q = np.r_[q4, l]
        m = np.array(gen.mass_matrix(*q, prm)).reshape(6, 6)
        h = np.array(gen.bias_vector(*q, *np.r_[qp4, lp], 1.0, 0.0, 1.0, prm))
        return (m[:, 4:] @ lpp + h)[:4]

    z = np.zeros(4)
    eps = 1e-6
    k_fd = np.column_stack([(residual(z + eps * e, z) - residual(z - eps * e, z)) / (2 * eps)
                            for e in np.eye(4)])
    c_fd = np.column_stack([(residual(z, z + eps * e) - residual(z, z - eps * e)) / (2 * eps)
                            for e in np.eye(4)])
    assert np.allclose(k_fd, kk, rtol=1e-7, atol=1e-6 * np.abs(kk).max())
    assert np.allclose(c_fd, cc, rtol=1e-7, atol=1e-6 * np.abs(cc).max())
    assert np.allclose(residual(z, z), pp, rtol=1e-12)


def test_appendix_iii_entries(free):
    # notes 4.1-4.5 (App. III, legible entries), evaluated by hand from the printed formulas
    pr = free.params
    m0, m1, m2, m3 = (pr.station_mass_kg, pr.trolley_mass_kg, pr.elevator_mass_kg,
                      pr.platform_mass_kg)
    tot = m0 + m1 + m2 + m3
    m123, m23 = m1 + m2 + m3, m2 + m3
    mu1, mu2, mu3 = m123 / tot, m23 / tot, m3 / tot
    yb, l1, l2, l1p, l2p = pr.attachment_distance_m, 4e3, 3e3, -2.0, 1.5
    mm, cc, kk, pp, bb = free.theta_form(l1, l2, l1p, l2p)
    bracket = (m23 * (1 - mu1) * l1 * yb + m3 * (1 - mu1) * l2 * yb + m3 * (1 - mu2) * l1 * l2)
    m11 = (pr.station_inertia_z_kg_m2 + m123 * (1 - mu1) * yb**2 + m23 * (1 - mu2) * l1**2
           + m3 * (1 - mu3) * l2**2 + 2 * bracket)
    k11 = 3 * (pr.station_inertia_x_kg_m2 - pr.station_inertia_y_kg_m2 + m123 * (1 - mu1) * yb**2
               + m23 * (1 - mu2) * l1**2 + m3 * (1 - mu3) * l2**2 + 2 * bracket)
    m14 = m123 * (1 - mu1) * yb + m23 * (1 - mu1) * l1 + m3 * (1 - mu1) * l2
    c11 = 2 * (m23 * (1 - mu1) * l1p * yb + m3 * (1 - mu1) * l2p * yb + m23 * (1 - mu2) * l1 * l1p
               + m3 * (1 - mu2) * (l1 * l2p + l2 * l1p) + m3 * (1 - mu3) * l2 * l2p)
    c42 = 2 * m23 * (1 - mu1) * l1p
    p4 = 2 * (m23 * (1 - mu1) * l1p + m3 * (1 - mu1) * l2p)
    checks = {
        "M11": (mm[0, 0], m11), "M14": (mm[0, 3], m14), "M23": (mm[1, 2], m3 * (1 - mu2) * l1 * l2),
        "M44": (mm[3, 3], m123 * (1 - mu1)), "K11": (kk[0, 0], k11), "K14": (kk[0, 3], 3 * m14),
        "K21": (kk[1, 0], 3 * (m23 * (1 - mu1) * l1 * yb + m23 * (1 - mu2) * l1**2
                               + m3 * (1 - mu2) * l1 * l2)),
        "K44": (kk[3, 3], 0.0), "C11": (cc[0, 0], c11), "C42": (cc[3, 1], c42), "P4": (pp[3], p4),
        "B11": (bb[0, 0], yb + l1), "B12": (bb[0, 1], yb + l1 + l2), "B13": (bb[0, 2], 1.0),
        "B22": (bb[1, 1], l1), "B32": (bb[2, 1], l2), "B44": (bb[3, 3], 1.0),
        # not legible in the OCR; the paper's Q_psi F_x ybar term (notes 6.10)
        "B14": (bb[0, 3], yb),
    }
    for name, (got, want) in checks.items():
        assert got == pytest.approx(want, rel=1e-12, abs=1e-9), name


def test_k22_equals_equilibrium_tension_moment(free):
    # notes 4.3 (ours): K22 = T1 l1 / thetadot^2 at rest
    n = free.params.orbit.mean_motion_rad_s
    _, _, kk, _, _ = free.theta_form(5e3, 5e3)
    t1, _ = free.tensions(free.initial_state(), U0)
    assert kk[1, 1] == pytest.approx(t1 * 5e3 / n**2, rel=1e-10)


def test_equilibrium_tensions_at_5km(free):
    # closed form (ours, from the l1, l2 Lagrange equations at rest, all angles zero):
    # T1 = 3 n^2 [W12 ybar + W22 l1 + W23 l2], T2 = 3 n^2 [W13 ybar + W23 l1 + W33 l2]
    t1, t2 = free.tensions(free.initial_state(), U0)
    c1, c2 = equilibrium_tensions(free.params, 5e3, 5e3)
    assert (t1, t2) == pytest.approx((c1, c2), rel=1e-12)
    # notes 7.2 (ours) quote 449.4 N and 363.6 N with n = 2 pi / 5556 s; with the Kepler rate of
    # a 400 km orbit (n = 1.1314e-3 rad/s) the same formula gives 449.8 N and 363.9 N
    assert (t1, t2) == pytest.approx((449.8, 363.9), abs=0.05)
    assert free.slack_margin(free.initial_state(), U0) == pytest.approx(t2)


def test_crawl_tensions_closed_form_and_the_slack_onset_of_fig_13():
    """On the Fig. 9 profile the rigid constraint forces at zero angles equal crawl_tensions
    (closed form, ours). At the start of the exponential deceleration of the 1 km / 1 m/s
    retrieval (Fig. 13) l1'' jumps from 0 to c^2 l1 = V^2 / l_exp = 0.01 m/s^2, and
    m2 (1 - mu2) l1'' = 46.5 N exceeds the 40.7 N at-rest tension: segment 1 goes slack whatever
    the controller does (thrusters and offset act normal to the segments)."""
    from tether_sim.models.elevator.crawl_profile import CrawlProfile

    crawl = CrawlProfile(tether_length_m=1000.0, max_speed_m_s=1.0)
    model = Elevator(ElevatorParams(tether_length_m=1000.0,
                                    length_profile=crawl.to_length_profile()))
    t_decel = sum(crawl.phase_durations_s[:2])
    for t in (10.0, 500.0, t_decel - 1.0, t_decel + 0.5, t_decel + 20.0, t_decel + 200.0):
        l1, _, a1, l2, _, a2 = model.params.profile.evaluate(t)
        x = model.initial_state(time_s=t)
        assert model.tensions(x, U0) == pytest.approx(crawl_tensions(model.params, l1, l2, a1, a2),
                                                      rel=1e-9, abs=1e-9)
    l1, _, a1, l2, _, a2 = model.params.profile.evaluate(t_decel + 1e-6)
    assert l1 == pytest.approx(100.0) and a1 == pytest.approx(0.01)
    t1, _ = crawl_tensions(model.params, l1, l2, a1, a2)
    assert t1 == pytest.approx(equilibrium_tensions(model.params, l1, l2)[0] - 46.5, abs=0.1)
    assert t1 == pytest.approx(-5.8, abs=0.05)


def test_jacobi_integral_conserved_uncontrolled_stationkeeping(locked):
    # circular orbit, rigid tether, constant lengths: no explicit time dependence, so the Jacobi
    # integral is exact (module docstring); 5 deg disturbances (notes 1.6)
    deg = math.pi / 180
    x0 = locked.initial_state(psi_rad=5 * deg, alpha_rad=5 * deg, gamma_rad=10 * deg)
    plant = Plant(locked, x0, 100.0, IntegratorSettings(rtol=1e-12, atol=1e-12, max_step_s=20.0))
    e0, _ = locked.energy(x0)
    period = locked.params.orbit.period_s
    drift = 0.0
    for _ in range(int(3 * period / 100.0)):
        plant.advance(U0)
        drift = max(drift, abs(locked.energy(plant.x)[0] - e0) / abs(e0))
    assert drift < 1e-9
    assert max(abs(plant.x[:3])) > 1 * deg  # it really librated


def test_elastic_mode_starts_at_rest_with_rigid_tensions():
    model = Elevator(ElevatorParams(tether_mode="elastic"))
    x0 = model.initial_state()
    t1, t2 = model.tensions(x0, U0)
    assert (t1, t2) == pytest.approx(equilibrium_tensions(model.params, 5e3, 5e3), rel=1e-3)
    assert np.allclose(model.rhs(0.0, x0, U0)[6:12], 0.0, atol=1e-9)


@pytest.mark.parametrize("field, kwargs", [
    ("station_mass_kg", {"station_mass_kg": -1.0}),
    ("elevator_mass_kg", {"elevator_mass_kg": -5.0}),
    ("attachment_distance_m", {"attachment_distance_m": 0.0}),
    ("tether_length_m", {"tether_length_m": 0.0}),
    ("tether_mode", {"tether_mode": "stretchy"}),
])
def test_bad_parameters_name_the_field(field, kwargs):
    with pytest.raises(ParameterError) as err:
        ElevatorParams(**kwargs)
    assert err.value.field == field


def test_length_profile_packed_phases_continuous():
    # Fig. 9 shape (notes 1.2): 10 km, V = 5 m/s, l_exp = 1 km, l0 = 10 m; speed continuous
    lt, v, lexp, l0 = 10e3, 5.0, 1e3, 10.0
    c = v / lexp
    t1 = math.log(lexp / l0) / c
    t2 = t1 + (lt - 2 * lexp) / v
    prof = LengthProfile(((0.0, lt, 0.0, -l0, c, 0.0, 0.0, l0, c),
                          (t1, lt - lexp, -v, 0.0, 0.0, lexp, v, 0.0, 0.0),
                          (t2, 0.0, 0.0, lexp, -c, lt, 0.0, -lexp, -c)))
    for tb in (t1, t2):
        before, after = prof.evaluate(tb - 1e-9), prof.evaluate(tb)
        assert before[0] == pytest.approx(after[0], abs=1e-6)
        assert before[1] == pytest.approx(after[1], abs=1e-6)
    assert prof.evaluate(t1 + 10.0)[1] == pytest.approx(-v)
    assert (t2 + t1) / Elevator().params.orbit.period_s == pytest.approx(0.62, abs=0.01)


def test_poles_command_reports_the_printed_poles_and_the_trends(capsys):
    """`tethersim poles` (issue 3: poles for other lengths and masses by a command): the paper's
    5 km values (sec. 4) and the unstable root growing with length and elevator mass."""
    from tether_sim.cli import main

    assert main(["poles", "--l1-m", "5000", "500", "--l2-m", "5000", "500",
                 "--offset", "free"]) == 0
    out = capsys.readouterr().out
    assert "1.7318j" in out and "5.3116j" in out and "28.8144j" in out
    roots = [float(line.rsplit("unstable root ", 1)[1].rstrip(")")) for line in out.splitlines()
             if "unstable root" in line]
    assert roots == pytest.approx([27.2212, 6.8462], abs=1e-4)
    assert main(["poles", "--offset", "free", "--elevator-mass-kg", "10000"]) == 0
    heavy = float(capsys.readouterr().out.rsplit("unstable root ", 1)[1].split(")")[0])
    assert heavy == pytest.approx(29.480, abs=1e-3) and heavy > roots[0]
    with pytest.raises(SystemExit) as refused:  # a negative length: refused while parsing
        main(["poles", "--l1-m", "-5"])
    assert refused.value.code == 2
    assert "argument --l1-m: '-5' is not allowed" in capsys.readouterr().err
    assert main(["poles", "--l1-m", "1e9"]) == 2  # positive, beyond the model's bound
    assert "tether_length_m = 1000005000.0 is not allowed" in capsys.readouterr().err
