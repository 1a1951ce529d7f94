"""Steady-state Kalman filter for output feedback, and the estimator -> controller composite.

Pure numpy/scipy: no ROS, no model import. The caller supplies a continuous linear model
    x' = A x + B u,   y = C x + v
in well-scaled (e.g. nondimensional) deviation variables and the sample period. The filter
runs at the control period on a zero-order-held input:
    predict   x-_k = A_d x_{k-1} + B_d u_{k-1}        (A_d, B_d: exact discretization, expm)
    correct   x_k  = x-_k + L (y_k - C x-_k)
with the steady-state gain of the predictor Riccati equation
    P = A_d P A_d^T - A_d P C^T (C P C^T + R)^-1 C P A_d^T + Q_d,   L = P C^T (C P C^T + R)^-1
(P the a-priori covariance, L the measurement-update gain of the "current" estimator: the
estimate of step k uses measurement k, so the controller acts on the newest information).
Q_d = W T is the rectangle-rule discretization of a continuous white process noise of
intensity W (the same rule as tether_control.lqr.design_dlqr uses for the LQR weights); R is
the covariance of one sample's measurement noise. W and R are design weights: the simulated
noise (the sim's `measurement` section) may be zero while they are not.

The error e_k = x_k - x_k obeys e_k = (I - L C) A_d e_{k-1} (noise aside): the estimator's
poles are the eigenvalues of (I - L C) A_d, reported as continuous equivalents log(z) / T.

An output set from which some mode of A cannot be seen is refused (`ParameterError` naming
the set and the mode): the Popov-Belevitch-Hautus test on (A^T, C^T), with C's rows normalised
and scaled to ||A|| as in tether_control.lqr.uncontrollable_modes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from tether_base.controller import ControllerBase, Observation
from tether_base.errors import ParameterError
from tether_control.lqr import PBH_RTOL, uncontrollable_modes

__all__ = ["KalmanDesign", "design_steady_state_kalman", "SteadyStateKalman",
           "EstimatedFeedback", "unobservable_modes", "weight_matrix"]


def unobservable_modes(a, c, rtol: float = PBH_RTOL) -> np.ndarray:
    """Eigenvalues of A that the outputs C x cannot see (PBH test on the dual pair), stable or not.
    """
    return uncontrollable_modes(np.asarray(a, float).T, np.asarray(c, float).T, rtol=rtol,
                                only_unstable=False)


@dataclass(frozen=True)
class KalmanDesign:
    a_d: np.ndarray          # (n, n) discrete transition over one period
    b_d: np.ndarray          # (n, m)
    c: np.ndarray            # (p, n)
    gain: np.ndarray         # L, (n, p)
    covariance: np.ndarray   # P, a-priori steady-state covariance
    poles: np.ndarray        # continuous equivalents of eig((I - L C) A_d), slowest first
    period: float            # in the time unit of A


def design_steady_state_kalman(a, b, c, period: float, process_weights, measurement_weights,
                               output_set: str = "C", fields: dict | None = None) -> KalmanDesign:
    """The steady-state filter of the module docstring.

    process_weights: W, (n, n) symmetric positive semidefinite (or a length-n diagonal);
    measurement_weights: R, (p, p) symmetric positive definite (or a length-p diagonal);
    output_set names C in errors, `fields` maps "W" / "R" to the caller's parameter names.

    Raises:
        ParameterError: an unobservable output set (naming the modes, in the time unit of A),
            W not positive semidefinite, R not positive definite, wrong shapes, period <= 0.
    """
    names = {"W": "process_weights", "R": "measurement_weights", **(fields or {})}
    a, b, c = (np.atleast_2d(np.asarray(m, float)) for m in (a, b, c))
    n, p = a.shape[0], c.shape[0]
    if not (period > 0 and math.isfinite(period)):
        raise ParameterError("period", period, "a finite number > 0")
    if a.shape != (n, n) or b.shape[0] != n or c.shape[1] != n:
        raise ParameterError("A/B/C", (a.shape, b.shape, c.shape), "A (n, n), B (n, m), C (p, n)")
    w = weight_matrix(names["W"], process_weights, n, strict=False)
    r = weight_matrix(names["R"], measurement_weights, p, strict=True)
    hidden = unobservable_modes(a, c)
    if hidden.size:
        modes = ", ".join(f"{z:.4g}" for z in hidden)
        raise ParameterError(output_set, "an output set that leaves modes unseen",
                             f"an observable output set (PBH test, rtol {PBH_RTOL:g}); "
                             f"unobservable eigenvalue(s) of A: {modes}")
    m = b.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a, b
    phi = sla.expm(block * period)
    a_d, b_d = phi[:n, :n], phi[:n, n:]
    try:
        cov = sla.solve_discrete_are(a_d.T, c.T, w * period, r)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ParameterError(names["W"], "weights without a stabilising filter",
                             f"weights that excite every unstable mode ({exc})") from None
    cov = 0.5 * (cov + cov.T)
    gain = cov @ c.T @ np.linalg.inv(c @ cov @ c.T + r)
    z = np.linalg.eigvals((np.eye(n) - gain @ c) @ a_d).astype(complex)
    poles = np.log(z) / period
    if not np.all(np.abs(z) < 1.0):
        raise ParameterError(names["W"], "weights for which the filter is not stable",
                             "weights that excite every unstable mode")
    return KalmanDesign(a_d=a_d, b_d=b_d, c=c, gain=gain, covariance=cov,
                        poles=poles[np.lexsort((poles.imag, -poles.real))], period=float(period))


def weight_matrix(field: str, value, size: int, strict: bool) -> np.ndarray:
    """(size, size) symmetric weight from a diagonal or a matrix; PSD (PD if strict)."""
    arr = np.asarray(value, float)
    if arr.ndim == 1 and arr.size == size:
        arr = np.diag(arr)
    if arr.shape != (size, size) or not np.all(np.isfinite(arr)):
        raise ParameterError(field, value,
                             f"{size} finite numbers (a diagonal) or a {size}x{size} matrix")
    if np.linalg.norm(arr - arr.T) > 1e-10 * max(np.linalg.norm(arr), 1e-300):
        raise ParameterError(field, value, "a symmetric matrix")
    lam = np.linalg.eigvalsh(arr)
    if strict and not lam[0] > 1e-14 * max(lam[-1], 0.0):
        raise ParameterError(field, value, f"positive definite (smallest eigenvalue {lam[0]:.4g})")
    if not strict and lam[0] < -1e-12 * max(1.0, lam[-1]):
        raise ParameterError(field, value,
                             f"positive semidefinite (smallest eigenvalue {lam[0]:.4g})")
    return 0.5 * (arr + arr.T)


class SteadyStateKalman:
    """The filter of a KalmanDesign, stepping on deviation variables (module docstring).

    predict(x, u) -> x after one period, optional: a nonlinear prediction (the plant's own
    equations integrated over the period) in place of A_d x + B_d u, with the same constant
    gain (a constant-gain extended Kalman filter). Far from the design point the linear
    prediction's error acts on the estimate like a disturbance; the nonlinear one has none."""

    def __init__(self, design: KalmanDesign, initial_estimate=None, predict=None):
        self.design = design
        n = design.a_d.shape[0]
        self._x0 = np.zeros(n) if initial_estimate is None else np.asarray(initial_estimate, float)
        self._predict = predict
        # C of a selection of states (rows of the identity): the states measured directly
        c = design.c
        direct = np.all((c == 0) | (c == 1), axis=1) & (np.count_nonzero(c, axis=1) == 1)
        if not np.all(direct) or np.any(np.count_nonzero(c, axis=0) > 1):
            raise ValueError("SteadyStateKalman needs C to select states (rows of the identity)")
        self._measured = np.nonzero(c)[1]
        self._pick = c[:, self._measured]  # y @ pick -> the measured states, in state order
        self.x = None  # no measurement yet

    def update(self, y, u_previous=None) -> np.ndarray:
        """The estimate after measurement y; u_previous: the input held over the period that
        ended at y (ignored for the first measurement, which sets the measured states)."""
        d = self.design
        if self.x is None:  # the first measurement: taken as it is where it measures, the
            # initial estimate elsewhere (a steady-state gain absorbs a large first error only
            # partly, and passes the rest on to the states it does not measure)
            y = np.asarray(y, float)
            self.x = self._x0.copy()
            self.x[self._measured] = y @ self._pick
            return self.x
        else:
            u = np.zeros(d.b_d.shape[1]) if u_previous is None else np.asarray(u_previous, float)
            prior = (self._predict(self.x, u) if self._predict is not None
                     else d.a_d @ self.x + d.b_d @ u)
        self.x = prior + d.gain @ (np.asarray(y, float) - d.c @ prior)
        return self.x


class EstimatedFeedback(ControllerBase):
    """A controller on the estimate: `estimator.estimate(measurement) -> Observation of the
    full state`, then `feedback.command(estimate)`. The two parts are the estimator node and
    the controller node of the ROS wiring; in one process they are called in turn.

    `observes = "measurement"`: the loop that drives it hands it the sim's measurement (the
    `/tether/measurement` message), not the state."""

    observes = "measurement"

    def __init__(self, estimator, feedback):
        self.estimator, self.feedback = estimator, feedback
        self.name = feedback.name
        self.channel_names = feedback.channel_names
        self.last_estimate: Observation | None = None

    def warm_up(self, observation: Observation) -> None:
        """Two commands on a measurement made of a full-state observation (the measured
        coordinates picked out): the second runs the prediction, so the model's compiled
        equations are loaded now, not at step 1. Use on a throwaway instance."""
        names = list(observation.coordinate_names)
        rows = [names.index(c) for c in self.measured_coordinates]
        measured = Observation(observation.step, observation.time_s, observation.q[rows],
                               observation.q_dot[rows], observation.output_names,
                               observation.outputs, self.measured_coordinates,
                               np.zeros(len(self.channel_names)))
        self.command(measured)
        self.command(measured)

    @property
    def measured_coordinates(self) -> tuple[str, ...]:
        """What the sim must measure (the scenario's `measurement.coordinates` default)."""
        return tuple(self.estimator.measured)

    def command(self, observation: Observation):
        self.last_estimate = self.estimator.estimate(observation)
        return self.feedback.command(self.last_estimate)
