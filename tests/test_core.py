"""Sim core: command gate fallbacks, impulses, plant bookkeeping."""

import math

import numpy as np
import pytest

from tether_sim.core import CommandGate, Plant
from tether_sim.core.plant import Impulse
from tether_base.errors import ParameterError, SimulationError
from tether_sim.models import build_model

NAMES = ("tension_N", "thrust_out_of_plane_N")


def test_gate_maps_channels_by_name():
    gate = CommandGate(NAMES, "hold_last")
    d = gate.accept(["thrust_out_of_plane_N", "tension_N"], [2.0, 100.0])
    assert d.from_command and d.u.tolist() == [100.0, 2.0] and not d.events


@pytest.mark.parametrize("policy, expected", [("hold_last", [100.0, 2.0]), ("zero", [0.0, 0.0])])
def test_nonfinite_command_is_never_integrated(policy, expected):
    gate = CommandGate(NAMES, policy)
    gate.accept(NAMES, [100.0, 2.0])
    d = gate.accept(NAMES, [math.nan, 1.0])
    assert not d.from_command
    assert d.u.tolist() == expected
    assert [e.kind for e in d.events] == ["nonfinite_command", "fallback"]


def test_abort_policy_and_timeout():
    gate = CommandGate(NAMES, "abort")
    d = gate.missing(2.5)
    assert d.u is None
    assert d.events[0].kind == "command_timeout" and d.events[0].values == (2.5,)


def test_wrong_channels_fall_back():
    d = CommandGate(NAMES, "zero").accept(["reel_rate_m_s", "thrust_out_of_plane_N"], [1.0, 0.0])
    assert d.events[0].kind == "bad_command" and d.u.tolist() == [0.0, 0.0]


def test_bad_policy_named():
    with pytest.raises(ParameterError, match="run.fallback"):
        CommandGate(NAMES, "panic")


@pytest.mark.parametrize("model_name, field, params", [
    ("dumbbell3d", "tension_max_N", {}),
    ("dumbbell3d", "thrust_max_N", {}),
    ("dumbbell3d", "reel_rate_max_m_s", {"reel_mode": "rate"}),
    ("elevator", "thrust_max_N", {}),
    ("elevator", "wheel_torque_max_Nm", {}),
    ("elevator", "offset_force_max_N", {}),
])
def test_input_limits_are_model_parameters_checked_by_the_validation_rules(model_name, field,
                                                                           params):
    model = build_model(model_name, {**params, field: 7.0})
    low, high = model.input_limits()
    assert len(low) == len(high) == len(model.input_names)
    assert 7.0 in high.tolist() and np.all(low < high) and np.all(np.isfinite(high))
    for bad in (0.0, -1.0, math.inf, math.nan, True, "1e3"):
        with pytest.raises(ParameterError, match=rf"^{field} = .*a finite number > 0"):
            build_model(model_name, {**params, field: bad})


def test_input_limits_per_channel():
    tension = build_model("dumbbell3d", {})
    assert [v.tolist() for v in tension.input_limits()] == [[0.0, -200.0], [1000.0, 200.0]]
    rate = build_model("dumbbell3d", {"reel_mode": "rate"})
    assert [v.tolist() for v in rate.input_limits()] == [[-100.0, -200.0], [100.0, 200.0]]
    elevator = build_model("elevator", {})
    assert elevator.input_names == ("T_alpha_N", "T_gamma_N", "M_psi_Nm", "F_x_N")
    assert elevator.input_limits()[1].tolist() == [5000.0, 5000.0, 1000.0, 1000.0]
    assert elevator.input_limits()[0].tolist() == [-5000.0, -5000.0, -1000.0, -1000.0]


def test_models_without_limits_declare_none():
    from tether_base.model import ModelDefaults

    class Bare(ModelDefaults):
        input_names = ("a_N", "b_N")

    low, high = Bare().input_limits()
    assert low.tolist() == [-math.inf] * 2 and high.tolist() == [math.inf] * 2
    gate = CommandGate(Bare.input_names, "hold_last", limits=(low, high))
    d = gate.accept(Bare.input_names, [1e300, -1e300])
    assert d.from_command and d.u.tolist() == [1e300, -1e300] and d.events == ()


def test_gate_refuses_inconsistent_limits_and_bounds():
    with pytest.raises(ParameterError, match="input_limits"):
        CommandGate(NAMES, "hold_last", limits=([1.0, 0.0], [0.0, 1.0]))
    with pytest.raises(ParameterError, match="input_limits"):
        CommandGate(NAMES, "hold_last", limits=([0.0], [1.0]))
    with pytest.raises(ParameterError, match="run.command_bounds"):
        CommandGate(NAMES, "hold_last", bounds="ignore")


def test_impulse_applied_at_its_step_and_reported():
    model = build_model("dumbbell3d", {})
    x0 = model.initial_state(r_m=1e5)
    plant = Plant(model, x0, 1.0, impulses=[Impulse(10.0, {"theta_dot": 1e-4})])
    events = []
    for _ in range(12):
        before = plant.x[3]
        evs = plant.advance(np.array([200.0, 0.0]))
        events += [(plant.step, e.kind) for e in evs]
        if plant.step == 10:
            assert plant.x[3] - before > 0.9e-4  # the jump, beyond the drift of one second
    assert (10, "impulse") in events


def test_plant_time_from_step_counter_and_bad_input():
    model = build_model("dumbbell3d", {})
    plant = Plant(model, model.initial_state(r_m=1e4), 0.1)
    for _ in range(10):
        plant.advance(np.zeros(2))
    assert plant.step == 10 and plant.t == 10 * 0.1  # t0 + step * dt, not a running sum
    with pytest.raises(SimulationError, match="never integrated"):
        plant.advance(np.array([np.inf, 0.0]))
    with pytest.raises(ParameterError, match="run.control_period_s"):
        Plant(model, model.initial_state(r_m=1e4), 0.0)
