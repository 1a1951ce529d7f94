"""multitether: cost per simulated spin period against the number of collectors N, and the
same step with a dense (6 + 3N + n_c)^2 KKT solve beside it, measured in one run.

    .venv/bin/python -m bench.multitether_scaling [--quick]

For N = 2, 4, 8, 16, 32, 64: a symmetric system in steady spin (0.05 rad/s, 100 m tethers)
with every tether's length and the hub's z spin prescribed (N + 1 constraints: the solver's
hardest case here), integrated over one spin period by the project's Dormand-Prince kernel
(rtol = atol = 1e-10). Reported per N:
    wall time per spin period (s), right-hand-side calls per period, time per call (us);
    the dense reference: the same accelerations and multipliers from M and J assembled dense
    and solved with numpy's LU (numba: np.linalg.solve), time per call (us), and the ratio;
and the growth exponents log(cost(64)/cost(2)) / log(32) of both (1: linear, 3: cubic).
The dense call's results are checked against the O(N) solver's (they must agree to
round-off), so both do the same step.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numba
import numpy as np

from tether_base.threads import limit_math_threads

limit_math_threads()

from tether_sim.core.integrator import IntegratorSettings, integrate_interval  # noqa: E402
from tether_sim.models.multitether import dynamics as dyn  # noqa: E402
from tether_sim.models.multitether import MultiTether, MultiTetherParams  # noqa: E402
from bench.report import print_results  # noqa: E402

SIZES = (2, 4, 8, 16, 32, 64)


@numba.njit(cache=True)
def dense_step(t, x, u, p, p_free, xdot, lam):
    """The constrained accelerations by a dense KKT solve: f = M a_free from the model without
    prescriptions (p_free), then [M -J^T; J 0] [a; lambda] = [f; gamma] by LU."""
    n = int(p[dyn.P_N])
    i_p, i_v0, i_w, i_v, _, _ = dyn.layout(n)
    n_presc = int(p[dyn.P_N_PRESC])
    lam_free = np.empty(1)
    dyn.dynamics(t, x, u, p_free, xdot, lam_free)
    size = 6 + 3 * n
    big = size + n_presc
    kkt = np.zeros((big, big))
    rhs = np.zeros(big)
    m_hub = p[dyn.P_HUB_MASS]
    for j in range(3):
        kkt[j, j] = m_hub
        rhs[j] = m_hub * xdot[i_v0 + j]
    for j in range(3):
        for k in range(3):
            kkt[3 + j, 3 + k] = p[dyn.P_INERTIA + 3 * j + k]
    for j in range(3):
        acc = 0.0
        for k in range(3):
            acc += p[dyn.P_INERTIA + 3 * j + k] * xdot[i_w + k]
        rhs[3 + j] = acc
    tb0 = int(p[dyn.P_TETHER0])
    for i in range(n):
        mass = p[tb0 + dyn.TS * i + dyn.T_MASS]
        for j in range(3):
            kkt[6 + 3 * i + j, 6 + 3 * i + j] = mass
            rhs[6 + 3 * i + j] = mass * xdot[i_v + 3 * i + j]
    c = np.empty((3, 3))
    dyn.rotation_matrix(x, c)
    geo = np.empty(dyn.N_GEO)
    jc = np.empty(3)
    jh = np.empty(6)
    for k in range(n_presc):
        gamma, col, _, _ = dyn.constraint_row(t, x, p, c, k, geo, jc, jh)
        row = size + k
        for j in range(6):
            kkt[row, j] = jh[j]
            kkt[j, row] = -jh[j]
        if col >= 0:
            for j in range(3):
                kkt[row, 6 + 3 * col + j] = jc[j]
                kkt[6 + 3 * col + j, row] = -jc[j]
        rhs[row] = gamma
    sol = np.linalg.solve(kkt, rhs)
    for j in range(3):
        xdot[i_v0 + j] = sol[j]
        xdot[i_w + j] = sol[3 + j]
    for j in range(3 * n):
        xdot[i_v + j] = sol[6 + j]
    for k in range(n_presc):
        lam[k] = sol[size + k]


def system(n: int) -> MultiTether:
    presc = [{"coordinate": "hub_spin_z", "profile": {"kind": "constant", "value": 0.05}}]
    presc += [{"coordinate": f"tether_{i + 1}_length",
               "profile": {"kind": "constant", "value": 100.0}}
              for i in range(n)]
    return MultiTether(MultiTetherParams(n_tethers=n, tether_law="prescribed_length",
                                         prescription=presc))


def _per_call_us(fn, repeats: int) -> float:
    fn()
    best = math.inf
    for _ in range(3):
        t = time.perf_counter()
        for _ in range(repeats):
            fn()
        best = min(best, (time.perf_counter() - t) / repeats)
    return best * 1e6


def run(quick: bool = False) -> dict:
    settings = IntegratorSettings(rtol=1e-10, atol=1e-10, max_step_s=10.0,
                                  max_steps_per_period=10_000_000)
    out: dict = {}
    rows = []
    for n in SIZES:
        model = system(n)
        x0 = model.initial_state()
        u = np.zeros(len(model.input_names))
        p_free = model.compile_prescription(())
        period = model.orbit_period_s
        span = period / (8 if quick else 1)
        # the first call compiles
        integrate_interval(model.rhs_kernel, 0.0, 1.0, x0, u, model.packed, settings, 0.01)
        t = time.perf_counter()
        _, _, accepted, status = integrate_interval(model.rhs_kernel, 0.0, span, x0, u,
                                                    model.packed, settings, 0.01)
        wall = (time.perf_counter() - t) * period / span
        assert status == 0
        calls = 6 * accepted * period / span  # FSAL Dormand-Prince: 6 new stages per accepted step
        xdot = np.empty(x0.size)
        lam = np.empty(n + 1)
        repeats = max(20, 20000 // n)
        on_us = _per_call_us(lambda: dyn.dynamics(3.0, x0, u, model.packed, xdot, lam), repeats)
        xdot_dense = np.empty(x0.size)
        lam_dense = np.empty(n + 1)
        dense_us = _per_call_us(lambda: dense_step(3.0, x0, u, model.packed, p_free, xdot_dense,
                                                   lam_dense), max(5, repeats // 10))
        dyn.dynamics(3.0, x0, u, model.packed, xdot, lam)
        i_v0 = dyn.layout(n)[1]
        scale = np.max(np.abs(xdot[i_v0:])) + 1e-300
        agree = float(np.max(np.abs(xdot_dense[i_v0:] - xdot[i_v0:])) / scale)
        lam_agree = float(np.max(np.abs(lam_dense - lam)) / np.max(np.abs(lam)))
        if agree > 1e-9 or lam_agree > 1e-9:
            raise RuntimeError(f"N = {n}: the dense and O(N) solves differ "
                               f"({agree:.3g}, {lam_agree:.3g})")
        rows.append((n, wall, calls, on_us, dense_us))
        out[f"multitether_N{n}_wall_s_per_spin_period"] = wall
        out[f"multitether_N{n}_rhs_calls_per_spin_period"] = calls
        out[f"multitether_N{n}_rhs_us"] = on_us
        out[f"multitether_N{n}_dense_kkt_us"] = dense_us
        out[f"multitether_N{n}_dense_over_on"] = dense_us / on_us
        out[f"multitether_N{n}_dense_wall_s_per_spin_period_estimate"] = dense_us * 1e-6 * calls
    first, last = rows[0], rows[-1]
    growth = math.log(last[0] / first[0])
    out["multitether_growth_exponent_rhs"] = math.log(last[3] / first[3]) / growth
    out["multitether_growth_exponent_dense"] = math.log(last[4] / first[4]) / growth
    out["multitether_growth_exponent_wall_per_period"] = math.log(last[1] / first[1]) / growth
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="an eighth of a spin period per N")
    args = parser.parse_args(argv)
    out = run(args.quick)
    print_results(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
