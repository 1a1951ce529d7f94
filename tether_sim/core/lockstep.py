"""The one lock-step loop: state k out, command k in, gate it, integrate period k.

Pure: everything it touches outside the plant goes through `LoopPorts`, so the in-process run
(tether_sim.inprocess) and the sim node (tether_sim.nodes.sim_node) are two adapters of this
loop and cannot drift apart. Per step k = 0..N:

    policy.expect(k); ports.publish_state(state k)     the controller sees state k
    lock-step: ports.await_command(k)                   the answer reaches the policy
    free run:  ports.poll()                             whatever arrived is taken
    decision = policy.decide(k) (or the free-run hold)  the gate: command or fallback
    if k < N: plant.advance(decision.u)                 the final state's command is not integrated

When a lock-step wait runs out, the loop asks its ports whether the controller is still there
(`controller_gone`: over ROS 2, the graph): a controller that left ends the run, so a dead
controller costs the timeouts until the middleware notices, never a run on fallback inputs. A
controller that is there but has answered none of the run's states after SILENT_START_TIMEOUTS
timeouts and SILENT_START_S of wall time (a node left over from another run, serving it; a node
that takes the wrong topic) ends the run too, named: a paused or late controller that answered
before is waited for.
The run ends `run_complete`, or `run_aborted` for a fallback abort, a lost controller, a
model's stop (the trolley's travel limit) or a simulation error; `end_of_run` words each
reason once, and the counts (fallback steps, timeouts, stale, undecodable, clipped, rejected,
dropped commands) travel in its values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from tether_base.errors import SimulationError
from tether_base.events import Event
from tether_sim.core.command_gate import CommandGate, GateDecision
from tether_sim.core.command_policy import CommandPolicy
from tether_sim.core.end_counts import FREE_RUN_COUNTS
from tether_sim.core.plant import Plant

__all__ = ["LoopPorts", "LoopSettings", "LoopOutcome", "run_lockstep", "RUN_STARTED",
           "RUN_PROGRESS", "RUN_COMPLETE", "RUN_ABORTED"]

RUN_STARTED = "run_started"
RUN_PROGRESS = "run_progress"
RUN_COMPLETE = "run_complete"
RUN_ABORTED = "run_aborted"
# a controller in the graph is silent after this many timeouts with no answer yet, and at least
# this long (short timeouts on a loaded machine must not fail a controller that is only slow)
SILENT_START_TIMEOUTS = 3
SILENT_START_S = 3.0


class LoopPorts(Protocol):
    """What the loop needs from its surroundings (a process, or a ROS node)."""

    def publish_state(self, snap) -> None:
        """State k (and its measurement) out to the controller and the log."""

    def await_command(self, step: int) -> None:
        """Lock-step: offer the policy the answer to `step`, waiting at most its timeout."""

    def poll(self) -> None:
        """Free run or uncontrolled: offer the policy whatever has arrived, without waiting."""

    def emit(self, step: int, time_s: float, event: Event) -> None:
        """An event of the sim on /tether/events."""

    def controller_gone(self) -> str:
        """'' while the run's controller can still answer; else why it cannot (it left)."""

    def now_s(self) -> float:
        """Wall clock (monotonic, s)."""

    def sleep_until(self, wall_s: float) -> None:
        """Free run: pace to a real-time factor."""


@dataclass(frozen=True)
class LoopSettings:
    n_steps: int
    control_period_s: float
    mode: str = "lockstep"  # or free_run
    real_time_factor: float = 0.0  # free run: sim s per wall s; 0 = as fast as possible
    controlled: bool = True  # False: zero inputs, commands are not asked for
    progress_period_s: float = 0.0  # wall s between run_progress events; 0 = none
    where: str = ""  # said in run_started, e.g. "in process"
    controller: str = ""  # who answers, for the reasons: "node 'lyapunov_controller'"

    @property
    def pace_s(self) -> float:
        """Wall seconds per step in free run (0: no pacing)."""
        if self.mode == "lockstep" or self.real_time_factor <= 0:
            return 0.0
        return self.control_period_s / self.real_time_factor


@dataclass
class LoopOutcome:
    kind: str  # RUN_COMPLETE or RUN_ABORTED
    reason: str  # "", fallback_abort, controller_lost, controller_silent, model_stop,
    # simulation_error
    detail: str
    steps: int
    wall_time_s: float
    event: Event
    error: SimulationError | None = None
    counts: dict[str, float] = field(default_factory=dict)

    @property
    def aborted(self) -> bool:
        return self.kind == RUN_ABORTED


def run_lockstep(plant: Plant, gate: CommandGate, policy: CommandPolicy, settings: LoopSettings,
                 ports: LoopPorts, dropped: dict[str, int] | None = None,
                 adapter_counts: dict[str, int] | None = None) -> LoopOutcome:
    """Run the loop of the module docstring; `dropped`: the admission's counts by kind
    (commands of other runs or publishers), `adapter_counts`: the adapter's own counts by
    name (undecodable_events, commands_from_node:<node>); both read at the end."""
    total = settings.n_steps
    for ev in plant.initial_events:
        ports.emit(0, plant.t, ev)
    where = f", {settings.where}" if settings.where else ""
    ports.emit(0, plant.t, Event(RUN_STARTED, f"{total} steps of {settings.control_period_s:g} "
                                 f"s, {settings.mode}{where}", ("n_steps", "control_period_s"),
                                 (float(total), float(settings.control_period_s))))
    started = ports.now_s()
    next_progress = (started + settings.progress_period_s if settings.progress_period_s > 0
                     else math.inf)
    reason, error, lost = "", None, ""
    for k in range(total + 1):
        snap = plant.snapshot()
        if settings.pace_s:
            ports.sleep_until(started + k * settings.pace_s)
        policy.expect(k)
        ports.publish_state(snap)
        if k == total and settings.mode != "lockstep":
            ports.poll()  # free run: the final state is never integrated, nothing to decide
            break
        decision = _decide(k, gate, policy, settings, ports, started)
        for ev in decision.events:
            ports.emit(snap.step, snap.time_s, ev)
        if policy.timed_out_now:
            lost = ports.controller_gone()
            if lost:
                reason = "controller_lost"
                break
            if (policy.answered_steps == 0 and policy.timeouts >= SILENT_START_TIMEOUTS
                    and ports.now_s() - started >= SILENT_START_S):
                reason, lost = "controller_silent", _silent(k, settings, policy, dropped or {})
                break
        if k == total:
            break  # the final state's command is recorded but never integrated
        if decision.u is None:
            reason = "fallback_abort"
            break
        plant.applied_command_step = policy.integrated_step  # -1 when uncontrolled
        try:
            events = plant.advance(decision.u)
        except SimulationError as exc:
            reason, error = "simulation_error", exc
            break
        for ev in events:
            ports.emit(plant.step, ev.time_s if ev.time_s is not None else plant.t, ev)
        if plant.stopped is not None:
            reason = "model_stop"
            break
        if (k & 255) == 0 and next_progress < math.inf and ports.now_s() >= next_progress:
            next_progress = ports.now_s() + settings.progress_period_s
            ports.emit(k, snap.time_s, _progress(k, total, ports.now_s() - started, policy))
    outcome = end_of_run(plant, gate, policy, reason, ports.now_s() - started, dropped or {},
                         error, lost, adapter_counts or {})
    ports.emit(plant.step, plant.t, outcome.event)
    return outcome


def _decide(k: int, gate: CommandGate, policy: CommandPolicy, settings: LoopSettings,
            ports: LoopPorts, started_s: float) -> GateDecision:
    if not settings.controlled:
        ports.poll()  # only to notice (and report) commands nobody asked for
        return gate.accept(gate.input_names, [0.0] * len(gate.input_names))
    if settings.mode == "lockstep":
        ports.await_command(k)
        return policy.decide(k)
    ports.poll()
    return policy.decide_free_run(k, ports.now_s(), started_s)


def _progress(k: int, total: int, elapsed_s: float, policy: CommandPolicy) -> Event:
    rate = k / elapsed_s if elapsed_s > 0 else 0.0
    return Event(RUN_PROGRESS, f"step {k}/{total}",
                 ("step", "n_steps", "steps_per_s", "fallback_steps"),
                 (float(k), float(total), rate, float(policy.fallback_steps)))


def end_of_run(plant: Plant, gate: CommandGate, policy: CommandPolicy, reason: str,
               wall_s: float, dropped: dict[str, int],
               error: SimulationError | None = None, lost: str = "",
               adapter_counts: dict[str, int] | None = None) -> LoopOutcome:
    """The run's last event, worded once for every adapter."""
    steps = plant.step
    counts = {"steps": float(steps), "wall_time_s": wall_s,
              "fallback_steps": float(policy.fallback_steps),
              "timeouts": float(policy.timeouts),
              "stale_commands": float(policy.stale_commands),
              "undecodable_commands": float(policy.undecodable_commands),
              "clipped_commands": float(gate.clipped_commands),
              "rejected_commands": float(gate.rejected_commands),
              **{f"{kind}s": float(n) for kind, n in dropped.items()},
              **{name: float(n) for name, n in (adapter_counts or {}).items()},
              **({} if policy.lockstep else _free_run_counts(policy))}
    if reason == "simulation_error":
        kind, detail = RUN_ABORTED, f"simulation error: {error}"
    elif reason == "model_stop":
        kind, detail = RUN_ABORTED, f"{plant.stopped.kind} at step {steps}: {plant.stopped.detail}"
    elif reason == "controller_lost":
        kind, detail = RUN_ABORTED, (f"controller lost at step {steps}: {lost}; no command "
                                     f"after {policy.timeouts} timeout(s)")
    elif reason == "controller_silent":
        kind, detail = RUN_ABORTED, f"controller silent at step {steps}: {lost}"
    elif reason == "fallback_abort":
        kind, detail = RUN_ABORTED, f"fallback policy abort at step {steps}: no usable command"
    else:
        rate = steps / wall_s if wall_s > 0 else 0.0
        kind = RUN_COMPLETE
        detail = (f"{steps} control steps, {plant.total_steps} integrator steps, "
                  f"{wall_s:.3f} s wall ({rate:.0f} steps/s), {policy.fallback_steps} fallback "
                  f"step(s), {policy.stale_commands} stale, {gate.clipped_commands} clipped, "
                  f"{gate.rejected_commands} rejected, {sum(dropped.values())} dropped "
                  "command(s) (other runs or publishers)")
    event = Event(kind, detail, tuple(counts), tuple(counts.values()))
    return LoopOutcome(kind, reason, detail, steps, wall_s, event, error, counts)


def _silent(k: int, settings: LoopSettings, policy: CommandPolicy,
            dropped: dict[str, int]) -> str:
    who = settings.controller or "the controller"
    others = [f"{n} {kind.replace('_', ' ')}(s) dropped" for kind, n in dropped.items() if n]
    return (f"{who} is there but answered none of the first {k + 1} states of this run "
            f"({policy.timeouts} timeouts{'; ' + ', '.join(others) if others else ''}): a node "
            "left over from another run, serving it, or one that does not take this run's "
            "states?")


def _free_run_counts(policy: CommandPolicy) -> dict[str, float]:
    """How old the commands a free run integrated were (tether_sim.core.command_policy)."""
    ages = policy.command_ages
    n = sum(ages.values())
    values = (policy.uncommanded_steps, policy.old_command_steps, ages.get(0, 0),
              ages.get(1, 0), max(ages, default=0),
              sum(a * c for a, c in ages.items()) / n if n else 0.0)
    return {name: float(v) for name, v in zip(FREE_RUN_COUNTS, values, strict=True)}
