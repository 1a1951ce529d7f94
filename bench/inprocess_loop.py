"""In-process loop speed: compiled loop, Python loop, and scipy solve_ivp restarted every period.

Retrieval scenario (Abel 2006 fig. 4.1 set-up), 1 s control period. Reports control steps and
orbits per wall second, each measured in this one run, and their ratios.
"""

from __future__ import annotations

import time

from scipy.integrate import solve_ivp

from tether_sim.core.plant import build_plant
from tether_sim.core.batch import run_compiled
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario

SCENARIO = "config/scenarios/retrieval.yaml"


def _best_of(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def solve_ivp_reference(model, controller, x0, dt, steps, rtol, atol):
    """Plain reference: the same law, scipy's RK45 restarted at every control period."""
    x = x0.copy()
    for k in range(steps):
        q, q_dot, w = model.observe(x)
        u = controller.command_at(q, q_dot, w).values
        sol = solve_ivp(lambda t, y: model.rhs(t, y, u), (k * dt, (k + 1) * dt), x,
                        method="RK45", rtol=rtol, atol=atol)
        x = sol.y[:, -1]
    return x


def run(steps_compiled: int | None = None, steps_python: int = 5000,
        steps_scipy: int = 1000) -> dict:
    scenario = load_scenario(SCENARIO)
    model = scenario.build_model()
    controller = scenario.build_controller(model)
    x0 = build_plant(scenario, model).x
    dt = scenario.run.control_period_s
    period = model.params.orbit.period_s
    s = scenario.run.integrator
    n_compiled = steps_compiled or scenario.run.n_steps
    run_compiled(model, controller, x0, dt, 10, s)  # compile (cached on disk after the first run)
    t_compiled = _best_of(lambda: run_compiled(model, controller, x0, dt, n_compiled, s), 3)
    run_inprocess(scenario, n_steps=10)
    t_python = _best_of(lambda: run_inprocess(scenario, n_steps=steps_python), 1)
    t_scipy = _best_of(
        lambda: solve_ivp_reference(model, controller, x0, dt, steps_scipy, s.rtol, s.atol), 1)
    out = {
        "scenario": scenario.name,
        "control_period_s": dt,
        "orbit_period_s": period,
        "compiled_steps_per_s": n_compiled / t_compiled,
        "python_loop_steps_per_s": steps_python / t_python,
        "solve_ivp_restarted_steps_per_s": steps_scipy / t_scipy,
    }
    out["compiled_orbits_per_s"] = out["compiled_steps_per_s"] * dt / period
    out["python_loop_orbits_per_s"] = out["python_loop_steps_per_s"] * dt / period
    out["solve_ivp_restarted_orbits_per_s"] = out["solve_ivp_restarted_steps_per_s"] * dt / period
    scipy_steps_per_s = out["solve_ivp_restarted_steps_per_s"]
    out["compiled_over_solve_ivp"] = out["compiled_steps_per_s"] / scipy_steps_per_s
    out["python_loop_over_solve_ivp"] = out["python_loop_steps_per_s"] / scipy_steps_per_s
    return out


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k:36s} {v:,.4g}" if isinstance(v, float) else f"{k:36s} {v}")
