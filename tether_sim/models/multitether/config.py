"""`multitether` built from a scenario's `model.params` (the package's PLUG builds with it)."""

from __future__ import annotations

from typing import Any

from tether_base.registry import construct
from tether_sim.models.multitether.model import MultiTether, MultiTetherParams

__all__ = ["build"]


def build(params: dict[str, Any]) -> MultiTether:
    """{<MultiTetherParams fields>} (SI names; defaults: four 100 kg collectors on 100 m
    tethers around a 1 t hub, 0.05 rad/s)."""
    return MultiTether(construct(MultiTetherParams, dict(params or {}), "model.params"))
