"""platform3d (space platform with a tethered subsatellite, engineering note in seed 002) against
the note's equilibrium (numerical example, eqs. 10-11), its linearized matrices A_in, B_in, A_out,
B_out (eqs. 5-9 as read in docs/platform3d.md), its controllability and observability statements
(sections "Application of the Linear Quadratic Regulator" and "Concluding Remarks"), an
independent Newton-Euler form of the same mechanics, and the model's own integral of motion.
The sympy generator is not run here (about 20 s); its hash is checked instead."""

import hashlib
import math
import pathlib

import numpy as np
import pytest

from tether_base.errors import ParameterError
from tether_base.registry import build_model, load_path, model_plug
from tether_sim.core import IntegratorSettings, Plant
from tether_sim.models.platform3d import generated as gen
from tether_sim.models.platform3d import (
    Platform3D, Platform3DParams, first_order_equilibrium, in_plane_equilibrium_closed_form,
    stationkeeping_equilibrium)
from tether_sim.models.platform3d.linear import (
    OUTPUT_SETS, analysis_report, controllability_matrix, linearize_at_equilibrium,
    nondimensional, note_matrices, observability_matrix, pbh_margin, rank, subsystems)

SCENARIO = (pathlib.Path(__file__).resolve().parents[1]
            / "config/scenarios/platform_transient_uncontrolled.yaml")
# the note's initial conditions of Figs. 4-5: every variational state 0.05 in the note's units
# (eps = 0.05 -> l = 105 m, eps' = 0.05 -> 5.5e-3 m/s, 0.05 omega = 5.5e-5 rad/s)
NOTE_INITIAL = dict(delta_length_m=5.0, length_rate_m_s=5.5e-3, delta_theta_rad=0.05,
                    delta_alpha_rad=0.05, delta_phi_rad=0.05, delta_psi_rad=0.05,
                    delta_gamma_rad=0.05, theta_dot_rad_s=5.5e-5, alpha_dot_rad_s=5.5e-5,
                    phi_dot_rad_s=5.5e-5, psi_dot_rad_s=5.5e-5, gamma_dot_rad_s=5.5e-5)
U0 = np.zeros(4)
# inertias with every lambda-dependence of the note's matrices alive (the example has
# lambda1 = 1, lambda2 = 2, where several entries vanish); triangle inequality holds
GENERIC = dict(pitch_inertia_kg_m2=1.3 * 5.33e6, yaw_inertia_kg_m2=1.8 * 5.33e6)


@pytest.fixture(scope="module")
def note():
    return Platform3D()  # the note's numerical example (Platform3DParams defaults)


def linear(model):
    a, b, _ = linearize_at_equilibrium(model)
    return subsystems(*nondimensional(model.params, a, b))


def test_generated_code_is_up_to_date():
    src = pathlib.Path(gen.__file__).with_name("derivation.py").read_bytes()
    assert hashlib.sha256(src).hexdigest() == gen.GENERATOR_SHA256, (
        "rerun: python -m tether_sim.models.platform3d.derivation")


# ---- equilibrium ----------------------------------------------------------------------------
def test_equilibrium_of_the_note_example(note):
    # note, "Application of the LQR", numerical example: "-alpha_eq = theta_eq = -0.0372 rad"
    eq = note.equilibrium
    assert eq.iterations > 1  # Newton did the work: it starts at the nominal orientation
    assert eq.residual < 1e-13
    assert eq.alpha_rad == pytest.approx(-eq.theta_rad, abs=1e-15)
    # printed to 3 figures: one unit of the last digit (the nonlinear root is 8.6e-6 beyond the
    # first-order eq. 10 value the note rounds, docs/platform3d.md "Equilibrium")
    assert eq.theta_rad == pytest.approx(-0.0372, abs=1e-4)
    assert eq.theta_rad == pytest.approx(-0.0372525635, abs=1e-10)  # measured here
    # eq. 11: phi_eq = psi_eq = gamma_eq = 0 (h2 = 0)
    assert (eq.phi_rad, eq.psi_rad, eq.gamma_rad) == (0.0, 0.0, 0.0)
    assert eq.length_m == 100.0


def test_equilibrium_against_eq_10_and_the_closed_form(note):
    theta, alpha, tension = in_plane_equilibrium_closed_form(note.params)
    eq = note.equilibrium
    assert eq.theta_rad == pytest.approx(theta, abs=1e-13)
    assert eq.tension_N == pytest.approx(tension, rel=1e-12)
    # note eq. 10 (OCR "(I_E - I_C - h1^2 m)" read as I_xi - I_zeta - h1^2 m): first order,
    # so it is sin(theta_eq); it rounds to the printed 0.0372
    theta10, alpha10 = first_order_equilibrium(note.params)
    assert alpha10 == -theta10 == pytest.approx(0.0372, abs=5e-5)
    assert theta10 == pytest.approx(math.sin(eq.theta_rad), abs=1e-15)
    assert eq.theta_rad - theta10 == pytest.approx(theta10**3 / 6, rel=1e-3)
    # the other reading, I_E - I_C = I_zeta - I_xi, gives alpha_eq = -0.0378: the wrong sign
    # and magnitude for the printed -alpha_eq = theta_eq = -0.0372
    p = note.params
    other = (p.subsatellite_mass_kg * p.reference_length_m * p.attachment_offset_roll_m
             / (p.yaw_inertia_kg_m2 - p.roll_inertia_kg_m2 - p.attachment_offset_roll_m**2
                * p.subsatellite_mass_kg))
    assert other == pytest.approx(-0.0378, abs=5e-5)


def test_equilibrium_at_a_given_tension(note):
    eq = note.equilibrium
    same = stationkeeping_equilibrium(note.params, tension_N=eq.tension_N)
    assert same.length_m == pytest.approx(100.0, rel=1e-12)
    assert same.theta_rad == pytest.approx(eq.theta_rad, abs=1e-12)
    longer = stationkeeping_equilibrium(note.params, tension_N=2 * eq.tension_N)
    theta, _, tension = in_plane_equilibrium_closed_form(note.params, longer.length_m)
    assert longer.length_m > 190.0
    assert tension == pytest.approx(2 * eq.tension_N, rel=1e-10)
    assert longer.theta_rad == pytest.approx(theta, abs=1e-12)
    with pytest.raises(ParameterError, match="tension_N"):
        stationkeeping_equilibrium(note.params, tension_N=-1.0)


def test_pitch_offset_couples_the_subsystems():
    # note, after eq. 11: "for the general case of attachment offset (h1 != 0, h2 != 0), the
    # linearized system in-plane and out-of-plane degrees of freedom remain coupled"
    model = Platform3D(Platform3DParams(attachment_offset_pitch_m=-10.0, **GENERIC))
    eq = model.equilibrium
    assert np.abs(model.rhs(0.0, eq.state, U0)[6:]).max() < 1e-18
    assert min(abs(eq.phi_rad), abs(eq.psi_rad), abs(eq.gamma_rad)) > 1e-3
    assert linear(model).coupling > 1e-3
    # with I_xi = I_eta the platform's yaw has no gravity-gradient stiffness: the equilibrium
    # found yaws the platform until the offset lies in the orbit plane (tan psi = -h2/h1 up to
    # the tilt), the h1-only case turned; docs/platform3d.md
    square = Platform3D(Platform3DParams(attachment_offset_pitch_m=-10.0)).equilibrium
    assert square.psi_rad == pytest.approx(-math.atan(10.0 / 20.0), abs=1e-9)
    assert abs(square.phi_rad) < 1e-12


def test_no_pitch_offset_decouples_the_subsystems(note):
    # concluding remarks: out-of-plane and in-plane equations "decouple ... when the attachment
    # point is offset only along the platform roll axis"
    assert linear(note).coupling < 1e-12


# ---- the equations against an independent Newton-Euler form ---------------------------------
def _omega_body(q, qd, w):
    """Note eq. 2: platform inertial angular velocity in body axes."""
    _, _, _, ph, ps, _ = q
    big_w = qd[1] + w
    return np.array([qd[3] * math.cos(ps) + big_w * math.cos(ph) * math.sin(ps),
                     -qd[3] * math.sin(ps) + big_w * math.cos(ph) * math.cos(ps),
                     qd[4] - big_w * math.sin(ph)])


def _e_r_body(q):
    """Note eq. 1, the R_o terms: the local vertical in body axes."""
    _, th, _, ph, ps, _ = q
    return np.array([math.cos(th) * math.sin(ph) * math.sin(ps) - math.sin(th) * math.cos(ps),
                     math.cos(th) * math.sin(ph) * math.cos(ps) + math.sin(th) * math.sin(ps),
                     math.cos(th) * math.cos(ph)])


def _tether_unit(q):
    _, _, al, _, _, ga = q
    return np.array([math.sin(al) * math.cos(ga), math.sin(ga), math.cos(al) * math.cos(ga)])


def _tether_velocity(q, qd):
    """d/dt of l * tether unit vector, body-axis components (note eq. 1 differentiated)."""
    l, _, al, _, _, ga = q
    ld, ald, gad = qd[0], qd[2], qd[5]
    sa, ca, sg, cg = math.sin(al), math.cos(al), math.sin(ga), math.cos(ga)
    return (ld * _tether_unit(q)
            + l * ald * np.array([ca * cg, 0.0, -sa * cg])
            + l * gad * np.array([-sa * sg, cg, -ca * sg]))


@pytest.mark.parametrize("overrides", [{}, {"attachment_offset_pitch_m": 7.0, **GENERIC},
                                       {"orbit_reference": "system_cm", "platform_mass_kg": 300.0}])
def test_accelerations_satisfy_newton_euler(overrides):
    """Lagrange's equations of the generated code against Newton and Euler written directly:
        platform:     I dOmega/dt + Omega x I Omega = 3 omega^2 e_r x I e_r + h x T e + tau
        subsatellite: m a_rel = m omega^2 (3 (e_r.d) e_r - d) - T e
    (a_rel the inertial acceleration relative to the orbiting point; m the model's dynamic mass),
    at random states and inputs with large angles."""
    model = Platform3D(Platform3DParams(**overrides))
    pr = model.params
    w, m = pr.orbit_rate_rad_s, pr.dynamic_mass_kg
    inertia = np.diag([pr.roll_inertia_kg_m2, pr.pitch_inertia_kg_m2, pr.yaw_inertia_kg_m2])
    h = np.array([pr.attachment_offset_roll_m, pr.attachment_offset_pitch_m, 0.0])
    rng = np.random.default_rng(10)
    for _ in range(5):
        q = np.concatenate(([rng.uniform(50, 300)], rng.uniform(-0.9, 0.9, 5)))
        qd = np.concatenate(([rng.uniform(-0.5, 0.5)], rng.uniform(-3, 3, 5) * w))
        u = np.array([rng.uniform(0.0, 0.2), *rng.uniform(-5, 5, 3)])
        x = np.concatenate((q, qd))
        qdd = model.rhs(0.0, x, u)[6:]
        tension = model.tensions(x, u)[0]
        tau = np.array([u[2], u[1], u[3]])  # (roll, pitch, yaw) about (xi, eta, zeta)
        dt = 0.05  # s: centred differences along the trajectory, error (dt omega)^2 ~ 3e-9

        def along(sign):
            qs = q + sign * qd * dt + 0.5 * qdd * dt**2
            qds = qd + sign * qdd * dt
            om = _omega_body(qs, qds, w)
            d = h + qs[0] * _tether_unit(qs)
            # body-axis components of the inertial velocity relative to the orbiting point
            return om, _tether_velocity(qs, qds) + np.cross(om, d)

        (om_p, v_p), (om_m, v_m) = along(+1), along(-1)
        om = _omega_body(q, qd, w)
        om_dot = (om_p - om_m) / (2 * dt)
        accel = (v_p - v_m) / (2 * dt) + np.cross(om, (v_p + v_m) / 2)
        e_r, e_t = _e_r_body(q), _tether_unit(q)
        d = h + q[0] * e_t
        euler = (inertia @ om_dot + np.cross(om, inertia @ om)
                 - 3 * w**2 * np.cross(e_r, inertia @ e_r) - np.cross(h, tension * e_t) - tau)
        newton = m * accel - m * w**2 * (3 * e_r.dot(d) * e_r - d) + tension * e_t
        torque_scale = np.abs(inertia @ om_dot).max() + 3 * w**2 * inertia.max() + np.abs(tau).max()
        force_scale = m * np.abs(accel).max() + m * w**2 * np.abs(d).max() + tension
        assert np.abs(euler).max() < 1e-6 * torque_scale
        assert np.abs(newton).max() < 1e-6 * force_scale


# ---- linearization against the note's matrices ----------------------------------------------
def test_b_matrices_match_the_note(note):
    # note eqs. 6 and 9, entries to first order in the equilibrium angles
    sub, printed = linear(note), note_matrices(note.params)
    theta_eq = abs(note.equilibrium.theta_rad)
    assert np.abs(sub.b_in - printed["b_in"]).max() < 0.25 * theta_eq
    assert np.abs(sub.b_out - printed["b_out"]).max() < 0.6 * theta_eq
    # a small offset makes the equilibrium angles small: B_in then agrees to second order,
    # B_out to first (its one difference, -alpha_eq / lambda2 in gamma'' per yaw torque, is the
    # same tilted yaw axis as in A_out)
    small = Platform3D(Platform3DParams(attachment_offset_roll_m=-0.02))
    sub, printed = linear(small), note_matrices(small.params)
    assert np.abs(sub.b_in - printed["b_in"]).max() < 1e-6
    diff = sub.b_out - printed["b_out"]
    assert diff[5, 1] == pytest.approx(-small.equilibrium.alpha_rad / 2.0, rel=1e-3)
    diff[5, 1] = 0.0
    assert np.abs(diff).max() < 1e-6


@pytest.mark.parametrize("inertias", [{}, GENERIC])
def test_in_plane_matrix_matches_the_note_to_first_order(inertias):
    # note eq. 5 (A_in): our linearization differs from it only in second order of the
    # equilibrium angle (|A - A_note| / |theta_eq| -> 0 as the offset h1, and so theta_eq, -> 0)
    ratios = []
    for h1 in (-20.0, -2.0, -0.2):
        model = Platform3D(Platform3DParams(attachment_offset_roll_m=h1, **inertias))
        diff = np.abs(linear(model).a_in - note_matrices(model.params)["a_in"]).max()
        ratios.append(diff / abs(model.equilibrium.theta_rad))
    assert ratios[0] < 1.5
    assert ratios[1] < 0.12 * ratios[0] and ratios[2] < 0.12 * ratios[1]  # linear in theta_eq


@pytest.mark.parametrize("inertias", [{}, GENERIC])
def test_out_of_plane_matrix_matches_the_note_to_first_order(inertias):
    # note eq. 8 (A_out, last row's two-line cells reconstructed): the differences are first order
    # in the equilibrium angle, |A - A_note| <= c |theta_eq| with c fixed as theta_eq -> 0
    ratios = []
    for h1 in (-20.0, -2.0, -0.2):
        model = Platform3D(Platform3DParams(attachment_offset_roll_m=h1, **inertias))
        diff = np.abs(linear(model).a_out - note_matrices(model.params)["a_out"]).max()
        ratios.append(diff / abs(model.equilibrium.theta_rad))
    assert max(ratios) < 4.5
    assert ratios[2] == pytest.approx(ratios[1], rel=0.01)  # converged: a first-order term


def test_largest_out_of_plane_difference_is_the_tilted_yaw_axis(note):
    # the note's gamma'' psi entry beta1 [3A - 1 + (lambda1 - 1)/lambda2] lacks -4 alpha_eq:
    # yawing the platform about its axis, tilted by theta_eq, swings the tether (at alpha_eq to
    # that axis) out of the plane (docs/platform3d.md); nothing else differs by more than |theta_eq|
    sub, printed = linear(note), note_matrices(note.params)
    diff = sub.a_out - printed["a_out"]
    alpha_eq = note.equilibrium.alpha_rad
    assert diff[5, 1] == pytest.approx(-4 * alpha_eq, rel=0.02)
    others = np.abs(diff).copy()
    others[5, 1] = 0.0
    assert others.max() <= abs(alpha_eq) * 1.001


def test_open_loop_eigenvalues(note):
    # units of omega; the note's matrices give +/-sqrt(3) for the pitch divergence (theta'' =
    # 3 (lambda2 - 1)/lambda1 theta); ours, at the tilted equilibrium, within 1e-3 of it
    sub = linear(note)
    real_in = sorted(z.real for z in np.linalg.eigvals(sub.a_in) if z.real > 1e-9)
    assert real_in[-1] == pytest.approx(math.sqrt(3), abs=2e-3)
    printed = note_matrices(note.params)
    for ours, theirs in ((sub.a_in, printed["a_in"]), (sub.a_out, printed["a_out"])):
        e1 = np.sort_complex(np.linalg.eigvals(ours))
        e2 = np.sort_complex(np.linalg.eigvals(theirs))
        assert np.abs(e1 - e2).max() < 0.03


# ---- controllability and observability ------------------------------------------------------
def test_both_subsystems_controllable(note):
    # note, "Application of the LQR": "both the in-plane and out-of-plane subsystems are
    # controllable ... the in-plane subsystem is controllable when the tether tension
    # modulation is the only means of control available"
    sub, printed = linear(note), note_matrices(note.params)
    for a_in, b_in, a_out, b_out in ((sub.a_in, sub.b_in, sub.a_out, sub.b_out),
                                     (printed["a_in"], printed["b_in"], printed["a_out"],
                                      printed["b_out"])):
        assert rank(controllability_matrix(a_in, b_in)) == 6
        assert rank(controllability_matrix(a_in, b_in[:, :1])) == 6  # tension only
        assert rank(controllability_matrix(a_out, b_out)) == 6


def test_no_offset_loses_out_of_plane_control_through_the_platform():
    # concluding remarks: "For the case of no attachment offset, rotation of the platform will not
    # affect the subsatellite out-of-plane swing": the swing mode is out of the torques' reach
    model = Platform3D(Platform3DParams(attachment_offset_roll_m=0.0,
                                        attachment_offset_pitch_m=0.0))
    sub = linear(model)
    assert rank(controllability_matrix(sub.a_out, sub.b_out)) == 4
    assert pbh_margin(sub.a_out, sub.b_out) < 1e-12
    printed = note_matrices(model.params)  # beta1 = 0 in the note's matrices: the same
    assert rank(controllability_matrix(printed["a_out"], printed["b_out"])) == 4
    with_offset = linear(Platform3D())
    assert rank(controllability_matrix(with_offset.a_out, with_offset.b_out)) == 6


def test_observability_statements(note):
    # note, "Application of the LQR": observable with length and rate only, with roll and rate
    # only, with yaw and rate only; unobservable with pitch and rate only
    sub, printed = linear(note), note_matrices(note.params)
    ours = analysis_report(sub.a_in, sub.b_in, sub.a_out, sub.b_out)
    theirs = analysis_report(printed["a_in"], printed["b_in"], printed["a_out"], printed["b_out"])
    for report in (ours, theirs):
        assert report["in_plane"]["observability"]["length and rate"][0] == 6
        assert report["out_of_plane"]["observability"]["roll and rate"][0] == 6
        assert report["out_of_plane"]["observability"]["yaw and rate"][0] == 6
    assert theirs["in_plane"]["observability"]["pitch and rate"][0] == 2
    # the exact linearization sees the tether through one first-order coupling only: the
    # tension's pitch torque -h1 T cos(alpha) depends on alpha at alpha_eq != 0,
    # d theta''/d alpha = h1 T_eq sin(alpha_eq) / (I_eta omega^2) = -0.0042 in the note's units;
    # that makes pitch-and-rate formally observable, two orders of magnitude more weakly than
    # length-and-rate (PBH margin) -- the note's "unobservable" at its order
    p = note.params
    coupling = (p.attachment_offset_roll_m * note.equilibrium.tension_N
                * math.sin(note.equilibrium.alpha_rad)
                / (p.pitch_inertia_kg_m2 * p.orbit_rate_rad_s**2))
    assert sub.a_in[4, 2] == pytest.approx(coupling, rel=1e-5)
    pitch = ours["in_plane"]["observability"]["pitch and rate"][1]
    length = ours["in_plane"]["observability"]["length and rate"][1]
    assert pitch < 0.01 * length
    without = sub.a_in.copy()
    without[4, 2] = 0.0  # the in-plane first-order coupling removed: unobservable again
    c = np.zeros((2, 6))
    c[0, 1] = c[1, 4] = 1.0
    assert rank(observability_matrix(without, c)) == 2


def test_output_sets_are_the_notes():
    # note: C_in, C_out "4 x 6 with nonzero elements (1) in C11, C22, C34, C45"
    assert OUTPUT_SETS["in_plane"]["length, pitch and rates (C_in)"] == (0, 1, 3, 4)
    assert OUTPUT_SETS["out_of_plane"]["roll, yaw and rates (C_out)"] == (0, 1, 3, 4)


# ---- integral of motion ---------------------------------------------------------------------
def _worst_drift(model, x0, u, orbits, rtol=1e-12, period_s=20.0):
    plant = Plant(model, x0, period_s,
                  IntegratorSettings(rtol=rtol, atol=rtol, max_step_s=period_s))
    h0 = model.energy(x0, u)[0]
    worst = 0.0
    for _ in range(int(orbits * model.orbit_period_s / period_s)):
        plant.advance(u)
        assert plant.stopped is None
        worst = max(worst, abs(model.energy(plant.x, u)[0] - h0) / abs(h0))
    return worst, plant.x


def test_jacobi_integral_conserved_unforced(note):
    # from the note's initial conditions the open loop diverges (pitch 2.7 rad, l 300 m within
    # half an orbit): large motion, integral H + T l flat
    x0 = note.initial_state(**NOTE_INITIAL)
    worst, x_end = _worst_drift(note, x0, U0, 0.5)
    assert abs(x_end[1] - x0[1]) > 1.0 and x_end[0] > 200.0  # it did move
    assert worst < 1e-9


def test_jacobi_integral_conserved_with_held_tension_and_pitch_offset():
    # held tension modulation (its work -T dl enters as + T l), pitch offset, reduced mass,
    # two orbits: the open loop runs away (l 100 m -> 7.9 km, the platform tumbles in pitch and
    # yaw), a hard case for the integral, and it stays flat
    model = Platform3D(Platform3DParams(attachment_offset_pitch_m=5.0, orbit_reference="system_cm",
                                        **GENERIC))
    x0 = model.initial_state(delta_theta_rad=1e-4, delta_phi_rad=1e-4, delta_gamma_rad=0.02,
                             delta_alpha_rad=0.02)
    u = np.array([2e-4, 0.0, 0.0, 0.0])
    worst, x_end = _worst_drift(model, x0, u, 2.0)
    assert x_end[0] > 1e3 and abs(x_end[4]) > 1.0
    assert worst < 1e-9
    # and a torque breaks it (the test can fail)
    worst_forced, _ = _worst_drift(model, x0, np.array([2e-4, 0.05, 0.0, 0.0]), 0.2, rtol=1e-10)
    assert worst_forced > 1e-6


# ---- inputs, events, snapshot ---------------------------------------------------------------
def test_zero_command_holds_the_stationkeeping_tension(note):
    x = note.equilibrium.state
    assert note.tensions(x, U0)[0] == pytest.approx(note.stationkeeping_tension_N, rel=1e-15)
    assert np.abs(note.rhs(0.0, x, U0)).max() < 1e-18  # the equilibrium, as a state
    low, high = note.input_limits()
    assert low[0] == -note.stationkeeping_tension_N
    assert high[0] == pytest.approx(note.params.tension_max_N - note.stationkeeping_tension_N)
    assert note.tensions(x, low)[0] == 0.0 and note.slack_margin(x, low) == 0.0
    assert note.tensions(x, high)[0] == pytest.approx(note.params.tension_max_N)
    assert np.all(high[1:] == 20.0) and np.all(low[1:] == -20.0)


def test_attitude_limit_ends_the_run():
    # the Euler-angle range guard: an uncontrolled run that reaches |phi| or |gamma| = limit stops
    model = Platform3D(Platform3DParams(attitude_limit_rad=0.2))
    x0 = model.initial_state(**NOTE_INITIAL)
    plant = Plant(model, x0, 20.0, IntegratorSettings(rtol=1e-10, atol=1e-10, max_step_s=20.0))
    for _ in range(1000):
        plant.advance(U0)
        if plant.stopped is not None:
            break
    assert plant.stopped is not None and plant.stopped.kind == "attitude_limit"
    assert "reached attitude_limit_rad" in plant.stopped.detail
    assert max(abs(plant.x[3]), abs(plant.x[5])) == pytest.approx(0.2, abs=1e-6)


def test_mass_matrix_well_conditioned_up_to_the_attitude_limit(note):
    # cos(80 deg) = 0.17: the nondimensional mass matrix stays regular across the range the
    # angles are allowed in (it is singular only at cos(phi) = 0 or cos(gamma) = 0)
    scale = np.diag(1 / np.sqrt([note.params.dynamic_mass_kg]
                                + [note.params.roll_inertia_kg_m2] * 5))
    for angle in (0.0, 0.5, math.radians(80.0)):
        x = note.equilibrium.state.copy()
        x[3] = x[5] = angle
        assert np.linalg.cond(scale @ note.mass_matrix_at(x) @ scale) < 1e3
    x[3] = math.pi / 2
    assert np.linalg.cond(scale @ note.mass_matrix_at(x) @ scale) > 1e10


def test_initial_state_keywords(note):
    x = note.initial_state(**NOTE_INITIAL)
    assert x[0] == 105.0 and x[6] == 5.5e-3
    assert x[1] == pytest.approx(note.equilibrium.theta_rad + 0.05)
    assert np.all(x[7:] == 5.5e-5)
    assert note.initial_state(theta_rad=0.1)[1] == 0.1
    with pytest.raises(ParameterError, match="delta_theta_rad.*one of the two"):
        note.initial_state(theta_rad=0.1, delta_theta_rad=0.1)
    with pytest.raises(ParameterError, match="initial_state.r_m"):
        note.initial_state(r_m=100.0)
    with pytest.raises(ParameterError, match="initial_state.phi_rad"):
        note.initial_state(phi_rad=1.5)
    with pytest.raises(ParameterError, match="initial_state.length_m"):
        note.initial_state(length_m=0.5)


def test_snapshot(note):
    x = note.initial_state(**NOTE_INITIAL)
    snap = note.snapshot(3, 100.0, x, U0)
    assert snap.model == "platform3d" and list(snap.coordinate_names)[1] == "theta"
    assert snap.output("orbit_rate_rad_s") == 1.1068e-3
    assert snap.length[0] == 105.0 and snap.length_rate[0] == 5.5e-3
    assert snap.orbit_radius == pytest.approx(6378e3 + 500e3, rel=2e-4)  # note: 500 km altitude
    assert snap.true_anomaly == pytest.approx(0.11068)
    assert snap.energy == note.energy(x, U0)[0]


# ---- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("field, value, match", [
    ("roll_inertia_kg_m2", -5.33e6, r"in \(0, 1e\+12\] kg m\^2"),
    ("yaw_inertia_kg_m2", 0.0, r"in \(0, 1e\+12\] kg m\^2"),
    ("reference_length_m", 0.0, r"in \(0, 1e\+12\] m"),
    ("reference_length_m", -100.0, r"in \(0, 1e\+12\] m"),
    ("subsatellite_mass_kg", -1.0, r"in \(0, 1e\+12\] kg"),
    ("yaw_inertia_kg_m2", 3 * 5.33e6, "triangle inequality"),
    ("attitude_limit_rad", math.pi / 2, "singularity"),
    ("orbit_reference", "earth", "platform_cm"),
    ("tension_max_N", 0.01, "above the stationkeeping tension"),
])
def test_bad_parameters_name_the_field(field, value, match):
    with pytest.raises(ParameterError, match=match) as info:
        build_model("platform3d", {field: value})
    assert info.value.field == field


def test_no_equilibrium_is_a_parameter_error():
    # an offset the platform's pitch stiffness cannot hold: sin(theta_eq) = m h1 l /
    # (I_zeta - I_xi + m h1^2) = 950 > 1 (in_plane_equilibrium_closed_form). The case used
    # before (h1 = -50 km, l = 10 km) has sin(theta_eq) = -0.2, an equilibrium: whether Newton
    # reached it from the nominal orientation changed with the last bits of the compiled
    # right-hand side (a fresh compile and numba's cached copy differ by ~1e-11 relative).
    params = Platform3DParams(attachment_offset_roll_m=1e3, reference_length_m=1e6,
                              min_length_m=1.0)
    with pytest.raises(ParameterError, match="equilibrium exists"):
        in_plane_equilibrium_closed_form(params)
    with pytest.raises(ParameterError, match="equilibrium"):
        Platform3D(params)


def test_scenario_loader_names_the_field():
    from tether_base.scenario import parse_scenario

    text = SCENARIO.read_text().replace("params: {}", "params: {reference_length_m: -1.0}")
    with pytest.raises(ParameterError) as info:
        parse_scenario(text)
    assert info.value.field == "model.params.reference_length_m"


# ---- the plug and the scenario, in process --------------------------------------------------
def test_plug_and_scenario_run(tmp_path):
    from tether_sim.analysis import RunData
    from tether_sim.analysis.metrics import check_expectations, compute_metrics
    from tether_sim.analysis.plots import write_figures
    from tether_sim.inprocess import run_inprocess
    from tether_base.scenario import load_scenario

    plug = model_plug("platform3d")
    assert load_path(plug.metrics) and load_path(plug.figures)
    scenario = load_scenario(SCENARIO)
    record = run_inprocess(scenario)
    assert not record.aborted and len(record.states) == scenario.run.n_steps + 1
    data = RunData.from_record(record, scenario.source_yaml)
    metrics = compute_metrics(data, scenario)
    assert metrics["theta_eq_rad"] == pytest.approx(-0.0372525635, abs=1e-10)
    assert metrics["max_abs_delta_theta_deg"] > 20.0  # the open loop diverges
    results = check_expectations(metrics, scenario.expect)
    assert all(r["ok"] for r in results), results
    names = {p.name for p in write_figures(data, tmp_path, scenario, title=scenario.name)}
    assert f"{scenario.name}_transient.png" in names and "energy.png" in names
