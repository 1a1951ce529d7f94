"""Every model and controller a scenario can name, as import paths.

A scenario's `model.name` / `controller.name` is looked up, in order:
1. the built-in tables, which live with the code they name: `MODELS_TABLE` and
   `CONTROLLERS_TABLE` are the import paths of those tables (name -> plug path);
2. Python entry points of the groups `tethersim.models` / `tethersim.controllers` (an
   installed package of a user's own registers there);
3. a `package.module:attribute` path (a module on PYTHONPATH; the ROS runner passes its
   PYTHONPATH on to the nodes, so the same path works in every process).

A model entry points at a `tether_base.model.ModelPlug`, a controller entry at a
`tether_base.wiring.ControllerPlug`. Entries are import paths, not imports, so this layer
names no model or controller and neither `tether_sim` nor `tether_control` imports the other:
each is loaded when a scenario names it.
"""

from __future__ import annotations

import dataclasses
import importlib
import warnings
from importlib.metadata import entry_points
from typing import Any

from tether_base.errors import ScenarioError

__all__ = ["MODELS_TABLE", "CONTROLLERS_TABLE", "MODEL_GROUP", "CONTROLLER_GROUP",
           "builtin_models", "builtin_controllers", "model_plug", "find_model_plug",
           "model_plugs", "model_studies", "controller_plug", "build_model", "load_path",
           "construct"]

MODELS_TABLE = "tether_sim.models:MODELS"
CONTROLLERS_TABLE = "tether_control:CONTROLLERS"
MODEL_GROUP = "tethersim.models"
CONTROLLER_GROUP = "tethersim.controllers"


def builtin_models() -> dict[str, str]:
    """The project's models: registry name -> import path of its plug."""
    return _load(MODELS_TABLE, "the built-in model table")


def builtin_controllers() -> dict[str, str]:
    """The project's controllers: registry name -> import path of its plug."""
    return _load(CONTROLLERS_TABLE, "the built-in controller table")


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

    return _resolve(name, builtin_models(), MODEL_GROUP, "model.name", ModelPlug)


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


def model_plugs() -> list:
    """The plug of every built-in model, then of every installed one (entry points); an
    entry point that fails to load is skipped with a warning, so one broken package does not
    take the command line down."""
    from tether_base.model import ModelPlug

    plugs = [_load(path, f"model {name!r}") for name, path in builtin_models().items()]
    for ep in entry_points(group=MODEL_GROUP):
        try:
            plug = ep.load()
        except Exception as exc:  # noqa: BLE001 -- a user's package: report, go on
            warnings.warn(f"entry point {ep.name!r} of {MODEL_GROUP}: cannot load ({exc})")
            continue
        if isinstance(plug, ModelPlug):
            plugs.append(plug)
    return plugs


def model_studies() -> dict[str, str]:
    """Command name -> import path of every model's studies (ModelPlug.studies), for the
    command line; two models contributing one name is an error."""
    studies: dict[str, str] = {}
    owner: dict[str, str] = {}
    for plug in model_plugs():
        for command, path in plug.studies.items():
            if command in studies:
                raise ScenarioError(f"study {command!r} of model {plug.name!r}: model "
                                    f"{owner[command]!r} already has a study of that name")
            studies[command], owner[command] = path, plug.name
    return studies


def load_path(path: str, what: str = "import path"):
    """The object an 'package.module:attribute' path names."""
    return _load(path, what)


def controller_plug(name: str):
    from tether_base.wiring import ControllerPlug

    return _resolve(name, builtin_controllers(), CONTROLLER_GROUP, "controller.name",
                    ControllerPlug)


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
