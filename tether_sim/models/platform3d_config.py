"""`platform3d` built from a scenario's `model.params` (the registry entry points here)."""

from __future__ import annotations

from typing import Any

from tether_base.model import ModelPlug
from tether_base.registry import construct
from tether_sim.models.platform3d import Platform3D, Platform3DParams

__all__ = ["build", "PLUG"]


def build(params: dict[str, Any]) -> Platform3D:
    """{<Platform3DParams fields>} (SI names; defaults: the note's numerical example)."""
    return Platform3D(construct(Platform3DParams, dict(params or {}), "model.params"))


# the registry entry of model 'platform3d' (tether_base.registry.MODELS)
PLUG = ModelPlug(name="platform3d", build=build,
                 figures="tether_sim.analysis.platform3d_plots:write_platform3d_figures",
                 metrics="tether_sim.analysis.platform3d_metrics:platform3d_metrics",
                 linear_analysis="tether_sim.models.platform3d_linear_report:linear_systems")
