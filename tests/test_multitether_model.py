"""multitether (rigid hub + N tethered collectors, seed 004) against closed forms: the steady-spin
tension and elastic length, the conservation laws of a free system (also while reeling), the
damper's work, the characteristic equation of small oscillations about steady spin, a spin-up
solvable by hand, slack, the report's eq. 15 mass matrix, and the errors on bad input. Each test
names where its reference number comes from."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from tether_base.errors import ParameterError, ScenarioError
from tether_base.registry import build_model
from tether_sim.core import IntegratorSettings, Plant
from tether_sim.core.integrator import integrate_interval
from tether_sim.models.multitether import dynamics as dyn
from tether_sim.models.multitether import (MultiTether, MultiTetherParams,
                                           elastic_equilibrium_length)

TIGHT = IntegratorSettings(rtol=1e-12, atol=1e-12, max_step_s=5.0)


def run(model, x0, t_end, u=None, samples=1, settings=TIGHT):
    """States at `samples` equal steps up to t_end (the project's Dormand-Prince kernel)."""
    u = np.zeros(len(model.input_names)) if u is None else np.asarray(u, float)
    xs, x, h = [np.asarray(x0, float)], np.asarray(x0, float), 0.01
    dt = t_end / samples
    for k in range(samples):
        x, h, _, status = integrate_interval(model.rhs_kernel, k * dt, (k + 1) * dt, x, u,
                                             model.packed, settings, h)
        assert status == 0
        xs.append(x)
    return np.array(xs)


def rigid(n=4, **kw):
    """Inextensible tethers of prescribed constant length l0."""
    length = kw.pop("unstretched_length_m", 100.0)
    presc = [{"coordinate": f"tether_{i + 1}_length",
              "profile": {"kind": "constant", "value": length}} for i in range(n)]
    return MultiTether(MultiTetherParams(n_tethers=n, tether_law="prescribed_length",
                                         unstretched_length_m=length, prescription=presc, **kw))


def test_steady_spin_rigid_tension_is_m_omega2_a_plus_l():
    # closed form: a collector in uniform circular motion at radius a + L needs the centripetal
    # force m W^2 (a + L), all of it from the tether (radial layout, free symmetric hub)
    model = rigid()
    xs = run(model, model.initial_state(), model.orbit_period_s, samples=4)
    pr = model.params
    i_w = dyn.layout(model.n)[2]
    for x in xs[1:]:
        spin = x[i_w + 2]
        expected = pr.collector_mass_kg * spin**2 * (pr.attachment_radius_m + 100.0)
        tensions = np.array(model.tensions(x, np.zeros(len(model.input_names))))
        assert np.max(np.abs(tensions / expected - 1.0)) < 1e-6
        assert abs(spin / pr.spin_rate_rad_s - 1.0) < 1e-9  # steady: the spin does not change


def test_steady_spin_elastic_length_solves_the_force_balance():
    # closed form: m W^2 (a + L) = EA (L - L0) / L0 (elastic_equilibrium_length); the simulated
    # length and tension stay on it over a spin period
    model = MultiTether()
    pr = model.params
    x0 = model.initial_state()
    xs = run(model, x0, model.orbit_period_s, samples=8)
    i_w = dyn.layout(model.n)[2]
    u = np.zeros(len(model.input_names))
    for x in xs[1:]:
        spin = x[i_w + 2]
        length = elastic_equilibrium_length(pr.collector_mass_kg, spin, pr.attachment_radius_m,
                                            pr.axial_stiffness_N, pr.unstretched_length_m)
        snap = model.snapshot(1, 0.0, x, u)
        assert np.max(np.abs(snap.length / length - 1.0)) < 1e-6
        balance = pr.collector_mass_kg * spin**2 * (pr.attachment_radius_m + snap.length)
        assert np.max(np.abs(snap.tension / balance - 1.0)) < 1e-6
        elastic = pr.axial_stiffness_N * (snap.length - 100.0) / 100.0
        assert np.max(np.abs(snap.tension / elastic - 1.0)) < 1e-6


def asymmetric_model(law="elastic", damping=0.0, prescription=()):
    tethers = [{"attachment_m": [1.5, 0.2, 0.1], "collector_mass_kg": 80.0},
               {"attachment_m": [-0.7, 1.2, -0.2], "collector_mass_kg": 120.0},
               {"attachment_m": [-0.6, -1.3, 0.0], "collector_mass_kg": 95.0,
                "unstretched_length_m": 80.0}]
    return MultiTether(MultiTetherParams(
        n_tethers=3, tethers=tethers, tether_law=law, damping_N_s_m=damping,
        hub_inertia_kg_m2=[[800.0, 12.0, -5.0], [12.0, 900.0, 8.0], [-5.0, 8.0, 1500.0]],
        prescription=list(prescription)))


def test_free_system_conserves_momenta_while_reeling_in():
    # Newton-Euler: with no external load the total linear momentum and the angular momentum
    # about the mass centre are constants, whatever the tethers do (reeling is internal)
    model = asymmetric_model()
    x0 = model.initial_state(tangential_offset_m=2.0, normal_offset_m=1.0, radial_rate_m_s=0.1,
                             hub_velocity_x_m_s=0.3)
    u = np.zeros(len(model.input_names))
    for i in range(3):
        u[model.channel_index(f"tether_{i + 1}_reel_rate_m_s")] = -0.5  # reel in
    xs = run(model, x0, 20.0, u, samples=4)
    l_0, h_0 = model.momenta(x0)
    for x in xs[1:]:
        l_t, h_t = model.momenta(x)
        assert np.linalg.norm(l_t - l_0) <= 1e-10 * np.linalg.norm(l_0)
        assert np.linalg.norm(h_t - h_0) <= 1e-10 * np.linalg.norm(h_0)
    # the reel moved: 10 m of each tether in
    i_l0 = dyn.layout(3)[4]
    assert np.allclose(xs[-1][i_l0:i_l0 + 3] - x0[i_l0:i_l0 + 3], -10.0, rtol=1e-12)


def test_final_spin_after_reel_in_is_the_angular_momentum_prediction():
    # H_z = (I_zz + sum m R^2) W is constant (free symmetric hub, rigid tethers): reeling
    # from L = 100 m to 50 m (a smooth, slow profile: no swing left) spins the system up to
    # W_f = W_0 (I_zz + 4 m (a + 100)^2) / (I_zz + 4 m (a + 50)^2)
    presc = [{"coordinate": f"tether_{i + 1}_length",
              "profile": {"kind": "smoothstep", "start_value": 100.0, "end_value": 50.0,
                          "start_s": 0.0, "end_s": 600.0}} for i in range(4)]
    model = MultiTether(MultiTetherParams(tether_law="prescribed_length", prescription=presc))
    pr = model.params
    x0 = model.initial_state()
    xs = run(model, x0, 600.0, samples=4)
    i_p, _, i_w, i_v, _, _ = dyn.layout(4)
    izz, m, a = model.inertia[2, 2], pr.collector_mass_kg, pr.attachment_radius_m
    predicted = (pr.spin_rate_rad_s * (izz + 4 * m * (a + 100.0) ** 2)
                 / (izz + 4 * m * (a + 50.0) ** 2))
    x = xs[-1]
    # the collectors' mean rate about O and the hub's spin, against the prediction
    pos = x[i_p:i_p + 12].reshape(4, 3)
    vel = x[i_v:i_v + 12].reshape(4, 3)
    collector_rate = np.mean(np.cross(pos, vel)[:, 2] / np.sum(pos[:, :2] ** 2, axis=1))
    l_0, h_0 = model.momenta(x0)
    l_t, h_t = model.momenta(x)
    assert np.linalg.norm(h_t - h_0) <= 1e-10 * np.linalg.norm(h_0)
    # measured 4.5e-6: the tethers still swing by ~5e-7 rad after the reel-in, the spin about
    # the prediction with them
    assert abs(collector_rate / predicted - 1.0) < 1e-5
    assert abs(x[i_w + 2] / predicted - 1.0) < 1e-5
    assert predicted / pr.spin_rate_rad_s > 3.5  # a real spin-up, not a tolerance artefact


def test_elastic_energy_conserved_and_damper_dissipates_its_work():
    # closed form: E = T + V is conserved without damping; with it, E0 - E equals the
    # integral of the damper's power (T - T_elastic)(l_dot - l0_dot) (the damper_work_J state)
    i_work = dyn.layout(3)[5]
    elastic = asymmetric_model()
    x0 = elastic.initial_state(radial_offset_m=0.5, tangential_offset_m=2.0)
    xs = run(elastic, x0, 60.0, samples=6)
    e0 = elastic.energy(x0)[0]
    drift = max(abs(elastic.energy(x)[0] - e0) for x in xs) / e0
    assert drift < 1e-9
    visco = asymmetric_model("viscoelastic", damping=30.0)
    x0 = visco.initial_state(radial_offset_m=0.5, tangential_offset_m=2.0)
    xs = run(visco, x0, 60.0, samples=6)
    e0 = visco.energy(x0)[0]
    work = xs[-1][i_work]
    assert work > 1.0  # J: the damper did work (0.5 m of stretch at EA = 2e4 N)
    for x in xs:
        assert abs((e0 - visco.energy(x)[0]) - x[i_work]) < 1e-9 * e0
        assert x[i_work + 1] == 0.0  # no actuator acted


def test_small_oscillations_match_the_characteristic_equation():
    # Derivation (docs/multitether.md, "Small oscillations"): hub spin held at W about z, a
    # collector at radius a + L on an elastic tether of stiffness k = EA / L0 from A at radius
    # a; in the frame turning with the hub, radial xi and tangential eta obey
    #     xi'' - 2 W eta' + (k/m - W^2) xi = 0,   eta'' + 2 W xi' + W^2 (a/L) eta = 0
    # (the tension's tangential pull T0 eta / L with T0 = m W^2 (a + L)); s = i w gives the
    # characteristic equation
    #     w^4 - (k/m + 3 W^2 + W^2 a/L) w^2 + (k/m - W^2) W^2 a/L = 0,
    # and the out-of-plane swing: the hub's translation is free, so the collectors' common
    # z motion s = zeta - z_hub obeys s'' + (T0 / L)(1/m + N/m_R) s = 0. Not sqrt(k/m).
    spin = 0.05
    params = dict(n_tethers=4, axial_stiffness_N=50.0, unstretched_length_m=10.0,
                  attachment_radius_m=2.0, spin_rate_rad_s=spin,
                  prescription=[{"coordinate": f"hub_spin_{c}",
                                 "profile": {"kind": "constant",
                                             "value": spin if c == "z" else 0.0}}
                                for c in "xyz"])
    model = MultiTether(MultiTetherParams(**params))
    pr = model.params
    m, a = pr.collector_mass_kg, pr.attachment_radius_m
    k = pr.axial_stiffness_N / pr.unstretched_length_m
    length = elastic_equilibrium_length(m, spin, a, pr.axial_stiffness_N, pr.unstretched_length_m)
    b = k / m + 3 * spin**2 + spin**2 * a / length
    c = (k / m - spin**2) * spin**2 * a / length
    roots = np.sqrt(np.array([(b - math.sqrt(b * b - 4 * c)) / 2,
                              (b + math.sqrt(b * b - 4 * c)) / 2]))
    zeta_root = spin * math.sqrt((a + length) / length * (1 + 4 * m / pr.hub_mass_kg))
    x0 = model.initial_state(radial_offset_m=1e-4, normal_offset_m=1e-4)
    dt, n_samples = 1.0, 2400
    xs = run(model, x0, dt * n_samples, samples=n_samples, settings=IntegratorSettings(
        rtol=1e-11, atol=1e-13, max_step_s=1.0))
    t = dt * np.arange(n_samples + 1)
    i_p = dyn.layout(4)[0]
    radial, tangential, normal = [], [], []
    for x in xs:
        c_mat = np.empty((3, 3))
        dyn.rotation_matrix(x, c_mat)
        rel = c_mat.T @ (x[i_p:i_p + 3] - x[0:3])  # collector 1 in hub axes (its line is +x)
        radial.append(rel[0] - (a + length))
        tangential.append(rel[1])
        normal.append(rel[2])

    def fitted(signal, guesses):
        def residual(z):
            model_sig = z[-1] + sum(z[3 * j + 1] * np.cos(z[3 * j] * t)
                                    + z[3 * j + 2] * np.sin(z[3 * j] * t)
                                    for j in range(len(guesses)))
            return model_sig - signal
        z0 = []
        for w in guesses:
            z0 += [w, 0.0, 0.0]
        return np.sort(least_squares(residual, z0 + [0.0], x_scale="jac", xtol=1e-15,
                                     ftol=1e-15, gtol=1e-15).x[0:-1:3])

    def fft_peaks(signal, count):
        spectrum = np.abs(np.fft.rfft((signal - np.mean(signal)) * np.hanning(signal.size)))
        freqs = 2 * np.pi * np.fft.rfftfreq(signal.size, dt)
        peaks = [i for i in range(1, spectrum.size - 1)
                 if spectrum[i] > spectrum[i - 1] and spectrum[i] >= spectrum[i + 1]]
        peaks = sorted(peaks, key=lambda i: -spectrum[i])[:count]
        return sorted(freqs[i] for i in peaks)

    # starting guesses from the simulated spectrum only (not from the roots)
    measured = fitted(np.array(radial), fft_peaks(np.array(radial), 2))
    assert np.allclose(measured, roots, rtol=1e-6), (measured, roots)
    measured_zeta = fitted(np.array(normal), fft_peaks(np.array(normal), 1))
    assert abs(measured_zeta[0] / zeta_root - 1.0) < 1e-6, (measured_zeta, zeta_root)
    # the plain spring frequency is not what the spinning system shows
    assert abs(math.sqrt(k / m) / roots[1] - 1.0) > 1e-3


def test_spin_up_constraint_torque_and_tether_forces_by_hand():
    # hand solution: hub spin W = alpha t prescribed, each collector held rigidly (a
    # prescribed tether length and distance from O, attachment off its line). All bodies turn
    # rigidly, so H_z = (I_zz + sum m R^2) W and the torque the spin actuator supplies is
    # (I_zz + sum m R^2) alpha (the radial actuators act between O and P_i: no torque about O).
    # Per collector m (alpha z x r - W^2 r) = -T e + F_r u: the tether carries the tangential
    # part, T = m alpha R / (-e . t_hat), the radial actuator the rest.
    alpha, n, radius = 1e-3, 4, 50.0
    tethers, presc = [], [{"coordinate": "hub_spin_z",
                           "profile": {"kind": "polynomial", "coefficients": [0.0, alpha]}}]
    positions = []
    for i in range(n):
        line = 2 * math.pi * i / n
        attach = 2.0 * np.array([math.cos(line + 0.5), math.sin(line + 0.5), 0.0])
        pos = radius * np.array([math.cos(line), math.sin(line), 0.0])
        positions.append(pos)
        length = float(np.linalg.norm(pos - attach))
        tethers.append({"attachment_m": attach.tolist(), "unstretched_length_m": length})
        presc += [{"coordinate": f"tether_{i + 1}_length",
                   "profile": {"kind": "constant", "value": length}},
                  {"coordinate": f"collector_{i + 1}_radius",
                   "profile": {"kind": "constant", "value": radius}}]
    model = MultiTether(MultiTetherParams(n_tethers=n, tethers=tethers,
                                          tether_law="prescribed_length", prescription=presc))
    i_p, i_v0, i_w, i_v, _, _ = dyn.layout(n)
    x0 = model.initial_state()  # both prescriptions met: the collectors trail their A_i
    for i, pos in enumerate(positions):
        assert np.allclose(x0[i_p + 3 * i:i_p + 3 * i + 3], pos, atol=1e-9)
    assert np.all(x0[i_v0:i_v + 3 * n] == 0.0)  # at rest
    m, izz = model.params.collector_mass_kg, model.inertia[2, 2]
    torque = (izz + n * m * radius**2) * alpha
    u = np.zeros(len(model.input_names))
    xs = run(model, x0, 100.0, samples=4)
    for k, x in enumerate(xs):
        t = 25.0 * k
        snap = model.snapshot(k, t, x, u)
        out = dict(zip(snap.output_names, snap.outputs))
        assert abs(out["constraint_hub_spin_z_N_m"] / torque - 1.0) < 1e-9
        w = alpha * t
        for i in range(n):
            c_mat = np.empty((3, 3))
            dyn.rotation_matrix(x, c_mat)
            r_vec = x[i_p + 3 * i:i_p + 3 * i + 3] - x[0:3]
            u_hat = r_vec / np.linalg.norm(r_vec)
            t_hat = np.cross([0.0, 0.0, 1.0], u_hat)
            e = r_vec - c_mat @ np.array(model.tethers[i].attachment_m)
            e /= np.linalg.norm(e)
            tension = m * alpha * radius / (-e @ t_hat)
            radial_force = -m * w**2 * radius + tension * (e @ u_hat)
            assert abs(out[f"constraint_tether_{i + 1}_length_N"] / tension - 1.0) < 1e-9
            radius_force = out[f"constraint_collector_{i + 1}_radius_N"]
            assert abs(radius_force - radial_force) < 1e-9 * tension
            # the prescribed coordinates held to the integrator's tolerance
            assert abs(out[f"prescription_residual_tether_{i + 1}_length_m"]) < 1e-9
            assert abs(out[f"prescription_residual_collector_{i + 1}_radius_m"]) < 1e-9
        assert abs(out["prescription_residual_hub_spin_z_rad_s"]) < 1e-12
        # the actuators' work is the kinetic energy gained (rigid turning: no elastic energy)
        gained = snap.energy - model.energy(x0)[0]
        assert abs(gained - out["actuator_work_J"]) < 1e-8 * max(snap.energy, 1.0)


def test_baumgarte_drift_decays_as_its_closed_form():
    # the stabilised constraint obeys c'' + 2 b c' + b^2 c = 0 exactly (it is imposed at every
    # instant), so a collector put 1 mm off its prescribed length with c'(0) = 0 returns as
    # c(t) = c0 (1 + b t) exp(-b t); the integrator adds only its own tolerance
    model = rigid()
    b = model.params.constraint_stabilisation_rate_1_s
    x0 = model.initial_state()
    i_p = dyn.layout(4)[0]
    c0 = 1e-3
    x0[i_p:i_p + 3] += c0 * x0[i_p:i_p + 3] / np.linalg.norm(x0[i_p:i_p + 3])  # radially out
    u = np.zeros(len(model.input_names))
    times = np.linspace(0.0, 30.0, 7)
    xs = run(model, x0, 30.0, samples=6)
    for t, x in zip(times, xs):
        residual = model.tether_lengths(x)[0][0] - 100.0
        # within 1e-11 (8.5e-14 measured)
        assert abs(residual - c0 * (1 + b * t) * math.exp(-b * t)) < 1e-11, (t, residual)
        assert abs(model.tether_lengths(x)[0][1] - 100.0) < 1e-9  # the others stay on it
    assert model.tensions(xs[-1], u)[0] > 0

def test_constrained_solver_equals_the_dense_kkt_solve():
    # the O(N) elimination against a dense [M J^T; J 0] solve of the same step (mixed
    # prescriptions: a spin, tether lengths, a radius; an off-axis inertia; arbitrary state)
    presc = [{"coordinate": "hub_spin_x",
              "profile": {"kind": "sinusoid", "offset": 0.01, "amplitude": 0.02,
                          "angular_frequency_rad_s": 0.3}},
             {"coordinate": "tether_1_length", "profile": {"kind": "constant", "value": 100.0}},
             {"coordinate": "tether_2_length", "profile": {"kind": "constant", "value": 100.0}},
             {"coordinate": "collector_3_radius", "profile": {"kind": "constant", "value": 90.0}}]
    tethers = [{"law": "prescribed_length"}, {"law": "prescribed_length"}, {}]
    model = MultiTether(MultiTetherParams(
        n_tethers=3, tethers=tethers, prescription=presc,
        hub_inertia_kg_m2=[[800.0, 12.0, -5.0], [12.0, 900.0, 8.0], [-5.0, 8.0, 1500.0]]))
    rng = np.random.default_rng(4)
    x = model.initial_state() + rng.normal(0, 0.05, len(model.state_names))
    u = rng.normal(0, 1.0, len(model.input_names))
    u[model.channel_index("tether_3_reel_rate_m_s")] = 0.0
    xdot, lam = model.constraint_solution(1.3, x, u)
    free = MultiTether(MultiTetherParams(n_tethers=3, tethers=[{}, {}, {}],
                                         hub_inertia_kg_m2=model.params.hub_inertia_kg_m2))
    i_p, i_v0, i_w, i_v, _, _ = dyn.layout(3)
    # the unconstrained accelerations with the same tension of tether 3 (law) and none on 1, 2
    x_free = x.copy()
    x_free[dyn.layout(3)[4]:dyn.layout(3)[4] + 2] = 1e9  # tethers 1, 2 slack in the free model
    u_free = np.zeros(len(free.input_names))
    u_free[:15] = u[:15]
    f_acc = free.rhs(1.3, x_free, u_free)
    mass = model.mass_matrix_diagonal()
    force = mass @ np.concatenate((f_acc[i_v0:i_v0 + 3], f_acc[i_w:i_w + 3], f_acc[i_v:i_v + 9]))
    jac = model.jacobian(1.3, x, model.packed)
    # gamma: J a for the constrained accelerations the solver found must equal gamma; the dense
    # KKT with that gamma gives the same lambda
    acc = np.concatenate((xdot[i_v0:i_v0 + 3], xdot[i_w:i_w + 3], xdot[i_v:i_v + 9]))
    gamma = jac @ acc
    size = mass.shape[0]
    kkt = np.zeros((size + 4, size + 4))
    kkt[:size, :size] = mass
    kkt[:size, size:] = -jac.T
    kkt[size:, :size] = jac
    sol = np.linalg.solve(kkt, np.concatenate((force, gamma)))
    assert np.allclose(sol[:size], acc, rtol=1e-10, atol=1e-12)
    assert np.allclose(sol[size:], lam, rtol=1e-10, atol=1e-12)
    # and the gamma is the one the constraint rows give (d_ddot = l_ddot - Baumgarte terms)
    c_mat, geo = np.empty((3, 3)), np.empty(dyn.N_GEO)
    dyn.rotation_matrix(x, c_mat)
    jc, jh = np.empty(3), np.empty(6)
    expected = [dyn.constraint_row(1.3, x, model.packed, c_mat, k, geo, jc, jh)[0]
                for k in range(4)]
    assert np.allclose(gamma, expected, rtol=1e-10, atol=1e-12)


def test_generalized_mass_matrix_of_eq_15():
    # report eq. 15 and its partitions: M11 = m_t 1, M12 = -m_t r_c^x, M22 = I_R + sum J_i,
    # M33 block diagonal m_i diag(1, l^2 cos^2 phi, l^2); collectors couple only through the
    # hub (arrowhead); symmetric, positive definite for l > 0, cos phi != 0
    model = asymmetric_model()
    rng = np.random.default_rng(7)
    x = model.initial_state(tangential_offset_m=3.0, normal_offset_m=-4.0)
    x[3:7] += rng.normal(0, 0.3, 4)  # an arbitrary (unnormalised) attitude
    mm = model.generalized_mass_matrix(x)
    assert np.allclose(mm, mm.T, rtol=0, atol=1e-9 * np.abs(mm).max())
    assert np.linalg.eigvalsh(mm)[0] > 0
    n = 3
    masses = model.collector_masses_kg
    m_t = model.params.hub_mass_kg + masses.sum()
    assert np.allclose(mm[:3, :3], m_t * np.eye(3))
    c_mat, geo = np.empty((3, 3)), np.empty(dyn.N_GEO)
    dyn.rotation_matrix(x, c_mat)
    arms = []
    for i in range(n):
        dyn.tether_geometry(x, model.packed, c_mat, i, geo)
        arms.append(np.array(model.tethers[i].attachment_m) + c_mat.T @ (geo[3] * geo[0:3]))
    arms = np.array(arms)
    r_c = masses @ arms / m_t
    skew = np.array([[0, -r_c[2], r_c[1]], [r_c[2], 0, -r_c[0]], [-r_c[1], r_c[0], 0]])
    assert np.allclose(mm[:3, 3:6], -m_t * skew, atol=1e-9 * m_t)
    j_sum = sum(mi * (arm @ arm * np.eye(3) - np.outer(arm, arm)) for mi, arm in zip(masses, arms))
    assert np.allclose(mm[3:6, 3:6], model.inertia + j_sum, rtol=1e-12)
    angles = model.tether_angles(x)
    for i in range(n):
        for j in range(n):
            block = mm[6 + 3 * i:9 + 3 * i, 6 + 3 * j:9 + 3 * j]
            if i != j:
                assert np.all(block == 0.0)
            else:
                dyn.tether_geometry(x, model.packed, c_mat, i, geo)
                diag = masses[i] * np.array([1.0, geo[3] ** 2 * math.cos(angles[i, 1]) ** 2,
                                             geo[3] ** 2])
                assert np.allclose(block, np.diag(diag), rtol=1e-12, atol=1e-9 * diag.max())


def test_slack_tether_carries_no_tension_and_is_reported():
    # a tether longer than the separation (l0 > d) pulls with 0 N (eqs. 17-18: T = 0 for l <= l0)
    model = MultiTether()
    u = np.zeros(len(model.input_names))
    x = model.initial_state(slack_m=1.0)
    snap = model.snapshot(0, 0.0, x, u)
    assert np.all(snap.tension == 0.0)
    assert snap.output("slack_tethers") == 4.0
    assert model.slack_margin(x, u) < 0
    # and a run that pays out faster than the collectors fly out reports the slack event
    taut = model.initial_state()
    plant = Plant(model, taut, 2.0, TIGHT)
    u[model.channel_index("tether_1_reel_rate_m_s")] = 1.0
    kinds = [ev.kind for _ in range(3) for ev in plant.advance(u)]
    assert "slack" in kinds
    assert model.tensions(plant.x, u)[0] == 0.0 and model.tensions(plant.x, u)[1] > 0.0


@pytest.mark.parametrize("params, match", [
    (dict(n_tethers=0), "n_tethers"),
    (dict(hub_inertia_kg_m2=[[800, 0, 0], [0, -1, 0], [0, 0, 900]]), "positive definite"),
    (dict(hub_inertia_kg_m2=[[800, 1, 0], [0, 800, 0], [0, 0, 900]]), "symmetric"),
    (dict(hub_inertia_kg_m2=[100, 100, 900]), "triangle inequality"),
    (dict(n_tethers=2, tethers=[{"attachment_m": [30.0, 0, 0]}, {}]), r"tethers\[0\].attachment_m"),
    (dict(attachment_radius_m=5.0), "attachment_radius_m"),
    (dict(n_tethers=2, tethers=[{"attachment_m": [0, 0, 0]}, {}]), "0 < |a|"),
    (dict(prescription=[{"coordinate": "tether_9_length",
                         "profile": {"kind": "constant", "value": 1}}]),
     "tether_<i>_length"),
    (dict(prescription=[{"coordinate": "tether_1_length",
                         "profile": {"kind": "constant", "value": 1}}]),
     "law prescribed_length"),
])
def test_bad_parameters_are_refused_by_name(params, match):
    with pytest.raises(ParameterError, match=match):
        MultiTether(MultiTetherParams(**params))


def test_over_constraining_prescription_names_the_coordinates():
    # radial layout: the tether's length and the collector's distance from O are the same
    # constraint shifted by a (d = r - a along the line): rank 1 for two prescriptions
    presc = [{"coordinate": "tether_2_length", "profile": {"kind": "constant", "value": 100.0}},
             {"coordinate": "collector_2_radius", "profile": {"kind": "constant", "value": 102.0}}]
    tethers = [{}, {"law": "prescribed_length"}, {}, {}]
    with pytest.raises(ScenarioError,
                       match=r"tether_2_length.*collector_2_radius.*over-constrained"):
        MultiTether(MultiTetherParams(tethers=tethers, prescription=presc))
    with pytest.raises(ParameterError, match="given twice"):
        MultiTether(MultiTetherParams(prescription=[
            {"coordinate": "hub_spin_z", "profile": {"kind": "constant", "value": 0.05}}] * 2))


def test_registry_builds_it_and_the_protocol_members():
    model = build_model("multitether", {})
    x = model.initial_state()
    u = np.zeros(len(model.input_names))
    q, q_dot, rate = model.observe(x)
    assert rate == 0.0  # not in orbit
    assert len(q) == len(model.coordinate_names) == len(q_dot)
    assert model.orbit_period_s == pytest.approx(2 * math.pi / 0.05)
    assert model.output_names[0] == "orbit_rate_rad_s"
    # the state a controller rebuilds from an observation is the state
    snap = model.snapshot(0, 0.0, x, u)
    rebuilt = model.state_from(snap.q, snap.q_dot, snap.output_names, snap.outputs)
    assert np.allclose(rebuilt[:-2], x[:-2], atol=1e-12)
    low, high = model.input_limits()
    assert low.size == high.size == len(model.input_names)


SCENARIOS = sorted(Path("config/scenarios").glob("multitether_*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_multitether_scenario_meets_expectations(path, tmp_path):
    # each expect block names its source (closed forms, conservation laws, measured bounds)
    from tether_sim.analysis import RunData, check_expectations, compute_metrics
    from tether_sim.analysis.plots import write_figures
    from tether_sim.inprocess import run_inprocess
    from tether_base.scenario import load_scenario

    scenario = load_scenario(path)
    data = RunData.from_record(run_inprocess(scenario), scenario.source_yaml)
    rows = check_expectations(compute_metrics(data, scenario), scenario.expect)
    assert rows and all(r["ok"] for r in rows), rows
    figures = write_figures(data, tmp_path, scenario, scenario.name)
    assert {f.stem.rsplit("_", 1)[-1] for f in figures} >= {"configuration", "histories"}
