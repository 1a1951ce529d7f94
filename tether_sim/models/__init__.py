"""Pure physics models. No ROS import anywhere in this package.

Each model is its own module plus a `<model>_config.py` that builds it from a scenario's
`model.params`; `tether_base.registry.MODELS` names them. The protocol every model follows is
`tether_base.model.Model`.
"""

from tether_base.model import Model, StateSnapshot
from tether_base.registry import build_model
from tether_sim.models.dumbbell3d import Dumbbell3D, Dumbbell3DParams, DragParams, OrbitParams

__all__ = ["Model", "StateSnapshot", "Dumbbell3D", "Dumbbell3DParams", "DragParams",
           "OrbitParams", "build_model"]
