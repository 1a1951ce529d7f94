"""All benchmarks in one run, so every ratio compares numbers measured together.

    make bench            (or .venv/bin/python -m bench.run_all [--quick])

Writes bench/results.json and prints a table. Nothing here is a pass/fail test.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from tether_base.dds import apply_dds_defaults
from tether_base.threads import limit_math_threads

limit_math_threads()  # as the nodes and the CLI run: one BLAS thread (before numpy loads)

from bench import (campaign_throughput, codec, hybrid_controller_step, inprocess_loop,  # noqa: E402
                   lqr_gain_update, lqr_schedule, mcap_writer, multitether_scaling,
                   platform_estimator, rclpy_pingpong, wait_set)

RESULTS = Path(__file__).with_name("results.json")


def ros_lockstep(duration_s: float | None) -> dict:
    """Retrieval scenario over ROS 2: sim + lyapunov_controller + recorder, separate processes."""
    import yaml

    from tether_sim.logs import open_log
    from tether_sim.ros_runner import run_ros

    text = Path(inprocess_loop.SCENARIO).read_text()
    if duration_s is not None:
        data = yaml.safe_load(text)
        data["run"].pop("duration_orbits", None)
        data["run"]["duration_s"] = duration_s
        text = yaml.safe_dump(data, sort_keys=False)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "retrieval.yaml"
        path.write_text(text)
        result = run_ros(path, Path(tmp) / "run", progress=False)
        if not result.ok:
            raise RuntimeError(f"ROS run failed: {result.exit_codes}")
        counts = {t: info.message_count for t, info in open_log(result.mcap_path).topics().items()}
    return {"ros_lockstep_steps": result.steps, "ros_lockstep_steps_per_s": result.steps_per_s,
            "recorded_messages": counts,
            "lost_states": result.steps + 1 - counts.get("/tether/state", 0),
            "lost_commands": result.steps + 1 - counts.get("/tether/command", 0)}


def elevator_inprocess() -> dict:
    """Nonlinear elevator model, uncontrolled 5 m/s retrieval (Modi et al. Fig. 10), in process."""
    from tether_sim.inprocess import run_inprocess
    from tether_base.scenario import load_scenario

    scenario = load_scenario("config/scenarios/elevator_retrieval_uncontrolled_5ms.yaml")
    run_inprocess(scenario, n_steps=5)  # compile
    t = time.perf_counter()
    record = run_inprocess(scenario)
    wall = time.perf_counter() - t
    orbits = scenario.run.duration_s / scenario.build_model().params.orbit.period_s
    return {"elevator_inprocess_wall_s_per_orbit": wall / orbits,
            "elevator_inprocess_integrator_steps": record.integrator_steps}


HYBRID = "config/scenarios/elevator_retrieval_hybrid_1km.yaml"


def elevator_hybrid(duration_s: float | None) -> dict:
    """Hybrid retrieval (Modi et al. Fig. 13, 1 s control period) in process, and over ROS 2 in
    both layouts of controller hybrid: `one` (sim, hybrid_controller, recorder) and `chain`
    (sim, lqr_thruster, lqr_offset, hybrid_switch, recorder), each as separate processes."""
    import yaml

    from tether_sim.inprocess import run_inprocess
    from tether_sim.ros_runner import run_ros
    from tether_base.scenario import parse_scenario

    data = yaml.safe_load(Path(HYBRID).read_text())
    if duration_s is not None:
        data["run"].pop("duration_orbits", None)
        data["run"]["duration_s"] = duration_s
    scenario = parse_scenario(yaml.safe_dump(data, sort_keys=False))
    orbits = scenario.run.duration_s / scenario.build_model().orbit_period_s
    run_inprocess(scenario, n_steps=5)  # compile
    t = time.perf_counter()
    record = run_inprocess(scenario)
    inprocess_wall = time.perf_counter() - t
    out = {"elevator_hybrid_steps": scenario.run.n_steps,
           "elevator_hybrid_switches": sum(1 for e in record.events if e["kind"] == "switch"),
           "elevator_hybrid_inprocess_wall_s_per_orbit": inprocess_wall / orbits}
    for nodes in ("one", "chain"):
        data["controller"]["params"]["nodes"] = nodes
        layout = parse_scenario(yaml.safe_dump(data, sort_keys=False))
        with tempfile.TemporaryDirectory() as tmp:
            result = run_ros(layout, Path(tmp) / "run", progress=False)
            if not result.ok:
                raise RuntimeError(f"ROS hybrid run ({nodes}) failed: {result.exit_codes}")
        out.update({f"elevator_hybrid_{nodes}_ros_wall_s_per_orbit": result.wall_time_s / orbits,
                    f"elevator_hybrid_{nodes}_ros_steps_per_s": result.steps_per_s,
                    f"elevator_hybrid_{nodes}_ros_over_inprocess":
                        result.wall_time_s / inprocess_wall})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="shorter runs (smoke test of the benchmarks)")
    args = parser.parse_args(argv)
    apply_dds_defaults()  # loopback discovery and loopback-only sockets (tether_base.dds)
    os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
    out = {"date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()), "cpus": os.cpu_count()}
    out["bare_rclpy_round_trips_per_s_before"] = rclpy_pingpong.measure(
        1000 if args.quick else 3000)
    out.update(ros_lockstep(2000.0 if args.quick else None))
    out["bare_rclpy_round_trips_per_s_after"] = rclpy_pingpong.measure(1000 if args.quick else 3000)
    out.update(inprocess_loop.run(steps_compiled=20000 if args.quick else None,
                                  steps_python=2000 if args.quick else 5000,
                                  steps_scipy=300 if args.quick else 1000))
    out.update(elevator_inprocess())
    out.update(elevator_hybrid(1150.0 if args.quick else None))
    # platform3d: full-state LQR, estimator + LQR in one node, estimator node -> LQR node, each
    # over ROS 2 against its own bare round trip (before and after), and in process
    out.update(platform_estimator.run(6000.0 if args.quick else None, 1000 if args.quick else 3000))
    # multitether: cost per spin period for N = 2..64 beside a dense KKT solve of the same step
    out.update(multitether_scaling.run(quick=args.quick))
    # campaigns: 1 and 2 workers, Dask vs the local pool, table memory, the 10,000-run Monte Carlo
    out.update(campaign_throughput.run(args.quick))
    out["lqr_gain_update_us_8x4"] = lqr_gain_update.main(
        ["--repeats", "50" if args.quick else "200"])
    out.update(lqr_schedule.run(repeats=1 if args.quick else 3,
                                duration_s=1150.0 if args.quick else None))
    # HybridLqrController.command per step, steady state, one BLAS thread (target <= 35 us)
    out.update(hybrid_controller_step.run(repeats=2 if args.quick else 5))
    out.update(codec.measure(loops=2000 if args.quick else 20000))
    out.update(wait_set.measure(1000 if args.quick else 3000))
    out.update(mcap_writer.measure(300 if args.quick else 2000))
    # the five parsers' fuzz targets, a short pass (python -m bench.fuzz is the long run)
    from bench import fuzz

    out.update(fuzz.measure(200 if args.quick else 1000))
    bare = 0.5 * (out["bare_rclpy_round_trips_per_s_before"]
                  + out["bare_rclpy_round_trips_per_s_after"])
    out["bare_rclpy_round_trips_per_s"] = bare
    # per-step time of the lock-step loop over the bare round trip (target <= 1.3)
    out["lockstep_step_time_over_bare_round_trip"] = bare / out["ros_lockstep_steps_per_s"]
    # the hybrid lock-step loop in both layouts against the bare round trip (target >= 0.5)
    for nodes in ("one", "chain"):
        out[f"hybrid_{nodes}_steps_over_bare_round_trips"] = (
            out[f"elevator_hybrid_{nodes}_ros_steps_per_s"] / bare)
    lockstep_steps_per_s = out["ros_lockstep_steps_per_s"]
    out["python_loop_over_ros_lockstep"] = out["python_loop_steps_per_s"] / lockstep_steps_per_s
    out["ros_lockstep_orbits_per_s"] = (
        lockstep_steps_per_s * out["control_period_s"] / out["orbit_period_s"])
    RESULTS.write_text(json.dumps(out, indent=2) + "\n")
    for k, v in out.items():
        print(f"{k:48s} {v:,.4g}" if isinstance(v, float) else f"{k:48s} {v}")
    print(f"written to {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
