"""What a run integrates, said on the wire: the model's coordinates with their units, its input
limits and its operating point (tether_msgs/msg/ModelDescription.msg on /tether/model).

A controller written from docs/protocol.md alone reads the operating point and the limits here
instead of copying them from the source; a log holds the same message, so a table of the run
carries every coordinate's unit from the model's own table, not from a guess by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["OperatingPoint", "KNOWN_COORDINATE_UNITS", "model_description", "rate_unit"]

#: units of coordinate names several models share; a model with others says its own
#: (`coordinate_units`), and a name in neither has the unit "" (unknown)
KNOWN_COORDINATE_UNITS: dict[str, str] = {
    "theta": "rad", "phi": "rad", "psi": "rad", "alpha": "rad", "gamma": "rad", "nu": "rad",
    "r": "m", "l": "m", "l1": "m", "l2": "m", "x": "m",
}


def rate_unit(unit: str) -> str:
    """The unit of a coordinate's time derivative: "m" -> "m/s" ("" stays unknown)."""
    return f"{unit}/s" if unit else ""


@dataclass(frozen=True)
class OperatingPoint:
    """An equilibrium a model's controllers are designed about: q, q_dot and the inputs u (in
    the model's input order), with named values of it (units in the names)."""

    description: str
    q: np.ndarray
    q_dot: np.ndarray
    u: np.ndarray
    values: dict[str, float] = field(default_factory=dict)


def model_description(model, run_id: str = "", sec: int = 0, nanosec: int = 0) -> dict:
    """The fields of a ModelDescription message (tether_msgs_py.convert.dict_to_msg takes it)."""
    low, high = model.input_limits()
    point = model.operating_point()
    return {
        "header": {"stamp": {"sec": int(sec), "nanosec": int(nanosec)}, "frame_id": ""},
        "run_id": run_id,
        "model": model.name,
        "coordinate_names": list(model.coordinate_names),
        "coordinate_units": list(model.coordinate_units),
        "rate_names": list(model.rate_names),
        "rate_units": list(model.rate_units),
        "input_names": list(model.input_names),
        "input_min": [float(v) if math.isfinite(v) else -math.inf for v in low],
        "input_max": [float(v) if math.isfinite(v) else math.inf for v in high],
        "tether_names": list(model.tether_names),
        "output_names": list(model.output_names),
        "operating_point": point.description if point else "",
        "operating_point_q": [float(v) for v in point.q] if point else [],
        "operating_point_q_dot": [float(v) for v in point.q_dot] if point else [],
        "operating_point_u": [float(v) for v in point.u] if point else [],
        "operating_point_value_names": list(point.values) if point else [],
        "operating_point_values": [float(v) for v in point.values.values()] if point else [],
    }
