"""`pumping` built from a scenario's `model.params` (the registry entry points here)."""

from __future__ import annotations

from typing import Any

from tether_base.model import ModelPlug
from tether_base.registry import construct
from tether_sim.models.pumping import Pumping, PumpingParams

__all__ = ["build", "PLUG"]


def build(params: dict[str, Any]) -> Pumping:
    """{<PumpingParams fields>} (SI names; defaults: the thesis's mission case)."""
    return Pumping(construct(PumpingParams, dict(params or {}), "model.params"))


# the registry entry of model 'pumping' (tether_base.registry.MODELS)
PLUG = ModelPlug(name="pumping", build=build,
                 figures="tether_sim.analysis.pumping_plots:write_pumping_figures",
                 metrics="tether_sim.analysis.pumping_metrics:pumping_metrics")
