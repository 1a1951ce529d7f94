"""The prescribed_motion controller on multitether (seed 004, "Prescribed Motion", eqs. 27-31):
its feedforward is the constraint solution (the commanded tensions and torques reproduce the
constrained accelerations exactly), the PD correction keeps a zero-order-held scan on its
prescription, and bad prescriptions are refused by name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from tether_base.controller import Observation
from tether_base.errors import ParameterError, ScenarioError
from tether_base.registry import build_model, controller_plug
from tether_base.wiring import WiringContext
from tether_sim.analysis.metrics import compute_metrics
from tether_sim.analysis.run_data import RunData
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario, parse_scenario

SCAN = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "multitether_radial_scan.yaml"


def controller_for(model_params, prescription, **gains):
    model = build_model("multitether", model_params)
    plug = controller_plug("prescribed_motion")
    return model, plug.build({"prescription": prescription, **gains}, model, WiringContext(1.0))


def test_feedforward_reproduces_the_constrained_accelerations():
    # reference: M a = f + J^T lambda, J a = gamma (the model's constraint solution). On the
    # prescription (zero residual) the commands are exactly the constraint forces, so the
    # unconstrained model driven by them has the constrained accelerations.
    presc = [{"coordinate": "hub_spin_z",
              "profile": {"kind": "polynomial", "coefficients": [0.05, 1e-3]}},
             {"coordinate": "tether_1_length", "profile": {"kind": "constant", "value": 100.0}},
             {"coordinate": "tether_3_length",
              "profile": {"kind": "sinusoid", "offset": 100.0, "amplitude": 0.0,
                          "angular_frequency_rad_s": 0.1}},
             {"coordinate": "collector_2_radius", "profile": {"kind": "constant", "value": 0.0}}]
    params = {"tethers": [{"law": "known_tension"}, {}, {"law": "known_tension"}, {}]}
    x0 = build_model("multitether", params).initial_state()
    # collector 2 (elastic) where the initial state puts it: its steady-spin radius
    presc[-1]["profile"]["value"] = float(np.linalg.norm(x0[10:13] - x0[0:3]))
    model, ctrl = controller_for(params, presc)
    x = model.initial_state()
    u_held = np.zeros(len(model.input_names))
    snap = model.snapshot(0, 0.0, x, u_held)
    cmd = ctrl.command(Observation.of(snap))
    assert np.all(ctrl.residual == pytest.approx(0.0, abs=1e-9))
    compiled = model.compile_prescription(ctrl.prescriptions, 0.0)
    constrained, lam = model.constraint_solution(0.0, x, u_held, compiled)
    driven = model.rhs(0.0, x, cmd.values)
    assert np.allclose(driven, constrained, rtol=1e-12, atol=1e-12)
    assert not np.any(cmd.saturated)
    values = dict(zip(cmd.channel_names, cmd.values))
    # the spin-up's torque is on the hub z axis, the tensions pull, the radius actuator's
    # reaction on the hub is the negative of its force on collector 2
    assert values["hub_torque_z_N_m"] > 0
    assert values["tether_1_tension_N"] > 0 and values["tether_3_tension_N"] > 0
    for a in "xyz":
        assert values[f"hub_force_{a}_N"] == pytest.approx(-values[f"collector_2_force_{a}_N"],
                                                           abs=1e-12)


def scan_metrics(tmp_path, **controller):
    data = yaml.safe_load(SCAN.read_text())
    data["controller"]["params"].update(controller)
    path = tmp_path / "scan.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    scenario = load_scenario(path)
    return compute_metrics(RunData.from_record(run_inprocess(scenario)), scenario)


def test_scan_followed_under_zero_order_hold(tmp_path):
    # the shipped scan (tether lengths 100 -> 120 -> 100 m over 600 s, 1 s hold) stays within
    # 1 cm of its prescription with the PD correction (measured 2.8 mm); without it the held
    # feedforward drifts several times further. Tethers never go slack after the first command.
    with_pd = scan_metrics(tmp_path)
    without = scan_metrics(tmp_path, correction_frequency_rad_s=0.0, correction_damping_ratio=0.0)
    assert with_pd["prescription_residual_max_m"] < 0.01
    assert without["prescription_residual_max_m"] > 3 * with_pd["prescription_residual_max_m"]
    # free hub: the reels are internal, so |H_c| is conserved (to the integrator's tolerance)
    assert with_pd["angular_momentum_relative_drift"] < 1e-9
    assert with_pd["energy_balance_relative_error"] < 1e-9
    # only the first state (before any command is held) has the known tensions at 0
    assert with_pd["slack_tether_time_s"] == pytest.approx(4 * 1.0)


def test_bad_prescriptions_are_refused_by_name():
    with pytest.raises(ParameterError, match="known_tension"):
        controller_for({}, [{"coordinate": "tether_1_length",
                             "profile": {"kind": "constant", "value": 100}}])
    with pytest.raises(ParameterError, match="prescription"):
        controller_for({}, [])
    # the radial layout: tether length and collector radius are one constraint (d = r - a)
    with pytest.raises(ScenarioError,
                       match="tether_1_length.*collector_1_radius.*over-constrained"):
        controller_for({"tethers": [{"law": "known_tension"}, {}, {}, {}]},
                       [{"coordinate": "tether_1_length",
                         "profile": {"kind": "constant", "value": 100}},
                        {"coordinate": "collector_1_radius",
                         "profile": {"kind": "constant", "value": 102}}])
    with pytest.raises(ParameterError, match="profile.kind"):
        controller_for({}, [{"coordinate": "hub_spin_z", "profile": {"kind": "ramp", "value": 1}}])


def test_scenario_names_the_plug_and_its_node():
    scenario = parse_scenario(SCAN.read_text())
    from tether_base.wiring import build_wiring

    wiring = build_wiring(scenario)
    assert "prescribed_motion" in [n.name for n in wiring.nodes]
