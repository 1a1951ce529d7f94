"""Controller names known to scenarios, and how each is built from `controller.params`."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from tether_control.lyapunov import CHANNELS, LyapunovController, LyapunovGains, LyapunovParams
from tether_base.errors import ScenarioError

__all__ = ["CONTROLLERS", "build_controller", "lyapunov_params_from"]


def lyapunov_params_from(params: dict[str, Any], model) -> LyapunovParams:
    """LyapunovParams from a flat or nested mapping; mass and mean motion default to the model's."""
    params = dict(params)
    gains = params.pop("gains", None)
    flat_gains = {k: params.pop(k) for k in ("k1", "k2", "k3", "k4") if k in params}
    if gains is not None and flat_gains:
        raise ScenarioError("controller.params: give gains either as a 'gains' mapping or as k1..k4")
    gains = gains if gains is not None else (flat_gains or None)
    known = {f.name for f in dataclasses.fields(LyapunovParams)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ScenarioError(f"controller.params: unknown field(s) {unknown}; known: {sorted(known | {'k1', 'k2', 'k3', 'k4'})}")
    if gains is not None:
        missing = sorted({"k1", "k2", "k3", "k4"} - set(gains))
        if missing:
            raise ScenarioError(f"controller.params.gains: missing {missing}")
        gains = LyapunovGains(**{k: float(v) for k, v in gains.items()})
    # the model supplies what the scenario leaves out; a node without a model gives both
    if "subsatellite_mass_kg" not in params:
        params["subsatellite_mass_kg"] = model.params.subsatellite_mass_kg
    if "mean_motion_rad_s" not in params:
        params["mean_motion_rad_s"] = model.params.orbit.mean_motion_rad_s
    return LyapunovParams(gains=gains, **params)


def _build_lyapunov(params: dict[str, Any], model) -> LyapunovController:
    if tuple(model.input_names) != CHANNELS:
        raise ScenarioError(
            f"controller lyapunov commands {list(CHANNELS)} but model {model.name} takes "
            f"{list(model.input_names)}: set model.params.reel_mode: tension")
    return LyapunovController(lyapunov_params_from(params, model))


def _build_elevator_lqr(params: dict[str, Any], model):
    from tether_control.elevator_lqr import ElevatorLqrController, ElevatorLqrParams

    if getattr(model, "name", None) != "elevator":
        raise ScenarioError(f"controller lqr is designed for the elevator model, not {model.name}")
    known = {f.name for f in dataclasses.fields(ElevatorLqrParams)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ScenarioError(f"controller.params: unknown field(s) {unknown}; known: {sorted(known)}")
    return ElevatorLqrController(ElevatorLqrParams(**params), model)


def _build_hybrid(params: dict[str, Any], model):
    """{threshold_l1_m, blend_time_s, thruster: {lqr params}, offset: {lqr params}}."""
    from tether_control.hybrid_switch import HybridLqrController, HybridSwitchParams

    params = dict(params)
    thruster_cfg = {"input_set": "thruster", **dict(params.pop("thruster", {}) or {})}
    offset_cfg = {"input_set": "offset_thruster", **dict(params.pop("offset", {}) or {})}
    known = {"threshold_l1_m", "blend_time_s"}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ScenarioError(f"controller.params: unknown field(s) {unknown}; known: "
                            f"{sorted(known | {'thruster', 'offset'})}")
    switch = HybridSwitchParams(tether_length_m=model.params.tether_length_m, **params)
    return HybridLqrController(switch, _build_elevator_lqr(thruster_cfg, model),
                               _build_elevator_lqr(offset_cfg, model), model)


CONTROLLERS: dict[str, Callable[[dict[str, Any], Any], Any]] = {
    "lyapunov": _build_lyapunov,
    "lqr": _build_elevator_lqr,
    "hybrid": _build_hybrid,
}


def build_controller(name: str, params: dict[str, Any], model):
    try:
        builder = CONTROLLERS[name]
    except KeyError:
        raise ScenarioError(f"controller.name = {name!r} is not a known controller; known: {sorted(CONTROLLERS)}") from None
    return builder(params or {}, model)
