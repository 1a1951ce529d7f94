"""The sampled Lyapunov loop against the thesis's continuous law (Abel 2006, eqs. 4.25-4.26).

TetherSim evaluates the law once per control period and holds the command (zero-order hold);
the thesis evaluates it inside the integrated Simulink model, i.e. continuously (Abel 2006,
appendix F: the control functions (4.25) sit in the same diagram as the equations of motion,
followed by a block that keeps the tension >= 0; no sample time is stated). The continuous
reference here integrates the closed loop x' = f(x, law(x)) with scipy's DOP853 at
rtol = atol = 1e-11, with the same model and law kernels but no hold.

What is checked:
  * the hold's error against the continuous law is first order in the period P (halving P
    halves the trajectory error), for the retrieval, deployment and stationkeeping runs;
  * every metric the scenarios check, and those the 1 s loop gets visibly wrong (peak and late
    in-plane angle, least separation), converges to the continuous law's;
  * the `*_thesis.yaml` scenarios run at a period where the trajectory is within the
    convergence bounds stated in docs/dumbbell3d.md, and meet their expect blocks (the thesis's
    figures), through the compiled loop (tether_sim/core/batch.py), which is checked here to
    give the same run data as the Python loop of `tethersim run --inprocess`.

`python tests/test_lyapunov_sampling.py` prints the convergence table of docs/dumbbell3d.md.
"""

from __future__ import annotations

import math
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # for `python tests/test_lyapunov_sampling.py`
    sys.path.insert(0, str(REPO))

from tether_sim.core.plant import build_plant
from tether_sim.analysis import RunData, check_expectations, compute_metrics  # noqa: E402
from tether_sim.core.batch import run_compiled  # noqa: E402
from tether_sim.inprocess import run_inprocess  # noqa: E402
from tether_base.scenario import load_scenario  # noqa: E402

SCENARIOS = REPO / "config" / "scenarios"
NAMES = ("retrieval", "deployment", "stationkeeping")
HALVING = (1.0, 0.5, 0.25, 0.125, 0.0625)  # for the order of convergence
TABLE_PERIODS = (1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01)
GRID_S = 1.0  # trajectories are compared at every whole second (a multiple of every period)
CONTINUOUS_TOL = 1e-11

# Convergence bounds of docs/dumbbell3d.md ("Sampled loop and continuous law"): at the thesis
# scenarios' period the whole trajectory is within these of the continuous law.
THETA_BOUND_DEG = 0.5  # a tenth of the 5 deg initial in-plane angle of figs. 4.1-4.2
PHI_BOUND_DEG = 0.5
R_BOUND_M = 25.0  # 2.5 % of the 1 km retrieval target


# ---- runs ---------------------------------------------------------------------------------
@lru_cache(maxsize=None)
def scenario(name: str):
    return load_scenario(SCENARIOS / f"{name}.yaml")


def _setup(sc):
    if sc.impulses:
        raise ValueError(f"{sc.name}: the compiled loop does not apply impulses")
    model = sc.build_model()
    controller = sc.build_controller(model)
    return model, controller, build_plant(sc, model).x


@lru_cache(maxsize=None)
def sampled(name: str, period_s: float):
    """(model, controller, BatchResult) of the scenario at a control period, compiled loop."""
    sc = scenario(name)
    model, controller, x0 = _setup(sc)
    n = int(math.ceil(sc.run.duration_s / period_s - 1e-9))
    return model, controller, run_compiled(model, controller, x0, period_s, n, sc.run.integrator)


@lru_cache(maxsize=None)
def continuous(name: str, spacing_s: float = GRID_S):
    """(time, states, commands, saturated) of the continuous law at multiples of spacing_s."""
    sc = scenario(name)
    model, controller, x0 = _setup(sc)
    law, packed = controller.law_kernel, controller.packed
    observe, p = model.observe_kernel, model.packed
    q, q_dot = np.empty(3), np.empty(3)
    u, sat = np.empty(2), np.zeros(2, dtype=bool)
    xdot = np.empty(x0.size)

    def command(x, flags=sat):
        w = observe(x, p, q, q_dot)
        law(q, q_dot, w, packed, u, flags)
        return u

    def f(t, x):
        model.rhs_kernel(t, x, command(x), p, xdot)
        return xdot.copy()

    n = int(math.floor(sc.run.duration_s / spacing_s + 1e-9))
    t = spacing_s * np.arange(n + 1)
    sol = solve_ivp(f, (0.0, t[-1]), x0, method="DOP853", rtol=CONTINUOUS_TOL, atol=CONTINUOUS_TOL,
                    t_eval=t)
    assert sol.success, sol.message
    states = sol.y.T
    saturated = np.zeros((len(t), 2), dtype=bool)
    commands = np.array([command(x, saturated[k]).copy() for k, x in enumerate(states)])
    return t, states, commands, saturated


def _stamps(t):
    ns = np.round(np.asarray(t) * 1e9).astype(np.int64)  # as the messages carry time
    return ns // 10**9 + 1e-9 * (ns % 10**9)


def run_data(model, controller, time_s, states, commands, saturated, held) -> RunData:
    """RunData with the fields compute_metrics reads. held=True: the sampled loop, where a
    state's tension is that of the command held over the period before it (zero at step 0,
    as the Plant reports it); held=False: the continuous law, the command at the state itself."""
    n = len(time_s)
    u_state = np.zeros_like(commands)
    if held:
        u_state[1:] = commands[:-1]
    else:
        u_state[:] = commands
    tension = np.empty((n, 1))
    unstretched = np.empty((n, 1))
    energy = np.empty(n)
    h_z = np.empty(n)
    for k in range(n):
        tension[k, 0], unstretched[k, 0] = model.tension_and_unstretched_length(states[k],
                                                                                u_state[k])
        energy[k], h_z[k] = model.energy(states[k], u_state[k])
    return RunData(
        scenario_yaml=None, model=model.name, coordinate_names=tuple(model.coordinate_names),
        tether_names=tuple(model.tether_names), step=np.arange(n, dtype=np.int64),
        time_s=_stamps(time_s), q=states[:, :3].copy(), q_dot=states[:, 3:6].copy(),
        tension_N=tension, length_m=states[:, 2:3].copy(), unstretched_length_m=unstretched,
        energy_J=energy, angular_momentum=h_z, output_names=(), outputs=np.zeros((n, 0)),
        command_step=np.arange(n, dtype=np.int64), command_channels=tuple(controller.channel_names),
        command_values=np.asarray(commands, float), command_saturated=np.asarray(saturated, bool),
        command_modes=[controller.params.phase] * n, events=[])


def sampled_data(name: str, period_s: float) -> RunData:
    model, controller, b = sampled(name, period_s)
    return run_data(model, controller, b.time_s, b.states, b.commands, b.saturated, held=True)


def continuous_data(name: str, spacing_s: float = 0.1) -> RunData:
    model, controller, _ = _setup(scenario(name))
    t, states, commands, saturated = continuous(name, spacing_s)
    return run_data(model, controller, t, states, commands, saturated, held=False)


def metrics(name: str, data: RunData) -> dict:
    """The scenario metrics plus three the 1 s loop gets visibly wrong (docs/dumbbell3d.md)."""
    sc = scenario(name)
    m = compute_metrics(data, sc)
    period = m["orbit_period_s"]
    t = data.time_s
    late = t >= t[-1] - period
    m["late_max_abs_theta_deg"] = float(np.degrees(np.abs(data.coordinate("theta")[late]).max()))
    m["min_length_m"] = float(data.coordinate("r").min())
    engaged = np.nonzero(data.command_values[:, 0] > 0.0)[0]
    m["first_tension_orbits"] = float(t[engaged[0]] / period) if engaged.size else math.nan
    return m


def trajectory_errors(name: str, period_s: float) -> tuple[float, float, float]:
    """max over the 1 s grid of |theta - theta_c| (deg), |phi - phi_c| (deg), |r - r_c| (m)."""
    _, _, b = sampled(name, period_s)
    _, xc, _, _ = continuous(name)
    stride = int(round(GRID_S / period_s))
    assert abs(stride * period_s - GRID_S) < 1e-12
    xs = b.states[::stride]
    m = min(len(xs), len(xc))
    e = np.abs(xs[:m, :3] - xc[:m, :3])
    return float(np.degrees(e[:, 0].max())), float(np.degrees(e[:, 1].max())), float(e[:, 2].max())


# ---- tests ----------------------------------------------------------------------------------
def test_compiled_run_data_equals_the_python_loop():
    """The run data built here from the compiled loop is what `tethersim run --inprocess`
    records (so the thesis scenarios' expect blocks are checked on the same numbers)."""
    sc = scenario("retrieval_thesis")
    steps = 2500
    model, controller, x0 = _setup(sc)
    b = run_compiled(model, controller, x0, sc.run.control_period_s, steps, sc.run.integrator)
    mine = run_data(model, controller, b.time_s, b.states, b.commands, b.saturated, held=True)
    ref = RunData.from_record(run_inprocess(sc, n_steps=steps))
    # Equal to round-off, not bit for bit: at a period that is not a whole number of seconds
    # the Python loop ends a period at (t0 + k dt) + dt, the compiled one at t0 + (k + 1) dt,
    # which differ in the last bit (the true anomaly first, then everything at ~1e-14).
    for field in ("time_s", "command_saturated"):
        np.testing.assert_array_equal(getattr(mine, field), getattr(ref, field), err_msg=field)
    for field in ("q", "q_dot", "tension_N", "unstretched_length_m", "command_values"):
        np.testing.assert_allclose(getattr(mine, field), getattr(ref, field), rtol=1e-11,
                                   atol=1e-13, err_msg=field)
    for field in ("energy_J", "angular_momentum"):  # sums of large terms: relative to the scale
        a, r = getattr(mine, field), getattr(ref, field)
        np.testing.assert_allclose(a, r, rtol=0, atol=1e-10 * np.abs(r).max(), err_msg=field)
    a, r = compute_metrics(mine, sc), compute_metrics(ref, sc)
    for e in sc.expect:
        assert e.metric in a, e.metric
        assert a[e.metric] == pytest.approx(r[e.metric], rel=1e-9, abs=1e-12, nan_ok=True), e.metric


@pytest.mark.parametrize("name", NAMES)
def test_hold_error_is_first_order_in_the_period(name):
    """Halving the period halves the distance to the continuous law (ratio 2 for a ZOH)."""
    errors = np.array([trajectory_errors(name, p) for p in HALVING])
    ratios = errors[:-1] / errors[1:]
    assert np.all(ratios > 1.8) and np.all(ratios < 2.3), (errors, ratios)
    # and it is the continuous law the loop converges to: the error extrapolates to zero
    limit = 2.0 * errors[-1] - errors[-2]  # Richardson, order 1
    assert np.all(np.abs(limit) < 0.05 * errors[-1]), (errors, limit)


def test_retrieval_metrics_converge_to_the_continuous_law():
    """The differences the 1 s loop shows (peak and late in-plane angle, least separation)
    shrink about tenfold at 0.1 s; the metrics the thesis quantifies converge too."""
    cont = metrics("retrieval", continuous_data("retrieval"))
    coarse, fine = (metrics("retrieval", sampled_data("retrieval", p)) for p in (1.0, 0.1))
    for key in ("max_abs_theta_deg", "late_max_abs_theta_deg", "final_max_abs_angle_deg",
                "min_length_m", "time_to_target_orbits"):
        d1, d01 = abs(coarse[key] - cont[key]), abs(fine[key] - cont[key])
        assert d01 < d1 / 5.0, (key, coarse[key], fine[key], cont[key])
    # what the 1 s loop gets visibly wrong, so the thesis scenarios need the shorter period
    assert coarse["final_max_abs_angle_deg"] > 2.0 * cont["final_max_abs_angle_deg"]
    assert coarse["max_abs_theta_deg"] - cont["max_abs_theta_deg"] > 0.3
    for key in ("initial_tension_nondim", "max_tension_nondim"):
        assert fine[key] == pytest.approx(cont[key], rel=1e-3), key


@pytest.mark.parametrize("name", NAMES)
def test_thesis_scenario_period_is_converged(name):
    thesis = scenario(f"{name}_thesis")
    base = scenario(name)
    # the same run as the 1 s scenario but for the control period
    for attr in ("model_name", "model_params", "initial_state", "impulses", "controller_name",
                 "controller_params"):
        assert getattr(thesis, attr) == getattr(base, attr), attr
    assert thesis.run.duration_s == base.run.duration_s
    period = thesis.run.control_period_s
    assert period < base.run.control_period_s
    e_th, e_ph, e_r = trajectory_errors(name, period)
    assert e_th <= THETA_BOUND_DEG and e_ph <= PHI_BOUND_DEG and e_r <= R_BOUND_M, (e_th, e_ph, e_r)


def test_one_second_retrieval_is_outside_the_convergence_bounds():
    e_th, _, e_r = trajectory_errors("retrieval", 1.0)
    assert e_th > THETA_BOUND_DEG and e_r > R_BOUND_M, (e_th, e_r)


@pytest.mark.parametrize("name", NAMES)
def test_thesis_scenario_meets_its_expect_block(name):
    sc = scenario(f"{name}_thesis")
    data = sampled_data(f"{name}_thesis", sc.run.control_period_s)
    rows = check_expectations(compute_metrics(data, sc), sc.expect)
    assert rows and all(r["ok"] for r in rows), rows
    assert all("Abel 2006" in e.source for e in sc.expect), [e.source for e in sc.expect]


# ---- the table of docs/dumbbell3d.md ----------------------------------------------------------
TABLE_KEYS = {
    "retrieval": ("time_to_target_orbits", "max_abs_theta_deg", "late_max_abs_theta_deg",
                  "final_max_abs_angle_deg", "min_length_m", "initial_tension_nondim",
                  "max_tension_nondim"),
    "deployment": ("time_to_target_orbits", "first_tension_orbits", "max_abs_theta_deg",
                   "late_max_abs_theta_deg", "final_tension_nondim", "max_tension_nondim"),
    "stationkeeping": ("settling_time_orbits", "max_abs_theta_deg", "late_max_abs_theta_deg",
                       "final_tension_nondim", "max_tension_nondim"),
}


def print_table():
    for name in NAMES:
        keys = TABLE_KEYS[name]
        cont = metrics(name, continuous_data(name))
        print(f"\n{name}\n| period | " + " | ".join(keys)
              + " | max dtheta deg | max dphi deg | max dr m |")
        print("| --- " * (len(keys) + 4) + "|")
        for p in TABLE_PERIODS:
            m = metrics(name, sampled_data(name, p))
            err = trajectory_errors(name, p)
            print(f"| {p:g} s | " + " | ".join(f"{m[k]:.5g}" for k in keys)
                  + " | " + " | ".join(f"{e:.3g}" for e in err) + " |")
        print("| continuous | " + " | ".join(f"{cont[k]:.5g}" for k in keys) + " | 0 | 0 | 0 |")


if __name__ == "__main__":
    print_table()
