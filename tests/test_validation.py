"""tether_base.validation: one set of rules for every parameter, and the rules through the real
entry points (scenario files, params dataclasses)."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from tether_base.errors import ParameterError
from tether_base.validation import (boolean, check_fields, choice, describe_range, field_prefix,
                                    finite_vector, integer, number)

NAN, INF = math.nan, math.inf

# (id, check(value), field, allowed range in words, a value the rule accepts, what it returns,
#  the rejected values); True/False, nan, a string and a negative are in every list, inf in every
#  list except where the caller declared inf meaningful
RULES = [
    ("positive kg", lambda v: number("model.params.subsatellite_mass_kg", v, gt=0, unit="kg"),
     "model.params.subsatellite_mass_kg", "a finite number > 0 kg", 500, 500.0,
     [True, False, NAN, INF, -INF, "500", -5.0, 0, None]),
    ("non-negative gain", lambda v: number("controller.params.gains.k3", v, ge=0),
     "controller.params.gains.k3", "a finite number >= 0", 0, 0.0,
     [True, False, NAN, INF, "2.85", -1e-12]),
    ("interval", lambda v: number("orbit.eccentricity", v, ge=0, lt=1),
     "orbit.eccentricity", "a finite number in [0, 1)", 0.5, 0.5,
     [True, False, NAN, INF, "0.1", -0.1, 1.0]),
    ("unlimited allowed", lambda v: number("controller.params.thrust_max_N", v, gt=0,
                                           allow_inf=True, unit="N"),
     "controller.params.thrust_max_N", "a number > 0 N (inf allowed)", INF, INF,
     [True, False, NAN, -INF, "inf", -5.0, 0.0]),
    ("integer", lambda v: integer("run.integrator.max_steps_per_period", v, ge=1),
     "run.integrator.max_steps_per_period", "an integer >= 1", np.int64(7), 7,
     [True, False, NAN, INF, "7", -1, 0, 7.0]),
    ("vector element", lambda v: finite_vector("length_profile.phases[0]", [1.0, v], 2, ge=0,
                                               unit="m").tolist()[1],
     "length_profile.phases[0][1]", "a finite number >= 0 m", 3, 3.0,
     [True, False, NAN, INF, "3", -3.0]),
]
CASES = [(r[0], r[1], r[2], r[3], bad) for r in RULES for bad in r[6]]


@pytest.mark.parametrize("name, check, field, allowed, bad", CASES,
                         ids=[f"{c[0]}-{c[4]!r}" for c in CASES])
def test_rejected_with_field_and_range(name, check, field, allowed, bad):
    with pytest.raises(ParameterError) as err:
        check(bad)
    assert err.value.field == field
    assert f"{field} = {bad!r} is not allowed: must be {allowed}" in str(err.value)


@pytest.mark.parametrize("name, check, good, expected", [(r[0], r[1], r[4], r[5]) for r in RULES],
                         ids=[r[0] for r in RULES])
def test_accepted_and_normalised(name, check, good, expected):
    got = check(good)
    assert got == expected and type(got) is type(expected)  # ints come back as float for floats


@pytest.mark.parametrize("bad", [True, "winch", 1, None, ["tension"], {"tension": 1}])
def test_choice(bad):
    assert choice("reel_mode", "rate", ("tension", "rate")) == "rate"
    with pytest.raises(ParameterError, match=r"^reel_mode = .* must be one of 'tension', 'rate'$"):
        choice("reel_mode", bad, ("tension", "rate"))


@pytest.mark.parametrize("bad", [1, 0, 1.0, "true", None])
def test_boolean(bad):
    assert boolean("record.overwrite", False) is False
    with pytest.raises(ParameterError, match=r"^record\.overwrite = .* must be true or false$"):
        boolean("record.overwrite", bad)


@pytest.mark.parametrize("bad", [3.0, "abc", [1.0, 2.0, 3.0], [], [[1.0, 2.0], [3.0]],
                                 {"a": 1.0}])
def test_vector_shape(bad):
    with pytest.raises(ParameterError, match=r"^lengths_m = .* must be 2 finite numbers$"):
        finite_vector("lengths_m", bad, 2)


def test_yaml_text_number_gets_a_hint():
    # PyYAML (YAML 1.1) reads 1e-9 without a decimal point as the string '1e-9'
    with pytest.raises(ParameterError, match="decimal point"):
        number("controller.params.offset_force_weight", yaml.safe_load("w: 1e-9")["w"], gt=0)
    with pytest.raises(ParameterError) as err:
        number("x", "soon", gt=0)
    assert "decimal point" not in str(err.value)


@pytest.mark.parametrize("bounds, words", [
    ({"gt": 0, "unit": "kg"}, "> 0 kg"), ({"ge": 0.0}, ">= 0"), ({"lt": 1.5}, "< 1.5"),
    ({"ge": 0, "lt": 1}, "in [0, 1)"), ({"gt": 0, "le": 1e10, "unit": "s"}, "in (0, 1e+10] s"),
    ({"unit": "m"}, "(m)"), ({}, ""),
])
def test_describe_range(bounds, words):
    assert describe_range(**bounds) == words


@dataclasses.dataclass(frozen=True)
class _Params:
    mass_kg: float = 1.0
    limit_N: float | None = None
    count: int = 1

    def __post_init__(self):
        c = check_fields(self, "model.params.")
        c.number("mass_kg", gt=0, unit="kg")
        c.number("limit_N", gt=0, allow_inf=True, optional=True, unit="N")
        c.integer("count", ge=1)


def test_check_fields_normalises_and_names():
    p = _Params(mass_kg=3, limit_N=None)
    assert p.mass_kg == 3.0 and type(p.mass_kg) is float and p.limit_N is None
    with pytest.raises(ParameterError, match=r"^model\.params\.limit_N = nan "):
        _Params(limit_N=NAN)
    with pytest.raises(ParameterError, match=r"^model\.params\.count = True .*an integer >= 1"):
        _Params(count=True)


def test_field_prefix():
    with pytest.raises(ParameterError) as err, field_prefix("model.params"):
        number("orbit.eccentricity", 1.5, ge=0, lt=1)
    assert err.value.field == "model.params.orbit.eccentricity"
    assert err.value.allowed == "a finite number in [0, 1)"
    with pytest.raises(ParameterError) as err, field_prefix("model.params"):
        number("model.params.subsatellite_mass_kg", -1.0, gt=0)
    assert err.value.field == "model.params.subsatellite_mass_kg"  # not prefixed twice


# ---- through the real entry points -------------------------------------------------------------
RETRIEVAL = Path(__file__).parent.parent / "config" / "scenarios" / "retrieval.yaml"


def _parse(edit):
    from tether_base.scenario import parse_scenario

    data = yaml.safe_load(RETRIEVAL.read_text())
    edit(data)
    return parse_scenario(yaml.safe_dump(data))


@pytest.mark.parametrize("edit, field, allowed", [
    (lambda d: d["model"]["params"].update(subsatellite_mass_kg=True),
     "model.params.subsatellite_mass_kg", "a finite number in [0.001, 100000] kg"),
    (lambda d: d["model"]["params"]["orbit"].update(eccentricity=NAN),
     "model.params.orbit.eccentricity", "a finite number in [0, 1)"),
    (lambda d: d["controller"]["params"].update(
        gains={"k1": 0.93, "k2": 2e-4, "k3": NAN, "k4": 1.8}),
     "controller.params.gains.k3", "a finite number >= 0"),
    (lambda d: d["controller"]["params"].update(target_length_m=INF),
     "controller.params.target_length_m", "a finite number in (0, 1e+08] m"),
    (lambda d: d["run"].update(control_period_s=True), "run.control_period_s",
     "a finite number in (0, 1e+12] s"),
    (lambda d: d["run"].update(integrator={"max_steps_per_period": 10.5}),
     "run.integrator.max_steps_per_period", "an integer > 0"),
    (lambda d: d["initial_state"].update(r_m="100000"), "initial_state.r_m",
     "a finite number (text, not a number: write it without quotes)"),
    (lambda d: d.update(impulses=[{"time_s": 10.0, "deltas": {"theta_dot": INF}}]),
     "impulses[0].deltas.theta_dot", "a finite number"),
    (lambda d: d.update(impulses=[{"time_s": 10.0, "deltas": {"theta_dot": NAN}}]),
     "impulses[0].deltas.theta_dot", "a finite number"),
    # (a law value is the spec's, not a node parameter: only the law's own range applies)
    (lambda d: d["controller"]["params"].update(tension_max_N=-1.0),
     "controller.params.tension_max_N", "a number > 0 N (inf allowed)"),
    (lambda d: d["run"].update(max_steps=0), "run.max_steps",
     "an integer in [1, 4611686018427387904]: control periods per run"),
    (lambda d: d["run"].update(real_time_factor=1e-7), "run.real_time_factor",
     "a finite number in [1e-06, 1e+12]: sim s per wall s; or 0 = as fast as possible"),
    (lambda d: d.update(record={"topics": "/clock"}), "record.topics",
     "a non-empty list of topic names from ['/clock', '/tether/command', '/tether/estimate', "
     "'/tether/events', '/tether/measurement', '/tether/model', '/tether/state'] or "
     "/tether/command/<controller>"),
], ids=["mass-true", "eccentricity-nan", "k3-nan", "target-inf", "period-true", "steps-float",
        "r-string", "impulse-inf", "impulse-nan", "tension-negative", "max-steps-zero",
        "rtf-tiny", "topics-string"])
def test_scenario_names_the_field(edit, field, allowed):
    with pytest.raises(ParameterError) as err:
        _parse(edit)
    assert err.value.field == field
    assert err.value.allowed == allowed


def test_an_unknown_initial_state_key_is_named_as_written_with_the_model_s_keys():
    """The keys come from the model's own table (initial_state_keys, docs/scenario_keys.md);
    before, a typo gave Python's 'unexpected keyword argument' for the converted name."""
    from tether_base.errors import ScenarioError

    with pytest.raises(ParameterError) as err:
        _parse(lambda d: d["initial_state"].update(thetta_deg=3.0))
    assert err.value.field == "initial_state.thetta_deg"
    assert "'theta_rad'" in err.value.allowed and "'r_m'" in err.value.allowed
    with pytest.raises(ScenarioError, match="initial_state.r_m is required for dumbbell3d"):
        _parse(lambda d: d["initial_state"].pop("r_m"))


def test_scenario_unlimited_thrust_stays_allowed():
    s = _parse(lambda d: d["controller"]["params"].update(thrust_max_N=INF, tension_max_N=INF))
    params = s.build_controller().params
    assert params.thrust_max_N == INF and params.tension_max_N == INF


def test_dataclasses_share_the_rules():
    from tether_control.elevator_lqr import ElevatorLqrParams
    from tether_control.lyapunov import LyapunovGains
    from tether_sim.core.integrator import IntegratorSettings
    from tether_sim.models.elevator import ElevatorParams

    assert ElevatorLqrParams(thrust_max_N=INF).thrust_max_N == INF  # inf: no limit
    with pytest.raises(ParameterError, match=r"^controller\.params\.degree_of_stability = inf "):
        ElevatorLqrParams(degree_of_stability=INF)
    with pytest.raises(ParameterError, match=r"^controller\.params\.gains\.k2 = True "):
        LyapunovGains(k1=1.0, k2=True, k3=1.0, k4=1.0)
    with pytest.raises(ParameterError, match=r"^run\.integrator\.max_steps_per_period = True "):
        IntegratorSettings(max_steps_per_period=True)
    with pytest.raises(ParameterError, match=r"^station_inertia_xy_kg_m2 = nan .*\(kg m\^2\)"):
        ElevatorParams(station_inertia_xy_kg_m2=NAN)
    assert type(ElevatorParams(station_mass_kg=200000).station_mass_kg) is float


def test_elevator_length_profile_records_reject_booleans_and_bad_lengths():
    """The profile's records go through the same rules (YAML `true` is not 1 m)."""
    from tether_base.errors import ParameterError
    from tether_sim.models.elevator.config import build

    record = [0.0, 500.0, 0.0, 0.0, 0.0, 500.0, 0.0, 0.0, 0.0]
    build({"tether_length_m": 1000.0, "length_profile": {"phases": [record]}})  # valid
    with pytest.raises(ParameterError, match=r"phases\[0\]"):
        build({"tether_length_m": 1000.0, "length_profile": {"phases": [[True] + record[1:]]}})
    with pytest.raises(ParameterError, match="length_profile.constant"):
        build({"tether_length_m": 1000.0, "length_profile": {"constant": [500.0, -1.0]}})


@pytest.mark.parametrize("text, problem", [
    ("name: a\nname: b\n", "line 2, column 1: duplicate key 'name'"),
    ("name: x\nrun: {mode: lockstep, mode: free_run}\n", "duplicate key 'mode'"),
    ("a: &x [1, 2]\nb: *x\n", "anchor &x is not allowed"),
    ("a: " + "[" * 60 + "]" * 60 + "\n", "nested deeper than 50 levels"),
    ("a: " + "[" * 100000 + "]" * 100000 + "\n", "nested deeper than 50 levels"),
], ids=["duplicate", "duplicate-nested", "alias", "nested", "very-nested"])
def test_strict_yaml_loader(text, problem):
    from tether_base.errors import ScenarioError
    from tether_base.scenario_yaml import load_yaml
    from tether_base.scenario import parse_scenario

    with pytest.raises(ScenarioError) as err:
        load_yaml(text, "s.yaml")
    assert str(err.value).startswith("s.yaml: malformed YAML at ") and problem in str(err.value)
    assert "\n" not in str(err.value)
    with pytest.raises(ScenarioError, match="malformed YAML"):
        parse_scenario(text, "s.yaml")


def test_record_topics_accept_a_list_of_known_topics():
    s = _parse(lambda d: d.update(record={"topics": ["/tether/state", "/tether/command/lyapunov"]}))
    assert s.record_topics == ("/tether/state", "/tether/command/lyapunov")
    assert _parse(lambda d: None).run.max_steps == 10_000_000


def test_the_run_spec_round_trips_through_its_file(tmp_path):
    """What the runner writes (run_spec.json) is what every node reads: the same spec."""
    from tether_base.run_spec import RunSpec
    from tether_base.scenario import load_scenario

    for name in ("retrieval.yaml", "elevator_retrieval_hybrid_1km.yaml"):
        spec = load_scenario(RETRIEVAL.parent / name)
        back = RunSpec.read(spec.write(tmp_path / "run_spec.json"))
        assert back == spec and back.to_dict() == spec.to_dict()
        assert len(spec.run_id) == 32 and back.wiring.command_node == spec.wiring.command_node


def test_a_file_that_is_no_run_spec_is_refused_by_name(tmp_path):
    from tether_base.errors import ScenarioError
    from tether_base.run_spec import RunSpec

    path = tmp_path / "run_spec.json"
    path.write_text('{"format": 99}')
    with pytest.raises(ScenarioError, match=r"run_spec\.json: not a TetherSim run spec"):
        RunSpec.read(path)
    with pytest.raises(ScenarioError, match="cannot read run spec"):
        RunSpec.read(tmp_path / "missing.json")


def test_a_run_by_a_node_of_your_own_is_named_for_it():
    """Issue 19: folders and figures kept the scenario's name (platform_transient_lqr) when a
    user's node controlled the run; now they name the node (the figures: those that answered)."""
    from tether_base.scenario import load_scenario, parse_scenario, with_external_controller
    from tether_sim.cli import _figure_title

    own = load_scenario(RETRIEVAL.parent / "platform_transient_lqr.yaml")
    assert own.run_label == "platform_transient_lqr" and own.external_node is None
    assert _figure_title(own, {"answered_by": {"lqr_controller": 5}}) == own.name
    external = parse_scenario(with_external_controller(own, "my_pd").source_yaml)  # as logged
    assert external.run_label == "platform_transient_lqr-by-my_pd"
    assert _figure_title(external, {"answered_by": {"my_pd": 5}}) == \
        "platform_transient_lqr controlled by my_pd"
    assert _figure_title(external, {"answered_by": {}}).endswith("by my_pd (no answer)")
