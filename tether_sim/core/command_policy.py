"""What the simulator does with the commands it receives, in lock-step and in free-run.

Pure (no ROS, no clock of its own: the caller passes wall times), so the sim node keeps only
I/O and this policy is tested without processes. The in-process loop drives it too.

Lock-step, for each state step k:
    policy.expect(k)                 before waiting
    policy.offer(cmd) ...            every command that arrives (step, channel_names, values)
    policy.timed_out()               when the wait ran out (counted in `timeouts`)
    policy.decide(k) -> GateDecision the command for k through the gate, or the fallback
Every step is waited for, up to the timeout, whatever happened at the step before: a controller
that was late once is back in lock-step at the next step (a run once held one late answer's
successor for 582 steps without waiting). Whether a silent controller is dead is the loop's
question to the graph (tether_sim.core.lockstep), not the policy's. Commands for other steps
are stale and bytes that are no command are undecodable (both counted, neither answers a
step). The fallback's events are raised once at the start of a streak, and `command_resumed`
when commands come back.

Free-run: `offer` keeps the latest command, whatever step it answers; `decide_free_run(k, now)`
holds it over the next period (zero-order hold, no waiting) and applies the fallback once when
no command arrived for `timeout_s` of wall time. Each step's command age (k minus the step the
held command answers) is counted in `command_ages`; a step with no command held yet (the zero
input before the first) in `uncommanded_steps`. Age 0 or 1 is a closed loop (the answer to this
state or to the one before, as the sim does not wait); older answers mean the controller lags
and the loop is open in effect (`old_command_steps`). Step 0 is integrated before any answer
can arrive, so it is not counted as uncommanded.
"""

from __future__ import annotations

import collections
import dataclasses
from typing import Sequence

import numpy as np

from tether_base.events import Event
from tether_sim.core.command_gate import CommandGate, GateDecision

__all__ = ["CommandPolicy", "Offered"]

Offered = tuple[int, Sequence[str], Sequence[float]]  # (step, channel_names, values)


class CommandPolicy:
    def __init__(self, gate: CommandGate, lockstep: bool, timeout_s: float):
        self.gate = gate
        self.lockstep = lockstep
        self.timeout_s = float(timeout_s)
        self.stale_commands = 0  # commands for another step
        self.undecodable_commands = 0  # bytes on the command topic that are no command
        self.timeouts = 0  # lock-step waits that ran out
        self.fallback_steps = 0  # steps integrated with the fallback instead of a command
        self.answered_steps = 0  # lock-step: steps whose own command arrived (gated or not)
        # the step of the command whose input the last decision integrates (-1: none, e.g. a
        # fallback); TetherState.applied_command_step of the next state
        self.integrated_step = -1
        self._want_step = -1
        self._timed_out_step = -1
        self._command: Offered | None = None
        self._missing_streak = 0
        # free-run
        self._latest: Offered | None = None
        self._latest_new = False
        self._last_command_wall_s: float | None = None
        self._u_held: np.ndarray | None = None
        self._held_step: int | None = None  # the step the held command answers
        self.command_ages: collections.Counter[int] = collections.Counter()
        self.uncommanded_steps = 0

    # ---- arrivals ------------------------------------------------------------------------
    def offer(self, cmd: Offered | None) -> None:
        """A command arrived (None: bytes that were not a decodable command)."""
        if cmd is None:
            self.undecodable_commands += 1  # it answers no step, and extends no wait
            return
        if not self.lockstep:
            self._latest, self._latest_new = cmd, True
        elif cmd[0] == self._want_step and self._command is None:
            self._command = cmd
        else:
            self.stale_commands += 1

    def discard_pending(self) -> None:
        """Forget what arrived before the run starts (nothing is expected yet)."""
        self._command, self._latest, self._latest_new = None, None, False
        self.stale_commands = self.undecodable_commands = 0

    # ---- lock-step -----------------------------------------------------------------------
    def expect(self, step: int) -> None:
        self._want_step = int(step)
        self._command = None

    @property
    def has_command(self) -> bool:
        return self._command is not None

    def timed_out(self) -> None:
        self.timeouts += 1
        self._timed_out_step = self._want_step

    @property
    def timed_out_now(self) -> bool:
        """The wait for the expected step ran out (the loop then asks if the controller is
        still there)."""
        return self._timed_out_step == self._want_step

    def decide(self, step: int) -> GateDecision:
        """Lock-step: the input for the period after state `step`."""
        cmd = self._command
        self.integrated_step = -1
        if cmd is None:
            self.fallback_steps += 1
            decision = self.gate.missing(self.timeout_s)
            self._missing_streak += 1
            if self._missing_streak > 1 and decision.u is not None:
                decision = dataclasses.replace(decision, events=())  # reported at the start
            return decision
        self.answered_steps += 1
        resumed = self._resumed_event()
        decision = self.gate.accept(cmd[1], cmd[2])
        if not decision.from_command:
            self.fallback_steps += 1
        else:
            self.integrated_step = int(cmd[0])
        return _with_events(decision, resumed)

    # ---- free-run ------------------------------------------------------------------------
    #: a free-run step whose command answers a state more than this many steps back is stale
    MAX_FRESH_AGE_STEPS = 1

    @property
    def old_command_steps(self) -> int:
        """Free-run steps that integrated a command older than MAX_FRESH_AGE_STEPS."""
        return sum(n for age, n in self.command_ages.items() if age > self.MAX_FRESH_AGE_STEPS)

    def decide_free_run(self, step: int, now_wall_s: float,
                        started_wall_s: float) -> GateDecision:
        """Free-run: the input held over the period after state `step` (module docstring)."""
        fallback_before = self.fallback_steps
        decision = self._free_run_input(now_wall_s, started_wall_s)
        self.integrated_step = -1
        if self.fallback_steps > fallback_before:
            pass  # counted as a fallback step
        elif self._held_step is not None:  # a command's input, new or held
            self.command_ages[max(int(step) - self._held_step, 0)] += 1
            self.integrated_step = self._held_step
        elif step > 0:  # no command's input; step 0 goes before any answer can arrive
            self.uncommanded_steps += 1
        return decision

    def _free_run_input(self, now_wall_s: float, started_wall_s: float) -> GateDecision:
        if self._latest_new:
            self._latest_new = False
            resumed = self._resumed_event()
            decision = self.gate.accept(self._latest[1], self._latest[2])
            if not decision.from_command:
                self.fallback_steps += 1
            # a refused command's fallback input is held without an age
            self._held_step = int(self._latest[0]) if decision.from_command else None
            self._u_held, self._last_command_wall_s = decision.u, now_wall_s
            return _with_events(decision, resumed)
        since = (self._last_command_wall_s if self._last_command_wall_s is not None
                 else started_wall_s)
        waited = now_wall_s - since
        if waited > self.timeout_s:
            self.fallback_steps += 1
            self._missing_streak += 1
            if self._missing_streak == 1 or self._u_held is None:
                decision = self.gate.missing(waited)
                self._u_held, self._held_step = decision.u, None
                return decision
            return GateDecision(self._u_held, False)
        if self._u_held is None:  # before the first command: the gate's initial input (zero)
            self._u_held = self.gate.u_last.copy()
        return GateDecision(self._u_held, False)

    # ---- shared --------------------------------------------------------------------------
    def _resumed_event(self) -> tuple[Event, ...]:
        if not self._missing_streak:
            return ()
        n, self._missing_streak = self._missing_streak, 0
        return (Event("command_resumed", f"commands again after {n} step(s) of fallback",
                          ("fallback_steps",), (float(n),)),)


def _with_events(decision: GateDecision, first: tuple[Event, ...]) -> GateDecision:
    return dataclasses.replace(decision, events=first + decision.events) if first else decision
