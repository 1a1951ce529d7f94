"""Interpolated LQR gain schedule (tether_control.lqr.GainTable) against the exact design.

The reference is always the exact design (design_lqr, the paper's sec. 3.2 LQR with prescribed
degree of stability) at the same point; the bounds come from the table's own parameters
(schedule_rtol) and from matrix perturbation theory (Bauer-Fike), never from stored results.
The Fig. 13 case is config/scenarios/elevator_retrieval_hybrid_1km.yaml (Modi, Bachmann & Misra
1993, sec. 5.3.2).
"""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import linear_sum_assignment

from tether_sim.core.plant import build_plant
from tether_base.errors import ParameterError
from tether_control.elevator_lqr import ElevatorLqrController, ElevatorLqrParams
from tether_control.lqr import design_lqr, refine_lqr
from tether_sim.analysis import RunData, check_expectations, compute_metrics
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import parse_scenario

HYBRID = Path("config/scenarios/elevator_retrieval_hybrid_1km.yaml")


def _hybrid(schedule: str, **extra):
    """The Fig. 13 scenario with both controllers on `schedule` (nothing else changed)."""
    data = yaml.safe_load(HYBRID.read_text())
    for section in ("thruster", "offset"):
        data["controller"]["params"].setdefault(section, {})
        data["controller"]["params"][section].update(schedule=schedule, **extra)
    return parse_scenario(yaml.safe_dump(data, sort_keys=False))


@pytest.fixture(scope="module")
def hybrid():
    scenario = _hybrid("interpolated")
    model = scenario.build_model()
    return scenario, model, scenario.build_controller(model)


def _final_intervals(table, seg):
    edges = table.knots(seg)
    exact = {a for a, _ in table.exact_intervals(seg)}
    return [(a, b) for a, b in zip(edges[:-1], edges[1:]) if a not in exact]


def _probe_points(table, seg):
    """Midpoints of the final intervals (never a knot, never checked during the build: the
    build checked the parents' midpoints, which became knots) and their quarter points."""
    pts = []
    for a, b in _final_intervals(table, seg):
        pts += [a + 0.25 * (b - a), 0.5 * (a + b), a + 0.75 * (b - a)]
    return pts


@pytest.mark.parametrize("which", ["thruster", "offset"])
def test_gain_error_and_poles_within_the_derived_bounds(hybrid, which):
    """Along the whole Fig. 13 path (every moving phase of the crawl): the interpolated gain is
    within schedule_rtol (relative, Frobenius) of the exact design at points the build never
    checked, and its closed-loop poles (a) keep the prescribed degree of stability (every pole
    left of -h, the exact design's guarantee) and (b) lie within the Bauer-Fike bound
    kappa(V) ||B dK||_2 of the exact design's poles."""
    _, _, ctrl = hybrid
    c = getattr(ctrl, which)
    s, table = c.schedule, c.schedule.table
    rtol, h = table.rtol, s.degree_of_stability
    worst_gain, worst_pole, n = 0.0, 0.0, 0
    for seg in range(len(table.segments)):
        for t in _probe_points(table, seg)[::2]:  # every other probe: 1.5 per interval
            A, B = c._plant_on_path(seg, t)
            exact = design_lqr(A, B, s.Q, s.R, h)
            K = table.gain(seg, t)
            assert K is not None
            rel = np.linalg.norm(K - exact.K) / np.linalg.norm(exact.K)
            assert rel <= rtol, (seg, t, rel)
            p_i = np.linalg.eigvals(A - B @ K)
            assert p_i.real.max() < -h, (seg, t, p_i.real.max())
            # Bauer-Fike: every eigenvalue of A_cl + E is within kappa(V) ||E||_2 of one of A_cl
            lam, V = np.linalg.eig(A - B @ exact.K)
            bound = np.linalg.cond(V) * np.linalg.norm(B @ (K - exact.K), 2)
            dist = np.abs(p_i[:, None] - lam[None, :])
            assert dist.min(axis=1).max() <= bound * (1 + 1e-9), (seg, t)
            rows, cols = linear_sum_assignment(dist)
            worst_pole = max(worst_pole, float((dist[rows, cols] / np.abs(lam[cols])).max()))
            worst_gain = max(worst_gain, rel)
            n += 1
    exact = [iv for seg in range(len(table.segments)) for iv in table.exact_intervals(seg)]
    print(f"\n{which}: {n} probes, max relative gain error {worst_gain:.2e} (rtol {rtol:g}), "
          f"max relative pole shift {worst_pole:.2e}; table: {table.n_designs} Schur + "
          f"{table.n_refined} Newton-Kleinman knots; left to the exact design: "
          f"{sum(b - a for a, b in exact):.1f} s from t = {min(a for a, _ in exact):.1f} s")
    # the h^4 argument behind the build: a half interval's error is ~1/16 of its parent's
    # checked error, so the measured error should sit well below the largest checked one
    assert worst_gain <= max(table.checked_errors)


def test_table_knots_equal_the_exact_design(hybrid):
    """Knots come from Newton-Kleinman started at the table's prediction; the stabilising
    Riccati solution is unique, so they are the exact design to its conditioning."""
    _, _, ctrl = hybrid
    c = ctrl.offset
    s, table = c.schedule, c.schedule.table
    edges = table.knots(1)
    for t in edges[1:-1:7]:
        A, B = c._plant_on_path(1, t)
        exact = design_lqr(A, B, s.Q, s.R, s.degree_of_stability)
        K = table.gain(1, float(t))  # at a knot the Hermite polynomial is the knot's gain
        assert np.linalg.norm(K - exact.K) / np.linalg.norm(exact.K) < 1e-6
    # from a gain that does not stabilise A + hI the iteration must refuse, not converge elsewhere
    A, B = c._plant_on_path(1, float(edges[3]))
    assert refine_lqr(A, B, s.Q, s.R, s.degree_of_stability, np.zeros((3, 8))) is None


def test_tables_are_deterministic_whatever_the_build_order(hybrid):
    """The lqr_controller node builds its own table from the same parameters, on first use:
    the gains must not depend on which segment was built first (ROS = in-process)."""
    scenario, model, ctrl = hybrid
    other = scenario.build_controller(model)
    t_other, t_mine = other.thruster.schedule.table, ctrl.thruster.schedule.table
    for seg in (2, 0, 1):
        t_other.build(seg)
    for seg in range(3):
        for t in _probe_points(t_mine, seg)[:20]:
            a, b = t_mine.gain(seg, t), t_other.gain(seg, t)
            assert (a is None and b is None) or np.array_equal(a, b)


@pytest.fixture(scope="module")
def runs():
    """In-process Fig. 13 runs, exact and interpolated (same scenario otherwise)."""
    out = {}
    for schedule in ("exact", "interpolated"):
        scenario = _hybrid(schedule)
        record = run_inprocess(scenario)
        data = RunData.from_record(record, scenario.source_yaml)
        out[schedule] = (scenario, record, data, compute_metrics(data, scenario))
    return out


def test_interpolated_hybrid_run_meets_the_scenario_expectations(runs):
    scenario, _, _, metrics = runs["interpolated"]
    rows = check_expectations(metrics, scenario.expect)
    assert rows and all(r["ok"] for r in rows), rows
    exact = runs["exact"][3]
    moved = {r["metric"]: (exact[r["metric"]], metrics[r["metric"]]) for r in rows}
    print("\nexpect metrics, exact -> interpolated:", moved)


def test_interpolated_run_follows_the_exact_run(runs):
    """Trajectory difference over the Fig. 13 run: the gains differ by at most rtol at every
    update, so the attitude difference must stay a small fraction of the attitude itself
    (bound: rtol times the peak, the first-order size of a relative gain perturbation rtol)."""
    _, rec_e, data_e, _ = runs["exact"]
    scenario, rec_i, data_i, _ = runs["interpolated"]
    rtol = ElevatorLqrParams().schedule_rtol
    qe = np.array([s["q"] for s in rec_e.states])
    qi = np.array([s["q"] for s in rec_i.states])
    assert qe.shape == qi.shape
    n_att = 4
    diff = np.abs(qi[:, :n_att] - qe[:, :n_att]).max(axis=0)
    peak = np.abs(qe[:, :n_att]).max(axis=0)
    print("\nmax |q_interp - q_exact| (psi, alpha, gamma deg; x m):",
          np.round(np.r_[np.degrees(diff[:3]), diff[3]], 7), "peaks:",
          np.round(np.r_[np.degrees(peak[:3]), peak[3]], 3))
    assert np.all(diff <= rtol * peak)
    dt = np.abs(data_i.tension_N - data_e.tension_N).max()
    assert dt <= rtol * np.abs(data_e.tension_N).max()
    switches = [[e["header"]["stamp"]["sec"] for e in r.events if e["kind"] == "switch"]
                for r in (rec_e, rec_i)]
    assert switches[0] == switches[1] and len(switches[0]) == 1


def test_commands_on_the_same_state_differ_by_the_gain_error_only(hybrid):
    """Along the interpolated run, an exact controller shadowing it on the same states (same
    update cadence) commands within rtol ||K_SI||_F |z| of it at every step, except where the
    table defers to the exact design (then equal)."""
    scenario, model, _ = hybrid
    interp = scenario.build_controller(model)
    shadow = _hybrid("exact").build_controller(model)
    plant = build_plant(scenario, model)
    rtol = interp.thruster.schedule.table.rtol
    worst = 0.0
    l1_index = list(model.coordinate_names).index("l1")
    for k in range(1300):  # the manoeuvre (1260 s) and a little rest
        snap = plant.snapshot()
        w = snap.output("orbit_rate_rad_s")
        cmds = []
        for ci, ce in ((interp.thruster, shadow.thruster), (interp.offset, shadow.offset)):
            ci_cmd = ci.command_at(snap.q, snap.q_dot, w, time_s=snap.time_s)
            ue = ce.command_at(snap.q, snap.q_dot, w, time_s=snap.time_s).values
            z = np.r_[snap.q[:4], snap.q_dot[:4]]
            scale = np.linalg.norm(ce.gains_si(w)) * np.linalg.norm(z)
            if scale > 0:
                assert np.linalg.norm(ci_cmd.values - ue) <= rtol * scale * (1 + 1e-9), k
                worst = max(worst, np.linalg.norm(ci_cmd.values - ue) / scale)
            cmds.append(ci_cmd)
        # what HybridLqrController.command applies, from the two commands above
        applied, _ = interp.switch.select(snap.time_s, float(snap.q[l1_index]), *cmds)
        plant.advance(applied.values)
    assert interp.thruster.schedule.n_updates == shadow.thruster.schedule.n_updates
    assert interp.thruster.schedule.n_designs < shadow.thruster.schedule.n_designs / 10
    print(f"\nmax |u_interp - u_exact| / (||K_SI|| |z|) = {worst:.2e} (rtol {rtol:g})")


def test_off_the_path_the_update_is_exact(hybrid):
    scenario, model, _ = hybrid
    c = ElevatorLqrController(ElevatorLqrParams(input_set="thruster", schedule="interpolated"),
                              model)
    x = model.initial_state(time_s=600.0)
    q, q_dot, w = model.observe(x)
    c.command_at(q, q_dot, w, time_s=600.0)  # first design: exact
    for step in range(1, 11):  # lengths 1 m off the profile: exact updates every 5 steps
        q_off = q.copy()
        q_off[-2] += 1.0
        c.command_at(q_off, q_dot, w, time_s=600.0 + step)
    table = c.schedule.table
    assert c.schedule.n_designs == 3 and table.n_designs + table.n_refined == 0
    for step in range(11, 16):  # on the path at the profile's lengths: the table
        x = model.initial_state(time_s=600.0 + step)
        q, q_dot, w = model.observe(x)
        c.command_at(q, q_dot, w, time_s=600.0 + step)
    assert c.schedule.n_designs == 3 and c.schedule.n_updates == 4
    assert c.closed_loop_poles().real.max() < -c.params.h


@pytest.mark.parametrize("extra, field", [
    ({"sample_period_s": 1.0}, "schedule"),
    ({"schedule_rtol": 0.0}, "schedule_rtol"),
    ({"schedule_min_spacing_s": 100.0}, "schedule_min_spacing_s"),
    ({"schedule": "spline"}, "schedule")])
def test_bad_schedule_parameters_name_the_field(extra, field):
    with pytest.raises(ParameterError, match=rf"^controller\.params\.{field} = "):
        ElevatorLqrParams(**{"schedule": "interpolated", **extra})


def test_elastic_tether_refuses_the_table():
    from tether_sim.models import build_model

    model = build_model("elevator", {"tether_mode": "elastic", "offset": "free",
                                     "length_profile": {"crawl": {"max_speed_m_s": 5.0}}})
    with pytest.raises(ParameterError, match=r"^controller\.params\.schedule = "):
        ElevatorLqrController(ElevatorLqrParams(schedule="interpolated"), model)
    assert math.isfinite(ElevatorLqrController(ElevatorLqrParams(), model).fine_below_l1_m)
