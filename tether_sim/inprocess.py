"""The lock-step loop in one process, without ROS: the batch path.

It runs exactly the sequence the ROS nodes run (state k -> controller -> command k -> gate ->
integrate one period), with the same pure components, so both paths give the same numbers.
The messages it would have published are kept as dicts with the .msg field names, ready for
the MCAP writer and for analysis.
"""

from __future__ import annotations

import contextlib
import sys
import time
from dataclasses import dataclass, field
from typing import Callable


from tether_base.controller import Observation
from tether_base.model import estimate_snapshot
from tether_base.node_runtime import stop_signals_held
from tether_base.run_identity import new_run_id
from tether_base.wiring import SIM_NODE
from tether_sim.core.command_gate import CommandGate
from tether_sim.core.command_policy import CommandPolicy
from tether_sim.core.measurement import Sensor
from tether_sim.scenario import Scenario
from tether_msgs_py.convert import command_to_dict, event_to_dict, state_to_dict

__all__ = ["RunRecord", "run_inprocess"]


@dataclass
class RunRecord:
    """What a run published, per topic, in publication order (dicts of .msg fields)."""

    states: list[dict] = field(default_factory=list)
    commands: list[dict] = field(default_factory=list)
    measurements: list[dict] = field(default_factory=list)  # when the scenario measures
    estimates: list[dict] = field(default_factory=list)  # a controller on an estimate's
    events: list[dict] = field(default_factory=list)
    aborted: bool = False
    wall_time_s: float = 0.0
    integrator_steps: int = 0
    run_id: str = ""


def run_inprocess(scenario: Scenario, progress: Callable[[int, int], None] | None = None,
                  n_steps: int | None = None, run_id: str = "") -> RunRecord:
    """Run a scenario's lock-step loop in this process; `n_steps` overrides the duration.
    run_id: stamped on every message as over ROS 2 ('' = a new random one)."""
    run_id = run_id or new_run_id()
    model = scenario.build_model()
    plant = scenario.build_plant(model, run_id=run_id)
    controller = scenario.build_controller(model)
    gate = CommandGate(model.input_names, scenario.run.fallback, limits=model.input_limits(),
                       bounds=scenario.run.command_bounds)
    # lock-step semantics: the command answering state k is the one integrated over period k
    policy = CommandPolicy(gate, lockstep=True, timeout_s=scenario.run.command_timeout_s)
    total = scenario.run.n_steps if n_steps is None else n_steps
    record = RunRecord(run_id=run_id)
    # output feedback: the controller is handed the sim's measurement, as over ROS 2
    sensor = Sensor(scenario.measurement, model.coordinate_names) if scenario.measurement else None
    on_measurement = getattr(controller, "observes", "state") == "measurement"
    if on_measurement and sensor is None:
        raise ValueError(f"controller {controller.name} acts on measurements but the scenario "
                         "has no measurement section")
    started = time.perf_counter()

    def sim_event(step, t, kind, detail, names=(), values=()):
        record.events.append(event_to_dict(step, t, kind, SIM_NODE, detail, names, values,
                                           run_id=run_id))

    for ev in plant.initial_events:
        sim_event(0, ev.time_s, ev.kind, ev.detail, ev.value_names, ev.values)
    sim_event(0, plant.t, "run_started", f"{total} steps of {scenario.run.control_period_s:g} s, "
              "in process", ("n_steps", "control_period_s"),
              (float(total), float(scenario.run.control_period_s)))
    for k in range(total + 1):
        # numba compiles the controller's and the plant's kernels on their first call, here:
        # a stop signal raised inside the compiler would be lost, so step 0 holds it
        with stop_signals_held() if k == 0 else contextlib.nullcontext():
            snap = plant.snapshot()
            record.states.append(state_to_dict(snap))
            seen = snap
            if sensor is not None:
                measured = sensor.measure(snap)
                record.measurements.append(state_to_dict(measured))
                if on_measurement:
                    seen = measured
            if controller is None:
                decision = gate.accept(model.input_names, [0.0] * len(model.input_names))  # uncontrolled
            else:
                cmd = controller.command(Observation.of(seen))
                estimate = getattr(controller, "last_estimate", None)
                if on_measurement and estimate is not None:
                    record.estimates.append(state_to_dict(estimate_snapshot(
                        estimate, snap.model, snap.input_names, snap.run_id)))
                record.commands.append(command_to_dict(snap.step, snap.time_s, controller.name, cmd,
                                                       run_id=run_id))
                for kind, detail, *values in cmd.events:
                    record.events.append(event_to_dict(snap.step, snap.time_s, kind, controller.name,
                                                       detail, *values, run_id=run_id))
                policy.expect(snap.step)
                policy.offer((snap.step, cmd.channel_names, cmd.values))
                decision = policy.decide(snap.step)
            for ev in decision.events:
                sim_event(snap.step, snap.time_s, ev.kind, ev.detail, ev.value_names, ev.values)
            if k == total:
                break  # the final state's command is recorded but never integrated
            if decision.u is None:
                record.aborted = True
                break
            for ev in plant.advance(decision.u):
                sim_event(plant.step, ev.time_s, ev.kind, ev.detail, ev.value_names, ev.values)
            if plant.stopped is not None:  # the model ended the run (e.g. the trolley's travel limit)
                record.aborted = True
                break
            if progress is not None and (k % 2000 == 0):
                progress(k, total)
    record.wall_time_s = time.perf_counter() - started
    record.integrator_steps = plant.total_steps
    stop = f"{plant.stopped.kind}: {plant.stopped.detail}; " if plant.stopped is not None else ""
    sim_event(plant.step, plant.t, "run_complete" if not record.aborted else "run_aborted",
              f"{stop}{plant.step} control steps, {record.integrator_steps} integrator steps, "
              f"{record.wall_time_s:.3f} s wall", ("steps", "wall_time_s"),
              (float(plant.step), record.wall_time_s))
    return record


def print_progress(k: int, total: int) -> None:
    sys.stderr.write(f"\r  step {k}/{total} ({100.0 * k / max(total, 1):5.1f} %)")
    sys.stderr.flush()
