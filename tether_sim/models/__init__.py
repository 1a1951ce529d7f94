"""Pure physics models. No ROS import anywhere in this package."""

from tether_sim.models.base import Model, StateSnapshot
from tether_sim.models.dumbbell3d import Dumbbell3D, Dumbbell3DParams, DragParams, OrbitParams
from tether_sim.models.registry import MODELS, build_model

__all__ = [
    "Model",
    "StateSnapshot",
    "Dumbbell3D",
    "Dumbbell3DParams",
    "DragParams",
    "OrbitParams",
    "MODELS",
    "build_model",
]
