"""The lock-step loop in one process, without ROS: the batch path.

One adapter of the core loop (tether_sim.core.lockstep): publishing a state means asking the
controller for its command at once, so the command answering state k is always there when
the loop asks for it. The messages it would have published are kept as dicts with the .msg
field names, ready for the MCAP writer and for analysis.
"""

from __future__ import annotations

import contextlib
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from tether_base.controller import Observation
from tether_base.events import Event
from tether_base.model import estimate_snapshot
from tether_base.model_description import model_description
from tether_base.node.runtime import stop_signals_held
from tether_base.run_spec import RunSpec
from tether_base.wiring import SIM_NODE
from tether_msgs_py.convert import command_to_dict, event_to_dict, state_to_dict, time_to_ns
from tether_sim.core.command_gate import CommandGate
from tether_sim.core.command_policy import CommandPolicy
from tether_sim.core.lockstep import RUN_PROGRESS, LoopSettings, run_lockstep
from tether_sim.core.measurement import Sensor
from tether_sim.core.plant import build_plant

__all__ = ["RunRecord", "run_inprocess", "print_progress"]

_PROGRESS_PERIOD_S = 2.0  # wall s between progress calls


@dataclass
class RunRecord:
    """What a run published, per topic, in publication order (dicts of .msg fields)."""

    states: list[dict] = field(default_factory=list)
    commands: list[dict] = field(default_factory=list)
    measurements: list[dict] = field(default_factory=list)  # when the scenario measures
    estimates: list[dict] = field(default_factory=list)  # a controller on an estimate's
    events: list[dict] = field(default_factory=list)
    aborted: bool = False
    end_reason: str = ""  # why it aborted: fallback_abort, model_stop or simulation_error
    end_detail: str = ""  # the run_complete / run_aborted detail
    wall_time_s: float = 0.0
    integrator_steps: int = 0
    run_id: str = ""
    model_description: dict = field(default_factory=dict)  # /tether/model (ModelDescription)


class _InProcessPorts:
    """The loop's ports in one process: the controller answers inside publish_state."""

    def __init__(self, spec: RunSpec, model, controller, policy: CommandPolicy,
                 record: RunRecord, progress):
        self.model, self.controller, self.policy = model, controller, policy
        self.record, self.progress, self.run_id = record, progress, record.run_id
        self.sensor = Sensor(spec.measurement, model.coordinate_names) if spec.measurement else None
        self.on_measurement = controller is not None and controller.observes == "measurement"
        if self.on_measurement and self.sensor is None:
            raise ValueError(f"controller {controller.name} acts on measurements but the "
                             "scenario has no measurement section")

    def publish_state(self, snap) -> None:
        record = self.record
        record.states.append(state_to_dict(snap))
        seen = snap
        if self.sensor is not None:
            measured = self.sensor.measure(snap)
            record.measurements.append(state_to_dict(measured))
            if self.on_measurement:
                seen = measured
        if self.controller is None:
            return
        # numba compiles the controller's kernels on their first call, here: a stop signal
        # raised inside the compiler would be lost, so step 0 holds it
        with stop_signals_held() if snap.step == 0 else contextlib.nullcontext():
            cmd = self.controller.command(Observation.of(seen))
        estimate = self.controller.last_estimate
        if self.on_measurement and estimate is not None:
            record.estimates.append(state_to_dict(estimate_snapshot(
                estimate, snap.model, snap.input_names, snap.run_id)))
        record.commands.append(command_to_dict(snap.step, snap.time_s, self.controller.name,
                                               cmd, run_id=self.run_id))
        for ev in cmd.events:
            record.events.append(event_to_dict(snap.step, snap.time_s, ev.kind,
                                               self.controller.name, ev.detail, ev.value_names,
                                               ev.values, run_id=self.run_id))
        self.policy.offer((snap.step, cmd.channel_names, cmd.values))

    def await_command(self, step: int) -> None:
        pass  # offered by publish_state

    def poll(self) -> None:
        pass

    def controller_gone(self) -> str:
        return ""  # the controller is an object of this process: it never leaves

    def emit(self, step: int, time_s: float, event: Event) -> None:
        if event.kind == RUN_PROGRESS:  # a wall-clock fact: not part of the record
            if self.progress is not None:
                self.progress(int(event.values[0]), int(event.values[1]))
            return
        self.record.events.append(event_to_dict(step, time_s, event.kind, SIM_NODE,
                                                event.detail, event.value_names, event.values,
                                                run_id=self.run_id))

    def now_s(self) -> float:
        return time.perf_counter()

    def sleep_until(self, wall_s: float) -> None:
        pass  # in process there is no free run: every run is lock-step


def run_inprocess(spec: RunSpec, progress: Callable[[int, int], None] | None = None,
                  n_steps: int | None = None, run_id: str = "") -> RunRecord:
    """Run a spec's lock-step loop in this process; `n_steps` overrides the duration.
    run_id: stamped on every message ('' = the spec's).

    Raises:
        SimulationError: the integration failed (the loop ended the run there).
    """
    run_id = run_id or spec.run_id
    model = spec.build_model()
    plant = build_plant(spec, model, run_id=run_id)
    _warm_up(spec, model)
    controller = spec.build_controller(model)
    gate = CommandGate(model.input_names, spec.run.fallback, limits=model.input_limits(),
                       bounds=spec.run.command_bounds)
    # lock-step semantics: the command answering state k is the one integrated over period k
    policy = CommandPolicy(gate, lockstep=True, timeout_s=spec.run.command_timeout_s)
    record = RunRecord(run_id=run_id, model_description=model_description(
        model, run_id, *divmod(time_to_ns(plant.t), 1_000_000_000)))
    ports = _InProcessPorts(spec, model, controller, policy, record, progress)
    settings = LoopSettings(
        n_steps=spec.run.n_steps if n_steps is None else n_steps,
        control_period_s=spec.run.control_period_s, mode="lockstep",
        controlled=controller is not None, where="in process",
        progress_period_s=_PROGRESS_PERIOD_S if progress is not None else 0.0)
    outcome = run_lockstep(plant, gate, policy, settings, ports)
    record.aborted, record.end_reason = outcome.aborted, outcome.reason
    record.end_detail = outcome.detail
    record.wall_time_s = outcome.wall_time_s
    record.integrator_steps = plant.total_steps
    if outcome.error is not None:  # the caller's to report (a campaign case, the CLI)
        raise outcome.error
    return record


def _warm_up(spec: RunSpec, model) -> None:
    """Compile the plant's kernels on a throwaway plant, with stop signals held (a signal
    raised inside numba's compiler would be lost)."""
    with stop_signals_held(), contextlib.suppress(Exception):
        build_plant(spec, model).advance(np.zeros(len(model.input_names)))


def print_progress(k: int, total: int) -> None:
    sys.stderr.write(f"\r  step {k}/{total} ({100.0 * k / max(total, 1):5.1f} %)")
    sys.stderr.flush()
