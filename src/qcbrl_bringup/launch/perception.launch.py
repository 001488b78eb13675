"""``ros2 launch qcbrl_bringup perception.launch.py``: perception_node alone: the OpenCV
pipeline (camera/image_raw -> perception/state).

Package qcbrl_perception, node name ``perception_node``, parameters file
``share/qcbrl_perception/config/perception.yaml``, as in ``qcbrl system``
(qcbrl_bringup.nodes.LAUNCH_FILES). Argument: ``use_sim_time`` (true: the sim bridge's
``/clock``).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """The launch description of perception_node."""
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "use_sim_time", default_value="true", description="follow /clock"
            ),
            Node(
                package="qcbrl_perception",
                executable="perception_node",
                name="perception_node",
                output="screen",
                parameters=[
                    os.path.join(
                        get_package_share_directory("qcbrl_perception"), "config", "perception.yaml"
                    ),
                    {"use_sim_time": LaunchConfiguration("use_sim_time")},
                ],
            ),
        ]
    )
