"""Lyapunov tension and out-of-plane thrust law for the dumbbell tether (Abel 2006, eqs. 4.22-4.31).

T and F make the Lyapunov candidate of Abel eq. 4.23 decrease along the dynamics,
V' = -K3 lambda'^2 - K4 (lambda^2 + K2) phi'^2 <= 0, in nondimensional and dimensional forms;
the tension is clipped at >= 0 and the thrust at its limit. The law is derived again (the OCR'd
signs are not reliable): docs/dumbbell3d.md ("The Lyapunov law's derivation").
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from tether_base.controller import Command, StateFeedback
from tether_base.errors import ParameterError, ScenarioError
from tether_base.events import Event
from tether_base.validation import check_fields

__all__ = ["LyapunovGains", "LyapunovParams", "LyapunovController", "lyapunov_params_from",
           "build_lyapunov", "PHASE_GAINS",
           "lyapunov_function", "lyapunov_rate_closed_form"]


@dataclass(frozen=True)
class LyapunovGains:
    k1: float
    k2: float
    k3: float
    k4: float

    def __post_init__(self):
        check_fields(self, "controller.params.gains.").number("k1", "k2", "k3", "k4", ge=0)


# Abel 2006, sec. 4.1.2, Table 1 (the retrieval set is also used for stationkeeping).
PHASE_GAINS = {
    "retrieve": LyapunovGains(k1=0.93, k2=0.0002, k3=2.85, k4=1.8659),
    "deploy": LyapunovGains(k1=1.0941, k2=0.0077, k3=3.0035, k4=1.8659),
    "stationkeep": LyapunovGains(k1=0.93, k2=0.0002, k3=2.85, k4=1.8659),
}

CHANNELS = ("tension_N", "thrust_out_of_plane_N")
MAX_LENGTH_M = 1.0e8  # the dumbbell3d model's bound on r_m (tether_sim/models/dumbbell3d/bounds.py)
MAX_MASS_KG = 1.0e12  # validation.NODE_FLOAT_MAX: a mass the law's gains stay finite with

# packed controller parameters
C_K1, C_K2, C_K3, C_K4, C_L, C_RF, C_M, C_TMAX, C_FMAX, C_NONDIM, C_N = range(11)


@dataclass(frozen=True)
class LyapunovParams:
    phase: str
    target_length_m: float
    reference_length_m: float  # L of the nondimensionalisation (Abel: 100 km, the full length)
    subsatellite_mass_kg: float
    gains: LyapunovGains | None = None  # None: the phase's set from Abel's Table 1
    tension_max_N: float = math.inf
    thrust_max_N: float = math.inf
    form: str = "dimensional"  # or "nondimensional" (circular orbits, uses mean_motion_rad_s)
    mean_motion_rad_s: float = 0.0
    target_tolerance_m: float = 10.0  # |r - r_f| that counts as "target reached" (event only)

    def __post_init__(self):
        c = check_fields(self, "controller.params.")
        c.choice("phase", options=sorted(PHASE_GAINS))
        # lengths within the dumbbell's own bound on r_m (at most 1e8 m: a space elevator's
        # length); the law divides by the reference length and squares r / L
        c.number("target_length_m", "reference_length_m", "target_tolerance_m", gt=0,
                 le=MAX_LENGTH_M, unit="m")
        c.number("subsatellite_mass_kg", gt=0, le=MAX_MASS_KG, unit="kg")
        c.number("tension_max_N", "thrust_max_N", gt=0, allow_inf=True, unit="N")  # inf: no limit
        c.choice("form", options=("dimensional", "nondimensional"))
        c.number("mean_motion_rad_s", ge=0, unit="rad/s")
        if self.form == "nondimensional" and not self.mean_motion_rad_s > 0:
            raise ParameterError("controller.params.mean_motion_rad_s", self.mean_motion_rad_s,
                                 "> 0 for the nondimensional form")

    @property
    def effective_gains(self) -> LyapunovGains:
        return self.gains or PHASE_GAINS[self.phase]

    def packed(self) -> np.ndarray:
        g = self.effective_gains
        c = np.zeros(11)
        c[C_K1], c[C_K2], c[C_K3], c[C_K4] = g.k1, g.k2, g.k3, g.k4
        c[C_L] = self.reference_length_m
        c[C_RF] = self.target_length_m
        c[C_M] = self.subsatellite_mass_kg
        c[C_TMAX] = self.tension_max_N
        c[C_FMAX] = self.thrust_max_N
        c[C_NONDIM] = 1.0 if self.form == "nondimensional" else 0.0
        c[C_N] = self.mean_motion_rad_s
        return c


@numba.njit(cache=True)
def lyapunov_law(q, q_dot, orbit_rate, c, u, sat):
    """Fill u = [tension_N, thrust_out_of_plane_N] and the saturated flags; return the unclipped
    tension (N). q = [theta, phi, r], q_dot their rates, orbit rate in rad/s."""
    ph, r = q[1], q[2]  # the law depends on theta only through its rate
    thd, phd, rd = q_dot[0], q_dot[1], q_dot[2]
    k1, k2, k3, k4 = c[C_K1], c[C_K2], c[C_K3], c[C_K4]
    big_l, rf, m = c[C_L], c[C_RF], c[C_M]
    cph2 = math.cos(ph) ** 2
    if c[C_NONDIM] > 0.5:
        n = c[C_N]
        lam, lam_f = r / big_l, rf / big_l
        lam_p, th_p, ph_p = rd / (n * big_l), thd / n, phd / n
        t_nd = (3.0 * lam + k1 * (lam - lam_f)
                - (2.0 * k2 / lam) * (th_p * (1.0 + th_p) * cph2 + ph_p * ph_p) + k3 * lam_p)
        f_nd = -k4 * lam * ph_p
        scale = m * n * n * big_l
        tension, thrust = t_nd * scale, f_nd * scale
    else:
        w = orbit_rate
        tension = (m * w * w * (3.0 * r + k1 * (r - rf))
                   - (2.0 * k2 * m * big_l * big_l / r) * (thd * (w + thd) * cph2 + phd * phd)
                   + k3 * m * w * rd)
        thrust = -k4 * m * w * r * phd
    sat[0] = False
    sat[1] = False
    u[0] = tension
    if tension < 0.0:
        u[0] = 0.0
        sat[0] = True
    elif tension > c[C_TMAX]:
        u[0] = c[C_TMAX]
        sat[0] = True
    u[1] = thrust
    if thrust > c[C_FMAX]:
        u[1] = c[C_FMAX]
        sat[1] = True
    elif thrust < -c[C_FMAX]:
        u[1] = -c[C_FMAX]
        sat[1] = True
    return tension


def lyapunov_function(q, q_dot, mean_motion_rad_s, params: LyapunovParams) -> float:
    """V of eq. (4.23) in nondimensional units (circular orbit of mean motion n)."""
    g = params.effective_gains
    n, big_l = mean_motion_rad_s, params.reference_length_m
    th, ph, r = q
    thd, phd, rd = q_dot
    lam, lam_f = r / big_l, params.target_length_m / big_l
    lam_p, th_p, ph_p = rd / (n * big_l), thd / n, phd / n
    v1 = (th_p**2 * math.cos(ph) ** 2 + ph_p**2 + 3 * math.cos(ph) ** 2 * math.sin(th) ** 2
          + 4 * math.sin(ph) ** 2)
    return 0.5 * (lam_p**2 + g.k1 * (lam - lam_f) ** 2 + (g.k2 + lam**2) * v1)


def lyapunov_rate_closed_form(q, q_dot, mean_motion_rad_s, params: LyapunovParams) -> float:
    """dV/dtau = -K3 lambda'^2 - K4 (lambda^2 + K2) phi'^2 for the unclipped law (eq. 4.27)."""
    g = params.effective_gains
    n, big_l = mean_motion_rad_s, params.reference_length_m
    lam = q[2] / big_l
    lam_p, ph_p = q_dot[2] / (n * big_l), q_dot[1] / n
    return -g.k3 * lam_p**2 - g.k4 * (lam**2 + g.k2) * ph_p**2


class LyapunovController(StateFeedback):
    """Stateless apart from the one-shot 'target reached' event."""

    name = "lyapunov"
    channel_names = CHANNELS

    def __init__(self, params: LyapunovParams):
        self.params = params
        self.packed = params.packed()
        self.law_kernel = lyapunov_law
        self._target_reported = False

    def command_at(self, q, q_dot, orbit_rate_rad_s: float, time_s: float | None = None) -> Command:
        """The law at one state; time_s is accepted for a uniform controller interface (the law
        depends on the state only)."""
        u, sat = np.empty(2), np.zeros(2, dtype=bool)
        lyapunov_law(np.asarray(q, float), np.asarray(q_dot, float), float(orbit_rate_rad_s),
                     self.packed, u, sat)
        events = ()
        near = abs(q[2] - self.params.target_length_m) <= self.params.target_tolerance_m
        if self.params.phase != "stationkeep" and near and not self._target_reported:
            self._target_reported = True
            events = (Event("manoeuvre_complete",
                            f"{self.params.phase}: separation within "
                            f"{self.params.target_tolerance_m} m of the target "
                            f"{self.params.target_length_m} m"),)
        return Command(CHANNELS, u, sat, self.params.phase, events)


def lyapunov_params_from(params: dict[str, Any], model) -> LyapunovParams:
    """LyapunovParams from a flat or nested mapping; mass and mean motion default to the model's."""
    params = dict(params)
    gains = params.pop("gains", None)
    flat_gains = {k: params.pop(k) for k in ("k1", "k2", "k3", "k4") if k in params}
    if gains is not None and flat_gains:
        raise ScenarioError(
            "controller.params: give gains either as a 'gains' mapping or as k1..k4")
    gains = gains if gains is not None else (flat_gains or None)
    known = {f.name for f in dataclasses.fields(LyapunovParams)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ScenarioError(f"controller.params: unknown field(s) {unknown}; "
                            f"known: {sorted(known | {'k1', 'k2', 'k3', 'k4'})}")
    if gains is not None:
        missing = sorted({"k1", "k2", "k3", "k4"} - set(gains))
        if missing:
            raise ScenarioError(f"controller.params.gains: missing {missing}")
        gains = LyapunovGains(**gains)  # validates (float() would turn true into 1.0)
    # the model supplies what the scenario leaves out; a node without a model gives both
    if "subsatellite_mass_kg" not in params:
        params["subsatellite_mass_kg"] = model.params.subsatellite_mass_kg
    if "mean_motion_rad_s" not in params:
        params["mean_motion_rad_s"] = model.params.orbit.mean_motion_rad_s
    return LyapunovParams(gains=gains, **params)


def build_lyapunov(params: dict[str, Any], model) -> "LyapunovController":
    """The in-process controller of a scenario's controller.params.

    Model: dumbbell3d, in tension mode."""
    if tuple(model.input_names) != CHANNELS:
        raise ScenarioError(
            f"controller lyapunov commands {list(CHANNELS)} but model {model.name} takes "
            f"{list(model.input_names)}: set model.params.reel_mode: tension")
    return LyapunovController(lyapunov_params_from(params, model))
