"""One case of a campaign, in this process: apply its values, build, run, compute its metrics.

The row it returns is flat: case_index, case_id, seed, one column per varied path, one per
metric, then status ("ok", "aborted": the run ended early, or "failed": it raised, with the
message in `error`), loop ("compiled" or "python"), wall_time_s and cpu_time_s (this
process's CPU time: below the wall time when the core was shared), log_file and log_error
(keep_logs: the log's path in the output, or why it could not be written), and the
campaign's fingerprint. A case never raises: a run's exception is its row's error, so a
campaign always completes.

Building: a case that varies only model.params, initial_state and controller.params reuses the
base scenario parsed once per process (the YAML parser costs 4-6 ms a case, a fifth of a
4-orbit compiled run); the builders validate those sections as parse_scenario does. Any other
path (run.*, measurement.*, ...) or keep_logs re-parses the case's full scenario text.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from tether_sim.core.plant import build_plant
from tether_base.errors import ScenarioError
from tether_base.scenario_yaml import dump_yaml
from tether_base.validation import field_prefix
from tether_base.registry import build_model
from tether_sim.campaign.cases import Case
from tether_sim.campaign.spec import CampaignSpec, first_case_values, scenario_data, set_path

__all__ = ["run_case", "run_cases", "case_scenario", "choose_loop", "STATUS_OK", "STATUS_FAILED",
           "STATUS_ABORTED"]

STATUS_OK, STATUS_ABORTED, STATUS_FAILED = "ok", "aborted", "failed"
_FAST_SECTIONS = ("model.params.", "initial_state.", "controller.params.")
_BASE_CACHE: dict[str, Any] = {}  # per process: base_hash -> (parsed base scenario, run mapping)


def _base(spec: CampaignSpec):
    hit = _BASE_CACHE.get(spec.base_hash)
    if hit is None:
        from tether_base.scenario import parse_scenario

        # the first case's values applied: the base alone may be incomplete (an override of
        # one gain of four, the others varied); each case then overwrites them
        data = scenario_data(spec, first_case_values(spec))
        scenario = parse_scenario(dump_yaml(data), spec.base_scenario_path)
        hit = (scenario, dict(data.get("run") or {}))
        _BASE_CACHE.clear()  # one campaign at a time per process
        _BASE_CACHE[spec.base_hash] = hit
    return hit


def case_scenario(spec: CampaignSpec, case: Case, *, full_parse: bool = False):
    """(Scenario, model) of the case (the module docstring says the two ways it is built)."""
    values = case.values
    fast = (not full_parse and not spec.keep_logs and spec.seed_path is None
            and all(k.startswith(_FAST_SECTIONS) for k in values))
    if not fast:
        from tether_base.scenario import parse_scenario

        data = scenario_data(spec, values, case.seed)
        scenario = parse_scenario(dump_yaml(data), spec.base_scenario_path)
        return scenario, scenario.build_model()
    from tether_base.scenario import parse_initial_state

    base, run_raw = _base(spec)
    mp, ip, cp = (copy.deepcopy(base.model_params), dict(base.initial_state),
                  copy.deepcopy(base.controller_params))
    for key, value in values.items():
        for prefix, target in zip(_FAST_SECTIONS, (mp, ip, cp)):
            if key.startswith(prefix):
                set_path(target, key[len(prefix):], value)
    with field_prefix("model.params"):
        model = build_model(base.model_name, mp)
    run = base.run
    if "duration_orbits" in run_raw and model.orbit_period_s != base.build_model().orbit_period_s:
        # duration in orbits of this case's orbit, as parse_scenario computes it
        run = dataclasses.replace(run, duration_s=float(run_raw["duration_orbits"])
                                  * model.orbit_period_s)
        if run.n_steps > run.max_steps:
            raise ScenarioError(f"run: {run.n_steps:,} steps exceed run.max_steps = "
                                f"{run.max_steps:,}")
    # initial_state_si is what the plant and the controller start from: it must follow ip
    initial_si = parse_initial_state(ip, model, base.model_name)
    return dataclasses.replace(base, model_params=mp, initial_state=ip,
                               initial_state_si=initial_si, controller_params=cp, run=run), model


def choose_loop(spec: CampaignSpec, scenario, model, controller, x0) -> tuple[str, str]:
    """("compiled" | "python", why). The compiled loop runs the model's equations and a law
    with a compiled kernel only: no impulses, sensors, events or non-default command policy."""
    if spec.loop == "python" or spec.keep_logs:
        return "python", "asked for" if spec.loop == "python" else "keep_logs"
    why = []
    if controller is None or controller.law_kernel is None:
        why.append("the controller has no compiled law (law_kernel)")
    if scenario.impulses:
        why.append("the scenario has impulses")
    if scenario.measurement is not None:
        why.append("the scenario has a measurement section")
    if scenario.run.fallback != "hold_last" or scenario.run.command_bounds != "clip":
        why.append("the compiled gate implements fallback hold_last and command_bounds clip only")
    if (model.next_discontinuity(x0, scenario.run.duration_s) is not None
            or math.isfinite(model.state_event_margin(x0, np.zeros(len(model.input_names))))):
        why.append(f"model {model.name} has impulsive events")
    if why and spec.loop == "compiled":
        raise ScenarioError("loop: compiled is not possible: " + "; ".join(why))
    return ("python", "; ".join(why)) if why else ("compiled", "")


def _wants_events(metrics) -> bool:
    return any(m.startswith("events_") for m in metrics)


def _execute(spec: CampaignSpec, case: Case, logs_dir: Path | None) -> tuple[dict, str, str, tuple]:
    """(metrics, status, loop, (log_file, log_error)) of one case; raises what the run raises."""
    from tether_sim.analysis.run_data import RunData
    from tether_sim.campaign.metrics import collect_metrics

    scenario, model = case_scenario(spec, case)
    controller = scenario.build_controller(model)
    plant = build_plant(scenario, model)
    loop, _ = choose_loop(spec, scenario, model, controller, plant.x)
    if loop == "compiled":
        from tether_sim.core.batch import run_compiled
        from tether_sim.campaign.batch_data import run_data_from_batch

        result = run_compiled(model, controller, plant.x, scenario.run.control_period_s,
                              scenario.run.n_steps, scenario.run.integrator)
        data = run_data_from_batch(scenario, model, controller, result,
                                   with_events=_wants_events(spec.metrics),
                                   with_energy="energy_relative_drift" in spec.metrics)
        return collect_metrics(data, scenario, model, spec.metrics), STATUS_OK, loop, ("", "")
    from tether_sim.inprocess import run_inprocess

    record = run_inprocess(scenario, run_id=f"case-{case.case_id}")
    data = RunData.from_record(record, scenario.source_yaml)
    status = STATUS_ABORTED if record.aborted else STATUS_OK
    metrics = collect_metrics(data, scenario, model, spec.metrics)
    log = _keep_log(record, scenario, logs_dir, case.case_id) if logs_dir else ("", "")
    return metrics, status, loop, log


def _keep_log(record, scenario, logs_dir: Path, case_id: str) -> tuple[str, str]:
    """(log_file relative to the output, log_error): a log that cannot be written (a full
    disk) costs its own file only, never the row; no partial file is left."""
    from tether_sim.logs import LogError
    from tether_sim.recording import write_record_log

    final = logs_dir / f"{case_id}.mcap"
    tmp = logs_dir / f".{case_id}.mcap.part"  # the writer itself writes <tmp>.part first
    try:
        logs_dir.mkdir(parents=True, exist_ok=True)
        write_record_log(record, scenario, tmp)
        tmp.replace(final)  # a log is there whole or not at all
        return f"{logs_dir.name}/{final.name}", ""
    except (OSError, LogError) as exc:
        return "", f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    finally:
        for leftover in logs_dir.glob(f".{case_id}.mcap.part*"):
            leftover.unlink(missing_ok=True)


def run_case(spec: CampaignSpec, case: Case, logs_dir: str | None = None) -> dict[str, Any]:
    """The flat result row of one case (module docstring); never raises for a run's failure."""
    started, cpu = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"case_index": case.index, "case_id": case.case_id, "seed": case.seed}
    row.update(case.values)
    error, loop, log = "", "", ("", "")
    try:
        metrics, status, loop, log = _execute(spec, case, Path(logs_dir) if logs_dir else None)
    except Exception as exc:  # noqa: BLE001 - a case's failure is data, not the campaign's end
        metrics = {m: math.nan for m in spec.metrics}
        status = STATUS_FAILED
        where = traceback.extract_tb(exc.__traceback__)[-1]
        error = (f"{type(exc).__name__}: {' '.join(str(exc).split())} "
                 f"({Path(where.filename).name}:{where.lineno})")
    row.update(metrics)
    # cpu_time_s against wall_time_s: how much of the core the run had (shared machines)
    row.update(status=status, error=error, loop=loop, wall_time_s=time.perf_counter() - started,
               cpu_time_s=time.process_time() - cpu, log_file=log[0], log_error=log[1],
               campaign_fingerprint=spec.fingerprint)
    return row


def run_cases(spec: CampaignSpec, cases: list[Case], logs_dir: str | None = None) -> list[dict]:
    """A chunk of cases in this process (the unit an executor hands a worker)."""
    return [run_case(spec, c, logs_dir) for c in cases]

