"""Declaring a node's ROS parameters: read-only, with a description and a numeric range, and
one error type (`NodeParameterError`) that names the parameter and what is allowed.

Apart from the node runtime so that tether_base.node.run_peer (which declares the run id) and
tether_base.node.runtime (which runs RunPeer) can both use it without importing each other.
"""

from __future__ import annotations

from typing import Any

# bounds of the numeric parameter ranges ("no practical limit"); the scenario loader checks
# the same ones (tether_base.validation)
from tether_base.validation import NODE_FLOAT_MAX as _BIG, NODE_INT_MAX as _BIG_INT

__all__ = ["NodeParameterError", "declare"]


class NodeParameterError(ValueError):
    """A node parameter is missing or outside its allowed range (names the parameter)."""

    def __init__(self, node_name: str, name: str, value: object, allowed: str):
        self.parameter = name
        super().__init__(f"{node_name}: parameter '{name}' = {value!r} is not allowed: {allowed}")


def declare(node, name: str, default: Any, description: str, *, low: float | int | None = None,
            high: float | int | None = None, ptype=None) -> Any:
    """Declare a read-only parameter with a descriptor (and a numeric range) and return its value.

    `ptype` (rclpy Parameter.Type) declares a parameter without a default; its value is then
    None when not set. rclpy's own errors (wrong type, out of range) are re-raised as
    NodeParameterError naming the parameter and what is allowed.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                                  ParameterUninitializedException)

    descriptor = ParameterDescriptor(description=description, read_only=True)
    allowed = description
    if low is not None or high is not None:
        if isinstance(default, bool):
            raise TypeError("no range for a bool parameter")
        if isinstance(default, int):
            lo = int(low if low is not None else -_BIG_INT)
            hi = int(high if high is not None else _BIG_INT)
            descriptor.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
        else:
            lo = float(low if low is not None else -_BIG)
            hi = float(high if high is not None else _BIG)
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
        allowed = f"must be in [{lo}, {hi}] ({description})"
    try:
        param = node.declare_parameter(name, ptype if ptype is not None else default, descriptor)
        return param.value
    except ParameterUninitializedException:
        return None
    except InvalidParameterTypeException as exc:
        raise NodeParameterError(node.get_name(), name, getattr(exc, "args", [""])[0],
                                 f"must be of the type of {default!r} ({description})") from None
    except InvalidParameterValueException as exc:
        raise NodeParameterError(node.get_name(), name, str(exc), allowed) from None
