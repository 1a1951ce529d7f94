"""LQR and output feedback for `platform3d` (seed 002, the note "Dynamics and Control of a Space
Platform with a Tethered Subsatellite", section "Application of the Linear Quadratic Regulator").

One LQR per subsystem of the note's nondimensional linearization (or one coupled design),
converted to SI gains on the state's deviation from the equilibrium; optionally on the estimate
of a steady-state Kalman filter from the note's measurements. The design model, the weights and
the output feedback: docs/platform3d.md ("The LQR and output-feedback controller in detail").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tether_base.controller import Command, Observation, StateFeedback
from tether_base.errors import ParameterError, ScenarioError
from tether_base.validation import check_fields
from tether_control.estimator import (EstimatedFeedback, SteadyStateKalman,
                                      design_steady_state_kalman, weight_matrix)
from tether_control.lqr import LqrDesign, design_lqr

__all__ = ["Platform3dLqrParams", "Platform3dEstimatorParams", "Platform3dLqrDesign",
           "Platform3dLqr", "Platform3dEstimator", "design_platform_lqr", "least_damped_mode",
           "weight_study", "build_platform_controller", "MEASURED_BY_NOTE"]

_P = "controller.params."
MEASURED_BY_NOTE = ("l", "theta", "phi", "psi")  # "the length of the tether, and its rate, and
# the platform rotational angles and their rates are the only measurable components"
_UNIT = (1.0,) * 6


@dataclass(frozen=True)
class Platform3dEstimatorParams:
    """The filter's design (module docstring); weights in the note's variables."""

    measured_coordinates: tuple = MEASURED_BY_NOTE  # each with its rate
    # W on the 12 nondimensional states (kinematic then rate rows), a diagonal or a matrix. The
    # default weights the kinematic rows: it puts every estimator pole left of -0.87 omega at
    # the note's example (a rate-only W leaves the out-of-plane swing's pole near -0.015)
    process_weights: Any = (1e-3,) * 6 + (1e-6,) * 6
    # R on (measured coordinates, then their rates), nondimensional: 1e-6 = a 1e-3 standard
    # deviation (0.1 m of length at l_c = 100 m, 1 mrad, and rates of 1e-3 l_c omega, 1e-3 omega)
    measurement_weights: Any = None  # None: 1e-6 each
    # "nonlinear": the model's equations integrated over the period (one classical Runge-Kutta
    # step: the fastest mode, 2.4 omega, moves 0.03 rad per 10 s period, so its local error is
    # ~1e-10); "linear": A_d x + B_d u of the design model
    prediction: str = "nonlinear"

    def __post_init__(self):
        check_fields(self, _P + "estimator.").choice("prediction", options=("nonlinear", "linear"))
        coords = self.measured_coordinates
        if isinstance(coords, str) or not isinstance(coords, (list, tuple)) or not coords \
                or not all(isinstance(c, str) for c in coords) or len(set(coords)) != len(coords):
            raise ParameterError(_P + "estimator.measured_coordinates", coords,
                                 "a non-empty list of distinct coordinate names")
        object.__setattr__(self, "measured_coordinates", tuple(coords))


@dataclass(frozen=True)
class Platform3dLqrParams:
    # Q: 6 numbers (a diagonal) or a 6 x 6 symmetric positive semidefinite matrix; R: 2 numbers
    # or a 2 x 2 symmetric positive definite matrix; in the note's variables (module docstring)
    in_plane_state_weights: Any = _UNIT
    in_plane_input_weights: Any = (1.0, 1.0)
    out_of_plane_state_weights: Any = _UNIT
    out_of_plane_input_weights: Any = (1.0, 1.0)
    degree_of_stability: float = 0.0  # h, units of omega: every pole left of -h
    design: str = "subsystems"  # or "coupled"
    feedback: str = "state"  # or "estimate" (the Kalman filter on the sim's measurements)
    estimator: Any = None  # Platform3dEstimatorParams fields (feedback: estimate)
    nodes: str = "separate"  # feedback: estimate over ROS 2: estimator and LQR nodes, or "one"

    def __post_init__(self):
        c = check_fields(self, _P)
        c.number("degree_of_stability", ge=0, unit="(units of the orbit rate)")
        c.choice("design", options=("subsystems", "coupled"))
        c.choice("feedback", options=("state", "estimate"))
        c.choice("nodes", options=("separate", "one"))
        est = self.estimator
        if est is not None and not isinstance(est, (dict, Platform3dEstimatorParams)):
            raise ParameterError(_P + "estimator", est, "a mapping of estimator settings")
        if isinstance(est, dict):
            from tether_base.registry import construct

            est = construct(Platform3dEstimatorParams, est, _P + "estimator")
        if est is not None and self.feedback != "estimate":
            raise ParameterError(_P + "estimator", "given", "absent unless feedback: estimate")
        if self.feedback == "estimate" and est is None:
            est = Platform3dEstimatorParams()
        object.__setattr__(self, "estimator", est)


def _matrix(field: str, value, n: int) -> np.ndarray:
    """A diagonal (n numbers) or an n x n matrix, unvalidated beyond its shape (design_lqr
    checks symmetry and definiteness and names the field)."""
    try:
        arr = np.asarray(value, float)
    except (TypeError, ValueError):
        raise ParameterError(field, value, f"{n} numbers or an {n}x{n} matrix") from None
    if arr.ndim == 1 and arr.size == n:
        return np.diag(arr)
    if arr.shape != (n, n):
        raise ParameterError(field, value, f"{n} numbers (a diagonal) or an {n}x{n} matrix")
    return arr


def least_damped_mode(poles) -> complex | None:
    """The oscillatory pole (Im > 0) with the largest real part, or None when all are real:
    the note's "least-damped oscillatory mode" of Figs. 2-3."""
    p = np.asarray(poles, complex)
    osc = p[p.imag > 1e-9]
    return complex(osc[np.argmax(osc.real)]) if osc.size else None


@dataclass(frozen=True)
class Platform3dLqrDesign:
    in_plane: LqrDesign | None  # None for design: coupled
    out_of_plane: LqrDesign | None
    gain_nd: np.ndarray  # (4, 12) on x_nd
    gain_si: np.ndarray  # (4, 12) on x - x_eq (N or N m per m, rad, m/s, rad/s)
    closed_loop_poles: np.ndarray  # of the full linear model with gain_nd, units of omega
    coupled: LqrDesign | None = None

    def least_damped(self, subsystem: str) -> complex | None:
        d = self.in_plane if subsystem == "in_plane" else self.out_of_plane
        return least_damped_mode(d.closed_loop_poles) if d is not None else None


def design_platform_lqr(nl, params: Platform3dLqrParams) -> Platform3dLqrDesign:
    """The design of the module docstring on a `NoteLinearization`.

    Raises:
        ParameterError: a weight of the wrong shape, Q not positive semidefinite or R not
            positive definite (naming the parameter), an input set that cannot reach an unstable
            mode, or block gains that do not stabilise the coupled model.
    """
    ii, oo = list(nl.in_plane_states), list(nl.out_of_plane_states)
    ui, uo = list(nl.in_plane_inputs), list(nl.out_of_plane_inputs)
    h = params.degree_of_stability
    q_in = _matrix(_P + "in_plane_state_weights", params.in_plane_state_weights, len(ii))
    r_in = _matrix(_P + "in_plane_input_weights", params.in_plane_input_weights, len(ui))
    q_out = _matrix(_P + "out_of_plane_state_weights", params.out_of_plane_state_weights, len(oo))
    r_out = _matrix(_P + "out_of_plane_input_weights", params.out_of_plane_input_weights, len(uo))
    n, m = nl.a_nd.shape[0], nl.b_nd.shape[1]
    k_nd = np.zeros((m, n))
    d_in = d_out = coupled = None
    if params.design == "subsystems":
        d_in = design_lqr(nl.a_nd[np.ix_(ii, ii)], nl.b_nd[np.ix_(ii, ui)], q_in, r_in, h,
                          names={"Q": _P + "in_plane_state_weights",
                                 "R": _P + "in_plane_input_weights",
                                 "degree_of_stability": _P + "degree_of_stability"},
                          input_set="tension and pitch torque")
        d_out = design_lqr(nl.a_nd[np.ix_(oo, oo)], nl.b_nd[np.ix_(oo, uo)], q_out, r_out, h,
                           names={"Q": _P + "out_of_plane_state_weights",
                                  "R": _P + "out_of_plane_input_weights",
                                  "degree_of_stability": _P + "degree_of_stability"},
                           input_set="roll and yaw torques")
        k_nd[np.ix_(ui, ii)] = d_in.K
        k_nd[np.ix_(uo, oo)] = d_out.K
    else:
        q, r = np.zeros((n, n)), np.zeros((m, m))
        q[np.ix_(ii, ii)], q[np.ix_(oo, oo)] = q_in, q_out
        r[np.ix_(ui, ui)], r[np.ix_(uo, uo)] = r_in, r_out
        coupled = design_lqr(nl.a_nd, nl.b_nd, q, r, h,
                             names={"Q": _P + "in_plane_state_weights/out_of_plane_state_weights",
                                    "R": _P + "in_plane_input_weights/out_of_plane_input_weights",
                                    "degree_of_stability": _P + "degree_of_stability"},
                             input_set="all four inputs")
        k_nd = coupled.K
    poles = np.linalg.eigvals(nl.a_nd - nl.b_nd @ k_nd)
    poles = poles[np.lexsort((poles.imag, -poles.real))]
    if poles.real.max() >= -h:
        raise ParameterError(_P + "design", params.design,
                             "coupled: the subsystem gains leave the coupled linear model with "
                             f"the pole {poles[0]:.4g} (units of omega; h2 != 0 couples the "
                             "subsystems)")
    k_si = nl.input_scale @ k_nd @ nl.state_scale
    return Platform3dLqrDesign(in_plane=d_in, out_of_plane=d_out, gain_nd=k_nd, gain_si=k_si,
                               closed_loop_poles=poles, coupled=coupled)


def weight_study(nl, q_scales, r_scales, subsystem: str) -> np.ndarray:
    """Real part of the least-damped oscillatory closed-loop mode (units of omega) of one
    subsystem for Q = q I, R = r I: array (len(r_scales), len(q_scales)), nan where every pole
    is real (the note's Figs. 2-3 plot this against Q for a few R)."""
    states = list(nl.in_plane_states if subsystem == "in_plane" else nl.out_of_plane_states)
    inputs = list(nl.in_plane_inputs if subsystem == "in_plane" else nl.out_of_plane_inputs)
    a, b = nl.a_nd[np.ix_(states, states)], nl.b_nd[np.ix_(states, inputs)]
    out = np.full((len(r_scales), len(q_scales)), np.nan)
    for i, r in enumerate(r_scales):
        for j, q in enumerate(q_scales):
            d = design_lqr(a, b, q * np.eye(len(states)), r * np.eye(len(inputs)),
                           names={"Q": "q", "R": "r"})
            mode = least_damped_mode(d.closed_loop_poles)
            if mode is not None:
                out[i, j] = mode.real
    return out


class Platform3dLqr(StateFeedback):
    """u = -K_SI (x - x_eq), clipped to the model's input limits (module docstring)."""

    name = "platform_lqr"

    def __init__(self, params: Platform3dLqrParams, model):
        if model.name != "platform3d":  # every model has its registry name (tether_base.model)
            raise ScenarioError("controller platform_lqr is designed for the platform3d model, "
                                f"not {model.name!r}")
        self.params, self.model = params, model
        self.linearization = nl = model.note_linearization()
        self.design = design_platform_lqr(nl, params)
        self.channel_names = tuple(model.input_names)
        self.x_eq = np.asarray(nl.x_eq, float)
        self.low, self.high = (np.asarray(v, float) for v in model.input_limits())
        self.mode = "lqr"

    def command_at(self, q, q_dot, orbit_rate_rad_s: float, time_s: float | None = None) -> Command:
        dx = np.concatenate((q, q_dot)) - self.x_eq
        u = -(self.design.gain_si @ dx)
        clipped = np.clip(u, self.low, self.high)
        return Command(self.channel_names, clipped, clipped != u, self.mode)

    def weight_study(self, q_scales, r_scales, subsystem: str) -> np.ndarray:
        return weight_study(self.linearization, q_scales, r_scales, subsystem)


class Platform3dEstimator:
    """The steady-state Kalman filter on the note's measurements (module docstring):
    estimate(measurement Observation) -> Observation of the whole state (SI)."""

    def __init__(self, params: Platform3dEstimatorParams, model, control_period_s: float):
        nl = model.note_linearization()
        names = list(model.coordinate_names)
        missing = [c for c in params.measured_coordinates if c not in names]
        if missing:
            raise ParameterError(_P + "estimator.measured_coordinates",
                                 list(params.measured_coordinates),
                                 f"coordinates of the model {names}; unknown: {missing}")
        self.coordinate_names = tuple(names)
        self.measured = tuple(params.measured_coordinates)
        nq = len(names)
        rows = [names.index(c) for c in self.measured]
        self.rows = rows + [nq + i for i in rows]  # coordinates, then their rates
        n = nl.a_nd.shape[0]
        c = np.zeros((len(self.rows), n))
        c[np.arange(len(self.rows)), self.rows] = 1.0
        weights = (params.measurement_weights if params.measurement_weights is not None
                   else np.full(len(self.rows), 1e-6))
        period_nd = control_period_s * nl.orbit_rate_rad_s
        self.design = design_steady_state_kalman(
            nl.a_nd, nl.b_nd, c, period_nd, weight_matrix(_P + "estimator.process_weights",
                                                          params.process_weights, n, strict=False),
            weight_matrix(_P + "estimator.measurement_weights", weights, len(self.rows),
                          strict=True),
            output_set=_P + "estimator.measured_coordinates")
        self.s_diag = np.diag(nl.state_scale).copy()
        self.u_scale = np.diag(nl.input_scale).copy()
        self.u_inv = 1.0 / self.u_scale
        self.x_eq = np.asarray(nl.x_eq, float)
        self._rhs, self.period_s = model.rhs, float(control_period_s)
        predict = self._predict_nonlinear if params.prediction == "nonlinear" else None
        self.filter = SteadyStateKalman(self.design, predict=predict)  # starts at the equilibrium

    def _predict_nonlinear(self, x_nd, u_nd):
        """One RK4 step of the model over the period, in the filter's variables."""
        x = self.x_eq + x_nd / self.s_diag
        u, h, f = u_nd * self.u_scale, self.period_s, self._rhs
        k1 = f(0.0, x, u)  # the model is autonomous on its circular orbit
        k2 = f(0.0, x + 0.5 * h * k1, u)
        k3 = f(0.0, x + 0.5 * h * k2, u)
        k4 = f(0.0, x + h * k3, u)
        return (x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4) - self.x_eq) * self.s_diag

    @property
    def poles(self) -> np.ndarray:
        """Estimator poles, units of omega (continuous equivalents)."""
        return self.design.poles

    def estimate(self, observation: Observation) -> Observation:
        names = tuple(observation.coordinate_names)
        if names and names != self.measured:
            raise ValueError(f"measurement carries coordinates {list(names)}; the estimator was "
                             f"designed for {list(self.measured)} (controller.params.estimator."
                             "measured_coordinates)")
        y_si = np.concatenate((observation.q, observation.q_dot))
        y_nd = (y_si - self.x_eq[self.rows]) * self.s_diag[self.rows]
        applied = np.asarray(observation.applied_inputs, float)
        u_nd = applied * self.u_inv if applied.size == self.u_inv.size else None
        x_nd = self.filter.update(y_nd, u_nd)
        x = self.x_eq + x_nd / self.s_diag
        nq = len(self.coordinate_names)
        return Observation(observation.step, observation.time_s, x[:nq], x[nq:],
                           tuple(observation.output_names), np.asarray(observation.outputs),
                           self.coordinate_names, applied)


def build_platform_controller(params: dict, model, control_period_s: float | None = None):
    """The in-process controller of `controller: {name: platform_lqr, params: ...}`:
    Platform3dLqr, or EstimatedFeedback(Platform3dEstimator, Platform3dLqr) for feedback: estimate
    (control_period_s, the filter's sample period, is then required)."""
    from tether_base.registry import construct

    p = construct(Platform3dLqrParams, params, "controller.params")
    lqr = Platform3dLqr(p, model)
    if p.feedback == "state":
        return lqr
    if control_period_s is None:
        raise ScenarioError("controller platform_lqr with feedback: estimate needs the control "
                            "period (the filter's sample period)")
    return EstimatedFeedback(Platform3dEstimator(p.estimator, model, control_period_s), lqr)
