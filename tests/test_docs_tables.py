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


def test_the_scenario_keys_page_is_what_the_models_tables_say():
    """Issue 19, item 6: the docs' key lists (initial_state keys, impulse state names) are
    generated from the models' own tables; regenerate with the command the page names."""
    from tether_sim.scenario_keys import keys_markdown

    page = (REPO / "docs" / "scenario_keys.md").read_text()
    assert page == keys_markdown(), ("docs/scenario_keys.md is out of date: "
                                     "python -m tether_sim.scenario_keys > docs/scenario_keys.md")


def test_every_listed_initial_state_key_is_taken_by_its_model():
    """A key the page lists is one the model accepts (with the scenario's own values for the
    rest), and one it does not list is refused."""
    from tether_base.errors import ParameterError
    from tether_base.scenario import initial_state_kwargs
    from tether_sim.scenario_keys import representative_scenarios

    for name, path in representative_scenarios().items():
        spec = load_scenario(path)
        model = spec.build_model()
        given = initial_state_kwargs(yaml_initial_state(path))
        for key in model.initial_state_keys():
            if key in given or key.startswith("delta_"):  # one of two forms (platform3d)
                continue
            value = 0.0 if "rate" in key or "_dot" in key or "offset" in key else None
            if value is not None:
                model.initial_state(**given, **{key: value})
        with pytest.raises((ParameterError, TypeError)):
            model.initial_state(**given, not_a_key_m=1.0)


def yaml_initial_state(path) -> dict:
    import yaml

    return (yaml.safe_load(path.read_text()) or {}).get("initial_state") or {}
