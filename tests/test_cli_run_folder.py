"""`tethersim run` over ROS 2 leaves a run folder whose params files work after the run.

The run is built in runs/<name>-<UTC>.partial/ and renamed when complete; the params files
must then name the final folder's paths, so that
`python -m tether_sim.nodes.sim_node --ros-args --params-file <run>/params/sim.yaml` starts.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import TetherState  # noqa: F401
except ImportError:  # the interface package is built by scripts/setup.sh
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)

from ros_helpers import SIM_MODULE, NodeProcesses, domain_in, ros_env, write_scenario  # noqa: E402

from tether_sim.cli import main  # noqa: E402

pytestmark = pytest.mark.ros


def _strings(value, key=""):
    """(parameter name, string) of every string parameter."""
    if isinstance(value, str):
        yield key, value
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v, key)
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _strings(v, str(k))


def _is_path(key: str, value: str) -> bool:
    return key.endswith(("_file", "_path", "_dir")) or value.endswith((".yaml", ".mcap", ".json"))


def test_params_files_of_a_finished_run_name_existing_paths_and_start_the_sim(tmp_path, request):
    domain = domain_in(216, request.node.nodeid, 14)
    scenario = write_scenario(tmp_path / "short.yaml", 60.0)
    out = tmp_path / "runs"
    assert main(["run", str(scenario), "--out", str(out), "--domain-id", str(domain),
                 "--timeout", "120", "--quiet"]) == 0
    (run,) = list(out.iterdir())
    assert not run.name.endswith((".partial", ".failed"))
    files = sorted((run / "params").glob("*.yaml"))
    assert {p.name for p in files} == {"sim.yaml", "lyapunov_controller.yaml", "recorder.yaml"}
    paths = []
    for f in files:
        for key, s in _strings(yaml.safe_load(f.read_text())):
            if _is_path(key, s):
                paths.append((f.name, s))
    assert all((name, str((run / "run_spec.json").resolve())) in paths
               for name in ("sim.yaml", "lyapunov_controller.yaml", "recorder.yaml")), paths
    assert ("recorder.yaml", str((run / "retrieval.mcap").resolve())) in paths, paths
    missing = [(f, s) for f, s in paths if not Path(s).exists()]
    assert not missing, missing
    assert Path(json.loads((run / "metrics.json").read_text())["log"]).exists()

    # the sim starts from its params file alone; with no peers it reaches the wait for them
    # and gives up after the (overridden) start-up timeout, naming the recorder it waited for
    env = ros_env(domain)
    with NodeProcesses(env, tmp_path / "logs") as procs:
        procs.start("sim", SIM_MODULE, "--params-file", str(run / "params" / "sim.yaml"),
                    "-p", "startup_timeout_s:=2.0")
        code = procs.wait("sim", 60)
        log = procs.log("sim")
    assert "cannot read scenario" not in log, log
    assert code == 2 and "start-up timeout" in log and "'recorder'" in log, (code, log)


def test_relocate_rewrites_only_paths_below_the_old_folder(tmp_path):
    from tether_sim.ros_runner import write_params_files
    from tether_sim.run_folders import relocate_params_files

    old, new = tmp_path / "x.partial", tmp_path / "x"
    write_params_files({"sim": {"scenario_file": str(old / "scenario.yaml"), "mode": "lockstep",
                                "other": str(tmp_path / "x.partial2" / "a.yaml"),
                                "topics": [str(old / "t")]}}, new / "params")
    assert relocate_params_files(new, old) == [new / "params" / "sim.yaml"]
    p = yaml.safe_load((new / "params" / "sim.yaml").read_text())["sim"]["ros__parameters"]
    assert p == {"scenario_file": str(new.resolve() / "scenario.yaml"), "mode": "lockstep",
                 "other": str(tmp_path / "x.partial2" / "a.yaml"),
                 "topics": [str(new.resolve() / "t")]}
