"""The bounds of `multitether`'s initial state and parameters (tether_base.bounds): one table.

Read by the model (MultiTether.initial_state, MultiTetherParams and its per-tether overrides),
by `tethersim check` and campaigns through the PLUG, and by docs/scenario_keys.md. Imports no
numba. Bounds that need another value stay in the model: attachments within hub_radius_m,
an equilibrium for the spin (EA / L0 > m W^2), the inertia's definiteness.
"""

from __future__ import annotations

from tether_base.bounds import (LIMIT_WHY, MASS_WHY, SPEED_MAX_M_S, SPEED_WHY, Bound,
                                ModelBounds)
from tether_base.validation import NODE_FLOAT_MAX

__all__ = ["BOUNDS"]

LENGTH_MAX_M = 1e7  # the longest tether the model takes
LENGTH_MIN_M = 1e-3  # the shortest: the tension's EA (L - L0)/L0 and direction divide by it
_SPIN_WHY = "at most 100 rad/s (16 turns a second): the integrator's steps resolve the spin"
_LENGTH_WHY = "at most 1e7 m (the longest tether the model takes)"
_TETHER_WHY = ("from 1 mm, where EA (L - L0)/L0 and the tether's direction stay finite "
               "(1e-300 m divides by zero), to 1e7 m")
_TETHER = Bound(ge=LENGTH_MIN_M, le=LENGTH_MAX_M, unit="m", why=_TETHER_WHY)
_SPEED = Bound(ge=-SPEED_MAX_M_S, le=SPEED_MAX_M_S, unit="m/s", why=SPEED_WHY)
_OFFSET = Bound(ge=-LENGTH_MAX_M, le=LENGTH_MAX_M, unit="m", why=_LENGTH_WHY)
_FORCE = Bound(gt=0, le=NODE_FLOAT_MAX, unit="N", why=LIMIT_WHY)

BOUNDS = ModelBounds(
    initial_state={
        "spin_rate_rad_s": Bound(ge=-100.0, le=100.0, unit="rad/s", why=_SPIN_WHY),
        "tether_length_m": _TETHER,
        "radial_offset_m": _OFFSET,
        "tangential_offset_m": _OFFSET,
        "normal_offset_m": _OFFSET,
        "radial_rate_m_s": _SPEED,
        "slack_m": _OFFSET,
        "hub_velocity_x_m_s": _SPEED,
        "hub_velocity_y_m_s": _SPEED,
        "hub_velocity_z_m_s": _SPEED,
    },
    params={
        "hub_mass_kg": Bound(gt=0, le=NODE_FLOAT_MAX, unit="kg", why=MASS_WHY),
        "collector_mass_kg": Bound(gt=0, le=NODE_FLOAT_MAX, unit="kg", why=MASS_WHY),
        "hub_radius_m": Bound(gt=0, le=1e4, unit="m", why="a hub of at most 10 km"),
        "attachment_radius_m": Bound(gt=0, le=1e4, unit="m",
                                     why="within hub_radius_m (checked with it)"),
        "axial_stiffness_N": Bound(gt=0, le=NODE_FLOAT_MAX, unit="N",
                                   why="EA > 0: the elastic tension"),
        "damping_N_s_m": Bound(ge=0, le=NODE_FLOAT_MAX, unit="N s/m",
                               why="a damper takes energy out"),
        "unstretched_length_m": _TETHER,
        "spin_rate_rad_s": Bound(gt=0, le=100.0, unit="rad/s", why=_SPIN_WHY),
        "constraint_stabilisation_rate_1_s": Bound(
            gt=0, le=1e4, unit="1/s", why="Baumgarte's rate: faster costs steps, never accuracy"),
        "tension_max_N": _FORCE,
        "collector_force_max_N": _FORCE,
        "hub_force_max_N": _FORCE,
        "reel_rate_max_m_s": Bound(gt=0, le=1e4, unit="m/s", why=LIMIT_WHY),
        "hub_torque_max_N_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="N m", why=LIMIT_WHY),
    },
)
