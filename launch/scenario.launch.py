"""Any scenario over ROS 2, with the nodes and parameters of its wiring.

    ros2 launch tether_sim scenario.launch.py scenario_file:=config/scenarios/retrieval.yaml \
        [output_path:=run.mcap]

The nodes come from the same description of the run's wiring that the project's runner uses
(`tethersim wiring --json`): this file only turns each node of it into a launch_ros Node. The
wiring is computed by the project's interpreter, because the ros2 CLI runs this file under its
own Python: TETHERSIM_PYTHON if set, else the python3 of the prefix this file is installed in
(<prefix>/share/tether_sim/launch/ -> <prefix>/bin/python3), else the `tethersim` on PATH.

The launch ends once the sim and the recorder have both exited: the sim lingers after its
run_complete (or run_aborted) until the recorder has acknowledged the last messages, the
recorder closes the log after that event, in either order. The controllers, which run until
stopped, then get launch's SIGINT and exit 0. Without a recorder the sim's exit ends it.
"""

import json
import os
import shutil
import subprocess
import time

from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler,
                            SetEnvironmentVariable)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import EnvironmentVariable, LaunchConfiguration
from launch_ros.actions import Node


def _project_python() -> str | None:
    python = os.environ.get("TETHERSIM_PYTHON")
    if python:
        return python
    here = os.path.dirname(os.path.realpath(__file__))
    if here.endswith(os.path.join("share", "tether_sim", "launch")):  # installed
        python = os.path.normpath(os.path.join(here, "..", "..", "..", "bin", "python3"))
        if os.access(python, os.X_OK):
            return python
    return None


def _wiring(scenario_file: str, output_path: str) -> dict:
    python = _project_python()
    command = ([python, "-P", "-m", "tether_sim.cli"] if python
               else [shutil.which("tethersim") or "tethersim"])
    out = subprocess.run(command + ["wiring", scenario_file, "--json",
                                    "--output-path", output_path],
                         capture_output=True, text=True)
    if out.returncode != 0:  # the wiring's own words (a missing file, a bad field), not a code
        why = out.stderr.strip() or out.stdout.strip() or f"exit status {out.returncode}"
        raise RuntimeError(f"scenario_file:={scenario_file}: {why}")
    return json.loads(out.stdout)


def _nodes(context):
    scenario_file = LaunchConfiguration("scenario_file").perform(context)
    output_path = LaunchConfiguration("output_path").perform(context)
    wiring = _wiring(scenario_file, output_path)
    actions, ending = [], {}
    for spec in wiring["nodes"]:
        if not spec["started_by_runner"]:
            continue  # controller external: the user starts that node
        node = Node(package=spec["package"], executable=spec["executable"], name=spec["name"],
                    output="screen", parameters=[spec["parameters"]])
        actions.append(node)
        if (spec["package"], spec["executable"]) in _ENDING:
            ending[spec["name"]] = node
    running = list(ending.values())

    def on_exit(event, _context):
        # one of the nodes that end the run exited: shut down once all of them have
        if event.action in running:
            running.remove(event.action)
        if not running:
            return [EmitEvent(event=Shutdown(reason=f"{' and '.join(ending)} exited"))]
        return None

    for node in ending.values():
        actions.append(RegisterEventHandler(OnProcessExit(target_action=node, on_exit=on_exit)))
    return actions


# the nodes whose exits end a launch: the sim (its run is over) and the recorder (log closed)
_ENDING = {("tether_sim", "sim_node"), ("tether_sim", "recorder")}


def generate_launch_description():
    return LaunchDescription([
        # DDS on loopback unless the user chose otherwise
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                               EnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                                                   default_value="LOCALHOST")),
        DeclareLaunchArgument("scenario_file", description="scenario YAML to run"),
        DeclareLaunchArgument(
            "output_path",
            default_value=os.path.abspath(f"run_{time.strftime('%Y%m%d_%H%M%S')}.mcap"),
            description="MCAP log to write (must not exist)"),
        OpaqueFunction(function=_nodes),
    ])
