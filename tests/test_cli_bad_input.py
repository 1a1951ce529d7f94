"""Bad input: a clear error naming the field and its range, exit code 2, no run folder left."""

import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tether_sim.cli import main

BASE = Path("config/scenarios/retrieval.yaml")


def scenario_with(tmp_path, edit) -> Path:
    data = yaml.safe_load(BASE.read_text())
    edit(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def set_in(path, value):
    def edit(d):
        node = d
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return edit


CASES = [
    ("negative mass", set_in(["model", "params", "subsatellite_mass_kg"], -5.0),
     r"model\.params\.subsatellite_mass_kg = -5\.0 .*must be a finite number in "
     r"\[0\.001, 100000\] kg"),
    ("EA zero", set_in(["model", "params", "tether_axial_stiffness_N"], 0.0),
     r"tether_axial_stiffness_N = 0\.0 .*> 0"),
    ("control period zero", set_in(["run", "control_period_s"], 0.0),
     r"run\.control_period_s = 0\.0 .*must be a finite number in \(0, 1e\+12\] s"),
    ("control period negative", set_in(["run", "control_period_s"], -1.0),
     r"run\.control_period_s = -1\.0 .*must be a finite number in \(0, 1e\+12\] s"),
    ("unknown model", set_in(["model", "name"], "dumbell"),
     r"model\.name = 'dumbell' is not a known model"),
    ("unknown controller", set_in(["controller", "name"], "pid"),
     r"controller\.name = 'pid' is not a known controller"),
    ("unknown field", set_in(["run", "control_period"], 1.0),
     r"run: unknown field\(s\) \['control_period'\]"),
    ("eccentricity", set_in(["model", "params", "orbit", "eccentricity"], 1.5),
     r"orbit\.eccentricity = 1\.5 .*\[0, 1\)"),
    ("bad fallback", set_in(["run", "fallback"], "panic"), r"run\.fallback = 'panic'"),
    ("rate reel with lyapunov", set_in(["model", "params", "reel_mode"], "rate"),
     r"reel_mode: tension"),
]


@pytest.mark.parametrize("label, edit, message", CASES, ids=[c[0] for c in CASES])
def test_bad_scenario_is_rejected_before_any_folder(tmp_path, capsys, label, edit, message):
    path = scenario_with(tmp_path, edit)
    out = tmp_path / "runs"
    assert main(["run", str(path), "--inprocess", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "tethersim: error:" in err
    import re

    assert re.search(message, err), err
    assert not out.exists() or not any(out.iterdir())


def test_malformed_yaml(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("name: x\nmodel: [unclosed\n")
    assert main(["run", str(path), "--inprocess", "--out", str(tmp_path / "runs")]) == 2
    assert "malformed YAML" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


def test_missing_file(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nope.yaml")]) == 2
    assert "cannot read scenario" in capsys.readouterr().err


def test_exit_code_of_the_installed_entry_point(tmp_path):
    path = scenario_with(tmp_path, set_in(["run", "control_period_s"], 0.0))
    proc = subprocess.run([sys.executable, "-m", "tether_sim.cli", "run", str(path), "--inprocess",
                           "--out", str(tmp_path / "runs")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "run.control_period_s" in proc.stderr


def test_inprocess_run_leaves_a_complete_folder(tmp_path):
    path = scenario_with(tmp_path, set_in(["run", "duration_orbits"], 0.05))
    out = tmp_path / "runs"
    assert main(["run", str(path), "--inprocess", "--out", str(out), "--quiet"]) == 0
    (folder,) = list(out.iterdir())
    assert not folder.name.endswith((".partial", ".failed"))
    names = {p.name for p in folder.iterdir()}
    assert {"scenario.yaml", "retrieval.mcap", "metrics.json", "figures"} <= names
    figures = {p.name for p in (folder / "figures").iterdir()}
    assert figures >= {"overview.png", "time_histories.png"}
    import json

    metrics = json.loads((folder / "metrics.json").read_text())["metrics"]
    import math

    steps = math.ceil(0.05 * metrics["orbit_period_s"] / 1.0)  # duration / 1 s control period
    assert metrics["n_states"] == metrics["n_commands"] == steps + 1


# --- issue 9: runs that nothing can corrupt. Each case is a scenario file (text or bytes, or a
# path that is not a file) and what the one line on stderr must say: the field and the range.

def _base_with(edit) -> str:
    data = yaml.safe_load(BASE.read_text())
    edit(data)
    return yaml.safe_dump(data)


def _no_orbits(key, value):
    def edit(d):
        d["run"].pop("duration_orbits")
        d["run"][key] = value
    return edit


NESTED = "name: x\nmodel: " + "[" * 5000 + "]" * 5000 + "\n"
ALIAS_BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [" + ", ".join([f"*{chr(97 + i)}"] * 4) + "]\n"
    for i in range(9))
DUPLICATE = BASE.read_text().replace("run:\n", "run:\n  control_period_s: 5.0\n", 1)

FILE_CASES = [
    # 7: the node ranges, enforced by the loader (tether_base.validation.NODE_FLOAT_MAX)
    ("duration 1e308", lambda: _base_with(_no_orbits("duration_s", 1e308)),
     r"run\.duration_s = 1e\+308 is not allowed: must be a finite number in \(0, 1e\+12\] s"),
    ("duration orbits", lambda: _base_with(set_in(["run", "duration_orbits"], 1e11)),
     r"run\.duration_orbits = 100000000000\.0 is not allowed: "
     r"must be a finite number in \(0, [0-9.e+]+\] orbits"),
    ("control period 1e308", lambda: _base_with(set_in(["run", "control_period_s"], 1e308)),
     r"run\.control_period_s = 1e\+308 is not allowed: must be a finite number in \(0, 1e\+12\] s"),
    # (a law or model value no longer travels as a node parameter, so only its own range applies)
    ("mass negative", lambda: _base_with(set_in(["model", "params", "subsatellite_mass_kg"], -5.0)),
     r"model\.params\.subsatellite_mass_kg = -5\.0 is not allowed: must be a finite number in "
     r"\[0\.001, 100000\] kg"),
    ("timeout 1e308", lambda: _base_with(set_in(["run", "command_timeout_s"], 1e308)),
     r"run\.command_timeout_s = 1e\+308 .*\(0, 1e\+12\] s"),
    ("topics a string", lambda: _base_with(set_in(["record"], {"topics": "/tether/state"})),
     r"record\.topics = '/tether/state' is not allowed: must be a non-empty list of topic names"),
    ("unknown topic", lambda: _base_with(set_in(["record"], {"topics": ["/tether/stat"]})),
     r"record\.topics\[0\] = '/tether/stat' is not allowed: must be a non-empty list of topic"),
    ("nan impulse", lambda: _base_with(set_in(["impulses"], [{"time_s": 10.0,
                                                             "deltas": {"theta_dot": math.nan}}])),
     r"impulses\[0\]\.deltas\.theta_dot = nan is not allowed: must be a finite number"),
    # 8: bounds on work
    ("period 1e-300", lambda: _base_with(set_in(["run", "control_period_s"], 1e-300)),
     r"run\.control_period_s = 1e-300 s and run\.duration_orbits give 2\.\d+e\+304 steps: at most "
     r"run\.max_steps = 10,000,000"),
    ("max_steps", lambda: _base_with(set_in(["run", "max_steps"], 100)),
     r"give 2\.13e\+04 steps: at most run\.max_steps = 100 are allowed"),
    ("max_steps not an integer", lambda: _base_with(set_in(["run", "max_steps"], 1e7)),
     r"run\.max_steps = 10000000\.0 is not allowed: must be an integer in \[1, "),
    ("real time factor 1e-300", lambda: _base_with(set_in(["run", "real_time_factor"], 1e-300)),
     r"run\.real_time_factor = 1e-300 is not allowed: "
     r"must be a finite number in \[1e-06, 1e\+12\]"),
    ("alias bomb", lambda: ALIAS_BOMB,
     r"malformed YAML at line 1, column 4: anchor &a is not allowed"),
    ("too large", lambda: BASE.read_text() + "#" * 1_000_001 + "\n",
     r"the file is larger than 1,000,000 bytes"),
    # 9: errors, not exceptions
    ("not utf-8", lambda: BASE.read_bytes().replace(b"retrieval", b"retri\xe9val", 1),
     r"not UTF-8 text \(byte 0xe9 at line \d+, offset \d+\)"),
    ("deeply nested", lambda: NESTED,
     r"malformed YAML at line 2, column \d+: nested deeper than 50"),
    ("duplicate key", lambda: DUPLICATE,
     r"malformed YAML at line \d+, column 3: duplicate key 'control_period_s'"),
    ("rtol text", lambda: _base_with(set_in(["run", "integrator"], {"rtol": "abc"})),
     r"run\.integrator\.rtol = 'abc' is not allowed: must be a finite number > 0"),
    ("a key beside model.params", lambda: _base_with(set_in(["model", "fallbak"], 1.0)),
     r"model: unknown field\(s\) \['fallbak'\]; known: \['name', 'params'\]"),
    ("an unknown record key", lambda: _base_with(set_in(["record"], {"topicz": ["/clock"]})),
     r"record: unknown field\(s\) \['topicz'\]; known: \['topics'\]"),
    ("semi-major axis 1e308", lambda: _base_with(
        set_in(["model", "params", "orbit", "semi_major_axis_m"], 1e308)),
     r"model\.params\.orbit\.semi_major_axis_m = 1e\+308 is not allowed: must be a finite number "
     r"in \(0, 1e\+12\] m"),
    ("mu 1e300", lambda: _base_with(
        set_in(["model", "params", "orbit", "gravitational_parameter_m3_s2"], 1e300)),
     r"gravitational_parameter_m3_s2 = 1e\+300 is not allowed: must be a finite number in "
     r"\(0, 1e\+21\] m\^3/s\^2"),
]


def _write(tmp_path, content) -> Path:
    path = tmp_path / "bad.yaml"
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    return path


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "tether_sim.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120,
                          cwd=cwd or Path(__file__).resolve().parents[1])


def _one_line_error(proc, *needles):
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tethersim: error: "), proc.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("label, content, message", FILE_CASES, ids=[c[0] for c in FILE_CASES])
def test_check_rejects_with_file_field_and_range(tmp_path, label, content, message):
    import re

    path = _write(tmp_path, content())
    line = _one_line_error(_cli("check", path), str(path))
    assert re.search(message, line), line


@pytest.mark.parametrize("label", ["mass negative", "duration 1e308", "period 1e-300",
                                   "duplicate key", "not utf-8"])
def test_run_rejects_and_writes_nothing(tmp_path, label):
    content = dict((c[0], c[1]) for c in FILE_CASES)[label]
    path = _write(tmp_path, content())
    out = tmp_path / "runs"
    for extra in (["--inprocess"], []):  # the ROS path must refuse before any node starts
        _one_line_error(_cli("run", path, "--out", out, "--quiet", *extra), str(path))
        assert not out.exists()


def test_max_steps_raises_the_limit(tmp_path):
    path = _write(tmp_path, _base_with(lambda d: d["run"].update(control_period_s=0.001,
                                                                 max_steps=30_000_000)))
    proc = _cli("check", path)
    assert proc.returncode == 0, proc.stderr
    assert "21288962 steps of 0.001 s" in proc.stdout  # 4 orbits of 5322 s at 1 ms


@pytest.mark.parametrize("label, target, message", [
    ("dev zero", "/dev/zero", "not a regular file"),
    ("directory", "{tmp}", "Is a directory"),
    ("name too long", "{tmp}/" + "a" * 300 + ".yaml", "File name too long"),
], ids=["dev zero", "directory", "name too long"])
def test_path_that_is_not_a_scenario_file(tmp_path, label, target, message):
    proc = _cli("check", target.format(tmp=tmp_path))
    line = _one_line_error(proc, message)
    assert "cannot read scenario" in line


def test_node_parameter_bound_is_the_loaders_bound():
    """One source for the bound: node_parameters.declare's default range is validation's."""
    from tether_base import validation
    from tether_base.node import parameters as node_parameters

    assert node_parameters._BIG == validation.NODE_FLOAT_MAX == 1e12
    assert node_parameters._BIG_INT == validation.NODE_INT_MAX


@pytest.mark.parametrize("flag, env", [(["--domain-id", "300"], {}), (["--domain-id", "-1"], {}),
                                       ([], {"ROS_DOMAIN_ID": "abc"}),
                                       ([], {"ROS_DOMAIN_ID": "233"})],
                         ids=["flag-300", "flag-negative", "env-text", "env-233"])
def test_a_domain_dds_refuses_is_named_before_anything_starts(tmp_path, flag, env):
    """DDS alone says only that it cannot create its participant (a Fast DDS line, exit 1,
    the folder left .partial): the runner checks 0..232 first."""
    import os

    out = tmp_path / "runs"
    proc = subprocess.run([sys.executable, "-m", "tether_sim.cli", "run", str(BASE), "--out",
                           str(out), "--quiet", *flag],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, **env}, cwd=Path(__file__).resolve().parents[1])
    line = _one_line_error(proc, "is not allowed: must be an integer in [0, 232]")
    assert ("--domain-id" if flag else "ROS_DOMAIN_ID") in line
    assert not out.exists()
