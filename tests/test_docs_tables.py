"""The docs' per-model name lists agree with the models' own tables (issue 19, item 6): every
coordinate, input channel and output of each shipped model is in its row of docs/protocol.md,
with the unit the model gives it."""

from __future__ import annotations

from pathlib import Path

import pytest

from tether_base.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]
PROTOCOL = (REPO / "docs" / "protocol.md").read_text()

# a scenario per row of the table (the model as it is built there)
ROWS = {
    "`dumbbell3d`, `reel_mode: tension`": "retrieval.yaml",
    "`elevator`": "elevator_stationkeeping_offset_500m.yaml",
    "`platform3d`": "platform_transient_lqr.yaml",
    "`pumping`": "pumping_mission.yaml",
    "`multitether` (N = 4 default; `<i>` = 1..N)": "multitether_steady_spin.yaml",
}
UNIT_WORDS = {"m": "(m", "rad": "(rad"}


@pytest.mark.parametrize("row, scenario", sorted(ROWS.items()))
def test_the_protocol_table_lists_every_name_of_the_model(row, scenario):
    line = next((ln for ln in PROTOCOL.splitlines() if ln.startswith(f"| {row} |")), None)
    assert line is not None, f"no row {row} in docs/protocol.md"
    coordinates, inputs, outputs = line.split(" | ")[1:4]
    model = load_scenario(REPO / "config" / "scenarios" / scenario).build_model()
    for name in model.coordinate_names:
        assert f"`{name}`" in coordinates, f"{row}: coordinate {name} not in the docs"
    for unit in set(model.coordinate_units):  # each unit the model uses is said in the row
        assert UNIT_WORDS[unit] in coordinates, f"{row}: unit {unit} not in the docs"
    for name in model.input_names:
        assert f"`{name}`" in inputs, f"{row}: input {name} not in the docs"
    for name in model.output_names:
        assert f"`{name}`" in outputs, f"{row}: output {name} not in the docs"
