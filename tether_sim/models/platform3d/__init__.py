"""`platform3d`: a space platform with a tethered subsatellite (the engineering note).

model.py the parameters, equilibria and kernels; derivation.py the sympy generator of
generated.py; linear.py the note's nondimensional split and printed matrices; config.py the
build from a scenario's `model.params`; linear_report.py what `tethersim linearize` reports;
metrics.py, plots.py the note's measures and figures; lqr_study.py the `tethersim lqr-study`
study. docs/platform3d.md.
"""

from tether_base.model import ModelPlug
from tether_sim.models.lazy_exports import lazy_exports

_PACKAGE = "tether_sim.models.platform3d"


def _build(params):
    from tether_sim.models.platform3d.config import build

    return build(params)


PLUG = ModelPlug(name="platform3d", build=_build,
                 figures=f"{_PACKAGE}.plots:write_platform3d_figures",
                 metrics=f"{_PACKAGE}.metrics:platform3d_metrics",
                 linear_analysis=f"{_PACKAGE}.linear_report:linear_systems",
                 studies={"lqr-study": f"{_PACKAGE}.lqr_study:add_lqr_study_command"},
                 bounds=f"{_PACKAGE}.bounds:BOUNDS")

__getattr__, __dir__, _exported = lazy_exports(_PACKAGE, {
    "model": ("Platform3D", "Platform3DParams", "Equilibrium", "stationkeeping_equilibrium",
              "first_order_equilibrium", "in_plane_equilibrium_closed_form", "EARTH_MU"),
})
__all__ = ["PLUG", *_exported]
