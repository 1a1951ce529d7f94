"""`pumping`: two point masses on a rigid tether of commanded length, free mass-centre orbit.

Source: Ferro Ardanuy 2017 (seed 003), "Increasing orbital energy via tether retrieval and
deployment in a synchronous configuration", ch. II. The OCR lost most of the thesis's
equations (1)-(19); they are rebuilt here from first principles along the thesis's own route
(Newton's second law for the mass centre, Euler's second law about it), and checked in
tests/test_pumping_model.py against the invariants below. Derivation and conventions:
docs/pumping.md.

System. Masses m1 (upper) and m2 = k m1 (lower; k = `mass_factor`, the thesis's m2/m1) on a
massless, rigid tether of length l(t) in one orbit plane. The mass centre C is at (r, nu), polar
coordinates about the Earth's centre (nu: true anomaly of C measured from its initial radius);
theta is the libration angle between the local vertical (C's radius) and the tether, positive in
the sense of the orbital motion. In the frame (radial, along-track) at C:
    r1 = (r + l1 cos theta,  l1 sin theta),   l1 = m2 l / M   (M = m1 + m2)
    r2 = (r - l2 cos theta, -l2 sin theta),   l2 = m1 l / M
so theta > 0 puts the upper mass ahead: the thesis's Fig. 1, where the net gravity force has a
component along the motion. Gravity is exact point-mass gravity on each end, g_i = -mu r_i/|r_i|^3
(not only its first-order gradient): the orbit of C is not Keplerian.

Equations of motion (psi = nu + theta, the tether's inertial angle; m_r = m1 m2 / M):
    M (r_ddot - r nu_dot^2)         = F_radial,   F = m1 g1 + m2 g2
    M (r nu_ddot + 2 r_dot nu_dot)  = F_along
    m_r (l psi_ddot + 2 l_dot psi_dot) = m_r (g1 - g2) . e_perp + tau / l
with e = (cos theta, sin theta) along the tether, e_perp = (-sin theta, cos theta), and
(g1 - g2) . e_perp = mu r sin(theta) (1/|r1|^3 - 1/|r2|^3): the libration equation (thesis eq. 17)
with exact c1 = mu/|r1|^3, c2 = mu/|r2|^3 (its eqs. 18-19). tau is an optional couple
(`libration_couple_N_m`): equal and opposite forces tau/l normal to the tether on the two masses,
e.g. thrusters; zero net force, torque tau. The thesis has no such actuator; the pumping
controller uses it only to slew the tether between stages (see tether_control.pumping).

Reel. The tether length is the only control of the thesis. A reel is a rate servo: the input is
the commanded length rate, and the reel follows it with time constant `reel_time_constant_s`,
    l_ddot = (u_rate - l_dot) / tau_reel,
so l and l_dot are states and the length changes smoothly (a zero-order-held rate command
would otherwise jump l_dot at every control step). The tension the reel holds follows from the
relative motion along the tether,
    T = m_r [ (g1 - g2) . e + l psi_dot^2 - l_ddot ],
and is reported; the rigid-tether model needs T > 0 (`slack_margin` is T).

Integrals, exact for this model (tests check them):
  * total angular momentum about the Earth's centre, H = M r^2 nu_dot + m_r l^2 psi_dot, changes
    only by the couple: dH/dt = tau (gravity is central on each mass, the tension internal);
  * total energy E = 1/2 M (r_dot^2 + r^2 nu_dot^2) + 1/2 m_r (l_dot^2 + l^2 psi_dot^2)
    - mu m1/|r1| - mu m2/|r2| changes only by the work of the reel and the couple:
    dE/dt = -T l_dot + tau psi_dot. That work and the couple's angular impulse are integrated
    as two extra states (`actuator_work_J`, `couple_impulse_N_m_s`), so the balance is checked
    to the integrator's tolerance.

Orbital elements of C (thesis eqs. 49-51), osculating, from C's position and velocity with the
Earth's mu: h = r^2 nu_dot (per unit mass), energy eps = v^2/2 - mu/r, a = -mu/(2 eps),
e = |v x h / mu - r_hat|, p = h^2/mu. C's orbit is not Keplerian (the dumbbell's gravity differs
from a point mass's by terms of order (m_r/M)(l/r)^2), so the osculating elements oscillate with
the libration and the length even when nothing is gained; with e ~ 1e-4, a follows p = h^2/mu to
within 2 a e delta(e) (a few tenths of a metre here), so a change of a is a change of the mass
centre's angular momentum unless e moves. docs/pumping.md has the bookkeeping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from tether_base.bounds import check_values
from tether_base.errors import ParameterError
from tether_base.model import ModelDefaults, StateSnapshot
from tether_base.validation import NODE_FLOAT_MAX, check_fields
from tether_sim.models.pumping.bounds import BOUNDS

__all__ = ["Pumping", "PumpingParams", "OrbitElements", "orbit_elements", "EARTH_MU_M3_S2",
           "EARTH_RADIUS_M", "STATE_NAMES"]

EARTH_MU_M3_S2 = 3.986004418e14  # WGS 84 (the thesis does not print its value)
EARTH_RADIUS_M = 6378.137e3  # WGS 84 equatorial radius: the lowest radius a run may start at

STATE_NAMES = ("r", "nu", "theta", "l", "r_dot", "nu_dot", "theta_dot", "l_dot",
               "actuator_work_J", "couple_impulse_N_m_s")
I_R, I_NU, I_TH, I_L, I_RD, I_NUD, I_THD, I_LD, I_W, I_J = range(10)
N_STATE = 10

# packed parameter vector
P_MU, P_M1, P_M2, P_TAU_REEL = range(4)
N_PACKED = 4

# the same freedoms as the other models' kernels: no "no NaN / no inf" assumptions
FASTMATH = {"contract", "reassoc", "arcp", "nsz", "afn"}


@dataclass(frozen=True)
class PumpingParams:
    """Defaults: the thesis's mission case (sec. 3.4) where it gives one, ours where marked."""

    upper_mass_kg: float = 1000.0  # m1; ours: the thesis gives only the ratio, and every
    # result per unit mass (a, e, angles, lengths) is independent of it
    mass_factor: float = 1.0  # k = m2/m1 (thesis sec. 3.1: 0.5 "when the lower mass is half")
    # ours: a reel servo slower than the 10 s control step, so that the zero-order-held rate
    # command's steps do not jerk the tether (a step of du costs du/tau of acceleration)
    reel_time_constant_s: float = 20.0
    gravitational_parameter_m3_s2: float = EARTH_MU_M3_S2
    earth_radius_m: float = EARTH_RADIUS_M
    # actuator limits (ours: the thesis states none), about 3 times the largest command of any
    # shipped scenario: the slews of pumping_mission peak at 6.6e7 N m (turning a 100 km
    # tether by 46 deg in 600 s), the reel at 71.1 m/s (retrieval from 100 km at 45 deg)
    couple_max_N_m: float = 2.0e8
    reel_rate_max_m_s: float = 200.0
    # the radius whose circular period is the run's orbit period P (duration_orbits, the
    # figures' time axis in orbits): the thesis's P is that of the initial orbit, so scenarios
    # set it to the initial r (the default is the thesis's 8000 km cases)
    reference_orbit_radius_m: float = 8.0e6
    # the run ends when the tether gets this short (the libration equation divides by l)
    min_length_m: float = 10.0

    def __post_init__(self):
        c = check_fields(self)
        c.bounded(BOUNDS.params, "upper_mass_kg", "mass_factor", "reel_time_constant_s",
                  "gravitational_parameter_m3_s2", "earth_radius_m", "couple_max_N_m",
                  "reel_rate_max_m_s", "min_length_m")
        # the table's static range, then the one that needs the Earth's radius
        c.bounded(BOUNDS.params, "reference_orbit_radius_m")
        c.number("reference_orbit_radius_m", gt=self.earth_radius_m, le=NODE_FLOAT_MAX, unit="m",
                 note="above the Earth's surface")

    @property
    def lower_mass_kg(self) -> float:
        return self.upper_mass_kg * self.mass_factor

    @property
    def total_mass_kg(self) -> float:
        return self.upper_mass_kg + self.lower_mass_kg

    @property
    def reduced_mass_kg(self) -> float:
        return self.upper_mass_kg * self.lower_mass_kg / self.total_mass_kg


@numba.njit(cache=True, fastmath=FASTMATH)
def end_distances(x, p):
    """(|r1|, |r2|): the two masses' distances from the Earth's centre (thesis eqs. 21-22)."""
    r, th, l = x[I_R], x[I_TH], x[I_L]
    m1, m2 = p[P_M1], p[P_M2]
    l1 = m2 * l / (m1 + m2)
    l2 = m1 * l / (m1 + m2)
    c = math.cos(th)
    return (math.sqrt(r * r + l1 * l1 + 2.0 * r * l1 * c),  # law of cosines
            math.sqrt(r * r + l2 * l2 - 2.0 * r * l2 * c))


@numba.njit(cache=True, fastmath=FASTMATH)
def end_gravity(x, p):
    """(c1, c2, r1 . e, r2 . e): mu/|r_i|^3 of the two masses and their positions along e."""
    r, th, l = x[I_R], x[I_TH], x[I_L]
    m1, m2 = p[P_M1], p[P_M2]
    big_m = m1 + m2
    c = math.cos(th)
    d1, d2 = end_distances(x, p)
    return (p[P_MU] / (d1 * d1 * d1), p[P_MU] / (d2 * d2 * d2),
            r * c + m2 * l / big_m, r * c - m1 * l / big_m)


@numba.njit(cache=True, fastmath=FASTMATH)
def rhs_kernel(t, x, u, p, xdot):
    """State derivative into xdot; u = [tether_length_rate_m_s, libration_couple_N_m]."""
    r, th, l = x[I_R], x[I_TH], x[I_L]
    rd, nud, thd, ld = x[I_RD], x[I_NUD], x[I_THD], x[I_LD]
    m1, m2 = p[P_M1], p[P_M2]
    big_m = m1 + m2
    m_r = m1 * m2 / big_m
    l1 = m2 * l / big_m
    l2 = m1 * l / big_m
    s, c = math.sin(th), math.cos(th)
    c1, c2, r1e, r2e = end_gravity(x, p)
    # net gravity on the system, (radial, along-track) components at C
    f_rad = -(m1 * c1 * (r + l1 * c) + m2 * c2 * (r - l2 * c))
    f_along = -(m1 * c1 * l1 * s - m2 * c2 * l2 * s)  # = m_r l s (c2 - c1): > 0 for theta > 0
    psid = nud + thd
    tau = u[1]
    ldd = (u[0] - ld) / p[P_TAU_REEL]
    nudd = (f_along / big_m - 2.0 * rd * nud) / r
    psidd = (-2.0 * ld * psid + r * s * (c1 - c2) + tau / (m_r * l)) / l
    tension = m_r * (-(c1 * r1e - c2 * r2e) + l * psid * psid - ldd)
    xdot[I_R] = rd
    xdot[I_NU] = nud
    xdot[I_TH] = thd
    xdot[I_L] = ld
    xdot[I_RD] = r * nud * nud + f_rad / big_m
    xdot[I_NUD] = nudd
    xdot[I_THD] = psidd - nudd
    xdot[I_LD] = ldd
    xdot[I_W] = -tension * ld + tau * psid  # the reel's and the couple's power
    xdot[I_J] = tau


@numba.njit(cache=True, fastmath=FASTMATH)
def tension_kernel(x, u, p):
    """Tether tension (N) the reel holds at state x under input u (see module docstring)."""
    l = x[I_L]
    m1, m2 = p[P_M1], p[P_M2]
    m_r = m1 * m2 / (m1 + m2)
    c1, c2, r1e, r2e = end_gravity(x, p)
    psid = x[I_NUD] + x[I_THD]
    ldd = (u[0] - x[I_LD]) / p[P_TAU_REEL]
    return m_r * (-(c1 * r1e - c2 * r2e) + l * psid * psid - ldd)


@numba.njit(cache=True)
def observe_kernel(x, p, q, q_dot):
    """q = [r, nu, theta, l], q_dot their rates; returns C's angular rate nu_dot (rad/s)."""
    for i in range(4):
        q[i] = x[i]
        q_dot[i] = x[4 + i]
    return x[I_NUD]


@dataclass(frozen=True)
class OrbitElements:
    """Osculating elements of the mass centre (thesis eqs. 49-51), SI units."""

    semi_major_axis_m: float
    eccentricity: float
    semi_latus_rectum_m: float
    specific_angular_momentum_m2_s: float  # |r x v| of C, per unit mass
    specific_energy_J_kg: float


def orbit_elements(r_m, r_dot_m_s, nu_dot_rad_s, mu_m3_s2: float) -> OrbitElements:
    """Elements of C from its polar state; arrays broadcast (each field then an array)."""
    r = np.asarray(r_m, float)
    rd = np.asarray(r_dot_m_s, float)
    h = r * r * np.asarray(nu_dot_rad_s, float)
    v_t = h / r
    eps = 0.5 * (rd * rd + v_t * v_t) - mu_m3_s2 / r
    # e vector = (v x h)/mu - r_hat in (radial, along-track): (v_t h/mu - 1, -r_dot h/mu)
    e_rad = v_t * h / mu_m3_s2 - 1.0
    e_along = -rd * h / mu_m3_s2
    return OrbitElements(semi_major_axis_m=-mu_m3_s2 / (2.0 * eps),
                         eccentricity=np.hypot(e_rad, e_along),
                         semi_latus_rectum_m=h * h / mu_m3_s2,
                         specific_angular_momentum_m2_s=h, specific_energy_J_kg=eps)


class Pumping(ModelDefaults):
    """The `pumping` model (see module docstring)."""

    name = "pumping"
    bounds = BOUNDS
    state_names = STATE_NAMES
    coordinate_names = ("r", "nu", "theta", "l")
    input_names = ("tether_length_rate_m_s", "libration_couple_N_m")
    tether_names = ("tether",)
    output_names = ("orbit_rate_rad_s", "semi_major_axis_m", "eccentricity",
                    "semi_latus_rectum_m", "cm_angular_momentum_m2_s",
                    "total_angular_momentum_kg_m2_s",
                    "total_energy_J", "actuator_work_J", "couple_impulse_N_m_s", "tension_N")

    def __init__(self, params: PumpingParams):
        self.params = params
        p = np.zeros(N_PACKED)
        p[P_MU] = params.gravitational_parameter_m3_s2
        p[P_M1] = params.upper_mass_kg
        p[P_M2] = params.lower_mass_kg
        p[P_TAU_REEL] = params.reel_time_constant_s
        self.packed = p
        self.rhs_kernel = rhs_kernel
        self.observe_kernel = observe_kernel

    # ---- state construction ------------------------------------------------------------
    def initial_state(self, *, r_m, theta_rad=0.0, l_m, nu_rad=0.0, r_dot_m_s=0.0,
                      nu_dot_rad_s=None, theta_dot_rad_s=0.0, l_dot_m_s=0.0) -> np.ndarray:
        """State vector. nu_dot defaults to the circular Keplerian rate sqrt(mu/r^3) of C (the
        thesis: "an initial circular orbit"); a scenario may give theta_deg (tether_base.
        model_file converts *_deg keys). Both masses must be above the Earth's surface."""
        pr = self.params
        given = check_values(self.initial_state_bounds(), {
            "r_m": r_m, "theta_rad": theta_rad, "l_m": l_m, "nu_rad": nu_rad,
            "r_dot_m_s": r_dot_m_s, "nu_dot_rad_s": nu_dot_rad_s,
            "theta_dot_rad_s": theta_dot_rad_s, "l_dot_m_s": l_dot_m_s})
        r_m, theta_rad, l_m, nu_rad, r_dot_m_s, nu_dot_rad_s, theta_dot_rad_s, l_dot_m_s = (
            given.values())
        lowest = r_m - pr.upper_mass_kg / pr.total_mass_kg * l_m * math.cos(theta_rad)
        if lowest <= pr.earth_radius_m:
            raise ParameterError("initial_state.r_m", r_m,
                                 "a mass-centre radius that keeps the lower mass above the "
                                 f"Earth's surface ({pr.earth_radius_m:.0f} m; it would be at "
                                 f"{lowest:.0f} m)")
        if nu_dot_rad_s is None:
            nu_dot_rad_s = math.sqrt(pr.gravitational_parameter_m3_s2 / r_m**3)
        x = np.array([r_m, nu_rad, theta_rad, l_m, r_dot_m_s, nu_dot_rad_s, theta_dot_rad_s,
                      l_dot_m_s, 0.0, 0.0], dtype=float)
        if not np.all(np.isfinite(x)):
            raise ParameterError("initial_state", x.tolist(), "finite numbers")
        return x

    # ---- evaluation --------------------------------------------------------------------
    @property
    def orbit_period_s(self) -> float:
        """Circular Keplerian period at `reference_orbit_radius_m` (the thesis's P)."""
        pr = self.params
        return 2.0 * math.pi * math.sqrt(pr.reference_orbit_radius_m**3
                                         / pr.gravitational_parameter_m3_s2)

    def input_limits(self) -> tuple[np.ndarray, np.ndarray]:
        pr = self.params
        return (np.array([-pr.reel_rate_max_m_s, -pr.couple_max_N_m]),
                np.array([pr.reel_rate_max_m_s, pr.couple_max_N_m]))

    def observe(self, x):
        q, q_dot = np.empty(4), np.empty(4)
        w = self.observe_kernel(np.asarray(x, float), self.packed, q, q_dot)
        return q, q_dot, w

    def tensions(self, x, u) -> tuple[float]:
        return (float(tension_kernel(np.asarray(x, float), np.asarray(u, float), self.packed)),)

    def energy(self, x, u=None) -> tuple[float, float]:
        """(total energy E J, total angular momentum H kg m^2/s about the Earth's centre)."""
        x = np.asarray(x, float)
        pr = self.params
        m1, m2, big_m, m_r = (pr.upper_mass_kg, pr.lower_mass_kg, pr.total_mass_kg,
                              pr.reduced_mass_kg)
        r, l, rd, nud, ld = x[I_R], x[I_L], x[I_RD], x[I_NUD], x[I_LD]
        psid = nud + x[I_THD]
        d1, d2 = end_distances(x, self.packed)
        potential = -pr.gravitational_parameter_m3_s2 * (m1 / d1 + m2 / d2)
        kinetic = (0.5 * big_m * (rd * rd + r * r * nud * nud)
                   + 0.5 * m_r * (ld * ld + l * l * psid * psid))
        return float(kinetic + potential), float(big_m * r * r * nud + m_r * l * l * psid)

    def gravity_terms(self, r_m: float, theta_rad: float, l_m: float) -> tuple[float, float, float]:
        """(c1, c2, a_along): mu/|r_i|^3 of the two masses and the along-track acceleration of
        the mass centre from gravity, F_along/M, in a configuration (r, theta, l). The
        pumping controller's tracking law and slew use it (one definition of the gravity)."""
        x = np.zeros(N_STATE)
        x[I_R], x[I_TH], x[I_L] = r_m, theta_rad, l_m
        c1, c2, _, _ = end_gravity(x, self.packed)
        pr = self.params
        share = pr.reduced_mass_kg / pr.total_mass_kg
        return float(c1), float(c2), float(share * l_m * math.sin(theta_rad) * (c2 - c1))

    def elements(self, x) -> OrbitElements:
        """Osculating elements of the mass centre at state x."""
        x = np.asarray(x, float)
        return orbit_elements(x[I_R], x[I_RD], x[I_NUD], self.params.gravitational_parameter_m3_s2)

    def elements_of_states(self, states: np.ndarray) -> OrbitElements:
        """Elements along a run: states one per row."""
        s = np.asarray(states, float)
        return orbit_elements(s[:, I_R], s[:, I_RD], s[:, I_NUD],
                              self.params.gravitational_parameter_m3_s2)

    def slack_margin(self, x, u) -> float:
        """The tension (N): the rigid-tether model holds only while the tether pulls."""
        return self.tensions(x, u)[0]

    def state_event_margin(self, x, u) -> float:
        """> 0 while the tether is longer than min_length_m and both masses above the Earth's
        surface (m: the smaller of the two distances)."""
        x = np.asarray(x, float)
        pr = self.params
        d1, d2 = end_distances(x, self.packed)
        return min(x[I_L] - pr.min_length_m, min(d1, d2) - pr.earth_radius_m)

    def on_state_event(self, x, u):
        """The run ends where the margin reached 0, with an event saying which limit."""
        x = np.asarray(x, float)
        pr = self.params
        d1, d2 = end_distances(x, self.packed)
        if x[I_L] - pr.min_length_m <= min(d1, d2) - pr.earth_radius_m:
            detail = (f"tether length l = {x[I_L]:.6g} m reached min_length_m = "
                      f"{pr.min_length_m:g} m: run ends")
        else:
            detail = (f"a mass reached the Earth's surface (radius {pr.earth_radius_m:.0f} m): "
                      "run ends")
        note = ("limit", detail, ("l_m", "r_m", "theta_rad"),
                (float(x[I_L]), float(x[I_R]), float(x[I_TH])))
        return x.copy(), [note], True

    def snapshot(self, step, t, x, u) -> StateSnapshot:
        x = np.asarray(x, float)
        u = np.asarray(u, float)
        q, q_dot, w = self.observe(x)
        tension = self.tensions(x, u)[0]
        energy, h_total = self.energy(x, u)
        el = self.elements(x)
        return StateSnapshot(
            step=step, time_s=t, model=self.name, coordinate_names=self.coordinate_names,
            q=q, q_dot=q_dot, tether_names=self.tether_names,
            tension=np.array([tension]), length=np.array([x[I_L]]),
            unstretched_length=np.array([x[I_L]]),  # rigid tether
            length_rate=np.array([x[I_LD]]), orbit_radius=float(x[I_R]),
            true_anomaly=float(x[I_NU]), semi_major_axis=float(el.semi_major_axis_m),
            eccentricity=float(el.eccentricity), energy=energy, angular_momentum=h_total,
            output_names=self.output_names,
            outputs=np.array([w, el.semi_major_axis_m, el.eccentricity, el.semi_latus_rectum_m,
                              el.specific_angular_momentum_m2_s, h_total, energy, x[I_W], x[I_J],
                              tension]),
            input_names=self.input_names)
