"""Simulator core: integration over control periods with a zero-order hold, command gating,
run bookkeeping. Pure (no ROS), shared by the ROS sim node and the in-process runner."""

from tether_sim.core.integrator import IntegratorSettings, integrate_interval
from tether_sim.core.command_gate import CommandGate, FallbackPolicy, GateDecision
from tether_sim.core.plant import Plant

__all__ = [
    "IntegratorSettings",
    "integrate_interval",
    "CommandGate",
    "FallbackPolicy",
    "GateDecision",
    "Plant",
]
