"""`elevator` built from a scenario's `model.params` (the package's PLUG builds with it)."""

from __future__ import annotations

from typing import Any

from tether_base.errors import ScenarioError
from tether_base.registry import construct
from tether_base.validation import finite_vector
from tether_sim.models.elevator.bounds import BOUNDS
from tether_sim.models.elevator.crawl_profile import CrawlProfile
from tether_sim.models.elevator.model import (Elevator, ElevatorOrbitParams, ElevatorParams,
                                              LengthProfile, NutationDamperParams)

__all__ = ["build", "length_profile"]


def length_profile(cfg: Any, tether_length_m: float) -> LengthProfile | None:
    """`length_profile:` of an elevator scenario: {constant: [l1_m, l2_m]}, {crawl: {...}}
    (the paper's Fig. 9 manoeuvre, CrawlProfile fields) or {phases: [[...], ...]}."""
    if cfg is None:
        return None
    cfg = dict(cfg)
    if len(cfg) != 1 or next(iter(cfg)) not in ("constant", "crawl", "phases"):
        raise ScenarioError("model.params.length_profile: give exactly one of constant, crawl, "
                            "phases")
    kind, value = next(iter(cfg.items()))
    if kind == "constant":
        where = "model.params.length_profile.constant"
        bound = BOUNDS.params["length_profile.constant"]
        if not (isinstance(value, (list, tuple)) and len(value) == 2):
            finite_vector(where, value, 2, ge=bound.ge, le=bound.le, unit=bound.unit)  # raises
        l1_m, l2_m = (bound.check(f"{where}[{i}]", v) for i, v in enumerate(value))
        # named as written: the model's l1 + l2 <= tether_length_m names this field
        return LengthProfile.constant(l1_m, l2_m, written_as="length_profile.constant")
    if kind == "crawl":
        crawl = construct(CrawlProfile, {"tether_length_m": tether_length_m, **dict(value)},
                          "model.params.length_profile.crawl")
        return crawl.to_length_profile()
    if not isinstance(value, (list, tuple)):
        raise ScenarioError("model.params.length_profile.phases: a list of phase records")
    return LengthProfile(tuple(tuple(rec) for rec in value))  # its records are validated there


def build(params: dict[str, Any]) -> Elevator:
    """{orbit: {...}, nutation_damper: true | {...} | null, length_profile: {...},
    <ElevatorParams fields>}."""
    params = dict(params or {})
    orbit = construct(ElevatorOrbitParams, params.pop("orbit", None), "model.params.orbit")
    damper_cfg = params.pop("nutation_damper", None)
    damper = None if damper_cfg in (None, False) else construct(
        NutationDamperParams, {} if damper_cfg is True else damper_cfg,
        "model.params.nutation_damper")
    # checked before the crawl, which takes it as its own tether_length_m: an error names the
    # field the scenario wrote
    tether_length = BOUNDS.params["tether_length_m"].check(
        "model.params.tether_length_m",
        params.get("tether_length_m", ElevatorParams.tether_length_m))
    profile = length_profile(params.pop("length_profile", None), tether_length)
    return Elevator(construct(ElevatorParams, {**params, "orbit": orbit, "nutation_damper": damper,
                                               "length_profile": profile}, "model.params"))
