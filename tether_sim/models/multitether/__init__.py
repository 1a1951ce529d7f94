"""`multitether`: a rigid hub with N tethered collectors (the interferometer report).

model.py the parameters, prescriptions and the model; dynamics.py the compiled kernels (the
O(N) constrained solver); config.py the build from a scenario's `model.params`; metrics.py,
plots.py the measures and figures. docs/multitether.md.
"""

from tether_base.model import ModelPlug
from tether_sim.models.lazy_exports import lazy_exports

_PACKAGE = "tether_sim.models.multitether"


def _build(params):
    from tether_sim.models.multitether.config import build

    return build(params)


PLUG = ModelPlug(name="multitether", build=_build,
                 figures=f"{_PACKAGE}.plots:write_multitether_figures",
                 metrics=f"{_PACKAGE}.metrics:multitether_metrics",
                 bounds=f"{_PACKAGE}.bounds:BOUNDS")

__getattr__, __dir__, _exported = lazy_exports(_PACKAGE, {
    "model": ("MultiTether", "MultiTetherParams", "Prescription", "parse_prescriptions", "LAWS",
              "elastic_equilibrium_length"),
})
__all__ = ["PLUG", *_exported]
