"""What a controller sees and returns, independent of ROS (nodes turn them into messages).

A controller subclasses `ControllerBase`, which names every member a caller uses and gives
the defaults, so no caller probes a controller with getattr:
    name, channel_names             the `controller` field of its commands; the model's inputs
    command(observation) -> Command the law
    observes                        "state", or "measurement" (it estimates first)
    measured_coordinates            what it measures (None: it takes the state)
    last_estimate                   its latest estimate (an Observation) when it estimates
    warm_up(observation)            compile and design before step 0, leaving no trace
    law_kernel, packed              the compiled law for the batch loop (None: not compiled)
The Observation carries what a TetherState carries for a controller: step, sim time, q and
q_dot in the model's coordinate order, and the model's named outputs. Laws written as
functions of (q, q_dot, orbit rate, time) subclass `StateFeedback`. The same object answers
states in the in-process loop and in a node, so both paths give the same commands.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, Sequence

import numpy as np

from tether_base.events import Event

__all__ = ["Command", "Observation", "Controller", "ControllerBase", "StateFeedback",
           "ORBIT_RATE_OUTPUT"]

ORBIT_RATE_OUTPUT = "orbit_rate_rad_s"  # every model's first output (tether_base.model.Model)


@dataclass(frozen=True)
class Command:
    channel_names: tuple[str, ...]
    values: np.ndarray  # SI, per channel
    saturated: np.ndarray  # bool, per channel
    mode: str
    events: tuple[Event, ...] = field(default_factory=tuple)  # what the law reports at this step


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
            raise KeyError(f"the state has no output {name!r}; "
                           f"it has {list(self.output_names)}") from None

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
    observes: str
    measured_coordinates: tuple[str, ...] | None
    last_estimate: Observation | None
    law_kernel: Any
    packed: Any

    def command(self, observation: Observation) -> Command: ...

    def warm_up(self, observation: Observation) -> None: ...


class ControllerBase:
    """The defaults of the Controller protocol: a state-feedback law, not compiled."""

    name: str = "controller"
    channel_names: tuple[str, ...] = ()
    observes: str = "state"
    measured_coordinates: tuple[str, ...] | None = None
    last_estimate: Observation | None = None
    law_kernel: Any = None  # a numba function law(q, q_dot, w, c, u, sat) for the batch loop
    packed: Any = None  # its parameter array c

    def command(self, observation: Observation) -> Command:
        raise NotImplementedError

    def warm_up(self, observation: Observation) -> None:
        """Compile and design before step 0. The default answers `observation` once, so a
        controller with state (a schedule, a latch) must override this or be a throwaway."""
        self.command(observation)


class StateFeedback(ControllerBase):
    """A controller whose law is command_at(q, q_dot, orbit_rate_rad_s, time_s): `command`
    reads those from the observation (the orbit rate by its output name)."""

    def command(self, observation: Observation) -> Command:
        return self.command_at(observation.q, observation.q_dot,
                               observation.output(ORBIT_RATE_OUTPUT), time_s=observation.time_s)

    def command_at(self, q, q_dot, orbit_rate_rad_s: float, time_s: float | None = None) -> Command:
        raise NotImplementedError
