"""One set of rules for every parameter of the project (models, controllers, scenarios, nodes).

- Booleans are never numbers (YAML `true` is not 1) and strings are never numbers (YAML 1.1
  reads `1e-9` as text; the error says how to write it). Ints are accepted where a float is
  expected and come back as float.
- Non-finite values (nan, +/-inf) are rejected unless the caller says inf means something
  (`allow_inf=True`, e.g. "unlimited" actuator limits). nan is never accepted.
- Every error is `ParameterError(field, value, allowed)`: `field` is dotted as the user wrote
  it (`model.params.subsatellite_mass_kg`), `allowed` the range in words with units
  ("a finite number > 0 kg").

Params dataclasses validate in `__post_init__` with `check_fields(self, prefix)`, which also
stores the normalised value (an int given for a float field becomes a float). Builders that
know where in a scenario a dataclass sits wrap the construction in `field_prefix(...)`.
"""

from __future__ import annotations

import math
import numbers
import re
from contextlib import contextmanager
from typing import Any, Iterable, Iterator

import numpy as np

from tether_base.errors import ParameterError

__all__ = ["number", "integer", "choice", "boolean", "finite_vector", "check_fields",
           "FieldChecker", "field_prefix", "describe_range", "is_real", "is_number",
           "NODE_FLOAT_MAX", "NODE_INT_MAX", "MAX_MU_M3_S2"]

# The range of every numeric ROS node parameter without a bound of its own ("no practical
# limit"): tether_base.node.parameters.declare gives the descriptors these bounds, and the
# scenario loader refuses a scenario whose node parameters leave them, so `tethersim check`
# says no before a node would (one source for the bound).
NODE_FLOAT_MAX = 1.0e12
MAX_MU_M3_S2 = 1.0e21  # above the Sun's 1.327e20 m^3/s^2: an orbit about anything real
NODE_INT_MAX = 2**62


def _fmt(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def describe_range(gt=None, ge=None, lt=None, le=None, unit: str = "") -> str:
    """'> 0 kg', 'in [0, 1)', '' (no bounds): the bounds of `number` / `integer` in words."""
    lo = (f"({_fmt(gt)}", f"> {_fmt(gt)}") if gt is not None else \
        (f"[{_fmt(ge)}", f">= {_fmt(ge)}") if ge is not None else None
    hi = (f"{_fmt(lt)})", f"< {_fmt(lt)}") if lt is not None else \
        (f"{_fmt(le)}]", f"<= {_fmt(le)}") if le is not None else None
    if lo and hi:
        words = f"in {lo[0]}, {hi[0]}"
    elif lo or hi:
        words = (lo or hi)[1]
    else:
        return f"({unit})" if unit else ""
    return f"{words} {unit}" if unit else words


def is_real(value) -> bool:
    """int, float or a numpy scalar, not a bool (bool is an int subclass): maybe nan, inf or an
    integer too large for a float (`is_number` says whether it is usable)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))



def _as_float(value) -> float | None:
    """A real as a float; None for an integer beyond the float range (a 400-digit int)."""
    try:
        return float(value)
    except OverflowError:
        return None


def is_number(value) -> bool:
    """A real number that is a float or fits one, not nan (inf is a number here)."""
    if not is_real(value):
        return False
    x = _as_float(value)
    return x is not None and not math.isnan(x)


def _in_bounds(v, gt, ge, lt, le) -> bool:
    return ((gt is None or v > gt) and (ge is None or v >= ge)
            and (lt is None or v < lt) and (le is None or v <= le))


# YAML 1.1 numbers that YAML 1.2 (tether_base.scenario_yaml) reads as text: digits with _
# separators, sexagesimal 1:20 (= 80), binary 0b101; Python's float() takes 1_000 too, so
# without this a plain 1_000 was told to lose quotes it never had
_YAML11_SEXAGESIMAL = re.compile(r"[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?\Z")
_YAML11_BINARY = re.compile(r"0b[01_]+\Z")
_YAML11_DECIMAL = re.compile(r"(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?\Z")


def yaml11_number(text: str) -> str | None:
    """The number YAML 1.1 reads in `text` where YAML 1.2 reads text ('1_000' -> '1000',
    '1:20' -> '80', '0b101' -> '5'), or None (any other text)."""
    sign = text[:1] if text[:1] in ("+", "-") else ""
    body = text[len(sign):]
    if not any(c in body for c in "_:") and not body.startswith("0b"):
        return None
    if _YAML11_BINARY.match(body) and body.strip("0b_"):
        return sign + str(int(body[2:].replace("_", ""), 2))
    if _YAML11_SEXAGESIMAL.match(body):
        value = 0.0
        for part in body.replace("_", "").split(":"):
            value = value * 60 + float(part)
        return sign + (repr(value) if value % 1 or "." in body else str(int(value)))
    digits = body.replace("_", "")
    if _YAML11_DECIMAL.match(body) and any(c.isdigit() for c in digits):
        return sign + digits
    return None


def _text_hint(value) -> str:
    if is_real(value) and _as_float(value) is None:
        return " (an integer beyond the float range, 1.8e308)"
    if isinstance(value, str):
        yaml11 = yaml11_number(value)
        if yaml11 is not None:
            return f" ({value} is text in YAML 1.2, not a number: write {yaml11})"
        try:
            float(value)
        except ValueError:
            return ""
        if "e" in value.lower() and "." not in value:  # PyYAML needs the dot in 1.0e-9
            return f" (YAML reads {value} as text: write it with a decimal point, e.g. 1.0e-9)"
        return " (text, not a number: write it without quotes)"
    return ""


def number(field: str, value: Any, *, gt=None, ge=None, lt=None, le=None,
           allow_inf: bool = False, unit: str = "", note: str = "") -> float:
    """`value` as a float if it is a real number (not a bool, not a string) within the bounds.

    allow_inf: +/-inf pass if they satisfy the bounds (inf > 0, -inf is not); nan never does.
    note: appended to the allowed range, for what the bounds mean ("on the tether").
    """
    x = _as_float(value) if is_number(value) else None
    if x is not None and (allow_inf or math.isfinite(x)) and _in_bounds(x, gt, ge, lt, le):
        return x
    bounds = describe_range(gt, ge, lt, le, unit)
    allowed = ("a number" if allow_inf else "a finite number") + (f" {bounds}" if bounds else "")
    if allow_inf:
        allowed += " (inf allowed)"
    if note:
        allowed += f": {note}"
    raise ParameterError(field, value, allowed + _text_hint(value))


def integer(field: str, value: Any, *, gt=None, ge=None, lt=None, le=None, unit: str = "",
            note: str = "") -> int:
    """`value` as an int if it is an integer (not a bool, not a float such as 5.0) in bounds."""
    if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)) \
            and _in_bounds(value, gt, ge, lt, le):
        return int(value)
    bounds = describe_range(gt, ge, lt, le, unit)
    allowed = "an integer" + (f" {bounds}" if bounds else "") + (f": {note}" if note else "")
    raise ParameterError(field, value, allowed)


def choice(field: str, value: Any, options: Iterable) -> Any:
    """`value` if it is one of `options` (compared by ==: unhashable input is refused cleanly)."""
    options = list(options)
    # bool == 1 is True in Python; a boolean never stands for a numeric option
    if not isinstance(value, bool) and value in options:
        return value
    raise ParameterError(field, value, "one of " + ", ".join(map(repr, options)))


def boolean(field: str, value: Any) -> bool:
    """`value` if it is True or False (not 0/1, not the string 'true')."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ParameterError(field, value, "true or false")


def finite_vector(field: str, values: Any, size: int | None = None, *, gt=None, ge=None,
                  lt=None, le=None, unit: str = "", note: str = "") -> np.ndarray:
    """A float array of finite numbers (each checked by `number` as `field[i]`); `size` if given."""
    try:
        shape_ok = not isinstance(values, (str, bytes, dict)) and np.ndim(values) == 1
    except ValueError:  # ragged nesting
        shape_ok = False
    if shape_ok:
        values = list(values)
    if not shape_ok or (size is not None and len(values) != size) or not values:
        count = f"{size}" if size is not None else "a non-empty sequence of"
        bounds = describe_range(gt, ge, lt, le, unit)
        raise ParameterError(field, values, f"{count} finite numbers"
                             + (f" {bounds}" if bounds else "") + (f" ({note})" if note else ""))
    return np.array([number(f"{field}[{i}]", v, gt=gt, ge=ge, lt=lt, le=le, unit=unit)
                     for i, v in enumerate(values)], dtype=float)


class FieldChecker:
    """Validates fields of a (frozen) dataclass and stores the normalised values back.

    Each method takes one or more field names and the rule's keywords; `optional=True` lets
    None through (the field's "use the default" value).
    """

    def __init__(self, obj, prefix: str = ""):
        self.obj = obj
        self.prefix = prefix

    def _apply(self, check, names, optional, **rule):
        for name in names:
            value = getattr(self.obj, name)
            if optional and value is None:
                continue
            # frozen dataclasses: the documented way to set a field from __post_init__
            object.__setattr__(self.obj, name, check(self.prefix + name, value, **rule))

    def number(self, *names: str, optional: bool = False, **rule) -> None:
        self._apply(number, names, optional, **rule)

    def integer(self, *names: str, optional: bool = False, **rule) -> None:
        self._apply(integer, names, optional, **rule)

    def choice(self, *names: str, options: Iterable, optional: bool = False) -> None:
        self._apply(choice, names, optional, options=options)

    def boolean(self, *names: str, optional: bool = False) -> None:
        self._apply(boolean, names, optional)

    def bounded(self, table, *names: str, optional: bool = False) -> None:
        """Each field by its bound in `table` (a model's tether_base.bounds table, keyed by the
        field's path: prefix + name), so the model's checks and its docs share one range."""
        for name in names:
            self._apply(table[self.prefix + name].check, (name,), optional)

    def vector(self, *names: str, optional: bool = False, **rule) -> None:
        self._apply(lambda f, v, **r: tuple(finite_vector(f, v, **r).tolist()), names, optional,
                    **rule)


def check_fields(obj, prefix: str = "") -> FieldChecker:
    """In __post_init__:
    `check_fields(self, "orbit.").number("semi_major_axis_m", gt=0, unit="m")`."""
    return FieldChecker(obj, prefix)


@contextmanager
def field_prefix(prefix: str) -> Iterator[None]:
    """Re-raise a ParameterError from the block with its field under `prefix` (e.g.
    "model.params"), unless the field already starts there, so a dataclass that names its fields
    relative to itself reports them as the scenario spells them."""
    try:
        yield
    except ParameterError as exc:
        if exc.field == prefix or exc.field.startswith(prefix + "."):
            raise
        raise ParameterError(f"{prefix}.{exc.field}", exc.value, exc.allowed) from None
