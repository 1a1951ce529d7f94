"""The launch files' own logic, without the ros2 CLI (not installed here): `launch` and
`launch_ros` are stood in for by empty modules, so only what the files compute is tested.
The real `ros2 launch` runs them in a scratch environment (docs/usage.md)."""

from __future__ import annotations

import sys
import types
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def scenario_launch(monkeypatch):
    """launch/scenario.launch.py as a module, over stand-ins for launch and launch_ros."""
    names = {"launch": ["LaunchDescription"],
             "launch.actions": ["DeclareLaunchArgument", "EmitEvent", "OpaqueFunction",
                                "RegisterEventHandler", "SetEnvironmentVariable"],
             "launch.event_handlers": ["OnProcessExit"], "launch.events": ["Shutdown"],
             "launch.substitutions": ["EnvironmentVariable", "LaunchConfiguration"],
             "launch_ros": [], "launch_ros.actions": ["Node"]}
    for module, attributes in names.items():
        stand_in = types.ModuleType(module)
        for name in attributes:
            setattr(stand_in, name, type(name, (), {"__init__": lambda self, *a, **k: None}))
        monkeypatch.setitem(sys.modules, module, stand_in)
    monkeypatch.setenv("TETHERSIM_PYTHON", sys.executable)
    module = types.ModuleType("scenario_launch")
    path = REPO / "launch" / "scenario.launch.py"
    exec(compile(path.read_text(), str(path), "exec"), module.__dict__)
    return module


def test_scenario_launch_passes_the_wiring_s_error_through(scenario_launch, tmp_path):
    """Issue 19: `ros2 launch tether_sim scenario.launch.py scenario_file:=nope.yaml` printed
    only that the wiring command returned exit status 2."""
    with pytest.raises(RuntimeError) as err:
        scenario_launch._wiring(str(tmp_path / "nope.yaml"), "")
    text = str(err.value)
    assert "nope.yaml" in text and "No such file or directory" in text
    assert "exit status" not in text


def test_scenario_launch_reads_the_wiring_of_a_scenario(scenario_launch):
    wiring = scenario_launch._wiring(str(REPO / "config" / "scenarios" / "retrieval.yaml"),
                                     "run.mcap")
    assert {n["name"] for n in wiring["nodes"]} == {"recorder", "lyapunov_controller", "sim"}
