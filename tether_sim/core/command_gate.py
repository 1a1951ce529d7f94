"""Decides which input the plant integrates next: the command, or the configured fallback.

Shared by the ROS sim node and the in-process runner, so a bad command is handled the same way
on both paths: a command with unknown or missing channels, or with a non-finite value, is never
integrated; the fallback is applied instead and an event says why.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from tether_base.errors import ParameterError

__all__ = ["FallbackPolicy", "GateDecision", "CommandGate", "GateEvent"]


class FallbackPolicy(str, enum.Enum):
    HOLD_LAST = "hold_last"  # keep integrating the last good command
    ZERO = "zero"  # all actuator channels to zero (reel stopped or zero tension, thrusters off)
    ABORT = "abort"  # end the run

    @classmethod
    def parse(cls, value: str) -> "FallbackPolicy":
        try:
            return cls(value)
        except ValueError:
            raise ParameterError("run.fallback", value, f"one of {[p.value for p in cls]}") from None


@dataclass(frozen=True)
class GateEvent:
    kind: str
    detail: str
    value_names: tuple[str, ...] = ()
    values: tuple[float, ...] = ()


@dataclass(frozen=True)
class GateDecision:
    """u to integrate (None: abort the run), whether it came from a command, and events."""

    u: np.ndarray | None
    from_command: bool
    events: tuple[GateEvent, ...] = field(default_factory=tuple)


class CommandGate:
    def __init__(self, input_names: Sequence[str], policy: FallbackPolicy | str,
                 u_initial: np.ndarray | None = None):
        self.input_names = tuple(input_names)
        self.policy = FallbackPolicy.parse(policy) if isinstance(policy, str) else policy
        self.u_last = (np.zeros(len(self.input_names)) if u_initial is None
                       else np.asarray(u_initial, float).copy())

    def _fallback(self, kind: str, detail: str, values=()) -> GateDecision:
        events = [GateEvent(kind, detail, tuple(n for n, _ in values), tuple(v for _, v in values))]
        if self.policy is FallbackPolicy.ABORT:
            events.append(GateEvent("fallback", "abort: run ends"))
            return GateDecision(None, False, tuple(events))
        if self.policy is FallbackPolicy.ZERO:
            self.u_last = np.zeros(len(self.input_names))
        events.append(GateEvent("fallback", f"{self.policy.value}: applying "
                                + ", ".join(f"{n}={v:.6g}" for n, v in zip(self.input_names, self.u_last)),
                                self.input_names, tuple(float(v) for v in self.u_last)))
        return GateDecision(self.u_last.copy(), False, tuple(events))

    def accept(self, channel_names: Sequence[str], values: Sequence[float]) -> GateDecision:
        """Map a command's named channels onto the model inputs, or fall back."""
        channel_names = list(channel_names)
        values = list(values)
        if len(channel_names) != len(values) or sorted(channel_names) != sorted(self.input_names):
            return self._fallback("bad_command", f"channels {channel_names} (with {len(values)} values) "
                                  f"do not match the model inputs {list(self.input_names)}")
        u = np.array([values[channel_names.index(name)] for name in self.input_names], float)
        bad = [(n, float(v)) for n, v in zip(self.input_names, u) if not math.isfinite(v)]
        if bad:
            return self._fallback("nonfinite_command", "non-finite command not integrated: "
                                  + ", ".join(f"{n}={v}" for n, v in bad), bad)
        self.u_last = u
        return GateDecision(u.copy(), True)

    def missing(self, waited_s: float) -> GateDecision:
        """No command arrived within the timeout."""
        return self._fallback("command_timeout", f"no command within {waited_s:.3f} s wall time",
                              [("waited_s", float(waited_s))])
