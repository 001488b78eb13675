"""ground_truth_state: publishes ``perception/state`` from ``sim/world_state`` at decision points.

Stands in for perception_node with the ``fast`` fidelity (no camera): for every
``sim/decision_point`` it takes the world state of the same stamp (either may come first: the
shared :class:`~qcbrl_ros.sync.StampSync`, the newest of each per stamp) and publishes the
SoccerState of :func:`qcbrl_perception.ground_truth.state_from_world` with the decision's ids
and stamp.
"""

from __future__ import annotations

import sys
from typing import Any

from rclpy.node import Node

from qcbrl_interfaces.msg import DecisionPoint, SoccerState, WorldState
from qcbrl_perception.ground_truth import state_from_world, yaw_of
from qcbrl_ros import names, qos
from qcbrl_ros.node import run_node
from qcbrl_ros.params import Schema
from qcbrl_ros.soccer_state import state_to_msg
from qcbrl_ros.sync import StampSync, Stream, stamp_ns

NODE_NAME = "ground_truth_state"
#: No parameters of its own (an unknown one given to it is an error, as in every node).
SCHEMA = Schema(NODE_NAME, ())
ROLE_ATTACKER = 1
#: World states and decision points kept waiting for their partner (per stream).
KEEP = 32


class GroundTruthStateNode(Node):
    """The ground-truth SoccerState publisher (see the module docstring)."""

    def __init__(self, node_name: str = NODE_NAME, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        SCHEMA.declare(self)
        self.sync: StampSync[Any] = StampSync(
            [Stream("decision", replace=True), Stream("world", replace=True)], capacity=KEEP
        )
        self.pub = self.create_publisher(SoccerState, names.PERCEPTION_STATE, qos.RELIABLE)
        self.create_subscription(WorldState, names.WORLD_STATE, self._on_world, qos.RELIABLE)
        self.create_subscription(
            DecisionPoint, names.DECISION_POINT, self._on_decision, qos.RELIABLE
        )
        self.get_logger().info("ground-truth state up: perception/state from sim/world_state")

    def _on_world(self, msg: WorldState) -> None:
        for frame in self.sync.add("world", stamp_ns(msg.header.stamp), msg):
            self._publish(frame["decision"], frame["world"])

    def _on_decision(self, msg: DecisionPoint) -> None:
        for frame in self.sync.add("decision", stamp_ns(msg.header.stamp), msg):
            self._publish(frame["decision"], frame["world"])

    def _publish(self, decision: DecisionPoint, world: WorldState) -> None:
        attacker = None
        opponents = []
        for r in world.robots:
            p, q = r.pose.position, r.pose.orientation
            if r.role == ROLE_ATTACKER:
                attacker = (p.x, p.y, yaw_of(q.w, q.x, q.y, q.z))
            else:
                opponents.append((p.x, p.y))
        if attacker is None:
            self.get_logger().warning("world state without an attacker: no SoccerState")
            return
        s = state_from_world(attacker, opponents, decision.episode_id, decision.decision_id)
        msg = state_to_msg(s, decision.header)
        self.pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """Entry point (``python -m qcbrl_perception.ground_truth_node``)."""
    return run_node(GroundTruthStateNode, NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
