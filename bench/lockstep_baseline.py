"""The ROS lock-step loop against the same loop of another checkout, in one run.

    .venv/bin/python -m bench.lockstep_baseline --baseline ../tethersim-before [--duration-s 2000]
    (make a baseline with: git worktree add ../tethersim-before <commit>)

Per round, in this order: the bare rclpy round trip, this checkout's retrieval run over ROS 2
(sim + lyapunov_controller + recorder, separate processes), the baseline checkout's same run
(its packages first on PYTHONPATH, so its nodes run its code; the messages and the interpreter
are this venv's), and the bare round trip again. Each run's steps per second is put over the
mean bare round trip of its round, so a busy moment of the shared machine moves both; the
rounds alternate which checkout goes first. Writes bench/lockstep_baseline.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from bench import rclpy_pingpong

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "config" / "scenarios" / "retrieval.yaml"
RESULTS = Path(__file__).with_name("lockstep_baseline.json")

# run in a child process so each checkout's packages are imported fresh
_RUN = """
import json, sys
from pathlib import Path
from tether_sim.ros_runner import run_ros
result = run_ros(Path(sys.argv[1]), Path(sys.argv[2]), progress=False)
if not result.ok:
    raise SystemExit(f"ROS run failed: {result.exit_codes}")
print(json.dumps({"steps": result.steps, "steps_per_s": result.steps_per_s}))
"""


def _scenario(tmp: Path, duration_s: float) -> Path:
    data = yaml.safe_load(SCENARIO.read_text())
    data["run"].pop("duration_orbits", None)
    data["run"]["duration_s"] = duration_s
    path = tmp / "retrieval.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run_checkout(checkout: Path, scenario: Path, run_dir: Path) -> dict:
    """One ROS run with `checkout`'s packages first on the path (its nodes inherit it)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in [str(checkout), env.get("PYTHONPATH", "")]
                                        if p)
    proc = subprocess.run([sys.executable, "-c", _RUN, str(scenario), str(run_dir)], env=env,
                          capture_output=True, text=True, timeout=900, cwd=checkout)
    if proc.returncode != 0:
        raise RuntimeError(f"run of {checkout} failed ({proc.returncode}): {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", required=True,
                        help="a checkout of the code to compare with")
    parser.add_argument("--duration-s", type=float, default=2000.0,
                        help="sim s per run (1 s steps)")
    parser.add_argument("--rounds", type=int, default=2, help="rounds (each runs both checkouts)")
    args = parser.parse_args(argv)
    baseline = Path(args.baseline).resolve()
    if not (baseline / "tether_sim").is_dir():
        parser.error(f"--baseline {baseline}: not a TetherSim checkout (no tether_sim/)")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        scenario = _scenario(Path(tmp), args.duration_s)
        for r in range(args.rounds):
            order = [("this", REPO), ("baseline", baseline)]
            if r % 2:
                order.reverse()
            bare = [rclpy_pingpong.measure(2000)]
            runs = {name: run_checkout(path, scenario, Path(tmp) / f"{name}-{r}")
                    for name, path in order}
            bare.append(rclpy_pingpong.measure(2000))
            bare_per_s = sum(bare) / len(bare)
            row = {"round": r, "bare_round_trips_per_s": bare_per_s}
            for name, run in runs.items():
                row[f"{name}_steps_per_s"] = run["steps_per_s"]
                row[f"{name}_step_time_over_bare_round_trip"] = bare_per_s / run["steps_per_s"]
            rows.append(row)
            print(f"round {r}: bare {bare_per_s:,.0f} round trips/s; this "
                  f"{runs['this']['steps_per_s']:,.0f} steps/s "
                  f"({row['this_step_time_over_bare_round_trip']:.2f} round trips a step), "
                  f"baseline {runs['baseline']['steps_per_s']:,.0f} steps/s "
                  f"({row['baseline_step_time_over_bare_round_trip']:.2f})", flush=True)
    ratio = {k: sum(row[f"{k}_step_time_over_bare_round_trip"] for row in rows) / len(rows)
             for k in ("this", "baseline")}
    out = {"baseline": str(baseline), "duration_s": args.duration_s, "rounds": rows,
           "mean_step_time_over_bare_round_trip": ratio}
    RESULTS.write_text(json.dumps(out, indent=2) + "\n")
    print(f"mean step time in bare round trips: this {ratio['this']:.2f}, baseline "
          f"{ratio['baseline']:.2f} (lower is faster); {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
