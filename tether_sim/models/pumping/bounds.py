"""The bounds of `pumping`'s initial state and parameters (tether_base.bounds): one table.

Read by the model (Pumping.initial_state, PumpingParams), by `tethersim check` and campaigns
through the PLUG, and by docs/scenario_keys.md. Imports no numba. Bounds that need another
value stay in the model: both masses above earth_radius_m, the reference orbit above the
Earth (a run ends where l reaches min_length_m).
"""

from __future__ import annotations

import math

from tether_base.bounds import (LIMIT_WHY, MASS_WHY, MU_WHY, NODE_WHY, RATE_MAX_RAD_S, RATE_WHY,
                                SPEED_MAX_M_S, SPEED_WHY, Bound, ModelBounds, angle)
from tether_base.validation import MAX_MU_M3_S2, NODE_FLOAT_MAX

__all__ = ["BOUNDS"]

_RATE = Bound(ge=-RATE_MAX_RAD_S, le=RATE_MAX_RAD_S, unit="rad/s", why=RATE_WHY)
_SPEED = Bound(ge=-SPEED_MAX_M_S, le=SPEED_MAX_M_S, unit="m/s", why=SPEED_WHY)

BOUNDS = ModelBounds(
    initial_state={
        "r_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m",
                     why=NODE_WHY + "; both masses above earth_radius_m (checked with it)"),
        "theta_rad": angle("within 90 deg of the local vertical, where the gravity gradient "
                           "holds the rigid tether taut", limit_rad=math.pi / 2, strict=True),
        "l_m": Bound(ge=1e-3, le=NODE_FLOAT_MAX, unit="m",
                     why="from 1 mm, where tau/l and the libration equation's 1/l stay finite "
                         "(1e-300 m overflows); " + NODE_WHY),
        "nu_rad": angle(),
        "r_dot_m_s": _SPEED,
        "nu_dot_rad_s": _RATE,
        "theta_dot_rad_s": _RATE,
        "l_dot_m_s": _SPEED,
    },
    params={
        "upper_mass_kg": Bound(gt=0, le=NODE_FLOAT_MAX, unit="kg", why=MASS_WHY),
        "mass_factor": Bound(ge=1e-6, le=1e6, why="m2/m1 within a factor of 1e6 either way: "
                                                "the reduced mass m1 m2/M stays resolved"),
        "reel_time_constant_s": Bound(gt=0, le=1e6, unit="s",
                                      why="l_ddot = (u - l_dot)/tau divides by it"),
        "gravitational_parameter_m3_s2": Bound(gt=0, le=MAX_MU_M3_S2, unit="m^3/s^2",
                                               why=MU_WHY),
        "earth_radius_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m", why=NODE_WHY),
        "couple_max_N_m": Bound(gt=0, unit="N m", why=LIMIT_WHY),
        "reel_rate_max_m_s": Bound(gt=0, unit="m/s", why=LIMIT_WHY),
        "min_length_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m",
                              why="the libration equation divides by l"),
        "reference_orbit_radius_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m",
                                          why="above earth_radius_m (checked with it)"),
    },
)
