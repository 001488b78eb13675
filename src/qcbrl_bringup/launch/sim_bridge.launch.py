"""``ros2 launch qcbrl_bringup sim_bridge.launch.py``: sim_bridge_node alone: the MuJoCo world,
its head camera and ``/clock``.

Package qcbrl_sim_bridge, node name ``sim_bridge_node``, parameters file
``share/qcbrl_sim_bridge/config/sim_bridge.yaml``, as in ``qcbrl system``
(qcbrl_bringup.nodes.LAUNCH_FILES). It owns the clock (no ``use_sim_time``).
Arguments: ``scenario`` (1v2), ``seed`` (0).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """The launch description of sim_bridge_node."""
    return LaunchDescription(
        [
            DeclareLaunchArgument("scenario", default_value="1v2", description="1v0, 1v1, 1v2"),
            DeclareLaunchArgument("seed", default_value="0", description="start-up layout"),
            Node(
                package="qcbrl_sim_bridge",
                executable="sim_bridge_node",
                name="sim_bridge_node",
                output="screen",
                parameters=[
                    os.path.join(
                        get_package_share_directory("qcbrl_sim_bridge"), "config", "sim_bridge.yaml"
                    ),
                    {
                        "scenario": LaunchConfiguration("scenario"),
                        "seed": LaunchConfiguration("seed"),
                    },
                ],
            ),
        ]
    )
