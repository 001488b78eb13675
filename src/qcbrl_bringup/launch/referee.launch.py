"""``ros2 launch qcbrl_bringup referee.launch.py``: referee_node alone: the referee
(referee/episode, referee/run_episodes).

Package qcbrl_referee, node name ``referee_node``, parameters file
``share/qcbrl_referee/config/referee.yaml``, as in ``qcbrl system``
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
    """The launch description of referee_node."""
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "use_sim_time", default_value="true", description="follow /clock"
            ),
            Node(
                package="qcbrl_referee",
                executable="referee_node",
                name="referee_node",
                output="screen",
                parameters=[
                    os.path.join(
                        get_package_share_directory("qcbrl_referee"), "config", "referee.yaml"
                    ),
                    {"use_sim_time": LaunchConfiguration("use_sim_time")},
                ],
            ),
        ]
    )
