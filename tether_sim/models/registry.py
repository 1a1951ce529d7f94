"""Model names known to scenarios, and how each is built from a scenario's `model.params`."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from tether_base.errors import ScenarioError
from tether_sim.models.crawl_profile import CrawlProfile
from tether_sim.models.dumbbell3d import DragParams, Dumbbell3D, Dumbbell3DParams, OrbitParams
from tether_sim.models.elevator import (Elevator, ElevatorOrbitParams, ElevatorParams,
                                        LengthProfile, NutationDamperParams)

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


def _length_profile(cfg: Any, tether_length_m: float) -> LengthProfile | None:
    """`length_profile:` of an elevator scenario: {constant: [l1_m, l2_m]}, {crawl: {...}}
    (the paper's Fig. 9 manoeuvre, CrawlProfile fields) or {phases: [[...], ...]}."""
    if cfg is None:
        return None
    cfg = dict(cfg)
    if len(cfg) != 1 or next(iter(cfg)) not in ("constant", "crawl", "phases"):
        raise ScenarioError("model.params.length_profile: give exactly one of constant, crawl, phases")
    kind, value = next(iter(cfg.items()))
    if kind == "constant":
        return LengthProfile.constant(*value)
    if kind == "crawl":
        crawl = _construct(CrawlProfile, {"tether_length_m": tether_length_m, **dict(value)},
                           "model.params.length_profile.crawl")
        return crawl.to_length_profile()
    return LengthProfile(tuple(tuple(float(v) for v in rec) for rec in value))


def _build_elevator(params: dict[str, Any]) -> Elevator:
    params = dict(params or {})
    orbit = _construct(ElevatorOrbitParams, dict(params.pop("orbit", {}) or {}), "model.params.orbit")
    damper_cfg = params.pop("nutation_damper", None)
    damper = None if damper_cfg in (None, False) else _construct(
        NutationDamperParams, {} if damper_cfg is True else dict(damper_cfg),
        "model.params.nutation_damper")
    tether_length = params.get("tether_length_m", ElevatorParams.tether_length_m)
    profile = _length_profile(params.pop("length_profile", None), tether_length)
    return Elevator(_construct(ElevatorParams, {**params, "orbit": orbit, "nutation_damper": damper,
                                                "length_profile": profile}, "model.params"))


MODELS: dict[str, Callable[[dict[str, Any]], Any]] = {
    "dumbbell3d": _build_dumbbell3d,
    "elevator": _build_elevator,
}


def build_model(name: str, params: dict[str, Any] | None):
    """Model instance for a scenario; ScenarioError names the unknown model."""
    try:
        builder = MODELS[name]
    except KeyError:
        raise ScenarioError(f"model.name = {name!r} is not a known model; known: {sorted(MODELS)}") from None
    return builder(params or {})
