"""The bound of a scenario path, by model name: the campaign's check of its values.

`check_path_value("dumbbell3d", "initial_state.theta_deg", 1e300)` finds the model's table
(tether_base.bounds.ModelBounds, named by its plug) without building the model, and raises
BoundError naming the path, the value and the range. Apart from bounds.py because it reads
the registry, which reads the models, which read bounds.py.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from tether_base.bounds import Bound, ModelBounds
from tether_base.errors import ScenarioError
from tether_base.registry import load_path, model_plug

__all__ = ["model_bounds", "bound_of_path", "check_path_value"]


@lru_cache(maxsize=None)
def model_bounds(model_name: str) -> ModelBounds | None:
    """The table of a model by its registry name (its plug's `bounds` path), or None: an
    unknown model, or one without a table. Imports the plug, never builds the model."""
    try:
        plug = model_plug(model_name)
    except ScenarioError:
        return None
    if plug.bounds is None:
        return None
    table = load_path(plug.bounds, f"the bounds of model {model_name!r}")
    return table if isinstance(table, ModelBounds) else None


def bound_of_path(model_name: str, dotted_path: str) -> Bound | None:
    """The bound of a scenario path (`initial_state.theta_deg`, `model.params.orbit.
    eccentricity`) of a model, or None when the model's table has none for it."""
    table = model_bounds(model_name) if isinstance(model_name, str) else None
    if table is None or not isinstance(dotted_path, str):
        return None
    section, _, rest = dotted_path.partition(".")
    if section == "initial_state" and rest:
        return table.initial_key(rest)
    if dotted_path.startswith("model.params."):
        return table.param(dotted_path[len("model.params."):])
    return None


def check_path_value(model_name: str, dotted_path: str, value: Any) -> None:
    """BoundError (a ScenarioError) naming `dotted_path`, the value and its range when the
    value breaks the path's bound; nothing for a path without one (cheap: a table look-up)."""
    bound = bound_of_path(model_name, dotted_path)
    if bound is not None:
        bound.check(dotted_path, value)
