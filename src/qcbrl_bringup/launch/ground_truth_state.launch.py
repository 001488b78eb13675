"""``ros2 launch qcbrl_bringup ground_truth_state.launch.py``: ground_truth_state alone: the
SoccerState from the world state (no camera; ``qcbrl system --fidelity fast``).

Package qcbrl_perception, node name ``ground_truth_state``, no parameters file, as in
``qcbrl system`` (qcbrl_bringup.nodes.LAUNCH_FILES). Argument: ``use_sim_time`` (true: the
sim bridge's ``/clock``).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """The launch description of ground_truth_state."""
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "use_sim_time", default_value="true", description="follow /clock"
            ),
            Node(
                package="qcbrl_perception",
                executable="ground_truth_state",
                name="ground_truth_state",
                output="screen",
                parameters=[{"use_sim_time": LaunchConfiguration("use_sim_time")}],
            ),
        ]
    )
