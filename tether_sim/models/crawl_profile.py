"""The elevator's crawl along the tether: Modi, Bachmann & Misra 1993, sec. 5.2 and Fig. 9.

Retrieval (elevator from the platform end to the station) in three phases, symmetric about the
tether midpoint (the printed profile is garbled; reconstruction in
docs/elevator_source_notes.md sec. 1.2, confirmed by the paper's manoeuvre times):
    1. exponential acceleration   l2_dot = +c l2           from l2 = l0 to l2 = l_exp
    2. constant speed             l2_dot = V_max           to l2 = l_t - l_exp
    3. exponential deceleration   l1_dot = -c l1           to l1 = l0 (stop 10 m from the station)
with c = V_max / l_exp (speed continuous at both phase boundaries), l_exp = l_t / 10, l0 = 10 m,
l1 + l2 = l_t (rigid tether). Deployment is the same profile run backwards in time.
Closed-form phase durations: t_exp = ln(l_exp / l0) / c each, t_const = (l_t - 2 l_exp) / V_max.

The profile is a packed float64 array so compiled right-hand sides can evaluate it
(`crawl_lengths`); `CrawlProfile` builds and validates it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from tether_sim.errors import ParameterError

__all__ = ["CrawlProfile", "crawl_lengths", "PROFILE_LAYOUT"]

# packed layout
K_LT, K_V, K_C, K_L0, K_LEXP, K_T0, K_T1, K_T2, K_T3, K_DEPLOY = range(10)
PROFILE_LAYOUT = ("tether_length_m", "max_speed_m_s", "rate_1_s", "stop_distance_m",
                  "exponential_length_m", "start_time_s", "end_phase1_s", "end_phase2_s",
                  "end_phase3_s", "deploy_flag")


@dataclass(frozen=True)
class CrawlProfile:
    tether_length_m: float
    max_speed_m_s: float
    direction: str = "retrieve"  # or "deploy"
    stop_distance_m: float = 10.0  # paper: "retrieved to within 10 m of the station"
    exponential_fraction: float = 0.1  # paper: l_exp = l_t / 10
    start_time_s: float = 0.0

    def __post_init__(self):
        for name in ("tether_length_m", "max_speed_m_s", "stop_distance_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"crawl.{name}", v, "a finite number > 0")
        if self.direction not in ("retrieve", "deploy"):
            raise ParameterError("crawl.direction", self.direction, "'retrieve' or 'deploy'")
        if not 0 < self.exponential_fraction < 0.5:
            raise ParameterError("crawl.exponential_fraction", self.exponential_fraction, "in (0, 0.5)")
        if not self.stop_distance_m < self.exponential_fraction * self.tether_length_m:
            raise ParameterError("crawl.stop_distance_m", self.stop_distance_m,
                                 f"< the exponential-phase length {self.exponential_fraction * self.tether_length_m} m")

    @property
    def exponential_length_m(self) -> float:
        return self.exponential_fraction * self.tether_length_m

    @property
    def rate_1_s(self) -> float:
        return self.max_speed_m_s / self.exponential_length_m

    @property
    def phase_durations_s(self) -> tuple[float, float, float]:
        t_exp = math.log(self.exponential_length_m / self.stop_distance_m) / self.rate_1_s
        t_const = (self.tether_length_m - 2 * self.exponential_length_m) / self.max_speed_m_s
        return t_exp, t_const, t_exp

    @property
    def duration_s(self) -> float:
        return sum(self.phase_durations_s)

    def packed(self) -> np.ndarray:
        a, b, c = self.phase_durations_s
        p = np.zeros(len(PROFILE_LAYOUT))
        p[K_LT], p[K_V], p[K_C] = self.tether_length_m, self.max_speed_m_s, self.rate_1_s
        p[K_L0], p[K_LEXP] = self.stop_distance_m, self.exponential_length_m
        p[K_T0] = self.start_time_s
        p[K_T1], p[K_T2], p[K_T3] = a, a + b, a + b + c
        p[K_DEPLOY] = 1.0 if self.direction == "deploy" else 0.0
        return p

    def lengths(self, t_s: float) -> tuple[float, float, float, float, float, float]:
        """(l1, l1_dot, l1_ddot, l2, l2_dot, l2_ddot) in m, m/s, m/s^2 at time t."""
        return crawl_lengths(float(t_s), self.packed())


@numba.njit(cache=True)
def _retrieval(tau, p):
    """(l2, l2_dot, l2_ddot) of the retrieval at time tau after its start."""
    lt, v, c, l0, lexp = p[K_LT], p[K_V], p[K_C], p[K_L0], p[K_LEXP]
    t1, t2, t3 = p[K_T1], p[K_T2], p[K_T3]
    if tau <= 0.0:
        return l0, 0.0, 0.0
    if tau < t1:
        l2 = l0 * math.exp(c * tau)
        return l2, c * l2, c * c * l2
    if tau < t2:
        return lexp + v * (tau - t1), v, 0.0
    if tau < t3:
        l1 = lexp * math.exp(-c * (tau - t2))
        return lt - l1, c * l1, -c * c * l1
    return lt - l0, 0.0, 0.0


@numba.njit(cache=True)
def crawl_lengths(t, p):
    """(l1, l1_dot, l1_ddot, l2, l2_dot, l2_ddot) of the packed profile p at time t (s)."""
    tau = t - p[K_T0]
    if p[K_DEPLOY] > 0.5:
        # deployment is the retrieval run backwards: l(t) = l_retrieve(T - tau)
        l2, l2d, l2dd = _retrieval(p[K_T3] - tau, p)
        l2d = -l2d
    else:
        l2, l2d, l2dd = _retrieval(tau, p)
    return p[K_LT] - l2, -l2d, -l2dd, l2, l2d, l2dd
