"""What every model provides (the `Model` protocol) and the snapshot the simulator publishes.

A model is a frozen parameter set plus compiled kernels that write into caller-owned arrays:
    rhs_kernel(t, x, u, p, xdot)          the equations of motion (numba; p = `packed`)
    observe_kernel(x, p, q, q_dot) -> w   what a controller sees (w: orbit rate, rad/s)
and Python methods for outputs, linearization, named states and inputs. The plant, the batch
loop, scenarios and analysis call exactly the members listed in `Model`; every model has all of
them with these signatures, so no caller needs to probe a model with hasattr.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, Sequence

import numpy as np

from tether_base.bounds import Bound, ModelBounds
from tether_base.model_description import KNOWN_COORDINATE_UNITS, OperatingPoint, rate_unit

__all__ = ["Model", "ModelDefaults", "ModelPlug", "StateSnapshot", "linearize", "estimate_snapshot"]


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
    input_names: Sequence[str] = field(default_factory=tuple)  # the channels a command carries
    # set by the Plant, not the model: the run's id and the input integrated up to this state
    run_id: str = ""
    applied_inputs: np.ndarray = field(default_factory=lambda: np.zeros(0))
    applied_command_step: int = -1  # the step whose command gave applied_inputs (-1: none)

    def output(self, name: str) -> float:
        """Value of one named extra output (KeyError naming the known names if absent)."""
        try:
            return float(self.outputs[list(self.output_names).index(name)])
        except ValueError:
            raise KeyError(f"output {name!r} not in {list(self.output_names)}") from None


def estimate_snapshot(observation, model_name: str, input_names: Sequence[str],
                      run_id: str = "") -> StateSnapshot:
    """The TetherState an estimator publishes on /tether/estimate: the estimated q and q_dot
    (every coordinate), the step and stamp of the measurement it used, the outputs and applied
    inputs it was given; the tether arrays empty and the integrals and orbit nan (not estimated)."""
    empty = np.zeros(0)
    nan = math.nan
    return StateSnapshot(
        step=int(observation.step), time_s=float(observation.time_s), model=model_name,
        coordinate_names=tuple(observation.coordinate_names), q=np.asarray(observation.q, float),
        q_dot=np.asarray(observation.q_dot, float), tether_names=(), tension=empty, length=empty,
        unstretched_length=empty, length_rate=empty, orbit_radius=nan, true_anomaly=nan,
        semi_major_axis=nan, eccentricity=nan, energy=nan, angular_momentum=nan,
        output_names=tuple(observation.output_names),
        outputs=np.asarray(observation.outputs, float),
        input_names=tuple(input_names), run_id=run_id,
        applied_inputs=np.asarray(observation.applied_inputs, float))


class Model(Protocol):
    name: str  # the registry name, also TetherState.model
    params: Any  # the frozen, validated parameter dataclass (SI field names)
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]  # the actuator channels, SI units in the names
    coordinate_names: tuple[str, ...]  # q of TetherState
    tether_names: tuple[str, ...]  # one per tether segment
    output_names: tuple[str, ...]  # the extras of TetherState.outputs; 'orbit_rate_rad_s' first
    packed: np.ndarray  # float64 parameter vector handed to the kernels
    rhs_kernel: Callable  # numba njit: (t, x, u, p, xdot) -> None
    observe_kernel: Callable  # numba njit: (x, p, q, q_dot) -> orbit rate (rad/s)
    coordinate_units: tuple[str, ...]  # of q: "m", "rad" (ModelDefaults: by name)
    rate_names: tuple[str, ...]  # what q_dot holds: "<coordinate>_dot", or a body rate
    rate_units: tuple[str, ...]  # of q_dot: "m/s", "rad/s"

    @property
    def orbit_period_s(self) -> float:
        """Period of the reference orbit (s): `duration_orbits` and the plots' time axis."""

    def initial_state(self, **kwargs: float) -> np.ndarray: ...

    def initial_state_bounds(self) -> Mapping[str, Bound]:
        """initial_state key (SI name) -> its Bound (tether_base.bounds): the model's table,
        which its initial_state, the scenario reader and the docs apply."""

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def observe(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(q, q_dot, orbit_rate_rad_s)."""

    def tensions(self, x: np.ndarray, u: np.ndarray) -> tuple[float, ...]:
        """Tension of each tether segment (N, >= 0)."""

    def energy(self, x: np.ndarray, u: np.ndarray | None = None) -> tuple[float, float]:
        """(energy, angular momentum): the model's integrals (its docs name them)."""

    def slack_margin(self, x: np.ndarray, u: np.ndarray) -> float:
        """Event function: > 0 taut, <= 0 slack (the plant locates its sign changes)."""

    def snapshot(self, step: int, t: float, x: np.ndarray, u: np.ndarray) -> StateSnapshot: ...

    def linearize(self, x0: np.ndarray, u0: np.ndarray, t: float = 0.0): ...

    def input_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of every input channel, `input_names` order, SI units: the physical
        range of the actuators (model parameters). The command gate clips or rejects commands
        outside it (`run.command_bounds`); ModelDefaults: (-inf, +inf), no limits."""

    def operating_point(self) -> OperatingPoint | None:
        """The equilibrium its controllers are designed about, or None (ModelDefaults)."""

    # impulsive events the plant integrates through (ModelDefaults: none)

    def next_discontinuity(self, x: np.ndarray, span_s: float):
        """(time to it s, packed vector to integrate up to it, token) of the next jump of the
        model's prescribed motion within span_s, or None."""

    def cross_discontinuity(self, x: np.ndarray, token) -> tuple[np.ndarray, tuple]:
        """(state just after jump `token`, notes (kind, detail, value_names, values))."""

    def state_event_margin(self, x: np.ndarray, u: np.ndarray) -> float:
        """> 0 while nothing happens (e.g. distance to an end stop); the plant locates its zero."""

    def on_state_event(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, tuple, bool]:
        """(state after the event, notes, whether the run ends) where the margin reached 0."""


class ModelDefaults:
    """The members of `Model` that most models share: the Python wrappers of the kernels, the
    linearization, no input limits and no impulsive events. A model subclasses it and overrides
    what it has."""

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        xdot = np.empty(len(self.state_names))
        self.rhs_kernel(float(t), np.asarray(x, float), np.asarray(u, float), self.packed, xdot)
        return xdot

    def linearize(self, x0, u0, t: float = 0.0, eps: float = 1e-6):
        """(A, B) of x_dot = f(t, x, u) by central differences (tether_base.model.linearize)."""
        return linearize(self.rhs, x0, u0, t, eps)

    def input_limits(self) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.input_names)
        return np.full(n, -math.inf), np.full(n, math.inf)

    # what the wire's model description says (tether_base.model_description); a model whose
    # coordinates are not all in KNOWN_COORDINATE_UNITS, or whose q_dot is not dq/dt (a body
    # rate), says its own
    @property
    def coordinate_units(self) -> tuple[str, ...]:
        return tuple(KNOWN_COORDINATE_UNITS.get(c, "") for c in self.coordinate_names)

    @property
    def rate_names(self) -> tuple[str, ...]:
        return tuple(f"{c}_dot" for c in self.coordinate_names)

    @property
    def rate_units(self) -> tuple[str, ...]:
        return tuple(rate_unit(u) for u in self.coordinate_units)

    def operating_point(self) -> OperatingPoint | None:
        return None  # the model has no single equilibrium its controllers are designed about

    bounds: ModelBounds = ModelBounds()  # the model's table (its package's bounds.py)

    def initial_state_bounds(self) -> Mapping[str, Bound]:
        return self.bounds.initial_state

    def initial_state_keys(self) -> dict[str, str]:
        """The scenario's `initial_state` keys: {key: its default, 'required' if none}, read
        from the keyword-only arguments of initial_state (the names carry the units); a model
        whose initial_state takes **kwargs says its own."""
        keys = {}
        for p in inspect.signature(self.initial_state).parameters.values():
            if p.kind is inspect.Parameter.KEYWORD_ONLY:
                keys[p.name] = ("required" if p.default is inspect.Parameter.empty
                                else "the model's own" if p.default is None else repr(p.default))
        return keys

    def next_discontinuity(self, x, span_s: float):
        return None

    def cross_discontinuity(self, x, token):
        return np.asarray(x, float), ()

    def state_event_margin(self, x, u) -> float:
        return math.inf

    def on_state_event(self, x, u):
        return np.asarray(x, float), (), False


@dataclass(frozen=True)
class ModelPlug:
    """Everything generic code reaches of one model, named by a scenario's `model.name`.

    A model is a package (tether_sim/models/<name>/ for the project's) whose `PLUG` is this;
    the members other than `build` are import paths 'module:function', so reading a plug
    imports neither the model nor matplotlib.

    build(params) -> model: from the scenario's `model.params` (unknown keys are errors);
    figures: function(data, out_dir, scenario, period_s, title) -> [paths] of the model's own
        figure layouts; None: the generic time histories only;
    metrics: function(data, scenario, model) -> {name: value} with the model's own metrics,
        added to the generic ones; None: the generic ones only;
    linear_analysis: function(model, x0, at) -> [tether_base.linear_analysis.LinearSystem] for
        `tethersim linearize` (x0 the scenario's initial state, at "equilibrium", "initial" or
        None for the model's own choice); None: the model does not linearize (the command says
        so);
    studies: command name -> function(subparsers) of the `tethersim` subcommands the model
        contributes: the function adds its argparse parser and sets its `func(args) -> exit
        code` default; names are unique over all models;
    bounds: the model's tether_base.bounds.ModelBounds (initial_state keys and params), read
        without building the model (a campaign checks its values against it); None: none.
    """

    name: str
    build: Callable[[dict], Any]
    figures: str | None = None
    metrics: str | None = None
    linear_analysis: str | None = None
    studies: Mapping[str, str] = field(default_factory=dict)
    bounds: str | None = None


def linearize(rhs: Callable[[float, np.ndarray, np.ndarray], np.ndarray], x0, u0,
              t: float = 0.0, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of x_dot = rhs(t, x, u) at (x0, u0) by central differences.

    Steps are relative (eps * max(1, |x_j|)), so angles and kilometre lengths are both
    resolved; truncation error O(eps^2), round-off O(machine eps / eps).
    """
    x0 = np.asarray(x0, float)
    u0 = np.asarray(u0, float)
    n, m = x0.size, u0.size
    a = np.zeros((n, n))
    b = np.zeros((n, m))
    for j in range(n):
        h = eps * max(1.0, abs(x0[j]))
        dx = np.zeros(n)
        dx[j] = h
        a[:, j] = (rhs(t, x0 + dx, u0) - rhs(t, x0 - dx, u0)) / (2 * h)
    for j in range(m):
        h = eps * max(1.0, abs(u0[j]))
        du = np.zeros(m)
        du[j] = h
        b[:, j] = (rhs(t, x0, u0 + du) - rhs(t, x0, u0 - du)) / (2 * h)
    return a, b
