"""The bounds of `elevator`'s initial state and parameters (tether_base.bounds): one table.

Read by the model (Elevator.initial_state, the params' __post_init__), by `tethersim check` and
campaigns through the PLUG, and by docs/scenario_keys.md. Imports no numba. Bounds that need
another value stay in the model: the trolley within offset_limit_m, the perigee above the
Earth, the profile's lengths within tether_length_m, the crawl's stop before its last phase.
"""

from __future__ import annotations

from tether_base.bounds import (ECCENTRICITY_WHY, LIMIT_WHY, MASS_WHY, MU_WHY, NODE_WHY,
                                RATE_MAX_RAD_S, RATE_WHY, SPEED_MAX_M_S, SPEED_WHY, Bound,
                                ModelBounds, angle)
from tether_base.validation import MAX_MU_M3_S2, NODE_FLOAT_MAX

__all__ = ["BOUNDS"]

_RATE = Bound(ge=-RATE_MAX_RAD_S, le=RATE_MAX_RAD_S, unit="rad/s", why=RATE_WHY)
_CLOCK = Bound(ge=-NODE_FLOAT_MAX, le=NODE_FLOAT_MAX, unit="s",
               why="the manoeuvre clock is integrated: its spacing must stay far below a "
                   "control period (1.2e-4 s at 1e12 s; at 1e300 s, t + dt == t)")
_POSITIVE_M = Bound(gt=0, unit="m", why="a length is positive")

BOUNDS = ModelBounds(
    initial_state={
        "psi_rad": angle(),
        "alpha_rad": angle(),
        "gamma_rad": angle(),
        "x_m": Bound(ge=-NODE_FLOAT_MAX, le=NODE_FLOAT_MAX, unit="m",
                     why="within the travel limit offset_limit_m (checked with it)"),
        "psi_dot_rad_s": _RATE,
        "alpha_dot_rad_s": _RATE,
        "gamma_dot_rad_s": _RATE,
        "x_dot_m_s": Bound(ge=-SPEED_MAX_M_S, le=SPEED_MAX_M_S, unit="m/s", why=SPEED_WHY),
        "true_anomaly_rad": angle(),
        "time_s": _CLOCK,
    },
    params={
        "thrust_max_N": Bound(gt=0, unit="N", why=LIMIT_WHY),
        "offset_force_max_N": Bound(gt=0, unit="N", why=LIMIT_WHY),
        "wheel_torque_max_Nm": Bound(gt=0, unit="N m", why=LIMIT_WHY),
        **{f"{body}_mass_kg": Bound(gt=0, unit="kg", why=MASS_WHY)
           for body in ("station", "trolley", "elevator", "platform")},
        **{f"station_inertia_{axis}_kg_m2": Bound(gt=0, unit="kg m^2",
                                                  why="a rigid body's moment is positive")
           for axis in ("x", "y", "z")},
        "station_inertia_xy_kg_m2": Bound(unit="kg m^2"),
        "attachment_distance_m": _POSITIVE_M,
        "tether_length_m": _POSITIVE_M,
        "offset_limit_m": _POSITIVE_M,
        "tether_axial_stiffness_N": Bound(gt=0, unit="N", why="EA > 0: the elastic tension"),
        "orbit.altitude_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m", why=NODE_WHY),
        "orbit.earth_radius_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m", why=NODE_WHY),
        "orbit.gravitational_parameter_m3_s2": Bound(gt=0, le=MAX_MU_M3_S2, unit="m^3/s^2",
                                                     why=MU_WHY),
        "orbit.eccentricity": Bound(ge=0, lt=1, why=ECCENTRICITY_WHY),
        "nutation_damper.stiffness": Bound(ge=0, why="a damper's spring never pushes away"),
        "nutation_damper.damping": Bound(ge=0, why="a damper takes energy out"),
        "length_profile.crawl.tether_length_m": _POSITIVE_M,
        "length_profile.crawl.stop_distance_m": _POSITIVE_M,
        "length_profile.crawl.max_speed_m_s": Bound(gt=0, unit="m/s",
                                                    why="the crawl moves (its rate divides by it)"),
        "length_profile.crawl.exponential_fraction": Bound(
            gt=0, lt=0.5, why="the exponential phases at both ends fit in the tether"),
        "length_profile.crawl.start_time_s": _CLOCK,
    },
)
