"""Retrieval scenario (Abel 2006, sec. 4.1.2) over ROS 2: sim, lyapunov_controller, recorder.

    ros2 launch tether_sim retrieval.launch.py [output_path:=run.mcap] [scenario_file:=...]

Needs a ROS 2 installation with `launch` and `launch_ros` and the tethersim distribution
installed with its data files (share/tether_sim/...). Without them, use the project's own
runner: python -m tether_sim.ros_runner config/scenarios/retrieval.yaml runs/retrieval
The launch ends when the recorder has closed the log (it stops after the sim's run_complete).
"""

import os
import time

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler, SetEnvironmentVariable
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import EnvironmentVariable, LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory("tether_sim")
    params = os.path.join(share, "config", "params")
    scenario_file = LaunchConfiguration("scenario_file")
    recorder = Node(
        package="tether_sim", executable="recorder", name="recorder", output="screen",
        parameters=[os.path.join(params, "recorder.yaml"),
                    {"output_path": LaunchConfiguration("output_path"),
                     "scenario_file": scenario_file}])
    controller = Node(
        package="tether_control", executable="lyapunov_controller", name="lyapunov_controller",
        output="screen", parameters=[os.path.join(params, "lyapunov_controller.yaml")])
    sim = Node(
        package="tether_sim", executable="sim_node", name="sim", output="screen",
        parameters=[os.path.join(params, "sim.yaml"), {"scenario_file": scenario_file}])
    return LaunchDescription([
        # DDS on loopback unless the user chose otherwise (DESIGN.md, "Installing ROS 2 here")
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                               EnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                                                   default_value="LOCALHOST")),
        DeclareLaunchArgument(
            "scenario_file",
            default_value=os.path.join(share, "config", "scenarios", "retrieval.yaml"),
            description="scenario YAML the sim loads and the recorder embeds"),
        DeclareLaunchArgument(
            "output_path", default_value=f"retrieval_{time.strftime('%Y%m%d_%H%M%S')}.mcap",
            description="MCAP log to write (must not exist)"),
        recorder,
        controller,
        sim,
        RegisterEventHandler(OnProcessExit(
            target_action=recorder,
            on_exit=[EmitEvent(event=Shutdown(reason="recorder closed the log"))])),
    ])
