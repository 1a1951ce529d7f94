"""The model of a scenario file, for nodes that need the model but not the run (a controller
designing on the model's linearization): read without the simulator's scenario parser.

    model, x0 = load_model_from_scenario("config/scenarios/<scenario>.yaml")
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from tether_base.errors import ScenarioError
from tether_base.scenario_yaml import load_yaml, read_scenario_text
from tether_base.validation import number
from tether_base.registry import build_model

__all__ = ["load_model_from_scenario", "initial_state_kwargs"]


def initial_state_kwargs(spec: dict[str, Any]) -> dict[str, float]:
    """Scenario initial-state keys to model keyword arguments; *_deg keys become *_rad."""
    out = {}
    for key, value in spec.items():
        value = number(f"initial_state.{key}", value)
        if key.endswith("_deg"):
            out[key[:-4] + "_rad"] = math.radians(value)
        elif key.endswith("_deg_s"):
            out[key[:-6] + "_rad_s"] = math.radians(value)
        else:
            out[key] = float(value)
    return out


def load_model_from_scenario(path: str | Path):
    """(model, initial state vector) of a scenario file's model and initial_state sections."""
    # the simulator's rules for the file: regular, UTF-8, <= 1 MB, no aliases or duplicate keys
    raw = load_yaml(read_scenario_text(path), str(path))
    if not isinstance(raw, dict) or not isinstance(raw.get("model"), dict):
        raise ScenarioError(f"{path}: no model section")
    model = build_model(raw["model"].get("name"), raw["model"].get("params") or {})
    try:
        x0 = model.initial_state(**initial_state_kwargs(raw.get("initial_state") or {}))
    except TypeError as exc:
        raise ScenarioError(f"initial_state: {exc}") from None
    return model, x0
