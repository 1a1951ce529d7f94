"""HybridLqrController.command per lock-step step (Fig. 13, interpolated gain schedules).

    .venv/bin/python -m bench.hybrid_controller_step [--repeats N]

Runs config/scenarios/elevator_retrieval_hybrid_1km.yaml closed loop once to collect its
observations (2,501 states), then replays them into fresh controllers whose gain tables are
built beforehand (the steady state of a run: the one-off table build is bench/lqr_schedule's),
timing every command call. Reported, best of `repeats`: microseconds per step over the whole
run, over the steps without an exact (Schur) design, and the exact designs' share per step
(the table leaves a few intervals and the first and last updates to design_lqr).

Measured in a child process with one BLAS thread, as the controller node runs
(tether_base.threads): with OpenBLAS's default pool on a busy two-core machine one 8x8 Riccati
design costs milliseconds instead of ~1 ms, which would swamp the rest.
"""

from __future__ import annotations

import argparse
from tether_sim.core.plant import build_plant
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HYBRID = ROOT / "config/scenarios/elevator_retrieval_hybrid_1km.yaml"


def _observations(scenario, model):
    from tether_base.controller import Observation

    plant, ctrl = build_plant(scenario, model), scenario.build_controller(model)
    out = []
    for k in range(scenario.run.n_steps + 1):
        obs = Observation.of(plant.snapshot())
        out.append(obs)
        cmd = ctrl.command(obs)
        if k < scenario.run.n_steps:
            plant.advance(cmd.values)
    return out


def _warm_controller(scenario, model):
    ctrl = scenario.build_controller(model)
    for c in (ctrl.thruster, ctrl.offset):
        table = c.schedule.table
        for seg in range(len(table.segments)):
            table.build(seg)
    return ctrl


def measure(repeats: int = 5) -> dict:
    """In this process (call it with the thread settings you want measured)."""
    from tether_base.scenario import load_scenario

    scenario = load_scenario(str(HYBRID))
    model = scenario.build_model()
    observations = _observations(scenario, model)
    best = None
    first = None
    for _ in range(repeats):
        ctrl = _warm_controller(scenario, model)
        total = schur = 0.0
        n_schur_steps = 0
        values = []
        for obs in observations:
            n0 = ctrl.thruster.schedule.n_designs + ctrl.offset.schedule.n_designs
            t = time.perf_counter()
            cmd = ctrl.command(obs)
            dt = time.perf_counter() - t
            total += dt
            if ctrl.thruster.schedule.n_designs + ctrl.offset.schedule.n_designs != n0:
                schur += dt
                n_schur_steps += 1
            values.append(cmd.values.tobytes())
        if first is None:
            first = values
        elif values != first:  # the same states must give the same commands, bit for bit
            raise RuntimeError("hybrid controller commands differ between replays")
        if best is None or total < best[0]:
            best = (total, schur, n_schur_steps,
                    ctrl.thruster.schedule.n_designs + ctrl.offset.schedule.n_designs)
    total, schur, n_schur_steps, n_designs = best
    n = len(observations)
    return {
        "hybrid_controller_steps": n,
        "hybrid_controller_us_per_step": total / n * 1e6,
        "hybrid_controller_us_per_step_without_schur": (total - schur) / (n - n_schur_steps) * 1e6,
        "hybrid_controller_schur_us_per_step": schur / n * 1e6,
        "hybrid_controller_schur_designs": n_designs,
    }


def run(repeats: int = 5) -> dict:
    """measure() in a child process with one BLAS/OpenMP thread (the node's setting)."""
    from tether_base.threads import SINGLE_THREADED_MATH

    env = {**os.environ, **SINGLE_THREADED_MATH}
    out = subprocess.run([sys.executable, "-m", "bench.hybrid_controller_step", "--json",
                          "--repeats", str(repeats)], cwd=ROOT, env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="measure here, print one JSON line")
    args = ap.parse_args(argv)
    if args.json:
        out = measure(args.repeats)
        print(json.dumps(out))
        return out
    out = run(args.repeats)
    for k, v in out.items():
        print(f"{k:48s} {v:,.4g}" if isinstance(v, float) else f"{k:48s} {v}")
    return out


if __name__ == "__main__":
    main()
