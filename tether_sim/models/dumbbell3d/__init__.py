"""`dumbbell3d`: a subsatellite on an elastic tether below a base satellite (Abel 2006).

model.py the parameters and kernels, config.py the build from a scenario's `model.params`,
metrics.py and plots.py the thesis's measures and figure layouts; docs/dumbbell3d.md.
"""

from tether_base.model import ModelPlug
from tether_sim.models.lazy_exports import lazy_exports

_PACKAGE = "tether_sim.models.dumbbell3d"


def _build(params):
    from tether_sim.models.dumbbell3d.config import build

    return build(params)


PLUG = ModelPlug(name="dumbbell3d", build=_build,
                 figures=f"{_PACKAGE}.plots:write_dumbbell3d_figures",
                 metrics=f"{_PACKAGE}.metrics:dumbbell3d_metrics",
                 bounds=f"{_PACKAGE}.bounds:BOUNDS")

__getattr__, __dir__, _exported = lazy_exports(_PACKAGE, {
    # the kernels too: the campaign's compiled batch reads them (tether_sim.campaign.batch_data)
    "model": ("Dumbbell3D", "Dumbbell3DParams", "DragParams", "OrbitParams", "EARTH_MU_ABEL",
              "I_R", "I_L", "tether_tension", "jacobi_integral"),
})
__all__ = ["PLUG", *_exported]
