"""Hybrid retrieval (Modi et al. 1993, Fig. 13) in process: exact vs interpolated gain schedule.

    .venv/bin/python -m bench.lqr_schedule [--repeats N] [--duration-s S]

Runs config/scenarios/elevator_retrieval_hybrid_1km.yaml in process with both LQR controllers
on `schedule: exact` and on `schedule: interpolated` (tether_control.lqr.GainTable) in one
process, alternating, best of `repeats` each. The interpolated wall time includes building the
tables (each run builds its own controllers). The controllers' share is timed inside the same
runs (around every controller.command call); the rest (integration, snapshots, records) is
what no gain schedule can remove. Prints wall seconds
per simulated orbit, the ratios, the table's cost and the largest trajectory difference.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

HYBRID = (Path(__file__).resolve().parent.parent
          / "config/scenarios/elevator_retrieval_hybrid_1km.yaml")


def scenario(schedule: str, duration_s: float | None = None):
    """The Fig. 13 scenario with both controllers on `schedule` (nothing else changed)."""
    from tether_base.scenario import parse_scenario

    data = yaml.safe_load(HYBRID.read_text())
    for section in ("thruster", "offset"):
        data["controller"]["params"].setdefault(section, {})
        data["controller"]["params"][section]["schedule"] = schedule
    if duration_s is not None:
        data["run"].pop("duration_orbits", None)
        data["run"]["duration_s"] = duration_s
    return parse_scenario(yaml.safe_dump(data, sort_keys=False))


class _TimedController:
    """The scenario's controller with the wall time of its command calls summed up."""

    def __init__(self, inner):
        self.inner, self.seconds = inner, 0.0

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def command(self, *args, **kwargs):
        t = time.perf_counter()
        try:
            return self.inner.command(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - t


class _TimedScenario:
    """A scenario whose build_controller hands out a _TimedController (kept in .controller)."""

    def __init__(self, inner):
        self.inner, self.controller = inner, None

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def build_controller(self, model):
        self.controller = _TimedController(self.inner.build_controller(model))
        return self.controller


def run(repeats: int = 3, duration_s: float | None = None) -> dict:
    from tether_sim.inprocess import run_inprocess

    cases = {"exact": scenario("exact", duration_s),
             "interpolated": scenario("interpolated", duration_s)}
    for sc in cases.values():
        run_inprocess(sc, n_steps=5)  # compile, import
    best = {k: float("inf") for k in cases}
    ctrl_s = {}
    records = {}
    for _ in range(repeats):
        for name, sc in cases.items():
            timed = _TimedScenario(sc)
            t = time.perf_counter()
            records[name] = run_inprocess(timed)
            wall = time.perf_counter() - t
            if wall < best[name]:  # the controllers' time of the same (best) run
                best[name], ctrl_s[name] = wall, timed.controller.seconds
    first = cases["exact"]
    orbits = first.run.duration_s / first.build_model().params.orbit.period_s
    # the table's own cost, on fresh controllers (what one interpolated run paid for it)
    model = cases["interpolated"].build_model()
    ctrl = cases["interpolated"].build_controller(model)
    t = time.perf_counter()
    knots = 0
    schur = 0
    for c in (ctrl.thruster, ctrl.offset):
        table = c.schedule.table
        for seg in range(len(table.segments)):
            knots += len(table.knots(seg))
        schur += table.n_designs
    build = time.perf_counter() - t
    qe = np.array([s["q"] for s in records["exact"].states])[:, :4]
    qi = np.array([s["q"] for s in records["interpolated"].states])[:, :4]
    loop = 0.5 * sum(best[k] - ctrl_s[k] for k in cases)
    out = {f"hybrid_{k}_wall_s_per_orbit": v / orbits for k, v in best.items()}
    out.update({
        "hybrid_steps": len(records["exact"].states) - 1,
        "hybrid_exact_over_interpolated": best["exact"] / best["interpolated"],
        "hybrid_exact_controller_s_per_orbit": ctrl_s["exact"] / orbits,
        "hybrid_interpolated_controller_s_per_orbit": ctrl_s["interpolated"] / orbits,
        "hybrid_exact_controller_over_interpolated_controller":
            ctrl_s["exact"] / ctrl_s["interpolated"],
        # the loop without its controllers (mean of the two runs): the limit of any schedule
        "hybrid_loop_without_controllers_s_per_orbit": loop / orbits,
        "hybrid_exact_over_loop_without_controllers": best["exact"] / loop,
        "hybrid_table_build_s": build,
        "hybrid_table_knots": knots,
        "hybrid_table_schur_knots": schur,
        "hybrid_schedule_max_angle_diff_deg":
            float(np.degrees(np.abs(qi[:, :3] - qe[:, :3]).max())),
        "hybrid_schedule_max_offset_diff_m": float(np.abs(qi[:, 3] - qe[:, 3]).max()),
    })
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration-s", type=float, default=None)
    args = ap.parse_args(argv)
    out = run(args.repeats, args.duration_s)
    for k, v in out.items():
        print(f"{k:44s} {v:,.4g}" if isinstance(v, float) else f"{k:44s} {v}")
    return out


if __name__ == "__main__":
    main()
