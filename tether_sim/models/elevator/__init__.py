"""`elevator`: a tethered elevator on a space station (Modi, Bachmann & Misra 1993).

model.py the parameters, length profiles and kernels; derivation.py the sympy generator of
generated.py; crawl_profile.py the paper's crawl manoeuvre; inputs.py the actuator sets;
config.py the build from a scenario's `model.params`; linear_report.py what `tethersim
linearize` reports; metrics.py, plots.py the paper's measures and figures; poles.py the
`tethersim poles` study. docs/elevator.md.
"""

from tether_base.model import ModelPlug
from tether_sim.models.lazy_exports import lazy_exports

_PACKAGE = "tether_sim.models.elevator"


def _build(params):
    from tether_sim.models.elevator.config import build

    return build(params)


PLUG = ModelPlug(name="elevator", build=_build,
                 figures=f"{_PACKAGE}.plots:write_elevator_figures",
                 metrics=f"{_PACKAGE}.metrics:elevator_metrics",
                 linear_analysis=f"{_PACKAGE}.linear_report:linear_systems",
                 studies={"poles": f"{_PACKAGE}.poles:add_poles_command"},
                 bounds=f"{_PACKAGE}.bounds:BOUNDS")

__getattr__, __dir__, _exported = lazy_exports(_PACKAGE, {
    "model": ("Elevator", "ElevatorParams", "ElevatorOrbitParams", "NutationDamperParams",
              "LengthProfile", "PROFILE_RECORD", "crawl_tensions", "equilibrium_tensions"),
    "crawl_profile": ("CrawlProfile",),
    "inputs": ("INPUT_SETS",),
})
__all__ = ["PLUG", *_exported]
