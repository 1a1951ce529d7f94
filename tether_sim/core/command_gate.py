"""Decides which input the plant integrates next: the command, or the configured fallback.

Shared by the ROS sim node and the in-process runner, so a bad command is handled the same way
on both paths: a command with unknown or missing channels, or with a non-finite value, is never
integrated; the fallback is applied instead and an event says why.

A finite command outside the model's input limits (`Model.input_limits`, the actuators'
physical range) is never integrated as it is either (`run.command_bounds`):
  * clip (default): each channel out of range is clipped to its limit and integrated;
  * reject: the whole command is refused and the fallback applies, as for a non-finite one.
The event (`command_clipped` / `command_rejected`, values: the channel's value and its limit)
is raised once at the start of a streak of out-of-range commands per channel and limit (and the
`fallback` event once per rejected streak), so a controller that saturates against a limit for
thousands of steps is reported once, not once per step.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from tether_base.errors import ParameterError
from tether_base.events import Event

__all__ = ["FallbackPolicy", "BoundsPolicy", "GateDecision", "CommandGate"]


class FallbackPolicy(str, enum.Enum):
    HOLD_LAST = "hold_last"  # keep integrating the last good command
    ZERO = "zero"  # all actuator channels to zero (reel stopped or zero tension, thrusters off)
    ABORT = "abort"  # end the run

    @classmethod
    def parse(cls, value: str) -> "FallbackPolicy":
        try:
            return cls(value)
        except ValueError:
            raise ParameterError("run.fallback", value,
                                 f"one of {[p.value for p in cls]}") from None


class BoundsPolicy(str, enum.Enum):
    CLIP = "clip"  # clip each out-of-range channel to its limit and integrate
    REJECT = "reject"  # refuse the command: the fallback applies

    @classmethod
    def parse(cls, value: str) -> "BoundsPolicy":
        try:
            return cls(value)
        except ValueError:
            raise ParameterError("run.command_bounds", value,
                                 f"one of {[p.value for p in cls]}") from None


@dataclass(frozen=True)
class GateDecision:
    """u to integrate (None: abort the run), whether it came from a command, and events."""

    u: np.ndarray | None
    from_command: bool
    events: tuple[Event, ...] = field(default_factory=tuple)


class CommandGate:
    def __init__(self, input_names: Sequence[str], policy: FallbackPolicy | str,
                 u_initial: np.ndarray | None = None,
                 limits: tuple[Sequence[float], Sequence[float]] | None = None,
                 bounds: BoundsPolicy | str = BoundsPolicy.CLIP):
        """limits: (low, high) per input (a model's `input_limits()`); None: unlimited."""
        self.input_names = tuple(input_names)
        n = len(self.input_names)
        self.policy = FallbackPolicy.parse(policy) if isinstance(policy, str) else policy
        self.bounds = BoundsPolicy.parse(bounds) if isinstance(bounds, str) else bounds
        if limits is None:
            limits = (np.full(n, -math.inf), np.full(n, math.inf))
        self.low, self.high = (np.asarray(v, float).copy() for v in limits)
        if self.low.shape != (n,) or self.high.shape != (n,) or np.any(np.isnan(self.low)) \
                or np.any(np.isnan(self.high)) or np.any(self.low > self.high):
            raise ParameterError("input_limits", (self.low.tolist(), self.high.tolist()),
                                 f"(low, high) of {n} inputs with low <= high")
        self.u_last = (np.zeros(n) if u_initial is None
                       else np.asarray(u_initial, float).copy())
        self.clipped_commands = 0  # commands integrated with some channel clipped
        self.rejected_commands = 0  # commands refused for a channel out of range
        # (channel, above its high limit?) of the streaks going on, reported at their start
        self._out_of_range: set[tuple[str, bool]] = set()

    def _fallback(self, kind: str, detail: str, values=()) -> GateDecision:
        events = [Event(kind, detail, tuple(n for n, _ in values), tuple(v for _, v in values))]
        if self.policy is FallbackPolicy.ABORT:
            events.append(Event("fallback", "abort: run ends"))
            return GateDecision(None, False, tuple(events))
        if self.policy is FallbackPolicy.ZERO:
            self.u_last = np.zeros(len(self.input_names))
        events.append(Event("fallback", f"{self.policy.value}: applying "
                                + ", ".join(f"{n}={v:.6g}"
                                            for n, v in zip(self.input_names, self.u_last)),
                                self.input_names, tuple(float(v) for v in self.u_last)))
        return GateDecision(self.u_last.copy(), False, tuple(events))

    def accept(self, channel_names: Sequence[str], values: Sequence[float]) -> GateDecision:
        """Map a command's named channels onto the model inputs, or fall back."""
        channel_names = list(channel_names)
        values = list(values)
        if len(channel_names) != len(values) or sorted(channel_names) != sorted(self.input_names):
            return self._fallback("bad_command",
                                  f"channels {channel_names} (with {len(values)} values) "
                                  f"do not match the model inputs {list(self.input_names)}")
        u = np.array([values[channel_names.index(name)] for name in self.input_names], float)
        bad = [(n, float(v)) for n, v in zip(self.input_names, u) if not math.isfinite(v)]
        if bad:
            return self._fallback("nonfinite_command", "non-finite command not integrated: "
                                  + ", ".join(f"{n}={v}" for n, v in bad), bad)
        bounded = np.minimum(np.maximum(u, self.low), self.high)
        out = [i for i in range(len(u)) if bounded[i] != u[i]]
        if not out:
            self._out_of_range.clear()
            self.u_last = u
            return GateDecision(u.copy(), True)
        sides = {i: (self.input_names[i], u[i] > bounded[i]) for i in out}  # (channel, above?)
        new = [i for i in out if sides[i] not in self._out_of_range]
        self._out_of_range = set(sides.values())
        names, values, words = [], [], []
        for i in new:
            name, limit = self.input_names[i], float(bounded[i])
            names += [name, f"{name}_limit"]
            values += [float(u[i]), limit]
            words.append(f"{name}={u[i]:.6g} {'above' if u[i] > limit else 'below'} its limit "
                         f"{limit:.6g}")
        if self.bounds is BoundsPolicy.REJECT:
            self.rejected_commands += 1
            if not new:  # the streak goes on: reported at its start
                decision = self._fallback("command_rejected", "")
                return GateDecision(decision.u, False)
            return self._fallback("command_rejected", "command outside the model's input limits "
                                  "not integrated: " + "; ".join(words) + " (reported once per "
                                  "streak)", list(zip(names, values)))
        self.clipped_commands += 1
        self.u_last = bounded
        events = () if not new else (Event(
            "command_clipped", "command outside the model's input limits clipped: "
            + "; ".join(words) + " (reported once per streak)", tuple(names), tuple(values)),)
        return GateDecision(bounded.copy(), True, events)

    def missing(self, waited_s: float) -> GateDecision:
        """No command arrived within the timeout."""
        return self._fallback("command_timeout", f"no command within {waited_s:.3f} s wall time",
                              [("waited_s", float(waited_s))])
