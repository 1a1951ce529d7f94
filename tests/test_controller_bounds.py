"""Controller parameters bounded where the law breaks (issue 20, the fault draw's finding:
`deployment.yaml` with `controller.params.target_length_m: 1e308` passed `tethersim check`)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tether_base.scenario_yaml import dump_yaml, load_yaml

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("field, value, allowed", [
    ("target_length_m", 1.0e308, "(0, 1e+08] m"),  # the dumbbell's r_m bound
    ("reference_length_m", 1.0e9, "(0, 1e+08] m"),
    ("subsatellite_mass_kg", 1.0e300, "(0, 1e+12] kg"),
])
def test_lyapunov_lengths_and_mass_are_bounded(tmp_path, field, value, allowed):
    data = load_yaml((ROOT / "config/scenarios/deployment.yaml").read_text(), "deployment")
    assert data["controller"]["name"] == "lyapunov"
    data["controller"].setdefault("params", {})[field] = value
    path = tmp_path / "s.yaml"
    path.write_text(dump_yaml(data))
    proc = subprocess.run([sys.executable, "-m", "tether_sim.cli", "check", str(path)],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert f"controller.params.{field}" in proc.stderr and allowed in proc.stderr, proc.stderr
