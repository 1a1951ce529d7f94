"""Any scenario over ROS 2, with the nodes and parameters of its wiring.

    ros2 launch tether_sim scenario.launch.py scenario_file:=config/scenarios/retrieval.yaml \
        [output_path:=run.mcap]

The nodes come from the same description of the run's wiring that the project's runner uses
(`tethersim wiring --json`): this file only turns each node of it into a launch_ros Node. The
wiring is computed by the project's interpreter (TETHERSIM_PYTHON, else the `tethersim` on
PATH), because the ros2 CLI runs this file under its own Python. The launch ends when the
recorder has closed the log (it stops after the sim's run_complete).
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


def _wiring(scenario_file: str, output_path: str) -> dict:
    python = os.environ.get("TETHERSIM_PYTHON")
    command = ([python, "-m", "tether_sim.cli"] if python else [shutil.which("tethersim") or "tethersim"])
    out = subprocess.run(command + ["wiring", scenario_file, "--json", "--output-path", output_path],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def _nodes(context):
    scenario_file = LaunchConfiguration("scenario_file").perform(context)
    output_path = LaunchConfiguration("output_path").perform(context)
    wiring = _wiring(scenario_file, output_path)
    actions, recorder = [], None
    for spec in wiring["nodes"]:
        if not spec["started_by_runner"]:
            continue  # controller external: the user starts that node
        node = Node(package=spec["package"], executable=spec["executable"], name=spec["name"],
                    output="screen", parameters=[spec["parameters"]])
        actions.append(node)
        if spec["name"] == "recorder":
            recorder = node
    if recorder is not None:
        actions.append(RegisterEventHandler(OnProcessExit(
            target_action=recorder,
            on_exit=[EmitEvent(event=Shutdown(reason="recorder closed the log"))])))
    return actions


def generate_launch_description():
    return LaunchDescription([
        # DDS on loopback unless the user chose otherwise
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                               EnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                                                   default_value="LOCALHOST")),
        DeclareLaunchArgument("scenario_file", description="scenario YAML to run"),
        DeclareLaunchArgument(
            "output_path", default_value=os.path.abspath(f"run_{time.strftime('%Y%m%d_%H%M%S')}.mcap"),
            description="MCAP log to write (must not exist)"),
        OpaqueFunction(function=_nodes),
    ])
