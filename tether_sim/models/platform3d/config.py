"""`platform3d` built from a scenario's `model.params` (the package's PLUG builds with it)."""

from __future__ import annotations

from typing import Any

from tether_base.registry import construct
from tether_sim.models.platform3d.model import Platform3D, Platform3DParams

__all__ = ["build"]


def build(params: dict[str, Any]) -> Platform3D:
    """{<Platform3DParams fields>} (SI names; defaults: the note's numerical example)."""
    return Platform3D(construct(Platform3DParams, dict(params or {}), "model.params"))
