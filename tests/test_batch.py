"""The compiled lock-step loop reproduces the Python loop (the reference sequence) exactly."""

import numpy as np
import pytest

from tether_sim.core.plant import build_plant
from tether_sim.core.batch import run_compiled
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario


def test_compiled_loop_equals_python_loop():
    scenario = load_scenario("config/scenarios/retrieval.yaml")
    model = scenario.build_model()
    controller = scenario.build_controller(model)
    x0 = build_plant(scenario, model).x
    steps = 3000
    record = run_inprocess(scenario, n_steps=steps)
    batch = run_compiled(model, controller, x0, scenario.run.control_period_s, steps,
                         scenario.run.integrator)
    q = np.array([s["q"] for s in record.states])
    q_dot = np.array([s["q_dot"] for s in record.states])
    values = np.array([c["values"] for c in record.commands])
    assert batch.states.shape == (steps + 1, len(model.state_names))
    np.testing.assert_array_equal(batch.states[:, :3], q)
    np.testing.assert_array_equal(batch.states[:, 3:6], q_dot)
    np.testing.assert_array_equal(batch.commands, values)
    # and the run moved: the separation shrank by more than a kilometre in 3000 s
    assert q[0, 2] - q[-1, 2] > 1e3


def test_compiled_loop_refuses_a_model_with_impulsive_events():
    """The elevator with a free trolley has end stops (a finite state-event margin) and its
    crawl profile has rate jumps: only the Plant integrates through those."""
    from tether_sim.models.elevator import Elevator, ElevatorParams
    from tether_sim.core.batch import run_compiled

    model = Elevator(ElevatorParams(offset="free"))
    with pytest.raises(ValueError, match="impulsive events"):
        run_compiled(model, None, model.initial_state(), 1.0, 10)


def test_compiled_loop_clips_to_the_model_limits_as_the_gate_does():
    """tension_max_N = 200 N, below the retrieval's first commands (about 270 N, Abel eq. 4.25
    scaled: 3.92 m n^2 L): both loops integrate the clipped value and agree to the bit."""
    import yaml

    data = yaml.safe_load(open("config/scenarios/retrieval.yaml"))
    data["model"]["params"]["tension_max_N"] = 200.0
    from tether_base.scenario import parse_scenario

    scenario = parse_scenario(yaml.safe_dump(data))
    model = scenario.build_model()
    controller = scenario.build_controller(model)
    steps = 500
    record = run_inprocess(scenario, n_steps=steps)
    batch = run_compiled(model, controller, build_plant(scenario, model).x,
                         scenario.run.control_period_s, steps, scenario.run.integrator)
    applied = np.array([s["applied_inputs"] for s in record.states])
    np.testing.assert_array_equal(batch.applied_inputs, applied)
    np.testing.assert_array_equal(batch.states[:, :3], np.array([s["q"] for s in record.states]))
    assert applied[1:, 0].max() == 200.0 and batch.commands[:, 0].max() > 200.0
    # the gate's count of commands integrated clipped, from the recorded commands
    assert batch.clipped_commands == int((batch.commands[:-1, 0] > 200.0).sum()) > 0
