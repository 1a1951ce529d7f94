"""Derive the `elevator` equations of motion from the energies of Modi, Bachmann & Misra 1993.

Regenerate with (from the repository root; takes a few seconds):

    .venv/bin/python -m tether_sim.models.elevator.derivation

which writes `tether_sim/models/elevator/generated.py`. The generated file stores the SHA-256 of
this file; `tests/test_elevator_model.py` fails if the two disagree, so edit here, then rerun.

Source and conventions: docs/elevator_source_notes.md (a transcription of the paper, seed 000).
 * coordinates q = (psi, alpha, gamma, x, l1, l2) (notes 2.2); alpha, gamma relative to the
   station body frame; the tether points away from the Earth.
 * kinetic energy: the printed T_rot + T_rel + T_cpl of App. I.2 (notes 3.1), typed as printed;
   T_orb is a function of the prescribed Keplerian orbit only, so it drops out.
 * gravity: U_G of App. I.3 / sec. 2.3 (notes 3.2), binomial expansion to the 1/r_c^3 (inertia)
   terms; the -mu M / r_c term is a function of time only and drops out. mu/r_c^3 is kept as one
   orbit term `grav` (= n^2 on a circular orbit).
 * elastic: U_E = sum EA (l_i - l_ic)^2 / (2 l_ic) (notes 3.3). It is NOT put into the Lagrangian:
   a slack segment cannot be written as a smooth potential, so the model applies
   Q_li = -T_i with T_i = max(0, dU_E/dl_i) instead (notes sec. 6 item 14: use one, not both).
 * generalized forces: notes 3.4, about the station CM (the paper's O(mu) neglect), with the
   F_x ybar term of Q_psi multiplied by a 0/1 switch (notes sec. 6 item 10).

Both printed energies are checked here, numerically at random points, against the first-principles
form T = 1/2 Iz0 w^2 + 1/2 sum W_jk v_j.v_k (notes 2.3) and J = J0 + sum W_jk [(s_j.s_k) I - s_j s_k^T],
so a typing slip in the printed forms stops the generation.

Lagrange's equations in time: with L(q, q_dot, thetadot, grav),
    M_ij = d2L/dqd_i dqd_j,
    h_i  = sum_j d2L/dqd_i dq_j qd_j + d2L/dqd_i dthetadot * thetaddot - dL/dq_i,
so that M q_ddot + h = Q.

Linearized (paper's App. III form, d/dtheta, circular orbit): about psi = alpha = gamma = x = 0
with prescribed l, l', l'', for the rows and columns (psi, alpha, gamma, x); with thetadot = 1,
grav = 1 the equations are already the theta form because M q_ddot + h is homogeneous of degree 2
in (thetadot, q_dot) plus grav. E_f = M_fl l'' + h_f, then K = dE/dq, C = dE/dq', P = E(0);
B = dQ/du (u~ = u/thetadot^2).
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

# parameter tuple order shared with the model (tether_sim/models/elevator/model.py)
PARAM_NAMES = ("Ix0", "Iy0", "Iz0", "Ixy0", "m0", "m1", "m2", "m3", "ybar", "fx_arm")


def symbols():
    q = sp.symbols("psi alpha gamma x l1 l2", real=True)
    qd = sp.symbols("psi_d alpha_d gamma_d x_d l1_d l2_d", real=True)
    prm = sp.symbols(" ".join(PARAM_NAMES), real=True)
    thd, thdd, grav = sp.symbols("thetadot thetaddot grav", real=True)
    u = sp.symbols("T_alpha T_gamma M_psi F_x", real=True)
    return q, qd, prm, thd, thdd, grav, u


def energies(q, qd, prm, thd, grav):
    """(T without T_orb, U_G without -mu M/r_c), typed as printed in notes 3.1 and 3.2."""
    p, a, g, x, l1, l2 = q
    pd, ad, gd, xd, l1d, l2d = qd
    Ix0, Iy0, Iz0, Ixy0, m0, m1, m2, m3, yb, _ = prm
    M = m0 + m1 + m2 + m3
    m123, m23 = m1 + m2 + m3, m2 + m3
    mu1, mu2, mu3 = m123 / M, m23 / M, m3 / M
    W11, W12, W13 = m123 * (1 - mu1), m23 * (1 - mu1), m3 * (1 - mu1)
    W22, W23, W33 = m23 * (1 - mu2), m3 * (1 - mu2), m3 * (1 - mu3)
    d = g - a
    s, c = sp.sin, sp.cos
    w = thd + pd
    I_s = (Iz0 + W11 * (x**2 + yb**2) + W22 * l1**2 + W33 * l2**2
           + 2 * W12 * l1 * (x * s(a) + yb * c(a)) + 2 * W13 * l2 * (x * s(g) + yb * c(g))
           + 2 * W23 * l1 * l2 * c(d))
    T_rot = w**2 * I_s / 2
    T_rel = (W11 * xd**2 + W22 * (l1d**2 + l1**2 * ad**2) + W33 * (l2d**2 + l2**2 * gd**2)
             + 2 * W12 * xd * (l1d * s(a) + l1 * ad * c(a))
             + 2 * W13 * xd * (l2d * s(g) + l2 * gd * c(g))
             + 2 * W23 * ((l1d * l2d + l1 * l2 * ad * gd) * c(d)
                          + (l1 * l2d * ad - l2 * l1d * gd) * s(d))) / 2
    T_cpl = w * (W11 * yb * xd + W22 * l1**2 * ad + W33 * l2**2 * gd
                 + W12 * (xd * l1 * c(a) + l1d * (yb * s(a) - x * c(a)) + l1 * ad * (x * s(a) + yb * c(a)))
                 + W13 * (xd * l2 * c(g) + l2d * (yb * s(g) - x * c(g)) + l2 * gd * (x * s(g) + yb * c(g)))
                 + W23 * (l1 * l2 * (ad + gd) * c(d) + (l1 * l2d - l2 * l1d) * s(d)))
    S0 = I_s - Iz0
    Jxx = (Ix0 + W11 * yb**2 + W22 * l1**2 * c(a)**2 + W33 * l2**2 * c(g)**2
           + 2 * (W12 * l1 * yb * c(a) + W13 * l2 * yb * c(g) + W23 * l1 * l2 * c(a) * c(g)))
    Jyy = (Iy0 + W11 * x**2 + W22 * l1**2 * s(a)**2 + W33 * l2**2 * s(g)**2
           + 2 * (W12 * l1 * x * s(a) + W13 * l2 * x * s(g) + W23 * l1 * l2 * s(a) * s(g)))
    Jxy = (Ixy0 + W11 * x * yb + W22 * l1**2 * s(a) * c(a) + W33 * l2**2 * s(g) * c(g)
           + W12 * l1 * (x * c(a) + yb * s(a)) + W13 * l2 * (x * c(g) + yb * s(g))
           + W23 * l1 * l2 * s(a + g))
    U_G = (-grav * ((Ix0 + Iy0 + Iz0) / 2 + S0)
           + sp.Rational(3, 2) * grav * (s(p)**2 * Jxx + c(p)**2 * Jyy + s(2 * p) * Jxy))
    return T_rot + T_rel + T_cpl, U_G, (Jxx, Jyy, Jxy)


def check_against_first_principles(q, qd, prm, thd, grav, T, U, J, trials=5):
    """The printed energies equal the point-mass construction of notes 2.3 (Ixy0 = 0 here)."""
    p, a, g, x, l1, l2 = q
    pd, ad, gd, xd, l1d, l2d = qd
    Ix0, Iy0, Iz0, Ixy0, m0, m1, m2, m3, yb, _ = prm
    M = m0 + m1 + m2 + m3
    cc = (m1 + m2 + m3, m2 + m3, m3)
    mu = tuple(ci / M for ci in cc)
    chain = [sp.Matrix([x, -yb]), l1 * sp.Matrix([sp.sin(a), -sp.cos(a)]),
             l2 * sp.Matrix([sp.sin(g), -sp.cos(g)])]
    t = sp.Symbol("t")
    subs_t = {v: sp.Function(str(v))(t) for v in (a, g, x, l1, l2)}
    back = {sp.Derivative(subs_t[v], t): vd for v, vd in zip((a, g, x, l1, l2), (ad, gd, xd, l1d, l2d))}
    back.update({f: v for v, f in subs_t.items()})
    w = thd + pd
    vel = []
    for s_j in chain:
        sdot = s_j.subs(subs_t).diff(t).subs(back)
        vel.append(sp.Matrix([-w * s_j[1], w * s_j[0]]) + sdot)
    T_fp = Iz0 * w**2 / 2
    Jm = sp.Matrix([[Ix0, -Ixy0], [-Ixy0, Iy0]])
    for j in range(3):
        for k in range(3):
            W = cc[max(j, k)] * (1 - mu[min(j, k)])
            T_fp += W * vel[j].dot(vel[k]) / 2
            Jm += W * (chain[j].dot(chain[k]) * sp.eye(2) - chain[j] * chain[k].T)
    # dyadic J in F_s: J[0,1] = -int x y dm, which is the appendix's Jxy brace (notes 3.2: the brace
    # is -Ixy in the sec. 2.3 convention); the check sets Ixy0 = 0, whose sign the paper leaves open
    rng = random.Random(1)
    for _ in range(trials):
        vals = {s_: rng.uniform(0.2, 1.5) for s_ in (*q, *qd, *prm, thd, grav)}
        vals[Ixy0] = 0.0
        ev = lambda e: float(e.subs(vals))
        assert abs(ev(T) - ev(T_fp)) < 1e-9 * max(1.0, abs(ev(T))), "T printed != first principles"
        assert abs(ev(J[0]) - ev(Jm[0, 0])) < 1e-9 and abs(ev(J[1]) - ev(Jm[1, 1])) < 1e-9
        assert abs(ev(J[2]) - ev(Jm[0, 1])) < 1e-9, "Jxy brace != dyadic J[0, 1]"


def generalized_forces(q, prm, u):
    """Q of notes 3.4 (tensions excluded: the model adds Q_li = -T_i)."""
    p, a, g, x, l1, l2 = q
    yb, fx_arm = prm[8], prm[9]
    Ta, Tg, Mp, Fx = u
    d = g - a
    c, s = sp.cos, sp.sin
    return [Mp + fx_arm * Fx * yb + Ta * (yb * c(a) + x * s(a) + l1)
            + Tg * (yb * c(g) + x * s(g) + l1 * c(d) + l2),
            Ta * l1 + Tg * l1 * c(d),
            Tg * l2,
            Fx + Ta * c(a) + Tg * c(g),
            sp.S(0), sp.S(0)]


def derive():
    q, qd, prm, thd, thdd, grav, u = symbols()
    T, U, J = energies(q, qd, prm, thd, grav)
    check_against_first_principles(q, qd, prm, thd, grav, T, U, J)
    L = T - U
    n = 6
    dL_dqd = [sp.diff(L, v) for v in qd]
    Mm = [[sp.expand(sp.diff(dL_dqd[i], qd[j])) for j in range(n)] for i in range(n)]
    h = []
    for i in range(n):
        hi = sum(sp.diff(dL_dqd[i], q[j]) * qd[j] for j in range(n))
        hi += sp.diff(dL_dqd[i], thd) * thdd - sp.diff(L, q[i])
        h.append(hi)
    Q = generalized_forces(q, prm, u)
    jacobi = sum(qd[i] * dL_dqd[i] for i in range(n)) - L  # Hamiltonian in the orbiting frame
    p_psi = dL_dqd[0]  # orbit-normal angular momentum about the system CM (libration part)
    # ---- linearized theta form, rows/cols (psi, alpha, gamma, x) ----
    qp = sp.symbols("psi_p alpha_p gamma_p x_p", real=True)
    l1p, l2p, l1pp, l2pp = sp.symbols("l1_p l2_p l1_pp l2_pp", real=True)
    sub = {thd: 1, thdd: 0, grav: 1, qd[4]: l1p, qd[5]: l2p}
    sub.update({qd[i]: qp[i] for i in range(4)})
    zero = {q[i]: 0 for i in range(4)}
    zero.update({qp[i]: 0 for i in range(4)})
    M0, C0, K0, P0, B0 = [], [], [], [], []
    for i in range(4):
        Ei = (Mm[i][4] * l1pp + Mm[i][5] * l2pp + h[i]).subs(sub)
        M0.append([sp.simplify(Mm[i][j].subs(zero)) for j in range(4)])
        C0.append([sp.simplify(sp.diff(Ei, qp[j]).subs(zero)) for j in range(4)])
        K0.append([sp.simplify(sp.diff(Ei, q[j]).subs(zero)) for j in range(4)])
        P0.append(sp.simplify(Ei.subs(zero)))
        B0.append([sp.simplify(sp.diff(Q[i], uk).subs(zero)) for uk in u])
    return dict(q=q, qd=qd, prm=prm, thd=thd, thdd=thdd, grav=grav, u=u, M=Mm, h=h, Q=Q,
                jacobi=jacobi, p_psi=p_psi, lin=(M0, C0, K0, P0, B0), lin_args=(l1p, l2p, l1pp, l2pp))


def _emit(name, args, exprs, doc, printer):
    """A numba-friendly function returning a flat tuple of exprs (common subexpressions shared)."""
    reps, red = sp.cse(exprs, symbols=sp.numbered_symbols("c_"), optimizations="basic")
    lines = ["@numba.njit(cache=True, fastmath=FASTMATH)",
             f"def {name}({', '.join(args)}, prm):",
             f'    """{doc}"""',
             f"    {', '.join(PARAM_NAMES)} = prm"]
    for s_, e in reps:
        lines.append(f"    {s_} = {printer.doprint(e)}")
    # numbers printed as floats so every tuple is homogeneous (numba indexes UniTuples at run time)
    body = ", ".join(repr(float(e)) if e.is_Number else printer.doprint(e) for e in red)
    lines.append(f"    return ({body},)")
    return "\n".join(lines) + "\n"


def generate() -> float:
    t0 = time.perf_counter()
    d = derive()
    printer = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    qn = [str(s) for s in d["q"]]
    qdn = [str(s) for s in d["qd"]]
    un = [str(s) for s in d["u"]]
    ln = [str(s) for s in d["lin_args"]]
    src_hash = hashlib.sha256(pathlib.Path(__file__).read_bytes()).hexdigest()
    parts = [f'''"""GENERATED by `python -m tether_sim.models.elevator.derivation` -- do not edit by hand.

generator_sha256 = {src_hash}

Equations of motion of the `elevator` model (Modi, Bachmann & Misra 1993), SI, in time:
    M(q) q_ddot + h(q, q_dot, thetadot, thetaddot, grav) = Q(q, u)   (tension forces excluded),
q = (psi, alpha, gamma, x, l1, l2), grav = mu/r_c^3, u = (T_alpha_N, T_gamma_N, M_psi_Nm, F_x_N).
Every function takes the parameter tuple prm = {PARAM_NAMES} (SI; fx_arm is the 0/1 switch of the
F_x ybar moment) and returns a flat tuple (matrices row-major).
Linearized theta-form matrices (App. III) are 4x4 over (psi, alpha, gamma, x).
"""

import math

import numba

GENERATOR_SHA256 = "{src_hash}"
PARAM_NAMES = {PARAM_NAMES!r}
FASTMATH = {{"contract", "reassoc", "arcp", "nsz", "afn"}}

''']
    M = d["M"]
    parts.append(_emit("mass_matrix", qn, [M[i][j] for i in range(6) for j in range(6)],
                       "6x6 mass matrix M(q), row-major (kg, kg m, kg m^2).", printer))
    parts.append(_emit("bias_vector", qn + qdn + ["thetadot", "thetaddot", "grav"], d["h"],
                       "h(q, q_dot, orbit): Coriolis, centrifugal, orbit-rate and gravity-gradient terms.", printer))
    parts.append(_emit("generalized_forces", qn + un, d["Q"],
                       "Q(q, u) of the thrusters, wheel and offset actuator (notes 3.4).", printer))
    parts.append(_emit("jacobi_and_momentum", qn + qdn + ["thetadot", "grav"], [d["jacobi"], d["p_psi"]],
                       "(sum qd dL/dqd - L (J), dL/dpsi_dot (kg m^2/s)), T_orb and -mu M/r_c omitted.", printer))
    M0, C0, K0, P0, B0 = d["lin"]
    flat = lambda A: [A[i][j] for i in range(4) for j in range(4)]
    exprs = flat(M0) + flat(C0) + flat(K0) + list(P0) + flat(B0)
    parts.append(_emit("linear_theta_form", ["l1", "l2"] + ln, exprs,
                       "Flat (M0[16], C0[16], K0[16], P[4], B[16]) of App. III, theta form, circular orbit.", printer))
    OUT.write_text("\n\n".join(parts))
    return time.perf_counter() - t0


if __name__ == "__main__":
    dt = generate()
    print(f"wrote {OUT} in {dt:.1f} s")
