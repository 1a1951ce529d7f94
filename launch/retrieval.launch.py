"""The retrieval scenario (Abel 2006, fig. 4.1) over ROS 2: scenario.launch.py with its file.

    ros2 launch tether_sim retrieval.launch.py [output_path:=run.mcap]
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource


def generate_launch_description():
    share = get_package_share_directory("tether_sim")
    return LaunchDescription([IncludeLaunchDescription(
        PythonLaunchDescriptionSource(os.path.join(share, "launch", "scenario.launch.py")),
        launch_arguments={"scenario_file": os.path.join(share, "config", "scenarios",
                                                        "retrieval.yaml")}.items())])
