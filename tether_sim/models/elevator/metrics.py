"""Metrics of an elevator run (added to the generic ones of tether_sim.analysis.metrics)."""

from __future__ import annotations

from typing import Any

from tether_sim.analysis.run_data import RunData

__all__ = ["elevator_metrics"]


def elevator_metrics(data: RunData, scenario, model) -> dict[str, Any]:
    """The end of the prescribed manoeuvre (start of the profile's last, resting phase)."""
    profile = model.params.profile
    return {"manoeuvre_end_s": float(profile.phases[-1][0])} if len(profile.phases) > 1 else {}
