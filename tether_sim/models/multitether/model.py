"""`multitether`: a rigid hub with N point-mass collectors on massless tethers (a spinning,
tethered interferometer).

Source: the report "Dynamics Model for a Multi-Tethered Space-Based Interferometer" (seed 004):
a rigid body R (mass centre O) and N point masses P_i tied at points A_i fixed to R by massless
tethers that pull but never push; 6 + 3N degrees of freedom; Newton-Euler momentum principles
(its eqs. 1-15), linear elastic and viscoelastic tethers (eqs. 17-18), inextensible tethers with
a known tension or a prescribed length, prescribed motion through Lagrange multipliers with the
physical constraint forces recovered (eqs. 24-31). Conventions, equations and what was measured:
docs/multitether.md.

Where this model departs from the report, and why:
- coordinates: hub position R0 and the hub attitude as a quaternion (the report's 1-2-3 Euler
  angles are singular at psi_2 = +/-90 deg, its eq. 20), collector inertial positions p_i; hub
  velocity v0 (inertial), hub body rate omega, collector velocities v_i. In these the mass matrix
  is block diagonal, so a step is O(N). The report's generalised mass matrix (eq. 15, relative
  coordinates l_i, theta_i, phi_i) is built only as a check (`generalized_mass_matrix`).
- viscoelastic law: eq. 18 is partly unreadable in the OCR; it reads as
  T = EA (l - l0) / l0 + C (l_dot - l0_dot) for l > l0, which is what is used (C in N s/m),
  clamped at T >= 0 (a tether does not push) and T = 0 for l <= l0.
- eq. 31 (physical constraint forces from the multipliers through ([B]^T [A])^-1): in our
  velocities the generalised forces are the physical forces and torques themselves (B = 1,
  A = 1), so J^T lambda is already what an actuator supplies; each prescription's scalar is
  reported (`constraint_*` outputs).
- the model is not in orbit (L2, no gravity: the report leaves gravity out): orbit_rate_rad_s
  is 0.0 and the orbit fields of the state are 0; `orbit_period_s` is the nominal spin period.

Integrals (`energy`): E = kinetic energy + elastic energy (J) and |H_c|, the angular momentum
about the system mass centre (kg m^2/s). Two quadrature states close the energy balance:
damper_work_J (energy the dampers dissipated) and actuator_work_J (work done on the system by
the external loads, reels, winches and constraint forces): E - E0 = actuator - damper work.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tether_base.errors import ParameterError, ScenarioError
from tether_base.model import ModelDefaults, StateSnapshot
from tether_base.bounds import check_values
from tether_base.validation import check_fields, choice, finite_vector, number
from tether_sim.models.multitether import dynamics as dyn
from tether_sim.models.multitether.bounds import (BOUNDS, PRESCRIBED, PRESCRIBED_RATE,
                                                  PROFILE_PARAMS)

__all__ = ["MultiTether", "MultiTetherParams", "Prescription", "parse_prescriptions",
           "LAWS", "elastic_equilibrium_length"]

LAWS = {"elastic": dyn.LAW_ELASTIC, "viscoelastic": dyn.LAW_VISCOELASTIC,
        "known_tension": dyn.LAW_KNOWN_TENSION, "prescribed_length": dyn.LAW_PRESCRIBED_LENGTH}
PROFILES = ("constant", "polynomial", "sinusoid", "smoothstep")
TETHER_KEYS = ("attachment_m", "collector_mass_kg", "law", "axial_stiffness_N", "damping_N_s_m",
               "unstretched_length_m")
MAX_TETHERS = 10_000
# a profile's bounds by their field ('start_s, end_s', 'phase_rad', ...)
_PROFILE_BOUND = {key.split("profile.", 1)[1]: bound for key, bound in PROFILE_PARAMS.items()
                  if "profile." in key}


@dataclass(frozen=True)
class Tether:
    """One tether and its collector, resolved (SI)."""

    attachment_m: tuple[float, float, float]  # A_i from O, hub axes
    collector_mass_kg: float
    law: str
    axial_stiffness_N: float  # EA
    damping_N_s_m: float  # C of eq. 18
    unstretched_length_m: float  # l0 at the start (and the nominal length)


@dataclass(frozen=True)
class Prescription:
    """One prescribed coordinate: kind 'spin' (hub body rate component, rad/s), 'length'
    (tether distance A_i -> P_i, m) or 'radius' (collector distance from O, m); its profile's
    packed code and six coefficients (multitether_dynamics.profile_value)."""

    coordinate: str
    kind: str
    target: int
    profile: int
    coefficients: tuple[float, ...]
    unit: str

    def value(self, t: float) -> tuple[float, float, float]:
        p = np.zeros(dyn.PS)
        p[dyn.C_PROFILE] = self.profile
        p[dyn.C_COEF:dyn.C_COEF + 6] = self.coefficients
        return dyn.profile_value(p, 0, float(t))

    @property
    def output_name(self) -> str:
        """The constraint force's output: the torque (N m) for a spin, the tension (N) for a
        length, the outward force on the collector (N) for a radius."""
        unit = "N_m" if self.kind == "spin" else "N"
        return f"constraint_{self.coordinate}_{unit}"


def _profile(spec: Any, where: str, kind: str) -> tuple[int, tuple[float, ...]]:
    """The packed code and coefficients of a profile of a `kind` coordinate (length, radius,
    spin), its values and rate within that coordinate's bounds (bounds.PRESCRIBED)."""
    if not isinstance(spec, dict):
        raise ParameterError(where, spec, "a mapping with 'kind' and its fields")
    profile = choice(f"{where}.kind", spec.get("kind"), PROFILES)
    fields = {"constant": ("value",), "polynomial": ("coefficients",),
              "sinusoid": ("offset", "amplitude", "angular_frequency_rad_s", "phase_rad"),
              "smoothstep": ("start_value", "end_value", "start_s", "end_s")}[profile]
    unknown = sorted(set(spec) - set(fields) - {"kind"})
    if unknown:
        raise ParameterError(f"{where}.{unknown[0]}", spec[unknown[0]],
                             f"one of {list(fields)} for a {profile} profile")
    value, rate = PRESCRIBED[kind], PRESCRIBED_RATE[kind]
    coef = [0.0] * 6
    if profile == "constant":
        coef[0] = value.check(f"{where}.value", spec.get("value"))
        return dyn.PROFILE_POLYNOMIAL, tuple(coef)
    if profile == "polynomial":
        values = finite_vector(f"{where}.coefficients", spec.get("coefficients"))
        if values.size > 6:
            raise ParameterError(f"{where}.coefficients", list(values), "at most 6 (degree 5)")
        for k, c in enumerate(values.tolist()):  # the value and the rate at t = 0, then the rest
            bound = (value, rate)[k] if k < 2 else _PROFILE_BOUND["coefficients[2:]"]
            coef[k] = bound.check(f"{where}.coefficients[{k}]", c)
        return dyn.PROFILE_POLYNOMIAL, tuple(coef)
    if profile == "sinusoid":
        return dyn.PROFILE_SINUSOID, _sinusoid(spec, where, value, rate)
    coef[0] = value.check(f"{where}.start_value", spec.get("start_value"))
    coef[1] = value.check(f"{where}.end_value", spec.get("end_value"))
    clock = _PROFILE_BOUND["start_s, end_s"]
    coef[2] = clock.check(f"{where}.start_s", spec.get("start_s"))
    coef[3] = clock.check(f"{where}.end_s", spec.get("end_s"))
    # the quintic's peak rate is 1.875 span / duration: the duration it needs, at least
    shortest_s = 1.875 * abs(coef[1] - coef[0]) / rate.le
    if not (coef[3] > coef[2] and coef[3] - coef[2] >= shortest_s):
        raise ParameterError(f"{where}.end_s", coef[3],
                             f"after start_s = {coef[2]:g} s by at least {shortest_s:g} s, so "
                             f"that the peak rate is {rate.describe()}: {rate.why}")
    return dyn.PROFILE_SMOOTHSTEP, tuple(coef)


def _sinusoid(spec: dict, where: str, value, rate) -> tuple[float, ...]:
    """offset + amplitude sin(w t + phase): offset +/- amplitude within `value`, |amplitude| w
    within `rate`."""
    offset = value.check(f"{where}.offset", spec.get("offset", 0.0))
    amplitude = number(f"{where}.amplitude", spec.get("amplitude"))
    room = min(offset - value.ge, value.le - offset)
    if not abs(amplitude) <= room:
        raise ParameterError(f"{where}.amplitude", amplitude,
                             f"a finite number with |amplitude| <= {room:g} {value.unit}: "
                             f"offset +/- amplitude {value.describe()}: {value.why}")
    w = _PROFILE_BOUND["angular_frequency_rad_s"].check(
        f"{where}.angular_frequency_rad_s", spec.get("angular_frequency_rad_s"))
    if not abs(amplitude) * w <= rate.le:
        raise ParameterError(f"{where}.angular_frequency_rad_s", w,
                             f"at most {rate.le / abs(amplitude):g} rad/s, so that the peak "
                             f"rate is {rate.describe()}: {rate.why}")
    phase = _PROFILE_BOUND["phase_rad"].check(f"{where}.phase_rad", spec.get("phase_rad", 0.0))
    return (offset, amplitude, w, phase, 0.0, 0.0)


def parse_prescriptions(specs: Any, n_tethers: int, where: str = "prescription"
                        ) -> tuple[Prescription, ...]:
    """Prescriptions from a list of {coordinate, profile}; coordinates 'hub_spin_x|y|z',
    'tether_<i>_length', 'collector_<i>_radius' (i from 1). Sorted as the solver needs them
    (hub-only rows first, then by collector). Raises ParameterError naming the entry."""
    if specs is None:
        return ()
    if not isinstance(specs, (list, tuple)):
        raise ParameterError(where, specs, "a list of {coordinate, profile} mappings")
    out = []
    seen = set()
    for k, spec in enumerate(specs):
        at = f"{where}[{k}]"
        if not isinstance(spec, dict) or set(spec) != {"coordinate", "profile"}:
            raise ParameterError(at, spec, "a mapping with exactly 'coordinate' and 'profile'")
        name = spec["coordinate"]
        kind = target = None
        if isinstance(name, str):
            parts = name.split("_")
            if len(parts) == 3 and parts[:2] == ["hub", "spin"] and parts[2] in "xyz" and parts[2]:
                kind, target = "spin", "xyz".index(parts[2])
            elif (len(parts) == 3 and parts[0] in ("tether", "collector") and parts[1].isdigit()
                  and parts[2] == ("length" if parts[0] == "tether" else "radius")):
                index = int(parts[1]) - 1
                if 0 <= index < n_tethers:
                    kind, target = ("length" if parts[0] == "tether" else "radius"), index
        if kind is None:
            raise ParameterError(f"{at}.coordinate", name,
                                 f"hub_spin_x|y|z, tether_<i>_length or collector_<i>_radius "
                                 f"with i in 1..{n_tethers}")
        if name in seen:
            raise ParameterError(f"{at}.coordinate", name, "prescribed once (it is given twice)")
        seen.add(name)
        code, coef = _profile(spec["profile"], f"{at}.profile", kind)
        out.append(Prescription(name, kind, target, code, coef, "rad/s" if kind == "spin" else "m"))
    out.sort(key=lambda pr: (-1, pr.target) if pr.kind == "spin" else (pr.target, pr.kind))
    return tuple(out)


def elastic_equilibrium_length(mass_kg: float, spin_rad_s: float, attachment_radius_m: float,
                               axial_stiffness_N: float, unstretched_m: float) -> float:
    """L of steady spin: m W^2 (a + L) = EA (L - L0) / L0, solved for L (closed form); raises
    ParameterError when EA / L0 <= m W^2 (no equilibrium: the spring cannot hold the mass)."""
    k = axial_stiffness_N / unstretched_m
    centrifugal = mass_kg * spin_rad_s**2
    if not k > centrifugal:
        raise ParameterError("spin_rate_rad_s", spin_rad_s,
                             f"below sqrt(EA / (m L0)) = {math.sqrt(k / mass_kg):.6g} rad/s "
                             "(no elastic equilibrium above it)")
    return (k * unstretched_m + centrifugal * attachment_radius_m) / (k - centrifugal)


def _inertia(value: Any) -> np.ndarray:
    arr = np.asarray(value, dtype=object)
    if arr.shape == (3,):
        flat = [0.0] * 9
        moments = finite_vector("hub_inertia_kg_m2", value, 3, unit="kg m^2")
        flat[0], flat[4], flat[8] = moments
        return np.array(flat).reshape(3, 3)
    if arr.shape == (3, 3):
        arr = arr.reshape(9)
    flat = finite_vector("hub_inertia_kg_m2", list(np.ravel(arr)), 9, unit="kg m^2",
                         note="3 principal moments or the full 3x3 matrix about O, hub axes")
    return flat.reshape(3, 3)


@dataclass(frozen=True)
class MultiTetherParams:
    """Defaults (ours: the report gives no numbers): a 1 t hub with four 100 kg collectors on
    100 m tethers spinning once every 126 s (0.05 rad/s)."""

    n_tethers: int = 4
    hub_mass_kg: float = 1000.0
    # principal moments or the full matrix about O in hub axes; symmetric, positive definite
    hub_inertia_kg_m2: Any = (800.0, 800.0, 1500.0)
    hub_radius_m: float = 2.0  # the hub's extent: every attachment point lies within it
    # symmetric layout: A_i at this radius in the hub's x-y plane, 360/N deg apart from +x
    attachment_radius_m: float = 2.0
    collector_mass_kg: float = 100.0
    tether_law: str = "elastic"  # elastic | viscoelastic | known_tension | prescribed_length
    axial_stiffness_N: float = 2.0e4  # EA: radial frequency sqrt(EA / (m L0)) = 1.4 rad/s
    damping_N_s_m: float = 0.0  # C of eq. 18 (viscoelastic)
    unstretched_length_m: float = 100.0
    spin_rate_rad_s: float = 0.05  # nominal spin (initial state, orbit_period_s = 2 pi / it)
    # per-tether overrides (list of mappings with keys of TETHER_KEYS), N entries or none
    tethers: Any = ()
    # prescribed coordinates enforced by the model itself (ideal actuators), see Prescription
    prescription: Any = ()
    # Baumgarte rate b (1/s): c_ddot + 2 b c_dot + b^2 c = 0 holds the drift of the prescribed
    # coordinates (and a spin's c_dot + b c = 0) near the integrator's tolerance. It costs steps:
    # measured on the reel-in (rtol = atol = 1e-10, 700 s), b = 0.05 / 0.2 / 1 /s took 2,884 /
    # 4,201 / 14,209 steps for a largest length error of 9.5e-9 / 1.6e-9 / 4.2e-10 m (b -> 0:
    # 2,602 steps, 1.1e-6 m); 0.2 /s, four times the nominal spin, is the default
    constraint_stabilisation_rate_1_s: float = 0.2
    # actuator limits (ours): the command gate clips or rejects beyond them
    tension_max_N: float = 1.0e4
    reel_rate_max_m_s: float = 10.0
    collector_force_max_N: float = 1.0e3
    hub_force_max_N: float = 1.0e4
    hub_torque_max_N_m: float = 1.0e5

    def __post_init__(self):
        c = check_fields(self)
        c.integer("n_tethers", ge=1, le=MAX_TETHERS)
        c.bounded(BOUNDS.params, "hub_mass_kg", "collector_mass_kg", "hub_radius_m",
                  "attachment_radius_m", "axial_stiffness_N", "damping_N_s_m",
                  "unstretched_length_m", "spin_rate_rad_s", "constraint_stabilisation_rate_1_s",
                  "tension_max_N", "collector_force_max_N", "hub_force_max_N",
                  "reel_rate_max_m_s", "hub_torque_max_N_m")
        c.number("attachment_radius_m", gt=0, le=self.hub_radius_m, unit="m",
                 note="within hub_radius_m")
        c.choice("tether_law", options=tuple(LAWS))
        inertia = _inertia(self.hub_inertia_kg_m2)
        if not np.allclose(inertia, inertia.T, rtol=1e-12, atol=0.0):
            raise ParameterError("hub_inertia_kg_m2", inertia.tolist(), "a symmetric matrix")
        moments = np.linalg.eigvalsh(inertia)
        if not moments[0] > 0:
            raise ParameterError("hub_inertia_kg_m2", inertia.tolist(),
                                 f"positive definite (its principal moments are "
                                 f"{', '.join(f'{m:.6g}' for m in moments)} kg m^2)")
        if moments[2] > (moments[0] + moments[1]) * (1 + 1e-9):
            raise ParameterError("hub_inertia_kg_m2", inertia.tolist(),
                                 "principal moments that obey the triangle inequality (a rigid "
                                 f"body's): {moments[2]:.6g} > {moments[0]:.6g} + {moments[1]:.6g}")
        object.__setattr__(self, "hub_inertia_kg_m2", tuple(map(tuple, inertia.tolist())))
        object.__setattr__(self, "tethers", tuple(self.tethers or ()))
        self.tether_list()  # validates the overrides
        object.__setattr__(self, "prescription",
                           tuple(self.prescription or ()))
        parse_prescriptions(list(self.prescription), self.n_tethers)

    @property
    def inertia(self) -> np.ndarray:
        return np.array(self.hub_inertia_kg_m2, dtype=float)

    @property
    def spin_period_s(self) -> float:
        return 2.0 * math.pi / self.spin_rate_rad_s

    def tether_list(self) -> tuple[Tether, ...]:
        """Every tether, the symmetric defaults with the per-tether overrides applied."""
        n = self.n_tethers
        if self.tethers and len(self.tethers) != n:
            raise ParameterError("tethers", list(self.tethers), f"{n} entries (n_tethers) or none")
        out = []
        for i in range(n):
            angle = 2.0 * math.pi * i / n
            values: dict[str, Any] = {
                "attachment_m": (self.attachment_radius_m * math.cos(angle),
                                 self.attachment_radius_m * math.sin(angle), 0.0),
                "collector_mass_kg": self.collector_mass_kg, "law": self.tether_law,
                "axial_stiffness_N": self.axial_stiffness_N, "damping_N_s_m": self.damping_N_s_m,
                "unstretched_length_m": self.unstretched_length_m}
            over = self.tethers[i] if self.tethers else {}
            where = f"tethers[{i}]"
            if not isinstance(over, dict):
                raise ParameterError(where, over, f"a mapping with keys among {list(TETHER_KEYS)}")
            unknown = sorted(set(over) - set(TETHER_KEYS))
            if unknown:
                raise ParameterError(f"{where}.{unknown[0]}", over[unknown[0]],
                                     f"one of {list(TETHER_KEYS)}")
            values.update(over)
            attach = finite_vector(f"{where}.attachment_m", values["attachment_m"], 3, unit="m")
            radius = float(np.linalg.norm(attach))
            if not 0.0 < radius <= self.hub_radius_m * (1 + 1e-12):
                raise ParameterError(f"{where}.attachment_m", attach.tolist(),
                                     f"a point of the hub: 0 < |a| <= hub_radius_m = "
                                     f"{self.hub_radius_m:g} m (|a| = {radius:.6g} m)")
            table = BOUNDS.params  # an override has the bound of the field it overrides
            out.append(Tether(
                tuple(attach.tolist()),
                table["collector_mass_kg"].check(f"{where}.collector_mass_kg",
                                                 values["collector_mass_kg"]),
                choice(f"{where}.law", values["law"], tuple(LAWS)),
                table["axial_stiffness_N"].check(f"{where}.axial_stiffness_N",
                                                 values["axial_stiffness_N"]),
                table["damping_N_s_m"].check(f"{where}.damping_N_s_m", values["damping_N_s_m"]),
                table["unstretched_length_m"].check(f"{where}.unstretched_length_m",
                                                    values["unstretched_length_m"])))
        points = np.array([t.attachment_m for t in out])
        for i in range(n):
            for j in range(i):
                if np.linalg.norm(points[i] - points[j]) < 1e-9 * self.hub_radius_m:
                    raise ParameterError(f"tethers[{i}].attachment_m", points[i].tolist(),
                                         f"distinct from tether {j + 1}'s (the report's A_i are "
                                         "distinct points)")
        return tuple(out)


def tether_frame(attachment: np.ndarray) -> np.ndarray:
    """C0_i (3x3, columns: the tether reference frame's axes in hub axes): x along the
    attachment's direction in the hub's x-y plane (radially out), z the hub's z axis."""
    a = np.array([attachment[0], attachment[1], 0.0])
    if np.linalg.norm(a) < 1e-12 * max(1.0, np.linalg.norm(attachment)):
        a = np.array([1.0, 0.0, 0.0])
    ex = a / np.linalg.norm(a)
    ez = np.array([0.0, 0.0, 1.0])
    ey = np.cross(ez, ex)
    return np.column_stack((ex, ey, ez))


class MultiTether(ModelDefaults):
    """The `multitether` model (module docstring; docs/multitether.md).

    Members beyond the Model protocol, used by the prescribed_motion controller (through its
    plug, never by probing): `parse_prescription`, `compile_prescription`,
    `constraint_solution`, `constraint_forces`, `state_from`, `tether_lengths`,
    `channel_index`, `tether_laws`, `collector_masses_kg`, `inertia`, `input_limits`.
    """

    name = "multitether"
    bounds = BOUNDS

    def __init__(self, params: MultiTetherParams | None = None):
        self.params = params = params or MultiTetherParams()
        self.tethers = params.tether_list()
        n = self.n = params.n_tethers
        self.tether_laws = tuple(t.law for t in self.tethers)
        self.collector_masses_kg = np.array([t.collector_mass_kg for t in self.tethers])
        self.inertia = params.inertia
        self.tether_names = tuple(f"tether_{i + 1}" for i in range(n))
        axes = "xyz"
        inputs = [f"collector_{i + 1}_force_{a}_N" for i in range(n) for a in axes]
        inputs += [f"hub_force_{a}_N" for a in axes] + [f"hub_torque_{a}_N_m" for a in axes]
        self.reel_input = {}
        self.tension_input = {}
        for i, t in enumerate(self.tethers):
            if t.law in ("elastic", "viscoelastic"):
                self.reel_input[i] = len(inputs)
                inputs.append(f"tether_{i + 1}_reel_rate_m_s")
        for i, t in enumerate(self.tethers):
            if t.law == "known_tension":
                self.tension_input[i] = len(inputs)
                inputs.append(f"tether_{i + 1}_tension_N")
        self.input_names = tuple(inputs)
        self.coordinate_names = (("hub_x", "hub_y", "hub_z", "hub_rotvec_x", "hub_rotvec_y",
                                  "hub_rotvec_z")
                                 + tuple(f"collector_{i + 1}_{a}" for i in range(n) for a in axes))
        self.state_names = (
            ("hub_x_m", "hub_y_m", "hub_z_m", "hub_q_w", "hub_q_x", "hub_q_y", "hub_q_z")
            + tuple(f"collector_{i + 1}_{a}_m" for i in range(n) for a in axes)
            + tuple(f"hub_v{a}_m_s" for a in axes) + tuple(f"hub_omega_{a}_rad_s" for a in axes)
            + tuple(f"collector_{i + 1}_v{a}_m_s" for i in range(n) for a in axes)
            + tuple(f"tether_{i + 1}_unstretched_length_m" for i in range(n))
            + ("damper_work_J", "actuator_work_J"))
        self.prescriptions = parse_prescriptions(list(params.prescription), n)
        for pr in self.prescriptions:
            if pr.kind == "length" and self.tethers[pr.target].law != "prescribed_length":
                raise ParameterError("prescription", pr.coordinate,
                                     f"a tether of law prescribed_length (tether {pr.target + 1} "
                                     f"is {self.tethers[pr.target].law}; "
                                     "its length follows its law)")
        for i, t in enumerate(self.tethers):
            if t.law == "prescribed_length" and not any(
                    pr.kind == "length" and pr.target == i for pr in self.prescriptions):
                raise ParameterError(f"tethers[{i}].law", t.law,
                                     f"with a prescription of tether_{i + 1}_length")
        self.output_names = (
            ("orbit_rate_rad_s", "hub_spin_rate_rad_s")
            + tuple(f"tether_{i + 1}_{w}" for i in range(n)
                    for w in ("theta_rad", "phi_rad", "unstretched_length_m"))
            + ("slack_tethers", "damper_work_J", "actuator_work_J", "linear_momentum_N_s")
            + tuple(pr.output_name for pr in self.prescriptions)
            + tuple(f"prescription_residual_{pr.coordinate}_{pr.unit.replace('/', '_')}"
                    for pr in self.prescriptions))
        self.packed = self.compile_prescription(self.prescriptions)
        self.rhs_kernel = dyn.rhs_kernel
        self.observe_kernel = dyn.observe_kernel
        self._frames = [tether_frame(np.array(t.attachment_m)) for t in self.tethers]
        if self.prescriptions:  # refuse dependent prescriptions before any run
            self.check_prescription(self.prescriptions, self.initial_state())

    # ---- packing ---------------------------------------------------------------------------
    def compile_prescription(self, prescriptions, stabilisation_rate_1_s: float | None = None
                             ) -> np.ndarray:
        """The packed vector of this model with `prescriptions` (a tuple of Prescription, or
        the spec list of a scenario) enforced: what the kernels see. stabilisation_rate_1_s:
        the Baumgarte rate (None: the params'; 0: none, the plain acceleration constraint, as
        a controller with feedback of its own wants)."""
        if not prescriptions or not isinstance(prescriptions[0], Prescription):
            prescriptions = parse_prescriptions(list(prescriptions or ()), self.n)
        n, n_presc = self.n, len(prescriptions)
        p = np.zeros(dyn.HEADER + dyn.TS * n + dyn.PS * n_presc)
        p[dyn.P_N] = n
        p[dyn.P_HUB_MASS] = self.params.hub_mass_kg
        p[dyn.P_INERTIA:dyn.P_INERTIA + 9] = self.inertia.ravel()
        p[dyn.P_INERTIA_INV:dyn.P_INERTIA_INV + 9] = np.linalg.inv(self.inertia).ravel()
        p[dyn.P_BAUMGARTE] = (self.params.constraint_stabilisation_rate_1_s
                              if stabilisation_rate_1_s is None else stabilisation_rate_1_s)
        p[dyn.P_N_PRESC] = n_presc
        p[dyn.P_TETHER0] = dyn.HEADER
        p[dyn.P_PRESC0] = dyn.HEADER + dyn.TS * n
        p[dyn.P_N_INPUTS] = len(self.input_names)
        for i, t in enumerate(self.tethers):
            b = dyn.HEADER + dyn.TS * i
            p[b:b + 3] = t.attachment_m
            p[b + dyn.T_MASS] = t.collector_mass_kg
            p[b + dyn.T_LAW] = LAWS[t.law]
            p[b + dyn.T_EA] = t.axial_stiffness_N
            p[b + dyn.T_DAMPING] = t.damping_N_s_m
            p[b + dyn.T_REEL_INPUT] = self.reel_input.get(i, -1)
            p[b + dyn.T_TENSION_INPUT] = self.tension_input.get(i, -1)
            p[b + dyn.T_PRESC] = -1
        for k, pr in enumerate(prescriptions):
            b = dyn.HEADER + dyn.TS * n + dyn.PS * k
            p[b + dyn.C_KIND] = {"spin": dyn.KIND_SPIN, "length": dyn.KIND_LENGTH,
                                 "radius": dyn.KIND_RADIUS}[pr.kind]
            p[b + dyn.C_TARGET] = pr.target
            p[b + dyn.C_PROFILE] = pr.profile
            p[b + dyn.C_COEF:b + dyn.C_COEF + 6] = pr.coefficients
            if pr.kind == "length" and self.tethers[pr.target].law == "prescribed_length":
                p[dyn.HEADER + dyn.TS * pr.target + dyn.T_PRESC] = k
        return p

    def parse_prescription(self, specs, where: str) -> tuple[Prescription, ...]:
        """Prescriptions of a scenario section (the controller's), validated against this model
        and refused when dependent at the model's initial state."""
        prescriptions = parse_prescriptions(specs, self.n, where)
        self.check_prescription(prescriptions, self.initial_state(), where)
        return prescriptions

    def jacobian(self, t: float, x, packed) -> np.ndarray:
        """Dense J (n_presc x (6 + 3N)) of the prescriptions in `packed`: for checks only."""
        x = np.asarray(x, float)
        n_presc = int(packed[dyn.P_N_PRESC])
        c = np.empty((3, 3))
        dyn.rotation_matrix(x, c)
        geo = np.empty(dyn.N_GEO)
        jc, jh = np.empty(3), np.empty(6)
        jac = np.zeros((n_presc, 6 + 3 * self.n))
        for k in range(n_presc):
            _, col, _, _ = dyn.constraint_row(t, x, packed, c, k, geo, jc, jh)
            jac[k, :6] = jh
            if col >= 0:
                jac[k, 6 + 3 * col:9 + 3 * col] = jc
        return jac

    def mass_matrix_diagonal(self) -> np.ndarray:
        """M in our velocities is block diagonal; its (6 + 3N) x (6 + 3N) dense form (checks)."""
        m = np.zeros((6 + 3 * self.n, 6 + 3 * self.n))
        m[:3, :3] = np.eye(3) * self.params.hub_mass_kg
        m[3:6, 3:6] = self.inertia
        for i, mi in enumerate(self.collector_masses_kg):
            m[6 + 3 * i:9 + 3 * i, 6 + 3 * i:9 + 3 * i] = np.eye(3) * mi
        return m

    def check_prescription(self, prescriptions, x, where: str = "model.params.prescription"):
        """ScenarioError naming the coordinates when the prescriptions are dependent at x
        (J M^-1 J^T singular: more independent constraints than the DOFs they touch)."""
        if not prescriptions:
            return
        packed = self.compile_prescription(prescriptions)
        jac = self.jacobian(0.0, x, packed)
        m_half = np.linalg.cholesky(np.linalg.inv(self.mass_matrix_diagonal()))
        scaled = jac @ m_half
        scaled /= np.linalg.norm(scaled, axis=1, keepdims=True)
        sv = np.linalg.svd(scaled, compute_uv=False)
        if sv[-1] > 1e-8:
            # the per-collector blocks must be regular too (the solver eliminates them)
            xdot = np.empty(len(self.state_names))
            lam = np.empty(len(prescriptions))
            status = dyn.dynamics(0.0, np.asarray(x, float), np.zeros(len(self.input_names)),
                                  packed, xdot, lam)
            if status == 0:
                return
            names = [pr.coordinate for pr in prescriptions
                     if pr.kind != "spin" and pr.target == prescriptions[status - 1].target]
            raise ScenarioError(f"{where}: the prescriptions of {names} are dependent in the "
                                "collector's own motion: over-constrained")
        # which rows are dependent: the null combination of the smallest singular vector
        u_mat, _, _ = np.linalg.svd(scaled)
        null = u_mat[:, -1]
        names = [pr.coordinate for pr, w in zip(prescriptions, null) if abs(w) > 1e-6]
        raise ScenarioError(f"{where}: the prescriptions of {names} are dependent (their "
                            f"constraint Jacobian has rank {int(np.sum(sv > 1e-8))} < "
                            f"{len(prescriptions)}): over-constrained; prescribe fewer of them")

    # ---- state construction --------------------------------------------------------------
    def initial_state(self, *, spin_rate_rad_s: float | None = None,
                      tether_length_m: float | None = None, radial_offset_m: float = 0.0,
                      tangential_offset_m: float = 0.0, normal_offset_m: float = 0.0,
                      radial_rate_m_s: float = 0.0, slack_m: float = 0.0,
                      hub_velocity_x_m_s: float = 0.0, hub_velocity_y_m_s: float = 0.0,
                      hub_velocity_z_m_s: float = 0.0) -> np.ndarray:
        """Spin about the hub's z axis at spin_rate_rad_s (default: the params'), every
        collector on the line out of its attachment point (the tether frame's x axis) at
        the tether's steady length: the elastic equilibrium (elastic_equilibrium_length) for
        an extensible tether, tether_length_m or l0 for the others (a prescribed length: its
        value at t = 0). Then offsets of every collector (m; radial, tangential, along z) and a
        radial rate; slack_m adds to every l0 (a slack tether when > the stretch); the mass
        centre's velocity is removed, plus the given hub velocity."""
        pr = self.params
        given = check_values(self.initial_state_bounds(), {
            "spin_rate_rad_s": spin_rate_rad_s, "tether_length_m": tether_length_m,
            "radial_offset_m": radial_offset_m, "tangential_offset_m": tangential_offset_m,
            "normal_offset_m": normal_offset_m, "radial_rate_m_s": radial_rate_m_s,
            "slack_m": slack_m, "hub_velocity_x_m_s": hub_velocity_x_m_s,
            "hub_velocity_y_m_s": hub_velocity_y_m_s, "hub_velocity_z_m_s": hub_velocity_z_m_s})
        (spin_rate_rad_s, tether_length_m, radial_offset_m, tangential_offset_m, normal_offset_m,
         radial_rate_m_s, slack_m, hub_velocity_x_m_s, hub_velocity_y_m_s,
         hub_velocity_z_m_s) = given.values()
        spin = pr.spin_rate_rad_s if spin_rate_rad_s is None else spin_rate_rad_s
        for presc in self.prescriptions:
            if presc.kind == "spin" and presc.target == 2:
                spin = presc.value(0.0)[0]
        n = self.n
        i_p, i_v0, i_w, i_v, i_l0, _ = dyn.layout(n)
        x = np.zeros(len(self.state_names))
        x[3] = 1.0
        x[i_w + 2] = spin
        lengths = {presc.target: presc.value(0.0) for presc in self.prescriptions
                   if presc.kind == "length"}
        radii = {presc.target: presc.value(0.0) for presc in self.prescriptions
                 if presc.kind == "radius"}
        omega = np.array([0.0, 0.0, spin])
        for i, t in enumerate(self.tethers):
            a = np.array(t.attachment_m)
            frame = self._frames[i]
            radial, tangential, normal = frame[:, 0], frame[:, 1], frame[:, 2]
            a_radial = float(a @ radial)
            rate = radial_rate_m_s
            if i in lengths:
                length, rate = lengths[i][0], lengths[i][1]
            elif t.law in ("elastic", "viscoelastic"):
                length = (elastic_equilibrium_length(t.collector_mass_kg, spin, a_radial,
                                                     t.axial_stiffness_N, t.unstretched_length_m)
                          if tether_length_m is None else tether_length_m)
            else:
                length = t.unstretched_length_m if tether_length_m is None else tether_length_m
            pos = a + radial * length
            if i in radii and i in lengths:
                pos = _two_circle_point(a, lengths[i][0], radii[i][0],
                                        f"initial_state (tether {i + 1})")
                rate = 0.0
            elif i in radii:  # the collector's distance from O at t = 0, along the same line
                r_target, rate = radii[i][0], radii[i][1]
                pos = pos * (r_target / np.linalg.norm(pos))
            pos = (pos + radial * radial_offset_m + tangential * tangential_offset_m
                   + normal * normal_offset_m)
            vel = np.cross(omega, pos) + radial * rate
            x[i_p + 3 * i:i_p + 3 * i + 3] = pos
            x[i_v + 3 * i:i_v + 3 * i + 3] = vel
            x[i_l0 + i] = (lengths[i][0] if i in lengths else t.unstretched_length_m) + slack_m
        # the system mass centre at rest (then the given hub velocity added to every body)
        masses = np.concatenate(([pr.hub_mass_kg], self.collector_masses_kg))
        vels = np.vstack((x[i_v0:i_v0 + 3], x[i_v:i_v + 3 * n].reshape(n, 3)))
        vc = masses @ vels / masses.sum()
        extra = np.array([hub_velocity_x_m_s, hub_velocity_y_m_s, hub_velocity_z_m_s])
        x[i_v0:i_v0 + 3] += extra - vc
        x[i_v:i_v + 3 * n] += np.tile(extra - vc, n)
        if not np.all(np.isfinite(x)):
            raise ParameterError("initial_state", x.tolist(), "finite numbers")
        return x

    def state_from(self, q, q_dot, output_names, outputs) -> np.ndarray:
        """The state vector of an observation (q, q_dot, the named outputs: the unstretched
        lengths); the work quadratures are 0. What a controller hands the constraint solver."""
        q = np.asarray(q, float)
        q_dot = np.asarray(q_dot, float)
        n = self.n
        i_p, i_v0, i_w, i_v, i_l0, _ = dyn.layout(n)
        x = np.zeros(len(self.state_names))
        x[0:3] = q[0:3]
        rv = q[3:6]
        angle = float(np.linalg.norm(rv))
        axis = rv / angle if angle > 0 else np.zeros(3)
        x[3] = math.cos(angle / 2)
        x[4:7] = axis * math.sin(angle / 2)
        x[i_p:i_p + 3 * n] = q[6:]
        x[i_v0:i_v0 + 3] = q_dot[0:3]
        x[i_w:i_w + 3] = q_dot[3:6]
        x[i_v:i_v + 3 * n] = q_dot[6:]
        names = list(output_names)
        for i in range(n):
            x[i_l0 + i] = outputs[names.index(f"tether_{i + 1}_unstretched_length_m")]
        return x

    def channel_index(self, name: str) -> int:
        """Index of input channel `name` (ValueError naming the channels if absent)."""
        try:
            return self.input_names.index(name)
        except ValueError:
            raise ValueError(f"model multitether has no input {name!r}; it has "
                             f"{list(self.input_names)}") from None

    # ---- evaluation ----------------------------------------------------------------------
    @property
    def coordinate_units(self) -> tuple[str, ...]:
        # positions in m; the hub's attitude as a rotation vector in rad
        return tuple("rad" if c.startswith("hub_rotvec") else "m" for c in self.coordinate_names)

    @property
    def rate_names(self) -> tuple[str, ...]:
        # q_dot holds the hub's body rate where q holds its rotation vector (not d/dt of it)
        return tuple(c.replace("hub_rotvec", "hub_omega") if c.startswith("hub_rotvec")
                     else f"{c}_dot" for c in self.coordinate_names)

    def input_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high): forces within +/- their maxima, reel rates within +/- reel_rate_max_m_s,
        known tensions within [0, tension_max_N] (a tether does not push)."""
        pr = self.params
        n = self.n
        high = np.concatenate((np.full(3 * n, pr.collector_force_max_N),
                               np.full(3, pr.hub_force_max_N), np.full(3, pr.hub_torque_max_N_m),
                               np.full(len(self.reel_input), pr.reel_rate_max_m_s),
                               np.full(len(self.tension_input), pr.tension_max_N)))
        low = -high
        low[len(low) - len(self.tension_input):] = 0.0
        return low, high

    def observe(self, x):
        q = np.empty(len(self.coordinate_names))
        q_dot = np.empty(len(self.coordinate_names))
        w = self.observe_kernel(np.asarray(x, float), self.packed, q, q_dot)
        return q, q_dot, w

    @property
    def orbit_period_s(self) -> float:
        """The nominal spin period 2 pi / spin_rate_rad_s (the model is not in orbit: the spin
        is its reference motion, so `duration_orbits` counts spin periods)."""
        return self.params.spin_period_s

    def constraint_solution(self, t: float, x, u, packed=None):
        """(x_dot, lambda) with the prescriptions of `packed` (default: the model's) enforced.
        lambda per prescription in the packed order; raises ScenarioError when dependent."""
        packed = self.packed if packed is None else packed
        xdot = np.empty(len(self.state_names))
        lam = np.zeros(max(int(packed[dyn.P_N_PRESC]), 1))
        status = dyn.dynamics(float(t), np.asarray(x, float), np.asarray(u, float), packed,
                              xdot, lam)
        if status != 0:
            raise ScenarioError(f"prescription {status - 1} is dependent at t = {t:g} s")
        return xdot, lam[:int(packed[dyn.P_N_PRESC])]

    def constraint_forces(self, lam, prescriptions=None) -> np.ndarray:
        """The physical constraint forces (eq. 31; module docstring) per prescription: a
        spin's hub torque (N m, hub axes), a length's tension (N, = -lambda), a radius' outward
        force on the collector (N; its reaction acts on the hub at O)."""
        prescriptions = self.prescriptions if prescriptions is None else prescriptions
        return np.array([-v if pr.kind == "length" else v for pr, v in zip(prescriptions, lam)])

    def _geometry(self, x):
        x = np.asarray(x, float)
        c = np.empty((3, 3))
        dyn.rotation_matrix(x, c)
        geo = np.empty(dyn.N_GEO)
        rows = []
        for i in range(self.n):
            dyn.tether_geometry(x, self.packed, c, i, geo)
            rows.append(geo.copy())
        return c, np.array(rows)

    def tether_lengths(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(d_i m, d_i_dot m/s): distance A_i -> P_i and its rate, every tether."""
        _, geo = self._geometry(x)
        return geo[:, 3].copy(), geo[:, 4].copy()

    def tensions(self, x, u, t: float = 0.0) -> tuple[float, ...]:
        """Tension of each tether (N, >= 0); a prescribed-length tether's is its multiplier
        (at time t: its profile's)."""
        x = np.asarray(x, float)
        u = np.asarray(u, float)
        _, geo = self._geometry(x)
        out = [dyn.law_tension(x, u, self.packed, i, geo[i, 3], geo[i, 4])[0]
               for i in range(self.n)]
        if any(pr.kind == "length" for pr in self.prescriptions):
            _, lam = self.constraint_solution(t, x, u)
            for pr, v in zip(self.prescriptions, lam):
                if pr.kind == "length":
                    out[pr.target] = -v
        return tuple(float(v) for v in out)

    def energy(self, x, u=None) -> tuple[float, float]:
        """(kinetic + elastic energy J, |H_c| kg m^2/s about the system mass centre)."""
        x = np.asarray(x, float)
        u = np.zeros(len(self.input_names)) if u is None else np.asarray(u, float)
        return self.energy_parts(x, u)[0], float(np.linalg.norm(self.momenta(x)[1]))

    def energy_parts(self, x, u) -> tuple[float, float, float]:
        """(E, kinetic J, elastic J)."""
        n = self.n
        _, i_v0, i_w, i_v, _, _ = dyn.layout(n)
        w = x[i_w:i_w + 3]
        kinetic = 0.5 * self.params.hub_mass_kg * x[i_v0:i_v0 + 3] @ x[i_v0:i_v0 + 3]
        kinetic += 0.5 * w @ self.inertia @ w
        v = x[i_v:i_v + 3 * n].reshape(n, 3)
        kinetic += 0.5 * float(self.collector_masses_kg @ np.sum(v * v, axis=1))
        _, geo = self._geometry(x)
        elastic = sum(dyn.law_tension(x, u, self.packed, i, geo[i, 3], geo[i, 4])[2]
                      for i in range(n))
        return kinetic + elastic, kinetic, elastic

    def momenta(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(L kg m/s, H_c kg m^2/s: about the system mass centre), inertial components."""
        x = np.asarray(x, float)
        n = self.n
        i_p, i_v0, i_w, i_v, _, _ = dyn.layout(n)
        masses = np.concatenate(([self.params.hub_mass_kg], self.collector_masses_kg))
        pos = np.vstack((x[0:3], x[i_p:i_p + 3 * n].reshape(n, 3)))
        vel = np.vstack((x[i_v0:i_v0 + 3], x[i_v:i_v + 3 * n].reshape(n, 3)))
        linear = masses @ vel
        centre = masses @ pos / masses.sum()
        c = np.empty((3, 3))
        dyn.rotation_matrix(x, c)
        spin = c @ (self.inertia @ x[i_w:i_w + 3])
        orbital = np.sum(masses[:, None] * np.cross(pos - centre, vel), axis=0)
        return linear, spin + orbital

    def tether_angles(self, x) -> np.ndarray:
        """(theta_i, phi_i) rad of each tether in its reference frame (the report's in-plane
        and out-of-plane angles: e = (cos phi cos theta, cos phi sin theta, -sin phi))."""
        c, geo = self._geometry(x)
        out = np.empty((self.n, 2))
        for i in range(self.n):
            e0 = self._frames[i].T @ (c.T @ geo[i, 0:3])
            out[i] = math.atan2(e0[1], e0[0]), math.atan2(-e0[2], math.hypot(e0[0], e0[1]))
        return out

    def generalized_mass_matrix(self, x) -> np.ndarray:
        """The report's eq. 15 mass matrix in its velocities (v0 in hub axes, omega,
        (l_dot, theta_dot, phi_dot) per tether), as G^T M G with G the map of those velocities
        onto ours (kinetic energy is the same quadratic form). For checks: it is symmetric,
        positive definite where l_i > 0 and cos phi_i != 0, and an arrowhead (collectors couple
        only through the hub)."""
        x = np.asarray(x, float)
        n = self.n
        c, geo = self._geometry(x)
        angles = self.tether_angles(x)
        g = np.zeros((6 + 3 * n, 6 + 3 * n))
        g[0:3, 0:3] = c
        g[3:6, 3:6] = np.eye(3)
        for i, t in enumerate(self.tethers):
            th, ph = angles[i]
            length = geo[i, 3]
            d_mat = np.array([
                [math.cos(ph) * math.cos(th), -length * math.cos(ph) * math.sin(th),
                 -length * math.sin(ph) * math.cos(th)],
                [math.cos(ph) * math.sin(th), length * math.cos(ph) * math.cos(th),
                 -length * math.sin(ph) * math.sin(th)],
                [-math.sin(ph), 0.0, -length * math.cos(ph)]])
            arm = np.array(t.attachment_m) + c.T @ (geo[i, 3] * geo[i, 0:3])
            rows = slice(6 + 3 * i, 9 + 3 * i)
            g[rows, 0:3] = c
            g[rows, 3:6] = -c @ _skew(arm)
            g[rows, rows] = c @ self._frames[i] @ d_mat
        return g.T @ self.mass_matrix_diagonal() @ g

    def slack_margin(self, x, u) -> float:
        """> 0 when every tether pulls: the smallest of the strains (extensible) and the known
        tensions over tension_max_N. A prescribed-length tether counts as taut here: its
        tension is the multiplier, which depends on the profile's time, and this function has
        none; a multiplier that would push is reported by the snapshot (slack_tethers)."""
        x = np.asarray(x, float)
        u = np.asarray(u, float)
        _, geo = self._geometry(x)
        _, _, _, _, i_l0, _ = dyn.layout(self.n)
        margins = [1.0]
        for i, t in enumerate(self.tethers):
            if t.law in ("elastic", "viscoelastic"):
                margins.append((geo[i, 3] - x[i_l0 + i]) / x[i_l0 + i])
            elif t.law == "known_tension":
                margins.append(float(u[self.tension_input[i]]) / self.params.tension_max_N)
        return float(min(margins))

    def snapshot(self, step, t, x, u) -> StateSnapshot:
        x = np.asarray(x, float)
        u = np.asarray(u, float)
        n = self.n
        _, i_v0, i_w, _, i_l0, i_work = dyn.layout(n)
        q, q_dot, w = self.observe(x)
        _, geo = self._geometry(x)
        tensions = np.zeros(n)
        for i in range(n):
            tensions[i] = dyn.law_tension(x, u, self.packed, i, geo[i, 3], geo[i, 4])[0]
        extras = []
        residuals = []
        if self.prescriptions:
            _, lam = self.constraint_solution(t, x, u)
            forces = self.constraint_forces(lam)
            for pr, f in zip(self.prescriptions, forces):
                if pr.kind == "length":  # >= 0 here; the output constraint_* keeps the sign
                    tensions[pr.target] = max(f, 0.0)
            extras = list(forces)
            for pr in self.prescriptions:
                target = pr.value(t)
                if pr.kind == "spin":
                    residuals.append(x[i_w + pr.target] - target[0])
                elif pr.kind == "length":
                    residuals.append(geo[pr.target, 3] - target[0])
                else:
                    pos = x[7 + 3 * pr.target:10 + 3 * pr.target] - x[0:3]
                    residuals.append(float(np.linalg.norm(pos)) - target[0])
        unstretched = np.array([x[i_l0 + i] if self.tethers[i].law != "known_tension"
                                else geo[i, 3] for i in range(n)])
        angles = self.tether_angles(x)
        energy, h_c = self.energy(x, u)
        linear, _ = self.momenta(x)
        per_tether = []
        for i in range(n):
            per_tether += [angles[i, 0], angles[i, 1], unstretched[i]]
        outputs = np.array([w, x[i_w + 2], *per_tether, float(np.sum(tensions <= 0.0)),
                            x[i_work], x[i_work + 1], float(np.linalg.norm(linear)),
                            *extras, *residuals])
        return StateSnapshot(
            step=step, time_s=t, model=self.name, coordinate_names=self.coordinate_names,
            q=q, q_dot=q_dot, tether_names=self.tether_names, tension=tensions,
            length=geo[:, 3].copy(), unstretched_length=unstretched, length_rate=geo[:, 4].copy(),
            # not in orbit (module docstring): the orbit fields are 0
            orbit_radius=0.0, true_anomaly=0.0, semi_major_axis=0.0, eccentricity=0.0,
            energy=energy, angular_momentum=h_c, output_names=self.output_names,
            outputs=outputs, input_names=self.input_names)


def _two_circle_point(attachment, length, radius, where) -> np.ndarray:
    """The point of the hub's x-y plane at `radius` from O and `length` from A (a tether length
    and a collector radius both prescribed): the one trailing A (clockwise of it seen from +z,
    so a spin-up about +z pulls it from ahead)."""
    a_xy = np.array([attachment[0], attachment[1]])
    reach2 = length**2 - attachment[2] ** 2
    dist = float(np.linalg.norm(a_xy))
    if reach2 <= 0 or dist == 0:
        raise ParameterError(where, [length, radius],
                             "a length and radius that meet in the hub plane")
    along = (radius**2 - reach2 + dist**2) / (2 * dist)
    across2 = radius**2 - along**2
    if across2 < 0:
        raise ParameterError(where, [length, radius],
                             f"a length and radius that meet "
                             f"(|r - l| <= |a| = {dist:g} m <= r + l)")
    ex = a_xy / dist
    ey = np.array([-ex[1], ex[0]])
    point = along * ex - math.sqrt(across2) * ey
    return np.array([point[0], point[1], 0.0])


def _skew(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
