"""What every `tethersim` command shares, the built-in ones in cli.py and the studies a model
contributes (ModelPlug.studies): a scenario loaded with errors that name its file, and JSON of
metrics whose non-finite floats become null.
"""

from __future__ import annotations

import math

from tether_base.errors import ParameterError, ScenarioError

__all__ = ["json_safe", "load_scenario_naming_file"]


def json_safe(value):
    """`value` with nan and inf (at any depth of dicts and lists) as None: strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [json_safe(v) for v in value]
    return value


def load_scenario_naming_file(path: str):
    """The scenario of `path`; its errors name the file (one line, exit 2 in `tethersim`)."""
    from tether_base.scenario import load_scenario

    try:
        return load_scenario(path)
    except (ScenarioError, ParameterError) as exc:
        shown = path if len(path) <= 200 else path[:200] + "..."
        if shown not in str(exc):
            exc.args = (f"{shown}: {exc}",)  # str() of both error types is args[0]
        raise
