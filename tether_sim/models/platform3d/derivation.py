"""Derive the `platform3d` equations of motion from the energies of the engineering note
"Dynamics and Control of a Space Platform with a Tethered Subsatellite" (seed 002).

Regenerate with (from the repository root; takes about a minute):

    .venv/bin/python -m tether_sim.models.platform3d.derivation

which writes `tether_sim/models/platform3d/generated.py`. The generated file stores the SHA-256
of this file; `tests/test_platform3d_model.py` fails if the two disagree, so edit here, then rerun.

Conventions (docs/platform3d.md):
 * orbit frame (x_O along-track, y_O orbit normal, z_O zenith) turns at +omega about y_O;
 * platform body axes (xi roll, eta pitch, zeta yaw) from the orbit frame by the note's Euler
   sequence pitch theta (about y_O), roll phi, yaw psi: C_BO = R3(psi) R1(phi) R2(theta);
 * tether from the attachment point h = (h1, h2, 0) (body) to the subsatellite,
   l_vec = l (sin(alpha) cos(gamma), sin(gamma), cos(alpha) cos(gamma)) in body axes (note eq. 1).

OCR: eq. 1's third unit vector prints as e_xi and the third brackets of eqs. 2 and 3 print I_xi;
they are e_zeta and I_zeta (the yaw axis), typed here so and checked as such (docs/platform3d.md,
"What the OCR hid").

Energies used (second-order gravity gradient, circular orbit, platform mass centre on the orbit):
    T = 1/2 Omega.I.Omega + 1/2 m |Omega x d + d_dot|^2,          d = h + l_vec (body axes),
    V = 3/2 omega^2 a.I.a - 1/2 m omega^2 (3 (a.d)^2 - d.d),     a = e_r in body axes,
with Omega the platform's inertial angular velocity (note eq. 2). Why this is the note's T and V:
 * Omega and a are checked below against the note's printed eq. 2 (rotational part) and eq. 1
   (the R_o terms) at random points; the rotational energy as printed in eq. 2 is checked too.
 * the platform potential as printed in eq. 3, (GM/4R^3){I_xi[...] + I_eta[...] + I_zeta[...]},
   is checked to differ from 3/2 omega^2 a.I.a by a constant (GM/R^3 = omega^2);
 * the subsatellite term of eq. 3 is -GM m |R|^-1 with |R|^2 as printed (checked against
   |R_o a + d|^2). Expanded in |d|/R_o: -GM m/R_o (const) + GM m (a.d)/R_o^2 (cancelled by the
   cross term m v_O.(d/dt d) of the subsatellite's kinetic energy 1/2 m R_dot.R_dot up to a total
   time derivative, since dv_O/dt = -omega^2 R_o e_r), then the quadratic gravity-gradient term
   above; the rest is O(|d|^3 / R_o^4) (relative (l/R_o) = 1.5e-5 for the note's 100 m), dropped.
   The constant 1/2 M R_o^2 omega^2 of eq. 2 drops out.

Lagrange's equations, generalized forces:
    M_ij = d2L/dqd_i dqd_j,  h_i = sum_j d2L/dqd_i dq_j qd_j - dL/dq_i,   M q_ddot + h = Q,
    Q_l = -T (tension: the virtual work of the pair of tether forces is -T delta l),
    Q_j = tau_B . dOmega/dqd_j for j = theta, phi, psi (the momentum-exchange torques on the
    platform, body axes; alpha, gamma, l do not move the platform, so they get none).
Integrals: H = sum qd dL/dqd - L (Jacobi integral in the orbiting frame; + T l for a held
tension), p_theta = dL/dtheta_dot (orbit-normal angular momentum about the platform mass centre).
"""

from __future__ import annotations

import hashlib
import pathlib
import random
import time

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

HERE = pathlib.Path(__file__).resolve().parent
OUT = HERE / "generated.py"

# parameter tuple order shared with the model (tether_sim/models/platform3d/model.py)
PARAM_NAMES = ("I_xi", "I_eta", "I_zeta", "m", "h1", "h2", "omega")
COORDINATES = ("l", "theta", "alpha", "phi", "psi", "gamma")


def symbols():
    q = sp.symbols(" ".join(COORDINATES), real=True)
    qd = sp.symbols(" ".join(f"{c}_d" for c in COORDINATES), real=True)
    prm = sp.symbols(" ".join(PARAM_NAMES), real=True)
    u = sp.symbols("T tau_roll tau_pitch tau_yaw", real=True)
    return q, qd, prm, u


def frame_rotation(q):
    """C_BO: orbit-frame components -> body components, pitch, then roll, then yaw."""
    _, th, _, ph, ps, _ = q
    c, s = sp.cos, sp.sin
    r1 = sp.Matrix([[1, 0, 0], [0, c(ph), s(ph)], [0, -s(ph), c(ph)]])
    r2 = sp.Matrix([[c(th), 0, -s(th)], [0, 1, 0], [s(th), 0, c(th)]])
    r3 = sp.Matrix([[c(ps), s(ps), 0], [-s(ps), c(ps), 0], [0, 0, 1]])
    return r3 * r1 * r2


def printed_geometry(q, qd, prm):
    """Omega (note eq. 2), e_r in body axes (the R_o terms of eq. 1), tether vector (eq. 1)."""
    l, th, al, ph, ps, ga = q
    _, thd, _, phd, psd, _ = qd
    _, _, _, _, h1, h2, w = prm
    c, s = sp.cos, sp.sin
    big_w = thd + w
    omega_b = sp.Matrix([phd * c(ps) + big_w * c(ph) * s(ps),
                         -phd * s(ps) + big_w * c(ph) * c(ps),
                         psd - big_w * s(ph)])
    e_r = sp.Matrix([c(th) * s(ph) * s(ps) - s(th) * c(ps),
                     c(th) * s(ph) * c(ps) + s(th) * s(ps),
                     c(th) * c(ph)])
    d = sp.Matrix([h1 + l * s(al) * c(ga), h2 + l * s(ga), l * c(al) * c(ga)])
    return omega_b, e_r, d


def energies(q, qd, prm):
    """(T, V) of the module docstring."""
    I_xi, I_eta, I_zeta, m, _, _, w = prm
    omega_b, e_r, d = printed_geometry(q, qd, prm)
    d_dot = sum((sp.diff(d, qi) * qdi for qi, qdi in zip(q, qd)), sp.zeros(3, 1))
    v = omega_b.cross(d) + d_dot
    inertia = sp.diag(I_xi, I_eta, I_zeta)
    t_kin = (omega_b.T * inertia * omega_b)[0] / 2 + m * v.dot(v) / 2
    v_pot = (sp.Rational(3, 2) * w**2 * (e_r.T * inertia * e_r)[0]
             - m * w**2 / 2 * (3 * e_r.dot(d) ** 2 - d.dot(d)))
    return t_kin, v_pot, omega_b


def check_against_the_note(q, qd, prm, trials=6):
    """The geometry and energies above against first principles and the note's printed forms."""
    l, th, al, ph, ps, ga = q
    _, thd, _, phd, psd, _ = qd
    I_xi, I_eta, I_zeta, m, h1, h2, w = prm
    omega_b, e_r, d = printed_geometry(q, qd, prm)
    c, s = sp.cos, sp.sin
    big_w = thd + w
    cbo = frame_rotation(q)
    # Omega from the rotation: skew(omega_BO) = -C_dot C^T, plus the orbit frame's own rate
    tsym = sp.Symbol("t")
    funcs = {v: sp.Function(str(v))(tsym) for v in (th, ph, ps)}
    back = {sp.Derivative(funcs[v], tsym): vd for v, vd in ((th, thd), (ph, phd), (ps, psd))}
    back.update({f: v for v, f in funcs.items()})
    c_dot = cbo.subs(funcs).diff(tsym).subs(back)
    skew = -c_dot * cbo.T
    omega_fp = sp.Matrix([skew[2, 1], skew[0, 2], skew[1, 0]]) + cbo * sp.Matrix([0, w, 0])
    # eq. 2 rotational energy as printed (I_xi, I_eta, I_zeta brackets)
    t_rot_printed = (I_xi * (phd**2 * c(ps)**2 + phd * big_w * c(ph) * s(2 * ps)
                             + big_w**2 * c(ph)**2 * s(ps)**2)
                     + I_eta * (phd**2 * s(ps)**2 - phd * big_w * c(ph) * s(2 * ps)
                                + big_w**2 * c(ph)**2 * c(ps)**2)
                     + I_zeta * (psd**2 - 2 * psd * big_w * s(ph) + big_w**2 * s(ph)**2)) / 2
    inertia = sp.diag(I_xi, I_eta, I_zeta)
    t_rot = (omega_b.T * inertia * omega_b)[0] / 2
    # eq. 3 platform potential as printed, GM/R^3 = omega^2
    v_p_printed = w**2 / 4 * (
        I_xi * (3 * (s(th)**2 - c(th)**2 * s(ph)**2) * c(2 * ps) - 3 * s(2 * th) * s(2 * ps) * s(ph)
                - 3 * c(th)**2 * c(ph)**2 + 1)
        + I_eta * (3 * (c(th)**2 * s(ph)**2 - s(th)**2) * c(2 * ps) + 3 * s(2 * th) * s(ph) * s(2 * ps)
                   - 3 * c(th)**2 * c(ph)**2 + 1)
        + I_zeta * (6 * c(th)**2 * c(ph)**2 - 1))
    v_p = sp.Rational(3, 2) * w**2 * (e_r.T * inertia * e_r)[0]
    # eq. 3 subsatellite distance as printed
    r_o = sp.Symbol("R_o", positive=True)
    r2_printed = (r_o**2 + h1**2 + h2**2 + l**2
                  + 2 * r_o * h1 * (c(th) * s(ph) * s(ps) - s(th) * c(ps))
                  + 2 * r_o * h2 * (s(th) * s(ps) + c(th) * s(ph) * c(ps))
                  + 2 * h1 * l * s(al) * c(ga) + 2 * h2 * l * s(ga)
                  + 2 * r_o * l * (c(th) * s(ph) * s(ps) * s(al) * c(ga) + s(th) * s(ps) * s(ga)
                                   - s(th) * c(ps) * s(al) * c(ga) + c(th) * s(ph) * c(ps) * s(ga)
                                   + c(th) * c(ph) * c(al) * c(ga)))
    r_vec = r_o * e_r + d
    rng = random.Random(2)
    for _ in range(trials):
        vals = {v: rng.uniform(-1.2, 1.2) for v in (*q, *qd, h1, h2, w)}
        vals.update({v: rng.uniform(0.5, 2.0) for v in (l, I_xi, I_eta, I_zeta, m)})
        vals[r_o] = rng.uniform(5.0, 9.0)
        ev = lambda e: float(sp.N(e.subs(vals), 30))
        for i in range(3):
            assert abs(ev(omega_fp[i] - omega_b[i])) < 1e-12, "eq. 2 Omega != C_BO kinematics"
        col = cbo * sp.Matrix([0, 0, 1])
        for i in range(3):
            assert abs(ev(col[i] - e_r[i])) < 1e-12, "eq. 1 R_o terms != C_BO e_r"
        assert abs(ev(t_rot - t_rot_printed)) < 1e-12, "printed eq. 2 != 1/2 Omega.I.Omega"
        assert abs(ev(r2_printed - r_vec.dot(r_vec))) < 1e-10, "printed |R|^2 != |R_o a + d|^2"
    # the printed platform potential minus ours: the same number at every attitude
    rng = random.Random(3)
    for _ in range(trials):
        fixed = {v: rng.uniform(0.5, 2.0) for v in (I_xi, I_eta, I_zeta, w)}
        vals = [{**fixed, **{v: rng.uniform(-1.5, 1.5) for v in (th, ph, ps)}} for _ in range(3)]
        diffs = [float(sp.N((v_p_printed - v_p).subs(v), 30)) for v in vals]
        assert max(diffs) - min(diffs) < 1e-12, "printed eq. 3 platform potential: not V_P + const"


def generalized_forces(omega_b, qd, u):
    """Q of the module docstring: -T on l, the body torques through dOmega/dqd."""
    tension, tau_roll, tau_pitch, tau_yaw = u
    tau = sp.Matrix([tau_roll, tau_pitch, tau_yaw])
    out = []
    for i, v in enumerate(qd):
        q_i = tau.dot(sp.diff(omega_b, v))
        if i == 0:
            q_i += -tension
        out.append(sp.simplify(q_i))
    return out


def derive():
    q, qd, prm, u = symbols()
    check_against_the_note(q, qd, prm)
    t_kin, v_pot, omega_b = energies(q, qd, prm)
    lag = t_kin - v_pot
    n = len(q)
    dl_dqd = [sp.diff(lag, v) for v in qd]
    # the mass matrix is small: simplified (sin^2 + cos^2 left in it would cost and round)
    mass = [[sp.simplify(sp.diff(dl_dqd[i], qd[j])) if j >= i else None for j in range(n)]
            for i in range(n)]
    mass = [[mass[i][j] if j >= i else mass[j][i] for j in range(n)] for i in range(n)]
    bias = [sum(sp.diff(dl_dqd[i], q[j]) * qd[j] for j in range(n)) - sp.diff(lag, q[i])
            for i in range(n)]
    forces = generalized_forces(omega_b, qd, u)
    jacobi = sum(qd[i] * dl_dqd[i] for i in range(n)) - lag
    return dict(q=q, qd=qd, prm=prm, u=u, mass=mass, bias=bias, forces=forces,
                jacobi=jacobi, p_theta=dl_dqd[1])


def _emit(name, args, exprs, doc, printer):
    """A numba function returning a flat tuple of exprs (common subexpressions shared)."""
    reps, red = sp.cse(exprs, symbols=sp.numbered_symbols("c_"), optimizations="basic")
    lines = ["@numba.njit(cache=True, fastmath=FASTMATH)",
             f"def {name}({', '.join(args)}, prm):",
             f'    """{doc}"""',
             f"    {', '.join(PARAM_NAMES)} = prm"]
    for sym, e in reps:
        lines.append(f"    {sym} = {printer.doprint(e)}")
    body = ", ".join(repr(float(e)) if e.is_Number else printer.doprint(e) for e in red)
    lines.append(f"    return ({body},)")
    return "\n".join(lines) + "\n"


def _emit_cholesky_solve(n: int) -> str:
    """Straight-line solve of M x = b for a symmetric positive definite n x n M (row-major
    tuple), with local scalars only: no array is allocated on the hot path."""
    lines = ["@numba.njit(cache=True, fastmath=FASTMATH)",
             f"def solve_spd{n}(mm, b):",
             f'    """x of M x = b (M {n}x{n} SPD, row-major tuple) by Cholesky M = L L^T;',
             '    nan everywhere if M is not positive definite."""']
    for j in range(n):
        terms = " - ".join([f"mm[{j * n + j}]"] + [f"L{j}_{k} * L{j}_{k}" for k in range(j)])
        lines.append(f"    s = {terms}")
        lines.append("    if not s > 0.0:")
        lines.append(f"        return ({', '.join(['math.nan'] * n)},)")
        lines.append(f"    L{j}_{j} = math.sqrt(s)")
        for i in range(j + 1, n):
            terms = " - ".join([f"mm[{i * n + j}]"] + [f"L{i}_{k} * L{j}_{k}" for k in range(j)])
            lines.append(f"    L{i}_{j} = ({terms}) / L{j}_{j}")
    for i in range(n):
        terms = " - ".join([f"b[{i}]"] + [f"L{i}_{k} * y{k}" for k in range(i)])
        lines.append(f"    y{i} = ({terms}) / L{i}_{i}")
    for i in reversed(range(n)):
        terms = " - ".join([f"y{i}"] + [f"L{k}_{i} * x{k}" for k in range(i + 1, n)])
        lines.append(f"    x{i} = ({terms}) / L{i}_{i}")
    lines.append(f"    return ({', '.join(f'x{i}' for i in range(n))},)")
    return "\n".join(lines) + "\n"


def generate() -> float:
    t0 = time.perf_counter()
    d = derive()
    printer = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    qn = [str(s) for s in d["q"]]
    qdn = [str(s) for s in d["qd"]]
    un = [str(s) for s in d["u"]]
    src_hash = hashlib.sha256(pathlib.Path(__file__).read_bytes()).hexdigest()
    parts = [f'''"""GENERATED by `python -m tether_sim.models.platform3d.derivation` -- do not edit by hand.

generator_sha256 = {src_hash}

Equations of motion of the `platform3d` model (seed 002 engineering note), SI, in time:
    M(q) q_ddot + h(q, q_dot) = Q(q, u),
q = {COORDINATES}, u = (T, tau_roll, tau_pitch, tau_yaw) (tension N, body torques N m).
Every function takes the parameter tuple prm = {PARAM_NAMES} (SI: kg m^2, kg, m, rad/s) and
returns a flat tuple (matrices row-major).
"""

import math

import numba

GENERATOR_SHA256 = "{src_hash}"
PARAM_NAMES = {PARAM_NAMES!r}
COORDINATES = {COORDINATES!r}
FASTMATH = {{"contract", "reassoc", "arcp", "nsz", "afn"}}

''']
    mass = d["mass"]
    n = len(qn)
    parts.append(_emit("mass_matrix", qn, [mass[i][j] for i in range(n) for j in range(n)],
                       "6x6 mass matrix M(q), row-major (kg, kg m, kg m^2).", printer))
    parts.append(_emit("bias_vector", qn + qdn, d["bias"],
                       "h(q, q_dot): Coriolis, centrifugal, orbit-rate and gravity-gradient terms.",
                       printer))
    parts.append(_emit("generalized_forces", qn + un, d["forces"],
                       "Q(q, u): -T on l, the body torques on theta, phi, psi.", printer))
    parts.append(_emit("jacobi_and_momentum", qn + qdn, [d["jacobi"], d["p_theta"]],
                       "(sum qd dL/dqd - L (J), dL/dtheta_dot (kg m^2/s)).", printer))
    parts.append(_emit_cholesky_solve(n))
    OUT.write_text("\n\n".join(parts))
    return time.perf_counter() - t0


if __name__ == "__main__":
    dt = generate()
    print(f"wrote {OUT} in {dt:.1f} s")
