"""`dumbbell3d` built from a scenario's `model.params` (the package's PLUG builds with it)."""

from __future__ import annotations

from typing import Any

from tether_base.registry import construct
from tether_sim.models.dumbbell3d.model import DragParams, Dumbbell3D, Dumbbell3DParams, OrbitParams

__all__ = ["build"]


def build(params: dict[str, Any]) -> Dumbbell3D:
    """{orbit: {...}, drag: true | {...} | null, <Dumbbell3DParams fields>}."""
    params = dict(params or {})
    orbit = construct(OrbitParams, params.pop("orbit", None), "model.params.orbit")
    drag_cfg = params.pop("drag", None)
    drag = None if drag_cfg in (None, False) else construct(
        DragParams, {} if drag_cfg is True else drag_cfg, "model.params.drag")
    return Dumbbell3D(construct(Dumbbell3DParams, {**params, "orbit": orbit, "drag": drag},
                                "model.params"))
