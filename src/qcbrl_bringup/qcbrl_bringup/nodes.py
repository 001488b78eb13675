"""The system's nodes in one table: package, executable, node name, parameters file.

``qcbrl system`` builds its nodes from it (:func:`system_nodes`), and the launch files in
``launch/`` name the same executables, node names and parameters files (tests/bringup checks
each file against :data:`LAUNCH_FILES`). Each parameters file is its node package's package data
(``<package>/data/<file>``, found with :func:`qcbrl_core.config.data_file`), installed to
``share/<package>/config/<file>`` by that package's setup.py, where the launch files find it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from qcbrl_core.config import data_file

#: The package whose share directory holds the launch files.
SHARE_PACKAGE = "qcbrl_bringup"


@dataclass(frozen=True)
class NodeEntry:
    """One node of the system.

    Attributes:
        role: sim, perception, reasoner or referee (one node per role in a system).
        package: its ROS package.
        executable: its console script (``ros2 run PACKAGE EXECUTABLE``).
        module: the Python module of its node class and ``main``.
        cls: the node class (built in-process by ``qcbrl system``).
        node_name: the node's name (the key of its section in the parameters file).
        params_file: its parameters file's name in the package's data ("" for none).
        sim_time: whether it runs on the sim bridge's ``/clock`` (``use_sim_time``); the bridge
            itself publishes that clock.
    """

    role: str
    package: str
    executable: str
    module: str
    cls: str
    node_name: str
    params_file: str
    sim_time: bool = True

    @property
    def params_path(self) -> str:
        """The parameters file's path in this installation ("" for none)."""
        return str(data_file(self.package, self.params_file)) if self.params_file else ""


SIM_BRIDGE = NodeEntry(
    "sim",
    "qcbrl_sim_bridge",
    "sim_bridge_node",
    "qcbrl_sim_bridge.sim_bridge_node",
    "SimBridgeNode",
    "sim_bridge_node",
    "sim_bridge.yaml",
    sim_time=False,
)
PERCEPTION = NodeEntry(
    "perception",
    "qcbrl_perception",
    "perception_node",
    "qcbrl_perception.perception_node",
    "PerceptionNode",
    "perception_node",
    "perception.yaml",
)
#: The state publisher without a camera (``--fidelity fast``, ``--state ground-truth``).
GROUND_TRUTH = NodeEntry(
    "perception",
    "qcbrl_perception",
    "ground_truth_state",
    "qcbrl_perception.ground_truth_node",
    "GroundTruthStateNode",
    "ground_truth_state",
    "",
)
REASONER = NodeEntry(
    "reasoner",
    "qcbrl_reasoner",
    "reasoner_node",
    "qcbrl_reasoner.reasoner_node",
    "ReasonerNode",
    "reasoner_node",
    "reasoner.yaml",
)
REFEREE = NodeEntry(
    "referee",
    "qcbrl_referee",
    "referee_node",
    "qcbrl_referee.referee_node",
    "RefereeNode",
    "referee_node",
    "referee.yaml",
)


def system_nodes(perception: bool = True) -> tuple[NodeEntry, ...]:
    """The four nodes of a system: sim bridge, perception (or the ground-truth state
    publisher when ``perception`` is False), reasoner, referee."""
    return (SIM_BRIDGE, PERCEPTION if perception else GROUND_TRUTH, REASONER, REFEREE)


#: Each launch file in ``launch/`` and the nodes it starts.
LAUNCH_FILES: dict[str, tuple[NodeEntry, ...]] = {
    "system.launch.py": system_nodes(perception=True),
    "sim_bridge.launch.py": (SIM_BRIDGE,),
    "perception.launch.py": (PERCEPTION,),
    "ground_truth_state.launch.py": (GROUND_TRUTH,),
    "reasoner.launch.py": (REASONER,),
    "referee.launch.py": (REFEREE,),
}


def params_files() -> list[Path]:
    """Every parameters file a node of the table uses (what setup.py installs)."""
    entries = {e for es in LAUNCH_FILES.values() for e in es if e.params_file}
    return sorted(Path(e.params_path) for e in entries)
