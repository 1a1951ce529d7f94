"""The bounds of `elevator`'s initial state and parameters (tether_base.bounds): one table.

Read by the model (Elevator.initial_state, the params' __post_init__), by `tethersim check` and
campaigns through the PLUG, and by docs/scenario_keys.md. Imports no numba. Bounds that need
another value stay in the model: the trolley within offset_limit_m, the perigee above the
Earth, the profile's lengths within tether_length_m, the crawl's stop before its last phase.
"""

from __future__ import annotations

from tether_base.bounds import (EA_MAX_N, EA_WHY, ECCENTRICITY_WHY, LIMIT_WHY, MU_WHY,
                                NODE_WHY, RATE_MAX_RAD_S, RATE_WHY, SPEED_MAX_M_S, SPEED_WHY,
                                Bound, ModelBounds, angle)
from tether_base.validation import MAX_MU_M3_S2, NODE_FLOAT_MAX

__all__ = ["BOUNDS"]

_RATE = Bound(ge=-RATE_MAX_RAD_S, le=RATE_MAX_RAD_S, unit="rad/s", why=RATE_WHY)
# the model's gravity is the binomial expansion in rho/r_c kept to the 1/r_c^3 terms (notes
# 3.2): a length must stay far below the orbit radius (6.8e6 m at the paper's 400 km)
LENGTH_MAX_M = 1e5
SEGMENT_MIN_M = 1.0  # the shortest segment l1 or l2: the trolley's and the elevator's size
_EXPANSION = ("the gravity is expanded in rho/r_c to the 1/r_c^3 terms: the next term is "
              "rho/r_c of them, 1.5 % at 100 km in a 400 km orbit (the paper's tether is 10 km)")
_SEGMENT = Bound(ge=SEGMENT_MIN_M, le=LENGTH_MAX_M, unit="m",
                 why="from 1 m, about the bodies' own size (at 1 mm the segment's swing outran "
                     "the integrator's 1e5 steps of a control period within 100 s), to 100 km: "
                     + _EXPANSION)
_MASS = Bound(ge=1.0, le=NODE_FLOAT_MAX, unit="kg",
              why="from 1 kg (a 1 g elevator or platform beside the 200 t station leaves its "
                  "swing too fast for the integrator's 1e5 steps of a control period; 1e-20 kg "
                  "makes the mass matrix singular) to 1e12 kg, a node parameter's largest (at "
                  "1e20 kg the integrator finds no step)")
# the damper acts as alpha'' + C thetadot alpha' + K thetadot^2 alpha: C thetadot is its rate
# and sqrt(K) thetadot its frequency, which the explicit integrator steps a fraction of
_DAMPER_RATE_WHY = ("C thetadot is the damper's rate: at most 1e4 times the orbit rate, 11 /s "
                    "in the paper's orbit (which takes C = 10), the rate bound of a libration "
                    "(RATE_MAX_RAD_S): the integrator steps a fraction of 1/(C thetadot), and at "
                    "1e8 a control period's 1e5 steps run out at once")
_DAMPER_SPRING_WHY = ("sqrt(K) thetadot is the damper spring's frequency: at most 1e4 times the "
                      "orbit rate (K <= 1e8), 11 rad/s in the paper's orbit, the rate bound of a "
                      "libration (RATE_MAX_RAD_S), which the integrator's steps resolve")
CRAWL_SPEED_MIN_M_S, CRAWL_SPEED_MAX_M_S = 0.01, 20.0
_CRAWL_SPEED_WHY = ("from 1 cm/s (a 10 km crawl in 1e6 s, 180 orbits): slower, the phases "
                    "outlast any run and the LQR gain schedule built over them costs minutes "
                    "before the first step (1e-6 m/s: over 10 minutes); to 20 m/s: a faster "
                    "crawl ends at the station with its segment spun up (the elevator's "
                    "angular momentum kept while l1 falls 100-fold, faster than the gravity "
                    "gradient takes it out: at 100 m/s alpha_dot reached 675 rad/s, past what "
                    "the integrator steps; 20 m/s runs every shipped crawl to its end, twice "
                    "the speed campaign's fastest)")
_CLOCK = Bound(ge=-NODE_FLOAT_MAX, le=NODE_FLOAT_MAX, unit="s",
               why="the manoeuvre clock is integrated: its spacing must stay far below a "
                   "control period (1.2e-4 s at 1e12 s; at 1e300 s, t + dt == t)")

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
        **{f"{body}_mass_kg": _MASS for body in ("station", "trolley", "elevator", "platform")},
        **{f"station_inertia_{axis}_kg_m2": Bound(
            gt=0, le=NODE_FLOAT_MAX, unit="kg m^2",
            why="a rigid body's moment is positive; at most a node parameter's largest (1e300 "
                "left the LQR design NaN)")
           for axis in ("x", "y", "z")},
        "station_inertia_xy_kg_m2": Bound(
            unit="kg m^2", why="abs(Ixy) < sqrt(Ix Iy): a positive definite inertia (checked "
                               "with them; 1e300 integrated to a non-finite state)"),
        "attachment_distance_m": Bound(gt=0, le=LENGTH_MAX_M, unit="m", why=_EXPANSION),
        "tether_length_m": Bound(ge=2 * SEGMENT_MIN_M, le=LENGTH_MAX_M, unit="m",
                                 why="room for both segments of at least 1 m (l1 + l2 <= "
                                     "tether_length_m); at most 100 km: " + _EXPANSION),
        "offset_limit_m": Bound(ge=1.0, le=LENGTH_MAX_M, unit="m",
                                why="a track at least the trolley's own size (1 m), at most "
                                    "100 km: " + _EXPANSION),
        "tether_axial_stiffness_N": Bound(gt=0, le=EA_MAX_N, unit="N", why=EA_WHY),
        "orbit.altitude_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m", why=NODE_WHY),
        "orbit.earth_radius_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m", why=NODE_WHY),
        "orbit.gravitational_parameter_m3_s2": Bound(gt=0, le=MAX_MU_M3_S2, unit="m^3/s^2",
                                                     why=MU_WHY),
        "orbit.eccentricity": Bound(ge=0, lt=1, why=ECCENTRICITY_WHY),
        "nutation_damper.stiffness": Bound(ge=0, le=1e8,
                                           why="a damper's spring never pushes away; "
                                               + _DAMPER_SPRING_WHY),
        "nutation_damper.damping": Bound(ge=0, le=1e4,
                                         why="a damper takes energy out; " + _DAMPER_RATE_WHY),
        "length_profile.constant": _SEGMENT,
        "length_profile.crawl.tether_length_m": Bound(
            gt=0, le=LENGTH_MAX_M, unit="m",
            why="longer than its exponential phases' stop (stop_distance_m < "
                "exponential_fraction tether_length_m, checked with it); at most 100 km: "
                + _EXPANSION),
        "length_profile.crawl.stop_distance_m": Bound(
            ge=SEGMENT_MIN_M, le=LENGTH_MAX_M, unit="m",
            why="the shortest segment, as length_profile.constant: at least 1 m"),
        "length_profile.crawl.max_speed_m_s": Bound(ge=CRAWL_SPEED_MIN_M_S,
                                                    le=CRAWL_SPEED_MAX_M_S, unit="m/s",
                                                    why=_CRAWL_SPEED_WHY),
        "length_profile.crawl.exponential_fraction": Bound(
            gt=0, lt=0.5, why="the exponential phases at both ends fit in the tether"),
        "length_profile.crawl.start_time_s": _CLOCK,
    },
)
