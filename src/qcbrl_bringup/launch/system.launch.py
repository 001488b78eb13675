"""``ros2 launch qcbrl_bringup system.launch.py``: the four qcbrl nodes of the humanoid case study.

Includes sim_bridge.launch.py (MuJoCo world, head camera, ``/clock``), perception.launch.py,
reasoner.launch.py and referee.launch.py: each node with its parameters file from its
package's ``share/<package>/config``, every node but the sim bridge on the bridge's clock
(``use_sim_time``). The same nodes and files as ``qcbrl system``
(qcbrl_bringup.nodes.LAUNCH_FILES; tests/bringup/test_launch_files.py). Then ask the referee for
episodes::

    ros2 service call /referee/run_episodes qcbrl_interfaces/srv/RunEpisodes \\
        "{scenario: '1v2', episodes: 10, seed: 0}"

Arguments (passed on to the included files): ``use_sim_time`` (true), ``scenario`` (1v2),
``seed`` (0), ``method`` (qcbrl), ``case_base_path`` ("": in memory only).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource

#: The included launch files, one per node, in start order.
NODE_FILES = (
    "sim_bridge.launch.py",
    "perception.launch.py",
    "reasoner.launch.py",
    "referee.launch.py",
)


def generate_launch_description() -> LaunchDescription:
    """The launch description: the arguments, then the four nodes' launch files."""
    here = os.path.join(get_package_share_directory("qcbrl_bringup"), "launch")
    arguments = [
        DeclareLaunchArgument("use_sim_time", default_value="true", description="follow /clock"),
        DeclareLaunchArgument("scenario", default_value="1v2", description="1v0, 1v1 or 1v2"),
        DeclareLaunchArgument("seed", default_value="0", description="seed of sim and agent"),
        DeclareLaunchArgument("method", default_value="qcbrl", description="reasoner method"),
        DeclareLaunchArgument(
            "case_base_path", default_value="", description="SQLite case base ('': memory)"
        ),
    ]
    includes = [
        IncludeLaunchDescription(PythonLaunchDescriptionSource(os.path.join(here, name)))
        for name in NODE_FILES
    ]
    return LaunchDescription(arguments + includes)
