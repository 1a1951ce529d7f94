"""`dumbbell3d` built from a scenario's `model.params` (the registry entry points here)."""

from __future__ import annotations

from typing import Any

from tether_base.model import ModelPlug
from tether_base.registry import construct
from tether_sim.models.dumbbell3d import DragParams, Dumbbell3D, Dumbbell3DParams, OrbitParams

__all__ = ["build", "PLUG"]


def build(params: dict[str, Any]) -> Dumbbell3D:
    """{orbit: {...}, drag: true | {...} | null, <Dumbbell3DParams fields>}."""
    params = dict(params or {})
    orbit = construct(OrbitParams, params.pop("orbit", None), "model.params.orbit")
    drag_cfg = params.pop("drag", None)
    drag = None if drag_cfg in (None, False) else construct(
        DragParams, {} if drag_cfg is True else drag_cfg, "model.params.drag")
    return Dumbbell3D(construct(Dumbbell3DParams, {**params, "orbit": orbit, "drag": drag},
                                "model.params"))


# the registry entry of model 'dumbbell3d' (tether_base.registry.MODELS)
PLUG = ModelPlug(name="dumbbell3d", build=build,
                 figures="tether_sim.analysis.plots:write_dumbbell3d_figures",
                 metrics="tether_sim.analysis.metrics:dumbbell3d_metrics")
