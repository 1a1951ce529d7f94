"""Campaign files: what they expand to, and the errors a bad one gets before anything runs."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tether_base.errors import ScenarioError
from tether_sim.campaign.cases import count_cases, expand_cases
from tether_sim.campaign.spec import parse_campaign, scenario_data, set_path

ROOT = Path(__file__).resolve().parents[1]
RETRIEVAL = str(ROOT / "config/scenarios/retrieval.yaml")


def campaign(body: str, *, check: bool = True, path: str | None = None):
    text = f"name: t\nbase_scenario: {RETRIEVAL}\noutput: /tmp/unused\n" + body
    return parse_campaign(text, path, check=check)


GRID = """
parameters:
  - {path: initial_state.theta_deg, kind: grid, start: 0.0, stop: 10.0, num: 5}
  - {path: model.params.subsatellite_mass_kg, kind: list, values: [400, 500, 600]}
metrics: [max_tension_N]
"""


def test_grid_and_list_expand_to_their_product_first_parameter_slowest():
    spec = campaign(GRID, check=False)
    cases = expand_cases(spec)
    assert count_cases(spec) == len(cases) == 15
    assert [c.values["initial_state.theta_deg"] for c in cases[:4]] == [0.0, 0.0, 0.0, 2.5]
    masses_kg = [c.values["model.params.subsatellite_mass_kg"] for c in cases[:4]]
    assert masses_kg == [400, 500, 600, 400]
    assert [c.index for c in cases] == list(range(15))
    assert len({c.case_id for c in cases}) == 15 and len({c.seed for c in cases}) == 15


def test_cases_are_deterministic_and_ids_follow_the_inputs():
    a, b = expand_cases(campaign(GRID, check=False)), expand_cases(campaign(GRID, check=False))
    assert [(c.case_id, c.seed, c.values) for c in a] == [(c.case_id, c.seed, c.values) for c in b]
    changed = expand_cases(campaign(GRID + "overrides: {run.duration_orbits: 1.0}\n", check=False))
    # a different base (an override) gives new ids: --resume never mixes two campaigns
    assert not {c.case_id for c in a} & {c.case_id for c in changed}


RANDOM = """
parameters:
  - {path: initial_state.theta_deg, kind: random, distribution: normal,
     params: {mean: 5.0, std: 1.0}}
  - {path: model.params.subsatellite_mass_kg, kind: random, distribution: uniform,
     params: {low: 450.0, high: 550.0}}
samples: 2000
seed: 11
metrics: [max_tension_N]
"""


def test_random_draws_follow_their_distribution_and_are_independent_of_other_parameters():
    spec = campaign(RANDOM, check=False)
    cases = expand_cases(spec)
    theta = np.array([c.values["initial_state.theta_deg"] for c in cases])
    mass = np.array([c.values["model.params.subsatellite_mass_kg"] for c in cases])
    # 2000 draws: the sample mean is within 4 standard errors of the distribution's
    assert abs(theta.mean() - 5.0) < 4 * 1.0 / np.sqrt(2000)
    assert abs(theta.std() - 1.0) < 0.1
    assert mass.min() >= 450.0 and mass.max() < 550.0 and abs(mass.mean() - 500) < 4 * 28.9 / 44.7
    # a parameter added in front leaves the others' draws unchanged (streams per parameter)
    more = campaign(RANDOM.replace("parameters:\n",
                                   "parameters:\n  - {path: initial_state.phi_deg, "
                                   "kind: random, distribution: lognormal, params: {mean: 1.0, "
                                   "sigma: 0.1}, seed: 3}\n"), check=False)
    theta2 = np.array([c.values["initial_state.theta_deg"] for c in expand_cases(more)])
    np.testing.assert_array_equal(theta, theta2)


def test_random_parameters_draw_samples_times_per_grid_point():
    spec = campaign("""
parameters:
  - {path: model.params.subsatellite_mass_kg, kind: list, values: [400, 600]}
  - {path: initial_state.theta_deg, kind: random, distribution: normal, params: {mean: 5, std: 1}}
samples: 3
metrics: [max_tension_N]
""", check=False)
    cases = expand_cases(spec)
    assert len(cases) == 6
    # the same draws at every grid point (common random numbers), different case seeds
    assert [c.values["initial_state.theta_deg"] for c in cases[:3]] == \
        [c.values["initial_state.theta_deg"] for c in cases[3:]]
    assert len({c.seed for c in cases}) == 6


def test_paths_varied_together_and_the_scenario_they_make():
    spec = campaign("""
parameters:
  - paths: [model.params.orbit.eccentricity, model.params.orbit.semi_major_axis_m]
    kind: list
    values: [[0.0, 6590000.0], [0.1, 7322222.2]]
metrics: [max_abs_theta_deg]
""")
    case = expand_cases(spec)[1]
    data = scenario_data(spec, case.values)
    assert data["model"]["params"]["orbit"] == {"semi_major_axis_m": 7322222.2, "eccentricity": 0.1}


def test_set_path_creates_missing_mappings():
    data = {"controller": {"params": {}}}
    set_path(data, "controller.params.gains.k1", 1.5)
    assert data == {"controller": {"params": {"gains": {"k1": 1.5}}}}


@pytest.mark.parametrize("body, message", [
    # unknown parameter: the scenario refuses it, naming the field
    ("parameters:\n  - {path: model.params.no_such_mass_kg, kind: list, values: [1.0]}\n"
     "metrics: [max_tension_N]\n", "no_such_mass_kg"),
    ("parameters:\n  - {path: initial_state.psi_deg, kind: list, values: [1.0]}\n"
     "metrics: [max_tension_N]\n", "psi"),
    ("parameters:\n  - {path: controller.params.kk1, kind: list, values: [1.0]}\n"
     "metrics: [max_tension_N]\n", "kk1"),
    ("parameters:\n  - {path: nonsense.x, kind: list, values: [1.0]}\nmetrics: [max_tension_N]\n",
     "must start with one of"),
    # a value the scenario refuses
    ("parameters:\n  - {path: model.params.subsatellite_mass_kg, kind: list, values: [-5.0]}\n"
     "metrics: [max_tension_N]\n", "subsatellite_mass_kg"),
    # empty ranges
    ("parameters:\n  - {path: initial_state.theta_deg, kind: grid, values: []}\n"
     "metrics: [max_tension_N]\n", "empty range"),
    ("parameters:\n  - {path: initial_state.theta_deg, kind: grid, start: 0, stop: 1, num: 0}\n"
     "metrics: [max_tension_N]\n", "empty range"),
    ("parameters:\n  - {path: initial_state.theta_deg, kind: grid, start: 1, stop: 1, num: 5}\n"
     "metrics: [max_tension_N]\n", "empty range"),
    ("parameters:\n  - {path: initial_state.theta_deg, kind: random, distribution: uniform, "
     "params: {low: 2, high: 1}}\nsamples: 3\nmetrics: [max_tension_N]\n", "empty range"),
    # sample counts
    ("parameters:\n  - {path: initial_state.theta_deg, kind: random, distribution: normal, "
     "params: {mean: 5, std: 1}}\nsamples: -3\nmetrics: [max_tension_N]\n",
     "negative sample count"),
    ("parameters:\n  - {path: initial_state.theta_deg, kind: random, distribution: normal, "
     "params: {mean: 5, std: 1}}\nmetrics: [max_tension_N]\n", "samples is required"),
    ("parameters:\n  - {path: initial_state.theta_deg, kind: random, distribution: poisson, "
     "params: {lam: 1}}\nsamples: 3\nmetrics: [max_tension_N]\n", "distribution"),
    # metrics
    ("parameters:\n  - {path: initial_state.theta_deg, kind: list, values: [1.0]}\n"
     "metrics: [max_tension_kN]\n", "unknown metric"),
    ("parameters: []\nmetrics: []\n", "metrics must be a non-empty list"),
    # structure
    ("parameters:\n  - {path: initial_state.theta_deg, kind: list, values: [1.0]}\n"
     "metrics: [max_tension_N]\nworkers: 3\n", "unknown top-level field"),
    ("parameters:\n  - {path: initial_state.theta_deg, kind: list, values: [1.0]}\n"
     "  - {path: initial_state.theta_deg, kind: list, values: [2.0]}\nmetrics: [max_tension_N]\n",
     "varied twice"),
    ("parameters:\n  - {path: initial_state.theta_deg, kind: list, values: [1.0]}\n"
     "metrics: [max_tension_N]\nexecutor: {kind: spark}\n", "executor.kind"),
    ("parameters:\n  - {path: initial_state.theta_deg, kind: list, values: [1.0]}\n"
     "metrics: [max_tension_N]\nanalysis: {kind: threshold, x: initial_state.phi_deg, "
     "regular: [{metric: max_tension_N, max: 1}]}\n", "analysis.x"),
    ("kind: optimize\noptimize:\n  variables: [{path: controller.params.k1, initial: 1.0}]\n"
     "  cost: [{metric: ise_theta_rad2}]\nmetrics: [max_tension_N]\n", "not in metrics"),
])
def test_bad_campaign_files_are_refused_naming_the_field(body, message):
    with pytest.raises(ScenarioError, match=message):
        campaign(body)


def test_cli_refuses_a_bad_campaign_before_anything_runs(tmp_path):
    out = tmp_path / "out"
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"name: bad\nbase_scenario: {RETRIEVAL}\noutput: {out}\nparameters:\n"
                   "  - {path: model.params.no_such_mass_kg, kind: list, values: [1.0, 2.0]}\n"
                   "metrics: [max_tension_N]\n")
    proc = subprocess.run([sys.executable, "-m", "tether_sim.campaign.cli", str(bad)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "no_such_mass_kg" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()  # nothing half-written


def test_the_ready_campaigns_parse():
    for path in sorted((ROOT / "config/campaigns").glob("*.yaml")):
        spec = parse_campaign(path.read_text(), str(path), check=False)
        assert count_cases(spec) >= 1 or spec.kind == "optimize", path
