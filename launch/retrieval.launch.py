"""The retrieval scenario (Abel 2006, fig. 4.1) over ROS 2: scenario.launch.py with its file.

    ros2 launch tether_sim retrieval.launch.py [output_path:=run.mcap]
    ros2 launch tether_sim retrieval.launch.py scenario_file:=my_retrieval.yaml

`scenario_file` defaults to the installed retrieval scenario; another file given here is the
one run (it is passed on to scenario.launch.py, never ignored).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration


def generate_launch_description():
    share = get_package_share_directory("tether_sim")
    default = os.path.join(share, "config", "scenarios", "retrieval.yaml")
    return LaunchDescription([
        DeclareLaunchArgument("scenario_file", default_value=default,
                              description="scenario YAML (default: the installed retrieval)"),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(os.path.join(share, "launch", "scenario.launch.py")),
            launch_arguments={"scenario_file": LaunchConfiguration("scenario_file")}.items())])
