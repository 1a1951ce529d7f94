"""The hybrid controller's hot path (HybridLqrController.command on the interpolated schedule)
against a straightforward evaluation of the same law, written here from its documentation
(tether_control.elevator_lqr module docstring, GainSchedule, HybridSwitch), on the Fig. 13
scenario (config/scenarios/elevator_retrieval_hybrid_1km.yaml, Modi, Bachmann & Misra 1993,
sec. 5.3.2). Nothing is stored: both sides see the same states of one closed-loop run.

Two references per step:
- "straightforward": the law in plain numpy array expressions (K from the table's polynomial
  c0 + u (c1 + u (c2 + u c3)), K_SI = [n^2 K_q, n K_v], u = -K_SI z, the blend
  (1 - w) u_thr + w u_off); the same floating-point operations as the controller, so the
  commands must be equal bit for bit.
- "basis": the gain from the table's knots (K and dK/ds at the edges) by the cubic Hermite
  basis h00 K_a + h10 h K'_a + h01 K_b + h11 h K'_b, which rounds differently: equal to
  1e-12 of ||K_SI|| |z|, and a wrong interval, coefficient, parameter u or scale fails it.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from tether_sim.core.plant import build_plant
from tether_base.controller import Observation
from tether_control.elevator_lqr import theta_state_space
from tether_control.lqr import design_lqr
from tether_base.scenario import parse_scenario

HYBRID = Path("config/scenarios/elevator_retrieval_hybrid_1km.yaml")
N_STEPS = 1300  # the manoeuvre (1260 s) and a little rest


def _scenario():
    data = yaml.safe_load(HYBRID.read_text())
    for section in ("thruster", "offset"):  # as the scenario file says; made explicit here
        assert data["controller"]["params"][section]["schedule"] == "interpolated"
    return parse_scenario(yaml.safe_dump(data, sort_keys=False))


def _record(rec, t):
    """(l1, l1_dot, l1_ddot, l2, l2_dot, l2_ddot) of a profile record (t_start, A1, D1, B1, c1,
    A2, D2, B2, c2): l_i = A_i + D_i tau + B_i exp(c_i tau)."""
    tau = t - rec[0]
    e1, e2 = rec[3] * math.exp(rec[4] * tau), rec[7] * math.exp(rec[8] * tau)
    return (rec[1] + rec[2] * tau + e1, rec[2] + rec[4] * e1, rec[4] * rec[4] * e1,
            rec[5] + rec[6] * tau + e2, rec[6] + rec[8] * e2, rec[8] * rec[8] * e2)


def _horner(polys, i, u):
    c0, c1, c2, c3 = polys[i]
    return c0 + u * (c1 + u * (c2 + u * c3))


def _basis(knots, i, u, h):
    _, K, dK = knots
    h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
    h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
    return h00 * K[i] + h10 * h * dK[i] + h01 * K[i + 1] + h11 * h * dK[i + 1]


class _ReferenceLqr:
    """One LQR set of the hybrid, straightforwardly: redesign on the first command, then while
    the lengths move every `every_n_steps` commands, every command once l1 <= fine_below_l1_m
    (latched); the gain from the table when the state is on the profile path inside a
    table-covered interval, else design_lqr at the state's lengths."""

    def __init__(self, ctrl, model, gain_eval):
        self.p, self.model, self.gain_eval = ctrl.params, model, gain_eval
        self.fine_below = ctrl.fine_below_l1_m
        self.Q, self.R, self.h = ctrl.schedule.Q, ctrl.schedule.R, ctrl.params.h
        self.table = ctrl.schedule.table  # the same table (its build is tested elsewhere)
        self.n_table = model.params.orbit.mean_motion_rad_s
        self.phases = model.params.profile.phases
        self.moving = [k for k in range(len(self.phases) - 1)
                       if any(self.phases[k][j] != 0.0 for j in (2, 3, 6, 7))]
        names = list(model.input_names)
        self.cols = [names.index(c) for c in model.input_sets[self.p.input_set]]
        self.n_att = 4
        self.K = None
        self.fine = False
        self.n_table_updates = self.n_exact = 0

    def _exact(self, lengths):
        self.n_exact += 1
        a, b = theta_state_space(self.model, self.p.input_set, *lengths)
        return design_lqr(a, b, self.Q, self.R, self.h).K

    def _table_gain(self, q, q_dot, thd, t):
        if abs(thd - self.n_table) > 1e-9 * self.n_table:
            return None
        starts = [r[0] for r in self.phases]
        for seg, k in enumerate(self.moving):
            if starts[k] <= t < starts[k + 1]:
                l1, l1d, _, l2, l2d, _ = _record(self.phases[k], t)
                tol = self.p.length_tolerance_m
                if max(abs(q[-2] - l1), abs(q[-1] - l2), abs(q_dot[-2] - l1d),
                       abs(q_dot[-1] - l2d)) > tol:
                    return None
                edges = self.table.knots(seg)
                i = int(np.searchsorted(edges, t, side="right")) - 1
                i = min(max(i, 0), len(edges) - 2)
                a, b = float(edges[i]), float(edges[i + 1])
                if any(a == x for x, _ in self.table.exact_intervals(seg)):
                    return None
                return self.gain_eval(self.table, seg, i, (t - a) / (b - a), b - a)
        return None

    def command(self, step, q, q_dot, thd, t):
        starts = [r[0] for r in self.phases]
        k = max(int(np.searchsorted(starts, t, side="right")) - 1, 0)
        acc = _record(self.phases[k], t)
        lengths = (q[-2], q[-1], q_dot[-2] / thd, q_dot[-1] / thd, acc[2] / thd**2, acc[5] / thd**2)
        if self.K is None:
            self.K, self.last, self.design_lengths = self._exact(lengths), step, lengths
        else:
            tol = self.p.length_tolerance_m
            moving = (abs(lengths[0] - self.design_lengths[0]) > tol
                      or abs(lengths[1] - self.design_lengths[1]) > tol)
            if moving or lengths[2] != 0.0 or lengths[3] != 0.0:
                self.fine = self.fine or lengths[0] <= self.fine_below
                if self.fine or step - self.last >= self.p.every_n_steps:
                    K = self._table_gain(q, q_dot, thd, t)
                    if K is None:
                        K = self._exact(lengths)
                    else:
                        self.n_table_updates += 1
                    self.K, self.last, self.design_lengths = K, step, lengths
        n = self.n_att
        k_si = np.hstack([thd * thd * self.K[:, :n], thd * self.K[:, n:]])
        values = np.zeros(len(self.model.input_names))
        values[self.cols] = -k_si @ np.concatenate([q[:n], q_dot[:n]])
        return values, k_si


def _weight(switch_time, t, blend):
    if switch_time is None:
        return 0.0
    return 1.0 if blend == 0 else min(1.0, max(0.0, (t - switch_time) / blend))


@pytest.fixture(scope="module")
def compared():
    scenario = _scenario()
    model = scenario.build_model()
    plant = build_plant(scenario, model)
    ctrl = scenario.build_controller(model)
    threshold = scenario.controller_params["threshold_l1_m"]
    blend = scenario.controller_params["blend_time_s"]
    evals = {"straightforward": lambda tab, seg, i, u, h: _horner(tab.build(seg)[1], i, u),
             "basis": lambda tab, seg, i, u, h: _basis(tab.knot_values(seg), i, u, h)}
    refs = {name: (_ReferenceLqr(ctrl.thruster, model, ev), _ReferenceLqr(ctrl.offset, model, ev))
            for name, ev in evals.items()}
    l1_index = list(model.coordinate_names).index("l1")
    switch_time = None
    rows = []
    for step in range(N_STEPS):
        snap = plant.snapshot()
        obs = Observation.of(snap)
        cmd = ctrl.command(obs)
        q, q_dot, t = obs.q, obs.q_dot, obs.time_s
        thd = obs.output("orbit_rate_rad_s")
        if switch_time is None and q[l1_index] < threshold:
            switch_time = t
        w = _weight(switch_time, t, blend)
        row = {"step": step, "cmd": cmd, "w": w, "z": np.linalg.norm(np.r_[q[:4], q_dot[:4]])}
        for name, (thr, off) in refs.items():
            u_t, k_t = thr.command(step, q, q_dot, thd, t)
            u_o, k_o = off.command(step, q, q_dot, thd, t)
            row[name] = (1.0 - w) * u_t + w * u_o
            row[name + "_scale"] = max(np.linalg.norm(k_t), np.linalg.norm(k_o))
        rows.append(row)
        plant.advance(cmd.values)
    return rows, refs


def test_both_branches_and_the_switch_are_exercised(compared):
    """Otherwise the equality tests below would prove little."""
    rows, refs = compared
    for thr_or_off in refs["straightforward"]:
        assert thr_or_off.n_table_updates > 200 and thr_or_off.n_exact >= 2
    ws = [r["w"] for r in rows]
    assert ws[0] == 0.0 and ws[-1] == 1.0 and any(0.0 < w < 1.0 for w in ws)
    assert sum(1 for r in rows if r["cmd"].events) == 1


def test_commands_equal_the_straightforward_evaluation_bit_for_bit(compared):
    rows, _ = compared
    for r in rows:
        cmd = r["cmd"]
        assert cmd.values.dtype == np.float64 and cmd.values.shape == r["straightforward"].shape
        assert cmd.values.tobytes() == r["straightforward"].tobytes(), (
            r["step"], cmd.values, r["straightforward"])
        assert cmd.saturated.dtype == bool and not cmd.saturated.any()  # no limits in Fig. 13
        assert cmd.mode == ("thruster" if r["w"] == 0.0 else "offset" if r["w"] == 1.0 else "blend")


def test_commands_equal_the_hermite_basis_evaluation_of_the_knots(compared):
    rows, _ = compared
    worst = 0.0
    for r in rows:
        scale = r["basis_scale"] * r["z"]
        err = np.linalg.norm(r["cmd"].values - r["basis"])
        assert err <= 1e-12 * scale, (r["step"], err, scale)
        worst = max(worst, err / scale if scale > 0 else 0.0)
    print(f"\nmax |u - u_basis| / (||K_SI|| |z|) = {worst:.2e}")
