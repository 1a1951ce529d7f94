"""The bounds of `platform3d`'s initial state and parameters (tether_base.bounds): one table.

Read by the model (Platform3D.initial_state, Platform3DParams), by `tethersim check` and
campaigns through the PLUG, and by docs/scenario_keys.md. Imports no numba. Bounds that need
another value stay in the model: |phi|, |gamma| below attitude_limit_rad, the length above
min_length_m, min_length_m below reference_length_m, the inertias' triangle inequality.
"""

from __future__ import annotations

import math

from tether_base.bounds import (ANGLE_WHY, LIMIT_WHY, MASS_WHY, MU_WHY, NODE_WHY,
                                RATE_MAX_RAD_S, RATE_WHY, SPEED_MAX_M_S, SPEED_WHY, Bound,
                                ModelBounds, angle)
from tether_base.validation import MAX_MU_M3_S2, NODE_FLOAT_MAX

__all__ = ["BOUNDS"]

COORDINATE_ANGLES = ("theta", "alpha", "phi", "psi", "gamma")
_SINGULAR = angle("below the Euler-angle (phi) or tether-angle (gamma) singularity at 90 deg; "
                  "attitude_limit_rad too (checked with it)", limit_rad=math.pi / 2, strict=True)
_RATE = Bound(ge=-RATE_MAX_RAD_S, le=RATE_MAX_RAD_S, unit="rad/s", why=RATE_WHY)
_LENGTH = Bound(ge=-NODE_FLOAT_MAX, le=NODE_FLOAT_MAX, unit="m", why=NODE_WHY)


def _initial_state() -> dict[str, Bound]:
    table = {"length_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m",
                               why=NODE_WHY + "; above min_length_m (checked with it)"),
             "delta_length_m": _LENGTH,
             "length_rate_m_s": Bound(ge=-SPEED_MAX_M_S, le=SPEED_MAX_M_S, unit="m/s",
                                      why=SPEED_WHY)}
    for name in COORDINATE_ANGLES:
        table[f"{name}_rad"] = _SINGULAR if name in ("phi", "gamma") else angle()
        table[f"delta_{name}_rad"] = angle(ANGLE_WHY)
        table[f"{name}_dot_rad_s"] = _RATE
    return table


BOUNDS = ModelBounds(
    initial_state=_initial_state(),
    params={
        "platform_mass_kg": Bound(gt=0, le=NODE_FLOAT_MAX, unit="kg", why=MASS_WHY),
        "subsatellite_mass_kg": Bound(gt=0, le=NODE_FLOAT_MAX, unit="kg", why=MASS_WHY),
        **{f"{axis}_inertia_kg_m2": Bound(gt=0, le=NODE_FLOAT_MAX, unit="kg m^2",
                                          why="a rigid body's principal moment is positive")
           for axis in ("roll", "pitch", "yaw")},
        "reference_length_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m", why=NODE_WHY),
        "attachment_offset_roll_m": _LENGTH,
        "attachment_offset_pitch_m": _LENGTH,
        "orbit_rate_rad_s": Bound(gt=0, le=1.0, unit="rad/s",
                                  why="at most 1 rad/s, far above any orbit's rate (low Earth "
                                      "orbit: 1.2e-3 rad/s)"),
        "gravitational_parameter_m3_s2": Bound(gt=0, le=MAX_MU_M3_S2, unit="m^3/s^2",
                                               why=MU_WHY),
        "tension_max_N": Bound(gt=0, le=NODE_FLOAT_MAX, unit="N", why=LIMIT_WHY),
        "torque_max_Nm": Bound(gt=0, le=NODE_FLOAT_MAX, unit="N m", why=LIMIT_WHY),
        "attitude_limit_rad": Bound(gt=0, lt=math.pi / 2, unit="rad",
                                    why="below the Euler-angle singularity at 90 deg"),
        "min_length_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="m",
                              why="below reference_length_m (checked with it)"),
    },
)
