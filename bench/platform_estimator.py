"""platform3d output feedback over ROS 2 against the bare round trip, measured in one run.

    .venv/bin/python -m bench.platform_estimator [--quick]     (also part of bench.run_all)

Runs the note's transient (config/scenarios/platform_transient_*.yaml, 4,320 steps of 10 s)
as separate processes in three wirings:
    full_state        sim -> platform_lqr (on /tether/state) -> sim
    estimator_one     sim -> platform_lqr (estimator and LQR in one node, on /tether/measurement)
    estimator_chain   sim -> estimator -> platform_lqr (on /tether/estimate) -> sim
and the same scenarios in process (the Python lock-step loop), with the bare rclpy round trip
measured before and after (its mean is the reference of the ratios; DESIGN target: every
controller chain, estimators included, at >= 0.5 of it). Also the estimator's update alone.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import yaml

from tether_base.dds import apply_dds_defaults
from tether_base.threads import limit_math_threads

limit_math_threads()

from bench import rclpy_pingpong  # noqa: E402
from bench.report import print_results  # noqa: E402

LQR = "config/scenarios/platform_transient_lqr.yaml"
ESTIMATOR = "config/scenarios/platform_transient_estimator.yaml"
LAYOUTS = {"full_state": (LQR, None), "estimator_one": (ESTIMATOR, "one"),
           "estimator_chain": (ESTIMATOR, "separate")}


def _scenario_text(path: str, nodes: str | None, duration_s: float | None) -> str:
    data = yaml.safe_load(Path(path).read_text())
    if nodes is not None:
        data["controller"]["params"]["nodes"] = nodes
    if duration_s is not None:
        data["run"]["duration_s"] = duration_s
    return yaml.safe_dump(data, sort_keys=False)


def estimator_update_us(repeats: int = 2000) -> float:
    """One Kalman update (nonlinear RK4 prediction and correction), best of 3, in us."""
    import numpy as np

    from tether_base.controller import Observation
    from tether_base.scenario import load_scenario

    scenario = load_scenario(ESTIMATOR)
    model = scenario.build_model()
    controller = scenario.build_controller(model)
    x = model.equilibrium.state
    rows = [0, 1, 3, 4]
    obs = Observation(0, 0.0, x[rows], x[[6 + r for r in rows]], ("orbit_rate_rad_s",),
                      np.array([model.params.orbit_rate_rad_s]), ("l", "theta", "phi", "psi"),
                      np.zeros(4))
    est = controller.estimator
    est.estimate(obs)
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        for _ in range(repeats):
            est.estimate(obs)
        best = min(best, (time.perf_counter() - t) / repeats)
    return best * 1e6


def run(duration_s: float | None = None, round_trips: int = 3000) -> dict:
    from tether_sim.inprocess import run_inprocess
    from tether_sim.ros_runner import run_ros
    from tether_base.scenario import parse_scenario

    out = {"platform_bare_round_trips_per_s_before": rclpy_pingpong.measure(round_trips)}
    for name, (path, nodes) in LAYOUTS.items():
        text = _scenario_text(path, nodes, duration_s)
        scenario = parse_scenario(text)
        run_inprocess(scenario, n_steps=5)  # compile
        t = time.perf_counter()
        record = run_inprocess(scenario)
        wall = time.perf_counter() - t
        if name != "estimator_chain":  # the chain's in-process loop is estimator_one's
            out[f"platform_{name}_inprocess_steps_per_s"] = (len(record.states) - 1) / wall
        with tempfile.TemporaryDirectory() as tmp:
            scenario_path = Path(tmp) / "platform.yaml"
            scenario_path.write_text(text)
            result = run_ros(scenario_path, Path(tmp) / "run", progress=False)
            if not result.ok:
                raise RuntimeError(f"ROS run {name} failed: {result.problems}")
        out[f"platform_{name}_ros_steps_per_s"] = result.steps_per_s
    out["platform_bare_round_trips_per_s_after"] = rclpy_pingpong.measure(round_trips)
    bare = 0.5 * (out["platform_bare_round_trips_per_s_before"]
                  + out["platform_bare_round_trips_per_s_after"])
    out["platform_bare_round_trips_per_s"] = bare
    for name in LAYOUTS:
        out[f"platform_{name}_steps_over_bare_round_trips"] = (
            out[f"platform_{name}_ros_steps_per_s"] / bare)
    out["platform_estimator_update_us"] = estimator_update_us()
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="600 steps instead of 4,320")
    args = parser.parse_args(argv)
    apply_dds_defaults()  # loopback discovery and loopback-only sockets
    os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
    out = run(6000.0 if args.quick else None, 1000 if args.quick else 3000)
    print_results(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
