"""``ros2 launch qcbrl_bringup reasoner.launch.py``: reasoner_node alone: QCBRL
(perception/state -> reasoner/action).

Package qcbrl_reasoner, node name ``reasoner_node``, parameters file
``share/qcbrl_reasoner/config/reasoner.yaml``, as in ``qcbrl system``
(qcbrl_bringup.nodes.LAUNCH_FILES). Arguments: ``use_sim_time`` (true: the sim bridge's
``/clock``), ``seed`` (0), ``method`` (qcbrl), ``case_base_path`` ("": in memory only).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """The launch description of reasoner_node."""
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "use_sim_time", default_value="true", description="follow /clock"
            ),
            DeclareLaunchArgument("seed", default_value="0", description="agent's generator"),
            DeclareLaunchArgument("method", default_value="qcbrl", description="QCBRL variant"),
            DeclareLaunchArgument(
                "case_base_path", default_value="", description="SQLite case base ('': memory)"
            ),
            Node(
                package="qcbrl_reasoner",
                executable="reasoner_node",
                name="reasoner_node",
                output="screen",
                parameters=[
                    os.path.join(
                        get_package_share_directory("qcbrl_reasoner"), "config", "reasoner.yaml"
                    ),
                    {
                        "use_sim_time": LaunchConfiguration("use_sim_time"),
                        "seed": LaunchConfiguration("seed"),
                        "method": LaunchConfiguration("method"),
                        "case_base_path": LaunchConfiguration("case_base_path"),
                    },
                ],
            ),
        ]
    )
