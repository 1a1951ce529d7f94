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
    events: tuple[tuple[str, str], ...] = field(default_factory=tuple)  # (kind, detail)
