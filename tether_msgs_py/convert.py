"""Conversions between the pure data (StateSnapshot, Command, events) and messages.

Two targets with the same field names: plain dicts (for the in-process MCAP writer, no ROS)
and the generated `tether_msgs` classes (for the nodes). float64 values pass unchanged both
ways, which is what lets a lock-step run over ROS 2 reproduce the in-process run exactly.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = ["stamp_dict", "state_to_dict", "command_to_dict", "event_to_dict", "clock_to_dict",
           "state_to_msg", "command_to_msg", "dict_to_msg", "time_to_ns"]


def time_to_ns(time_s: float) -> int:
    return int(round(time_s * 1e9))


def stamp_dict(time_s: float) -> dict[str, int]:
    ns = time_to_ns(time_s)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _floats(a) -> list[float]:
    # tolist gives Python floats with the same values, ten times faster than float() per item
    return np.asarray(a, float).ravel().tolist()


def state_to_dict(s) -> dict[str, Any]:
    """TetherState fields of a StateSnapshot."""
    return {
        "header": {"stamp": stamp_dict(s.time_s), "frame_id": "lvlh"},
        "step": int(s.step),
        "run_id": s.run_id,
        "model": s.model,
        "coordinate_names": list(s.coordinate_names),
        "q": _floats(s.q),
        "q_dot": _floats(s.q_dot),
        "tether_names": list(s.tether_names),
        "tension": _floats(s.tension),
        "length": _floats(s.length),
        "unstretched_length": _floats(s.unstretched_length),
        "length_rate": _floats(s.length_rate),
        "orbit_radius": float(s.orbit_radius),
        "true_anomaly": float(s.true_anomaly),
        "semi_major_axis": float(s.semi_major_axis),
        "eccentricity": float(s.eccentricity),
        "energy": float(s.energy),
        "angular_momentum": float(s.angular_momentum),
        "output_names": list(s.output_names),
        "outputs": _floats(s.outputs),
        "input_names": list(s.input_names),
        "applied_inputs": _floats(s.applied_inputs),
        "applied_command_step": int(s.applied_command_step),
    }


def command_to_dict(step: int, time_s: float, controller: str, cmd,
                    run_id: str = "") -> dict[str, Any]:
    """ActuatorCommand fields of a tether_control Command answering state `step`."""
    return {
        "header": {"stamp": stamp_dict(time_s), "frame_id": ""},
        "step": int(step),
        "run_id": run_id,
        "controller": controller,
        "mode": cmd.mode,
        "channel_names": list(cmd.channel_names),
        "values": _floats(cmd.values),
        "saturated": [bool(v) for v in np.asarray(cmd.saturated).ravel()],
    }


def event_to_dict(step: int, time_s: float, kind: str, source: str, detail: str,
                  value_names: Sequence[str] = (), values: Sequence[float] = (),
                  run_id: str = "") -> dict[str, Any]:
    return {
        "header": {"stamp": stamp_dict(time_s), "frame_id": ""},
        "step": int(step),
        "run_id": run_id,
        "kind": kind,
        "source": source,
        "detail": detail,
        "value_names": list(value_names),
        "values": [float(v) for v in values],
    }


def clock_to_dict(time_s: float) -> dict[str, Any]:
    return {"clock": stamp_dict(time_s)}


def dict_to_msg(msg, data: dict[str, Any]):
    """Fill a generated message instance from a dict of the same field names (recursively)."""
    for key, value in data.items():
        if isinstance(value, dict):
            dict_to_msg(getattr(msg, key), value)
        else:
            setattr(msg, key, value)
    return msg


def state_to_msg(s):
    from tether_msgs.msg import TetherState

    return dict_to_msg(TetherState(), state_to_dict(s))


def command_to_msg(step: int, time_s: float, controller: str, cmd):
    from tether_msgs.msg import ActuatorCommand

    return dict_to_msg(ActuatorCommand(), command_to_dict(step, time_s, controller, cmd))

