"""Errors of the control laws: a gain or limit outside its range names the parameter."""

from tether_sim.errors import ParameterError

__all__ = ["ParameterError"]
