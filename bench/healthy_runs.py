"""Healthy ROS runs in a row, each checked for a count mismatch between the sim and its log.

    .venv/bin/python -m bench.healthy_runs [--runs 200] [--duration-s 150]

Each run is `tethersim run` of the retrieval scenario shortened to --duration-s (1 s steps):
sim, lyapunov_controller and recorder as separate processes in a private domain, then the
analysis of the log. A run counts as a mismatch when its outcome is not `complete` or the log
does not hold one state per step and every command the sim admitted (the outcome's
reconciliation, tether_sim.analysis.outcome). Writes bench/healthy_runs.json; exits 1 on any
mismatch. Issue 19 measured 1 such run in 17 (the recorder logged 0 of 143 commands).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "config" / "scenarios" / "retrieval.yaml"
RESULTS = Path(__file__).with_name("healthy_runs.json")


def _scenario(path: Path, duration_s: float) -> Path:
    data = yaml.safe_load(SCENARIO.read_text())
    data["run"].pop("duration_orbits", None)
    data["run"]["duration_s"] = float(duration_s)
    data.pop("expect", None)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def one_run(scenario: Path, out: Path) -> dict:
    """One `tethersim run` in this process: its exit code and the outcome of its log."""
    from tether_sim.cli import main

    with contextlib.redirect_stdout(io.StringIO()):
        code = main(["run", str(scenario), "--out", str(out), "--quiet", "--timeout", "120"])
    (folder,) = list(out.iterdir())
    metrics = json.loads((folder / "metrics.json").read_text())
    outcome = metrics.get("outcome") or {"outcome": "failed", "why": metrics.get("reason", "")}
    return {"exit": code, "outcome": outcome["outcome"], "why": outcome.get("why", ""),
            "answered_by": outcome.get("answered_by", {}),
            "states": metrics.get("metrics", {}).get("n_states"),
            "commands": metrics.get("metrics", {}).get("n_commands")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--duration-s", type=float, default=150.0)
    args = parser.parse_args(argv)
    bad, started = [], time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        scenario = _scenario(Path(tmp) / "healthy.yaml", args.duration_s)
        for i in range(args.runs):
            result = one_run(scenario, Path(tmp) / f"run{i}")
            if result["exit"] != 0 or result["outcome"] != "complete":
                bad.append({"run": i, **result})
                print(f"run {i}: {result}", file=sys.stderr)
            if (i + 1) % 10 == 0:
                print(f"{i + 1}/{args.runs} runs, {len(bad)} mismatch(es), "
                      f"{time.monotonic() - started:.0f} s", file=sys.stderr)
    summary = {"runs": args.runs, "steps_per_run": int(args.duration_s), "mismatches": len(bad),
               "failed_runs": bad, "wall_s": round(time.monotonic() - started, 1)}
    RESULTS.write_text(json.dumps(summary, indent=2) + "\n")
    print(f"{args.runs} healthy runs of {int(args.duration_s)} steps: {len(bad)} with a count "
          f"mismatch or another outcome than complete ({summary['wall_s']:.0f} s); "
          f"{RESULTS.name}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
