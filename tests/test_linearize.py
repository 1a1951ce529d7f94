"""`tethersim linearize` (tether_base.linear_analysis and the models' linear_analysis plugs)
against the numbers they must reproduce: platform3d's eigenvalues and rank table of
docs/platform3d.md (the note's statements, by its printed matrices and by the exact
linearization), and the elevator's open-loop poles of the generated App. III theta form
(tether_control.elevator_lqr.theta_state_space, what `tethersim poles` prints)."""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from tether_base.errors import ParameterError
from tether_base.linear_analysis import (LinearSystem, analyse, controllability_matrix,
                                         controllability_rank, format_eigenvalues, format_report,
                                         rank, report)
from tether_base.scenario import initial_state_kwargs
from tether_base.registry import load_path, model_plug
from tether_base.scenario import load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "config/scenarios"
PLATFORM = SCENARIOS / "platform_transient_uncontrolled.yaml"
ELEVATOR_UNDAMPED = sorted(p.name for p in SCENARIOS.glob("elevator_*.yaml")
                           if "damper" not in p.name)


def systems_of(path, at=None, params=None):
    scenario = load_scenario(path)
    model = (scenario.build_model() if params is None
             else model_plug(scenario.model_name).build(params))
    x0 = model.initial_state(**initial_state_kwargs(scenario.initial_state))
    function = load_path(model_plug(scenario.model_name).linear_analysis)
    return model, {s.label: s for s in function(model, x0, at)}


def same_spectrum(z1, z2, rtol=1e-6) -> bool:
    """Equal up to order (sort_complex alone orders +/-1e-16 real parts at random)."""
    key = lambda v: (round(v.real, 5), round(v.imag, 5))  # noqa: E731
    a, b = np.array(sorted(z1, key=key)), np.array(sorted(z2, key=key))
    return a.shape == b.shape and np.abs(a - b).max() < rtol * max(1.0, np.abs(b).max())


def cli(*args):
    return subprocess.run([sys.executable, "-m", "tether_sim.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)


@pytest.fixture(scope="module")
def platform():
    return systems_of(PLATFORM)[1]


# ---- platform3d --------------------------------------------------------------------------------
def test_platform_open_loop_eigenvalues(platform):
    # docs/platform3d.md, "Linearization": in-plane +/-1.7308, +/-1.2654, +/-2.3620i; out-of-plane
    # +/-1.4151, +/-1.9972i, +/-0.0675i (units of omega); the note's matrices +/-1.7321 (sqrt 3) ...
    def magnitudes(system):
        z = analyse(system)["eigenvalues"]
        return (sorted(abs(v.real) for v in z if v.real > 1e-6),
                sorted(v.imag for v in z if v.imag > 1e-6))

    assert magnitudes(platform["in_plane"]) == (pytest.approx([1.2654, 1.7308], abs=1e-4),
                                                pytest.approx([2.3620], abs=1e-4))
    assert magnitudes(platform["out_of_plane"]) == (pytest.approx([1.4151], abs=1e-4),
                                                    pytest.approx([0.0675, 1.9972], abs=1e-4))
    assert magnitudes(platform["in_plane (note's matrices)"]) == (
        pytest.approx([1.2671, 3**0.5], abs=1e-4), pytest.approx([2.3676], abs=1e-4))
    assert format_eigenvalues(analyse(platform["in_plane"])["eigenvalues"]) == \
        "±1.2654, ±1.7308, ±2.3620i"


def test_platform_rank_table(platform):
    # docs/platform3d.md, "Controllability and observability": (ours rank, PBH | note's rank)
    ours, note = analyse(platform["in_plane"]), analyse(platform["in_plane (note's matrices)"])
    expected_ctrl = {"tension and pitch torque": (6, 0.218, 6), "tension only": (6, 0.012, 6),
                     "pitch torque only": (6, 0.0010, 2)}
    for name, (r, pbh, r_note) in expected_ctrl.items():
        assert ours["controllability"][name][0] == r
        assert ours["controllability"][name][1] == pytest.approx(pbh, rel=0.05)
        assert note["controllability"][name][0] == r_note
    # the note's observability statements: length and rate "still observable"; pitch and rate
    # "unobservable" -- by the note's matrices rank 2; the exact linearization rank 6 with a PBH
    # margin 130 times below length-and-rate's (docs/platform3d.md explains the coupling)
    length_rank = ours["observability"]["length and rate"][0]
    assert length_rank == note["observability"]["length and rate"][0] == 6
    assert note["observability"]["pitch and rate"][0] == 2
    assert ours["observability"]["pitch and rate"][0] == 6
    assert ours["observability"]["pitch and rate"][1] == pytest.approx(0.0004, rel=0.1)
    pitch_margin = ours["observability"]["pitch and rate"][1]
    assert pitch_margin < ours["observability"]["length and rate"][1] / 100
    out = analyse(platform["out_of_plane"])
    out_note = analyse(platform["out_of_plane (note's matrices)"])
    for name in ("roll, yaw and rates (C_out)", "roll and rate", "yaw and rate"):
        assert out["observability"][name][0] == out_note["observability"][name][0] == 6
    assert out["controllability"]["roll and yaw torques"][1] == pytest.approx(0.031, rel=0.05)


def test_platform_text_shows_both_columns(platform):
    text = format_report(platform.values(), matrices=False)
    row = next(line for line in text.splitlines() if line.strip().startswith("pitch and rate"))
    assert "6/6, 0.0004" in row and "2/6" in row  # exact | note's matrices, side by side
    assert "in_plane (note's matrices): rank/n, PBH" in text


def test_no_offset_loses_out_of_plane_control():
    # the note's concluding remarks: with no attachment offset the platform's rotation does not
    # reach the out-of-plane swing; docs/platform3d.md: rank 4 by both
    _, systems = systems_of(PLATFORM, params={"attachment_offset_roll_m": 0.0})
    for label in ("out_of_plane", "out_of_plane (note's matrices)"):
        rk, pbh = analyse(systems[label])["controllability"]["roll and yaw torques"]
        assert rk == 4 and pbh < 1e-12


def test_platform_coupled_offset_adds_the_full_system():
    # h2 != 0 with unequal inertias couples the two subsystems (docs/platform3d.md, Equilibrium)
    _, systems = systems_of(PLATFORM, params={"attachment_offset_pitch_m": 5.0,
                                              "pitch_inertia_kg_m2": 1.3 * 5.33e6,
                                              "yaw_inertia_kg_m2": 1.8 * 5.33e6})
    assert "full" in systems and systems["full"].a.shape == (12, 12)
    assert systems["in_plane"].extra["coupling_between_subsystems"] > 1e-3


def test_platform_at_initial_state_is_another_point(platform):
    _, initial = systems_of(PLATFORM, at="initial")
    assert "initial state" in initial["in_plane"].operating_point
    assert np.abs(initial["in_plane"].a - platform["in_plane"].a).max() > 1e-3


# ---- elevator ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ELEVATOR_UNDAMPED)
def test_elevator_eigenvalues_equal_the_theta_form(name):
    # the nonlinear model's Jacobian at the local vertical, in tau = thetadot t, against the
    # generated App. III theta form at the same lengths, length rates and accelerations (the
    # crawl scenarios start moving); `tethersim poles` prints the same theta-form eigenvalues
    from tether_control.elevator_lqr import theta_state_space

    model, systems = systems_of(SCENARIOS / name)
    system = systems["attitude"]
    w = system.orbit_rate_rad_s
    l1, l1d, l1dd, l2, l2d, l2dd = model.params.profile.evaluate(0.0)
    a, _ = theta_state_space(model, "thruster", l1, l2, l1d / w, l2d / w, l1dd / w**2, l2dd / w**2)
    ours = analyse(system)["eigenvalues"]
    assert same_spectrum(ours, np.linalg.eigvals(a))
    if l1d == 0.0 and l2d == 0.0:  # stationkeeping: the open_loop_poles of `tethersim poles`
        assert same_spectrum(ours, model.open_loop_poles(l1, l2))
        assert "at rest" in system.operating_point


def test_elevator_stationkeeping_5km_values():
    # docs/linearize.md example: thruster set controllable; open loop +/-1.7318i, +/-5.3032i,
    # +/-7.2797i (units of n)
    _, systems = systems_of(SCENARIOS / "elevator_stationkeeping_thruster_5km.yaml")
    r = analyse(systems["attitude"])
    assert format_eigenvalues(r["eigenvalues"]) == "±1.7318i, ±5.3032i, ±7.2797i"
    assert list(r["controllability"]) == ["thruster"]  # offset locked: the F_x sets need x free
    assert r["controllability"]["thruster"][0] == 6
    assert all(rk == 6 for rk, _ in r["observability"].values())


def test_elevator_report_has_the_controllers_input_sets():
    from tether_sim.models.elevator import INPUT_SETS  # the one table, carried by the model

    model, systems = systems_of(SCENARIOS / "elevator_stationkeeping_offset_500m.yaml")
    assert model.input_sets is INPUT_SETS  # what the LQR designs with (Elevator.input_sets)
    assert systems["attitude"].input_sets == INPUT_SETS  # offset free: every set


def test_kalman_rank_needs_the_spectral_scaling():
    # the elevator at l2 = 10 m has eigenvalues up to 92 n: the raw Kalman matrix spreads its
    # singular values over 12 decades and loses rank at the 1e-9 threshold; on A / rho it does not
    _, systems = systems_of(SCENARIOS / "elevator_retrieval_thruster_5ms.yaml")
    s = systems["attitude"]
    b = s.b[:, [s.input_names.index(u) for u in s.input_sets["thruster"]]]
    assert rank(controllability_matrix(s.a, b)) < 6
    assert controllability_rank(s.a, b) == 6
    assert analyse(s)["controllability"]["thruster"][1] > 1e-5  # PBH: every mode reached


def test_elevator_damper_damps_every_mode():
    # Fig. 11's nutation dampers (in the right-hand side, not in the theta form): all Re < 0
    _, systems = systems_of(SCENARIOS / "elevator_retrieval_damper_5ms.yaml")
    assert analyse(systems["attitude"])["eigenvalues"].real.max() < 0


# ---- the report and the command ----------------------------------------------------------------
def test_linear_system_errors_name_the_field():
    with pytest.raises(ParameterError, match="output_sets\\['bad'\\]"):
        LinearSystem(model="toy", label="t", operating_point="p", state_names=("q", "q'"),
                     input_names=("u",), a=np.zeros((2, 2)), b=np.zeros((2, 1)), time_unit="s",
                     time_unit_s=1.0, orbit_rate_rad_s=1e-3, input_sets={"u": ("u",)},
                     output_sets={"bad": ("r",)})


def test_report_is_json_ready(platform):
    data = json.loads(json.dumps(report(platform.values())))
    first = data["systems"][0]
    assert first["label"] == "in_plane" and len(first["a"]) == 6
    assert len(first["eigenvalues"][0]) == 2


def test_cli_json_platform():
    proc = cli("linearize", PLATFORM, "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    by_label = {s["label"]: s for s in data["systems"]}
    assert data["model"] == "platform3d"
    pitch = {row["output_set"]: row
             for row in by_label["in_plane"]["observability"]}["pitch and rate"]
    pitch_note = {row["output_set"]: row for row in
                  by_label["in_plane (note's matrices)"]["observability"]}["pitch and rate"]
    assert (pitch["rank"], pitch["n"], pitch_note["rank"]) == (6, 6, 2)
    real = sorted(re for re, im in by_label["in_plane"]["eigenvalues"] if re > 1e-6)
    assert real == pytest.approx([1.2654, 1.7308], abs=1e-4)


def test_cli_text_elevator_and_errors(tmp_path):
    proc = cli("linearize", SCENARIOS / "elevator_stationkeeping_thruster_5km.yaml")
    assert proc.returncode == 0, proc.stderr
    assert "±1.7318i, ±5.3032i, ±7.2797i" in proc.stdout and "thruster" in proc.stdout
    # dumbbell3d has no linear_analysis (docs/linearize.md says why): exit 2, the model named
    proc = cli("linearize", SCENARIOS / "stationkeeping.yaml")
    assert proc.returncode == 2
    assert "'dumbbell3d'" in proc.stderr and "does not linearize" in proc.stderr
    proc = cli("linearize", tmp_path / "missing.yaml")
    assert proc.returncode == 2 and proc.stderr.startswith("tethersim: error: ")
