"""Campaign throughput: workers, executors, the table's memory, the 10,000-run Monte Carlo.

    .venv/bin/python -m bench.campaign_throughput [--quick]     (numbers measured in one run)

1. runs/s on 1 and 2 local workers for runs of about a second (the retrieval, 3 orbits, the
   Python loop: ~16,000 control steps a run), the same cases on both (a run from 9 degrees takes
   6 % longer than one from 1 degree); target: 2 workers >= 1.8 x 1 worker on 2 cores;
2. the same runs on a Dask LocalCluster of 2 workers against the local pool (target: within
   10 %), and a 1,000-run Monte Carlo of short compiled runs on both (many small tasks);
3. campaigns of 1,000 and 10,000 very short runs (22 steps): the driver's peak RSS growth and
   the table's size in memory and on disk, against one run's messages (the time histories a
   driver holding logs would keep);
4. the driver alone: rows per second it takes in (unpickle, append, Parquet parts);
5. the 10,000-run Monte Carlo of the retrieval (4 orbits each, compiled, dispersed initial
   angles and rates) on 2 local workers: target < 3 minutes.
Workers compile the numba loop once each (a few seconds): every timing starts after a warm-up
on the same executor. The executors of a comparison take turns, ROUNDS times, and the best
round of each is quoted (every round is listed): other work on a shared machine lowers rates
in bursts. cpu_over_wall (the runs' CPU time over their wall time) and the load average show it.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from tether_base.threads import limit_math_threads
from bench.report import print_results

limit_math_threads()

ROOT = Path(__file__).resolve().parents[1]
RETRIEVAL = str(ROOT / "config/scenarios/retrieval.yaml")


def _spec(body: str, out: Path):
    from tether_sim.campaign.spec import parse_campaign

    return parse_campaign(f"name: bench\nbase_scenario: {RETRIEVAL}\noutput: {out}\n" + body, None)


_CPU_SHARE: dict[str, float] = {}


def _timed(executor, spec, cases, chunk: int, label: str = "") -> float:
    """Wall seconds to run the cases on an executor already warmed up (rows discarded)."""
    from tether_sim.campaign.executors import chunked

    started = time.perf_counter()
    n, cpu, wall = 0, 0.0, 0.0
    for rows in executor.run(spec, chunked(cases, chunk), None):
        n += len(rows)
        bad = [r for r in rows if r["status"] != "ok"]
        if bad:
            raise RuntimeError(f"benchmark case failed: {bad[0]['error']}")
        cpu += sum(r["cpu_time_s"] for r in rows)
        wall += sum(r["wall_time_s"] for r in rows)
    assert n == len(cases)
    _CPU_SHARE[label] = cpu / wall  # 1: the runs had their cores to themselves
    return time.perf_counter() - started


def _warm(executor, spec, cases):
    """Every worker compiled before the clock starts: the local pool forks from this process,
    which ran a case already; each Dask worker runs one case (client.run: on every worker)."""
    from tether_sim.campaign.executors import DaskExecutor
    from tether_sim.campaign.run_case import run_cases

    if isinstance(executor, DaskExecutor):
        executor.client.run(run_cases, spec, cases[:1], None)


ROUNDS = 3  # each comparison alternates its executors this many times: the best of each


def _rounds(executors: dict, spec, chunk: int, rounds: int) -> dict:
    """{label: (best runs/s, cpu/wall of that round, every round's runs/s)}; the executors
    take turns, so a burst of other work on the machine hits them alike."""
    seen: dict[str, list] = {k: [] for k in executors}
    for _ in range(rounds):
        for label, (ex, batch) in executors.items():
            wall = _timed(ex, spec, batch, chunk, label)
            seen[label].append((len(batch) / wall, _CPU_SHARE[label]))
    return {k: (max(v)[0], max(v)[1], [round(r, 3) for r, _ in v]) for k, v in seen.items()}


def throughput(long_orbits: float, n_per_worker: int, mc_runs: int, rounds: int = ROUNDS) -> dict:
    from tether_sim.campaign.cases import expand_cases
    from tether_sim.campaign.executors import DaskExecutor, LocalExecutor, default_chunk_size
    from tether_sim.campaign.run_case import run_cases

    out = {"campaign_rounds": rounds}
    with tempfile.TemporaryDirectory() as tmp:
        spec = _spec(f"""overrides: {{run.duration_orbits: {long_orbits}}}
loop: python
parameters:
  - {{path: initial_state.theta_deg, kind: grid, start: 1.0, stop: 9.0, num: {2 * n_per_worker}}}
metrics: [max_tension_N, max_abs_theta_deg, time_to_target_orbits]
""", Path(tmp))
        cases = expand_cases(spec)
        mc = _spec(_mc_body(mc_runs), Path(tmp) / "mc")
        mc_cases = expand_cases(mc)
        run_cases(spec, cases[:1])  # compiled here: the forked pool workers inherit it
        run_cases(mc, mc_cases[:1])
        one, two = LocalExecutor(1), LocalExecutor(2)
        dask = None
        try:
            # the pools fork their workers now, before the Dask client starts threads here
            _timed(one, spec, cases[:1], 1)
            _timed(two, spec, cases[:2], 1)
            dask = DaskExecutor(2)
            _warm(dask, mc, mc_cases)
            _warm(dask, spec, cases)
            # the same cases on every executor: their lengths differ with the initial angle
            long = _rounds({"local_1": (one, cases), "local_2": (two, cases),
                            "dask_2": (dask, cases)}, spec, 1, rounds)
            short = _rounds({"local_2": (two, mc_cases), "dask_2": (dask, mc_cases)}, mc,
                            default_chunk_size(len(mc_cases), 2), rounds)
        finally:
            for ex in (one, two, dask):
                if ex is not None:
                    ex.close()
    for prefix, result in (("long", long), ("short", short)):
        for label, (best, share, every) in result.items():
            out[f"campaign_{prefix}_{label}_runs_per_s"] = best
            out[f"campaign_{prefix}_{label}_cpu_over_wall"] = share
            out[f"campaign_{prefix}_{label}_rounds_runs_per_s"] = every
    out["campaign_long_run_s"] = 1.0 / out["campaign_long_local_1_runs_per_s"]
    out["campaign_long_2_over_1_worker"] = (out["campaign_long_local_2_runs_per_s"]
                                            / out["campaign_long_local_1_runs_per_s"])
    out["campaign_long_dask_over_local"] = (out["campaign_long_dask_2_runs_per_s"]
                                            / out["campaign_long_local_2_runs_per_s"])
    out["campaign_short_dask_over_local"] = (out["campaign_short_dask_2_runs_per_s"]
                                             / out["campaign_short_local_2_runs_per_s"])
    return out


def _mc_body(samples: int) -> str:
    return f"""parameters:
  - {{path: initial_state.theta_deg, kind: random, distribution: normal,
      params: {{mean: 5.0, std: 1.0}}}}
  - {{path: initial_state.phi_deg, kind: random, distribution: normal,
      params: {{mean: 5.0, std: 1.0}}}}
  - {{path: initial_state.theta_dot_deg_s, kind: random, distribution: normal,
      params: {{mean: 0.0, std: 0.005}}}}
  - {{path: initial_state.phi_dot_deg_s, kind: random, distribution: normal,
      params: {{mean: 0.0, std: 0.005}}}}
samples: {samples}
seed: 7
metrics: [max_tension_N, settling_time_orbits, time_to_target_orbits, max_abs_theta_deg,
          final_max_abs_angle_deg]
executor: {{kind: local, workers: 2}}
"""


class _PeakRss:
    """This process's resident memory, sampled every 20 ms in a thread: its peak."""

    def __enter__(self):
        import threading

        import psutil

        self._proc = psutil.Process()
        self.start_mb = self.peak_mb = self._proc.memory_info().rss / 2**20
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()
        return self

    def _sample(self):
        while not self._stop.wait(0.02):
            self.peak_mb = max(self.peak_mb, self._proc.memory_info().rss / 2**20)

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()


def table_memory(n_runs: int) -> dict:
    """Campaigns of n_runs / 10 and n_runs 22-step runs through run_campaign (parts,
    consolidation): the driver's peak memory growth for each, against the table's size."""
    import pickle

    import pandas  # noqa: F401 - loaded before measuring: its import is not the table
    import pyarrow.parquet  # noqa: F401

    from tether_sim.campaign.runner import run_campaign
    from tether_sim.inprocess import run_inprocess

    out = {}
    for n in (n_runs // 10, n_runs):
        with tempfile.TemporaryDirectory() as tmp:
            spec = _spec(f"""overrides: {{run.duration_orbits: 0.004}}
parameters:
  - {{path: initial_state.theta_deg, kind: random, distribution: normal,
      params: {{mean: 5.0, std: 1.0}}}}
  - {{path: model.params.subsatellite_mass_kg, kind: random, distribution: normal,
      params: {{mean: 500.0, std: 25.0}}}}
samples: {n}
metrics: [max_tension_N, max_abs_theta_deg, final_length_m, time_to_target_orbits, events_slack]
""", Path(tmp) / "mem")
            with _PeakRss() as rss:
                started = time.perf_counter()
                outcome = run_campaign(spec, executor="local", workers=2, progress=False)
                wall = time.perf_counter() - started
            table = outcome.table
            key = f"campaign_memory_{n}"
            out[f"{key}_wall_s"] = wall
            out[f"{key}_driver_peak_rss_growth_mb"] = rss.peak_mb - rss.start_mb
            out[f"{key}_table_mb"] = table.memory_usage(deep=True).sum() / 2**20
            out[f"{key}_output_on_disk_mb"] = sum(
                f.stat().st_size for f in (Path(tmp) / "mem").rglob("*") if f.is_file()) / 2**20
            del outcome, table
    out["campaign_memory_table_bytes_per_row"] = (
        out[f"campaign_memory_{n_runs}_table_mb"] * 2**20 / n_runs)
    # what keeping the runs' time histories would cost, for scale: the RunRecord (every
    # published message) of one run of the Monte Carlo below, 4 orbits of the retrieval
    from tether_base.scenario import load_scenario

    record = run_inprocess(load_scenario(RETRIEVAL))
    out["campaign_memory_one_4_orbit_record_mb"] = len(pickle.dumps(record)) / 2**20
    return out


def driver_rate(n_rows: int = 100_000, chunk: int = 50) -> dict:
    """The driver's side of a campaign alone: unpickle a chunk's rows (what a worker sends)
    and append them to the store (Parquet parts every 2 s), with no runs at all."""
    import pickle

    from tether_sim.campaign.results import ResultsStore

    row = {"case_index": 0, "case_id": "0123456789abcdef", "seed": 1 << 60,
           "initial_state.theta_deg": 5.1, "model.params.subsatellite_mass_kg": 501.2,
           "max_tension_N": 273.2, "max_abs_theta_deg": 32.1, "final_length_m": 1001.0,
           "time_to_target_orbits": 1.32, "events_slack": 0, "status": "ok", "error": "",
           "loop": "compiled", "wall_time_s": 0.02, "cpu_time_s": 0.02}
    blobs = [pickle.dumps([dict(row, case_index=i * chunk + j) for j in range(chunk)])
             for i in range(n_rows // chunk)]
    with tempfile.TemporaryDirectory() as tmp:
        store = ResultsStore(Path(tmp))
        store.prepare("", False)
        started = time.perf_counter()
        for blob in blobs:
            store.add(pickle.loads(blob))
        store.flush()
        wall = time.perf_counter() - started
    return {"campaign_driver_rows_per_s": n_rows / wall}


def monte_carlo(samples: int) -> dict:
    from tether_sim.campaign.runner import run_campaign

    with tempfile.TemporaryDirectory() as tmp:
        spec = _spec(_mc_body(samples), Path(tmp) / "mc")
        started = time.perf_counter()
        outcome = run_campaign(spec, executor="local", workers=2, progress=False)
        wall = time.perf_counter() - started
        t = outcome.table
    return {"campaign_mc_runs": samples, "campaign_mc_wall_s": wall,
            "campaign_mc_runs_per_s": samples / wall,
            "campaign_mc_orbits_per_s": 4.0 * samples / wall,
            "campaign_mc_failed": int((t["status"] != "ok").sum()),
            "campaign_mc_compiled_fraction": float((t["loop"] == "compiled").mean()),
            "campaign_mc_run_s_median": float(t["wall_time_s"].median()),
            # below 1: the workers shared their cores with other processes
            "campaign_mc_cpu_over_wall": float(t["cpu_time_s"].sum() / t["wall_time_s"].sum())}


def run(quick: bool = False) -> dict:
    out = {"campaign_load_average_start": os.getloadavg()[0], "campaign_cpus": os.cpu_count()}
    out.update(throughput(1.0 if quick else 3.0, 3 if quick else 6, 200 if quick else 1000,
                          1 if quick else ROUNDS))
    out.update(table_memory(1000 if quick else 10_000))
    out.update(driver_rate(20_000 if quick else 100_000))
    out.update(monte_carlo(1000 if quick else 10_000))
    out["campaign_load_average_end"] = os.getloadavg()[0]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer and shorter runs")
    args = parser.parse_args(argv)
    out = run(args.quick)
    print_results(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
