"""Where a model's physical values stop making sense: one table of bounds per model.

A `Bound` is a range (gt / ge / lt / le) with its unit and a short reason (`why`): where the
model or its numerics break (an angle of 1e300 rad has no resolution left, a separation of
1e-300 m makes 1/r^2 overflow). Each model package has a bounds.py with one `ModelBounds`:
`initial_state` (scenario initial_state keys, SI names: theta_rad) and `params` (dotted
paths below model.params: orbit.eccentricity). Its PLUG names it (ModelPlug.bounds) and its
model class carries it (Model.initial_state_bounds), so the same table serves:
- the model's own checks (params __post_init__, initial_state),
- the scenario reader, before anything is built or runs (`tethersim check`),
- a campaign's values, before a case runs (tether_base.path_bounds.check_path_value: no
  model build, no numba),
- docs/scenario_keys.md (tether_sim.scenario_keys).

A bound that depends on another value (the trolley within offset_limit_m, a perigee above
the Earth) stays in the model's code; the table holds the static part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping

from tether_base.errors import ParameterError, ScenarioError
from tether_base.validation import describe_range, is_number, number

__all__ = ["Bound", "BoundError", "ModelBounds", "check_values", "initial_key_bound", "angle",
           "TURN_RAD", "RATE_MAX_RAD_S", "SPEED_MAX_M_S", "ANGLE_WHY", "RATE_WHY", "SPEED_WHY",
           "MASS_WHY", "MU_WHY", "NODE_WHY", "LIMIT_WHY", "ECCENTRICITY_WHY", "EA_MAX_N", "EA_WHY"]

TURN_RAD = 2.0 * math.pi
# libration and attitude rates: 1e4 times a low orbit's rate (1.2e-3 rad/s), and 10 times the
# fastest orbit rate a model takes (platform3d orbit_rate_rad_s <= 1 rad/s)
RATE_MAX_RAD_S = 10.0
# above the escape speed from the Earth's surface (11.2 km/s)
SPEED_MAX_M_S = 1.2e4

ANGLE_WHY = ("one turn either way: beyond, the angle's spacing grows until theta + theta_dot dt "
             "== theta (at 1e300 rad it never moves)")
RATE_WHY = ("1e4 times a low orbit's rate: faster is a spin, not a libration, and the "
            "integrator steps a fraction of 1/rate (an orbit at 1e6 rad/s: ~1e10 steps)")
SPEED_WHY = "above the escape speed from the Earth's surface (11.2 km/s)"
# the parameters' usual reasons
MASS_WHY = "a body's mass is positive"
MU_WHY = "any body's mu up to the Sun's (1.327e20 m^3/s^2)"
NODE_WHY = "at most what a node parameter takes (validation.NODE_FLOAT_MAX)"
LIMIT_WHY = "an actuator's limit (the command gate's range) is positive"
ECCENTRICITY_WHY = "a closed orbit (e = 1 has no period)"
# a tether's EA: E = 1 TPa (a carbon nanotube's, the stiffest material known) over 1e-2 m^2
# (a cable 11 cm across) is 1e10 N; the shipped tethers are 6.3e5 N (steel, 2 mm) and 2.4e6 N
EA_MAX_N = 1e10
EA_WHY = ("EA > 0: the taut tether's tension EA (r - l)/l; at most 1e10 N, E = 1 TPa (carbon "
          "nanotubes, the stiffest material known) over a cable 11 cm across")


class BoundError(ParameterError, ScenarioError):
    """A value outside its model's bound: a ParameterError (field, value, allowed) that is also
    a ScenarioError, so both kinds of caller catch it."""

    def __reduce__(self):  # pickled by its fields (a campaign worker's error crosses processes)
        return type(self), (self.field, self.value, self.allowed)


@dataclass(frozen=True)
class Bound:
    """A value's allowed range, its unit and why the limits are where they are."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    unit: str = ""
    why: str = ""

    def describe(self) -> str:
        """'in [-6.28319, 6.28319] rad': the range in words (tether_base.validation)."""
        return describe_range(self.gt, self.ge, self.lt, self.le, self.unit)

    def check(self, field_name: str, value: Any) -> float:
        """`value` as a float, or BoundError naming `field_name`, the value and the range
        (with `why` when the value is a number: for text or a boolean the range is enough)."""
        try:
            return number(field_name, value, gt=self.gt, ge=self.ge, lt=self.lt, le=self.le,
                          unit=self.unit, note=self.why if is_number(value) else "")
        except ParameterError as exc:
            raise BoundError(exc.field, exc.value, exc.allowed) from None

    def in_degrees(self) -> Bound:
        """The bound of the `_deg` / `_deg_s` spelling of a `_rad` / `_rad_s` key."""
        unit = {"rad": "deg", "rad/s": "deg/s"}.get(self.unit)
        if unit is None:
            return self
        deg = {k: None if v is None else math.degrees(v)
               for k, v in (("gt", self.gt), ("ge", self.ge), ("lt", self.lt), ("le", self.le))}
        return replace(self, unit=unit, **deg)


def angle(why: str = ANGLE_WHY, limit_rad: float = TURN_RAD, strict: bool = False) -> Bound:
    """|angle| <= limit_rad (< when strict), in rad."""
    if strict:
        return Bound(gt=-limit_rad, lt=limit_rad, unit="rad", why=why)
    return Bound(ge=-limit_rad, le=limit_rad, unit="rad", why=why)


def check_values(table: Mapping[str, Bound], values: Mapping[str, Any],
                 prefix: str = "initial_state.") -> dict[str, Any]:
    """`values` with each one that has a bound in `table` checked (named prefix + key) and
    made a float; None (the model's default) and keys without a bound pass as they are."""
    out = dict(values)
    for key, value in values.items():
        bound = table.get(key)
        if bound is not None and value is not None:
            out[key] = bound.check(prefix + key, value)
    return out


def initial_key_bound(table: Mapping[str, Bound], key: str) -> Bound | None:
    """The bound of an initial_state key as a scenario writes it: `theta_deg` has the bound of
    `theta_rad` in degrees (tether_base.scenario.initial_state_kwargs converts the value)."""
    if key in table:
        return table[key]
    for deg, rad in (("_deg_s", "_rad_s"), ("_deg", "_rad")):
        if key.endswith(deg) and key[:-len(deg)] + rad in table:
            return table[key[:-len(deg)] + rad].in_degrees()
    return None


@dataclass(frozen=True)
class ModelBounds:
    """One model's table: initial_state key (SI name) -> Bound, model.params path -> Bound."""

    initial_state: Mapping[str, Bound] = field(default_factory=dict)
    params: Mapping[str, Bound] = field(default_factory=dict)

    def initial_key(self, key: str) -> Bound | None:
        return initial_key_bound(self.initial_state, key)

    def param(self, path: str) -> Bound | None:
        return self.params.get(path)
