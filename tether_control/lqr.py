"""LQR design for the tethered elevator (Modi, Bachmann & Misra 1993, secs. 3.2, 4, 5.3).

Pure numpy/scipy: no ROS, no model import. The caller supplies the linearised (A, B); the design
has a prescribed degree of stability h (every pole left of -h), and the paper's criterion on the
dominant poles is checked here. The design, its units and the reading of "dominant":
docs/elevator.md ("LQR design with a prescribed degree of stability").
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from tether_base.errors import ParameterError
from tether_base.validation import finite_vector, number

__all__ = ["GainSchedule", "GainTable", "InterpolatedDesign", "LqrDesign",
           "design_lqr", "lqr_gain_derivative", "refine_lqr", "design_dlqr", "diagonal_weights",
           "dominant_poles", "pole_criterion", "select_inputs", "uncontrollable_modes"]

DOMINANCE_RATIO = 5.0
# Relative tolerances (documented here, used below).
SYMMETRY_RTOL = 1e-10      # ||M - M^T||_F <= rtol ||M||_F
PSD_RTOL = 1e-12           # Q: lambda_min >= -rtol * max(1, lambda_max)
PD_RTOL = 1e-14            # R: lambda_min > rtol * lambda_max (else numerically singular)
REFINE_RTOL = 1e-10        # relative Riccati residual above which Newton steps refine S
REFINE_STEPS = 2
PBH_RTOL = 1e-9            # unreachable if sigma_min[A_h - lam I, B~] <= rtol * ||[A_h, B~]||


@dataclass(frozen=True)
class LqrDesign:
    """Result of `design_lqr`. u = -K x."""

    K: np.ndarray                 # (m, n) gain
    S: np.ndarray                 # (n, n) Riccati solution for A + h I
    closed_loop_poles: np.ndarray  # eigenvalues of A - B K, sorted by real part, slowest first
    open_loop_poles: np.ndarray    # eigenvalues of A, same order
    degree_of_stability: float     # h used
    riccati_residual: float        # ||A_h^T S + S A_h - S B R^-1 B^T S + Q||_F
    riccati_residual_rel: float    # the same over the sum of the terms' norms
    input_set: str | None = None

    def dominant_poles(self, dominance_ratio: float = DOMINANCE_RATIO) -> np.ndarray:
        """Closed-loop poles with Re(p) >= dominance_ratio * Re(p_slowest) (see module doc)."""
        return dominant_poles(self.closed_loop_poles, dominance_ratio)

    def meets_criterion(self, min_decay: float = 1.0, max_angle_deg: float = 45.0,
                        dominance_ratio: float = DOMINANCE_RATIO) -> bool:
        """Paper's Fig. 3 criterion: every dominant pole has Re(p) < -min_decay and lies within
        +/- max_angle_deg of the negative real axis."""
        return pole_criterion(self.closed_loop_poles, min_decay, max_angle_deg, dominance_ratio)


def dominant_poles(poles, dominance_ratio: float = DOMINANCE_RATIO) -> np.ndarray:
    p = np.asarray(poles, complex)
    if not dominance_ratio >= 1.0:
        raise ParameterError("dominance_ratio", dominance_ratio, "a number >= 1")
    slowest = p.real.max()
    if slowest >= 0.0 or math.isinf(dominance_ratio):
        return p  # an unstable or marginal pole: every pole counts
    return p[p.real >= dominance_ratio * slowest]


def pole_criterion(poles, min_decay: float = 1.0, max_angle_deg: float = 45.0,
                   dominance_ratio: float = DOMINANCE_RATIO) -> bool:
    d = dominant_poles(poles, dominance_ratio)
    # angle from the negative real axis: atan(|Im| / -Re), only meaningful for Re < 0
    left = d.real < -min_decay
    # angle from the negative real axis; the 1e-9 deg slack keeps the boundary itself inside
    angle_deg = np.degrees(np.arctan2(np.abs(d.imag), -d.real))
    return bool(np.all(left & (angle_deg <= max_angle_deg + 1e-9)))


def diagonal_weights(state_weights: Sequence[float], input_weights: Sequence[float]
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Q = diag(state_weights) (each >= 0), R = diag(input_weights) (each > 0).

    Raises:
        ParameterError: naming "state_weights[i]" / "input_weights[i]".
    """
    return (np.diag(finite_vector("state_weights", state_weights, ge=0)),
            np.diag(finite_vector("input_weights", input_weights, gt=0)))


def select_inputs(B, all_input_names: Sequence[str], input_set: str | Sequence[str],
                  input_sets: Mapping[str, Sequence[str]] | None = None) -> np.ndarray:
    """The columns of B for `input_set`, in the set's order: a sequence of input names, or the
    name of one of `input_sets` (a model's named groups, e.g. the elevator's `input_sets`).

    Raises:
        ParameterError: unknown set ("input_set"), an input the model does not have, or a
            B whose column count does not match all_input_names.
    """
    B = np.asarray(B, float)
    names = list(all_input_names)
    if B.ndim != 2 or B.shape[1] != len(names):
        raise ParameterError("B", f"shape {B.shape}", f"(n, {len(names)}) for inputs {names}")
    if isinstance(input_set, str):
        known = input_sets or {}
        if input_set not in known:
            raise ParameterError("input_set", input_set, f"one of {sorted(known)}")
        wanted = tuple(known[input_set])
    else:
        wanted = tuple(input_set)
    missing = [w for w in wanted if w not in names]
    if missing:
        raise ParameterError("input_set", input_set, f"inputs among {names}; unknown: {missing}")
    return B[:, [names.index(w) for w in wanted]]


def uncontrollable_modes(A, B, rtol: float = PBH_RTOL, only_unstable: bool = True) -> np.ndarray:
    """Eigenvalues of A that B cannot reach (PBH test), optionally only those with Re >= 0.

    B's columns are normalised and scaled to ||A||_2 first, so the input units do not decide
    the answer; a mode is unreachable when sigma_min([A - lam I, B~]) <= rtol * ||[A, B~]||_2.
    """
    A, B = np.asarray(A, float), np.asarray(B, float)
    n = A.shape[0]
    col = np.linalg.norm(B, axis=0)
    scale_a = max(np.linalg.norm(A, 2), 1.0)
    Bt = B / np.where(col > 0, col, 1.0) * scale_a
    ref = np.linalg.norm(np.hstack([A, Bt]), 2)
    lam = np.linalg.eigvals(A)
    if only_unstable:
        # marginal modes count as unstable: the Riccati equation needs them reachable too
        lam = lam[lam.real >= -math.sqrt(np.finfo(float).eps) * np.maximum(1.0, np.abs(lam))]
    if lam.size == 0:
        return lam
    # one batched SVD of [A - lam I, B~] for all candidate modes
    M = np.concatenate([A[None] - lam[:, None, None] * np.eye(n),
                        np.broadcast_to(Bt, (lam.size,) + Bt.shape)], axis=2)
    sigma_min = np.linalg.svd(M, compute_uv=False)[:, -1]
    return lam[sigma_min <= rtol * ref]


def _gain_and_residual(A_h, B, Q, cho_r, S):
    """K = R^-1 B^T S and the Riccati residual, absolute and relative to the terms' norms."""
    K = sla.cho_solve(cho_r, B.T @ S)
    terms = (A_h.T @ S, S @ A_h, S @ B @ K, Q)
    resid = float(np.linalg.norm(terms[0] + terms[1] - terms[2] + terms[3]))
    scale = sum(np.linalg.norm(t) for t in terms)
    return K, resid, resid / scale if scale > 0 else 0.0


def _sorted_poles(p):
    p = np.asarray(p, complex)
    return p[np.lexsort((p.imag, -p.real))]


def _square(M, name, n, field):
    M = np.asarray(M, float)
    if M.shape != (n, n):
        raise ParameterError(field, f"shape {M.shape}", f"shape ({n}, {n}) to match {name}")
    return M


def design_lqr(A, B, Q, R, degree_of_stability: float = 0.0,
               names: Mapping[str, str] | None = None, input_set: str | None = None) -> LqrDesign:
    """Continuous-time LQR with prescribed degree of stability h (paper sec. 3.2).

    names maps "A", "B", "Q", "R", "degree_of_stability" to the caller's parameter names for
    error messages (e.g. {"Q": "controller.params.state_weights"}); input_set names the input
    set in the uncontrollable-input error.

    Raises:
        ParameterError: a wrong shape or non-finite entry (naming the matrix), Q not symmetric
            positive semidefinite or R not symmetric positive definite (smallest eigenvalue in the
            message), h < 0, a mode of A + h I with Re >= 0 that B cannot reach (naming the input
            set and the mode), or no stabilising Riccati solution.
    """
    nm = {"A": "A", "B": "B", "Q": "Q", "R": "R", "degree_of_stability": "degree_of_stability"}
    nm.update(names or {})
    h = number(nm["degree_of_stability"], degree_of_stability, ge=0)
    A, B, Q, R = _checked_weights(A, B, Q, R, nm)
    n = A.shape[0]

    A_h = A + h * np.eye(n)
    bad = uncontrollable_modes(A_h, B)
    if bad.size:
        modes = ", ".join(f"{lam - h:.6g}" for lam in bad)  # report poles of A itself
        raise ParameterError("input_set" if input_set else nm["B"], input_set or "B",
                             f"an input set that reaches every mode of A with Re >= -h = -{h:g} "
                             f"(PBH test, rtol {PBH_RTOL:g}); unreachable: {modes}")
    S, K, resid, resid_rel = _riccati_gain(A_h, B, Q, R, nm)
    poles = _sorted_poles(np.linalg.eigvals(A - B @ K))
    if poles.real.max() >= -h:
        raise ParameterError(nm["Q"], "weights for which the Riccati solution is not "
                             f"stabilising (slowest pole {poles[0]:.6g})",
                             f"weights giving every pole left of -h = -{h:g}")
    return LqrDesign(K=K, S=S, closed_loop_poles=poles,
                     open_loop_poles=_sorted_poles(np.linalg.eigvals(A)),
                     degree_of_stability=float(h), riccati_residual=resid,
                     riccati_residual_rel=resid_rel, input_set=input_set)


def _checked_weights(A, B, Q, R, nm: Mapping[str, str]):
    """A, B, Q, R as float arrays of matching shapes, finite, Q symmetric positive
    semidefinite and R symmetric positive definite (symmetrised); `nm` names them in errors."""
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ParameterError(nm["A"], f"shape {A.shape}", "a non-empty square matrix (n, n)")
    n = A.shape[0]
    if B.ndim == 1 and B.shape[0] == n:
        B = B[:, None]  # one input given as a vector
    if B.ndim != 2 or B.shape[0] != n or B.shape[1] == 0:
        raise ParameterError(nm["B"], f"shape {B.shape}", f"shape ({n}, m) with m >= 1 to match A")
    m = B.shape[1]
    Q = _square(Q, "A", n, nm["Q"])
    R = _square(np.atleast_2d(np.asarray(R, float)), "B's columns", m, nm["R"])
    for key, M in (("A", A), ("B", B), ("Q", Q), ("R", R)):
        if not np.all(np.isfinite(M)):
            raise ParameterError(nm[key], "a matrix with NaN or inf entries", "finite")
    for key, M, strict in (("Q", Q, False), ("R", R, True)):
        asym = np.linalg.norm(M - M.T)
        if asym > SYMMETRY_RTOL * np.linalg.norm(M):
            raise ParameterError(nm[key], f"a matrix with ||M - M^T|| = {asym:.3g}", "symmetric")
        lam = np.linalg.eigvalsh(0.5 * (M + M.T))
        if strict and not lam[0] > PD_RTOL * lam[-1]:
            raise ParameterError(nm[key], f"a matrix with smallest eigenvalue {lam[0]:.6g} "
                                 f"(largest {lam[-1]:.6g})", "symmetric positive definite")
        if not strict and lam[0] < -PSD_RTOL * max(1.0, lam[-1]):
            raise ParameterError(nm[key], f"a matrix with smallest eigenvalue {lam[0]:.6g}",
                                 "symmetric positive semidefinite")
    Q, R = 0.5 * (Q + Q.T), 0.5 * (R + R.T)
    return A, B, Q, R


def _riccati_gain(A_h, B, Q, R, nm: Mapping[str, str]):
    """S, K and the Riccati residual (absolute, relative) of the design of (A_h, B, Q, R)."""
    try:
        S = sla.solve_continuous_are(A_h, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        # with (A_h, B) stabilisable this means a mode on the imaginary axis Q does not weight
        raise ParameterError(nm["Q"], "weights leaving a mode of A + hI on the imaginary axis "
                             f"unobserved ({exc})", "weights that observe every such mode") from exc
    S = 0.5 * (S + S.T)
    cho_r = sla.cho_factor(R)
    K, resid, resid_rel = _gain_and_residual(A_h, B, Q, cho_r, S)
    # Paper-scale weights (Q/R up to 1e20) leave a relative residual ~1e-7 from the Schur solver;
    # Newton-Kleinman steps (one Lyapunov solve each, stabilising from a stabilising K) cut it
    # to ~1e-10. Kept only when they help; well-conditioned problems skip them.
    for _ in range(REFINE_STEPS if resid_rel > REFINE_RTOL else 0):
        S_new = sla.solve_continuous_lyapunov((A_h - B @ K).T, -(Q + K.T @ R @ K))
        S_new = 0.5 * (S_new + S_new.T)
        K_new, r_new, r_rel_new = _gain_and_residual(A_h, B, Q, cho_r, S_new)
        if not r_rel_new < resid_rel:
            break
        S, K, resid, resid_rel = S_new, K_new, r_new, r_rel_new
    return S, K, resid, resid_rel


def design_dlqr(A, B, Q, R, period: float, degree_of_stability: float = 0.0,
                input_set: str | None = None) -> LqrDesign:
    """Sampled-data LQR for a zero-order hold of `period` (same time unit as A), with the
    prescribed degree of stability h: every closed-loop eigenvalue of the sampled loop lies
    inside the circle of radius exp(-h period), i.e. left of -h in continuous-equivalent terms.

    Why: a continuous design applied through a zero-order hold loses stability once its
    bandwidth approaches the sampling rate (the elevator's offset loop at a 1-10 s control
    period). The plant is discretised exactly (matrix exponential); the weights by the
    rectangle rule, Q_d = Q T, R_d = R T, which tends to the continuous design as T -> 0.
    `closed_loop_poles` are reported as continuous equivalents, log(z) / T.

    Raises:
        ParameterError: period <= 0, bad shapes or weights, or no stabilising solution.
    """
    from scipy.linalg import expm, solve_discrete_are

    period = number("period", period, gt=0)
    A, B = np.asarray(A, float), np.asarray(B, float)
    Q, R = np.asarray(Q, float), np.asarray(R, float)
    n, m = B.shape
    if A.shape != (n, n) or Q.shape != (n, n) or R.shape != (m, m):
        raise ParameterError("A/B/Q/R", (A.shape, B.shape, Q.shape, R.shape),
                             "A (n, n), B (n, m), Q (n, n), R (m, m)")
    if np.linalg.eigvalsh(0.5 * (R + R.T)).min() <= 0:
        raise ParameterError("R", "not positive definite", "symmetric positive definite")
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    phi = expm(block * period)
    ad, bd = phi[:n, :n], phi[:n, n:]
    grow = math.exp(degree_of_stability * period)
    qd, rd = Q * period, R * period
    try:
        S = solve_discrete_are(grow * ad, grow * bd, qd, rd)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ParameterError("input_set" if input_set else "B", input_set or "B",
                             f"a stabilisable sampled system ({exc})") from None
    bs = (grow * bd).T @ S
    K = np.linalg.solve(rd + bs @ (grow * bd), bs @ (grow * ad))
    z = np.linalg.eigvals(ad - bd @ K)
    poles = np.log(z.astype(complex)) / period
    order = np.argsort(-poles.real)
    ol = np.linalg.eigvals(A)
    residual = (grow * ad).T @ S @ (grow * ad) - S - (grow * ad).T @ S @ (grow * bd) @ K + qd
    scale = np.linalg.norm(S) + np.linalg.norm(qd)
    return LqrDesign(K=K, S=S, closed_loop_poles=poles[order],
                     open_loop_poles=ol[np.argsort(-ol.real)],
                     degree_of_stability=degree_of_stability,
                     riccati_residual=float(np.linalg.norm(residual)),
                     riccati_residual_rel=float(np.linalg.norm(residual) / scale),
                     input_set=input_set)


# ---- interpolated gain schedule -------------------------------------------------------------
# A retrieval follows a known length path, so the plant (A, B) is a known function of one path
# coordinate s (the elevator uses the manoeuvre time along the length profile) on a few smooth
# segments (the profile's phases; the crawl acceleration jumps between them). GainTable
# precomputes the design on each segment at adaptively placed knots and interpolates
# K(s) by cubic Hermite polynomials with the exact derivative dK/ds (Riccati sensitivity,
# `lqr_gain_derivative`). Refinement: every interval is checked at its midpoint against the
# exact design there (where the Hermite error term s^2 (1 - s)^2 K''''/24 peaks); within rtol
# the midpoint becomes a knot and both halves are accepted: for a smooth K the halves' error is
# 1/16 of the checked one (h^4), so rtol bounds the table's relative error with a margin of 16
# in the asymptotic regime. Intervals that still fail at the minimum spacing are left to the
# exact design (GainTable.gain returns None there).
TABLE_RESIDUAL_RTOL = 1e-9   # a knot's relative Riccati residual above this: design_lqr instead
TABLE_NK_STEPS = 6           # Newton-Kleinman steps at most (from a prediction within ~rtol
                             # quadratic convergence needs 3-4)
TABLE_NK_RTOL = 1e-8         # ||K_new - K|| <= rtol ||K||: converged (quadratic: the
                             # next error ~1e-16, below the roundoff floor 1e-12..1e-9)
TABLE_FD_REL = 1e-6          # difference step for dA/ds, dB/ds: this times the segment length


def _lyapunov(Acl, C):
    """S with Acl^T S + S Acl + C = 0."""
    S = sla.solve_continuous_lyapunov(Acl.T, -C)  # Bartels-Stewart, ~40 us at n = 8
    return 0.5 * (S + S.T)


def refine_lqr(A, B, Q, R, degree_of_stability: float, K0):
    """(K, S, relative Riccati residual) of the continuous design by Newton-Kleinman from K0, or
    None when K0 does not lead to the stabilising solution within TABLE_NK_STEPS.

    The stabilising Riccati solution is unique, so a converged result is design_lqr's (same
    equation, same h); tests/test_elevator_lqr.py compares the two. Used by GainTable: from a
    neighbouring knot's gain one step costs a 64x64 solve instead of the Schur method's ~1 ms.
    """
    A, B = np.asarray(A, float), np.asarray(B, float)
    n = A.shape[0]
    A_h = A + degree_of_stability * np.eye(n)
    cho_r = sla.cho_factor(R)
    K = np.asarray(K0, float)
    if not np.linalg.eigvals(A_h - B @ K).real.max() < 0:
        return None  # Newton-Kleinman needs a stabilising start
    for _ in range(TABLE_NK_STEPS):
        try:
            S = _lyapunov(A_h - B @ K, Q + K.T @ R @ K)
        except np.linalg.LinAlgError:
            return None
        K_new = sla.cho_solve(cho_r, B.T @ S)
        done = np.linalg.norm(K_new - K) <= TABLE_NK_RTOL * np.linalg.norm(K_new)
        K = K_new
        if done:
            break
    if not np.all(np.isfinite(K)):
        return None
    K, resid, resid_rel = _gain_and_residual(A_h, B, Q, cho_r, S)
    if not (resid_rel <= TABLE_RESIDUAL_RTOL
            and np.linalg.eigvals(A_h - B @ K).real.max() < 0):  # the stabilising solution
        return None
    return K, S, resid_rel


def lqr_gain_derivative(A, B, R, degree_of_stability: float, K, S, dA, dB) -> np.ndarray:
    """dK/ds of the continuous design for A(s), B(s) with Q, R, h fixed (derived here).

    Differentiating A_h^T S + S A_h - S B R^-1 B^T S + Q = 0 with K = R^-1 B^T S and
    A_cl = A_h - B K gives the Lyapunov equation
        A_cl^T S' + S' A_cl + (A'^T S + S A' - S B' K - K^T B'^T S) = 0,
    and K' = R^-1 (B'^T S + B^T S').
    """
    A_cl = np.asarray(A, float) + degree_of_stability * np.eye(A.shape[0]) - B @ K
    C = dA.T @ S + S @ dA - S @ dB @ K - K.T @ dB.T @ S
    dS = _lyapunov(A_cl, C)
    return np.linalg.solve(R, dB.T @ S + B.T @ dS)


@dataclass(frozen=True)
class InterpolatedDesign:
    """A gain taken from a GainTable: u = -K x, K within `rtol` (relative, Frobenius) of the
    exact design at `at` by the table's midpoint checks. closed_loop_poles are not computed
    on the hot path; ElevatorLqrController.closed_loop_poles() evaluates them on request."""

    K: np.ndarray
    at: tuple                  # (segment, s) the gain is for
    rtol: float                # the table's checked bound
    degree_of_stability: float
    input_set: str | None = None


class GainTable:
    """Precomputed gains along a known plant path, cubic Hermite in the path coordinate.

    plant_at(segment, s) -> (A, B) for s in segments[segment] = (s0, s1) (it may be called a
    little outside the interval, for the derivative). design(A, B) -> LqrDesign is the exact
    design (GainSchedule's); a knot comes from Newton-Kleinman started at the table's own
    prediction there when that converges to the stabilising solution (refine_lqr), else from
    design(A, B). Segments are built on first use (`gain` or `build`), so a run pays
    only for the part of the path it reaches; `n_designs`, `build_time_s` count the cost.
    """

    def __init__(self, plant_at: Callable, segments: Sequence[tuple[float, float]],
                 design: Callable, Q, R, degree_of_stability: float, rtol: float,
                 max_spacing: float, min_spacing: float):
        for field, v in (("rtol", rtol), ("max_spacing", max_spacing),
                         ("min_spacing", min_spacing)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(field, v, "a finite number > 0")
        if min_spacing > max_spacing:
            raise ParameterError("min_spacing", min_spacing, f"<= max_spacing = {max_spacing}")
        self.plant_at, self.segments = plant_at, [tuple(map(float, s)) for s in segments]
        self.design, self.Q, self.R = design, np.asarray(Q, float), np.asarray(R, float)
        self.h = float(degree_of_stability)
        self.rtol = float(rtol)
        self.max_spacing, self.min_spacing = float(max_spacing), float(min_spacing)
        self._built: dict[int, tuple] = {}
        self._lookup: dict[int, tuple] = {}  # per built segment, the hot path's form (gain)
        self._knot_values: dict[int, tuple] = {}
        self.n_designs = 0          # exact designs (Schur) made for the table
        self.n_refined = 0          # knots obtained by Newton-Kleinman from a neighbour
        self.build_time_s = 0.0
        self.checked_errors: list[float] = []  # midpoint errors of the accepted intervals

    # knots: (s, K, dK/ds)
    def _knot(self, seg: int, s: float, warm=None):
        """(K, dK/ds) at s: Newton-Kleinman from `warm` if it converges, else the exact design."""
        A, B = self.plant_at(seg, s)
        got = None if warm is None else refine_lqr(A, B, self.Q, self.R, self.h, warm)
        if got is None:
            d = self.design(A, B)
            K, S = d.K, d.S
            self.n_designs += 1
        else:
            K, S, _ = got
            self.n_refined += 1
        s0, s1 = self.segments[seg]
        ds = TABLE_FD_REL * max(s1 - s0, self.min_spacing)
        if s + ds > s1:
            ds = -ds  # stay inside the segment (the plant is smooth only there)
        Ap, Bp = self.plant_at(seg, s + ds)  # one-sided: truncation ~ds |A''|, far below rtol
        dK = lqr_gain_derivative(A, B, self.R, self.h, K, S, (Ap - A) / ds, (Bp - B) / ds)
        return K, dK

    @staticmethod
    def _hermite(k0, d0, k1, d1, h):
        """Coefficients (c0, c1, c2, c3) of K(u) = c0 + u (c1 + u (c2 + u c3)), u in [0, 1]."""
        c1 = h * d0
        c2 = 3 * (k1 - k0) - h * (2 * d0 + d1)
        c3 = 2 * (k0 - k1) + h * (d0 + d1)
        return k0, c1, c2, c3

    def build(self, seg: int):
        """Knots and interval polynomials of segment `seg` (idempotent)."""
        if seg in self._built:
            return self._built[seg]
        t0 = time.perf_counter()
        s0, s1 = self.segments[seg]
        knots = {s0: self._knot(seg, s0)}
        knots[s1] = self._knot(seg, s1, knots[s0][0])  # NK from the other end, else Schur
        accepted = []  # (a, b, exact_only)
        todo = [(s0, s1)]
        while todo:
            a, b = todo.pop()
            m = 0.5 * (a + b)
            (ka, da), (kb, db) = knots[a], knots[b]
            c0, c1, c2, c3 = self._hermite(ka, da, kb, db, b - a)
            pred = c0 + 0.5 * (c1 + 0.5 * (c2 + 0.5 * c3))
            knots[m] = self._knot(seg, m, pred)  # Newton-Kleinman from the prediction
            err = float(np.linalg.norm(pred - knots[m][0]) / np.linalg.norm(knots[m][0]))
            if err <= self.rtol and 0.5 * (b - a) <= self.max_spacing:
                self.checked_errors.append(err)
                accepted += [(a, m, False), (m, b, False)]
            elif 0.5 * (b - a) < self.min_spacing:
                accepted += [(a, m, True), (m, b, True)]
            else:
                todo += [(a, m), (m, b)]
        accepted.sort()
        edges = np.array([a for a, _, _ in accepted] + [accepted[-1][1]])
        polys, exact = [], []
        for a, b, ex in accepted:
            (ka, da), (kb, db) = knots[a], knots[b]
            polys.append(self._hermite(ka, da, kb, db, b - a))
            exact.append(ex)
        self._built[seg] = (edges, polys, exact)
        # the knots themselves (K, dK/ds at every edge), for checks independent of polys
        self._knot_values[seg] = (np.array([knots[e][0] for e in edges.tolist()]),
                                  np.array([knots[e][1] for e in edges.tolist()]))
        self.build_time_s += time.perf_counter() - t0
        return self._built[seg]

    def knots(self, seg: int) -> np.ndarray:
        return self.build(seg)[0]

    def knot_values(self, seg: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(edges, K at the edges (n_edges, m, n), dK/ds there): the data the polynomials
        interpolate (tests evaluate the Hermite form from them independently)."""
        edges = self.build(seg)[0]
        return (edges, *self._knot_values[seg])

    def exact_intervals(self, seg: int) -> list[tuple[float, float]]:
        """Intervals of `seg` where the table defers to the exact design."""
        edges, _, exact = self.build(seg)
        return [(float(edges[i]), float(edges[i + 1])) for i, ex in enumerate(exact) if ex]

    def _lookup_of(self, seg: int):
        """(edges as floats, polys, exact) of a segment: bisect on a list is cheaper than
        np.searchsorted on one float, and the same index (both: the rightmost edge <= s)."""
        got = self._lookup.get(seg)
        if got is None:
            edges, polys, exact = self.build(seg)
            got = self._lookup[seg] = (edges.tolist(), polys, exact)
        return got

    def gain(self, seg: int, s: float):
        """Interpolated K at s on segment seg, or None (outside the segment, or an interval left
        to the exact design)."""
        s0, s1 = self.segments[seg]
        if not s0 <= s <= s1:
            return None
        edges, polys, exact = self._lookup_of(seg)
        i = min(max(bisect.bisect_right(edges, s) - 1, 0), len(polys) - 1)
        if exact[i]:
            return None
        u = (s - edges[i]) / (edges[i + 1] - edges[i])
        c0, c1, c2, c3 = polys[i]
        # K = c0 + u (c1 + u (c2 + u c3)), in place: the same six roundings in the same order
        # (IEEE + and * commute exactly), one array instead of six
        k = c3 * u
        k += c2
        k *= u
        k += c1
        k *= u
        k += c0
        return k


class GainSchedule:
    """Gain updates for a time-varying plant (retrieval; paper sec. 5.3: redesign every 2-5
    integration steps at the start of the manoeuvre, every step from the start of the
    exponential deceleration).

    A redesign happens on the first update, when `every_n_steps` steps have passed since the
    last design, when the step goes backwards (a restart), and at every step once `fine_after`
    holds. fine_after is a step number or a predicate of the step; the caller can also pass
    fine=True to update (e.g. from its own time or length threshold). Fine mode latches: once
    entered, every later step redesigns.

    schedule = "exact" designs (A, B) at every update. schedule = "interpolated" takes the gain
    from a GainTable along a known plant path, path = (plant_at, segments) (GainTable), when the
    caller passes the point `at` = (segment, s) and the table covers it; elsewhere the exact
    design. Both follow the same update cadence, so the only difference is the table's
    interpolation error (relative, Frobenius, checked against rtol at every interval midpoint).
    Continuous designs only (sample_period None).
    """

    def __init__(self, Q, R, degree_of_stability: float = 0.0, every_n_steps: int = 5,
                 fine_after: int | Callable[[int], bool] | None = None,
                 input_set: str | None = None, names: Mapping[str, str] | None = None,
                 sample_period: float | None = None, schedule: str = "exact",
                 path: tuple[Callable, Sequence[tuple[float, float]]] | None = None,
                 rtol: float = 1e-3, max_spacing: float = 60.0, min_spacing: float = 1.0):
        if not (isinstance(every_n_steps, int) and every_n_steps >= 1):
            raise ParameterError("every_n_steps", every_n_steps, "an integer >= 1")
        if not (fine_after is None or callable(fine_after)
                or (isinstance(fine_after, int) and fine_after >= 0)):
            raise ParameterError("fine_after", fine_after,
                                 "None, a step number >= 0 or a predicate of the step")
        self.Q, self.R = np.asarray(Q, float), np.asarray(R, float)
        self.degree_of_stability = degree_of_stability
        self.every_n_steps = every_n_steps
        self.fine_after = fine_after
        self.input_set, self.names = input_set, names
        self.sample_period = sample_period  # None: continuous design; else design_dlqr
        self.design: LqrDesign | None = None
        self.design_step: int | None = None
        self.last_step: int | None = None
        self.fine = False
        self.n_designs = 0
        self.design_time_s = 0.0    # total wall time spent in design_lqr
        self.last_design_time_s = 0.0
        self.n_updates = 0          # gain updates, exact or interpolated
        nm = dict(names or {})
        if schedule not in ("exact", "interpolated"):
            raise ParameterError(nm.get("schedule", "schedule"), schedule,
                                 "'exact' or 'interpolated'")
        self.schedule = schedule
        self.table: GainTable | None = None
        if schedule == "interpolated":
            if sample_period is not None:
                raise ParameterError(nm.get("schedule", "schedule"), schedule,
                                     "'exact' with a sampled-data design (the table interpolates "
                                     "continuous designs only)")
            if path is not None:
                self.table = GainTable(path[0], path[1], self._design, self.Q, self.R,
                                       degree_of_stability, rtol, max_spacing, min_spacing)

    def _design(self, A, B) -> LqrDesign:
        if self.sample_period is None:
            return design_lqr(A, B, self.Q, self.R, self.degree_of_stability,
                              names=self.names, input_set=self.input_set)
        return design_dlqr(A, B, self.Q, self.R, self.sample_period,
                           self.degree_of_stability, input_set=self.input_set)

    def _fine_now(self, step: int) -> bool:
        f = self.fine_after
        if f is None:
            return False
        return bool(f(step)) if callable(f) else step >= f

    def due(self, step: int, fine: bool = False) -> bool:
        """Whether update(step, ...) would redesign (also latches fine mode)."""
        self.fine = self.fine or fine or self._fine_now(step)
        back = self.last_step is not None and step < self.last_step
        self.last_step = step
        return (self.design is None or self.fine or back
                or step - self.design_step >= self.every_n_steps)

    def update(self, step: int, A, B, fine: bool = False, at: tuple | None = None,
               plant: Callable | None = None) -> LqrDesign | InterpolatedDesign:
        """The design for this step: the cached one, or a new one when due: interpolated at
        `at` = (segment, s) when the table covers it, else exact for (A, B) (or plant() ->
        (A, B) when A is None, so an interpolated update never builds the plant)."""
        if self.due(step, fine):
            self.redesign_now(step, A, B, at, plant)
        return self.design

    def redesign_now(self, step: int, A, B, at: tuple | None = None,
                     plant: Callable | None = None) -> LqrDesign | InterpolatedDesign:
        """update's redesign, for a caller that has just asked due(step) (which latches the
        fine mode and the step; asking twice changes nothing)."""
        t0 = time.perf_counter()
        K = None if (self.table is None or at is None) else self.table.gain(*at)
        if K is not None:
            self.design = InterpolatedDesign(K, tuple(at), self.table.rtol,
                                             float(self.degree_of_stability), self.input_set)
        else:
            if A is None:
                A, B = plant()
            self.design = self._design(A, B)
            self.n_designs += 1
        self.last_design_time_s = time.perf_counter() - t0
        self.design_time_s += self.last_design_time_s
        self.design_step = step
        self.n_updates += 1
        return self.design
