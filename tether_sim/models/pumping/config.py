"""`pumping` built from a scenario's `model.params` (the package's PLUG builds with it)."""

from __future__ import annotations

from typing import Any

from tether_base.registry import construct
from tether_sim.models.pumping.model import Pumping, PumpingParams

__all__ = ["build"]


def build(params: dict[str, Any]) -> Pumping:
    """{<PumpingParams fields>} (SI names; defaults: the thesis's mission case)."""
    return Pumping(construct(PumpingParams, dict(params or {}), "model.params"))
