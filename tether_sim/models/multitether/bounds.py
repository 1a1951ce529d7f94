"""The bounds of `multitether`'s initial state and parameters (tether_base.bounds): one table.

Read by the model (MultiTether.initial_state, MultiTetherParams and its per-tether overrides),
by `tethersim check` and campaigns through the PLUG, and by docs/scenario_keys.md. Imports no
numba. Bounds that need another value stay in the model: attachments within hub_radius_m,
an equilibrium for the spin (EA / L0 > m W^2), the inertia's definiteness.
"""

from __future__ import annotations

from tether_base.bounds import (LIMIT_WHY, MASS_WHY, NODE_WHY, SPEED_MAX_M_S, SPEED_WHY, Bound,
                                ModelBounds, angle)
from tether_base.validation import NODE_FLOAT_MAX

__all__ = ["BOUNDS", "PRESCRIBED", "PRESCRIBED_RATE", "PROFILE_PARAMS"]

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
HUB_RADIUS_MAX_M = 1e4
SPIN_MAX_RAD_S = 100.0

# a prescription's profile (model.params.prescription, or the prescribed_motion controller's):
# the values its coordinate takes, bounded as that coordinate is, and its largest rate
# (_RATES); keyed by what they bound, in words (no campaign path names them)
_VALUES = ("the values it takes (value, start_value, end_value, offset +/- amplitude, "
           "coefficients[0]) ")
PRESCRIBED = {
    "length": Bound(ge=LENGTH_MIN_M, le=LENGTH_MAX_M, unit="m",
                    why=_VALUES + "as a tether's: " + _TETHER_WHY),
    "radius": Bound(ge=LENGTH_MIN_M, le=LENGTH_MAX_M + HUB_RADIUS_MAX_M, unit="m",
                    why=_VALUES + "as a collector's distance from the hub's centre: from 1 mm "
                                  "(0 divided by zero) to the longest tether on the widest hub"),
    "spin": Bound(ge=-SPIN_MAX_RAD_S, le=SPIN_MAX_RAD_S, unit="rad/s",
                  why=_VALUES + "as the hub's spin: " + _SPIN_WHY),
}
_RATES = ("its largest rate (smoothstep 1.875 abs(end_value - start_value) / (end_s - "
          "start_s), sinusoid abs(amplitude) angular_frequency_rad_s, polynomial "
          "coefficients[1]): ")
_PROFILE_SPEED = Bound(ge=-SPEED_MAX_M_S, le=SPEED_MAX_M_S, unit="m/s",
                       why=_RATES + SPEED_WHY)
PRESCRIBED_RATE = {
    "length": _PROFILE_SPEED,
    "radius": _PROFILE_SPEED,
    "spin": Bound(ge=-SPIN_MAX_RAD_S, le=SPIN_MAX_RAD_S, unit="rad/s^2",
                  why=_RATES + "the fastest spin within a second (a faster change is an "
                               "impulse, which the integrator resolves in ever smaller steps)"),
}
_PROFILE = "prescription[].profile"
PROFILE_PARAMS = {
    **{f"{_PROFILE} of a {name}": bound for name, bound in (
        ("tether_<i>_length", PRESCRIBED["length"]),
        ("collector_<i>_radius", PRESCRIBED["radius"]), ("hub_spin_<axis>", PRESCRIBED["spin"]))},
    **{f"{_PROFILE} rate of a {name}": bound for name, bound in (
        ("length or radius", PRESCRIBED_RATE["length"]), ("spin", PRESCRIBED_RATE["spin"]))},
    f"{_PROFILE}.start_s, end_s": Bound(
        ge=0, le=NODE_FLOAT_MAX, unit="s",
        why="the run's clock: its spacing stays far below a control period (1.2e-4 s at 1e12 s)"),
    f"{_PROFILE}.angular_frequency_rad_s": Bound(
        ge=0, le=SPIN_MAX_RAD_S, unit="rad/s",
        why="at most the fastest spin: the integrator's steps resolve the sinusoid"),
    f"{_PROFILE}.phase_rad": angle(),
    f"{_PROFILE}.coefficients[2:]": Bound(ge=-NODE_FLOAT_MAX, le=NODE_FLOAT_MAX,
                                          why=NODE_WHY),
}

BOUNDS = ModelBounds(
    initial_state={
        "spin_rate_rad_s": Bound(ge=-SPIN_MAX_RAD_S, le=SPIN_MAX_RAD_S, unit="rad/s",
                                 why=_SPIN_WHY),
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
        "hub_radius_m": Bound(gt=0, le=HUB_RADIUS_MAX_M, unit="m", why="a hub of at most 10 km"),
        "attachment_radius_m": Bound(gt=0, le=1e4, unit="m",
                                     why="within hub_radius_m (checked with it)"),
        "axial_stiffness_N": Bound(gt=0, le=NODE_FLOAT_MAX, unit="N",
                                   why="EA > 0: the elastic tension"),
        "damping_N_s_m": Bound(ge=0, le=NODE_FLOAT_MAX, unit="N s/m",
                               why="a damper takes energy out"),
        "unstretched_length_m": _TETHER,
        "spin_rate_rad_s": Bound(gt=0, le=SPIN_MAX_RAD_S, unit="rad/s", why=_SPIN_WHY),
        "constraint_stabilisation_rate_1_s": Bound(
            gt=0, le=1e4, unit="1/s", why="Baumgarte's rate: faster costs steps, never accuracy"),
        "tension_max_N": _FORCE,
        "collector_force_max_N": _FORCE,
        "hub_force_max_N": _FORCE,
        "reel_rate_max_m_s": Bound(gt=0, le=1e4, unit="m/s", why=LIMIT_WHY),
        "hub_torque_max_N_m": Bound(gt=0, le=NODE_FLOAT_MAX, unit="N m", why=LIMIT_WHY),
        **PROFILE_PARAMS,
    },
)
