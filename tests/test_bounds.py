"""Every bad value named (issue 20, item 5): a physical value outside the bound where its model
breaks, a mapping key that is not a name, a number beyond the float range and a name too long
for a file are refused before anything runs, naming the field, the value and the range.

Each defect test failed on the code before (43777d8, checked by running this file there):
theta_deg 1e300 and r_m 1e-300 passed `check`, `{5: 3}` and a null key were "run failed:
AttributeError" (exit 1), a 400-digit integer was "invalid scenario: OverflowError", a
300-character name passed `check` and `new_run_folder` raised "File name too long", a pumping
tether starting at min_length_m passed `check`. The command line is the repository's
(`python -m tether_sim.cli`, as the other command-line tests run it).
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "config" / "scenarios"
RETRIEVAL = SCENARIOS / "retrieval.yaml"
BIG = int("9" * 400)  # a 400-digit integer: float() of it raises OverflowError


def _edited(tmp_path: Path, edit, base: Path = RETRIEVAL, name: str = "bad.yaml") -> Path:
    data = yaml.safe_load(base.read_text())
    edit(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _cli(*args, cwd=REPO) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tether_sim.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def _refused(proc: subprocess.CompletedProcess) -> str:
    """The one stderr line of a command refused with exit 2."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tethersim: error: "), proc.stderr
    assert "Traceback" not in proc.stderr and "run failed" not in proc.stderr
    return lines[0]


def _parse(edit, base: Path = RETRIEVAL):
    from tether_base.scenario import parse_scenario

    data = yaml.safe_load(base.read_text())
    edit(data)
    return parse_scenario(yaml.safe_dump(data, sort_keys=False))


# ---- physical values: over the command line --------------------------------------------------
def test_theta_deg_1e300_is_refused_by_check_naming_the_key_value_and_range(tmp_path):
    """Before: accepted, and theta stayed at one value for the whole run (theta + dtheta ==
    theta). Range: one turn either way (dumbbell3d/bounds.py, tether_base.bounds.angle)."""
    path = _edited(tmp_path, lambda d: d["initial_state"].update(theta_deg=1e300))
    line = _refused(_cli("check", path))
    assert "initial_state.theta_deg = 1e+300" in line
    assert "[-360, 360] deg" in line and "one turn" in line


def test_the_angle_bound_keeps_theta_resolved():
    """The reason of the bound, in closed form: the spacing of floats at x is ulp(x) ~ 2.2e-16
    |x|. At one turn a step of 1e-12 rad still moves theta; at 1e300 rad (ulp 1.5e284) no
    step a run takes does."""
    assert 2 * math.pi + 1e-12 != 2 * math.pi
    assert math.ulp(2 * math.pi) < 1e-15
    assert 1e300 + 1e3 == 1e300 and math.ulp(1e300) > 1e284


def test_r_m_1e_minus_300_is_refused_by_check(tmp_path):
    """Before: passed check, then the run died with ZeroDivisionError. Range: from 1 m (about
    the subsatellite's own size) to 1e8 m (dumbbell3d/bounds.py)."""
    path = _edited(tmp_path, lambda d: d["initial_state"].update(r_m=1e-300))
    line = _refused(_cli("check", path))
    assert "initial_state.r_m = 1e-300" in line and "[1, 1e+08] m" in line


@pytest.mark.parametrize("key", [5, None], ids=["int", "null"])
def test_an_initial_state_key_that_is_not_a_name_is_refused_by_check(tmp_path, key):
    """Before: "run failed: AttributeError: 'int' object has no attribute 'endswith'", exit 1."""
    path = _edited(tmp_path, lambda d: d["initial_state"].update({key: 3}))
    line = _refused(_cli("check", path))
    assert f"initial_state: key {key!r} is not a name" in line


def test_a_300_character_name_is_refused_by_check_and_run(tmp_path):
    """Before: check passed, run failed "OSError: File name too long" (NAME_MAX 255 bytes)."""
    path = _edited(tmp_path, lambda d: d.update(name="a" * 300))
    line = _refused(_cli("check", path))
    assert "(300 characters): must be at most 100 characters" in line
    out = tmp_path / "runs"
    line = _refused(_cli("run", path, "--inprocess", "--out", out))
    assert "at most 100 characters" in line and "OSError" not in line
    assert not out.exists() or not any(out.iterdir())  # nothing made before the refusal


def test_a_100_character_name_runs_to_the_end(tmp_path):
    """The longest name allowed (scenario_yaml.MAX_NAME_CHARS) names a folder and a log that
    fit: a short run completes (exit 0) with <name>.mcap in its folder."""
    name = "n" * 100

    def edit(d):
        d["name"] = name
        d["run"].pop("duration_orbits", None)
        d["run"]["duration_s"] = 5.0
        d["expect"] = []

    path = _edited(tmp_path, edit)
    out = tmp_path / "runs"
    proc = _cli("run", path, "--inprocess", "--out", out)
    assert proc.returncode == 0, proc.stderr
    (folder,) = out.iterdir()
    assert folder.name.startswith(name) and (folder / f"{name}.mcap").is_file()


# ---- physical values and numbers: through the reader --------------------------------------
@pytest.mark.parametrize("section, key, field, allowed", [
    ("initial_state", "r_m", "initial_state.r_m", "in [1, 1e+08] m"),
    ("initial_state", "theta_deg", "initial_state.theta_deg", "in [-360, 360] deg"),
    ("model.params", "subsatellite_mass_kg", "model.params.subsatellite_mass_kg",
     "in [0.001, 100000] kg"),
    ("run", "control_period_s", "run.control_period_s", "in (0, 1e+12] s"),
], ids=["r_m", "theta_deg", "mass", "control_period"])
def test_an_integer_beyond_the_float_range_is_named_not_an_overflow(section, key, field, allowed):
    """Before: "invalid scenario: OverflowError: int too large to convert to float"."""
    from tether_base.errors import ParameterError

    def edit(d):
        node = d
        for part in section.split("."):
            node = node[part]
        node[key] = BIG

    with pytest.raises(ParameterError) as err:
        _parse(edit)
    assert err.value.field == field and err.value.value == BIG
    assert allowed in err.value.allowed and "beyond the float range" in err.value.allowed
    assert "Overflow" not in str(err.value)


@pytest.mark.parametrize("edit, named", [
    (lambda d: d["model"]["params"].update({7: 500.0}), "model.params: key 7"),
    (lambda d: d["controller"]["params"].update({None: 1.0}), "controller.params: key None"),
    (lambda d: d["run"].update({3: 1}), "run: key 3"),
    (lambda d: d["model"]["params"]["orbit"].update({True: 1}), "model.params.orbit: key True"),
    (lambda d: d["expect"][0].update({1.5: "x"}), "expect[0]: key 1.5"),
    (lambda d: d.update({5: "x"}), "top-level key 5"),
], ids=["model-params", "controller-params-null", "run", "nested-bool", "expect", "top-level"])
def test_every_key_that_is_not_a_name_is_named_with_its_section(edit, named):
    """Before: unknown-field errors for some, AttributeError or TypeError (sorted() of mixed
    keys) for others."""
    from tether_base.errors import ScenarioError

    with pytest.raises(ScenarioError, match=re.escape(named) + " is not a"):
        _parse(edit)


def test_a_start_past_the_run_ending_event_is_refused():
    """pumping ends a run where l reaches min_length_m (10 m by default); the plant finds that
    event where its margin turns from > 0 to <= 0, so a run starting at l = min_length_m
    integrated on to a non-finite state. Now check refuses it, with the model's own words."""
    from tether_base.errors import ScenarioError

    base = SCENARIOS / "pumping_mission.yaml"
    with pytest.raises(ScenarioError, match="the run would end where it starts.*min_length_m"):
        _parse(lambda d: d["initial_state"].update(l_m=10.0), base)
    _parse(lambda d: d["initial_state"].update(l_m=10.5), base)  # just above: a run


# ---- the tables -------------------------------------------------------------------------------
@pytest.mark.parametrize("model_name, path, value, words", [
    ("dumbbell3d", "initial_state.theta_deg", 1e300, "in [-360, 360] deg"),
    ("dumbbell3d", "initial_state.theta_rad", 7.0, "in [-6.28319, 6.28319] rad"),
    ("dumbbell3d", "initial_state.phi_deg", 90.0, "in (-90, 90) deg"),
    ("dumbbell3d", "initial_state.theta_dot_deg_s", 600.0, "in [-572.958, 572.958] deg/s"),
    ("dumbbell3d", "model.params.orbit.eccentricity", 1.0, "in [0, 1)"),
    ("dumbbell3d", "model.params.subsatellite_mass_kg", -5.0, "in [0.001, 100000] kg"),
    ("pumping", "initial_state.l_m", 1e-300, "in [0.001, 1e+12] m"),
    ("pumping", "model.params.mass_factor", 1e-300, "in [1e-06, 1e+06]"),
    ("elevator", "initial_state.time_s", 1e300, "in [-1e+12, 1e+12] s"),
    ("elevator", "model.params.length_profile.crawl.exponential_fraction", 0.5, "in (0, 0.5)"),
    ("platform3d", "initial_state.delta_phi_deg", 400.0, "in [-360, 360] deg"),
    ("multitether", "initial_state.tether_length_m", 1e-300, "in [0.001, 1e+07] m"),
])
def test_check_path_value_names_the_path_value_and_range(model_name, path, value, words):
    """The campaign spec's check of a value before a case runs (ranges from the models'
    bounds.py; the degree forms converted from the _rad bound: 10 rad/s = 572.958 deg/s)."""
    from tether_base.bounds import BoundError
    from tether_base.path_bounds import check_path_value
    from tether_base.errors import ParameterError, ScenarioError

    with pytest.raises(BoundError) as err:
        check_path_value(model_name, path, value)
    assert isinstance(err.value, ScenarioError) and isinstance(err.value, ParameterError)
    assert err.value.field == path and err.value.value == value
    assert err.value.allowed.startswith(f"a finite number {words}")
    assert f"{path} = {value!r}" in str(err.value)


def test_check_path_value_is_quiet_where_it_has_no_bound_and_cheap():
    """Tolerant (no bound, an unknown model or key: nothing) and cheap: no model is built and
    numba is not imported (a fresh interpreter, so no other test's imports count)."""
    probe = (
        "import sys\n"
        "from tether_base.path_bounds import bound_of_path, check_path_value\n"
        "check_path_value('dumbbell3d', 'initial_state.theta_deg', 5.0)\n"
        "check_path_value('dumbbell3d', 'run.duration_orbits', 1e300)\n"
        "check_path_value('dumbbell3d', 'initial_state.no_such_key_m', 1e300)\n"
        "check_path_value('dumbbell3d', 'controller.params.k1', -1.0)\n"
        "check_path_value('no_such_model', 'initial_state.theta_deg', 1e300)\n"
        "assert bound_of_path('dumbbell3d', 'model.params.orbit.no_such') is None\n"
        "for m in ('dumbbell3d', 'elevator', 'platform3d', 'pumping', 'multitether'):\n"
        "    assert bound_of_path(m, 'initial_state.x') is None\n"
        "    check_path_value(m, 'model.params.no_such_field', 1.0)\n"
        "assert 'numba' not in sys.modules, 'numba imported'\n"
    )
    proc = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


def _leaves(node, path=()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, path + (key,))
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield ".".join(map(str, path)), node


def test_every_shipped_scenario_and_campaign_value_is_within_its_bounds():
    """No bound makes a shipped scenario or a campaign's listed or grid values invalid."""
    from tether_base.path_bounds import check_path_value

    for path in sorted(SCENARIOS.glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        model = data["model"]["name"]
        for key, value in _leaves({"initial_state": data.get("initial_state") or {},
                                   "model": {"params": data["model"].get("params") or {}}}):
            check_path_value(model, key, value)
    for path in sorted((REPO / "config" / "campaigns").glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        base = yaml.safe_load((path.parent / data["base_scenario"]).read_text())
        for p in data.get("parameters") or []:
            names = p.get("paths") or [p["path"]]
            rows = p.get("values") or [v for v in (p.get("start"), p.get("stop")) if v is not None]
            for row in rows:
                for name, value in zip(names, row if isinstance(row, list) else [row]):
                    check_path_value(base["model"]["name"], name, value)


@pytest.mark.parametrize("build, kwargs, field", [
    ("dumbbell3d", {"r_m": 1e-300}, "initial_state.r_m"),
    ("dumbbell3d", {"r_m": 1e3, "theta_rad": 1e300}, "initial_state.theta_rad"),
    ("pumping", {"r_m": 8e6, "l_m": 1e5, "theta_rad": 2.0}, "initial_state.theta_rad"),
    ("elevator", {"time_s": 1e300}, "initial_state.time_s"),
    ("platform3d", {"delta_theta_rad": 100.0}, "initial_state.delta_theta_rad"),
    ("multitether", {"tether_length_m": 1e-300}, "initial_state.tether_length_m"),
])
def test_a_model_checks_its_initial_state_by_its_table(build, kwargs, field):
    """From Python too (a campaign's fast path calls initial_state without the reader)."""
    from tether_base.bounds import BoundError
    from tether_base.registry import build_model

    model = build_model(build, {})
    with pytest.raises(BoundError) as err:
        model.initial_state(**kwargs)
    assert err.value.field == field


def test_the_scenario_keys_page_shows_the_bounds():
    from tether_sim.scenario_keys import keys_markdown

    page = keys_markdown()
    assert ("| `theta_rad` | 0.0 | in [-6.28319, 6.28319] rad (in [-360, 360] deg) | one turn"
            in page)
    assert "| `r_m` | required | in [1, 1e+08] m |" in page
    assert "| `orbit.eccentricity` | in [0, 1) | a closed orbit" in page


# ---- run folders ------------------------------------------------------------------------------
def test_a_run_folder_is_named_safely_from_any_label(tmp_path):
    """Before: a 300-character label raised OSError (File name too long). A long label is cut
    and ends in a digest, so two long labels with the same first 120 characters stay two."""
    from tether_sim.run_folders import MAX_LABEL_CHARS, folder_label, new_run_folder

    long_a, long_b = "x" * 300, "x" * 299 + "y"
    assert folder_label(long_a) != folder_label(long_b)  # the digests of the whole differ
    assert len(folder_label(long_a)) == MAX_LABEL_CHARS
    for label in (long_a, long_b):
        partial, final = new_run_folder(tmp_path, label)
        assert partial.is_dir() and partial.name.startswith(folder_label(label) + "-")
        assert len(partial.name.encode()) <= 255 and final.parent == tmp_path
    odd, _ = new_run_folder(tmp_path, "../a b/ü")
    assert odd.parent == tmp_path and odd.name.startswith("___a_b__-")


@pytest.mark.parametrize("model_name", ["dumbbell3d", "elevator", "platform3d", "pumping",
                                        "multitether"])
def test_every_initial_state_key_has_a_bound_and_every_bound_a_key(model_name):
    """The table and the model's keys (initial_state_keys, docs/scenario_keys.md) agree, so
    no key a scenario may give escapes its bound and no bound is for a key that is not one."""
    from tether_base.path_bounds import model_bounds
    from tether_base.registry import build_model

    model = build_model(model_name, {})
    assert model.bounds is model_bounds(model_name)  # the class and the PLUG: one table
    assert set(model.initial_state_bounds()) == set(model.initial_state_keys())


def test_a_bound_error_crosses_processes():
    """Pickled and back with its field, value and range (a campaign worker raises it)."""
    import pickle

    from tether_base.bounds import BoundError

    back = pickle.loads(pickle.dumps(BoundError("initial_state.r_m", 1e-300, "> 0 m")))
    assert (back.field, back.value, back.allowed) == ("initial_state.r_m", 1e-300, "> 0 m")
    assert str(back) == "initial_state.r_m = 1e-300 is not allowed: must be > 0 m"


# ---- the fault campaign's findings (bench/faults_scenarios.py, mutation `extreme`) -------------
# Each failed before its fix (checked on the code before the commit that added it): check passed
# the value and the run broke (F5, F6), or the refusal named another field (F7, multitether) or
# gave the wrong advice (F8).
ELEVATOR_CRAWL = SCENARIOS / "elevator_retrieval_uncontrolled_1ms.yaml"
ELEVATOR_DAMPER = SCENARIOS / "elevator_retrieval_damper_5ms.yaml"
ELEVATOR_LQR = SCENARIOS / "elevator_stationkeeping_thruster_500m.yaml"
ELEVATOR_HYBRID = SCENARIOS / "elevator_retrieval_hybrid_1km.yaml"
_MASS = "in [1, 1e+12] kg"


def _set_path(data, dotted: str, value) -> None:
    """data[a][b][i] = value for 'a.b[i]'."""
    keys = [int(k) if k.isdigit() else k for k in re.findall(r"[^.\[\]]+", dotted)]
    node = data
    for key in keys[:-1]:
        node = node[key]
    node[keys[-1]] = value


@pytest.mark.parametrize("base, path, value, words", [
    (ELEVATOR_HYBRID, "model.params.length_profile.crawl.max_speed_m_s", 1e-300,
     "in [0.01, 20] m/s"),
    (ELEVATOR_CRAWL, "model.params.length_profile.crawl.max_speed_m_s", 1e300, "in [0.01, 20] m/s"),
    (ELEVATOR_DAMPER, "model.params.nutation_damper.damping", 1e300, "in [0, 10000]"),
    (ELEVATOR_DAMPER, "model.params.nutation_damper.stiffness", 1e300, "in [0, 1e+08]"),
    (ELEVATOR_LQR, "model.params.elevator_mass_kg", 1e-300, _MASS),
    (ELEVATOR_LQR, "model.params.elevator_mass_kg", 1e300, _MASS),
    (ELEVATOR_LQR, "model.params.platform_mass_kg", 1e-300, _MASS),
    (ELEVATOR_LQR, "model.params.platform_mass_kg", 1e300, _MASS),
    (ELEVATOR_LQR, "model.params.length_profile.constant[0]", 1e-300, "in [1, 100000] m"),
    (ELEVATOR_HYBRID, "model.params.tether_length_m", 1e300, "in [2, 100000] m"),
], ids=["crawl-speed-tiny", "crawl-speed", "damping", "stiffness", "elevator-tiny", "elevator-huge",
        "platform-tiny", "platform-huge", "constant-tiny", "hybrid-tether-length"])
def test_f5_an_elevator_value_the_model_breaks_on_is_refused_by_check(tmp_path, base, path,
                                                                      value, words):
    """F5. Before: check passed each, and the run failed: a non-finite state at step 0 (crawl
    speed, damper), no first step after 10 minutes (the hybrid's LQR schedule over a crawl at
    1e-300 m/s), 'Singular matrix' (a 1e-300 kg elevator), or exit 2 only at run time from
    the LQR design ('must be a stabilisable sampled system'; the hybrid's 1e300 m tether: 'a
    matrix with NaN or inf entries'). Now check names the field as written and its range."""
    path_file = _edited(tmp_path, lambda d: _set_path(d, path, value), base)
    line = _refused(_cli("check", path_file))
    assert f"{path} = {value!r}" in line and words in line, line
    assert "length_profile.phases" not in line and "crawl.tether_length_m" not in line


@pytest.mark.parametrize("path, value, words", [
    ("model.params.subsatellite_mass_kg", 1e308, "in [0.001, 100000] kg"),
    ("model.params.subsatellite_mass_kg", 1e300, "in [0.001, 100000] kg"),
    ("model.params.tether_axial_stiffness_N", 1e300, "in (0, 1e+10] N"),
], ids=["mass-1e308", "mass-1e300", "stiffness-1e300"])
def test_f6_a_dumbbell_mass_or_stiffness_past_its_ceiling_is_refused(tmp_path, path, value,
                                                                     words):
    """F6, F11. Before: the dumbbell's mass and EA were bounded below only (gt=0): a 1e308 kg
    subsatellite passed check and over ROS 2 the controller's commands were non-finite."""
    base = SCENARIOS / "deployment.yaml"
    line = _refused(_cli("check", _edited(tmp_path, lambda d: _set_path(d, path, value), base)))
    assert f"{path} = {value!r}" in line and words in line, line


def test_f7_a_constant_length_profile_is_named_as_written(tmp_path):
    """F7. Before: 'model.params.length_profile.phases[0] = (1e+300, 500.0) ... l1 + l2 <=
    tether_length_m', a field not in the file."""
    path = _edited(tmp_path, lambda d: _set_path(d, "model.params.length_profile.constant[0]",
                                                 1e300), ELEVATOR_LQR)
    line = _refused(_cli("check", path))
    assert "model.params.length_profile.constant[0] = 1e+300" in line, line
    assert "in [1, 100000] m" in line and "length_profile.phases" not in line


def test_f7_lengths_past_the_tether_are_named_as_written():
    """Within the bound of each length but longer than the tether together: the model's own
    check (l1 + l2 <= tether_length_m), named as the scenario writes it."""
    from tether_base.errors import ParameterError

    with pytest.raises(ParameterError) as err:
        _parse(lambda d: _set_path(d, "model.params.length_profile.constant[0]", 900.0),
               ELEVATOR_LQR)
    assert err.value.field == "model.params.length_profile.constant"
    assert err.value.value == [900.0, 500.0]
    assert "l1 + l2 <= tether_length_m = 1000.0" in err.value.allowed


def test_f8_a_plain_yaml11_number_is_not_told_to_lose_quotes(tmp_path):
    """F8. Before: `target_length_m: 1_000` (plain: YAML 1.2 reads it as text) was told
    '(text, not a number: write it without quotes)'. A quoted number keeps that advice."""
    text = RETRIEVAL.read_text()
    for plain, number in (("1_000", "1000"), ("0b101", "5"), ("1:20", "80")):
        path = tmp_path / f"plain_{number}.yaml"
        path.write_text(text.replace("target_length_m: 1000.0", f"target_length_m: {plain}"))
        line = _refused(_cli("check", path))
        assert f"controller.params.target_length_m = '{plain}'" in line, line
        assert f"({plain} is text in YAML 1.2, not a number: write {number})" in line, line
        assert "quotes" not in line
    quoted = tmp_path / "quoted.yaml"
    quoted.write_text(text.replace("target_length_m: 1000.0", "target_length_m: '1000'"))
    assert "write it without quotes" in _refused(_cli("check", quoted))


@pytest.mark.parametrize("value", [1e-300, 1e300, 0.0, -5.0], ids=["tiny", "huge", "zero",
                                                                   "negative"])
def test_multitether_a_prescribed_length_outside_its_bound_is_named(tmp_path, value):
    """Before: 'invalid scenario: ZeroDivisionError' (1e-300, 0) or 'LinAlgError: SVD did not
    converge' (1e300), no field named; -5 m passed check and the run failed."""
    base = SCENARIOS / "multitether_reel_in.yaml"
    field = "model.params.prescription[0].profile.start_value"
    line = _refused(_cli("check", _edited(tmp_path, lambda d: _set_path(d, field, value), base)))
    assert f"{field} = {value!r}" in line and "in [0.001, 1e+07] m" in line, line
    assert "Error:" not in line
