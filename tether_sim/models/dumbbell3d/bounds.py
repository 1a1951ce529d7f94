"""The bounds of `dumbbell3d`'s initial state and parameters (tether_base.bounds): one table.

Read by the model (Dumbbell3D.initial_state, the params' __post_init__), by `tethersim check`
and campaigns through the PLUG, and by docs/scenario_keys.md. Imports no numba.
"""

from __future__ import annotations

import math

from tether_base.bounds import (EA_MAX_N, EA_WHY, ECCENTRICITY_WHY, LIMIT_WHY, MU_WHY,
                                NODE_WHY, RATE_MAX_RAD_S, RATE_WHY, SPEED_MAX_M_S, SPEED_WHY,
                                Bound, ModelBounds, angle)
from tether_base.validation import MAX_MU_M3_S2, NODE_FLOAT_MAX

__all__ = ["BOUNDS"]

# the separation: from about the subsatellite's own size (2.01 m^2 of area, 1.6 m across) to a
# space elevator's length (past geostationary altitude)
_LENGTH = Bound(ge=1.0, le=1.0e8, unit="m",
                why="from about the subsatellite's own size, where 1/r and 1/r^2 of the "
                    "equations stay finite (1e-300 m divides by zero), to a space elevator's "
                    "length: the gravity gradient is expanded for r << the orbit radius")
_MASS_WHY = ("from 1 g (the equations divide the forces by m: the 1 kN tension_max_N on "
             "1e-300 kg is 1e303 m/s^2) to 100 t: the base, which is not modelled, follows its "
             "Keplerian orbit whatever the tether pulls, so it must be far heavier than the "
             "subsatellite (the ISS: 420 t; at 1e308 kg the controller's commands overflowed)")
_RATE = Bound(ge=-RATE_MAX_RAD_S, le=RATE_MAX_RAD_S, unit="rad/s", why=RATE_WHY)

BOUNDS = ModelBounds(
    initial_state={
        "theta_rad": angle(),
        "phi_rad": angle("cos(phi) > 0: the equations divide by cos^2(phi), singular at "
                         "+/-90 deg", limit_rad=math.pi / 2, strict=True),
        "r_m": _LENGTH,
        "theta_dot_rad_s": _RATE,
        "phi_dot_rad_s": _RATE,
        "r_dot_m_s": Bound(ge=-SPEED_MAX_M_S, le=SPEED_MAX_M_S, unit="m/s", why=SPEED_WHY),
        "true_anomaly_rad": angle(),
        "unstretched_length_m": Bound(ge=1.0, le=1.0e8, unit="m",
                                      why="as r_m: the tension EA (r - l)/l divides by l"),
    },
    params={
        "subsatellite_mass_kg": Bound(ge=1e-3, le=1e5, unit="kg", why=_MASS_WHY),
        "tether_axial_stiffness_N": Bound(gt=0, le=EA_MAX_N, unit="N", why=EA_WHY),
        "tension_max_N": Bound(gt=0, unit="N", why=LIMIT_WHY),
        "thrust_max_N": Bound(gt=0, unit="N", why=LIMIT_WHY),
        "reel_rate_max_m_s": Bound(gt=0, unit="m/s", why=LIMIT_WHY),
        "orbit.gravitational_parameter_m3_s2": Bound(gt=0, le=MAX_MU_M3_S2, unit="m^3/s^2",
                                                     why=MU_WHY),
        "orbit.earth_radius_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m", why=NODE_WHY),
        "orbit.semi_major_axis_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m",
                                         why=NODE_WHY + "; the perigee above earth_radius_m"),
        "orbit.eccentricity": Bound(ge=0, lt=1, why=ECCENTRICITY_WHY),
        "drag.reference_density_kg_m3": Bound(gt=0, unit="kg/m^3",
                                              why="an atmosphere's density is positive"),
        "drag.reference_altitude_m": Bound(unit="m"),
        "drag.scale_height_m": Bound(gt=0, unit="m",
                                     why="the density exp((h_ref - h)/h0) divides by it"),
        "drag.tether_diameter_m": Bound(gt=0, unit="m", why="a tether has a width"),
        "drag.subsatellite_area_m2": Bound(gt=0, unit="m^2", why="a body has an area"),
        "drag.subsatellite_drag_coefficient": Bound(ge=0, why="drag never pushes"),
        "drag.tether_drag_coefficient": Bound(ge=0, why="drag never pushes"),
    },
)
