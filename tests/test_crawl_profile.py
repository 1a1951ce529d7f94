"""Elevator crawl profile (Modi, Bachmann & Misra 1993, sec. 5.2, Fig. 9)."""

import math

import numpy as np
import pytest

from tether_base.errors import ParameterError
from tether_sim.models.elevator.crawl_profile import CrawlProfile

ORBIT_PERIOD_S = 92.6 * 60  # paper, sec. 5: 400 km orbit, period 92.6 min


@pytest.mark.parametrize("length_m, speed_m_s, orbits", [
    (10e3, 5.0, 0.62),   # paper sec. 5.2.1: "completed in 0.62 orbit"
    (10e3, 1.0, 3.1),    # paper sec. 5.2.1: "requires 3.1 orbits"
    (1e3, 1.0, 0.23),    # paper sec. 5.3.2 (Fig. 13): "over 0.23 orbits"
])
def test_manoeuvre_durations_match_the_paper(length_m, speed_m_s, orbits):
    profile = CrawlProfile(length_m, speed_m_s)
    assert profile.duration_s / ORBIT_PERIOD_S == pytest.approx(orbits, abs=0.005)


def test_phase_durations_closed_form():
    p = CrawlProfile(10e3, 5.0)
    t_exp, t_const, t_dec = p.phase_durations_s
    assert t_exp == pytest.approx(200.0 * math.log(100.0), rel=1e-12)  # (l_exp/V) ln(l_exp/l0)
    assert t_const == pytest.approx(8000.0 / 5.0, rel=1e-12)
    assert t_dec == t_exp


@pytest.mark.parametrize("direction", ["retrieve", "deploy"])
def test_lengths_sum_speed_continuous_and_derivatives_consistent(direction):
    p = CrawlProfile(10e3, 5.0, direction=direction)
    t = np.linspace(0.0, p.duration_s + 10.0, 20001)
    # lengths(t) is to_length_profile().evaluate(t), and each call builds (and validates) the
    # profile again (~2.5 ms); build it once for the 20,001 samples and check that lengths()
    # gives the same numbers on every 100th sample
    profile = p.to_length_profile()
    rows = np.array([profile.evaluate(ti) for ti in t])
    assert all(p.lengths(ti) == tuple(rows[k]) for k, ti in enumerate(t) if k % 100 == 0)
    l1, l1d, l1dd, l2, l2d, l2dd = rows.T
    assert np.allclose(l1 + l2, 10e3, rtol=0, atol=1e-9)
    assert np.allclose(l1d, -l2d) and np.allclose(l1dd, -l2dd)
    assert np.abs(l2d).max() == pytest.approx(5.0, rel=1e-9)  # never faster than V_max
    # speed continuous at the phase boundaries; the exponential phases begin and end at
    # c l0 = (5 / 1000) 10 = 0.05 m/s, so the crawl starts at that speed and jumps to rest at
    # the stop
    dt = t[1] - t[0]
    jumps = np.abs(np.diff(l2d))
    big = np.nonzero(jumps > np.abs(l2dd).max() * dt * 1.01)[0]
    assert len(big) == 1 and jumps[big] == pytest.approx([0.05], rel=1e-3)  # + c^2 l0 dt
    start_speed = abs(l2d[0])
    assert start_speed == pytest.approx(0.05, rel=1e-3)
    # rates are the derivatives of the lengths (central differences)
    assert np.allclose(np.gradient(l2, dt)[1:-1], l2d[1:-1], atol=0.05)
    start, end = (l2[0], l2[-1]) if direction == "retrieve" else (l2[-1], l2[0])
    assert start == pytest.approx(10.0) and end == pytest.approx(10e3 - 10.0)  # stops 10 m short


def test_bad_profile_named():
    with pytest.raises(ParameterError, match="crawl.max_speed_m_s"):
        CrawlProfile(10e3, 0.0)
    with pytest.raises(ParameterError, match="crawl.direction"):
        CrawlProfile(10e3, 1.0, direction="up")
    with pytest.raises(ParameterError, match="crawl.stop_distance_m"):
        CrawlProfile(50.0, 1.0)
