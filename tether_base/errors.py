"""Errors raised by the simulator core, the models and the scenario loader.

Every error names the offending field and what is allowed, so a user can fix the input
without reading the code. Callers that catch generically can rely on the builtin bases.
"""

from __future__ import annotations

__all__ = ["ParameterError", "ScenarioError", "SimulationError"]


class ParameterError(ValueError):
    """A model or controller parameter is outside its allowed range."""

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is not allowed: must be {allowed}")


class ScenarioError(ValueError):
    """A scenario file is malformed or names something that does not exist."""


class SimulationError(RuntimeError):
    """The integration failed (step size underflow, non-finite state)."""
