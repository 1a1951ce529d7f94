"""Model names known to scenarios, and how each is built from a scenario's `model.params`."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from tether_sim.errors import ScenarioError
from tether_sim.models.dumbbell3d import DragParams, Dumbbell3D, Dumbbell3DParams, OrbitParams

__all__ = ["MODELS", "build_model"]


def _construct(cls, values: dict[str, Any], where: str):
    """Build a frozen params dataclass, rejecting unknown keys by name."""
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ScenarioError(f"{where}: unknown field(s) {unknown}; known: {sorted(known)}")
    return cls(**values)


def _build_dumbbell3d(params: dict[str, Any]) -> Dumbbell3D:
    params = dict(params or {})
    orbit = _construct(OrbitParams, dict(params.pop("orbit", {}) or {}), "model.params.orbit")
    drag_cfg = params.pop("drag", None)
    drag = None if drag_cfg in (None, False) else _construct(
        DragParams, {} if drag_cfg is True else dict(drag_cfg), "model.params.drag")
    return Dumbbell3D(_construct(Dumbbell3DParams, {**params, "orbit": orbit, "drag": drag},
                                 "model.params"))


MODELS: dict[str, Callable[[dict[str, Any]], Any]] = {"dumbbell3d": _build_dumbbell3d}


def build_model(name: str, params: dict[str, Any] | None):
    """Model instance for a scenario; ScenarioError names the unknown model."""
    try:
        builder = MODELS[name]
    except KeyError:
        raise ScenarioError(f"model.name = {name!r} is not a known model; known: {sorted(MODELS)}") from None
    return builder(params or {})
