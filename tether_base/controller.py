"""What a controller sees and returns, independent of ROS (nodes turn them into messages).

A controller is any object with
    name: str                       the `controller` field of its commands
    channel_names: tuple[str, ...]  the actuator channels it commands (the model's input names)
    command(observation) -> Command
where the Observation carries what a TetherState message carries for a controller: the step,
the sim time, q and q_dot in the model's coordinate order, and the model's named outputs
(`observation.output("orbit_rate_rad_s")`). Laws written as functions of (q, q_dot, orbit
rate, time) subclass `StateFeedback` and implement `command_at`. The same object answers states in the in-process
loop and in a node, so both paths give the same commands.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Sequence

import numpy as np

__all__ = ["Command", "Observation", "Controller", "StateFeedback", "ORBIT_RATE_OUTPUT"]

ORBIT_RATE_OUTPUT = "orbit_rate_rad_s"  # every model's first output (tether_base.model.Model)


@dataclass(frozen=True)
class Command:
    channel_names: tuple[str, ...]
    values: np.ndarray  # SI, per channel
    saturated: np.ndarray  # bool, per channel
    mode: str
    # (kind, detail) or (kind, detail, value_names, values): Events the controller raises
    events: tuple[tuple, ...] = field(default_factory=tuple)


@dataclass(frozen=True)
class Observation:
    """One state as a controller sees it (SI units; names as in TetherState)."""

    step: int
    time_s: float
    q: np.ndarray
    q_dot: np.ndarray
    output_names: Sequence[str]
    outputs: np.ndarray
    # what a measurement (/tether/measurement) needs besides: the coordinates it carries (a
    # subset of the model's) and the input held over the period that ended at it
    coordinate_names: Sequence[str] = ()
    applied_inputs: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def output(self, name: str) -> float:
        """One named output; KeyError naming the outputs the model has."""
        try:
            return float(self.outputs[list(self.output_names).index(name)])
        except ValueError:
            raise KeyError(f"the state has no output {name!r}; it has {list(self.output_names)}") from None

    @classmethod
    def of(cls, snap) -> "Observation":
        """From a StateSnapshot (the in-process loop)."""
        return cls(int(snap.step), float(snap.time_s),
                   np.asarray(snap.q, float), np.asarray(snap.q_dot, float),
                   tuple(snap.output_names), np.asarray(snap.outputs, float),
                   tuple(snap.coordinate_names), np.asarray(snap.applied_inputs, float))


class Controller(Protocol):
    name: str
    channel_names: tuple[str, ...]

    def command(self, observation: Observation) -> Command: ...


class StateFeedback:
    """A controller whose law is command_at(q, q_dot, orbit_rate_rad_s, time_s): `command`
    reads those from the observation (the orbit rate by its output name)."""

    def command(self, observation: Observation) -> Command:
        return self.command_at(observation.q, observation.q_dot,
                               observation.output(ORBIT_RATE_OUTPUT), time_s=observation.time_s)

    def command_at(self, q, q_dot, orbit_rate_rad_s: float, time_s: float | None = None) -> Command:
        raise NotImplementedError
