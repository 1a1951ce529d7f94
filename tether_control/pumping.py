"""Orbit pumping by retrieval and deployment in quasi-equilibrium (Ferro Ardanuy 2017, seed 003).

The length-rate law of the thesis (eq. 35, rebuilt here because the OCR lost it), held by
inverting the reel's rate servo; optional libration tracking (ours) and, at a stage switch,
a free or slewed transition instead of the thesis's jump of the libration state. The law's
derivation, the servo inversion, the tracking, braking and the cycle: docs/pumping.md ("The
controller in detail").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tether_base.controller import ORBIT_RATE_OUTPUT, Command, ControllerBase
from tether_base.events import Event
from tether_base.errors import ParameterError
from tether_base.validation import check_fields

__all__ = ["PumpingParams", "StageLaw", "stage_law", "PumpingController", "LAWS", "MODES",
           "TRANSITIONS"]

LAWS = ("mass_factor", "classic")
MODES = ("cycle", "stage", "constant_rate")
TRANSITIONS = ("free", "slew")
# coordinate order of the pumping model (tether_sim.models.pumping: q = r, nu, theta, l)
I_R, I_NU, I_TH, I_L = range(4)


@dataclass(frozen=True)
class PumpingParams:
    """controller.params of `pumping` (angles in degrees, as the thesis gives them)."""

    mode: str = "cycle"
    law: str = "mass_factor"  # the thesis's new law; "classic": Arnold's equal-mass law
    retrieval_angle_deg: float = 45.0  # thesis sec. 3.2 (the optimum of sin cos)
    deployment_angle_deg: float = -1.0  # thesis sec. 3.3
    length_factor: float = 0.15  # thesis sec. 3.3-3.4
    cycles: int = 0  # complete retrieval/deployment cycles, then hold the length; 0: no limit
    stage_angle_deg: float = 45.0  # mode "stage": one law at this angle for the whole run
    rate_m_s: float = 0.0  # mode "constant_rate": l_dot (the linearly increasing case, eq. 47)
    transition: str = "free"
    slew_time_s: float = 600.0  # ours
    length_tracking_time_s: float = 60.0  # ours: well above the reel's time constant
    # ours: the tether pulls only while the reel's outward acceleration stays below
    # (g1 - g2).e + l psi_dot^2 ~ n^2 l (3 cos^2(theta) - 1) + l psi_dot^2 (0.018 m/s^2 at
    # l = 15 km, theta = 45 deg, r = 8000 km): reversing the reel from retrieval to deployment
    # at once would let it go slack. The command is limited so that the reel servo's
    # acceleration (u - l_dot)/tau_reel stays below this fraction of that bound.
    taut_fraction: float = 0.5
    # ours, not the thesis's: libration tracking through the length rate (module docstring),
    # bandwidth in units of the orbit rate n; 0: off, the thesis's open-loop law
    libration_feedback_bandwidth: float = 0.0
    libration_feedback_damping: float = 0.7
    # with feedback: the reference angle goes from one stage's angle to the next's along a
    # rest-to-rest quintic in this time (ours; about a quarter of the 8000 km orbit's period)
    transition_time_s: float = 1800.0

    def __post_init__(self):
        c = check_fields(self, "controller.params.")
        c.choice("mode", options=MODES)
        c.choice("law", options=LAWS)
        c.choice("transition", options=TRANSITIONS)
        c.number("retrieval_angle_deg", gt=0, lt=90, unit="deg", note="retrieval needs theta > 0")
        c.number("deployment_angle_deg", gt=-90, lt=0, unit="deg",
                 note="deployment needs theta < 0")
        c.number("stage_angle_deg", gt=-90, lt=90, unit="deg")
        c.number("length_factor", gt=0, lt=1)
        c.number("rate_m_s", ge=-1e3, le=1e3, unit="m/s")
        c.number("slew_time_s", gt=0, le=1e7, unit="s")
        c.number("length_tracking_time_s", gt=0, le=1e7, unit="s")
        c.number("taut_fraction", gt=0, le=1)
        c.number("libration_feedback_bandwidth", ge=0, le=100, note="units of the orbit rate")
        c.number("libration_feedback_damping", gt=0, le=10)
        c.number("transition_time_s", gt=0, le=1e7, unit="s")
        if isinstance(self.cycles, bool) or not isinstance(self.cycles, int) or self.cycles < 0:
            raise ParameterError("controller.params.cycles", self.cycles, "an integer >= 0")


@dataclass(frozen=True)
class StageLaw:
    """l(tau) and l_dot(tau) of one quasi-equilibrium stage (module docstring)."""

    angle_rad: float
    start_time_s: float
    start_length_m: float
    a_per_s: float
    b_per_m_s: float

    def length_m(self, time_s: float) -> float:
        tau = time_s - self.start_time_s
        a, b, l_s = self.a_per_s, self.b_per_m_s, self.start_length_m
        growth = math.exp(a * tau)
        integral = math.expm1(a * tau) / a if a != 0.0 else tau  # (e^(a tau) - 1)/a
        return l_s * growth / (1.0 - b * l_s * integral)

    def rate_m_s(self, time_s: float) -> float:
        l = self.length_m(time_s)
        return self.a_per_s * l + self.b_per_m_s * l * l

    def acceleration_m_s2(self, time_s: float) -> float:
        """d/dt of rate_m_s: (a + 2 b l) l_dot."""
        l = self.length_m(time_s)
        return ((self.a_per_s + 2.0 * self.b_per_m_s * l)
                * (self.a_per_s * l + self.b_per_m_s * l * l))


def stage_law(angle_rad: float, start_time_s: float, start_length_m: float, radius_m: float,
              mu_m3_s2: float, mass_factor: float, law: str) -> StageLaw:
    """The law of a stage starting at (t, l) with the mass centre at radius r."""
    n = math.sqrt(mu_m3_s2 / radius_m**3)
    s, c = math.sin(angle_rad), math.cos(angle_rad)
    a = -1.5 * n * s * c
    beta = (mass_factor - 1.0) / (mass_factor + 1.0) if law == "mass_factor" else 0.0
    b = 0.75 * n * s * (5.0 * c * c - 1.0) * beta / radius_m
    return StageLaw(angle_rad, start_time_s, start_length_m, a, b)


def _quintic(s: float) -> tuple[float, float, float]:
    """(p, p', p'') of the rest-to-rest quintic 10 s^3 - 15 s^4 + 6 s^5 on s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return (s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2,
            60 * s * (1 - s) * (1 - 2 * s))


class PumpingController(ControllerBase):
    """The `pumping` controller: the quasi-equilibrium cycle, one stage, or a constant rate."""

    name = "pumping"

    def __init__(self, params: PumpingParams, model, control_period_s: float = 0.0):
        self.params = params
        self.control_period_s = float(control_period_s)
        self.channel_names = tuple(model.input_names)
        mp = model.params
        self._mu = float(mp.gravitational_parameter_m3_s2)
        self._mass_factor = float(mp.mass_factor)
        self._reduced_mass_kg = float(mp.reduced_mass_kg)
        self.stage = "start"
        self.law: StageLaw | None = None
        self.initial_length_m: float | None = None
        self.cycles_done = 0
        self._slew: tuple | None = None  # (t0, theta0, theta1, next stage)
        self._ramp = (0.0, 0.0, 0.0)  # (theta at the switch, stage angle, switch time s)
        self._reel_time_constant_s = float(mp.reel_time_constant_s)
        # exact gravity of the configuration, from the model (tether_sim.models.pumping)
        self._gravity_terms = model.gravity_terms

    # ---- the law ------------------------------------------------------------------------
    def command(self, observation) -> Command:
        t = float(observation.time_s)
        q, q_dot = observation.q, observation.q_dot
        events: list[tuple] = []
        p = self.params
        if p.mode == "constant_rate":
            return self._out(p.rate_m_s, 0.0, "constant_rate", (), observation)
        if self.stage == "start":
            self.initial_length_m = float(q[I_L])
            first = "stage" if p.mode == "stage" else "retrieval"
            events.append(self._begin(first, t, q, observation))
        if p.mode == "cycle":
            events.extend(self._advance(t, q, observation))
        if self.stage == "slew":
            return self._out(0.0, self._slew_couple(t, q, q_dot, observation), "slew", events,
                             observation)
        if self.stage == "hold":
            return self._out(self._track(t, q, hold=True), 0.0, "hold", events, observation)
        return self._out(self._track(t, q, q_dot, observation), 0.0, self.stage, events,
                         observation)

    def _track(self, t, q, q_dot=None, observation=None, hold: bool = False) -> float:
        """Rate command: the law's rate inverted through the reel servo (r + tau_reel r_dot,
        held over the period: taken at its middle) plus the length-tracking term; with
        libration feedback, the law at the measured length plus the feedback term."""
        error = self.law.length_m(t) - float(q[I_L])
        if hold:
            return error / self.params.length_tracking_time_s
        if self.params.libration_feedback_bandwidth > 0 and q_dot is not None:
            return self._with_feedback(t, q, q_dot, observation)
        t_mid = t + 0.5 * self.control_period_s
        return (self.law.rate_m_s(t_mid)
                + self._reel_time_constant_s * self.law.acceleration_m_s2(t_mid)
                + error / self.params.length_tracking_time_s)

    def _with_feedback(self, t, q, q_dot, observation) -> float:
        """The length rate that makes the libration track the reference (module docstring),
        plus the reel servo's lag at the stage law's rate of change."""
        p, law = self.params, self.law
        r, th, l = float(q[I_R]), float(q[I_TH]), float(q[I_L])
        r_dot, nu_dot, thd = float(q_dot[I_R]), float(q_dot[I_NU]), float(q_dot[I_TH])
        psi_dot = nu_dot + thd
        if psi_dot <= 0.1 * nu_dot:  # the tether turns backwards: the inverse has no meaning
            return float(q_dot[I_L])
        th_ref, thd_ref, thdd_ref = self._reference(t)
        w = p.libration_feedback_bandwidth * math.sqrt(self._mu / r**3)
        thdd_cmd = (thdd_ref - 2.0 * p.libration_feedback_damping * w * (thd - thd_ref)
                    - w * w * (th - th_ref))
        c1, c2, along = self._gravity_terms(r, th, l)
        nu_ddot = (along - 2.0 * r_dot * nu_dot) / r
        rate = (r * math.sin(th) * (c1 - c2) - l * (thdd_cmd + nu_ddot)) / (2.0 * psi_dot)
        lag = self._reel_time_constant_s * (law.a_per_s + 2.0 * law.b_per_m_s * l) * rate
        return rate + lag

    def _reference(self, t: float) -> tuple[float, float, float]:
        """(theta_ref, its rate, its acceleration): the quintic from the switch's angle to the
        stage's, then the stage's angle."""
        th0, th1, t0 = self._ramp
        big_t = self.params.transition_time_s
        shape, d_shape, dd_shape = _quintic((t - t0) / big_t)
        return (th0 + (th1 - th0) * shape, (th1 - th0) * d_shape / big_t,
                (th1 - th0) * dd_shape / big_t**2)

    def _braking_distance_m(self, q, q_dot, observation) -> float:
        """How far the tether still retrieves while the reel stops at the taut limit."""
        l_dot = float(q_dot[I_L])
        if l_dot >= 0.0:
            return 0.0
        pull = self._pull(q, q_dot, observation)
        if pull <= 0.0:
            return math.inf
        return l_dot * l_dot / (2.0 * self.params.taut_fraction * pull)

    def _pull(self, q, q_dot, observation) -> float:
        """First-order outward acceleration the tether's tension can brake with (m/s^2)."""
        r, th, l = float(q[I_R]), float(q[I_TH]), float(q[I_L])
        psi_dot = observation.output(ORBIT_RATE_OUTPUT) + float(q_dot[I_TH])
        return self._mu / r**3 * l * (3.0 * math.cos(th) ** 2 - 1.0) + l * psi_dot**2

    def _angle(self, stage: str) -> float:
        p = self.params
        deg = {"retrieval": p.retrieval_angle_deg, "deployment": p.deployment_angle_deg,
               "stage": p.stage_angle_deg}[stage]
        return math.radians(deg)

    def _begin(self, stage: str, t: float, q, observation) -> tuple:
        """Start a stage's law from the measured state; its Event."""
        self.stage = stage
        if stage == "hold":
            self.law = StageLaw(0.0, t, float(q[I_L]), 0.0, 0.0)
        else:
            self.law = stage_law(self._angle(stage), t, float(q[I_L]), float(q[I_R]), self._mu,
                                 self._mass_factor, self.params.law)
            start = float(q[I_TH]) if self.params.transition == "free" else self._angle(stage)
            self._ramp = (start, self._angle(stage), t)
        return self._event(stage, t, q, observation)

    def _event(self, stage: str, t: float, q, observation) -> Event:
        names = ("time_s", "length_m", "theta_rad", "semi_major_axis_m", "eccentricity",
                 "semi_latus_rectum_m", "cm_angular_momentum_m2_s")
        values = (t, float(q[I_L]), float(q[I_TH]), *(_output(observation, n) for n in names[3:]))
        detail = (f"{stage} begins at t = {t:.1f} s, l = {q[I_L]:.1f} m, "
                  f"theta = {math.degrees(q[I_TH]):.3f} deg")
        return Event("stage", detail, names, values)

    def _advance(self, t: float, q, observation) -> list:
        """The cycle's switches, checked on the measured length (with tracking, less the
        braking distance)."""
        p = self.params
        l = float(q[I_L])
        if p.libration_feedback_bandwidth > 0:
            l -= self._braking_distance_m(q, observation.q_dot, observation)
        events = []
        if self.stage == "retrieval" and l <= p.length_factor * self.initial_length_m:
            events.append(self._switch("deployment", t, q, observation))
        elif self.stage == "deployment" and l >= self.initial_length_m:
            self.cycles_done += 1
            nxt = "hold" if p.cycles and self.cycles_done >= p.cycles else "retrieval"
            events.append(self._switch(nxt, t, q, observation))
        elif self.stage == "slew" and t >= self._slew[0] + p.slew_time_s:
            events.append(self._begin(self._slew[3], t, q, observation))
        return events

    def _switch(self, nxt: str, t, q, observation) -> tuple:
        if self.params.transition == "slew" and nxt != "hold":
            self._slew = (t, float(q[I_TH]), self._angle(nxt), nxt)
            self.stage = "slew"
            self.law = StageLaw(0.0, t, float(q[I_L]), 0.0, 0.0)
            return self._event("slew", t, q, observation)
        return self._begin(nxt, t, q, observation)

    def _slew_couple(self, t, q, q_dot, observation) -> float:
        """Couple (N m) that turns the tether along the quintic: the libration equation (with
        exact gravity) solved for the couple that gives the commanded theta_ddot."""
        t0, th0, th1, _ = self._slew
        big_t = self.params.slew_time_s
        shape, d_shape, dd_shape = _quintic((t - t0) / big_t)
        th_ref = th0 + (th1 - th0) * shape
        thd_ref = (th1 - th0) * d_shape / big_t
        thdd_ref = (th1 - th0) * dd_shape / big_t**2
        omega = 10.0 / big_t  # tracking bandwidth: ten per slew time, critically damped
        th, thd = float(q[I_TH]), float(q_dot[I_TH])
        thdd_cmd = thdd_ref - 2.0 * omega * (thd - thd_ref) - omega**2 * (th - th_ref)
        r, l, l_dot = float(q[I_R]), float(q[I_L]), float(q_dot[I_L])
        r_dot, nu_dot = float(q_dot[I_R]), float(q_dot[I_NU])
        psi_dot = nu_dot + thd
        c1, c2, along = self._gravity_terms(r, th, l)
        nu_ddot = (along - 2.0 * r_dot * nu_dot) / r
        # l psi_ddot = -2 l_dot psi_dot + r sin(theta)(c1 - c2) + tau/(m_r l),
        # psi_ddot = theta_ddot + nu_ddot
        free = (-2.0 * l_dot * psi_dot + r * math.sin(th) * (c1 - c2)) / l
        return self._reduced_mass_kg * l * l * (thdd_cmd + nu_ddot - free)

    def _taut_limit(self, rate: float, q, q_dot, observation) -> float:
        """The rate command, lowered where the reel would accelerate outward fast enough to let
        the tether go slack (PumpingParams.taut_fraction)."""
        r, th, l, l_dot = float(q[I_R]), float(q[I_TH]), float(q[I_L]), float(q_dot[I_L])
        psi_dot = observation.output(ORBIT_RATE_OUTPUT) + float(q_dot[I_TH])
        pull = self._mu / r**3 * l * (3.0 * math.cos(th) ** 2 - 1.0) + l * psi_dot**2
        return min(rate, l_dot + self._reel_time_constant_s * self.params.taut_fraction
                   * max(pull, 0.0))

    def _out(self, rate: float, couple: float, mode: str, events, observation) -> Command:
        rate = self._taut_limit(rate, observation.q, observation.q_dot, observation)
        return Command(self.channel_names, np.array([rate, couple]), np.zeros(2, dtype=bool),
                       mode, tuple(events))


def _output(observation, name: str) -> float:
    try:
        return observation.output(name)
    except KeyError:
        return math.nan
