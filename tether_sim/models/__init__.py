"""The project's models, one package each: `tether_sim/models/<name>/`. No ROS import here.

A package holds everything of its model (parameters, dynamics, generated code and its
derivation, linear analysis, metrics, plots, studies) and exports its `PLUG`
(tether_base.model.ModelPlug), through which generic code reaches all of it. `MODELS` is the
table of built-in models the registry reads (tether_base.registry.MODELS_TABLE): adding a
model is one folder and one line here, or one folder and an entry point.
"""

from tether_base.model import Model, StateSnapshot
from tether_base.registry import build_model
from tether_sim.models.lazy_exports import lazy_exports

# registry name -> import path of the model's plug
MODELS: dict[str, str] = {
    "dumbbell3d": "tether_sim.models.dumbbell3d:PLUG",
    "elevator": "tether_sim.models.elevator:PLUG",
    "platform3d": "tether_sim.models.platform3d:PLUG",
    "pumping": "tether_sim.models.pumping:PLUG",
    "multitether": "tether_sim.models.multitether:PLUG",
}

# the first model's classes, importable from here as before the packages
__getattr__, __dir__, _exported = lazy_exports("tether_sim.models.dumbbell3d", {
    "model": ("Dumbbell3D", "Dumbbell3DParams", "DragParams", "OrbitParams"),
})
__all__ = ["MODELS", "Model", "StateSnapshot", "build_model", *_exported]
