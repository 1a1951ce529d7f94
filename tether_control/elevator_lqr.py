"""LQR state feedback for the tethered elevator (Modi, Bachmann & Misra 1993, secs. 3.2, 4, 5).

The design model is the paper's linear model in true anomaly (App. III); the gains are
converted to SI time for the plant, and redesigned along a crawl (every `every_n_steps`, or
from an interpolated table of designs, `schedule: interpolated`). The design model's units, the
SI conversion, the defaults of each input set and the schedules are in docs/elevator.md
("The LQR controller in detail").
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from tether_base.controller import Command, StateFeedback
from tether_control.lqr import (GainSchedule, InterpolatedDesign, LqrDesign, _sorted_poles,
                                diagonal_weights, select_inputs)
from tether_base.errors import ParameterError
from tether_base.validation import check_fields

__all__ = ["ElevatorLqrParams", "ElevatorLqrController", "theta_state_space",
           "DEFAULT_INPUT_WEIGHTS", "DEFAULT_DEGREE_OF_STABILITY"]

_P = "controller.params."
# per input set of the model (Elevator.input_sets; module docstring); R applies to
# u~ = u / thetadot^2
DEFAULT_DEGREE_OF_STABILITY = {"thruster": 3.75, "offset_thruster": 0.5, "hybrid": 2.75}
DEFAULT_INPUT_WEIGHTS = {
    "thruster": {"thruster_weight": 1e-6, "wheel_weight": 1e-6, "offset_force_weight": 1e-9},
    "offset_thruster": {"thruster_weight": 1e-7, "wheel_weight": 1e-6, "offset_force_weight": 1e-8},
    "hybrid": {"thruster_weight": 1e-6, "wheel_weight": 1e-6, "offset_force_weight": 1e-9},
}


@dataclass(frozen=True)
class ElevatorLqrParams:
    input_set: str = "thruster"  # a set of the model's `input_sets` with defaults here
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
    # gain updates: "exact" (design every update) or "interpolated" (precomputed table along the
    # profile's path, module docstring); the three below only matter for "interpolated"
    schedule: str = "exact"
    schedule_rtol: float = 1e-3          # relative gain error checked at every interval midpoint
    schedule_max_spacing_s: float = 60.0  # s of manoeuvre time between the first knots
    schedule_min_spacing_s: float = 1.0   # s, the finest interval; narrower misses stay exact

    def __post_init__(self):
        c = check_fields(self, _P)
        c.choice("input_set", options=sorted(DEFAULT_DEGREE_OF_STABILITY))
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
        c.choice("schedule", options=("exact", "interpolated"))
        c.number("schedule_rtol", gt=0)
        c.number("schedule_max_spacing_s", "schedule_min_spacing_s", gt=0, unit="s")
        if self.schedule_min_spacing_s > self.schedule_max_spacing_s:
            raise ParameterError(_P + "schedule_min_spacing_s", self.schedule_min_spacing_s,
                                 f"<= schedule_max_spacing_s = {self.schedule_max_spacing_s}")
        if self.schedule == "interpolated" and self.sample_period_s is not None:
            raise ParameterError(_P + "schedule", self.schedule, "'exact' with sample_period_s "
                                 "(the table interpolates continuous designs only)")

    @property
    def h(self) -> float:
        if self.degree_of_stability is not None:
            return float(self.degree_of_stability)
        return DEFAULT_DEGREE_OF_STABILITY[self.input_set]

    def weight(self, name: str) -> float:
        """R weight `name` (thruster_weight, wheel_weight, offset_force_weight) in effect."""
        v = getattr(self, name)
        return float(v) if v is not None else DEFAULT_INPUT_WEIGHTS[self.input_set][name]

    def input_weights(self, channels) -> list[float]:
        """R weights of the set's `channels` (model.input_sets[input_set]), in their order."""
        t, w, f = (self.weight(n)
                   for n in ("thruster_weight", "wheel_weight", "offset_force_weight"))
        by_name = {"T_alpha_N": t, "T_gamma_N": t, "M_psi_Nm": w, "F_x_N": f}
        return [by_name[c] for c in channels]

    def limits(self) -> dict[str, float]:
        return {"T_alpha_N": self.thrust_max_N, "T_gamma_N": self.thrust_max_N,
                "M_psi_Nm": self.torque_max_Nm, "F_x_N": self.offset_force_max_N}


def theta_state_space(model, input_set: str, l1_m, l2_m, l1_prime=0.0, l2_prime=0.0,
                      l1_second=0.0, l2_second=0.0):
    """(A_th, B_th) of x_th = [q, q'] with inputs u~ of the model's set `input_set` (module
    docstring)."""
    mm, cc, kk, _, bb = model.theta_form(l1_m, l2_m, l1_prime, l2_prime, l1_second, l2_second)
    k = mm.shape[0]
    a = np.block([[np.zeros((k, k)), np.eye(k)],
                  [-np.linalg.solve(mm, kk), -np.linalg.solve(mm, cc)]])
    bs = select_inputs(bb, model.input_names, input_set, model.input_sets)
    b = np.vstack([np.zeros_like(bs), np.linalg.solve(mm, bs)])
    return a, b


class ElevatorLqrController(StateFeedback):
    """u = -K_SI [q, q_dot] on the attitude coordinates (psi, alpha, gamma[, x]) of `model`
    (an Elevator; its theta_form is the design model). Commands all four model inputs; those
    outside the input set are 0."""

    name = "lqr"  # the registry name, as the ROS node reports it

    def __init__(self, params: ElevatorLqrParams, model):
        self.params = params
        self.model = model
        self.channel_names = tuple(model.input_names)
        if params.input_set not in model.input_sets:
            raise ParameterError(_P + "input_set", params.input_set,
                                 f"one of the model's input sets {sorted(model.input_sets)}")
        set_channels = model.input_sets[params.input_set]
        if params.input_set != "thruster" and not model.offset_free:
            raise ParameterError(_P + "input_set", params.input_set,
                                 "'thruster' with the offset locked (F_x needs model offset: free)")
        self.n_att = 4 if model.offset_free else 3
        qa = [params.angle_weight] * 3 + [params.offset_weight] * (self.n_att - 3)
        qr = [params.angle_rate_weight] * 3 + [params.offset_rate_weight] * (self.n_att - 3)
        Q, R = diagonal_weights(qa + qr, params.input_weights(set_channels))
        fine_l1 = (params.fine_below_l1_m if params.fine_below_l1_m is not None
                   else model.params.tether_length_m / 10)
        self.fine_below_l1_m = fine_l1
        names = {"Q": _P + "angle_weight..offset_rate_weight",
                 "R": _P + "thruster_weight/wheel_weight/offset_force_weight",
                 "degree_of_stability": _P + "degree_of_stability"}
        # the design model runs in true anomaly: a hold of T seconds is n T of theta
        sample = (None if params.sample_period_s is None
                  else params.sample_period_s * model.params.orbit.mean_motion_rad_s)
        names["schedule"] = _P + "schedule"
        self._n_table = model.params.orbit.mean_motion_rad_s  # orbit rate the table is built for
        self._segments = self._profile_segments() if params.schedule == "interpolated" else []
        path = ((self._plant_on_path, [seg[1:3] for seg in self._segments])
                if self._segments else None)
        self.schedule = GainSchedule(Q, R, params.h, params.every_n_steps,
                                     input_set=params.input_set, names=names, sample_period=sample,
                                     schedule=params.schedule, path=path, rtol=params.schedule_rtol,
                                     max_spacing=params.schedule_max_spacing_s,
                                     min_spacing=params.schedule_min_spacing_s)
        self._ksi_key = None  # (design, orbit rate) of the cached SI gain
        self._ksi = None
        self._neg_ksi_key = None  # the same for -K_SI, the hot path's
        self._neg_ksi = None
        self._scale_w = None  # orbit rate of _neg_scale
        self._neg_scale = None
        self._phases = model.params.profile.phases
        self._phase_starts = [float(r[0]) for r in self._phases]
        self._seg_of_phase = {seg[0]: i for i, seg in enumerate(self._segments)}
        self._cols = [self.channel_names.index(c) for c in set_channels]
        # where u_set goes in the command: a slice when the set's channels are contiguous and
        # in order (thruster), else an index array (converted once, not per command)
        c0 = self._cols[0]
        contiguous = self._cols == list(range(c0, c0 + len(self._cols)))
        self._put = (slice(c0, c0 + len(self._cols)) if contiguous
                     else np.array(self._cols, dtype=np.intp))
        self._n_channels = len(self.channel_names)
        self._limits = np.array([params.limits()[c] for c in set_channels])
        self._neg_limits = -self._limits
        self._unlimited = bool(np.all(np.isinf(self._limits)))
        self._z = np.empty(2 * self.n_att)  # [q, q_dot] of the attitude, filled per command
        self.step = 0
        self.design: LqrDesign | None = None
        self._design_lengths: tuple | None = None  # (l1, l2, l1', l2', l1'', l2'') of the design

    # ---- the profile path of the interpolated schedule ----------------------------------------
    def _profile_segments(self):
        """[(phase k, t_start, t_end, record)] of the profile's moving phases of finite length
        (a rigid tether only: elastic lengths are states and leave the path)."""
        if self.model.elastic:
            raise ParameterError(_P + "schedule", "interpolated", "'exact' with an elastic tether "
                                 "(the table needs the lengths to follow the profile)")
        phases = self.model.params.profile.phases
        out = []
        for k in range(len(phases) - 1):
            rec = phases[k]
            if any(v != 0.0 for v in (rec[2], rec[3], rec[6], rec[7])):  # D or B: moving
                out.append((k, float(rec[0]), float(phases[k + 1][0]), rec))
        return out

    @staticmethod
    def _record_lengths(rec, t):
        """(l1, l1_dot, l1_ddot, l2, l2_dot, l2_ddot) of one profile record at t (its formula,
        continued past the phase's end; tether_sim.models.elevator.LengthProfile)."""
        tau = t - rec[0]
        e1 = rec[3] * math.exp(rec[4] * tau)
        e2 = rec[7] * math.exp(rec[8] * tau)
        return (rec[1] + rec[2] * tau + e1, rec[2] + rec[4] * e1, rec[4] * rec[4] * e1,
                rec[5] + rec[6] * tau + e2, rec[6] + rec[8] * e2, rec[8] * rec[8] * e2)

    def _plant_on_path(self, seg: int, t: float):
        """(A_th, B_th) at manoeuvre time t on table segment seg (the design orbit rate)."""
        l1, l1d, l1dd, l2, l2d, l2dd = self._record_lengths(self._segments[seg][3], t)
        n = self._n_table
        return theta_state_space(self.model, self.params.input_set, l1, l2, l1d / n, l2d / n,
                                 l1dd / n**2, l2dd / n**2)

    def _path_point(self, q, q_dot, thd, time_s, on_profile=None):
        """(segment, t) of the table when the state is on the profile path, else None.
        on_profile: (phase k, its _record_lengths at time_s) when the caller has them."""
        if time_s is None or not self._segments or abs(thd - self._n_table) > 1e-9 * self._n_table:
            return None
        t = float(time_s)
        if on_profile is None:
            k = max(bisect.bisect_right(self._phase_starts, t) - 1, 0)
            on_profile = (k, self._record_lengths(self._phases[k], t))
        # the segment holding t is phase k's (segments are the moving phases, in order)
        i = self._seg_of_phase.get(on_profile[0])
        if i is None:
            return None
        _, t0, t1, _ = self._segments[i]
        if not t0 <= t < t1:
            return None
        l1, l1d, _, l2, l2d, _ = on_profile[1]
        tol = self.params.length_tolerance_m
        if (abs(q[-2] - l1) <= tol and abs(q[-1] - l2) <= tol
                and abs(q_dot[-2] - l1d) <= tol and abs(q_dot[-1] - l2d) <= tol):
            return (i, t)
        return None

    def _lengths(self, q, q_dot, thd, time_s):
        """((l1, l2, l1', l2', l1'', l2'') for the design (module docstring), as floats;
        on_profile for _path_point or None). Scalar arithmetic: the same roundings as the
        former array expressions, without five small arrays per command."""
        l1, l2 = float(q[-2]), float(q[-1])
        r1, r2 = float(q_dot[-2]) / thd, float(q_dot[-1]) / thd
        if self._segments and time_s is not None:  # interpolated schedule: the record's formula
            t = float(time_s)
            k = max(bisect.bisect_right(self._phase_starts, t) - 1, 0)
            rec = self._record_lengths(self._phases[k], t)
            return (l1, l2, r1, r2, rec[2] / thd**2, rec[5] / thd**2), (k, rec)
        a1 = a2 = 0.0
        if time_s is not None and not self.model.elastic:
            _, _, a1, _, _, a2 = self.model.params.profile.evaluate(float(time_s))
        return (l1, l2, r1, r2, a1 / thd**2, a2 / thd**2), None

    def gains_si(self, orbit_rate_rad_s: float) -> np.ndarray:
        """K_SI (m_set, 2 n_att) on [q, q_dot] of the last design at this orbit rate."""
        w = float(orbit_rate_rad_s)
        if self._ksi_key is not None and self._ksi_key[0] is self.design and self._ksi_key[1] == w:
            return self._ksi
        k = self.design.K
        self._ksi = np.hstack([w * w * k[:, :self.n_att], w * k[:, self.n_att:]])
        self._ksi_key = (self.design, w)
        return self._ksi

    def _neg_gains_si(self, w: float) -> np.ndarray:
        """-K_SI, bit for bit -gains_si(w): K times the column scales -[w^2 .., w ..] (IEEE
        rounding is symmetric, so (-s) k = -(s k); one multiply instead of hstack and negate)."""
        key = self._neg_ksi_key
        if key is not None and key[0] is self.design and key[1] == w:
            return self._neg_ksi
        if self._scale_w != w:
            n = self.n_att
            self._neg_scale = np.array([-(w * w)] * n + [-w] * (self.design.K.shape[1] - n))
            self._scale_w = w
        self._neg_ksi = self.design.K * self._neg_scale
        self._neg_ksi_key = (self.design, w)
        return self._neg_ksi

    def closed_loop_poles(self) -> np.ndarray:
        """Poles of the last design in units of the orbit rate, slowest first."""
        if self.design is None:
            raise RuntimeError("no design yet: call command() or redesign() first")
        if isinstance(self.design, InterpolatedDesign):  # not computed on the hot path
            a, b = self._plant_on_path(*self.design.at)
            return _sorted_poles(np.linalg.eigvals(a - b @ self.design.K))
        return self.design.closed_loop_poles

    def redesign(self, lengths) -> LqrDesign:
        """Design now for (l1, l2, l1', l2', l1'', l2'') regardless of the schedule."""
        a, b = theta_state_space(self.model, self.params.input_set, *lengths)
        self.schedule.design = None  # force
        self.design = self.schedule.update(self.step, a, b)
        self._design_lengths = tuple(float(v) for v in lengths)
        return self.design

    def command_at(self, q, q_dot, orbit_rate_rad_s: float, time_s: float | None = None) -> Command:
        """q, q_dot in the model's coordinate order (lengths last), orbit rate in rad/s; time_s
        (optional) lets the design read l_ddot from the model's length profile."""
        u, sat_set = self.set_command(q, q_dot, orbit_rate_rad_s, time_s)
        values = np.zeros(self._n_channels)
        values[self._put] = u
        sat = np.zeros(self._n_channels, dtype=bool)
        if sat_set is not None:
            sat[self._put] = sat_set
        return Command(self.channel_names, values, sat, self.params.input_set)

    def set_command(self, q, q_dot, orbit_rate_rad_s: float, time_s: float | None = None):
        """command_at's law on the input set only: (u (m_set,), saturated (m_set,) or None when
        no channel is limited), in the input set's order (channels: self._cols). For callers that
        combine commands (HybridLqrController) without building a Command per controller."""
        thd = float(orbit_rate_rad_s)
        if not (math.isfinite(thd) and thd > 0):
            raise ParameterError("orbit_rate_rad_s", orbit_rate_rad_s, "a finite number > 0")
        lengths, on_profile = self._lengths(q, q_dot, thd, time_s)
        if self.design is None:
            self.redesign(lengths)
        else:
            l1, l2, r1, r2 = lengths[:4]
            d1, d2 = self._design_lengths[:2]
            tol = self.params.length_tolerance_m
            moving = abs(l1 - d1) > tol or abs(l2 - d2) > tol
            if moving or r1 != 0.0 or r2 != 0.0:
                fine = l1 <= self.fine_below_l1_m
                if self.schedule.due(self.step, fine):
                    at = self._path_point(q, q_dot, thd, time_s, on_profile)
                    plant = lambda: theta_state_space(self.model, self.params.input_set, *lengths)  # noqa: E731
                    # due() just answered for this step: redesign without asking it again
                    self.design = self.schedule.redesign_now(self.step, None, None, at=at,
                                                             plant=plant)
                    self._design_lengths = lengths
        self.step += 1
        n, z = self.n_att, self._z
        z[:n] = q[:n]  # the buffer only feeds the product below; nothing keeps it
        z[n:] = q_dot[:n]
        u_set = self._neg_gains_si(thd) @ z  # = -K_SI z, the same (m, 2n) @ (2n,) product as before
        if self._unlimited:  # np.clip at +/-inf would return u_set unchanged
            return u_set, None
        clipped = np.clip(u_set, self._neg_limits, self._limits)
        return clipped, clipped != u_set
