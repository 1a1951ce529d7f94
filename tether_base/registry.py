"""Every model and controller a scenario can name, as import paths.

A scenario's `model.name` / `controller.name` is looked up, in order:
1. the built-in tables below (one line per model or controller of the project);
2. Python entry points of the groups `tethersim.models` / `tethersim.controllers` (an
   installed package of a user's own registers there);
3. a `package.module:attribute` path (a module on PYTHONPATH; the ROS runner passes its
   PYTHONPATH on to the nodes, so the same path works in every process).

A model entry points at a `tether_base.model.ModelPlug`, a controller entry at a
`tether_base.wiring.ControllerPlug`. Entries are import paths, not imports, so neither
`tether_sim` nor `tether_control` imports the other: each is loaded when a scenario names it.
"""

from __future__ import annotations

import dataclasses
import importlib
from importlib.metadata import entry_points
from typing import Any

from tether_base.errors import ScenarioError

__all__ = ["MODELS", "CONTROLLERS", "model_plug", "find_model_plug", "controller_plug",
           "build_model", "load_path", "construct"]

MODELS: dict[str, str] = {
    "dumbbell3d": "tether_sim.models.dumbbell3d_config:PLUG",
    "elevator": "tether_sim.models.elevator_config:PLUG",
    "platform3d": "tether_sim.models.platform3d_config:PLUG",
    "pumping": "tether_sim.models.pumping_config:PLUG",
    "multitether": "tether_sim.models.multitether_config:PLUG",
}

CONTROLLERS: dict[str, str] = {
    "lyapunov": "tether_control.nodes.lyapunov_controller:PLUG",
    "lqr": "tether_control.nodes.lqr_controller:PLUG",
    "hybrid": "tether_control.nodes.hybrid_switch:PLUG",
    "external": "tether_control.external:PLUG",
    "platform_lqr": "tether_control.nodes.platform_lqr:PLUG",
    "pumping": "tether_control.nodes.pumping:PLUG",
    "prescribed_motion": "tether_control.nodes.prescribed_motion:PLUG",
}


def _load(path: str, what: str):
    module_name, _, attribute = path.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ScenarioError(f"{what}: cannot import {module_name!r} ({exc})") from None
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise ScenarioError(f"{what}: module {module_name!r} has no {attribute!r}") from None


def _resolve(name: Any, table: dict[str, str], group: str, what: str, plug_class: type):
    plug = _lookup(name, table, group, what)
    if not isinstance(plug, plug_class):
        raise ScenarioError(f"{what} = {name!r} names {type(plug).__name__}, not a "
                            f"{plug_class.__module__}.{plug_class.__name__}")
    return plug


def _lookup(name: Any, table: dict[str, str], group: str, what: str):
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{what} = {name!r}: must be a non-empty string")
    if name in table:
        return _load(table[name], what)
    for ep in entry_points(group=group):
        if ep.name == name:
            return ep.load()
    if ":" in name:
        return _load(name, what)
    known = sorted(table) + sorted(ep.name for ep in entry_points(group=group))
    raise ScenarioError(f"{what} = {name!r} is not a known {what.split('.')[0]}; known: {known} "
                        "(or 'package.module:attribute' of your own)")


def model_plug(name: str):
    from tether_base.model import ModelPlug

    return _resolve(name, MODELS, "tethersim.models", "model.name", ModelPlug)


def find_model_plug(*names: str | None):
    """The plug of the first of `names` that resolves (e.g. TetherState.model, then the
    scenario's model.name), or None: analysis then falls back to what every model has."""
    for name in names:
        if name:
            try:
                return model_plug(name)
            except ScenarioError:
                continue
    return None


def load_path(path: str, what: str = "import path"):
    """The object an 'package.module:attribute' path names."""
    return _load(path, what)


def controller_plug(name: str):
    from tether_base.wiring import ControllerPlug

    return _resolve(name, CONTROLLERS, "tethersim.controllers", "controller.name", ControllerPlug)


def build_model(name: str, params: dict | None):
    """Model instance of a scenario's model section."""
    return model_plug(name).build(dict(params or {}))


def construct(cls, values: Any, where: str):
    """A frozen params dataclass from a mapping, rejecting unknown keys by name."""
    if values is None:
        values = {}
    if not isinstance(values, dict):
        raise ScenarioError(f"{where} must be a mapping, got {type(values).__name__}")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ScenarioError(f"{where}: unknown field(s) {unknown}; known: {sorted(known)}")
    return cls(**values)
