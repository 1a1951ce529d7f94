"""What every model provides, and the snapshot the simulator publishes.

A model is a frozen parameter set plus compiled kernels:
  rhs(t, x, u, p) -> xdot            (numba, p is the packed float64 parameter vector)
  observe(x, p) -> (q, q_dot, extras) (numba, what controllers see)
and Python methods for outputs, linearization, named states and inputs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np

__all__ = ["Model", "StateSnapshot"]


@dataclass
class StateSnapshot:
    """Everything /tether/state carries for one step, in SI units (field names match the .msg)."""

    step: int
    time_s: float
    model: str
    coordinate_names: Sequence[str]
    q: np.ndarray
    q_dot: np.ndarray
    tether_names: Sequence[str]
    tension: np.ndarray
    length: np.ndarray
    unstretched_length: np.ndarray
    length_rate: np.ndarray
    orbit_radius: float
    true_anomaly: float
    semi_major_axis: float
    eccentricity: float
    energy: float
    angular_momentum: float
    output_names: Sequence[str] = field(default_factory=tuple)
    outputs: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def output(self, name: str) -> float:
        """Value of one named extra output (KeyError naming the known names if absent)."""
        try:
            return float(self.outputs[list(self.output_names).index(name)])
        except ValueError:
            raise KeyError(f"output {name!r} not in {list(self.output_names)}") from None


class Model(Protocol):
    name: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    coordinate_names: tuple[str, ...]
    packed: np.ndarray  # float64 parameter vector handed to the kernels
    rhs_kernel: Callable  # numba njit: (t, x, u, p) -> xdot

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def snapshot(self, step: int, t: float, x: np.ndarray, u: np.ndarray) -> StateSnapshot: ...

    def linearize(self, x0: np.ndarray, u0: np.ndarray, t: float = 0.0): ...
