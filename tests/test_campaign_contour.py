"""The campaign's contour analysis (Ferro Ardanuy's Fig. 13 layout): a two-input grid of a
pumping scenario, each metric pivoted onto the grid; bad contour sections are errors."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tether_base.errors import ScenarioError
from tether_sim.campaign.runner import run_campaign
from tether_sim.campaign.spec import parse_campaign

ROOT = Path(__file__).resolve().parents[1]
BASE = str(ROOT / "config/scenarios/pumping_quasi_equilibrium.yaml")
CAMPAIGN = f"""
name: contour_small
base_scenario: {BASE}
overrides: {{run.duration_orbits: 0.05}}
parameters:
  - {{path: model.params.mass_factor, kind: list, values: [0.25, 0.5, 1.0]}}
  - {{path: controller.params.stage_angle_deg, kind: list, values: [30.0, 45.0]}}
metrics: [final_delta_a_m, angular_momentum_error_rel]
"""


def test_contour_pivots_each_metric_onto_the_grid(tmp_path):
    text = CAMPAIGN + ("analysis: {kind: contour, x: model.params.mass_factor, "
                       "y: controller.params.stage_angle_deg, z: [final_delta_a_m]}\n"
                       f"output: {tmp_path}\n")
    result = run_campaign(parse_campaign(text, None), executor="local", workers=1, progress=False)
    assert result.n_cases == 6 and result.n_failed == 0
    table = pd.read_parquet(tmp_path / "results.parquet")
    assert (tmp_path / "contour.png").stat().st_size > 10_000
    lines = (tmp_path / "contour.csv").read_text().splitlines()
    assert lines[0].startswith("# final_delta_a_m")
    grid = pd.read_csv(tmp_path / "contour.csv", comment="#", index_col=0)
    assert grid.shape == (2, 3)
    for _, row in table.iterrows():  # every run's metric lands in its cell
        cell = grid.loc[row["controller.params.stage_angle_deg"],
                        str(row["model.params.mass_factor"])]
        assert cell == pytest.approx(row["final_delta_a_m"], rel=1e-12)
    # the retrieval's gain is the length exchange 2 (m_r/M)(l0^2 - l^2)/a, and l(t) is nearly
    # the same for every mass factor here (the reel, braking at the taut limit, sets it), so the
    # columns go as m_r/M = k/(1 + k)^2: 0.16, 0.222, 0.25
    share = np.array([k / (1 + k) ** 2 for k in (0.25, 0.5, 1.0)])
    for angle in (30.0, 45.0):
        np.testing.assert_allclose(grid.loc[angle].to_numpy() / grid.loc[angle].iloc[-1],
                                   share / share[-1], rtol=0.01)


@pytest.mark.parametrize("analysis,message", [
    ("{kind: contour, x: model.params.mass_factor, y: model.params.mass_factor, "
     "z: [final_delta_a_m]}",
     "two different inputs"),
    ("{kind: contour, x: model.params.mass_factor, y: run.duration_s, z: [final_delta_a_m]}",
     "analysis.y"),
    ("{kind: contour, x: model.params.mass_factor, y: controller.params.stage_angle_deg, "
     "z: [nope]}",
     "nope"),
])
def test_bad_contour_sections_are_errors(analysis, message, tmp_path):
    with pytest.raises(ScenarioError, match=message):
        parse_campaign(CAMPAIGN + f"analysis: {analysis}\noutput: {tmp_path}\n", None)
