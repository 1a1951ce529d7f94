"""The one description of a run's wiring, the pure command policy, and the package boundaries.

No ROS here: the wiring is plain data, the policy a pure class, the boundaries a walk over the
sources' import statements.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
import yaml

from tether_sim.core.plant import build_plant
from tether_base.errors import ScenarioError
from tether_sim.core.batch import run_compiled
from tether_sim.core.command_gate import CommandGate
from tether_sim.core.command_policy import CommandPolicy
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario, parse_scenario
from tether_base.controller import ControllerBase

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "config" / "scenarios"


# ---- wiring ---------------------------------------------------------------------------------

def _hybrid(nodes: str | None):
    data = yaml.safe_load((SCENARIOS / "elevator_retrieval_hybrid_1km.yaml").read_text())
    if nodes is not None:
        data["controller"]["params"]["nodes"] = nodes
    return parse_scenario(yaml.safe_dump(data))


def test_hybrid_as_one_node_runs_the_in_process_controller():
    scenario = _hybrid(None)  # the default layout
    wiring = scenario.wiring
    assert wiring.node_names == ("recorder", "hybrid_controller", "sim")
    node = wiring.node("hybrid_controller")
    assert node.module == "tether_control.nodes.scenario_controller"
    # its commands and events carry the name the in-process controller gives them
    assert node.parameters["controller_name"] == scenario.build_controller().name == "hybrid_switch"
    with pytest.raises(ValueError, match="controller.params.nodes"):
        _hybrid("three")


def test_hybrid_chain_wiring_names_the_switch_everywhere():
    scenario = _hybrid("chain")
    wiring = scenario.wiring
    assert wiring.node_names == ("recorder", "lqr_thruster", "lqr_offset", "hybrid_switch", "sim")
    assert wiring.command_node == "hybrid_switch"
    # the sim waits for every node that reads states, and takes commands from the switch only
    assert wiring.state_subscribers == ("lqr_thruster", "lqr_offset", "hybrid_switch", "recorder")
    topics = wiring.topics()
    assert topics["/tether/command/lqr_thruster"] == {"publishers": ["lqr_thruster"],
                                                      "subscribers": ["hybrid_switch"]}
    assert topics["/tether/command"]["publishers"] == ["hybrid_switch"]
    switch = wiring.node("hybrid_switch").parameters
    assert switch["thruster_topic"] == "/tether/command/lqr_thruster"
    assert "threshold_l1_m" not in switch  # a law value: the node reads it from the run spec
    assert [wiring.node(n).parameters.get("stage") for n in ("lqr_thruster", "lqr_offset")] \
        == ["thruster", "offset"]
    assert all(wiring.node(n).parameters["use_sim_time"] is True
               for n in ("lqr_thruster", "lqr_offset", "hybrid_switch"))
    # whoever starts the nodes adds the run: the runner its spec file and id
    run = wiring.with_run({"run_spec": "/r/run_spec.json", "run_id": "abc"}, "/r/x.mcap")
    assert all(p["run_spec"] == "/r/run_spec.json" and p["run_id"] == "abc"
               for p in run.parameters().values())
    assert run.parameters()["recorder"]["output_path"] == "/r/x.mcap"


def test_no_node_parameter_carries_a_law_value_or_a_run_setting():
    """Node parameters are node-level (names, topics, a stage); the run is the spec's."""
    for path in sorted(SCENARIOS.glob("*.yaml")):
        scenario = load_scenario(path)
        for node in scenario.wiring.nodes:
            assert set(node.parameters) <= {"use_sim_time", "controller_name", "command_topic",
                                            "state_topic", "state_source", "stage",
                                            "thruster_topic", "offset_topic", "output_path",
                                            "topics", "command_node"}, (path.name, node.name)


def test_shipped_params_files_agree_with_the_retrieval_wiring():
    """config/params/*.yaml are what a user passes to `ros2 run`: they must not drift."""
    scenario = load_scenario(SCENARIOS / "retrieval.yaml")
    wiring = scenario.wiring.with_run({"scenario_file": "config/scenarios/retrieval.yaml"},
                                      "retrieval.mcap")
    for node in ("sim", "lyapunov_controller", "recorder"):
        shipped = yaml.safe_load((REPO / "config" / "params" / f"{node}.yaml").read_text())
        shipped = shipped[node]["ros__parameters"]
        for key, value in wiring.node(node).parameters.items():
            if key == "scenario_file":
                continue  # the shipped files name a scenario; a run's name its run_spec.json
            assert key in shipped, f"{node}.{key} missing from config/params/{node}.yaml"
            if isinstance(value, float):
                assert shipped[key] == pytest.approx(value, rel=1e-12), f"{node}.{key}"
            else:
                assert shipped[key] == value, f"{node}.{key}"


def test_every_controller_node_is_the_one_generic_node():
    """Every law's nodes run tether_control.nodes.scenario_controller (under the executable
    users know), except the hybrid chain's switch and the estimator, which answer no state
    with a command of a law of their own (they join commands, and estimate)."""
    from tether_control.nodes import scenario_controller

    generic = {scenario_controller.__name__, "tether_control.nodes.lqr_controller",
               "tether_control.nodes.lyapunov_controller"}
    for path in sorted(SCENARIOS.glob("*.yaml")):
        scenario = load_scenario(path)
        for node in scenario.wiring.nodes:
            if node.name in ("sim", "recorder", "hybrid_switch", "estimator"):
                continue
            assert node.module in generic, (path.name, node.name, node.module)
    for module in generic - {scenario_controller.__name__}:  # entry points of the same node
        entry = __import__(module, fromlist=["main"])
        assert "main_as" in entry.main.__code__.co_names, module


def test_external_controller_is_waited_for_not_started():
    text = (SCENARIOS / "retrieval.yaml").read_text()
    data = yaml.safe_load(text)
    data["controller"] = {"name": "external", "params": {"node_name": "my_controller"}}
    scenario = parse_scenario(yaml.safe_dump(data))
    wiring = scenario.wiring
    assert [n.name for n in wiring.nodes if n.started_by_runner] == ["recorder", "sim"]
    assert wiring.command_node == "my_controller"
    assert wiring.state_subscribers == ("my_controller", "recorder")
    with pytest.raises(ScenarioError, match="runs only as ROS 2 nodes"):
        run_inprocess(scenario)
    data["controller"]["params"] = {"node_name": "9lives"}
    with pytest.raises(ScenarioError, match="node_name"):
        parse_scenario(yaml.safe_dump(data))


def test_unknown_names_list_what_is_known():
    data = yaml.safe_load((SCENARIOS / "retrieval.yaml").read_text())
    data["controller"]["name"] = "lyapunof"
    with pytest.raises(ScenarioError, match=r"'lyapunof' is not a known controller.*lyapunov"):
        parse_scenario(yaml.safe_dump(data))
    data["controller"]["name"] = "no_such_module_here:PLUG"
    with pytest.raises(ScenarioError, match="cannot import 'no_such_module_here'"):
        parse_scenario(yaml.safe_dump(data))


# ---- command policy -------------------------------------------------------------------------

def _policy(fallback="hold_last", lockstep=True):
    return CommandPolicy(CommandGate(("a_N", "b_N"), fallback), lockstep, timeout_s=0.5)


def test_lockstep_takes_the_answer_of_the_step_and_counts_the_rest():
    p = _policy()
    p.expect(3)
    p.offer((2, ("a_N", "b_N"), (9.0, 9.0)))  # late answer to step 2
    p.offer((3, ("b_N", "a_N"), (2.0, 1.0)))  # channels by name, any order
    p.offer((3, ("a_N", "b_N"), (7.0, 7.0)))  # a duplicate for step 3
    p.offer(None)  # undecodable bytes
    d = p.decide(3)
    assert d.from_command and list(d.u) == [1.0, 2.0]
    assert p.stale_commands == 2 and p.undecodable_commands == 1 and p.fallback_steps == 0


def test_a_timeout_streak_reports_once_and_every_step_is_waited_for_again():
    p = _policy()
    p.expect(0)
    p.offer((0, ("a_N", "b_N"), (1.0, 2.0)))
    assert list(p.decide(0).u) == [1.0, 2.0]
    kinds = []
    for k in (1, 2, 3):
        p.expect(k)
        assert not p.has_command and not p.timed_out_now  # a new step: waited for afresh
        p.timed_out()  # the wait ran out, at every step of the streak
        assert p.timed_out_now
        d = p.decide(k)
        assert list(d.u) == [1.0, 2.0]  # hold_last
        kinds += [e.kind for e in d.events]
    assert kinds == ["command_timeout", "fallback"] and p.fallback_steps == 3
    assert p.timeouts == 3
    p.expect(4)
    p.offer((4, ("a_N", "b_N"), (5.0, 6.0)))  # it is back
    d = p.decide(4)
    assert [e.kind for e in d.events] == ["command_resumed"] and d.events[0].values == (3.0,)
    assert list(d.u) == [5.0, 6.0]


def test_nonfinite_command_is_never_integrated_and_abort_ends():
    p = _policy(fallback="abort")
    p.expect(0)
    p.offer((0, ("a_N", "b_N"), (float("nan"), 1.0)))
    d = p.decide(0)
    assert d.u is None and [e.kind for e in d.events] == ["nonfinite_command", "fallback"]


def test_free_run_holds_the_latest_and_falls_back_after_the_timeout():
    p = _policy(fallback="zero", lockstep=False)
    start = 100.0
    assert list(p.decide_free_run(0, start + 0.1, start).u) == [0.0, 0.0]  # nothing yet: zero
    p.offer((0, ("a_N", "b_N"), (1.0, 2.0)))  # whatever step it answers
    assert list(p.decide_free_run(1, start + 0.2, start).u) == [1.0, 2.0]
    assert list(p.decide_free_run(2, start + 0.6, start).u) == [1.0, 2.0]  # held, 0.4 s < 0.5
    d = p.decide_free_run(3, start + 0.8, start)  # 0.6 s since the command
    assert list(d.u) == [0.0, 0.0] and [e.kind for e in d.events] == ["command_timeout", "fallback"]
    d = p.decide_free_run(4, start + 0.9, start)
    assert list(d.u) == [0.0, 0.0] and d.events == ()  # once per streak
    # step 0 before any answer is no fault; ages 1 and 2 (held), then two fallback steps
    assert (p.uncommanded_steps, p.fallback_steps) == (0, 2)
    assert dict(p.command_ages) == {1: 1, 2: 1} and p.old_command_steps == 1


def test_free_run_counts_how_old_each_integrated_command_is():
    """Issue 19: at real_time_factor 0 the commands lagged up to 97 steps and the run said
    "0 fallback step(s)". Each step's age is the step integrated minus the step its command
    answers; older than one step is an open loop in effect."""
    p = _policy(fallback="hold_last", lockstep=False)
    for k in range(1, 4):  # no answer yet after step 0: uncommanded
        p.decide_free_run(k, 0.0, 0.0)
    # the answers to states 3, 5, 1 arrive before steps 4, 5, 6; step 7 holds step 1's
    for k, answered in ((4, 3), (5, 5), (6, 1), (7, None)):  # ages 1, 0, 5, 6
        if answered is not None:
            p.offer((answered, ("a_N", "b_N"), (1.0, 2.0)))
        p.decide_free_run(k, 0.0, 0.0)
    assert p.uncommanded_steps == 3
    assert dict(p.command_ages) == {1: 1, 0: 1, 5: 1, 6: 1}
    assert p.old_command_steps == 2 and p.fallback_steps == 0


# ---- command bounds (issue 9, defect 3: a rogue 1e12 N tension was integrated) --------------

def _dumbbell_policy(fallback="hold_last", bounds="clip"):
    from tether_sim.models import build_model

    model = build_model("dumbbell3d", {})  # tension mode: tension_N in [0, tension_max_N]
    gate = CommandGate(model.input_names, fallback, limits=model.input_limits(), bounds=bounds)
    return model, CommandPolicy(gate, True, timeout_s=0.5)


def _step(policy, k, values, names=("tension_N", "thrust_out_of_plane_N")):
    policy.expect(k)
    policy.offer((k, names, values))
    return policy.decide(k)


def test_absurd_tension_is_clipped_to_the_model_limit_once_per_streak():
    model, p = _dumbbell_policy()
    limit = model.params.tension_max_N
    assert limit == 1000.0  # Dumbbell3DParams default (3.7 x the 273 N retrieval tension)
    d = _step(p, 0, (1e12, 1.0))
    assert d.from_command and d.u.tolist() == [limit, 1.0]
    assert [e.kind for e in d.events] == ["command_clipped"]
    ev = d.events[0]
    assert ev.value_names == ("tension_N", "tension_N_limit") and ev.values == (1e12, limit)
    assert "tension_N" in ev.detail and "1e+12" in ev.detail
    for k in (1, 2):  # the streak goes on: integrated clipped, not reported again
        d = _step(p, k, (1e12, 1.0))
        assert d.u.tolist() == [limit, 1.0] and d.events == ()
    d = _step(p, 3, (-5.0, 250.0))  # a tether cannot push; and a new channel joins the streak
    assert d.u.tolist() == [0.0, model.params.thrust_max_N]
    assert [e.value_names for e in d.events] == [("tension_N", "tension_N_limit",
                                                  "thrust_out_of_plane_N",
                                                  "thrust_out_of_plane_N_limit")]
    assert _step(p, 4, (200.0, 1.0)).events == ()  # in range: the streak ends
    d = _step(p, 5, (2e3, 1.0))
    assert [e.kind for e in d.events] == ["command_clipped"] and d.events[0].values == (2e3, limit)
    assert p.gate.clipped_commands == 5 and p.fallback_steps == 0


@pytest.mark.parametrize("fallback, held", [("hold_last", [200.0, 1.0]), ("zero", [0.0, 0.0])])
def test_rejected_command_applies_the_fallback_once_per_streak(fallback, held):
    _, p = _dumbbell_policy(fallback, bounds="reject")
    assert _step(p, 0, (200.0, 1.0)).u.tolist() == [200.0, 1.0]
    d = _step(p, 1, (1e12, 1.0))
    assert not d.from_command and d.u.tolist() == held
    assert [e.kind for e in d.events] == ["command_rejected", "fallback"]
    assert d.events[0].values == (1e12, 1000.0)
    d = _step(p, 2, (1e12, 1.0))
    assert d.u.tolist() == held and d.events == ()
    assert p.fallback_steps == 2 and p.gate.rejected_commands == 2
    d = _step(p, 3, (100.0, 0.0))
    assert d.from_command and d.u.tolist() == [100.0, 0.0] and d.events == ()
    _, p = _dumbbell_policy("abort", bounds="reject")
    d = _step(p, 0, (1e12, 0.0))
    assert d.u is None and [e.kind for e in d.events] == ["command_rejected", "fallback"]


class _Rogue(ControllerBase):
    """The issue's controller: 1e12 N of tension at every step."""

    name = "rogue"

    def command(self, obs):
        from tether_base.controller import Command

        return Command(("tension_N", "thrust_out_of_plane_N"), np.array([1e12, 0.0]),
                       np.zeros(2, bool), "rogue")


@pytest.mark.parametrize("bounds", ["clip", "reject"])
def test_rogue_tension_in_process_is_never_integrated_as_sent(monkeypatch, bounds):
    """Issue 9: 172 steps of a 1e12 N command took r to 2.8e12 m with no event."""
    from tether_base.run_spec import RunSpec

    text = (SCENARIOS / "retrieval.yaml").read_text()
    data = yaml.safe_load(text)
    data["run"]["command_bounds"] = bounds
    scenario = parse_scenario(yaml.safe_dump(data))
    assert scenario.run.command_bounds == bounds
    monkeypatch.setattr(RunSpec, "build_controller", lambda self, model=None: _Rogue())
    record = run_inprocess(scenario, n_steps=172)
    kinds = [e["kind"] for e in record.events]
    expected = {"clip": ["command_clipped"], "reject": ["command_rejected", "fallback"]}[bounds]
    assert [k for k in kinds if k.startswith("command_") or k == "fallback"] == expected
    # clipped: 1 kN on the 500 kg subsatellite for 172 s moves r by at most 1/2 a t^2 = 30 km;
    # rejected: hold_last of no good command holds the initial zero input (tension 0)
    r = [s["q"][2] for s in record.states]
    assert max(abs(x - r[0]) for x in r) < 0.5 * (1000.0 / 500.0) * 172.0**2
    tension = [s["tension"][0] for s in record.states[1:]]
    assert set(tension) == ({1000.0} if bounds == "clip" else {0.0})


def test_command_bounds_setting_is_checked():
    data = yaml.safe_load((SCENARIOS / "retrieval.yaml").read_text())
    assert parse_scenario(yaml.safe_dump(data)).run.command_bounds == "clip"  # the default
    data["run"]["command_bounds"] = "ignore"
    with pytest.raises(ScenarioError, match="run.command_bounds"):
        parse_scenario(yaml.safe_dump(data))


def _scenario_params():
    return [pytest.param(path, id=path.stem) for path in sorted(SCENARIOS.glob("*.yaml"))]


def _commands(scenario, model) -> np.ndarray:
    """Every command of the scenario's in-process run, a row per step in the model's input
    order; a clipped or rejected one fails here. The *_thesis variants (0.1 s control period
    over 4 orbits: 35 s each through run_inprocess on a slow machine) go through the compiled
    loop, whose commands equal run_inprocess's (tests/test_batch.py)."""
    names = list(model.input_names)
    if scenario.name.endswith("_thesis"):
        result = run_compiled(model, scenario.build_controller(model),
                              build_plant(scenario, model).x,
                              scenario.run.control_period_s, scenario.run.n_steps,
                              scenario.run.integrator)
        assert result.clipped_commands == 0
        return np.asarray(result.commands, float)
    record = run_inprocess(scenario)
    assert not [e for e in record.events if e["kind"] in ("command_clipped", "command_rejected")]
    return np.array([[cmd["values"][list(cmd["channel_names"]).index(n)] for n in names]
                     for cmd in record.commands])


@pytest.mark.parametrize("path", _scenario_params())
def test_no_shipped_scenario_command_reaches_the_model_limits(path):
    """The limits are physical, not tuned: every paper scenario stays well inside them (at most
    half of each limit), so none is clipped and every in-process run is unchanged."""
    scenario = load_scenario(path)
    model = scenario.build_model()
    low, high = model.input_limits()
    commands = _commands(scenario, model)  # none for an uncontrolled scenario
    for step, u in enumerate(commands):
        assert np.all(u >= low) and np.all(u <= high), (step, u)
        assert np.all(np.abs(u) <= 0.5 * high), (step, u)


# ---- boundaries -----------------------------------------------------------------------------

def _imports(package: str) -> set[tuple[str, str]]:
    """(file, imported top-level package) of every import statement under a package."""
    found = set()
    for path in (REPO / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {(path.name, a.name.split(".")[0]) for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                found.add((path.name, node.module.split(".")[0]))
    return found


@pytest.mark.parametrize("package, forbidden", [
    ("tether_sim", {"tether_control"}),
    ("tether_control", {"tether_sim"}),
    ("tether_base", {"tether_sim", "tether_control"}),
])
def test_packages_import_only_the_base_and_the_contract(package, forbidden):
    bad = sorted((f, m) for f, m in _imports(package) if m in forbidden)
    assert not bad, f"{package} imports {bad}"


def test_no_caller_probes_a_model_with_hasattr():
    offenders = []
    for package in ("tether_sim", "tether_control", "tether_base"):
        for path in (REPO / package).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                        and node.func.id in ("hasattr", "getattr") and node.args
                        and "model" in ast.unparse(node.args[0])):
                    offenders.append(f"{path.relative_to(REPO)}:{node.lineno}: {ast.unparse(node)}")
    assert not offenders, offenders


def test_readers_of_a_topic_count_the_run_s_subscribers():
    """A controller's peer_ready waits for this many matched readers of its commands (the sim
    and the recorder): the graph showed the sim's reader before the recorder's, and a hybrid
    chain's log lost its first 874 commands (seen in a fresh-clone CI run)."""
    from tether_base.scenario import load_scenario

    wiring = load_scenario(REPO / "config/scenarios/retrieval.yaml").wiring
    assert wiring.readers_of("/tether/command") == 2  # sim, recorder
    assert wiring.readers_of("/tether/state") == 2  # the controller, the recorder
    assert wiring.readers_of("/no/such/topic") == 0
