"""What a controller returns, independent of ROS (the node turns it into an ActuatorCommand)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Command"]


@dataclass(frozen=True)
class Command:
    channel_names: tuple[str, ...]
    values: np.ndarray  # SI, per channel
    saturated: np.ndarray  # bool, per channel
    mode: str
    # (kind, detail) or (kind, detail, value_names, values): Events the controller raises
    events: tuple[tuple, ...] = field(default_factory=tuple)
