"""LQR design (Modi, Bachmann & Misra 1993, sec. 3.2): closed forms, independent solvers, errors."""

import math

import control
import numpy as np
import pytest
import scipy.linalg as sla
from scipy.signal import place_poles

from tether_control.lqr import (
    GainSchedule, design_lqr, diagonal_weights, pole_criterion, select_inputs,
)
from tether_base.errors import ParameterError
from tether_sim.models.elevator import INPUT_SETS  # the model's named sets, as the LQR reads them

DOUBLE_INT = (np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]))


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def newton_kleinman(A, B, Q, R, iters=60):
    """Independent CARE solver (Kleinman 1968): Lyapunov iterations from a stabilising gain.
    Needed because without slycot python-control's lqr calls the same scipy routine we do."""
    n = A.shape[0]
    K = place_poles(A, B, -1.0 - np.arange(n) - np.abs(np.linalg.eigvals(A)).max()).gain_matrix
    for _ in range(iters):
        S = sla.solve_continuous_lyapunov((A - B @ K).T, -(Q + K.T @ R @ K))
        K_new = np.linalg.solve(R, B.T @ S)
        if np.linalg.norm(K_new - K) <= 1e-14 * np.linalg.norm(K_new):
            break
        K = K_new
    return K_new, S


def random_system(rng, n, m):
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))  # generically controllable
    L = rng.normal(size=(n, n))
    Q = L @ L.T + 0.1 * np.eye(n)
    L = rng.normal(size=(m, m))
    R = L @ L.T + 0.5 * np.eye(m)
    return A, B, Q, R


def gyroscopic_plant(rng):
    """A 4-dof M q'' + G q' + K q = P u plant shaped like the offset-free elevator (App. III):
    gyroscopic coupling, one divergent mode (the offset instability)."""
    n = 4
    L = rng.normal(size=(n, n))
    M = L @ L.T + n * np.eye(n)
    G = rng.normal(size=(n, n))
    G = G - G.T
    Kq = np.diag([3.0, 28.0, 700.0, -700.0])
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ Kq, -Mi @ G]])
    B = np.vstack([np.zeros((n, 4)), Mi @ rng.normal(size=(n, 4))])
    return A, B


# --- closed forms -----------------------------------------------------------------------------

def test_double_integrator():
    # Closed form; Drake controllers_test.py (LinearQuadraticRegulator): K = [1, sqrt(3)],
    # S = [[sqrt(3), 1], [1, sqrt(3)]]; poles -sqrt(3)/2 +/- j/2
    d = design_lqr(*DOUBLE_INT, np.eye(2), 1.0)
    np.testing.assert_allclose(d.K, [[1.0, math.sqrt(3)]], rtol=1e-12)
    np.testing.assert_allclose(d.S, [[math.sqrt(3), 1.0], [1.0, math.sqrt(3)]], rtol=1e-12)
    np.testing.assert_allclose(np.sort_complex(d.closed_loop_poles),
                               [-math.sqrt(3) / 2 - 0.5j, -math.sqrt(3) / 2 + 0.5j], atol=1e-12)
    np.testing.assert_allclose(d.open_loop_poles, [0, 0])
    assert d.riccati_residual < 1e-12


@pytest.mark.parametrize("a,q,r", [(0.0, 1.0, 1.0), (2.0, 3.0, 0.5), (-1.5, 10.0, 1e-3)])
@pytest.mark.parametrize("h", [0.0, 0.7])
def test_scalar_riccati(a, q, r, h):
    # Closed form: 2 a_h S - S^2 / r + q = 0 with a_h = a + h  =>  S = r (a_h + sqrt(a_h^2 + q/r)),
    # pole a - S/r = -h - sqrt(a_h^2 + q/r) (python-control statefbk_test.py uses the a = 0 case)
    d = design_lqr([[a]], [[1.0]], [[q]], [[r]], degree_of_stability=h)
    ah = a + h
    S = r * (ah + math.sqrt(ah**2 + q / r))
    assert d.S[0, 0] == pytest.approx(S, rel=1e-12)
    assert d.K[0, 0] == pytest.approx(S / r, rel=1e-12)
    assert d.closed_loop_poles[0].real == pytest.approx(-h - math.sqrt(ah**2 + q / r), rel=1e-12)


# --- independent solvers and invariants ------------------------------------------------------

@pytest.mark.parametrize("n,m", [(1, 1), (2, 1), (3, 2), (5, 2), (6, 3), (8, 4)])
@pytest.mark.parametrize("h", [0.0, 0.5, 2.0])
def test_random_against_python_control(n, m, h):
    rng = np.random.default_rng(100 * n + m)
    for _ in range(5):
        A, B, Q, R = random_system(rng, n, m)
        d = design_lqr(A, B, Q, R, degree_of_stability=h)
        A_h = A + h * np.eye(n)
        K_pc, S_pc, _ = control.lqr(A_h, B, Q, R)
        assert rel(d.K, K_pc) < 1e-8
        assert rel(d.S, S_pc) < 1e-8
        K_nk, _ = newton_kleinman(A_h, B, Q, R)
        assert rel(d.K, K_nk) < 1e-8
        assert d.riccati_residual_rel < 1e-8
        terms = (A_h.T @ d.S, d.S @ A_h, d.S @ B @ np.linalg.solve(R, B.T @ d.S), Q)
        res = terms[0] + terms[1] - terms[2] + terms[3]  # recomputed here, not trusted from d
        assert np.linalg.norm(res) < 1e-8 * sum(np.linalg.norm(t) for t in terms)
        assert np.all(d.closed_loop_poles.real < -h)
        np.testing.assert_allclose(np.sort_complex(d.closed_loop_poles),
                                   np.sort_complex(np.linalg.eigvals(A - B @ d.K)), atol=1e-9)


@pytest.mark.parametrize("h", [0.0, 1.0, 3.0])
def test_degree_of_stability_moves_every_pole(h):
    # Paper sec. 3.2: A -> A + hI puts every closed-loop pole left of -h; with weak weights the
    # h = 0 design leaves slow poles that the prescribed h then pushes past -h
    rng = np.random.default_rng(7)
    A, B = gyroscopic_plant(rng)
    Q, R = diagonal_weights([1e-2] * 8, [1.0] * 4)
    d0 = design_lqr(A, B, Q, R)
    d = design_lqr(A, B, Q, R, degree_of_stability=h)
    assert d.degree_of_stability == h
    assert np.all(d.closed_loop_poles.real < -h)
    if h > 0:
        assert d0.closed_loop_poles.real.max() > -h  # the plain design would not have met it
        assert d.meets_criterion(min_decay=h, max_angle_deg=90.0, dominance_ratio=math.inf)


@pytest.mark.parametrize("input_set", sorted(INPUT_SETS))
@pytest.mark.parametrize("r", [1e-5, 1e-10])
def test_paper_scale_weights(input_set, r):
    # Paper sec. 4: Q = 1e10 on angles, 1e5 on angular rates, 1 on offset and its rate;
    # R between 1e-5 and 1e-10. With Q/R up to 1e20 double precision leaves a relative residual
    # ~1e-8 even after the Newton refinement (python-control, unrefined: ~1e-7)
    A, B = gyroscopic_plant(np.random.default_rng(0))
    Bs = select_inputs(B, INPUT_SETS["hybrid"], input_set, INPUT_SETS)
    Q, R = diagonal_weights([1e10, 1e10, 1e10, 1.0, 1e5, 1e5, 1e5, 1.0], [r] * Bs.shape[1])
    d = design_lqr(A, Bs, Q, R, degree_of_stability=1.0, input_set=input_set)
    assert d.riccati_residual_rel < (1e-9 if r == 1e-5 else 1e-7)
    K_pc, _, _ = control.lqr(A + np.eye(8), Bs, Q, R)
    assert rel(d.K, K_pc) < (1e-8 if r == 1e-5 else 1e-5)
    assert np.all(d.closed_loop_poles.real < -1.0)
    assert d.meets_criterion()
    assert d.input_set == input_set


# --- the paper's pole criterion ---------------------------------------------------------------

@pytest.mark.parametrize("poles,ok", [
    ([-2 + 1j, -2 - 1j, -10], True),             # inside the sector, left of -1
    ([-2 + 2j, -2 - 2j], True),                  # on the 45 deg boundary
    ([-2 + 3j, -2 - 3j, -10], False),            # dominant pair outside the sector
    ([-0.5, -3, -4], False),                     # slowest pole right of -1
    ([-1.0, -3.0], False),                       # "left of -1" is strict
    ([-2.0, -20 + 30j, -20 - 30j], True),        # fast pair outside the sector is not dominant
    ([-3.0 + 1j, -3 - 1j, 0.1], False),          # unstable
])
def test_criterion(poles, ok):
    assert pole_criterion(poles) is ok


def test_criterion_all_poles_and_helpers():
    p = [-2.0, -20 + 30j, -20 - 30j]
    assert not pole_criterion(p, dominance_ratio=math.inf)
    d = design_lqr(*DOUBLE_INT, np.eye(2), 1.0)  # poles -0.866 +/- 0.5j: inside the sector only
    assert not d.meets_criterion()
    assert d.meets_criterion(min_decay=0.8)
    assert len(d.dominant_poles()) == 2
    assert design_lqr(*DOUBLE_INT, np.eye(2), 1.0, degree_of_stability=1.5).meets_criterion()


# --- input sets ------------------------------------------------------------------------------

def test_select_inputs_order():
    B = np.arange(8.0).reshape(2, 4)
    names = INPUT_SETS["hybrid"]  # T_alpha, T_gamma, M_psi, F_x
    np.testing.assert_array_equal(select_inputs(B, names, "offset_thruster", INPUT_SETS),
                                  B[:, [3, 1, 2]])
    np.testing.assert_array_equal(select_inputs(B, names, "thruster", INPUT_SETS), B[:, :3])
    np.testing.assert_array_equal(select_inputs(B, names, ("M_psi_Nm",)), B[:, [2]])


def test_select_inputs_errors():
    B = np.zeros((2, 4))
    names = INPUT_SETS["hybrid"]
    with pytest.raises(ParameterError, match=r"input_set = 'wheel_only'.*one of"):
        select_inputs(B, names, "wheel_only", INPUT_SETS)
    with pytest.raises(ParameterError, match=r"input_set.*unknown: \['F_y_N'\]"):
        select_inputs(B, names, ("F_x_N", "F_y_N"))
    with pytest.raises(ParameterError, match=r"input_set.*unknown: \['F_x_N'\]"):
        select_inputs(B[:, :3], names[:3], "offset_thruster", INPUT_SETS)
    with pytest.raises(ParameterError, match=r"^B = 'shape \(2, 3\)'"):
        select_inputs(B[:, :3], names, "thruster", INPUT_SETS)


# --- bad input -------------------------------------------------------------------------------

def test_weight_errors():
    A, B = DOUBLE_INT
    with pytest.raises(ParameterError, match=r"^Q = .*smallest eigenvalue -1\b.*semidefinite"):
        design_lqr(A, B, np.diag([1.0, -1.0]), 1.0)
    with pytest.raises(ParameterError, match=r"^R = .*smallest eigenvalue 0 .*positive definite"):
        design_lqr(A, np.eye(2), np.eye(2), np.diag([1.0, 0.0]))
    with pytest.raises(ParameterError, match=r"^R = .*smallest eigenvalue -2\b"):
        design_lqr(A, B, np.eye(2), -2.0)
    with pytest.raises(ParameterError, match=r"^R = .*\|\|M - M\^T\|\|.*symmetric"):
        design_lqr(A, np.eye(2), np.eye(2), [[1.0, 0.5], [0.0, 1.0]])
    names = {"Q": "controller.params.state_weights", "R": "controller.params.input_weights"}
    with pytest.raises(ParameterError, match=r"^controller\.params\.state_weights = "):
        design_lqr(A, B, -np.eye(2), 1.0, names=names)
    with pytest.raises(ParameterError, match=r"^controller\.params\.input_weights = "):
        design_lqr(A, B, np.eye(2), 0.0, names=names)
    with pytest.raises(ParameterError, match=r"input_weights\[1\] = 0\.0.*> 0"):
        diagonal_weights([1.0, 1.0], [1.0, 0.0])
    with pytest.raises(ParameterError, match=r"state_weights\[0\] = -1\.0.*>= 0"):
        diagonal_weights([-1.0, 1.0], [1.0])
    with pytest.raises(ParameterError, match=r"state_weights\[1\] = nan"):
        diagonal_weights([1.0, math.nan], [1.0])


def test_shape_and_value_errors():
    A, B = DOUBLE_INT
    with pytest.raises(ParameterError, match=r"^Q = 'shape \(3, 3\)'.*\(2, 2\)"):
        design_lqr(A, B, np.eye(3), 1.0)
    with pytest.raises(ParameterError, match=r"^R = 'shape \(2, 2\)'.*\(1, 1\)"):
        design_lqr(A, B, np.eye(2), np.eye(2))
    with pytest.raises(ParameterError, match=r"^B = 'shape \(3, 1\)'"):
        design_lqr(A, np.ones((3, 1)), np.eye(2), 1.0)
    with pytest.raises(ParameterError, match=r"^A = 'shape \(2, 3\)'.*square"):
        design_lqr(np.ones((2, 3)), B, np.eye(2), 1.0)
    with pytest.raises(ParameterError, match=r"^A = .*NaN.*finite"):
        design_lqr([[0.0, math.nan], [0.0, 0.0]], B, np.eye(2), 1.0)
    with pytest.raises(ParameterError, match=r"^Q = .*NaN"):
        design_lqr(A, B, [[1.0, 0.0], [0.0, math.inf]], 1.0)
    with pytest.raises(ParameterError, match=r"^degree_of_stability = -1\.0"):
        design_lqr(A, B, np.eye(2), 1.0, degree_of_stability=-1.0)
    # a single input given as a vector is accepted
    np.testing.assert_allclose(design_lqr(A, [0.0, 1.0], np.eye(2), 1.0).K, [[1.0, math.sqrt(3)]])


def test_uncontrollable_input_set():
    # the mode at +2 is not reached by B
    A, B = np.diag([1.0, 2.0]), np.array([[1.0], [0.0]])
    with pytest.raises(ParameterError, match=r"^input_set = 'thruster'.*unreachable: 2"):
        design_lqr(A, B, np.eye(2), 1.0, input_set="thruster")
    with pytest.raises(ParameterError, match=r"^B = .*unreachable: 2"):
        design_lqr(A, B, np.eye(2), 1.0)
    # a stable unreachable mode at -3 is fine for h = 0 but not for h = 5 (stays at -3 > -5)
    A, B = np.diag([-3.0, 1.0]), np.array([[0.0], [1.0]])
    assert np.any(np.isclose(design_lqr(A, B, np.eye(2), 1.0).closed_loop_poles, -3.0))
    with pytest.raises(ParameterError, match=r"input_set = 'hybrid'.*-h = -5.*unreachable: -3"):
        design_lqr(A, B, np.eye(2), 1.0, degree_of_stability=5.0, input_set="hybrid")
    # gyroscopic plant with a zero input column still controllable by the others: no error
    Ag, Bg = gyroscopic_plant(np.random.default_rng(0))
    Bg[:, 3] = 0.0
    design_lqr(Ag, Bg, np.eye(8), np.eye(4))


def test_unobserved_imaginary_mode():
    # Q = 0 on an undamped oscillator: no stabilising Riccati solution exists (Hamiltonian has
    # eigenvalues on the imaginary axis)
    A = np.array([[0.0, 1.0], [-1.0, 0.0]])
    with pytest.raises(ParameterError, match=r"^Q = "):
        design_lqr(A, [[0.0], [1.0]], np.zeros((2, 2)), 1.0)


# --- gain schedule ---------------------------------------------------------------------------

def plant(step):
    # time-varying double integrator with a drifting spring (a stand-in for l1(t) in retrieval)
    return np.array([[0.0, 1.0], [-0.01 * step, 0.0]]), np.array([[0.0], [1.0]])


def run_schedule(sched, steps, **kw):
    out = [sched.update(k, *plant(k), **kw) for k in steps]
    return out


def test_schedule_every_n():
    s = GainSchedule(np.eye(2), 1.0, every_n_steps=3)
    designs = run_schedule(s, range(10))
    assert s.n_designs == 4  # steps 0, 3, 6, 9
    assert designs[1] is designs[0] and designs[3] is not designs[2]
    np.testing.assert_allclose(designs[9].K, design_lqr(*plant(9), np.eye(2), 1.0).K)
    assert s.design_time_s > 0 and s.last_design_time_s > 0


def test_schedule_fine_after_step_and_predicate():
    # paper sec. 5.3: every 2-5 steps, then every step from the deceleration phase on
    s = GainSchedule(np.eye(2), 1.0, every_n_steps=3, fine_after=6)
    run_schedule(s, range(10))
    assert s.n_designs == 6  # 0, 3, then 6, 7, 8, 9
    s = GainSchedule(np.eye(2), 1.0, every_n_steps=4, fine_after=lambda k: k == 5)
    run_schedule(s, range(10))
    assert s.n_designs == 7  # 0, 4, then 5 and (latched) 6, 7, 8, 9
    s = GainSchedule(np.eye(2), 1.0, every_n_steps=5)
    for k in range(8):
        s.update(k, *plant(k), fine=k >= 6)
    assert s.n_designs == 4  # 0, 5, 6, 7


def test_schedule_restart_and_errors():
    s = GainSchedule(np.eye(2), 1.0, every_n_steps=10)
    run_schedule(s, [0, 1, 2, 0])
    assert s.n_designs == 2  # the step went backwards
    with pytest.raises(ParameterError, match=r"^every_n_steps = 0"):
        GainSchedule(np.eye(2), 1.0, every_n_steps=0)
    with pytest.raises(ParameterError, match=r"^fine_after = 'soon'"):
        GainSchedule(np.eye(2), 1.0, fine_after="soon")
    s = GainSchedule(-np.eye(2), 1.0, names={"Q": "controller.params.state_weights"})
    with pytest.raises(ParameterError, match=r"^controller\.params\.state_weights"):
        s.update(0, *plant(0))


# ---- sampled-data design (design_dlqr) ------------------------------------------------------
def test_dlqr_tends_to_the_continuous_design_and_matches_dlqr_of_the_exact_discretisation():
    from scipy.linalg import expm

    from tether_control.lqr import design_dlqr

    # double integrator, Q = I, R = 1: continuous gain [1, sqrt(3)] (closed form, as above)
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    fine = design_dlqr(A, B, np.eye(2), np.eye(1), period=1e-4)
    np.testing.assert_allclose(fine.K, [[1.0, np.sqrt(3.0)]], rtol=1e-3)
    # independent solver on the exact zero-order-hold discretisation with rectangle-rule weights
    T = 0.5
    block = np.zeros((3, 3))
    block[:2, :2], block[:2, 2:] = A, B
    phi = expm(block * T)
    K_ref, _, _ = control.dlqr(phi[:2, :2], phi[:2, 2:], np.eye(2) * T, np.eye(1) * T)
    np.testing.assert_allclose(design_dlqr(A, B, np.eye(2), np.eye(1), T).K, K_ref, rtol=1e-8)


def test_dlqr_degree_of_stability_bounds_the_sampled_poles():
    from tether_control.lqr import design_dlqr

    rng = np.random.default_rng(7)
    A = rng.normal(size=(5, 5))
    B = rng.normal(size=(5, 2))
    for h in (0.0, 0.7, 2.0):
        d = design_dlqr(A, B, np.eye(5), np.eye(2), period=0.2, degree_of_stability=h)
        assert d.closed_loop_poles.real.max() < -h  # continuous equivalents log(z)/T
        assert d.riccati_residual_rel < 1e-9


def test_dlqr_bad_period_named():
    from tether_control.lqr import design_dlqr

    with pytest.raises(ParameterError, match="period"):
        design_dlqr(np.eye(2), np.eye(2), np.eye(2), np.eye(2), period=0.0)
