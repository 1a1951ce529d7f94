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

`CrawlProfile` validates the manoeuvre and turns it into the elevator model's
`LengthProfile` (piecewise l = A + D tau + B exp(c tau) records), which the compiled
right-hand side evaluates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tether_base.errors import ParameterError
from tether_base.validation import check_fields
from tether_sim.models.elevator.bounds import BOUNDS
from tether_sim.models.elevator.model import LengthProfile

__all__ = ["CrawlProfile"]


@dataclass(frozen=True)
class CrawlProfile:
    tether_length_m: float
    max_speed_m_s: float
    direction: str = "retrieve"  # or "deploy"
    stop_distance_m: float = 10.0  # paper: "retrieved to within 10 m of the station"
    exponential_fraction: float = 0.1  # paper: l_exp = l_t / 10
    start_time_s: float = 0.0

    def __post_init__(self):
        # named as in a scenario's model.params (the elevator's length_profile: {crawl: ...})
        c = check_fields(self, "length_profile.crawl.")
        c.bounded(BOUNDS.params, "tether_length_m", "stop_distance_m", "max_speed_m_s",
                  "exponential_fraction", "start_time_s")
        c.choice("direction", options=("retrieve", "deploy"))
        if not self.stop_distance_m < self.exponential_fraction * self.tether_length_m:
            raise ParameterError("length_profile.crawl.stop_distance_m", self.stop_distance_m,
                                 f"< the exponential-phase length "
                                 f"{self.exponential_fraction * self.tether_length_m} m")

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

    def to_length_profile(self) -> LengthProfile:
        """The elevator model's LengthProfile: records (t_start, A1, D1, B1, c1, A2, D2, B2, c2)."""
        lt, v, c = self.tether_length_m, self.max_speed_m_s, self.rate_1_s
        l0, lexp = self.stop_distance_m, self.exponential_length_m
        t_exp, t_const, _ = self.phase_durations_s
        t0 = self.start_time_s
        # retrieval, written as (near segment l1, far segment l2); deployment swaps the roles
        near_far = [
            (t0, (lt, 0.0, -l0, c), (0.0, 0.0, l0, c)),                       # exp. acceleration
            (t0 + t_exp, (lt - lexp, -v, 0.0, 0.0), (lexp, v, 0.0, 0.0)),     # constant speed
            (t0 + t_exp + t_const, (0.0, 0.0, lexp, -c), (lt, 0.0, -lexp, -c)),  # exp. deceleration
            (t0 + 2 * t_exp + t_const, (l0, 0.0, 0.0, 0.0), (lt - l0, 0.0, 0.0, 0.0)),  # stopped
        ]
        if t0 > 0:  # at rest at the platform end until the crawl starts
            near_far.insert(0, (0.0, (lt - l0, 0.0, 0.0, 0.0), (l0, 0.0, 0.0, 0.0)))
        records = []
        for t_start, near, far in near_far:
            l1, l2 = (near, far) if self.direction == "retrieve" else (far, near)
            records.append((t_start, *l1, *l2))
        return LengthProfile(tuple(records))

    def lengths(self, t_s: float) -> tuple[float, float, float, float, float, float]:
        """(l1, l1_dot, l1_ddot, l2, l2_dot, l2_ddot) in m, m/s, m/s^2 at time t."""
        return self.to_length_profile().evaluate(float(t_s))
