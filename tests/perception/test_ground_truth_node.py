"""ground_truth_state pairs each decision point with the world state of its stamp, in either
order, once (real rclpy, the node on an executor, a probe plays the sim bridge)."""

from __future__ import annotations

import pytest

pytest.importorskip("rclpy")
from ros_testing import spin_until  # noqa: E402

from qcbrl_interfaces.msg import DecisionPoint, RobotState, SoccerState, WorldState  # noqa: E402
from qcbrl_perception.ground_truth_node import GroundTruthStateNode  # noqa: E402
from qcbrl_ros import names, qos  # noqa: E402


def _world(sec: int, attacker_x: float) -> WorldState:
    msg = WorldState()
    msg.header.stamp.sec = sec
    robot = RobotState(name="attacker", role=1)
    robot.pose.position.x = attacker_x
    robot.pose.orientation.w = 1.0
    msg.robots = [robot]
    return msg


def _decision(sec: int, decision_id: int) -> DecisionPoint:
    msg = DecisionPoint(episode_id=2, decision_id=decision_id)
    msg.header.stamp.sec = sec
    return msg


def test_decisions_pair_with_the_world_of_their_stamp_in_either_order(
    ros_context, ros_executor, ros_node
):
    node = GroundTruthStateNode(context=ros_context)
    ros_executor.add_node(node)
    try:
        probe = ros_node("probe")
        got: list[SoccerState] = []
        probe.create_subscription(SoccerState, names.PERCEPTION_STATE, got.append, qos.RELIABLE)
        world = probe.create_publisher(WorldState, names.WORLD_STATE, qos.RELIABLE)
        decision = probe.create_publisher(DecisionPoint, names.DECISION_POINT, qos.RELIABLE)
        assert spin_until(
            ros_executor,
            lambda: (
                world.get_subscription_count() >= 1
                and decision.get_subscription_count() >= 1
                and probe.count_publishers(names.PERCEPTION_STATE) >= 1
            ),
        )
        world.publish(_world(1, 2.5))  # world first
        world.publish(_world(2, 3.0))  # a world no decision asks for
        decision.publish(_decision(1, 1))
        assert spin_until(ros_executor, lambda: len(got) == 1)
        decision.publish(_decision(3, 2))  # decision first
        world.publish(_world(3, 3.5))
        assert spin_until(ros_executor, lambda: len(got) == 2)
        assert [(s.decision_id, s.header.stamp.sec) for s in got] == [(1, 1), (2, 3)]
        # the goal is 4.5 m down the x axis (the KidSize field): 2.0 m and 1.0 m away
        assert [round(s.goal_distance, 3) for s in got] == [2.0, 1.0]
        assert node.sync.waiting("world") == 1 and node.sync.waiting("decision") == 0
    finally:
        ros_executor.remove_node(node)
        node.destroy_node()
