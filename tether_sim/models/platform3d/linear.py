"""Linear analysis of `platform3d` about its stationkeeping equilibrium, in the note's form.

The note (seed 002, eqs. 4-9) writes the linearized motion in the orbit-rate time tau = omega t
as two subsystems:
    in-plane      X_in  = (eps, theta_v, alpha_v, eps', theta_v', alpha_v'),  U_in  = (u_T, u_pitch)
    out-of-plane  X_out = (phi, psi, gamma, phi', psi', gamma'),            U_out = (u_roll, u_yaw)
with eps = (l - l_c)/l_c, theta_v = theta - theta_eq, ' = d/dtau. The note does not print the
input scaling; its B matrices fix it (docs/platform3d.md): torques in units of I_xi omega^2 and
u_T = -Delta T / (m l_c omega^2) (the sign makes the printed eps'' entry of B_in +1: the note's
tension input lengthens the tether). Nondimensional groups: beta1 = h1/l_c, A = m l_c^2/I_xi,
lambda1 = I_eta/I_xi, lambda2 = I_zeta/I_xi (the OCR prints "I_xi/I_xi" for lambda2).

Everything here works on the model's own linearization (`Model.linearize`, central differences
of the compiled right-hand side at the nonlinear equilibrium), scaled to the note's variables.
`note_matrices` gives the note's printed matrices as read (OCR reconstruction in
docs/platform3d.md) for comparison; ranks are computed for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# one implementation of the rank tests for every model (tether_base.linear_analysis); re-exported
from tether_base.linear_analysis import (controllability_matrix, observability_matrix, pbh_margin,
                                         rank)

__all__ = ["IN_PLANE_STATES", "OUT_OF_PLANE_STATES", "IN_PLANE_INPUTS", "OUT_OF_PLANE_INPUTS",
           "OUTPUT_SETS", "Subsystems", "linearize_at_equilibrium", "nondimensional",
           "subsystems", "note_groups", "note_matrices", "controllability_matrix",
           "observability_matrix", "rank", "pbh_margin", "analysis_report", "NoteLinearization",
           "note_linearization"]

# indices into the model's state (l, theta, alpha, phi, psi, gamma, then rates) and inputs
IN_PLANE_STATES = (0, 1, 2, 6, 7, 8)
OUT_OF_PLANE_STATES = (3, 4, 5, 9, 10, 11)
IN_PLANE_INPUTS = (0, 1)  # tension_modulation_N, torque_pitch_Nm
OUT_OF_PLANE_INPUTS = (2, 3)  # torque_roll_Nm, torque_yaw_Nm

# output sets: rows of C as indices into the subsystem's state (the note's "Application of the
# Linear Quadratic Regulator" section and C_in, C_out: nonzero C11, C22, C34, C45)
OUTPUT_SETS = {
    "in_plane": {
        "length, pitch and rates (C_in)": (0, 1, 3, 4),
        "length and rate": (0, 3),
        "pitch and rate": (1, 4),
    },
    "out_of_plane": {
        "roll, yaw and rates (C_out)": (0, 1, 3, 4),
        "roll and rate": (0, 3),
        "yaw and rate": (1, 4),
    },
}
# input sets: columns of the subsystem's B
INPUT_SETS = {
    "in_plane": {"tension and pitch torque": (0, 1), "tension only": (0,),
                 "pitch torque only": (1,)},
    "out_of_plane": {"roll and yaw torques": (0, 1), "roll torque only": (0,),
                     "yaw torque only": (1,)},
}


@dataclass(frozen=True)
class Subsystems:
    """The note's split of the nondimensional linear system."""

    a_in: np.ndarray
    b_in: np.ndarray
    a_out: np.ndarray
    b_out: np.ndarray
    coupling: float  # largest |entry| of the blocks between the two (0 when h2 = 0)


@dataclass(frozen=True)
class NoteLinearization:
    """What a controller or an estimator designed in the note's variables needs (read by
    attribute, so tether_control uses it without importing tether_sim):
        x_nd = state_scale @ (x - x_eq),  u = input_scale @ u_nd,  x_nd' = a_nd x_nd + b_nd u_nd
    with ' = d/dtau, tau = omega t; index tuples select the subsystems' states and inputs."""

    a_nd: np.ndarray
    b_nd: np.ndarray
    state_scale: np.ndarray  # (12, 12) diagonal
    input_scale: np.ndarray  # (4, 4) diagonal
    x_eq: np.ndarray
    orbit_rate_rad_s: float
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    in_plane_states: tuple[int, ...] = IN_PLANE_STATES
    out_of_plane_states: tuple[int, ...] = OUT_OF_PLANE_STATES
    in_plane_inputs: tuple[int, ...] = IN_PLANE_INPUTS
    out_of_plane_inputs: tuple[int, ...] = OUT_OF_PLANE_INPUTS


def note_linearization(model) -> NoteLinearization:
    """The model's linearization at its equilibrium in the note's variables (module docstring)."""
    a, b, x_eq = linearize_at_equilibrium(model)
    a_nd, b_nd = nondimensional(model.params, a, b)
    s, u = _scalings(model.params)
    return NoteLinearization(a_nd=a_nd, b_nd=b_nd, state_scale=s, input_scale=u, x_eq=x_eq,
                             orbit_rate_rad_s=float(model.params.orbit_rate_rad_s),
                             state_names=tuple(model.state_names),
                             input_names=tuple(model.input_names))


def linearize_at_equilibrium(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, x_eq) of the model (SI, time in s) at its stationkeeping equilibrium, zero input
    (the tension there is T_eq)."""
    x_eq = model.equilibrium.state
    a, b = model.linearize(x_eq, np.zeros(len(model.input_names)))
    return a, b, x_eq


def _scalings(params):
    """(state scale S, input scale U): x_nd = S x, u = U u_nd (module docstring)."""
    w, l_c = params.orbit_rate_rad_s, params.reference_length_m
    m, i_xi = params.dynamic_mass_kg, params.roll_inertia_kg_m2
    s = np.diag([1 / l_c] + [1.0] * 5 + [1 / (l_c * w)] + [1 / w] * 5)
    u = np.diag([-m * l_c * w**2, i_xi * w**2, i_xi * w**2, i_xi * w**2])
    return s, u


def nondimensional(params, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) in tau = omega t and the note's variables (module docstring)."""
    s, u = _scalings(params)
    w = params.orbit_rate_rad_s
    return s @ a @ np.linalg.inv(s) / w, s @ b @ u / w


def subsystems(a_nd: np.ndarray, b_nd: np.ndarray) -> Subsystems:
    ii, oo = list(IN_PLANE_STATES), list(OUT_OF_PLANE_STATES)
    ui, uo = list(IN_PLANE_INPUTS), list(OUT_OF_PLANE_INPUTS)
    cross = max(np.abs(a_nd[np.ix_(ii, oo)]).max(), np.abs(a_nd[np.ix_(oo, ii)]).max(),
                np.abs(b_nd[np.ix_(ii, uo)]).max(), np.abs(b_nd[np.ix_(oo, ui)]).max())
    return Subsystems(a_in=a_nd[np.ix_(ii, ii)], b_in=b_nd[np.ix_(ii, ui)],
                      a_out=a_nd[np.ix_(oo, oo)], b_out=b_nd[np.ix_(oo, uo)], coupling=float(cross))


def note_groups(params) -> dict[str, float]:
    """beta1, A, lambda1, lambda2 of the note (module docstring)."""
    i_xi = params.roll_inertia_kg_m2
    return {"beta1": params.attachment_offset_roll_m / params.reference_length_m,
            "A": params.dynamic_mass_kg * params.reference_length_m**2 / i_xi,
            "lambda1": params.pitch_inertia_kg_m2 / i_xi,
            "lambda2": params.yaw_inertia_kg_m2 / i_xi}


def note_matrices(params) -> dict[str, np.ndarray]:
    """The note's A_in, B_in (eqs. 5-6), A_out, B_out (eqs. 8-9) as read from the OCR
    (docs/platform3d.md: the 7-entry kinematic rows of A_out and the order of the two-line
    cells of its last row reconstructed; nothing else changed)."""
    g = note_groups(params)
    b1, big_a, l1, l2 = g["beta1"], g["A"], g["lambda1"], g["lambda2"]
    kin = np.hstack((np.zeros((3, 3)), np.eye(3)))
    a_in = np.vstack((kin, [
        [3.0, 3 * b1 * (l2 - l1 - 1) / l1, 0.0, 0.0, 2.0, 2.0],
        [0.0, 3 * (l2 - 1) / l1, 0.0, 0.0, 0.0, 0.0],
        [0.0, -3 + 3 * (1 - l2) / l1, -3.0, -2.0, 2 * b1, 0.0]]))
    b_in = np.array([[0, 0, 0, 1 + b1**2 * big_a / l1, b1 * big_a / l1, -b1 * big_a / l1],
                     [0, 0, 0, b1 / l1, 1 / l1, -1 / l1]], float).T
    a_out = np.vstack((kin, [
        [4 * (l2 - l1), 3 * b1 * big_a, 0.0, 0.0, l1 - l2 - 1, 0.0],
        [0.0, (1 - l1) / l2, 3 * b1 * big_a / l2, (1 + l2 - l1) / l2, 0.0, 0.0],
        [4 * (1 + l2 - l1), b1 * (3 * big_a - 1 + (l1 - 1) / l2), -4 - 3 * b1**2 * big_a / l2,
         b1 * (l1 - 1 - l2) / l2, l1 - l2 - 1, 0.0]]))
    b_out = np.array([[0, 0, 0, 1, 0, 1], [0, 0, 0, 0, 1 / l2, -b1 / l2]], float).T
    return {"a_in": a_in, "b_in": b_in, "a_out": a_out, "b_out": b_out}


def analysis_report(a_in, b_in, a_out, b_out) -> dict:
    """Eigenvalues (units of omega), controllability rank and PBH margin for each input set,
    observability rank and PBH margin for each output set, of both subsystems: the
    tether_base.linear_analysis rules (`analyse`), on matrices in the note's variables."""
    from tether_base.linear_analysis import LinearSystem, analyse

    out = {}
    for name, a, b in (("in_plane", a_in, b_in), ("out_of_plane", a_out, b_out)):
        states = tuple(f"x{i}" for i in range(np.shape(a)[0]))
        inputs = tuple(f"u{j}" for j in range(np.shape(b)[1]))
        out[name] = analyse(LinearSystem(
            model="platform3d", label=name, operating_point="", state_names=states,
            input_names=inputs, a=a, b=b, time_unit="1/omega", time_unit_s=1.0,
            orbit_rate_rad_s=1.0,  # a is already in units of omega
            input_sets={k: tuple(inputs[j] for j in cols) for k, cols in INPUT_SETS[name].items()},
            output_sets={k: tuple(states[i] for i in rows)
                         for k, rows in OUTPUT_SETS[name].items()}))
    return out
