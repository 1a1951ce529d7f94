"""`multitether` built from a scenario's `model.params` (the registry entry points here)."""

from __future__ import annotations

from typing import Any

from tether_base.model import ModelPlug
from tether_base.registry import construct
from tether_sim.models.multitether import MultiTether, MultiTetherParams

__all__ = ["build", "PLUG"]


def build(params: dict[str, Any]) -> MultiTether:
    """{<MultiTetherParams fields>} (SI names; defaults: four 100 kg collectors on 100 m
    tethers around a 1 t hub, 0.05 rad/s)."""
    return MultiTether(construct(MultiTetherParams, dict(params or {}), "model.params"))


# the registry entry of model 'multitether' (tether_base.registry.MODELS)
PLUG = ModelPlug(name="multitether", build=build,
                 figures="tether_sim.analysis.multitether_plots:write_multitether_figures",
                 metrics="tether_sim.analysis.multitether_metrics:multitether_metrics")
