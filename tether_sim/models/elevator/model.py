"""`elevator`: a tethered elevator on a space station (Modi, Bachmann & Misra 1993, seed 000).

Conventions, data and checks: docs/elevator_source_notes.md (the notes) and docs/elevator.md.

Coordinates (notes 2.2): psi station pitch from the local vertical, alpha and gamma the pitches of
segments l1 (trolley -> elevator) and l2 (elevator -> platform) relative to the station body frame,
x the trolley offset along x_B, l1 and l2 the segment lengths. The station is a rigid plate, the
trolley, elevator and platform are point masses on a massless tether that points away from the
Earth. The system mass centre follows a Keplerian orbit (true anomaly theta); the libration does
not feed back on it (the paper's assumption).

Equations of motion: M(q) q_ddot + h(q, q_dot, orbit) = Q(q, u) + Q_tension, generated from the
paper's energies by `python -m tether_sim.models.elevator.derivation` into generated.py.
Modes:
  * tether_mode "rigid": l1, l2 are prescribed by a LengthProfile (their accelerations come from
    it; l, l_dot are still states so functions of the state alone see them). The tensions are the
    constraint forces from the l1, l2 equations, Q_li = -T_i (notes 3.3).
  * tether_mode "elastic": l1, l2 are free; T_i = EA (l_i - l_ic)/l_ic when taut, 0 when slack,
    with the profile giving the commanded unstretched lengths l_ic(t).
  * offset "free": x is a coordinate within |x| <= offset_limit_m; "locked": x = 0 is dropped
    from the state.
Impulsive events (Plant hooks, docs/elevator.md "Impulsive events"): a jump of the prescribed
length rates (the crawl's stop) and the trolley reaching its travel limit (end stop or abort)
change only the rates of the coordinates the impulse acts along; every other free coordinate
keeps its momentum (M q_dot)_f, so its rate jumps.
State: q, q_dot (coordinate_names order), then true_anomaly (rad) and time_s, the manoeuvre clock
the length profile reads (so observe and slack_margin, which see only the state, agree with rhs).

Inputs u = (T_alpha_N, T_gamma_N, M_psi_Nm, F_x_N): thrusts normal to the segments (positive
toward increasing alpha, gamma), momentum-wheel torque, offset actuator force (notes 3.4). The F_x
ybar moment in Q_psi is the paper's reading (fx_moment="station_cm", B14 = ybar); "internal" drops
it (an actuator between station and trolley has no net moment; notes sec. 6 item 10).

Nutation damper (notes 1.5, 6 item 11; the paper does not state its scaling, ours):
    Q_alpha = -M22 (K thetadot^2 a + C thetadot a_dot),  M22 = m23 (1 - mu2) l1^2,
and likewise for gamma with M33, i.e. alpha'' + C alpha' + K alpha in the paper's normalised theta
form. What a is, is not stated either (NutationDamperParams.reference):
  "station" (default, the literal reading): a = alpha, the angle from the station; the moment acts
    between segment and station (the coordinates are station-relative, so no reaction term);
  "orbit": a = psi + alpha, the segment pitch from the local vertical, the moment coming from
    outside the system, so it also does work through psi (Q_psi += Q_alpha + Q_gamma).
Either way the damper's power is -C thetadot M22 a_dot^2 <= 0 when K = 0.

Integrals: `energy` is the Jacobi integral H = sum q_dot dL/dq_dot - L (plus U_E when elastic),
with T_orb and -mu M/r_c omitted; conserved on a circular orbit when uncontrolled, undamped and
with constant lengths (rigid) or constant commanded lengths (elastic, taut). `angular_momentum`
is dL/dpsi_dot, the orbit-normal angular momentum about the system CM in the orbiting sense
(includes the orbit-rate part of the libration bodies).

Scratch: the kernels need ~100 doubles of workspace and must not allocate; that workspace is the
tail of the packed parameter vector (from index p[P_WORK_OFF]), overwritten on every call and
never read as a parameter. One packed vector therefore serves one thread at a time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from tether_base.errors import ParameterError
from tether_base.bounds import check_values
from tether_base.validation import check_fields, finite_vector
from tether_sim.models.elevator.bounds import BOUNDS
from tether_base.model import ModelDefaults, StateSnapshot
from tether_sim.models.elevator.inputs import INPUT_SETS
from tether_sim.models.elevator.generated import (
    FASTMATH, bias_vector, generalized_forces, jacobi_and_momentum, linear_theta_form, mass_matrix)

__all__ = ["Elevator", "ElevatorParams", "ElevatorOrbitParams", "NutationDamperParams",
           "LengthProfile", "PROFILE_RECORD", "crawl_tensions", "equilibrium_tensions"]

EARTH_MU_MODI = 3.986e14  # m^3/s^2, notes 1.1 (sec. 2.3)
EARTH_RADIUS_MODI_M = 6378e3  # notes 1.1 (sec. 2.4)
# Kevlar-49-like tether of 5 mm diameter: E = 124 GPa, A = pi (2.5 mm)^2 -> EA = 2.43e6 N (ours;
# the paper never states EA, every result of it is rigid)
KEVLAR_EA_N = 124e9 * math.pi * 2.5e-3**2


# ---- length profile -------------------------------------------------------------------------
# Packed layout: [n_phases, then n_phases records of PROFILE_RECORD = 9 doubles]
#   (t_start_s, A1, D1, B1, c1, A2, D2, B2, c2)
# and in phase k (t_start_k <= t < t_start_{k+1}; the first phase also before its start, the last
# one forever), with tau = t - t_start_k:
#   l_i(t) = A_i + D_i tau + B_i exp(c_i tau)   (m, m/s, m, 1/s)
# so constant (D = B = 0), constant-speed (B = 0) and exponential (D = 0, A the asymptote) phases
# all fit. The paper's Fig. 9 retrieval (notes 1.2) is 4 records: l2 = l0 e^{c tau} (l1 = l_t - l2),
# l2 = l_exp + V tau, l1 = l_exp e^{-c tau}, then constant at l1 = l0.
PROFILE_RECORD = 9


@dataclass(frozen=True)
class LengthProfile:
    """Segment lengths (l1, l2) as a function of time; `packed` is what the kernels read."""

    phases: tuple = ((0.0, 5e3, 0.0, 0.0, 0.0, 5e3, 0.0, 0.0, 0.0),)
    # the model.params field a one-phase profile was written as ("length_profile.constant"):
    # its errors name that field and (l1, l2), not phases[0] ('': named as phases)
    written_as: str = field(default="", compare=False)

    def __post_init__(self):
        if len(self.phases) < 1:
            raise ParameterError("length_profile.phases", self.phases, "at least one phase")
        object.__setattr__(self, "phases", tuple(
            tuple(finite_vector(f"length_profile.phases[{k}]", rec, PROFILE_RECORD,
                                note="t_start, A1, D1, B1, c1, A2, D2, B2, c2").tolist())
            for k, rec in enumerate(self.phases)))
        last = -math.inf
        for k, rec in enumerate(self.phases):
            if rec[0] <= last:
                raise ParameterError(f"length_profile.phases[{k}].t_start_s", rec[0], "increasing")
            last = rec[0]
            l1, _, _, l2, _, _ = _profile_eval(self.packed, rec[0])
            if not (l1 > 0 and l2 > 0):
                raise ParameterError(*self.phase_field(k, l1, l2), "l1, l2 > 0 at the phase start")

    @classmethod
    def constant(cls, l1_m: float, l2_m: float, written_as: str = "") -> "LengthProfile":
        return cls(((0.0, float(l1_m), 0.0, 0.0, 0.0, float(l2_m), 0.0, 0.0, 0.0),), written_as)

    def phase_field(self, k: int, l1_m: float, l2_m: float) -> tuple[str, object]:
        """(field, value) naming phase k's lengths as the scenario wrote them."""
        if self.written_as:
            return self.written_as, [l1_m, l2_m]
        return f"length_profile.phases[{k}]", (l1_m, l2_m)

    @property
    def packed(self) -> np.ndarray:
        return np.concatenate(([float(len(self.phases))], np.asarray(self.phases, float).ravel()))

    def evaluate(self, t: float):
        """(l1, l1_dot, l1_ddot, l2, l2_dot, l2_ddot) at time t (m, m/s, m/s^2)."""
        return _profile_eval(self.packed, float(t))


@numba.njit(cache=True, fastmath=FASTMATH)
def _profile_eval(prof, t, off=0, k_max=1 << 30):
    """k_max caps the phase index: integrating up to a rate jump at t_b, the stages at t_b
    must still see the phase before it (the jump itself is applied by
    Elevator.cross_discontinuity)."""
    n = int(prof[off])
    k = 0
    while k + 1 < n and k < k_max and t >= prof[off + 1 + (k + 1) * PROFILE_RECORD]:
        k += 1
    r = off + 1 + k * PROFILE_RECORD
    tau = t - prof[r]
    e1 = prof[r + 3] * math.exp(prof[r + 4] * tau)
    e2 = prof[r + 7] * math.exp(prof[r + 8] * tau)
    c1, c2 = prof[r + 4], prof[r + 8]
    return (prof[r + 1] + prof[r + 2] * tau + e1, prof[r + 2] + c1 * e1, c1 * c1 * e1,
            prof[r + 5] + prof[r + 6] * tau + e2, prof[r + 6] + c2 * e2, c2 * c2 * e2)


# ---- parameters -----------------------------------------------------------------------------
@dataclass(frozen=True)
class ElevatorOrbitParams:
    """Keplerian orbit of the system CM; semi-major axis = earth radius + altitude (notes 1.1)."""

    altitude_m: float = 400e3
    eccentricity: float = 0.0
    gravitational_parameter_m3_s2: float = EARTH_MU_MODI
    earth_radius_m: float = EARTH_RADIUS_MODI_M

    def __post_init__(self):
        c = check_fields(self, "orbit.")
        c.bounded(BOUNDS.params, "altitude_m", "earth_radius_m", "gravitational_parameter_m3_s2",
                  "eccentricity")
        e = self.eccentricity
        if self.semi_major_axis_m * (1 - e) <= self.earth_radius_m:
            raise ParameterError("orbit.eccentricity", e,
                                 "in [0, 1) with the perigee above the Earth")

    @property
    def semi_major_axis_m(self) -> float:
        return self.earth_radius_m + self.altitude_m

    @property
    def mean_motion_rad_s(self) -> float:
        return math.sqrt(self.gravitational_parameter_m3_s2 / self.semi_major_axis_m**3)

    @property
    def period_s(self) -> float:
        return 2 * math.pi / self.mean_motion_rad_s


@dataclass(frozen=True)
class NutationDamperParams:
    """Dimensionless gains of alpha'' + C alpha' + K alpha (scaling ours; Fig. 11: K = 0,
    C = 10)."""

    stiffness: float = 0.0
    damping: float = 10.0
    # "station": on the segment angles relative to the station, reacting on it (an internal
    # damper); "orbit": on the segment pitch from the local vertical (psi + alpha), reacting on
    # nothing in the system (the paper states neither; module docstring)
    reference: str = "station"

    def __post_init__(self):
        c = check_fields(self, "nutation_damper.")
        c.bounded(BOUNDS.params, "stiffness", "damping")
        c.choice("reference", options=("station", "orbit"))


@dataclass(frozen=True)
class ElevatorParams:
    """Defaults: the paper's sec. 5 data (notes 1.1) unless marked ours."""

    station_mass_kg: float = 200e3
    station_inertia_x_kg_m2: float = 24e7  # uniform 120 m x 100 m plate, 120 m side along y_B
    station_inertia_y_kg_m2: float = 16.67e7
    station_inertia_z_kg_m2: float = 40.67e7
    station_inertia_xy_kg_m2: float = 0.0  # paper: assumed zero (sign as in the App. I.3 brace)
    # inferred: tether at the middle of the plate's zenith edge (120 m side / 2); fits the printed
    # poles to +/-0.5 m (notes 2.4)
    attachment_distance_m: float = 60.0
    trolley_mass_kg: float = 500.0
    elevator_mass_kg: float = 5000.0
    platform_mass_kg: float = 10000.0
    tether_length_m: float = 10e3
    tether_axial_stiffness_N: float = KEVLAR_EA_N  # ours, elastic mode only
    tether_mode: str = "rigid"  # "rigid" or "elastic"
    offset: str = "free"  # "free" or "locked"
    # trolley travel |x| <= offset_limit_m (the paper states no track length, notes 6 item 15):
    # default the edge of the zenith side of the plate, whose 100 m side lies along x_B (the
    # inertias put the 120 m side along y_B, Ix0 = m0 120^2/12), so 100 m / 2 (ours)
    offset_limit_m: float = 50.0
    # at the limit: "end_stop" (inelastic stop: x_dot set to 0 through the momenta, the trolley
    # rests on the stop while pushed against it, Event) or "abort" (the run ends with an Event)
    offset_limit_action: str = "end_stop"
    fx_moment: str = "station_cm"  # "station_cm" (paper, F_x ybar in Q_psi) or "internal"
    orbit: ElevatorOrbitParams = field(default_factory=ElevatorOrbitParams)
    nutation_damper: NutationDamperParams | None = None
    length_profile: LengthProfile | None = None  # None: constant l1 = l2 = tether_length / 2
    # Actuator limits (ours: the paper states none, it keeps thrust, torque and offset force
    # "reasonable" through the LQR weights: paper sec. 3.2, notes 1.3). The command gate clips or
    # rejects commands outside them (run.command_bounds). Largest commands of the shipped
    # scenarios (measured in process, docs/elevator.md "Actuator limits"):
    # T_alpha, T_gamma: 1.42 kN (stationkeeping_thruster_5km, the first step from the 5/10 deg
    # disturbances; 225 N in the Fig. 12 retrieval, O(10-100 N) elsewhere, the Coriolis force
    # 2 m2 n V being 11-57 N, notes 7.2); 5 kN leaves a margin of 3.5 and still admits the
    # 2.6-2.7 kN peaks of the stiffer designs docs/elevator.md reports
    thrust_max_N: float = 5000.0
    # M_psi: 187 N m (hybrid_1km), 137 N m (stationkeeping_thruster_5km); 1 kN m: margin 5.3
    wheel_torque_max_Nm: float = 1000.0
    # F_x: 104 N (stationkeeping_offset_5km); 1 kN: margin 9.6
    offset_force_max_N: float = 1000.0

    def __post_init__(self):
        c = check_fields(self)
        c.bounded(BOUNDS.params, "thrust_max_N", "offset_force_max_N", "wheel_torque_max_Nm",
                  "station_mass_kg", "trolley_mass_kg", "elevator_mass_kg", "platform_mass_kg",
                  "station_inertia_x_kg_m2", "station_inertia_y_kg_m2", "station_inertia_z_kg_m2",
                  "station_inertia_xy_kg_m2", "attachment_distance_m", "tether_length_m",
                  "offset_limit_m", "tether_axial_stiffness_N")
        ixy, ixx, iyy = (self.station_inertia_xy_kg_m2, self.station_inertia_x_kg_m2,
                         self.station_inertia_y_kg_m2)
        if not ixy * ixy < ixx * iyy:
            raise ParameterError("station_inertia_xy_kg_m2", ixy,
                                 f"|Ixy| < sqrt(Ix Iy) = {math.sqrt(ixx * iyy):g} kg m^2: a "
                                 "positive definite inertia")
        c.choice("tether_mode", options=("rigid", "elastic"))
        c.choice("offset", options=("free", "locked"))
        c.choice("fx_moment", options=("station_cm", "internal"))
        c.choice("offset_limit_action", options=("end_stop", "abort"))
        prof = self.profile
        for k, rec in enumerate(prof.phases):
            l1, _, _, l2, _, _ = prof.evaluate(rec[0])
            if l1 + l2 > self.tether_length_m * (1 + 1e-9):
                raise ParameterError(*prof.phase_field(k, l1, l2),
                                     f"l1 + l2 <= tether_length_m = {self.tether_length_m}")

    @property
    def profile(self) -> LengthProfile:
        if self.length_profile is not None:
            return self.length_profile
        return LengthProfile.constant(self.tether_length_m / 2, self.tether_length_m / 2)


# ---- packed vector --------------------------------------------------------------------------
(P_IX, P_IY, P_IZ, P_IXY, P_M0, P_M1, P_M2, P_M3, P_YBAR, P_FXARM, P_MU, P_SEMILATUS, P_ECC,
 P_ELASTIC, P_OFFSET_FREE, P_EA, P_DAMP_K, P_DAMP_C, P_DAMP_ORBIT, P_PROFILE_OFF,
 P_WORK_OFF, P_PHASE_CAP, P_X_LIMIT, P_X_HELD) = range(24)
N_FIXED = 24
# P_PHASE_CAP: largest profile phase the dynamics may use (see _profile_eval); P_X_LIMIT: trolley
# travel limit |x| <= x_max (m); P_X_HELD: -1/+1 while the trolley rests on the lower/upper end
# stop (x then prescribed at -/+x_max, the stop force solved for), else 0. P_PHASE_CAP and
# P_X_HELD are run state kept in the packed vector, like the workspace (one run per vector).
PHASE_CAP_NONE = float(1 << 30)
# workspace rows (offsets from p[P_WORK_OFF]); W_T: T1, T2, then the end-stop force on x (N)
W_Q, W_QD, W_QDD, W_M, W_A, W_B, W_T = 0, 6, 12, 18, 54, 90, 96
N_WORK = 99


@numba.njit(cache=True, fastmath=FASTMATH)
def _prm(p):
    return (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9])


@numba.njit(cache=True, fastmath=FASTMATH)
def orbit_terms(theta, p):
    """(r_c, thetadot, thetaddot, mu/r_c^3) at true anomaly theta (Kepler, notes 3.5)."""
    k2 = p[P_MU] / p[P_SEMILATUS] ** 3
    eta = 1.0 + p[P_ECC] * math.cos(theta)
    return (p[P_SEMILATUS] / eta, math.sqrt(k2) * eta * eta,
            -2.0 * k2 * p[P_ECC] * math.sin(theta) * eta**3, k2 * eta**3)


@numba.njit(cache=True, fastmath=FASTMATH)
def _n_coords(p):
    return 5 + int(p[P_OFFSET_FREE])


@numba.njit(cache=True, fastmath=FASTMATH)
def _dynamics(x, u, p):
    """Fill the workspace: full q, q_dot, q_ddot (6 each) and tensions T1, T2. Returns False if
    the reduced mass matrix is not positive definite."""
    w = int(p[P_WORK_OFF])
    nc = _n_coords(p)
    free_x = p[P_OFFSET_FREE] > 0.5
    elastic = p[P_ELASTIC] > 0.5
    theta, t = x[2 * nc], x[2 * nc + 1]
    _, theta_dot, theta_ddot, grav = orbit_terms(theta, p)
    lengths = _profile_eval(p, t, int(p[P_PROFILE_OFF]), int(p[P_PHASE_CAP]))
    held = p[P_X_HELD] if free_x else 0.0
    fixed_x = not free_x or held != 0.0  # x prescribed: locked at 0, or resting on an end stop
    _fill_coordinates(x, p, w, nc, free_x, elastic, held, lengths)
    mass, net_force, damp_alpha, damp_gamma = _mass_and_forces(u, p, w, theta_dot, theta_ddot, grav)
    tension1_N, tension2_N = 0.0, 0.0
    if elastic:
        tension1_N, tension2_N = _elastic_tensions(p, w, lengths[0], lengths[3])
    n_free = _reduced_system(p, w, mass, net_force, damp_alpha, damp_gamma, tension1_N,
                             tension2_N, fixed_x, elastic)
    if not _cholesky_solve_in_place(p, w + W_A, w + W_B, n_free):
        return False
    _scatter_accelerations(p, w, fixed_x, elastic)
    stop_force_N = _end_stop_force(p, w, mass, net_force) if held != 0.0 else 0.0
    if not elastic:
        tension1_N, tension2_N = _length_constraint_forces(p, w, mass, net_force)
    p[w + W_T] = tension1_N
    p[w + W_T + 1] = tension2_N
    p[w + W_T + 2] = stop_force_N
    return True


# the steps of _dynamics below are inlined into it (inline="always"), so the kernel compiles
# as one function, as it did before the split: the same machine arithmetic, results bit-identical
@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _is_prescribed(i, fixed_x, elastic):
    """Coordinate i (full order psi, alpha, gamma, x, l1, l2) is prescribed, not solved for:
    x when locked or on an end stop, the lengths when the tether is rigid."""
    return (i == 3 and fixed_x) or (i >= 4 and not elastic)


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _fill_coordinates(x, p, w, nc, free_x, elastic, held, lengths):
    """Workspace q, q_dot of all six coordinates from the state, and the accelerations of the
    prescribed ones (x: 0; l1, l2: the profile's)."""
    l1c, l1cd, l1dd, l2c, l2cd, l2dd = lengths
    k = 0
    for j in range(6):
        if j == 3 and not free_x:
            p[w + W_Q + j] = 0.0
            p[w + W_QD + j] = 0.0
        else:
            p[w + W_Q + j] = x[k]
            p[w + W_QD + j] = x[nc + k]
            k += 1
    if held != 0.0:
        p[w + W_Q + 3] = held * p[P_X_LIMIT]
        p[w + W_QD + 3] = 0.0
    if not elastic:
        # rigid: the lengths and their rates are the profile's, not the integrated states, so
        # a speed jump of the crawl (its start and stop at c l0) is felt and nothing drifts
        p[w + W_Q + 4], p[w + W_QD + 4] = l1c, l1cd
        p[w + W_Q + 5], p[w + W_QD + 5] = l2c, l2cd
    p[w + W_QDD + 3] = 0.0
    p[w + W_QDD + 4] = l1dd
    p[w + W_QDD + 5] = l2dd


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _mass_and_forces(u, p, w, theta_dot, theta_ddot, grav):
    """(M row-major, Q - h with the damper's reaction on psi, damper moments on alpha and
    gamma) at the workspace's q, q_dot; M is also copied into the workspace."""
    psi, alpha, gamma, offset, l1, l2 = p[w], p[w + 1], p[w + 2], p[w + 3], p[w + 4], p[w + 5]
    psi_d, alpha_d, gamma_d = p[w + 6], p[w + 7], p[w + 8]
    offset_d, l1_d, l2_d = p[w + 9], p[w + 10], p[w + 11]
    prm = _prm(p)
    mass = mass_matrix(psi, alpha, gamma, offset, l1, l2, prm)
    bias = bias_vector(psi, alpha, gamma, offset, l1, l2, psi_d, alpha_d, gamma_d, offset_d,
                       l1_d, l2_d, theta_dot, theta_ddot, grav, prm)
    force = generalized_forces(psi, alpha, gamma, offset, l1, l2, u[0], u[1], u[2], u[3], prm)
    for i in range(36):
        p[w + W_M + i] = mass[i]
    net_force = (force[0] - bias[0], force[1] - bias[1], force[2] - bias[2],
                 force[3] - bias[3], force[4] - bias[4], force[5] - bias[5])
    # nutation damper (module docstring)
    damper_k, damper_c = p[P_DAMP_K], p[P_DAMP_C]
    orbit_ref = p[P_DAMP_ORBIT] > 0.5  # angles and rates from the local vertical, not the station
    ref, ref_d = (psi, psi_d) if orbit_ref else (0.0, 0.0)
    damp_alpha = -mass[7] * (damper_k * theta_dot * theta_dot * (alpha + ref)
                             + damper_c * theta_dot * (alpha_d + ref_d))
    damp_gamma = -mass[14] * (damper_k * theta_dot * theta_dot * (gamma + ref)
                              + damper_c * theta_dot * (gamma_d + ref_d))
    if orbit_ref:  # a moment on the segment from outside the system also does work through psi
        net_force = (net_force[0] + damp_alpha + damp_gamma, net_force[1], net_force[2],
                     net_force[3], net_force[4], net_force[5])
    return mass, net_force, damp_alpha, damp_gamma


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _elastic_tensions(p, w, l1_commanded_m, l2_commanded_m):
    """(T1, T2) in N of the EA stretch law at the workspace lengths; 0 when slack."""
    ea = p[P_EA]
    tension1_N = max(0.0, ea * (p[w + W_Q + 4] - l1_commanded_m) / l1_commanded_m)
    tension2_N = max(0.0, ea * (p[w + W_Q + 5] - l2_commanded_m) / l2_commanded_m)
    return tension1_N, tension2_N


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _reduced_system(p, w, mass, net_force, damp_alpha, damp_gamma, tension1_N, tension2_N,
                    fixed_x, elastic):
    """The workspace's A (row stride 6) and b of the solved-for coordinates: their rows of M,
    the prescribed accelerations moved to the right-hand side. Returns their count."""
    n_free = 0
    for i in range(6):
        if _is_prescribed(i, fixed_x, elastic):
            continue
        b = net_force[i]
        if i == 1:
            b += damp_alpha
        elif i == 2:
            b += damp_gamma
        elif i == 4:
            b -= tension1_N
        elif i == 5:
            b -= tension2_N
        col = 0
        for j in range(6):
            if _is_prescribed(j, fixed_x, elastic):
                b -= mass[i * 6 + j] * p[w + W_QDD + j]
            else:
                p[w + W_A + n_free * 6 + col] = mass[i * 6 + j]
                col += 1
        p[w + W_B + n_free] = b
        n_free += 1
    return n_free


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _cholesky_solve_in_place(p, a0, b0, n):
    """Solve A y = b in place: A (at p[a0], row stride 6) becomes its Cholesky factor L, b (at
    p[b0]) becomes y. False if A is not positive definite."""
    for j in range(n):
        s = p[a0 + j * 6 + j]
        for k in range(j):
            s -= p[a0 + j * 6 + k] ** 2
        if not s > 0.0:
            return False
        diag = math.sqrt(s)
        p[a0 + j * 6 + j] = diag
        for i in range(j + 1, n):
            s = p[a0 + i * 6 + j]
            for k in range(j):
                s -= p[a0 + i * 6 + k] * p[a0 + j * 6 + k]
            p[a0 + i * 6 + j] = s / diag
    for i in range(n):
        s = p[b0 + i]
        for k in range(i):
            s -= p[a0 + i * 6 + k] * p[b0 + k]
        p[b0 + i] = s / p[a0 + i * 6 + i]
    for i in range(n - 1, -1, -1):
        s = p[b0 + i]
        for k in range(i + 1, n):
            s -= p[a0 + k * 6 + i] * p[b0 + k]
        p[b0 + i] = s / p[a0 + i * 6 + i]
    return True


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _scatter_accelerations(p, w, fixed_x, elastic):
    """The solved accelerations (workspace b) into the full q_ddot of the workspace."""
    k = 0
    for i in range(6):
        if _is_prescribed(i, fixed_x, elastic):
            continue
        p[w + W_QDD + i] = p[w + W_B + k]
        k += 1


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _end_stop_force(p, w, mass, net_force):
    """Force of the end stop on the trolley (N): (M q_ddot)_x = (Q - h)_x + F_stop."""
    stop_force_N = -net_force[3]
    for j in range(6):
        stop_force_N += mass[18 + j] * p[w + W_QDD + j]
    return stop_force_N


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _length_constraint_forces(p, w, mass, net_force):
    """(T1, T2) in N of a rigid tether, the constraint forces of the prescribed lengths:
    -T_i = (M q_ddot + h - Q)_li."""
    return (_constraint_force(p, w, mass, net_force, 4),
            _constraint_force(p, w, mass, net_force, 5))


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _constraint_force(p, w, mass, net_force, i):
    """(Q - h)_i - (M q_ddot)_i of coordinate i."""
    s = net_force[i]
    for j in range(6):
        s -= mass[i * 6 + j] * p[w + W_QDD + j]
    return s


@numba.njit(cache=True, fastmath=FASTMATH)
def rhs_kernel(t, x, u, p, xdot):
    """Write the state derivative into xdot (no allocation; workspace in p, module docstring)."""
    nc = _n_coords(p)
    ok = _dynamics(x, u, p)
    w = int(p[P_WORK_OFF])
    free_x = p[P_OFFSET_FREE] > 0.5
    held = free_x and p[P_X_HELD] != 0.0
    k = 0
    for j in range(6):
        if j == 3 and not free_x:
            continue
        xdot[k] = 0.0 if (j == 3 and held) else x[nc + k]
        xdot[nc + k] = p[w + W_QDD + j] if ok else math.nan
        k += 1
    _, thd, _, _ = orbit_terms(x[2 * nc], p)
    xdot[2 * nc] = thd
    xdot[2 * nc + 1] = 1.0


@numba.njit(cache=True)
def observe_kernel(x, p, q, q_dot):
    """Fills q, q_dot in coordinate_names order; returns the orbit rate thetadot (rad/s)."""
    nc = _n_coords(p)
    for k in range(nc):
        q[k] = x[k]
        q_dot[k] = x[nc + k]
    if p[P_ELASTIC] < 0.5:  # rigid: lengths as prescribed (see _dynamics)
        l1, l1d, _, l2, l2d, _ = _profile_eval(p, x[2 * nc + 1], int(p[P_PROFILE_OFF]))
        q[nc - 2], q_dot[nc - 2], q[nc - 1], q_dot[nc - 1] = l1, l1d, l2, l2d
    _, thd, _, _ = orbit_terms(x[2 * nc], p)
    return thd


@numba.njit(cache=True)
def tensions_kernel(x, u, p):
    """(T1, T2) in N: constraint forces (rigid) or EA stretch law (elastic)."""
    _dynamics(x, u, p)
    w = int(p[P_WORK_OFF])
    return p[w + W_T], p[w + W_T + 1]


@numba.njit(cache=True)
def end_stop_force_kernel(x, u, p):
    """Force of the end stop on the trolley (N) while it rests on one (P_X_HELD != 0), else 0."""
    _dynamics(x, u, p)
    return p[int(p[P_WORK_OFF]) + W_T + 2]


@numba.njit(cache=True)
def integrals_kernel(x, p):
    """(Jacobi integral J, dL/dpsi_dot kg m^2/s), module docstring."""
    nc = _n_coords(p)
    free_x = p[P_OFFSET_FREE] > 0.5
    qs = [0.0] * 6
    ds = [0.0] * 6
    k = 0
    for j in range(6):
        if j == 3 and not free_x:
            continue
        qs[j] = x[k]
        ds[j] = x[nc + k]
        k += 1
    _, thd, _, grav = orbit_terms(x[2 * nc], p)
    e, hz = jacobi_and_momentum(qs[0], qs[1], qs[2], qs[3], qs[4], qs[5], ds[0], ds[1], ds[2],
                                ds[3], ds[4], ds[5], thd, grav, _prm(p))
    if p[P_ELASTIC] > 0.5:
        l1c, _, _, l2c, _, _ = _profile_eval(p, x[2 * nc + 1], int(p[P_PROFILE_OFF]))
        for l, lc in ((qs[4], l1c), (qs[5], l2c)):
            if l > lc:
                e += 0.5 * p[P_EA] * (l - lc) ** 2 / lc
    return e, hz


def _segment_weights(params: ElevatorParams) -> tuple[float, float, float, float, float]:
    """(W12, W13, W22, W23, W33) of notes 2.3: the CM-shift-weighted masses each segment carries,
    W12 = m23 (1 - mu1), W13 = m3 (1 - mu1), W22 = m23 (1 - mu2), W23 = m3 (1 - mu2),
    W33 = m3 (1 - mu3)."""
    m1, m2, m3 = params.trolley_mass_kg, params.elevator_mass_kg, params.platform_mass_kg
    tot = params.station_mass_kg + m1 + m2 + m3
    m23 = m2 + m3
    mu1, mu2, mu3 = (m1 + m23) / tot, m23 / tot, m3 / tot
    return m23 * (1 - mu1), m3 * (1 - mu1), m23 * (1 - mu2), m3 * (1 - mu2), m3 * (1 - mu3)


def equilibrium_tensions(params: ElevatorParams, l1_m: float, l2_m: float) -> tuple[float, float]:
    """Closed form at rest, circular orbit, all angles zero (ours, from the l1, l2 equations with
    q_dot = 0: gravity gradient 3 n^2 on the CM-shift-weighted masses beyond each segment):
        T1 = 3 n^2 [W12 ybar + W22 l1 + W23 l2],  T2 = 3 n^2 [W13 ybar + W23 l1 + W33 l2]."""
    w12, w13, w22, w23, w33 = _segment_weights(params)
    n2 = params.orbit.mean_motion_rad_s ** 2
    yb = params.attachment_distance_m
    return (3 * n2 * (w12 * yb + w22 * l1_m + w23 * l2_m),
            3 * n2 * (w13 * yb + w23 * l1_m + w33 * l2_m))


def crawl_tensions(params: ElevatorParams, l1_m: float, l2_m: float, l1_ddot_m_s2: float,
                   l2_ddot_m_s2: float) -> tuple[float, float]:
    """Closed form of the rigid constraint forces while the elevator crawls, circular orbit, all
    angles and angle rates zero (ours, from the l1, l2 equations: the at-rest tensions minus the
    inertia of the masses each segment carries):
        T1 = T1_rest - [W22 l1'' + W23 l2''],  T2 = T2_rest - [W23 l1'' + W33 l2''].
    On a rigid tether l2'' = -l1'', so T1 = T1_rest - m2 (1 - mu2) l1'': decelerating a retrieval
    (l1'' > 0) unloads segment 1. The length rates drop out (they only produce Coriolis forces
    normal to the segments)."""
    t1, t2 = equilibrium_tensions(params, l1_m, l2_m)
    _, _, w22, w23, w33 = _segment_weights(params)
    return (t1 - (w22 * l1_ddot_m_s2 + w23 * l2_ddot_m_s2),
            t2 - (w23 * l1_ddot_m_s2 + w33 * l2_ddot_m_s2))


class Elevator(ModelDefaults):
    """The `elevator` model (module docstring)."""

    name = "elevator"
    bounds = BOUNDS
    tether_names = ("l1", "l2")
    input_names = ("T_alpha_N", "T_gamma_N", "M_psi_Nm", "F_x_N")
    # the paper's actuator groups by name (inputs.py): what an LQR of this model designs for
    input_sets = INPUT_SETS
    output_names = ("orbit_rate_rad_s", "T1_N", "T2_N", "elevator_distance_from_station_m")

    def __init__(self, params: ElevatorParams | None = None):
        self.params = params = params or ElevatorParams()
        self.offset_free = params.offset == "free"
        self.elastic = params.tether_mode == "elastic"
        self.coordinate_names = (("psi", "alpha", "gamma") + (("x",) if self.offset_free else ())
                                 + ("l1", "l2"))
        self.state_names = (self.coordinate_names + tuple(f"{c}_dot" for c in self.coordinate_names)
                            + ("true_anomaly", "time_s"))
        self.packed = self._pack(params)
        self.rhs_kernel = rhs_kernel
        self.observe_kernel = observe_kernel
        self._rate_jumps = self._find_rate_jumps()

    def input_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high), symmetric: T_alpha, T_gamma within +/- thrust_max_N, M_psi within
        +/- wheel_torque_max_Nm, F_x within +/- offset_force_max_N (ElevatorParams)."""
        pr = self.params
        high = np.array([pr.thrust_max_N, pr.thrust_max_N, pr.wheel_torque_max_Nm,
                         pr.offset_force_max_N])
        return -high, high

    @staticmethod
    def _pack(pr: ElevatorParams) -> np.ndarray:
        prof = pr.profile.packed
        p = np.zeros(N_FIXED + prof.size + N_WORK)
        o = pr.orbit
        p[P_IX], p[P_IY], p[P_IZ] = (pr.station_inertia_x_kg_m2, pr.station_inertia_y_kg_m2,
                                     pr.station_inertia_z_kg_m2)
        p[P_IXY] = pr.station_inertia_xy_kg_m2
        p[P_M0], p[P_M1], p[P_M2], p[P_M3] = (pr.station_mass_kg, pr.trolley_mass_kg,
                                              pr.elevator_mass_kg, pr.platform_mass_kg)
        p[P_YBAR] = pr.attachment_distance_m
        p[P_FXARM] = 1.0 if pr.fx_moment == "station_cm" else 0.0
        p[P_MU] = o.gravitational_parameter_m3_s2
        p[P_SEMILATUS] = o.semi_major_axis_m * (1 - o.eccentricity**2)
        p[P_ECC] = o.eccentricity
        p[P_ELASTIC] = 1.0 if pr.tether_mode == "elastic" else 0.0
        p[P_OFFSET_FREE] = 1.0 if pr.offset == "free" else 0.0
        p[P_EA] = pr.tether_axial_stiffness_N
        if pr.nutation_damper is not None:
            p[P_DAMP_K], p[P_DAMP_C] = pr.nutation_damper.stiffness, pr.nutation_damper.damping
            p[P_DAMP_ORBIT] = 1.0 if pr.nutation_damper.reference == "orbit" else 0.0
        p[P_PROFILE_OFF] = N_FIXED
        p[N_FIXED:N_FIXED + prof.size] = prof
        p[P_WORK_OFF] = N_FIXED + prof.size
        p[P_PHASE_CAP] = PHASE_CAP_NONE
        p[P_X_LIMIT] = pr.offset_limit_m
        p[P_X_HELD] = 0.0
        return p

    @property
    def prm(self) -> tuple:
        """Parameter tuple of the generated functions (generated.PARAM_NAMES)."""
        return tuple(float(v) for v in self.packed[:10])

    # ---- state construction ----------------------------------------------------------------
    def initial_state_keys(self) -> dict[str, str]:
        keys = super().initial_state_keys()
        for key in ("lengths_m", "length_rates_m_s"):  # lists: from Python only, a scenario's
            keys.pop(key)  # initial_state values are numbers (the profile gives the lengths)
        return keys

    def initial_state(self, *, psi_rad=0.0, alpha_rad=0.0, gamma_rad=0.0, x_m=0.0,
                      psi_dot_rad_s=0.0, alpha_dot_rad_s=0.0, gamma_dot_rad_s=0.0, x_dot_m_s=0.0,
                      true_anomaly_rad=0.0, time_s=0.0, lengths_m=None, length_rates_m_s=None):
        """State vector. Lengths default to the profile at time_s (rigid: required so; elastic:
        stretched by the at-rest tensions so the tether starts near its equilibrium)."""
        given = check_values(self.initial_state_bounds(), {
            "psi_rad": psi_rad, "alpha_rad": alpha_rad, "gamma_rad": gamma_rad, "x_m": x_m,
            "psi_dot_rad_s": psi_dot_rad_s, "alpha_dot_rad_s": alpha_dot_rad_s,
            "gamma_dot_rad_s": gamma_dot_rad_s, "x_dot_m_s": x_dot_m_s,
            "true_anomaly_rad": true_anomaly_rad, "time_s": time_s})
        (psi_rad, alpha_rad, gamma_rad, x_m, psi_dot_rad_s, alpha_dot_rad_s, gamma_dot_rad_s,
         x_dot_m_s, true_anomaly_rad, time_s) = given.values()
        if not self.offset_free and (x_m != 0.0 or x_dot_m_s != 0.0):
            raise ParameterError("initial_state.x_m", x_m, "0 with the offset locked")
        if abs(x_m) > self.params.offset_limit_m:
            raise ParameterError("initial_state.x_m", x_m,
                                 f"within the travel limit +/-{self.params.offset_limit_m} m")
        l1, l1d, _, l2, l2d, _ = self.params.profile.evaluate(time_s)
        if self.elastic:
            ea = self.params.tether_axial_stiffness_N
            l1c, l2c = l1, l2
            for _ in range(4):  # fixed point: the at-rest tensions at the stretched lengths
                t1, t2 = equilibrium_tensions(self.params, l1, l2)
                l1, l2 = l1c * (1 + t1 / ea), l2c * (1 + t2 / ea)
            if lengths_m is not None:
                l1, l2 = lengths_m
            if length_rates_m_s is not None:
                l1d, l2d = length_rates_m_s
        elif lengths_m is not None or length_rates_m_s is not None:
            raise ParameterError("initial_state.lengths_m", lengths_m,
                                 "None in rigid mode (the profile sets them)")
        qs = [psi_rad, alpha_rad, gamma_rad] + ([x_m] if self.offset_free else []) + [l1, l2]
        ds = ([psi_dot_rad_s, alpha_dot_rad_s, gamma_dot_rad_s]
              + ([x_dot_m_s] if self.offset_free else []) + [l1d, l2d])
        x = np.array(qs + ds + [true_anomaly_rad, time_s], float)
        if not np.all(np.isfinite(x)):
            raise ParameterError("initial_state", x.tolist(), "finite numbers")
        return x

    # ---- impulsive events: rate jumps of the profile, end stops of the trolley -------------
    # Both are impulses along some coordinates only (the crawl drive along l1, l2; the stop
    # along x), so the generalized momenta of every other free coordinate are continuous
    # and their rates jump: new rates from M_ff q_dot_f + M_fp q_dot_p unchanged
    # (f: coordinates without impulse, p: those whose rate is set). The Plant calls these
    # hooks (tether_sim.core.plant); they return notes (kind, detail, value_names, values).
    def _find_rate_jumps(self):
        """[(t_s, phase k, (l1_dot, l2_dot) before, after)] where the rigid profile's length
        rates jump (Fig. 9: the stop at c l0 = 0.05 m/s; the start when it follows a rest)."""
        if self.elastic:  # the lengths are states; a jump of the commanded rate is no impulse
            return []
        prof = self.params.profile
        jumps = []
        for k in range(1, len(prof.phases)):
            t_b = prof.phases[k][0]
            before = LengthProfile(prof.phases[:k]).evaluate(t_b)  # the old phase continued
            after = prof.evaluate(t_b)
            rb, ra = (before[1], before[4]), (after[1], after[4])
            if any(abs(a - b) > 1e-12 * max(1.0, abs(a), abs(b)) for a, b in zip(ra, rb)):
                jumps.append((t_b, k, rb, ra))
        return jumps

    def _split(self, x):
        nc = len(self.coordinate_names)
        free_x = self.offset_free
        q6, qd6 = np.zeros(6), np.zeros(6)
        idx = [0, 1, 2] + ([3] if free_x else []) + [4, 5]
        q6[idx], qd6[idx] = x[:nc], x[nc:2 * nc]
        if not self.elastic:
            l1, l1d, _, l2, l2d, _ = self.params.profile.evaluate(x[2 * nc + 1])
            q6[4:], qd6[4:] = (l1, l2), (l1d, l2d)
        if free_x and self.packed[P_X_HELD] != 0.0:
            q6[3], qd6[3] = self.packed[P_X_HELD] * self.params.offset_limit_m, 0.0
        return q6, qd6, idx

    def mass_matrix_at(self, x) -> np.ndarray:
        """6x6 M(q) over (psi, alpha, gamma, x, l1, l2) at state x (SI)."""
        q6, _, _ = self._split(np.asarray(x, float))
        return np.array(mass_matrix(*q6, self.prm)).reshape(6, 6)

    def _impulse_rates(self, q6, qd6_before, set_rates: dict) -> np.ndarray:
        """Rates after an impulse along the coordinates in set_rates (index -> new rate); the
        other coordinates' rows of M q_dot are kept (the prescribed ones never move freely)."""
        mm = np.array(mass_matrix(*q6, self.prm)).reshape(6, 6)
        qd = qd6_before.copy()
        for i, v in set_rates.items():
            qd[i] = v
        prescribed = set(set_rates)
        if not self.offset_free:
            prescribed.add(3)
        if not self.elastic:
            prescribed |= {4, 5}
        f = [i for i in range(6) if i not in prescribed]
        o = [i for i in range(6) if i in prescribed]
        p_f = mm[f] @ qd6_before  # momenta without impulse, before
        qd[f] = np.linalg.solve(mm[np.ix_(f, f)], p_f - mm[np.ix_(f, o)] @ qd[o])
        return qd

    def _write_rates(self, x, qd6, idx):
        nc = len(self.coordinate_names)
        x = x.copy()
        x[nc:2 * nc] = qd6[idx]
        return x

    def next_discontinuity(self, x, span_s: float):
        """(time to it in s, packed vector to integrate up to it, token) for the next rate jump
        of the profile within span_s of the state's clock, or None."""
        time_s = float(x[-1])
        for token, (t_b, k, _, _) in enumerate(self._rate_jumps):
            if time_s < t_b <= time_s + span_s * (1 + 1e-12):
                p_seg = self.packed.copy()
                p_seg[P_PHASE_CAP] = k - 1  # up to and at t_b the phase before the jump
                return t_b - time_s, p_seg, token
        return None

    def cross_discontinuity(self, x, token):
        """State just after the rate jump `token` (x: the state at its time, left limit)."""
        t_b, k, before, after = self._rate_jumps[token]
        x = np.asarray(x, float).copy()
        nc = len(self.coordinate_names)
        x[2 * nc + 1] = t_b  # the manoeuvre clock exactly at the jump: the new phase from here
        q6, qd6, idx = self._split(x)
        qd6[4:] = before
        qd_new = self._impulse_rates(q6, qd6, {4: after[0], 5: after[1]})
        x_new = self._write_rates(x, qd_new, idx)
        x_new[nc - 2:nc] = q6[4:]  # the rigid length entries follow the profile (layout only)
        d_ang = qd_new[:3] - qd6[:3]
        note = ("length_rate_jump",
                f"crawl speed jump at t = {t_b:.6g} s: "
                f"l1_dot {before[0]:.4g} -> {after[0]:.4g} m/s; "
                f"free rates from the continuous momenta (psi, alpha, gamma rates "
                f"+{d_ang[0]:.3g}, +{d_ang[1]:.3g}, +{d_ang[2]:.3g} rad/s)",
                ("l1_dot_before_m_s", "l1_dot_after_m_s", "psi_dot_jump_rad_s",
                 "alpha_dot_jump_rad_s", "gamma_dot_jump_rad_s"),
                (float(before[0]), float(after[0]), *map(float, d_ang)))
        return x_new, [note]

    def state_event_margin(self, x, u) -> float:
        """> 0 while nothing happens: the distance to the travel limit (m) while the trolley
        moves, the push of the end stop (N) while it rests on one; inf with the offset locked."""
        if not self.offset_free:
            return math.inf
        held = self.packed[P_X_HELD]
        if held == 0.0:
            return self.params.offset_limit_m - abs(float(x[3]))
        # the stop pushes inward (-held direction); it cannot pull
        return -held * end_stop_force_kernel(np.asarray(x, float), np.asarray(u, float),
                                             self.packed)

    def on_state_event(self, x, u):
        """(state, notes, stop_run) where state_event_margin reached 0 (x: the state there)."""
        x = np.asarray(x, float).copy()
        lim = self.params.offset_limit_m
        held = self.packed[P_X_HELD]
        names = ("x_m", "x_dot_m_s", "offset_limit_m")
        if held != 0.0:  # the trolley leaves the stop: x_dot = 0 already, nothing jumps
            self.packed[P_X_HELD] = 0.0
            return x, [("end_stop_release", f"trolley leaves the end stop at x = {x[3]:+.6g} m "
                        "(the stop force reached 0)", names, (float(x[3]), 0.0, lim))], False
        side = 1.0 if x[3] > 0 else -1.0
        x_dot = float(x[3 + len(self.coordinate_names)])
        if self.params.offset_limit_action == "abort":
            return x, [("offset_limit",
                        f"trolley offset x = {x[3]:+.6g} m (x_dot {x_dot:+.4g} m/s) "
                        f"reached the travel limit offset_limit_m = +/-{lim:g} m "
                        "(offset_limit_action abort): run ends", names,
                        (float(x[3]), x_dot, lim))], True
        x[3] = side * lim
        q6, qd6, idx = self._split(x)
        x = self._write_rates(x, self._impulse_rates(q6, qd6, {3: 0.0}), idx)
        self.packed[P_X_HELD] = side
        if self.state_event_margin(x, u) <= 0.0:  # pulled off the stop at once: no resting contact
            self.packed[P_X_HELD] = 0.0
        return x, [("end_stop", f"trolley hit the end stop at x = {side * lim:+g} m at "
                    f"{x_dot:+.4g} m/s (inelastic: x_dot set to 0, the other rates from their "
                    "continuous momenta)", names, (float(side * lim), x_dot, lim))], False

    # ---- evaluation ------------------------------------------------------------------------
    def observe(self, x):
        nc = len(self.coordinate_names)
        q, q_dot = np.empty(nc), np.empty(nc)
        w = self.observe_kernel(np.asarray(x, float), self.packed, q, q_dot)
        return q, q_dot, w

    @property
    def orbit_period_s(self) -> float:
        return self.params.orbit.period_s

    def tensions(self, x, u) -> tuple[float, float]:
        return tensions_kernel(np.asarray(x, float), np.asarray(u, float), self.packed)

    def energy(self, x, u=None) -> tuple[float, float]:
        return integrals_kernel(np.asarray(x, float), self.packed)

    def slack_margin(self, x, u) -> float:
        """Event function: min(T1, T2) in N (> 0 taut)."""
        return float(min(self.tensions(x, u)))

    def snapshot(self, step, t, x, u) -> StateSnapshot:
        x = np.asarray(x, float)
        u = np.asarray(u, float)
        q, q_dot, thd = self.observe(x)
        t1, t2 = self.tensions(x, u)
        nc = len(self.coordinate_names)
        l, ld = q[nc - 2:], q_dot[nc - 2:]
        if self.elastic:
            l1c, _, _, l2c, _, _ = self.params.profile.evaluate(x[2 * nc + 1])
            lc = np.array([l1c, l2c])
        else:
            lc = l.copy()
        rc, _, _, _ = orbit_terms(x[2 * nc], self.packed)
        energy, hz = self.energy(x)
        o = self.params.orbit
        # elevator position relative to the station CM (r2 of notes 2.3)
        xo = q[3] if self.offset_free else 0.0
        r2 = math.hypot(xo + l[0] * math.sin(q[1]),
                        self.params.attachment_distance_m + l[0] * math.cos(q[1]))
        return StateSnapshot(
            step=step, time_s=t, model=self.name, coordinate_names=self.coordinate_names,
            q=q, q_dot=q_dot, tether_names=self.tether_names,
            tension=np.array([t1, t2]), length=l.copy(), unstretched_length=lc,
            length_rate=ld.copy(), orbit_radius=rc, true_anomaly=float(x[2 * nc]),
            semi_major_axis=o.semi_major_axis_m, eccentricity=o.eccentricity,
            energy=energy, angular_momentum=hz, output_names=self.output_names,
            outputs=np.array([thd, t1, t2, r2]), input_names=self.input_names)

    # ---- linearization ---------------------------------------------------------------------

    def theta_form(self, l1_m, l2_m, l1_prime=0.0, l2_prime=0.0, l1_second=0.0, l2_second=0.0):
        """Generated App. III matrices (M, C, K, P, B~) in the theta form (' = d/dtheta,
        u~ = u / thetadot^2), rows/cols (psi, alpha, gamma[, x]) for this model's offset mode."""
        r = np.array(linear_theta_form(float(l1_m), float(l2_m), float(l1_prime), float(l2_prime),
                                       float(l1_second), float(l2_second), self.prm))
        mm, cc, kk = (r[16 * i:16 * (i + 1)].reshape(4, 4) for i in range(3))
        pp, bb = r[48:52], r[52:].reshape(4, 4)
        n = 4 if self.offset_free else 3
        return mm[:n, :n], cc[:n, :n], kk[:n, :n], pp[:n], bb[:n]

    def open_loop_poles(self, l1_m, l2_m) -> np.ndarray:
        """Stationkeeping poles in units of the orbit rate (eigenvalues of the theta form)."""
        mm, cc, kk, _, _ = self.theta_form(l1_m, l2_m)
        n = mm.shape[0]
        a = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(mm, kk), -np.linalg.solve(mm, cc)]])
        return np.linalg.eigvals(a)
