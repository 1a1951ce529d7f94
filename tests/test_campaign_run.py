"""Campaigns run: the same table on the local pool and on Dask, failed runs kept, a killed
worker loses nothing that completed and --resume finishes, the compiled path's metrics equal
the Python loop's."""

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from tether_sim.core.plant import build_plant
from tether_sim.campaign.cases import expand_cases
from tether_sim.campaign.run_case import run_case
from tether_sim.campaign.runner import run_campaign
from tether_sim.campaign.spec import parse_campaign

ROOT = Path(__file__).resolve().parents[1]
RETRIEVAL = str(ROOT / "config/scenarios/retrieval.yaml")
# 0.004 orbit of the retrieval: 22 control steps of 1 s, a few milliseconds per run
SHORT = "overrides: {run.duration_orbits: 0.004}\n"
GRID_200 = f"""
name: grid200
base_scenario: {RETRIEVAL}
{SHORT}parameters:
  - {{path: initial_state.theta_deg, kind: grid, start: 0.0, stop: 9.5, num: 20}}
  - {{path: model.params.subsatellite_mass_kg, kind: grid, start: 300.0, stop: 750.0, num: 10}}
metrics: [max_tension_N, max_abs_theta_deg, final_length_m, ise_theta_rad2, events_slack]
"""


def _spec(text, out):
    return parse_campaign(text + f"output: {out}\n", None)


def _table(out):
    return pd.read_parquet(Path(out) / "results.parquet").drop(
        columns=["wall_time_s", "cpu_time_s"])


def test_a_200_run_grid_gives_the_same_table_on_the_local_pool_and_on_dask(tmp_path):
    spec = _spec(GRID_200, tmp_path / "a")
    run_case(spec, expand_cases(spec)[0])  # compile here: the pool's forked workers inherit it
    local = run_campaign(spec, executor="local", workers=2, progress=False)
    dask = run_campaign(spec, executor="dask", workers=2, out=tmp_path / "b", progress=False)
    assert local.n_cases == dask.n_cases == 200 and local.n_failed == dask.n_failed == 0
    a, b = _table(tmp_path / "a"), _table(tmp_path / "b")
    assert len(a) == 200 and list(a["case_index"]) == list(range(200))
    pd.testing.assert_frame_equal(a, b)
    assert set(a["loop"]) == {"compiled"} and set(a["status"]) == {"ok"}
    assert (tmp_path / "a" / "results.csv").is_file()
    # and the inputs reached the runs: the heavier subsatellite needs the larger tension
    by_mass = a.groupby("model.params.subsatellite_mass_kg")["max_tension_N"].max()
    assert by_mass.is_monotonic_increasing and by_mass.iloc[-1] > 2 * by_mass.iloc[0]
    # a rerun with --resume has nothing left to do
    again = run_campaign(spec, executor="local", workers=2, resume=True, progress=False)
    assert again.n_run == 0 and again.n_skipped == 200


def test_the_output_of_an_earlier_run_is_not_overwritten_without_resume(tmp_path):
    from tether_base.errors import ScenarioError

    text = GRID_200.replace("num: 20", "num: 1").replace("num: 10", "num: 2")
    spec = _spec(text, tmp_path)
    run_campaign(spec, executor="local", workers=1, progress=False)
    with pytest.raises(ScenarioError, match="--resume"):
        run_campaign(spec, executor="local", workers=1, progress=False)


def test_a_run_that_raises_is_recorded_as_failed_and_the_campaign_completes(tmp_path):
    text = f"""
name: failing
base_scenario: {RETRIEVAL}
overrides: {{run.duration_orbits: 0.004, run.integrator.max_step_s: 0.01}}
parameters:
  - {{path: run.integrator.max_steps_per_period, kind: list, values: [100000, 1, 100000]}}
  - {{path: model.params.subsatellite_mass_kg, kind: list, values: [500.0, -1.0]}}
metrics: [max_tension_N]
"""
    from tether_base.errors import ScenarioError

    # a value outside the model's bound is refused before any case runs (issue 20), naming it
    with pytest.raises(ScenarioError,
                       match=r"subsatellite_mass_kg = -1.0 .* \[0.001, 100000\] kg"):
        _spec(text, tmp_path)
    spec = _spec(text.replace("values: [500.0, -1.0]", "values: [500.0, 600.0]"), tmp_path)
    outcome = run_campaign(spec, executor="local", workers=2, progress=False)
    t = pd.read_parquet(tmp_path / "results.parquet")
    assert outcome.n_cases == len(t) == 6
    status = dict(zip(zip(t["run.integrator.max_steps_per_period"],
                          t["model.params.subsatellite_mass_kg"]), zip(t["status"], t["error"])))
    assert status[(100000, 500.0)] == ("ok", "") and status[(100000, 600.0)] == ("ok", "")
    # an integration that fails during the run (one integrator step of <= 0.01 s per 1 s period)
    for mass in (500.0, 600.0):
        assert status[(1, mass)][0] == "failed" and "SimulationError" in status[(1, mass)][1]
    assert t.loc[t["status"] == "failed", "max_tension_N"].isna().all()


def _children(pid):
    import psutil

    return psutil.Process(pid).children(recursive=True)


def test_a_killed_worker_loses_no_completed_result_and_resume_finishes(tmp_path):
    """The local pool: one of two workers is SIGKILLed mid-campaign; the driver keeps every
    row that completed, exits 1 naming --resume, and the rerun runs only what is missing."""
    out = tmp_path / "out"
    campaign = tmp_path / "kill.yaml"
    # 400 runs of 0.2 orbit (1,064 steps, ~20 ms each): several seconds on two workers after
    # the first rows land (the first part waits for the numba compile), so the kill lands
    # mid-campaign (at 0.05 orbit the campaign could end before it)
    campaign.write_text(GRID_200.replace("0.004", "0.2").replace("num: 10", "num: 20")
                        + f"output: {out}\nexecutor: {{kind: local, workers: 2, chunk_size: 5}}\n")
    cmd = [sys.executable, "-m", "tether_sim.campaign.cli", str(campaign), "--quiet"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        deadline = time.monotonic() + 120
        parts = out / "parts"
        while time.monotonic() < deadline and not (parts.is_dir() and any(parts.glob("part-*"))):
            time.sleep(0.05)
        assert any(parts.glob("part-*")), "no rows were written"
        workers = [c for c in _children(proc.pid) if "python" in c.name()]
        assert workers, "no worker processes"
        os.kill(workers[0].pid, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, stderr
    assert "--resume" in stderr
    from tether_sim.campaign.results import read_parts

    before = read_parts(out / "parts")
    assert 0 < len(before) < 400
    again = subprocess.run(cmd + ["--resume"], cwd=ROOT, capture_output=True, text=True,
                           timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"{len(before)} done before" in again.stdout
    final = pd.read_parquet(out / "results.parquet")
    assert len(final) == 400 and final["case_id"].is_unique and set(final["status"]) == {"ok"}
    # the rows kept from the first session are the ones in the final table, unchanged
    merged = before.merge(final, on="case_id", suffixes=("_before", ""))
    assert len(merged) == len(before)
    np.testing.assert_array_equal(merged["max_tension_N_before"], merged["max_tension_N"])


def test_compiled_and_python_loops_give_the_same_metrics():
    """One definition of each metric: the compiled run's arrays go through the same
    compute_metrics as the Python loop's messages."""
    from tether_sim.analysis.metrics import compute_metrics
    from tether_sim.analysis.run_data import RunData
    from tether_sim.campaign.batch_data import run_data_from_batch, slack_margins, state_arrays
    from tether_sim.campaign.metrics import abel_cost_integrals
    from tether_sim.core.batch import run_compiled
    from tether_sim.inprocess import run_inprocess
    from tether_base.scenario import parse_scenario

    data = yaml.safe_load(Path(RETRIEVAL).read_text())
    data["run"]["duration_orbits"] = 0.12  # 639 steps
    data["model"]["params"]["tension_max_N"] = 260.0  # clipped commands and slack-free run
    scenario = parse_scenario(yaml.safe_dump(data))
    model = scenario.build_model()
    controller = scenario.build_controller(model)
    x0 = build_plant(scenario, model).x
    record = run_inprocess(scenario)
    python = RunData.from_record(record, scenario.source_yaml)
    batch = run_compiled(model, controller, x0, scenario.run.control_period_s, scenario.run.n_steps,
                         scenario.run.integrator)
    compiled = run_data_from_batch(scenario, model, controller, batch)
    mp, mc = compute_metrics(python, scenario), compute_metrics(compiled, scenario)
    mp.update(abel_cost_integrals(python, scenario, model))
    mc.update(abel_cost_integrals(compiled, scenario, model))
    # the controller's own event (manoeuvre_complete) is not rebuilt from the arrays
    skip = {"run_id", "controllers", "events", "events_manoeuvre_complete"}
    numeric = [k for k, v in mp.items() if isinstance(v, (int, float)) and k not in skip]
    assert {"max_tension_N", "time_to_target_s", "ise_tension_nondim",
            "energy_relative_drift"} <= set(numeric)
    for key in numeric:
        a, b = mp[key], mc.get(key)
        assert b is not None, key
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12, abs=1e-12), key
    # the compiled tables per model equal the model's own snapshot and slack margin, state by state
    fast = state_arrays(model, batch.states, batch.applied_inputs)
    slow = state_arrays(model, batch.states, batch.applied_inputs, generic=True)
    for f, s in zip(fast, slow):
        np.testing.assert_array_equal(f, s)
    np.testing.assert_array_equal(slack_margins(model, batch.states, batch.applied_inputs),
                                  slack_margins(model, batch.states, batch.applied_inputs,
                                                generic=True))


def test_slack_events_of_the_compiled_path_match_the_plant():
    """A retrieval that goes slack (commanded tension clipped at zero, from about 2.1 orbits:
    one of retrieval_montecarlo's dispersed cases): the Plant's slack/taut events, rebuilt from
    the compiled arrays, equal the Python loop's."""
    text = f"""
name: slack
base_scenario: {RETRIEVAL}
overrides: {{run.duration_orbits: 2.2, initial_state.phi_deg: 5.204486,
            initial_state.theta_dot_deg_s: 0.012653, initial_state.phi_dot_deg_s: -0.008793,
            model.params.subsatellite_mass_kg: 470.936326}}
parameters:
  - {{path: initial_state.theta_deg, kind: list, values: [4.090872]}}
metrics: [events_slack, events_taut, min_tension_N]
"""
    rows = {}
    for loop in ("compiled", "python"):
        spec = parse_campaign(text + f"output: /tmp/unused\nloop: {loop}\n", None)
        rows[loop] = run_case(spec, expand_cases(spec)[0])
    a, b = rows["compiled"], rows["python"]
    assert a["loop"] == "compiled" and b["loop"] == "python"
    assert (a["events_slack"], a["events_taut"]) == (b["events_slack"], b["events_taut"])
    assert b["events_slack"] > 0


def test_keep_logs_writes_each_runs_log_and_optimize_resumes_from_the_table(tmp_path):
    from tether_sim.analysis.metrics import compute_metrics
    from tether_sim.analysis.run_data import RunData

    text = f"""
name: logs
base_scenario: {RETRIEVAL}
{SHORT}parameters:
  - {{path: initial_state.theta_deg, kind: list, values: [2.0, 4.0]}}
metrics: [max_tension_N, max_abs_theta_deg]
keep_logs: true
"""
    spec = _spec(text, tmp_path / "logs")
    run_campaign(spec, executor="local", workers=1, progress=False)
    t = pd.read_parquet(tmp_path / "logs" / "results.parquet")
    assert set(t["loop"]) == {"python"}
    for _, row in t.iterrows():
        data = RunData.from_log(tmp_path / "logs" / "logs" / f"{row['case_id']}.mcap")
        assert compute_metrics(data)["max_abs_theta_deg"] == row["max_abs_theta_deg"]
    opt = f"""
name: tune
kind: optimize
base_scenario: {RETRIEVAL}
overrides: {{run.duration_orbits: 0.05, controller.params.k2: 0.0002, controller.params.k4: 1.8659}}
optimize:
  variables:
    - {{path: controller.params.k1, initial: 0.93, lower: 0.0}}
    - {{path: controller.params.k3, initial: 2.85, lower: 0.0}}
  cost:
    - {{metric: ise_length_nondim, weight: 1.0}}
    - {{metric: ise_tension_nondim, weight: 0.01}}
  max_evaluations: 12
metrics: [ise_length_nondim, ise_tension_nondim]
"""
    spec = _spec(opt, tmp_path / "opt")
    first = run_campaign(spec, progress=False)
    import json

    report = json.loads((tmp_path / "opt" / "optimum.json").read_text())
    assert first.n_run == report["evaluations"] <= 13
    assert report["best_cost"] < report["initial_cost"]
    again = run_campaign(spec, resume=True, progress=False)
    assert again.n_run == 0  # every evaluation replayed from the table
    optimum = json.loads((tmp_path / "opt" / "optimum.json").read_text())
    assert optimum["best_values"] == report["best_values"]


def test_a_killed_dask_worker_is_replaced_and_the_campaign_completes(tmp_path):
    """Dask: a worker SIGKILLed mid-campaign (after 40 of 160 rows) is restarted by its nanny,
    its tasks rerun on the workers left, and every case is in the table once."""
    from tether_sim.campaign.executors import DaskExecutor
    from tether_sim.campaign.results import ResultsStore

    spec = _spec(GRID_200.replace("0.004", "0.05").replace("num: 10", "num: 8")
                 + "executor: {kind: dask, workers: 2, chunk_size: 4}\n", tmp_path)
    state = {"rows": 0, "killed_at": None, "pids": []}
    real_init, real_add = DaskExecutor.__init__, ResultsStore.add

    def init(self, *args, **kwargs):
        real_init(self, *args, **kwargs)
        state["pids"] = list(self.client.run(os.getpid).values())

    def add(self, rows):
        rows = list(rows)
        state["rows"] += len(rows)
        if state["killed_at"] is None and state["rows"] >= 40:
            os.kill(state["pids"][0], signal.SIGKILL)
            state["killed_at"] = state["rows"]
        real_add(self, rows)

    DaskExecutor.__init__, ResultsStore.add = init, add
    try:
        outcome = run_campaign(spec, progress=False)
    finally:
        DaskExecutor.__init__, ResultsStore.add = real_init, real_add
    assert state["killed_at"] is not None and state["killed_at"] < 160
    t = pd.read_parquet(tmp_path / "results.parquet")
    assert outcome.n_cases == len(t) == 160 and t["case_id"].is_unique
    assert set(t["status"]) == {"ok"}


def test_the_fast_path_starts_each_case_from_its_own_initial_state(tmp_path):
    """The fast path replaced initial_state but kept the base scenario's initial_state_si,
    which the plant starts from: every case of retrieval_montecarlo started at theta = 5 deg
    whatever it drew (found in issue 20's review). Each case's x0 is now its own values, as
    the full parse gives them."""
    from tether_sim.campaign.run_case import case_scenario

    text = f"""
name: starts
base_scenario: {RETRIEVAL}
{SHORT}parameters:
  - {{path: initial_state.theta_deg, kind: list, values: [0.0, 3.0, 9.0]}}
  - {{path: initial_state.phi_dot_deg_s, kind: list, values: [0.0, 0.01]}}
metrics: [max_abs_theta_deg]
"""
    spec = _spec(text, tmp_path)
    for case in expand_cases(spec):
        fast, model = case_scenario(spec, case)
        full, _ = case_scenario(spec, case, full_parse=True)
        assert fast.initial_state_si == full.initial_state_si
        x0 = build_plant(fast, model).x
        assert x0[0] == pytest.approx(math.radians(case.values["initial_state.theta_deg"]),
                                      abs=1e-15)  # state 0 is theta (dumbbell3d coordinates)
        assert x0[4] == pytest.approx(math.radians(case.values["initial_state.phi_dot_deg_s"]),
                                      abs=1e-18)  # state 4 is phi_dot
    table = run_campaign(spec, executor="local", workers=1, progress=False).table
    by_theta = table.groupby("initial_state.theta_deg")["max_abs_theta_deg"].min()
    assert by_theta[9.0] >= 9.0 - 1e-9 and by_theta[0.0] < 1.0  # the runs started there
