"""`pumping`: orbit pumping by tether retrieval and deployment (Ferro Ardanuy 2017).

model.py the parameters, orbit elements and kernels; config.py the build from a scenario's
`model.params`; metrics.py, plots.py the thesis's stage table, measures and figures.
docs/pumping.md.
"""

from tether_base.model import ModelPlug
from tether_sim.models.lazy_exports import lazy_exports

_PACKAGE = "tether_sim.models.pumping"


def _build(params):
    from tether_sim.models.pumping.config import build

    return build(params)


PLUG = ModelPlug(name="pumping", build=_build,
                 figures=f"{_PACKAGE}.plots:write_pumping_figures",
                 metrics=f"{_PACKAGE}.metrics:pumping_metrics",
                 bounds=f"{_PACKAGE}.bounds:BOUNDS")

__getattr__, __dir__, _exported = lazy_exports(_PACKAGE, {
    "model": ("Pumping", "PumpingParams", "OrbitElements", "orbit_elements", "EARTH_MU_M3_S2",
              "EARTH_RADIUS_M", "STATE_NAMES"),
})
__all__ = ["PLUG", *_exported]
