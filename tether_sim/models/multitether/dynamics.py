"""Compiled kernels of `multitether` (tether_sim.models.multitether): the packed layout, the
tether laws, the O(N) constrained solver and the right-hand side.

Coordinates (inertial frame I, hub frame R; docs/multitether.md):
    x = (R0 [3, I], q_hub [4, scalar first, R -> I], p_i [3N, I], v0 [3, I], omega [3, R],
         v_i [3N, I], l0_i [N], damper_work_J, actuator_work_J)
In these velocities the mass matrix is block diagonal: m_R 1 for v0, the hub inertia I_R
(about its mass centre O, hub axes) for omega, m_i 1 for each v_i. The hub's gyroscopic
term -omega x I_R omega goes to the right-hand side. So an unconstrained step is O(N).

Prescribed motion: constraints c_k(t, x) = 0 (a hub body-rate component, a tether length, a
collector's distance from O). Their acceleration form J a = gamma joins M a = f + J^T lambda.
Each constraint touches the hub and at most one collector, so the collectors' blocks are
eliminated onto the hub (a bordered arrowhead system): per collector a k_i x k_i Schur block
(k_i <= 3), one 6x6 hub block, one small bordered solve for the hub-only constraints. O(N) per
step; no dense (6+3N)^2 factorisation anywhere.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# kernels compile with these freedoms (not nnan/ninf: a non-finite state is still detected)
FASTMATH = {"contract", "reassoc", "arcp", "nsz", "afn"}

# ---- packed parameter vector -----------------------------------------------------------------
P_N, P_HUB_MASS = 0, 1
P_INERTIA = 2  # 9, row-major, hub axes, about O
P_INERTIA_INV = 11  # 9
P_BAUMGARTE = 20  # constraint stabilisation rate (1/s)
P_N_PRESC = 21
P_TETHER0 = 22  # offset of the tether block
P_PRESC0 = 23  # offset of the prescription block
P_N_INPUTS = 24
HEADER = 25

# per tether (stride TS)
T_ATTACH = 0  # 3, hub axes (m)
T_MASS = 3
T_LAW = 4
T_EA = 5
T_DAMPING = 6
T_REEL_INPUT = 7  # index into u of the reel rate, -1: none
T_TENSION_INPUT = 8  # index into u of the tension, -1: none
T_PRESC = 9  # index of the prescription of this tether's length, -1: none
TS = 10

LAW_ELASTIC, LAW_VISCOELASTIC, LAW_KNOWN_TENSION, LAW_PRESCRIBED_LENGTH = 0, 1, 2, 3

# per prescription (stride PS)
C_KIND = 0
C_TARGET = 1  # spin: body axis 0..2; length / radius: tether (collector) index
C_PROFILE = 2
C_COEF = 3  # 6 coefficients
PS = 9
KIND_SPIN, KIND_LENGTH, KIND_RADIUS = 0, 1, 2
PROFILE_POLYNOMIAL, PROFILE_SINUSOID, PROFILE_SMOOTHSTEP = 0, 1, 2


@numba.njit(cache=True, fastmath=FASTMATH)
def layout(n):
    """Offsets (positions, velocities, hub velocity, omega, collector velocities, l0, works)."""
    i_p = 7
    i_v0 = 7 + 3 * n
    i_w = i_v0 + 3
    i_v = i_w + 3
    i_l0 = i_v + 3 * n
    i_work = i_l0 + n
    return i_p, i_v0, i_w, i_v, i_l0, i_work


# ---- small vector helpers (scalars in, scalars out: no allocation) ---------------------------
@numba.njit(cache=True, fastmath=FASTMATH)
def rotation_matrix(x, c):
    """C (hub axes -> inertial) of the quaternion x[3:7] into c (3x3). The homogeneous form
    divides by |q|^2, so C is orthogonal for any q != 0 and the state is never renormalised."""
    w, a, b, d = x[3], x[4], x[5], x[6]
    s = 1.0 / (w * w + a * a + b * b + d * d)
    c[0, 0] = (w * w + a * a - b * b - d * d) * s
    c[0, 1] = 2.0 * (a * b - w * d) * s
    c[0, 2] = 2.0 * (a * d + w * b) * s
    c[1, 0] = 2.0 * (a * b + w * d) * s
    c[1, 1] = (w * w - a * a + b * b - d * d) * s
    c[1, 2] = 2.0 * (b * d - w * a) * s
    c[2, 0] = 2.0 * (a * d - w * b) * s
    c[2, 1] = 2.0 * (b * d + w * a) * s
    c[2, 2] = (w * w - a * a - b * b + d * d) * s


@numba.njit(cache=True, fastmath=FASTMATH)
def profile_value(p, base, t):
    """(value, first, second derivative) of prescription `base`'s profile at time t.

    polynomial  c0 + c1 t + c2 t^2 + c3 t^3 + c4 t^4 + c5 t^5
    sinusoid    c0 + c1 sin(c2 t + c3)              (c2 in rad/s)
    smoothstep  from c0 to c1 between t = c2 and c3 with the quintic 10s^3 - 15s^4 + 6s^5
                (C2: continuous acceleration, so no impulse at the ends), constant outside
    """
    kind = int(p[base + C_PROFILE])
    c = base + C_COEF
    if kind == PROFILE_POLYNOMIAL:
        v = p[c + 5]
        dv = 5.0 * p[c + 5]
        ddv = 20.0 * p[c + 5]
        for k in range(4, -1, -1):
            v = v * t + p[c + k]
        for k in range(4, 0, -1):
            dv = dv * t + k * p[c + k]
        for k in range(4, 1, -1):
            ddv = ddv * t + k * (k - 1) * p[c + k]
        return v, dv, ddv
    if kind == PROFILE_SINUSOID:
        arg = p[c + 2] * t + p[c + 3]
        w = p[c + 2]
        return (p[c] + p[c + 1] * math.sin(arg), p[c + 1] * w * math.cos(arg),
                -p[c + 1] * w * w * math.sin(arg))
    t0, t1 = p[c + 2], p[c + 3]
    span = p[c + 1] - p[c]
    if t <= t0:
        return p[c], 0.0, 0.0
    if t >= t1:
        return p[c + 1], 0.0, 0.0
    dur = t1 - t0
    s = (t - t0) / dur
    h = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    dh = 30.0 * s * s * (1.0 - s) * (1.0 - s)
    ddh = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
    return p[c] + span * h, span * dh / dur, span * ddh / (dur * dur)


# ---- geometry and tensions -------------------------------------------------------------------
@numba.njit(cache=True, fastmath=FASTMATH)
def tether_geometry(x, p, c, i, geo):
    """geo = (e [3, I], d, d_dot, r_dot [3, I], a_I [3]: C a_i, (omega x a)_I [3]) of tether i."""
    n = int(p[P_N])
    i_p, i_v0, i_w, i_v, _, _ = layout(n)
    tb = int(p[P_TETHER0]) + TS * i
    ax, ay, az = p[tb], p[tb + 1], p[tb + 2]
    wx, wy, wz = x[i_w], x[i_w + 1], x[i_w + 2]
    # omega x a in hub axes, then both to inertial
    oax, oay, oaz = wy * az - wz * ay, wz * ax - wx * az, wx * ay - wy * ax
    aix = c[0, 0] * ax + c[0, 1] * ay + c[0, 2] * az
    aiy = c[1, 0] * ax + c[1, 1] * ay + c[1, 2] * az
    aiz = c[2, 0] * ax + c[2, 1] * ay + c[2, 2] * az
    oix = c[0, 0] * oax + c[0, 1] * oay + c[0, 2] * oaz
    oiy = c[1, 0] * oax + c[1, 1] * oay + c[1, 2] * oaz
    oiz = c[2, 0] * oax + c[2, 1] * oay + c[2, 2] * oaz
    rx = x[i_p + 3 * i] - x[0] - aix
    ry = x[i_p + 3 * i + 1] - x[1] - aiy
    rz = x[i_p + 3 * i + 2] - x[2] - aiz
    d = math.sqrt(rx * rx + ry * ry + rz * rz)
    vx = x[i_v + 3 * i] - x[i_v0] - oix
    vy = x[i_v + 3 * i + 1] - x[i_v0 + 1] - oiy
    vz = x[i_v + 3 * i + 2] - x[i_v0 + 2] - oiz
    geo[0], geo[1], geo[2] = rx / d, ry / d, rz / d
    geo[3] = d
    geo[4] = (rx * vx + ry * vy + rz * vz) / d
    geo[5], geo[6], geo[7] = vx, vy, vz
    geo[8], geo[9], geo[10] = aix, aiy, aiz
    geo[11], geo[12], geo[13] = oix, oiy, oiz


N_GEO = 14


@numba.njit(cache=True, fastmath=FASTMATH)
def law_tension(x, u, p, i, d, d_dot):
    """(tension N, elastic part N, elastic energy J) of tether i by its law; a prescribed-length
    tether's tension is its constraint multiplier (0 here)."""
    n = int(p[P_N])
    tb = int(p[P_TETHER0]) + TS * i
    law = int(p[tb + T_LAW])
    if law == LAW_KNOWN_TENSION:
        return max(u[int(p[tb + T_TENSION_INPUT])], 0.0), 0.0, 0.0
    if law == LAW_PRESCRIBED_LENGTH:
        return 0.0, 0.0, 0.0
    _, _, _, _, i_l0, _ = layout(n)
    l0 = x[i_l0 + i]
    if d <= l0:  # a tether does not push
        return 0.0, 0.0, 0.0
    ea = p[tb + T_EA]
    elastic = ea * (d - l0) / l0
    energy = 0.5 * ea * (d - l0) * (d - l0) / l0
    if law == LAW_ELASTIC:
        return elastic, elastic, energy
    reel = u[int(p[tb + T_REEL_INPUT])]
    return max(elastic + p[tb + T_DAMPING] * (d_dot - reel), 0.0), elastic, energy


# ---- the constrained solve ------------------------------------------------------------------
@numba.njit(cache=True, fastmath=FASTMATH)
def _cholesky(a, k, low):
    """low = the Cholesky factor of the k x k (k <= 6) symmetric a; False when a is not
    positive definite to round-off (dependent constraints)."""
    scale = 0.0
    for r in range(k):
        scale = max(scale, abs(a[r, r]))
    if scale == 0.0:
        return False
    for r in range(k):
        for s in range(r + 1):
            acc = a[r, s]
            for m in range(s):
                acc -= low[r, m] * low[s, m]
            if r == s:
                if acc <= 1e-11 * scale:
                    return False
                low[r, r] = math.sqrt(acc)
            else:
                low[r, s] = acc / low[s, s]
    return True


@numba.njit(cache=True, fastmath=FASTMATH)
def _chol_solve(low, b, k, y, out):
    """out = (low low^T)^-1 b (y: scratch)."""
    for r in range(k):
        acc = b[r]
        for m in range(r):
            acc -= low[r, m] * y[m]
        y[r] = acc / low[r, r]
    for r in range(k - 1, -1, -1):
        acc = y[r]
        for m in range(r + 1, k):
            acc -= low[m, r] * out[m]
        out[r] = acc / low[r, r]


@numba.njit(cache=True, fastmath=FASTMATH)
def constraint_row(t, x, p, c, k, geo, jc, jh):
    """Row k of J (collector part jc [3], hub part jh [6]: translation, rotation in hub axes)
    and gamma with Baumgarte terms; returns (gamma, collector index or -1, residual c_k,
    residual rate c_k_dot)."""
    n = int(p[P_N])
    _, i_v0, i_w, i_v, _, _ = layout(n)
    base = int(p[P_PRESC0]) + PS * k
    kind = int(p[base + C_KIND])
    target = int(p[base + C_TARGET])
    val, dval, ddval = profile_value(p, base, t)
    beta = p[P_BAUMGARTE]
    for j in range(3):
        jc[j] = 0.0
    for j in range(6):
        jh[j] = 0.0
    if kind == KIND_SPIN:
        jh[3 + target] = 1.0
        res_rate = x[i_w + target] - val
        # first order (a velocity-level constraint): omega_k_dot = w_dot - beta (omega_k - w)
        return dval - beta * res_rate, -1, 0.0, res_rate
    if kind == KIND_LENGTH:
        tether_geometry(x, p, c, target, geo)
        ex, ey, ez = geo[0], geo[1], geo[2]
        d, d_dot = geo[3], geo[4]
        jc[0], jc[1], jc[2] = ex, ey, ez
        jh[0], jh[1], jh[2] = -ex, -ey, -ez
        # rotation: d_dot contains -e . C (omega x a) = -omega . (a x C^T e)
        tb = int(p[P_TETHER0]) + TS * target
        ax, ay, az = p[tb], p[tb + 1], p[tb + 2]
        ebx = c[0, 0] * ex + c[1, 0] * ey + c[2, 0] * ez
        eby = c[0, 1] * ex + c[1, 1] * ey + c[2, 1] * ez
        ebz = c[0, 2] * ex + c[1, 2] * ey + c[2, 2] * ez
        jh[3] = -(ay * ebz - az * eby)
        jh[4] = -(az * ebx - ax * ebz)
        jh[5] = -(ax * eby - ay * ebx)
        # velocity-product terms of d_ddot: -e . C (omega x (omega x a)) + (|r_dot|^2 - d_dot^2) / d
        wx, wy, wz = x[i_w], x[i_w + 1], x[i_w + 2]
        oax, oay, oaz = wy * az - wz * ay, wz * ax - wx * az, wx * ay - wy * ax
        wwx, wwy, wwz = wy * oaz - wz * oay, wz * oax - wx * oaz, wx * oay - wy * oax
        centripetal = -(ebx * wwx + eby * wwy + ebz * wwz)
        rdot2 = geo[5] * geo[5] + geo[6] * geo[6] + geo[7] * geo[7]
        quad = centripetal + (rdot2 - d_dot * d_dot) / d
        res, res_rate = d - val, d_dot - dval
        return ddval - quad - 2.0 * beta * res_rate - beta * beta * res, target, res, res_rate
    # KIND_RADIUS: distance of collector `target` from O
    i_p = 7
    rx = x[i_p + 3 * target] - x[0]
    ry = x[i_p + 3 * target + 1] - x[1]
    rz = x[i_p + 3 * target + 2] - x[2]
    r = math.sqrt(rx * rx + ry * ry + rz * rz)
    ux, uy, uz = rx / r, ry / r, rz / r
    vx = x[i_v + 3 * target] - x[i_v0]
    vy = x[i_v + 3 * target + 1] - x[i_v0 + 1]
    vz = x[i_v + 3 * target + 2] - x[i_v0 + 2]
    r_dot = ux * vx + uy * vy + uz * vz
    jc[0], jc[1], jc[2] = ux, uy, uz
    jh[0], jh[1], jh[2] = -ux, -uy, -uz
    quad = (vx * vx + vy * vy + vz * vz - r_dot * r_dot) / r
    res, res_rate = r - val, r_dot - dval
    return ddval - quad - 2.0 * beta * res_rate - beta * beta * res, target, res, res_rate


@numba.njit(cache=True, fastmath=FASTMATH)
def dynamics(t, x, u, p, xdot, lam):
    """Write x_dot; lam (one per prescription) gets the multipliers. Returns 0, or 1 + k when
    the constraints are dependent (k: the first prescription found in a dependent set)."""
    n = int(p[P_N])
    _, i_v0, i_w, _, _, i_work = layout(n)
    n_presc = int(p[P_N_PRESC])
    c = np.empty((3, 3))
    rotation_matrix(x, c)
    geo = np.empty(N_GEO)
    hub_force = np.empty(3)
    hub_torque = np.empty(3)  # hub axes
    # external loads: collector forces (3N), hub force (3), hub torque (3, hub axes)
    for j in range(3):
        hub_force[j] = u[3 * n + j]
        hub_torque[j] = u[3 * n + 3 + j]
    wx, wy, wz = x[i_w], x[i_w + 1], x[i_w + 2]
    power = hub_force[0] * x[i_v0] + hub_force[1] * x[i_v0 + 1] + hub_force[2] * x[i_v0 + 2]
    power += hub_torque[0] * wx + hub_torque[1] * wy + hub_torque[2] * wz
    power, damper_power = _tether_loads(t, x, u, p, c, geo, hub_force, hub_torque, xdot, power)
    hub_acc = _free_hub_accelerations(p, wx, wy, wz, hub_force, hub_torque)
    status = 0
    if n_presc > 0:
        status = _constrained(t, x, p, c, geo, hub_force, hub_torque, hub_acc, xdot, lam)
        if status != 0:
            return status
        power = _add_constraint_power(t, x, p, c, geo, lam, power)
    _write_kinematics(x, xdot, hub_acc, n)
    xdot[i_work] = damper_power
    xdot[i_work + 1] = power
    return status


# the steps of dynamics and _constrained are inlined into them (inline="always"), so each
# compiles as one function, as before the split: the same machine arithmetic, bit-identical results
@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _tether_loads(t, x, u, p, c, geo, hub_force, hub_torque, xdot, power):
    """Each tether's pull on its collector and the hub, the collectors' accelerations before
    constraints (into xdot, until the solve), the unstretched lengths' rates, and the power of
    the loads: returns (power, damper power) in W, `power` added to."""
    n = int(p[P_N])
    _, _, _, i_v, i_l0, _ = layout(n)
    damper_power = 0.0
    tb0 = int(p[P_TETHER0])
    for i in range(n):
        tb = tb0 + TS * i
        mass = p[tb + T_MASS]
        tether_geometry(x, p, c, i, geo)
        tension, elastic, _ = law_tension(x, u, p, i, geo[3], geo[4])
        ex, ey, ez = geo[0], geo[1], geo[2]
        fx = u[3 * i] - tension * ex
        fy = u[3 * i + 1] - tension * ey
        fz = u[3 * i + 2] - tension * ez
        power += (u[3 * i] * x[i_v + 3 * i] + u[3 * i + 1] * x[i_v + 3 * i + 1]
                  + u[3 * i + 2] * x[i_v + 3 * i + 2])
        xdot[i_v + 3 * i] = fx / mass
        xdot[i_v + 3 * i + 1] = fy / mass
        xdot[i_v + 3 * i + 2] = fz / mass
        hub_force[0] += tension * ex
        hub_force[1] += tension * ey
        hub_force[2] += tension * ez
        # torque about O of the pull at A_i: a x (C^T T e), in hub axes
        ax, ay, az = p[tb], p[tb + 1], p[tb + 2]
        ebx = c[0, 0] * ex + c[1, 0] * ey + c[2, 0] * ez
        eby = c[0, 1] * ex + c[1, 1] * ey + c[2, 1] * ez
        ebz = c[0, 2] * ex + c[1, 2] * ey + c[2, 2] * ez
        hub_torque[0] += tension * (ay * ebz - az * eby)
        hub_torque[1] += tension * (az * ebx - ax * ebz)
        hub_torque[2] += tension * (ax * eby - ay * ebx)
        law = int(p[tb + T_LAW])
        if law == LAW_ELASTIC or law == LAW_VISCOELASTIC:
            reel = u[int(p[tb + T_REEL_INPUT])]
            xdot[i_l0 + i] = reel
            if tension > 0.0 or elastic > 0.0:
                half_ea_strain2 = 0.5 * elastic * (geo[3] - x[i_l0 + i]) / x[i_l0 + i]
                # the reel's power on the system: -(T + EA eps^2 / 2) l0_dot (docs/multitether.md)
                power -= (tension + half_ea_strain2) * reel
                # the damper's: (T - T_elastic)(d_dot - l0_dot) >= 0, also when clamped at 0
                damper_power += (tension - elastic) * (geo[4] - reel)
        elif law == LAW_KNOWN_TENSION:
            xdot[i_l0 + i] = 0.0
            power -= tension * geo[4]  # the winch's work on the system
        else:
            k = int(p[tb + T_PRESC])
            xdot[i_l0 + i] = profile_value(p, int(p[P_PRESC0]) + PS * k, t)[1]
    return power, damper_power


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _free_hub_accelerations(p, wx, wy, wz, hub_force, hub_torque):
    """(a_O [3, I], omega_dot [3, R]) of the hub before constraints; the gyroscopic term
    -omega x I omega is added to hub_torque first."""
    inertia = p[P_INERTIA:P_INERTIA + 9]
    iw0 = inertia[0] * wx + inertia[1] * wy + inertia[2] * wz
    iw1 = inertia[3] * wx + inertia[4] * wy + inertia[5] * wz
    iw2 = inertia[6] * wx + inertia[7] * wy + inertia[8] * wz
    hub_torque[0] -= wy * iw2 - wz * iw1
    hub_torque[1] -= wz * iw0 - wx * iw2
    hub_torque[2] -= wx * iw1 - wy * iw0
    m_hub = p[P_HUB_MASS]
    inv = p[P_INERTIA_INV:P_INERTIA_INV + 9]
    hub_acc = np.empty(6)
    for j in range(3):
        hub_acc[j] = hub_force[j] / m_hub
    for j in range(3):
        hub_acc[3 + j] = (inv[3 * j] * hub_torque[0] + inv[3 * j + 1] * hub_torque[1]
                          + inv[3 * j + 2] * hub_torque[2])
    return hub_acc


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _add_constraint_power(t, x, p, c, geo, lam, power):
    """`power` plus the constraint forces' power lambda_k (J_k v) (the prescribed-length
    tethers' -T d_dot)."""
    n = int(p[P_N])
    _, i_v0, i_w, i_v, _, _ = layout(n)
    jc = np.empty(3)
    jh = np.empty(6)
    for k in range(int(p[P_N_PRESC])):
        _, col, _, _ = constraint_row(t, x, p, c, k, geo, jc, jh)
        jv = 0.0
        for j in range(3):
            jv += jh[j] * x[i_v0 + j] + jh[3 + j] * x[i_w + j]
            if col >= 0:
                jv += jc[j] * x[i_v + 3 * col + j]
        power += lam[k] * jv
    return power


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _write_kinematics(x, xdot, hub_acc, n):
    """The position and attitude rates and the hub's accelerations into xdot:
    R0_dot = v0, p_i_dot = v_i, q_dot = 1/2 q (x) (0, omega)."""
    i_p, i_v0, i_w, i_v, _, _ = layout(n)
    for j in range(3):
        xdot[j] = x[i_v0 + j]
        xdot[i_v0 + j] = hub_acc[j]
        xdot[i_w + j] = hub_acc[3 + j]
    for j in range(3 * n):
        xdot[i_p + j] = x[i_v + j]
    wx, wy, wz = x[i_w], x[i_w + 1], x[i_w + 2]
    qw, qa, qb, qd = x[3], x[4], x[5], x[6]
    xdot[3] = 0.5 * (-qa * wx - qb * wy - qd * wz)
    xdot[4] = 0.5 * (qw * wx + qb * wz - qd * wy)
    xdot[5] = 0.5 * (qw * wy + qd * wx - qa * wz)
    xdot[6] = 0.5 * (qw * wz + qa * wy - qb * wx)


@numba.njit(cache=True, fastmath=FASTMATH)
def _collector_block(jc_all, k, nk, mass, s_blk):
    """S_i = J_c J_c^T / m_i of the nk rows from k (one collector's constraints)."""
    for r in range(nk):
        for s in range(nk):
            acc = 0.0
            for j in range(3):
                acc += jc_all[k + r, j] * jc_all[k + s, j]
            s_blk[r, s] = acc / mass


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _rows_end(col_of, k, n_presc):
    """One past the last constraint row from k on the same collector (rows sorted by it)."""
    end = k
    while end < n_presc and col_of[end] == col_of[k]:
        end += 1
    return end


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _constraint_rows(t, x, p, c, geo, n_presc):
    """(J_c rows [n, 3], J_h rows [n, 6], gamma [n], collector of each row or -1) of every
    prescription."""
    jc_all = np.empty((n_presc, 3))
    jh_all = np.empty((n_presc, 6))
    gamma = np.empty(n_presc)
    col_of = np.empty(n_presc, np.int64)
    jc = np.empty(3)
    jh = np.empty(6)
    for k in range(n_presc):
        gamma[k], col_of[k], _, _ = constraint_row(t, x, p, c, k, geo, jc, jh)
        for j in range(3):
            jc_all[k, j] = jc[j]
        for j in range(6):
            jh_all[k, j] = jh[j]
    return jc_all, jh_all, gamma, col_of


@numba.njit(cache=True, fastmath=FASTMATH)
def _constrained(t, x, p, c, geo, hub_force, hub_torque, hub_acc, xdot, lam):
    """Add J^T lambda to the accelerations (xdot's collector part and hub_acc) so that
    J a = gamma, eliminating each collector's constraints onto the hub (module docstring).
    Rows are sorted at packing: hub-only (spin) rows first, then by collector."""
    n_presc = int(p[P_N_PRESC])
    m_hub = p[P_HUB_MASS]
    inertia = p[P_INERTIA:P_INERTIA + 9]
    # hub effective mass K = M_h + sum_i J_h^T S_i^-1 J_h and its right-hand side g
    big_k = np.zeros((6, 6))
    g = np.zeros(6)
    for j in range(3):
        big_k[j, j] = m_hub
        g[j] = hub_force[j]
        g[3 + j] = hub_torque[j]
        for m in range(3):
            big_k[3 + j, 3 + m] = inertia[3 * j + m]
    rows = _constraint_rows(t, x, p, c, geo, n_presc)
    col_of = rows[3]
    scratch = (np.zeros((6, 6)), np.zeros((6, 6)), np.zeros(6), np.zeros(6), np.zeros(6))
    n_hub = 0
    while n_hub < n_presc and col_of[n_hub] < 0:
        n_hub += 1
    status = _eliminate_collectors(p, rows, n_hub, xdot, big_k, g, scratch)
    if status != 0:
        return status
    if not _solve_hub(rows, n_hub, big_k, g, hub_acc, lam, scratch):
        return 1
    _back_substitute(p, rows, n_hub, hub_acc, xdot, lam, scratch)
    return 0


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _eliminate_collectors(p, rows, n_hub, xdot, big_k, g, scratch):
    """Per collector: S_i, b_i = gamma_i - J_c a_free_i; K += J_h^T S^-1 J_h, g += J_h^T S^-1
    b. Returns 0, or 1 + k when the rows from k are dependent."""
    jc_all, jh_all, gamma, col_of = rows
    s_blk, low, y, rhs, sol = scratch
    n_presc = gamma.size
    i_v = layout(int(p[P_N]))[3]
    tb0 = int(p[P_TETHER0])
    k = n_hub
    while k < n_presc:
        col = col_of[k]
        end = _rows_end(col_of, k, n_presc)
        nk = end - k
        _collector_block(jc_all, k, nk, p[tb0 + TS * col + T_MASS], s_blk)
        if not _cholesky(s_blk, nk, low):
            return 1 + k
        for col6 in range(7):
            for r in range(nk):
                if col6 < 6:
                    rhs[r] = jh_all[k + r, col6]
                else:
                    acc = gamma[k + r]
                    for j in range(3):
                        acc -= jc_all[k + r, j] * xdot[i_v + 3 * col + j]
                    rhs[r] = acc
            _chol_solve(low, rhs, nk, y, sol)
            for a6 in range(6):
                acc = 0.0
                for r in range(nk):
                    acc += jh_all[k + r, a6] * sol[r]
                if col6 < 6:
                    big_k[a6, col6] += acc
                else:
                    g[a6] += acc
        k = end
    return 0


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _solve_hub(rows, n_hub, big_k, g, hub_acc, lam, scratch):
    """The hub: K a_h = g + J_hh^T lambda_h, J_hh a_h = gamma_h (bordered, n_hub <= 3), into
    hub_acc and lam[:n_hub]. False when K or the hub rows are dependent."""
    _, jh_all, gamma, _ = rows
    _, low, y, rhs, sol = scratch
    low_k = np.zeros((6, 6))
    if not _cholesky(big_k, 6, low_k):
        return False
    k_inv_g = np.zeros(6)
    _chol_solve(low_k, g, 6, y, k_inv_g)
    for j in range(6):
        hub_acc[j] = k_inv_g[j]
    if n_hub == 0:
        return True
    k_inv_jt = np.zeros((6, 6))  # columns: K^-1 J_hh^T
    col_vec = np.zeros(6)
    out = np.zeros(6)
    for r in range(n_hub):
        for j in range(6):
            col_vec[j] = jh_all[r, j]
        _chol_solve(low_k, col_vec, 6, y, out)
        for j in range(6):
            k_inv_jt[j, r] = out[j]
    schur = np.zeros((6, 6))
    for r in range(n_hub):
        acc = gamma[r]
        for j in range(6):
            acc -= jh_all[r, j] * k_inv_g[j]
        rhs[r] = acc
        for s in range(n_hub):
            acc = 0.0
            for j in range(6):
                acc += jh_all[r, j] * k_inv_jt[j, s]
            schur[r, s] = acc
    if not _cholesky(schur, n_hub, low):
        return False
    _chol_solve(low, rhs, n_hub, y, sol)
    for r in range(n_hub):
        lam[r] = sol[r]
        for j in range(6):
            hub_acc[j] += k_inv_jt[j, r] * sol[r]
    return True


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _back_substitute(p, rows, n_hub, hub_acc, xdot, lam, scratch):
    """lambda_i = S_i^-1 (b_i - J_h a_h), a_i = a_free_i + J_c^T lambda_i / m_i per collector."""
    jc_all, jh_all, gamma, col_of = rows
    s_blk, low, y, rhs, sol = scratch
    n_presc = gamma.size
    i_v = layout(int(p[P_N]))[3]
    tb0 = int(p[P_TETHER0])
    k = n_hub
    while k < n_presc:
        col = col_of[k]
        end = _rows_end(col_of, k, n_presc)
        nk = end - k
        mass = p[tb0 + TS * col + T_MASS]
        _collector_block(jc_all, k, nk, mass, s_blk)
        _cholesky(s_blk, nk, low)
        for r in range(nk):
            acc = gamma[k + r]
            for j in range(3):
                acc -= jc_all[k + r, j] * xdot[i_v + 3 * col + j]
            for j in range(6):
                acc -= jh_all[k + r, j] * hub_acc[j]
            rhs[r] = acc
        _chol_solve(low, rhs, nk, y, sol)
        for r in range(nk):
            lam[k + r] = sol[r]
        for j in range(3):
            acc = 0.0
            for r in range(nk):
                acc += jc_all[k + r, j] * sol[r]
            xdot[i_v + 3 * col + j] += acc / mass
        k = end


@numba.njit(cache=True, fastmath=FASTMATH)
def rhs_kernel(t, x, u, p, xdot):
    """x_dot of the multitether model (in place). Dependent constraints make x_dot nan, which
    the integrator reports; the model refuses such prescriptions before any run."""
    lam = np.empty(max(int(p[P_N_PRESC]), 1))
    status = dynamics(t, x, u, p, xdot, lam)
    if status != 0:
        for j in range(xdot.size):
            xdot[j] = math.nan


@numba.njit(cache=True)
def rotation_vector(x):
    """Rotation vector (rad, inertial = hub axes at the rotation) of the quaternion x[3:7]."""
    w, a, b, d = x[3], x[4], x[5], x[6]
    norm = math.sqrt(w * w + a * a + b * b + d * d)
    w, a, b, d = w / norm, a / norm, b / norm, d / norm
    if w < 0.0:  # the same rotation, angle in [0, pi]
        w, a, b, d = -w, -a, -b, -d
    s = math.sqrt(a * a + b * b + d * d)
    if s < 1e-300:
        return 0.0, 0.0, 0.0
    angle = 2.0 * math.atan2(s, w)
    return angle * a / s, angle * b / s, angle * d / s


@numba.njit(cache=True)
def observe_kernel(x, p, q, q_dot):
    """q = (R0, hub rotation vector, p_i), q_dot = (v0, omega [hub axes], v_i); returns the
    orbit rate: 0 (the model is not in orbit, docs/multitether.md)."""
    n = int(p[P_N])
    i_p, i_v0, i_w, i_v, _, _ = layout(n)
    rx, ry, rz = rotation_vector(x)
    for j in range(3):
        q[j] = x[j]
        q_dot[j] = x[i_v0 + j]
        q_dot[3 + j] = x[i_w + j]
    q[3], q[4], q[5] = rx, ry, rz
    for j in range(3 * n):
        q[6 + j] = x[i_p + j]
        q_dot[6 + j] = x[i_v + j]
    return 0.0
