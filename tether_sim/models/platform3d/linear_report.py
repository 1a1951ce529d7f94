"""`tethersim linearize` for `platform3d`: the note's subsystems at the stationkeeping equilibrium.

Scaling: the note's own nondimensional variables (linear.py: tau = omega t,
eps = (l - l_c)/l_c, angles in rad, rates d/dtau; torques in I_xi omega^2, u_T = -Delta T /
(m l_c omega^2)); their entries are O(1), so the relative rank threshold of
tether_base.linear_analysis is meaningful. Beside each exact subsystem the note's printed
matrices (note_matrices) are reported as their own systems, and the text shows their ranks in a
second column: the note's statements are reproduced by its matrices, and where the exact
linearization differs (pitch and rate alone: rank 6 with a tiny PBH margin, docs/platform3d.md)
both are visible.
"""

from __future__ import annotations

import numpy as np

from tether_base.errors import ParameterError
from tether_base.linear_analysis import LinearSystem
from tether_sim.models.platform3d.linear import (INPUT_SETS, OUTPUT_SETS, IN_PLANE_INPUTS,
                                                 IN_PLANE_STATES, OUT_OF_PLANE_INPUTS,
                                                 OUT_OF_PLANE_STATES, nondimensional,
                                                 note_matrices, subsystems)

__all__ = ["linear_systems", "STATE_NAMES", "INPUT_NAMES"]

# the note's variables, in the model's state order (l, theta, alpha, phi, psi, gamma, rates)
STATE_NAMES = ("eps", "theta_v", "alpha_v", "phi", "psi", "gamma",
               "eps'", "theta_v'", "alpha_v'", "phi'", "psi'", "gamma'")
INPUT_NAMES = ("u_T", "u_pitch", "u_roll", "u_yaw")
COUPLING_RTOL = 1e-9  # cross entries below this: the split into two subsystems is exact
NOTE = "note's matrices"


def _units(params):
    w, l_c = params.orbit_rate_rad_s, params.reference_length_m
    torque = params.roll_inertia_kg_m2 * w**2
    tension = params.dynamic_mass_kg * l_c * w**2
    states = ((f"(l - l_c)/l_c, l_c = {l_c:g} m",) + ("rad",) * 5
              + ("d/dtau of eps",) + ("rad per rad of orbit (d/dtau)",) * 5)
    inputs = (f"-Delta T / (m l_c omega^2) = -Delta T / {tension:.4g} N",) + (
        f"torque / (I_xi omega^2) = torque / {torque:.4g} N m",) * 3
    return states, inputs


def _named_sets(sets: dict, names: tuple[str, ...]) -> dict[str, tuple[str, ...]]:
    return {k: tuple(names[i] for i in idx) for k, idx in sets.items()}


def linear_systems(model, x0, at: str | None = None) -> list[LinearSystem]:
    """In-plane and out-of-plane subsystems at the equilibrium (default) or at the scenario's
    initial state x0, then the note's printed matrices as the systems they are compared to; with
    a coupling between the two (h2 != 0) also the full 12-state system."""
    at = at or "equilibrium"
    p = model.params
    eq = model.equilibrium
    u0 = np.zeros(len(model.input_names))
    if at == "equilibrium":
        point, where = eq.state, (f"stationkeeping equilibrium (theta_eq = {eq.theta_rad:.7g} rad, "
                                  f"alpha_eq = {eq.alpha_rad:.7g} rad, "
                                  f"T_eq = {eq.tension_N:.6g} N)")
    elif at == "initial":
        point, where = np.asarray(x0, float), "initial state (the scenario's; not an equilibrium)"
    else:
        raise ParameterError("--at", at, "'equilibrium' or 'initial'")
    a, b = model.linearize(point, u0)
    a_nd, b_nd = nondimensional(p, a, b)
    sub = subsystems(a_nd, b_nd)
    printed = note_matrices(p)
    state_units, input_units = _units(p)
    common = dict(model=model.name, time_unit="1/orbit rate (tau = omega t)",
                  time_unit_s=1.0 / p.orbit_rate_rad_s, orbit_rate_rad_s=p.orbit_rate_rad_s)
    extra = {"point_state_si": [float(v) for v in point],
             "point_state_names": list(model.state_names),
             "coupling_between_subsystems": sub.coupling}
    coupled = sub.coupling > COUPLING_RTOL
    split = (f"largest entry between the in-plane and out-of-plane blocks {sub.coupling:.2g}"
             + (" (coupled: see the full system)" if coupled else " (they decouple)"))
    systems, notes = [], []
    for name, (a_s, b_s), states, inputs in (
            ("in_plane", (sub.a_in, sub.b_in), IN_PLANE_STATES, IN_PLANE_INPUTS),
            ("out_of_plane", (sub.a_out, sub.b_out), OUT_OF_PLANE_STATES, OUT_OF_PLANE_INPUTS)):
        s_names = tuple(STATE_NAMES[i] for i in states)
        u_names = tuple(INPUT_NAMES[i] for i in inputs)
        sets = dict(input_sets=_named_sets(INPUT_SETS[name], u_names),
                    output_sets=_named_sets(OUTPUT_SETS[name], s_names),
                    state_units=tuple(state_units[i] for i in states),
                    input_units=tuple(input_units[i] for i in inputs))
        systems.append(LinearSystem(label=name, operating_point=where, state_names=s_names,
                                    input_names=u_names, a=a_s, b=b_s,
                                    compared_to=f"{name} ({NOTE})",
                                    notes=("exact linearization of the model (central differences "
                                           "of its right-hand side), in the note's variables",
                                           split),
                                    extra=extra, **sets, **common))
        short = "in" if name == "in_plane" else "out"
        notes.append(LinearSystem(
            label=f"{name} ({NOTE})", operating_point="equilibrium, first order (the note's A_"
            f"{short}, B_{short} as read, docs/platform3d.md)", state_names=s_names,
            input_names=u_names,
            a=printed[f"a_{short}"], b=printed[f"b_{short}"],
            notes=("the note's printed matrices at this model's parameters (note_groups)",),
            **sets, **common))
    if coupled:
        systems.append(LinearSystem(
            label="full", operating_point=where, state_names=STATE_NAMES, input_names=INPUT_NAMES,
            a=a_nd, b=b_nd, input_sets={"all four inputs": INPUT_NAMES},
            output_sets={"all states": STATE_NAMES,
                         "C_in and C_out (length, pitch, roll, yaw and rates)":
                             ("eps", "theta_v", "phi", "psi", "eps'", "theta_v'", "phi'", "psi'")},
            state_units=state_units, input_units=input_units,
            notes=("the in-plane and out-of-plane blocks are coupled here (h2 != 0)",),
            extra=extra, **common))
    return systems + notes
