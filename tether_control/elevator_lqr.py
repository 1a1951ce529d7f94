"""LQR state feedback for the tethered elevator (Modi, Bachmann & Misra 1993, secs. 3.2, 4, 5).

Design model. The paper's linear model is written in true anomaly theta (App. III):
    M q'' + C q' + K q = P + B~ u~,   ' = d/dtheta,   u~ = u / thetadot^2,
q = (psi, alpha, gamma[, x]). With x_th = [q, q'] this is x_th' = A_th x_th + B_th u~,
A_th = [[0, I], [-M^-1 K, -M^-1 C]], B_th = [0; M^-1 B~] (columns of the input set). Q and R
apply to x_th and u~ (notes sec. 1.3; sec. 7.3 shows this reading reproduces Fig. 4's efforts),
so Q is in 1/rad^2 (angles), 1/(rad/rad)^2 (rates), 1/m^2 and 1/(m/rad)^2 (offset) and R in
1/(N s^2)^2 or 1/(N m s^2)^2; the poles and h are in units of the orbit rate n.

Conversion to SI time (derived here). On the design's circular orbit thetadot = n is constant, so
q' = q_dot / thetadot and q'' = q_ddot / thetadot^2. The design gives u~ = -K_q q - K_v q', so
    u = thetadot^2 u~ = -(thetadot^2 K_q) q - (thetadot K_v) q_dot,
i.e. K_SI = [thetadot^2 K_q, thetadot K_v] acting on [q, q_dot] (N or N m per rad, per rad/s,
per m, per m/s). The current orbit rate is used (on an elliptic orbit this ignores the thetaddot
terms of the theta form, which the model's circular-orbit theta_form does not carry either).
The lengths enter the design as l, l' = l_dot / thetadot and l'' = l_ddot / thetadot^2; l_ddot
comes from the model's length profile when `command` is given the time, else it is taken as 0
(it only enters C and K through the small crawl-acceleration terms). P (the crawl's forcing) is
not fed forward: the paper's Fig. 12 shows "a small deviation caused by P".

Defaults (ours; the paper states neither the weights per figure nor h). Q: the paper's typical
1e10 (angles), 1e5 (angle rates), 1 (offset and its rate). R and h per input set
(DEFAULT_INPUT_WEIGHTS, DEFAULT_DEGREE_OF_STABILITY), each inside the paper's 1e-5..1e-10:
- thruster: R = 1e-6 (thrusters, wheel), h = 3.75: the smallest h with which the paper's criterion
  (dominant poles left of -1 and within +/-45 deg, tether_control.lqr) holds at l1 = l2 = 5 km.
  The price is larger efforts than Fig. 4's (the notes' sec. 7.3 design with h = 0 matches Fig. 4
  but has its dominant pair at 62 deg).
- hybrid: R = 1e-6 (thrusters, wheel), 1e-9 (offset force), h = 2.75: meets the criterion at
  5 km with a 35 m peak offset from the Fig. 4 disturbances.
- offset_thruster: R = 1e-7 (thrusters), 1e-6 (wheel), 1e-8 (offset force), h = 0.5. The other
  sets' weights are not usable here: with R = 1e-6 / 1e-9 and h = 2.75 the linear closed loop
  itself swings the trolley 2.4 km (and the station 158 deg) from the Fig. 4 disturbances, and
  the nonlinear run diverges. Designs that meet the criterion with the offset inside the plate
  exist at 5 km (R = 1e-8 / 1e-10, h = 2.75: x 11 m) but need kilonewton thrusts and diverge at
  500 m. This set's dominant poles (-1.15 +/- 5.35j at 5 km) are left of -1 but outside the
  +/-45 deg sector; its efforts are close to the paper's Fig. 6 (docs/elevator.md).

Scheduling. While the lengths do not change (stationkeeping) the last design is reused. During a
crawl the design follows GainSchedule: every `every_n_steps` commands, and every command once the
near segment l1 is below `fine_below_l1_m` (default: the crawl's exponential phase, a tenth of the
tether; the paper redesigns every step from the start of the exponential deceleration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tether_base.controller import Command
from tether_control.lqr import (INPUT_SETS, GainSchedule, LqrDesign, diagonal_weights,
                                select_inputs)
from tether_base.errors import ParameterError
from tether_base.validation import check_fields

__all__ = ["ElevatorLqrParams", "ElevatorLqrController", "theta_state_space",
           "DEFAULT_INPUT_WEIGHTS", "DEFAULT_DEGREE_OF_STABILITY"]

_P = "controller.params."
# per input set (module docstring); R applies to u~ = u / thetadot^2
DEFAULT_DEGREE_OF_STABILITY = {"thruster": 3.75, "offset_thruster": 0.5, "hybrid": 2.75}
DEFAULT_INPUT_WEIGHTS = {
    "thruster": {"thruster_weight": 1e-6, "wheel_weight": 1e-6, "offset_force_weight": 1e-9},
    "offset_thruster": {"thruster_weight": 1e-7, "wheel_weight": 1e-6, "offset_force_weight": 1e-8},
    "hybrid": {"thruster_weight": 1e-6, "wheel_weight": 1e-6, "offset_force_weight": 1e-9},
}


@dataclass(frozen=True)
class ElevatorLqrParams:
    input_set: str = "thruster"  # key of tether_control.lqr.INPUT_SETS
    angle_weight: float = 1e10        # Q on psi, alpha, gamma (1/rad^2)
    angle_rate_weight: float = 1e5    # Q on psi', alpha', gamma' (per (rad/rad)^2)
    offset_weight: float = 1.0        # Q on x (1/m^2), offset-free model only
    offset_rate_weight: float = 1.0   # Q on x' (per (m/rad)^2)
    # R on T~_alpha and T~_gamma, on M~_psi, on F~_x (u~ = u / thetadot^2); None: the set's default
    thruster_weight: float | None = None
    wheel_weight: float | None = None
    offset_force_weight: float | None = None
    degree_of_stability: float | None = None  # h, units of n; None: per set (docstring)
    every_n_steps: int = 5
    fine_below_l1_m: float | None = None  # None: tether_length_m / 10 (the crawl's l_exp)
    length_tolerance_m: float = 1e-6  # lengths within this of the last design's: reuse it
    thrust_max_N: float = math.inf
    torque_max_Nm: float = math.inf
    offset_force_max_N: float = math.inf
    # None: continuous design; else a sampled-data design for a zero-order hold of this period
    # (the run's control period), which keeps fast loops stable (tether_control.lqr.design_dlqr)
    sample_period_s: float | None = None

    def __post_init__(self):
        c = check_fields(self, _P)
        c.choice("input_set", options=sorted(INPUT_SETS))
        c.number("angle_weight", "angle_rate_weight", "offset_weight", "offset_rate_weight", ge=0)
        c.number("thruster_weight", "wheel_weight", "offset_force_weight", gt=0, optional=True)
        c.number("length_tolerance_m", gt=0, unit="m")
        # inf: no limit on the channel (the default)
        c.number("thrust_max_N", "offset_force_max_N", gt=0, allow_inf=True, unit="N")
        c.number("torque_max_Nm", gt=0, allow_inf=True, unit="N m")
        c.number("degree_of_stability", ge=0, optional=True, unit="(units of the orbit rate)")
        c.integer("every_n_steps", ge=1)
        c.number("fine_below_l1_m", ge=0, optional=True, unit="m")
        c.number("sample_period_s", gt=0, optional=True, unit="s")

    @property
    def h(self) -> float:
        if self.degree_of_stability is not None:
            return float(self.degree_of_stability)
        return DEFAULT_DEGREE_OF_STABILITY[self.input_set]

    def weight(self, name: str) -> float:
        """R weight `name` (thruster_weight, wheel_weight, offset_force_weight) in effect."""
        v = getattr(self, name)
        return float(v) if v is not None else DEFAULT_INPUT_WEIGHTS[self.input_set][name]

    def input_weights(self) -> list[float]:
        t, w, f = (self.weight(n) for n in ("thruster_weight", "wheel_weight", "offset_force_weight"))
        by_name = {"T_alpha_N": t, "T_gamma_N": t, "M_psi_Nm": w, "F_x_N": f}
        return [by_name[c] for c in INPUT_SETS[self.input_set]]

    def limits(self) -> dict[str, float]:
        return {"T_alpha_N": self.thrust_max_N, "T_gamma_N": self.thrust_max_N,
                "M_psi_Nm": self.torque_max_Nm, "F_x_N": self.offset_force_max_N}


def theta_state_space(model, input_set: str, l1_m, l2_m, l1_prime=0.0, l2_prime=0.0,
                      l1_second=0.0, l2_second=0.0):
    """(A_th, B_th) of x_th = [q, q'] with inputs u~ of the set (module docstring)."""
    mm, cc, kk, _, bb = model.theta_form(l1_m, l2_m, l1_prime, l2_prime, l1_second, l2_second)
    k = mm.shape[0]
    a = np.block([[np.zeros((k, k)), np.eye(k)],
                  [-np.linalg.solve(mm, kk), -np.linalg.solve(mm, cc)]])
    bs = select_inputs(bb, model.input_names, input_set)
    b = np.vstack([np.zeros_like(bs), np.linalg.solve(mm, bs)])
    return a, b


class ElevatorLqrController:
    """u = -K_SI [q, q_dot] on the attitude coordinates (psi, alpha, gamma[, x]) of `model`
    (an Elevator; its theta_form is the design model). Commands all four model inputs; those
    outside the input set are 0."""

    name = "lqr"  # the registry name, as the ROS node reports it

    def __init__(self, params: ElevatorLqrParams, model):
        self.params = params
        self.model = model
        self.channel_names = tuple(model.input_names)
        if params.input_set != "thruster" and not model.offset_free:
            raise ParameterError(_P + "input_set", params.input_set,
                                 "'thruster' with the offset locked (F_x needs model offset: free)")
        self.n_att = 4 if model.offset_free else 3
        qa = [params.angle_weight] * 3 + [params.offset_weight] * (self.n_att - 3)
        qr = [params.angle_rate_weight] * 3 + [params.offset_rate_weight] * (self.n_att - 3)
        Q, R = diagonal_weights(qa + qr, params.input_weights())
        fine_l1 = (params.fine_below_l1_m if params.fine_below_l1_m is not None
                   else model.params.tether_length_m / 10)
        self.fine_below_l1_m = fine_l1
        names = {"Q": _P + "angle_weight..offset_rate_weight",
                 "R": _P + "thruster_weight/wheel_weight/offset_force_weight",
                 "degree_of_stability": _P + "degree_of_stability"}
        # the design model runs in true anomaly: a hold of T seconds is n T of theta
        sample = (None if params.sample_period_s is None
                  else params.sample_period_s * model.params.orbit.mean_motion_rad_s)
        self.schedule = GainSchedule(Q, R, params.h, params.every_n_steps,
                                     input_set=params.input_set, names=names, sample_period=sample)
        self._cols = [self.channel_names.index(c) for c in INPUT_SETS[params.input_set]]
        self._limits = np.array([params.limits()[c] for c in INPUT_SETS[params.input_set]])
        self.step = 0
        self.design: LqrDesign | None = None
        self._design_lengths: np.ndarray | None = None

    def _lengths(self, q, q_dot, thd, time_s):
        """(l1, l2, l1', l2', l1'', l2'') for the design (module docstring)."""
        l, ld = np.asarray(q[-2:], float), np.asarray(q_dot[-2:], float)
        ldd = np.zeros(2)
        if time_s is not None and not self.model.elastic:
            _, _, a1, _, _, a2 = self.model.params.profile.evaluate(float(time_s))
            ldd = np.array([a1, a2])
        return np.concatenate([l, ld / thd, ldd / thd**2])

    def gains_si(self, orbit_rate_rad_s: float) -> np.ndarray:
        """K_SI (m_set, 2 n_att) on [q, q_dot] of the last design at this orbit rate."""
        k = self.design.K
        w = float(orbit_rate_rad_s)
        return np.hstack([w * w * k[:, :self.n_att], w * k[:, self.n_att:]])

    def closed_loop_poles(self) -> np.ndarray:
        """Poles of the last design in units of the orbit rate, slowest first."""
        if self.design is None:
            raise RuntimeError("no design yet: call command() or redesign() first")
        return self.design.closed_loop_poles

    def redesign(self, lengths) -> LqrDesign:
        """Design now for (l1, l2, l1', l2', l1'', l2'') regardless of the schedule."""
        a, b = theta_state_space(self.model, self.params.input_set, *lengths)
        self.schedule.design = None  # force
        self.design = self.schedule.update(self.step, a, b)
        self._design_lengths = np.asarray(lengths, float).copy()
        return self.design

    def command(self, q, q_dot, orbit_rate_rad_s: float, time_s: float | None = None) -> Command:
        """q, q_dot in the model's coordinate order (lengths last), orbit rate in rad/s; time_s
        (optional) lets the design read l_ddot from the model's length profile."""
        thd = float(orbit_rate_rad_s)
        if not (math.isfinite(thd) and thd > 0):
            raise ParameterError("orbit_rate_rad_s", orbit_rate_rad_s, "a finite number > 0")
        lengths = self._lengths(q, q_dot, thd, time_s)
        if self.design is None:
            self.redesign(lengths)
        else:
            moving = np.abs(lengths[:2] - self._design_lengths[:2]).max() > self.params.length_tolerance_m
            if moving or np.any(lengths[2:4] != 0.0):
                fine = lengths[0] <= self.fine_below_l1_m
                if self.schedule.due(self.step, fine):
                    a, b = theta_state_space(self.model, self.params.input_set, *lengths)
                    self.design = self.schedule.update(self.step, a, b, fine)
                    self._design_lengths = lengths.copy()
        self.step += 1
        z = np.concatenate([np.asarray(q[:self.n_att], float), np.asarray(q_dot[:self.n_att], float)])
        u_set = -self.gains_si(thd) @ z
        clipped = np.clip(u_set, -self._limits, self._limits)
        values = np.zeros(len(self.channel_names))
        sat = np.zeros(len(self.channel_names), dtype=bool)
        values[self._cols] = clipped
        sat[self._cols] = clipped != u_set
        return Command(self.channel_names, values, sat, self.params.input_set)
