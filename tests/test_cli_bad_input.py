"""Bad input: a clear error naming the field and its range, exit code 2, no run folder left."""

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
     r"model\.params\.subsatellite_mass_kg = -5\.0 .*must be a finite number > 0 kg"),
    ("EA zero", set_in(["model", "params", "tether_axial_stiffness_N"], 0.0),
     r"tether_axial_stiffness_N = 0\.0 .*> 0"),
    ("control period zero", set_in(["run", "control_period_s"], 0.0),
     r"run\.control_period_s = 0\.0 .*must be a finite number > 0 s"),
    ("control period negative", set_in(["run", "control_period_s"], -1.0),
     r"run\.control_period_s = -1\.0 .*must be a finite number > 0 s"),
    ("unknown model", set_in(["model", "name"], "dumbell"), r"model\.name = 'dumbell' is not a known model"),
    ("unknown controller", set_in(["controller", "name"], "pid"), r"controller\.name = 'pid' is not a known controller"),
    ("unknown field", set_in(["run", "control_period"], 1.0), r"run: unknown field\(s\) \['control_period'\]"),
    ("eccentricity", set_in(["model", "params", "orbit", "eccentricity"], 1.5), r"orbit\.eccentricity = 1\.5 .*\[0, 1\)"),
    ("bad fallback", set_in(["run", "fallback"], "panic"), r"run\.fallback = 'panic'"),
    ("rate reel with lyapunov", set_in(["model", "params", "reel_mode"], "rate"), r"reel_mode: tension"),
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
                           "--out", str(tmp_path / "runs")], capture_output=True, text=True, timeout=120)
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
    assert {p.name for p in (folder / "figures").iterdir()} >= {"overview.png", "time_histories.png"}
    import json

    metrics = json.loads((folder / "metrics.json").read_text())["metrics"]
    import math

    steps = math.ceil(0.05 * metrics["orbit_period_s"] / 1.0)  # duration / 1 s control period
    assert metrics["n_states"] == metrics["n_commands"] == steps + 1
