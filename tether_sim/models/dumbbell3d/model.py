"""`dumbbell3d`: a subsatellite on a massless elastic tether below a base satellite in orbit.

Source: Abel 2006 (seed 001), ch. 3 and 4, after Vadali & Kim 1991.

Frame and coordinates (Abel fig. 3.3 and appendix C): the local-vertical local-horizontal frame
moves with the base satellite B, x radial (zenith), y along-track, z orbit normal; it turns at
the orbit rate f_dot about z. The subsatellite A sits at
    rho_BA = -r (cos(theta) cos(phi), sin(theta) cos(phi), sin(phi)),
so theta = phi = 0 is A straight below B (nadir), theta is the in-plane and phi the
out-of-plane libration angle, r the separation.

Equations of motion. The OCR of Abel's eq. (3.27) is partly unreadable, so they are derived here
from the Lagrangian per unit mass that Abel prints in nondimensional form as eq. (4.4):
    L/m = 1/2 [r_dot^2 + r^2 phi_dot^2 + r^2 cos^2(phi) (theta_dot + f_dot)^2]
          + 1/2 (mu/R^3) r^2 (3 cos^2(theta) cos^2(phi) - 1) - U_elastic/m
(the second-order gravity-gradient potential of Abel eq. (3.25); base on a Keplerian orbit,
R = p/(1 + e cos f), f_dot = sqrt(mu/p^3)(1 + e cos f)^2, so mu/R^3 = f_dot^2/(1 + e cos f)).
Lagrange's equations give (checked symbolically in tests/test_dumbbell3d_model.py):
    r_ddot     = r phi_dot^2 + r cos^2(phi) w^2 + (mu/R^3) r (3 cos^2 th cos^2 phi - 1) + Q_r/m
    theta_ddot = -f_ddot - 2 w (r_dot/r - phi_dot tan phi) - 3 (mu/R^3) sin th cos th
                 + Q_theta/(m r^2 cos^2 phi)
    phi_ddot   = -2 (r_dot/r) phi_dot - (w^2 + 3 (mu/R^3) cos^2 th) sin phi cos phi + Q_phi/(m r^2)
with w = theta_dot + f_dot. For a circular orbit and tau = n t, lambda = r/L these are Abel's
eq. (4.1).

Tether and reel. The tether is massless and elastic, tension EA (r - l)/l when taut (r > l) and
zero when slack. Two reel models, chosen by `reel_mode`, both physically consistent:
  * "rate": the reel input is the unstretched-length rate l_dot (m/s); l is a state and the
    tension follows from the stretch. This is the plant for reel-rate laws and open-loop reeling.
  * "tension": the reel is an ideal tension servo (the actuator of Abel's Lyapunov law): the
    input is the tension T (N, clipped at >= 0), applied directly to the subsatellite, and the
    reel pays out exactly the unstretched length that gives that tension at the current
    separation, l = EA r / (EA + T). l is then an output, not a state.
Out-of-plane thruster force F_phi (N) acts along the unit vector of increasing phi.

Drag (optional, Abel sec. 4.2): atmosphere at rest in inertial space, exponential density
rho = rho_ref exp((h_ref - h)/h0) with Abel's constants; drag -1/2 Cd A rho |v| v on the
subsatellite (a sphere) and -1/2 Cd_t d rho |v_n| v_n per unit length of the tether (v_n the
velocity component normal to the tether). Abel's nondimensional drag terms (4.33)-(4.37) are
garbled in the OCR, so the forces are computed from first principles: velocities are inertial
velocities of each point (base orbital velocity + relative velocity), the tether load is
integrated by 16-point Gauss-Legendre quadrature and, the tether being massless and straight,
the share s/r of the load at distance s from the base goes to the subsatellite (the rest to the
base, which follows its Keplerian orbit by assumption).

Integrals of motion: `energy` is the Jacobi integral (Hamiltonian in the orbiting frame)
    H = T2 - T0 + V = 1/2 m (r_dot^2 + r^2 phi_dot^2 + r^2 cos^2 phi theta_dot^2)
        - 1/2 m f_dot^2 r^2 cos^2 phi - 1/2 m (mu/R^3) r^2 (3 cos^2 th cos^2 phi - 1) + U_elastic,
conserved on a circular orbit when no force does work (no drag, no thrust, l_dot = 0 in rate
mode, or zero tension in tension mode). `angular_momentum` is the orbit-normal angular momentum
of the subsatellite about the base, m r^2 cos^2 phi (theta_dot + f_dot), which gravity gradient
changes and so is reported, not conserved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from tether_base.bounds import check_values
from tether_base.errors import ParameterError
from tether_base.validation import check_fields
from tether_base.model import ModelDefaults, StateSnapshot
from tether_sim.models.dumbbell3d.bounds import BOUNDS

__all__ = ["Dumbbell3D", "Dumbbell3DParams", "DragParams", "OrbitParams", "EARTH_MU_ABEL"]

# Abel 2006, sec. 3.2 table "General Dimensions": G = 6.67e-11 N m^2/kg^2, M_earth = 5.98e24 kg.
EARTH_MU_ABEL = 6.67e-11 * 5.98e24  # m^3/s^2
EARTH_RADIUS_ABEL_M = 6370e3  # Abel sec. 3.2


@dataclass(frozen=True)
class OrbitParams:
    """Keplerian orbit of the base satellite."""

    semi_major_axis_m: float = EARTH_RADIUS_ABEL_M + 220e3  # Abel ch. 4: 220 km altitude
    eccentricity: float = 0.0
    gravitational_parameter_m3_s2: float = EARTH_MU_ABEL
    earth_radius_m: float = EARTH_RADIUS_ABEL_M

    def __post_init__(self):
        c = check_fields(self, "orbit.")
        c.bounded(BOUNDS.params, "gravitational_parameter_m3_s2", "earth_radius_m",
                  "semi_major_axis_m", "eccentricity")
        e = self.eccentricity
        perigee = self.semi_major_axis_m * (1.0 - e)
        if perigee <= self.earth_radius_m:
            raise ParameterError(
                "orbit.semi_major_axis_m", self.semi_major_axis_m,
                f"such that the perigee a(1-e) exceeds the Earth radius {self.earth_radius_m} m",
            )

    @property
    def mean_motion_rad_s(self) -> float:
        return math.sqrt(self.gravitational_parameter_m3_s2 / self.semi_major_axis_m**3)

    @property
    def period_s(self) -> float:
        return 2.0 * math.pi / self.mean_motion_rad_s


@dataclass(frozen=True)
class DragParams:
    """Abel 2006 nomenclature table, 'Non-Conservative Parameters', and appendix C/D."""

    reference_density_kg_m3: float = 4.47e-9
    reference_altitude_m: float = 120e3
    scale_height_m: float = 10800.0
    subsatellite_drag_coefficient: float = 2.0
    subsatellite_area_m2: float = 2.01
    tether_drag_coefficient: float = 2.0
    tether_diameter_m: float = 0.002  # appendix C: tether radius r = 0.001 m

    def __post_init__(self):
        c = check_fields(self, "drag.")
        c.bounded(BOUNDS.params, "reference_density_kg_m3", "scale_height_m", "tether_diameter_m",
                  "subsatellite_area_m2", "reference_altitude_m", "subsatellite_drag_coefficient",
                  "tether_drag_coefficient")


@dataclass(frozen=True)
class Dumbbell3DParams:
    subsatellite_mass_kg: float = 500.0  # Abel ch. 4
    tether_axial_stiffness_N: float = 200e9 * math.pi * 0.001**2  # EA, E = 200 GPa, r = 1 mm
    reel_mode: str = "tension"  # "tension" or "rate", see module docstring
    orbit: OrbitParams = field(default_factory=OrbitParams)
    drag: DragParams | None = None
    # Actuator limits (ours: Abel 2006 states none). The command gate clips or rejects commands
    # outside them (run.command_bounds), so a rogue command is never integrated as it is.
    # Abel's tensions are O(100-300 N): "about 4" (288 N) at the start of the retrieval, 216 N
    # at the end of the deployment (sec. 4.1.2); the largest any shipped scenario commands is
    # 273.2 N (retrieval), so 1 kN leaves a margin of 3.7. Tension >= 0 always (a tether cannot
    # push). Measured commands per scenario: docs/dumbbell3d.md "Actuator limits".
    tension_max_N: float = 1000.0
    # out-of-plane thrust: at most 34.0 N commanded (stationkeeping, from the 5 deg phi
    # disturbance), 12.9 N in the retrieval; 200 N leaves a margin of 5.9
    thrust_max_N: float = 200.0
    # reel speed, either way (rate mode): the tension-mode reel of the shipped scenarios pays
    # out at up to 32.3 m/s (deployment, |r_dot|), 29.6 m/s reeling in (retrieval); 100 m/s
    # leaves a margin of 3.1
    reel_rate_max_m_s: float = 100.0

    def __post_init__(self):
        c = check_fields(self)
        c.bounded(BOUNDS.params, "subsatellite_mass_kg", "tether_axial_stiffness_N",
                  "tension_max_N", "thrust_max_N", "reel_rate_max_m_s")
        c.choice("reel_mode", options=("tension", "rate"))


# ---- packed parameter vector (what the compiled kernels see) ------------------------------
P_MASS, P_EA, P_MU, P_SEMILATUS, P_ECC, P_RATE_MODE, P_DRAG_ON = range(7)
P_RHO_REF, P_H_REF, P_H0, P_CDS_AS, P_CDT_D, P_EARTH_R = range(7, 13)
N_PACKED = 13

# state layout: theta, phi, r, theta_dot, phi_dot, r_dot, f [, l]
I_TH, I_PH, I_R, I_THD, I_PHD, I_RD, I_F, I_L = range(8)

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)

# Floating-point freedoms the kernels may take: fused multiply-add and reassociation, but no
# "no NaN / no inf" assumptions, so a non-finite state is still detected. The same compiled
# kernel serves every path (sim node, in-process loop, compiled loop), so results agree exactly.
FASTMATH = {"contract", "reassoc", "arcp", "nsz", "afn"}


@numba.njit(cache=True, fastmath=FASTMATH)
def orbit_terms(f, p):
    """(R, R_dot, f_dot, f_ddot, mu/R^3) of the base satellite's Keplerian orbit at true
    anomaly f."""
    mu = p[P_MU]
    semi = p[P_SEMILATUS]
    e = p[P_ECC]
    k2 = mu / semi**3
    eta = 1.0 + e * math.cos(f)
    f_dot = math.sqrt(k2) * eta * eta
    f_ddot = -2.0 * k2 * e * math.sin(f) * eta**3
    radius = semi / eta
    radius_dot = math.sqrt(mu / semi) * e * math.sin(f)
    return radius, radius_dot, f_dot, f_ddot, k2 * eta**3


@numba.njit(cache=True, fastmath=FASTMATH)
def tether_tension(x, u, p):
    """Tension (N) and unstretched length (m) for the state and reel input."""
    r = x[I_R]
    ea = p[P_EA]
    if p[P_RATE_MODE] > 0.5:
        l = x[I_L]
        if r > l:
            return ea * (r - l) / l, l
        return 0.0, l
    tension = max(u[0], 0.0)
    return tension, ea * r / (ea + tension)


@numba.njit(cache=True)
def _density(h, p):
    return p[P_RHO_REF] * math.exp((p[P_H_REF] - h) / p[P_H0])


@numba.njit(cache=True)
def drag_force_on_subsatellite(x, p, gl_nodes, gl_weights):
    """Drag force (N, LVLH components) on the subsatellite, tether share included."""
    th, ph, r = x[I_TH], x[I_PH], x[I_R]
    thd, phd, rd = x[I_THD], x[I_PHD], x[I_RD]
    radius, radius_dot, f_dot, _, _ = orbit_terms(x[I_F], p)
    c_th, s_th, c_ph, s_ph = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    e = np.array([-c_th * c_ph, -s_th * c_ph, -s_ph])  # unit vector base -> subsatellite
    # d e / dt in the rotating frame
    e_dot = np.array([s_th * c_ph * thd + c_th * s_ph * phd,
                      -c_th * c_ph * thd + s_th * s_ph * phd,
                      -c_ph * phd])
    force = np.zeros(3)
    # subsatellite
    pos = r * e
    rel_vel = rd * e + r * e_dot
    v = np.array([radius_dot + rel_vel[0] - f_dot * pos[1],
                  radius * f_dot + rel_vel[1] + f_dot * pos[0],
                  rel_vel[2]])
    h = math.sqrt((radius + pos[0]) ** 2 + pos[1] ** 2 + pos[2] ** 2) - p[P_EARTH_R]
    speed = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    force -= 0.5 * p[P_CDS_AS] * _density(h, p) * speed * v
    # tether, share s/r of each element's load carried by the subsatellite
    for i in range(gl_nodes.size):
        s = 0.5 * r * (gl_nodes[i] + 1.0)
        w = 0.5 * r * gl_weights[i]
        pos = s * e
        rel_vel = (s / r) * rd * e + s * e_dot
        v = np.array([radius_dot + rel_vel[0] - f_dot * pos[1],
                      radius * f_dot + rel_vel[1] + f_dot * pos[0],
                      rel_vel[2]])
        v_along = v[0] * e[0] + v[1] * e[1] + v[2] * e[2]
        vn = v - v_along * e
        vn_mag = math.sqrt(vn[0] ** 2 + vn[1] ** 2 + vn[2] ** 2)
        h = math.sqrt((radius + pos[0]) ** 2 + pos[1] ** 2 + pos[2] ** 2) - p[P_EARTH_R]
        force -= w * (s / r) * 0.5 * p[P_CDT_D] * _density(h, p) * vn_mag * vn
    return force


@numba.njit(cache=True, fastmath=FASTMATH)
def rhs_kernel(t, x, u, p, xdot):
    """Write the state derivative into xdot;
    u = [tension_N or reel_rate_m_s, thrust_out_of_plane_N].

    In place because an allocation costs about as much as the arithmetic here (measured: 84 ns
    for a 7-vector against ~80 ns for the whole right-hand side).
    """
    th, ph, r = x[I_TH], x[I_PH], x[I_R]
    thd, phd, rd = x[I_THD], x[I_PHD], x[I_RD]
    m = p[P_MASS]
    _, _, f_dot, f_ddot, mu_r3 = orbit_terms(x[I_F], p)
    c_th, s_th, c_ph, s_ph = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    w = thd + f_dot
    tension, _ = tether_tension(x, u, p)
    q_r = -tension
    q_th = 0.0
    q_ph = u[1] * r
    if p[P_DRAG_ON] > 0.5:
        fd = drag_force_on_subsatellite(x, p, _GL_NODES, _GL_WEIGHTS)
        q_r += -(fd[0] * c_th * c_ph + fd[1] * s_th * c_ph + fd[2] * s_ph)
        q_th += r * c_ph * (fd[0] * s_th - fd[1] * c_th)
        q_ph += r * (fd[0] * c_th * s_ph + fd[1] * s_th * s_ph - fd[2] * c_ph)
    xdot[I_TH] = thd
    xdot[I_PH] = phd
    xdot[I_R] = rd
    xdot[I_THD] = (-f_ddot - 2.0 * w * (rd / r - phd * s_ph / c_ph)
                   - 3.0 * mu_r3 * s_th * c_th + q_th / (m * r * r * c_ph * c_ph))
    xdot[I_PHD] = (-2.0 * (rd / r) * phd - (w * w + 3.0 * mu_r3 * c_th * c_th) * s_ph * c_ph
                   + q_ph / (m * r * r))
    xdot[I_RD] = (r * phd * phd + r * c_ph * c_ph * w * w
                  + mu_r3 * r * (3.0 * c_th * c_th * c_ph * c_ph - 1.0) + q_r / m)
    xdot[I_F] = f_dot
    if p[P_RATE_MODE] > 0.5:
        xdot[I_L] = u[0]


@numba.njit(cache=True)
def observe_kernel(x, p, q, q_dot):
    """What a controller sees: fills q = [theta, phi, r] and q_dot; returns the orbit rate
    (rad/s)."""
    q[0], q[1], q[2] = x[I_TH], x[I_PH], x[I_R]
    q_dot[0], q_dot[1], q_dot[2] = x[I_THD], x[I_PHD], x[I_RD]
    _, _, f_dot, _, _ = orbit_terms(x[I_F], p)
    return f_dot


@numba.njit(cache=True)
def jacobi_integral(x, u, p):
    """Jacobi integral H (J) and orbit-normal angular momentum (kg m^2/s), see module docstring."""
    th, ph, r = x[I_TH], x[I_PH], x[I_R]
    thd, phd, rd = x[I_THD], x[I_PHD], x[I_RD]
    m = p[P_MASS]
    _, _, f_dot, _, mu_r3 = orbit_terms(x[I_F], p)
    c_ph2 = math.cos(ph) ** 2
    t2 = 0.5 * m * (rd * rd + r * r * phd * phd + r * r * c_ph2 * thd * thd)
    t0 = 0.5 * m * f_dot * f_dot * r * r * c_ph2
    v_grav = -0.5 * m * mu_r3 * r * r * (3.0 * math.cos(th) ** 2 * c_ph2 - 1.0)
    v_el = 0.0
    if p[P_RATE_MODE] > 0.5:
        l = x[I_L]
        if r > l:
            v_el = 0.5 * p[P_EA] * (r - l) ** 2 / l
    h_z = m * r * r * c_ph2 * (thd + f_dot)
    return t2 - t0 + v_grav + v_el, h_z


class Dumbbell3D(ModelDefaults):
    """The `dumbbell3d` model (see module docstring)."""

    name = "dumbbell3d"
    bounds = BOUNDS
    coordinate_names = ("theta", "phi", "r")
    tether_names = ("tether",)

    def __init__(self, params: Dumbbell3DParams):
        self.params = params
        self.rate_mode = params.reel_mode == "rate"
        self.state_names = (
            ("theta", "phi", "r", "theta_dot", "phi_dot", "r_dot", "true_anomaly")
            + (("unstretched_length",) if self.rate_mode else ()))
        self.input_names = (
            ("reel_rate_m_s" if self.rate_mode else "tension_N"), "thrust_out_of_plane_N")
        self.output_names = ("orbit_rate_rad_s", "subsatellite_altitude_m")
        self.packed = self._pack(params)
        self.rhs_kernel = rhs_kernel
        self.observe_kernel = observe_kernel

    @staticmethod
    def _pack(params: Dumbbell3DParams) -> np.ndarray:
        o = params.orbit
        p = np.zeros(N_PACKED)
        p[P_MASS] = params.subsatellite_mass_kg
        p[P_EA] = params.tether_axial_stiffness_N
        p[P_MU] = o.gravitational_parameter_m3_s2
        p[P_SEMILATUS] = o.semi_major_axis_m * (1.0 - o.eccentricity**2)
        p[P_ECC] = o.eccentricity
        p[P_RATE_MODE] = 1.0 if params.reel_mode == "rate" else 0.0
        p[P_EARTH_R] = o.earth_radius_m
        d = params.drag
        if d is not None:
            p[P_DRAG_ON] = 1.0
            p[P_RHO_REF] = d.reference_density_kg_m3
            p[P_H_REF] = d.reference_altitude_m
            p[P_H0] = d.scale_height_m
            p[P_CDS_AS] = d.subsatellite_drag_coefficient * d.subsatellite_area_m2
            p[P_CDT_D] = d.tether_drag_coefficient * d.tether_diameter_m
        else:
            p[P_H0] = 1.0
        return p

    # ---- state construction ------------------------------------------------------------
    def initial_state(self, *, theta_rad=0.0, phi_rad=0.0, r_m, theta_dot_rad_s=0.0,
                      phi_dot_rad_s=0.0, r_dot_m_s=0.0, true_anomaly_rad=0.0,
                      unstretched_length_m=None) -> np.ndarray:
        """State vector; in rate mode the unstretched length defaults to r (just taut)."""
        given = check_values(self.initial_state_bounds(), {
            "theta_rad": theta_rad, "phi_rad": phi_rad, "r_m": r_m,
            "theta_dot_rad_s": theta_dot_rad_s, "phi_dot_rad_s": phi_dot_rad_s,
            "r_dot_m_s": r_dot_m_s, "true_anomaly_rad": true_anomaly_rad,
            "unstretched_length_m": unstretched_length_m})
        x = [given[k] for k in ("theta_rad", "phi_rad", "r_m", "theta_dot_rad_s",
                                "phi_dot_rad_s", "r_dot_m_s", "true_anomaly_rad")]
        if self.rate_mode:
            l0 = given["unstretched_length_m"]
            x.append(given["r_m"] if l0 is None else l0)
        x = np.array(x, dtype=float)
        if not np.all(np.isfinite(x)):
            raise ParameterError("initial_state", x.tolist(), "finite numbers")
        return x

    # ---- evaluation --------------------------------------------------------------------
    def input_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high): tension in [0, tension_max_N] or reel rate within +/- reel_rate_max_m_s,
        thrust within +/- thrust_max_N (Dumbbell3DParams)."""
        pr = self.params
        reel = ((-pr.reel_rate_max_m_s, pr.reel_rate_max_m_s) if self.rate_mode
                else (0.0, pr.tension_max_N))
        return (np.array([reel[0], -pr.thrust_max_N]), np.array([reel[1], pr.thrust_max_N]))

    def observe(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(q, q_dot, orbit_rate_rad_s) as a controller sees them."""
        q, q_dot = np.empty(3), np.empty(3)
        f_dot = self.observe_kernel(np.asarray(x, float), self.packed, q, q_dot)
        return q, q_dot, f_dot

    @property
    def orbit_period_s(self) -> float:
        return self.params.orbit.period_s

    def tensions(self, x, u) -> tuple[float]:
        """(tension N,) of the one tether."""
        return (tether_tension(np.asarray(x, float), np.asarray(u, float), self.packed)[0],)

    def tension_and_unstretched_length(self, x, u) -> tuple[float, float]:
        """(tension N, unstretched length m): in tension mode the length is r (no stretch)."""
        return tether_tension(np.asarray(x, float), np.asarray(u, float), self.packed)

    def energy(self, x, u=None) -> tuple[float, float]:
        """(Jacobi integral J, angular momentum h_z); u only matters in tension mode, where the
        reel's work enters (None: zero input)."""
        u = np.zeros(len(self.input_names)) if u is None else np.asarray(u, float)
        return jacobi_integral(np.asarray(x, float), u, self.packed)

    def slack_margin(self, x, u) -> float:
        """Event function g: > 0 taut, <= 0 slack (m of stretch in rate mode; N in tension mode)."""
        if self.rate_mode:
            return float(x[I_R] - x[I_L])
        return float(u[0])

    def snapshot(self, step: int, t: float, x: np.ndarray, u: np.ndarray) -> StateSnapshot:
        x = np.asarray(x, float)
        u = np.asarray(u, float)
        q, q_dot, f_dot = self.observe(x)
        tension, l = self.tension_and_unstretched_length(x, u)
        radius, _, _, _, _ = orbit_terms(x[I_F], self.packed)
        energy, h_z = self.energy(x, u)
        o = self.params.orbit
        altitude = radius - x[I_R] * math.cos(x[I_TH]) * math.cos(x[I_PH]) - o.earth_radius_m
        return StateSnapshot(
            step=step, time_s=t, model=self.name,
            coordinate_names=self.coordinate_names, q=q, q_dot=q_dot,
            tether_names=self.tether_names,
            tension=np.array([tension]), length=np.array([x[I_R]]),
            unstretched_length=np.array([l]), length_rate=np.array([x[I_RD]]),
            orbit_radius=radius, true_anomaly=float(x[I_F]),
            semi_major_axis=o.semi_major_axis_m, eccentricity=o.eccentricity,
            energy=energy, angular_momentum=h_z,
            output_names=self.output_names, outputs=np.array([f_dot, altitude]),
            input_names=self.input_names,
        )

