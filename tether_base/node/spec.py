"""The run a node serves, from its parameters: the one way every TetherSim node gets its spec.

    spec = run_spec_of(node)     # declares `run_spec` and `scenario_file`

`run_spec` (what the runner gives: the run folder's run_spec.json) is read as it is; a node
started alone takes `scenario_file` instead and resolves it through the same resolver as
`tethersim run` (tether_base.scenario.load_scenario). The sim falls back to the installed
default scenario when neither is given (`default_scenario`). Errors name the parameter.
"""

from __future__ import annotations

import os
from typing import Callable

from tether_base.node.runtime import NodeParameterError, declare
from tether_base.run_spec import RunSpec
from tether_base.wiring import RUN_SPEC_PARAMETER, SCENARIO_FILE_PARAMETER

__all__ = ["run_spec_of", "installed_scenario"]

DEFAULT_SCENARIO = "retrieval.yaml"


def installed_scenario(file_name: str = DEFAULT_SCENARIO) -> str:
    """share/tether_sim/config/scenarios/<file_name> of the ament prefix the project is
    installed in, or '' when there is none (the source tree)."""
    from ament_index_python.packages import get_package_share_directory

    try:
        path = os.path.join(get_package_share_directory("tether_sim"), "config", "scenarios",
                            file_name)
    except (LookupError, OSError, ValueError):  # not installed, or no AMENT_PREFIX_PATH
        return ""
    return path if os.path.isfile(path) else ""


def run_spec_of(node, default_scenario: Callable[[], str] | None = None) -> RunSpec:
    """The RunSpec named by the node's `run_spec` or `scenario_file` parameter."""
    name = node.get_name()
    spec_path = declare(node, RUN_SPEC_PARAMETER, "", "the run's run_spec.json (the runner "
                        "sets it); '' = resolve scenario_file")
    # the installed default as the parameter's own default, so `ros2 param get /sim
    # scenario_file` shows what runs (the parameters are read-only once declared)
    default = default_scenario() if default_scenario is not None and not spec_path else ""
    scenario_file = declare(node, SCENARIO_FILE_PARAMETER, default, "scenario YAML, resolved "
                            "here when run_spec is not given (default: the installed "
                            "retrieval scenario, for the sim)")
    if spec_path:
        if scenario_file:
            raise NodeParameterError(name, SCENARIO_FILE_PARAMETER, scenario_file,
                                     f"'' when {RUN_SPEC_PARAMETER} is given (one source)")
        try:
            return RunSpec.read(spec_path)
        except ValueError as exc:
            raise NodeParameterError(name, RUN_SPEC_PARAMETER, spec_path,
                                     f"a run spec file written by the runner ({exc})") from None
    if not scenario_file:  # '' given outright (a params file): the default still holds
        scenario_file = default
    if not scenario_file:
        raise NodeParameterError(name, SCENARIO_FILE_PARAMETER, "",
                                 f"required: give {RUN_SPEC_PARAMETER} (a run folder's "
                                 "run_spec.json) or a scenario YAML file")
    from tether_base.scenario import load_scenario

    try:
        return load_scenario(scenario_file)
    except (ValueError, OSError) as exc:
        raise NodeParameterError(name, SCENARIO_FILE_PARAMETER, scenario_file,
                                 f"must name a valid scenario file ({exc})") from None
