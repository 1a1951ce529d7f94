"""Compiled integration of x_dot = f(t, x, u) over one control period with u held (zero-order hold).

Why a hand-written Dormand-Prince 5(4) in numba rather than scipy's `solve_ivp`: a control
period is short (1 s) against the dynamics (an orbit is ~5,300 s), so restarting `solve_ivp`
every period costs far more in Python overhead than the integration itself. The compiled
stepper keeps its step size from one period to the next and, with the held input, gives the
same numbers in the ROS sim node and in the in-process loop (both call this function).

Error control: mixed absolute/relative, err_i / (atol + rtol * max(|x_i|, |x_new_i|)), RMS norm,
standard PI-free step-size update with safety 0.9 and factor limits [0.2, 5] (Hairer, Norsett &
Wanner, Solving ODEs I, sec. II.4). The last step is shortened to land on the period's end.
"""

from __future__ import annotations

import numba
import numpy as np

from tether_base.run_spec import IntegratorSettings

__all__ = ["IntegratorSettings", "integrate_interval", "dopri5_interval", "N_WORK_ROWS"]

# Dormand-Prince 5(4) tableau
_C2, _C3, _C4, _C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
_B1, _B3, _B4, _B5, _B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
# error coefficients b - b_hat
_E1, _E3, _E4, _E5, _E6, _E7 = (71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525,
                                -1 / 40)


N_WORK_ROWS = 9  # xs, x_new, k1..k7


@numba.njit(inline="always")
def _trial_step(rhs, t, h_try, x, u, p, atol, rtol, work):
    """One Dormand-Prince step of h_try from (t, x): the stages k2..k7 (k1 is given), the
    5th-order solution into x_new (work[1]) and the RMS of the scaled error estimate."""
    n = x.size
    xs, x_new = work[0], work[1]
    k1, k2, k3, k4, k5, k6, k7 = work[2], work[3], work[4], work[5], work[6], work[7], work[8]
    for i in range(n):
        xs[i] = x[i] + h_try * (_A21 * k1[i])
    rhs(t + _C2 * h_try, xs, u, p, k2)
    for i in range(n):
        xs[i] = x[i] + h_try * (_A31 * k1[i] + _A32 * k2[i])
    rhs(t + _C3 * h_try, xs, u, p, k3)
    for i in range(n):
        xs[i] = x[i] + h_try * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
    rhs(t + _C4 * h_try, xs, u, p, k4)
    for i in range(n):
        xs[i] = x[i] + h_try * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
    rhs(t + _C5 * h_try, xs, u, p, k5)
    for i in range(n):
        xs[i] = x[i] + h_try * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i]
                                + _A65 * k5[i])
    rhs(t + h_try, xs, u, p, k6)
    for i in range(n):
        x_new[i] = x[i] + h_try * (_B1 * k1[i] + _B3 * k3[i] + _B4 * k4[i] + _B5 * k5[i]
                                   + _B6 * k6[i])
    rhs(t + h_try, x_new, u, p, k7)
    err = 0.0
    for i in range(n):
        e_i = h_try * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i]
                       + _E7 * k7[i])
        scale = atol + rtol * max(abs(x[i]), abs(x_new[i]))
        err += (e_i / scale) ** 2
    return np.sqrt(err / n)


# not cached on disk: numba cannot reliably cache functions that take other compiled
# functions as arguments (the cache index fails to pickle the dispatcher type)
@numba.njit
def dopri5_interval(rhs, t0, t1, x, u, p, rtol, atol, h_max, h_guess, max_steps, work):
    """Integrate x in place from t0 to t1 with input u held. Returns (h_next, n_accepted, status).

    `work` is a (N_WORK_ROWS, x.size) scratch array owned by the caller, so a loop over many
    periods allocates nothing. status: 0 ok, 1 too many steps, 2 step size underflow,
    3 non-finite state.
    """
    n = x.size
    x_new, k1, k7 = work[1], work[2], work[8]
    t = t0
    span = t1 - t0
    h = min(h_guess, h_max, span)
    if h <= 0.0:
        h = min(h_max, span)
    rhs(t, x, u, p, k1)
    accepted = 0
    steps = 0
    h_next = h
    while t < t1:
        if steps >= max_steps:
            return h_next, accepted, 1
        steps += 1
        last = False
        if t + h >= t1 - 1e-12 * span:
            h_try = t1 - t
            last = True
        else:
            h_try = h
        err = _trial_step(rhs, t, h_try, x, u, p, atol, rtol, work)
        if not np.isfinite(err):
            if h_try < 1e-14 * max(1.0, abs(t)):
                return h_next, accepted, 3
            h = 0.2 * h_try
            continue
        if err <= 1.0:
            t = t1 if last else t + h_try
            for i in range(n):
                x[i] = x_new[i]
                k1[i] = k7[i]  # first same as last
            accepted += 1
            factor = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** -0.2))
            h_new = min(h_max, h_try * factor)
            if last:
                # a step cut short to land on t1 says little about the step to use next
                h_next = max(h, h_new)
            else:
                h = h_new
                h_next = h_new
        else:
            h = h_try * max(0.2, 0.9 * err ** -0.2)
            if h < 1e-14 * max(1.0, abs(t)):
                return h_next, accepted, 2
    for i in range(n):
        if not np.isfinite(x[i]):
            return h_next, accepted, 3
    return h_next, accepted, 0


def integrate_interval(rhs, t0: float, t1: float, x0: np.ndarray, u: np.ndarray, p: np.ndarray,
                       settings: IntegratorSettings, h_guess: float):
    """Python entry point: returns (x1, h_next, n_accepted, status); x0 is not modified."""
    x = np.array(x0, dtype=float)
    work = np.empty((N_WORK_ROWS, x.size))
    h_next, accepted, status = dopri5_interval(
        rhs, float(t0), float(t1), x, np.asarray(u, float), p, settings.rtol, settings.atol,
        settings.max_step_s, float(h_guess), settings.max_steps_per_period, work)
    return x, h_next, accepted, status
