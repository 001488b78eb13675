"""A lost decision frame does not stall the lockstep loop: the sim bridge sends the decision
point again with its frame, perception pairs the copy and the reasoner answers.

Real sim_bridge_node (fast fidelity with a camera), perception_node and reasoner_node on one
executor; between the sim and perception a relay drops the first decision frame (camera topics
are best effort: a frame can be lost); the test plays the referee.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from typing import Any  # noqa: E402

import pytest  # noqa: E402

pytest.importorskip("rclpy")
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from ros_testing import spin_until, spin_until_future  # noqa: E402
from sensor_msgs.msg import Image  # noqa: E402

from qcbrl_interfaces.msg import DecisionPoint, EpisodeStatus, HighLevelAction  # noqa: E402
from qcbrl_interfaces.srv import ResetWorld  # noqa: E402
from qcbrl_perception.perception_node import PerceptionNode  # noqa: E402
from qcbrl_reasoner.reasoner_node import ReasonerNode  # noqa: E402
from qcbrl_ros.qos import LATCHED  # noqa: E402
from qcbrl_ros.qos import RELIABLE as RELIABLE_10  # noqa: E402
from qcbrl_sim_bridge.adapter import time_to_stamp  # noqa: E402
from qcbrl_sim_bridge.bridge import BridgeConfig  # noqa: E402
from qcbrl_sim_bridge.sim_bridge_node import SimBridgeNode  # noqa: E402


class LossyRelay:
    """Forwards ``sim_camera/image_raw`` to ``camera/image_raw``; once armed with a stamp, drops
    the first frame newer than it."""

    def __init__(self, node: Any) -> None:
        self.armed: float | None = None
        self.forwarded: list[float] = []
        self.dropped: list[float] = []
        self.pub = node.create_publisher(Image, "camera/image_raw", qos_profile_sensor_data)
        node.create_subscription(Image, "sim_camera/image_raw", self._on, qos_profile_sensor_data)

    def _on(self, msg: Image) -> None:
        stamp = time_to_stamp(msg.header.stamp)
        if self.armed is not None and stamp > self.armed:
            self.armed = None
            self.dropped.append(stamp)
            return
        self.forwarded.append(stamp)
        self.pub.publish(msg)


def test_a_dropped_decision_frame_is_resent_and_answered(ros_context, ros_executor, ros_node):
    config = BridgeConfig(
        fidelity="fast",
        camera_rate_hz=0.0,  # frames only at the reset and the decision points
        camera_width=160,
        camera_height=120,
        decision_resend_s=0.5,
        decision_resends=3,
    )
    sim = SimBridgeNode(
        config,
        context=ros_context,
        cli_args=["--ros-args", "-r", "camera/image_raw:=sim_camera/image_raw"],
    )
    perception = PerceptionNode(context=ros_context)
    reasoner = ReasonerNode(context=ros_context)
    nodes = [sim, perception, reasoner]
    for node in nodes:
        ros_executor.add_node(node)
    try:
        probe = ros_node("probe")
        relay = LossyRelay(probe)
        points: list[DecisionPoint] = []
        actions: list[HighLevelAction] = []
        probe.create_subscription(DecisionPoint, "sim/decision_point", points.append, RELIABLE_10)
        probe.create_subscription(HighLevelAction, "reasoner/action", actions.append, RELIABLE_10)
        episode = probe.create_publisher(EpisodeStatus, "referee/episode", LATCHED)
        reset = probe.create_client(ResetWorld, "sim/reset")
        ex = ros_executor
        assert spin_until(
            ex,
            lambda: (
                reset.service_is_ready()
                and relay.pub.get_subscription_count() > 0
                and probe.count_subscribers("sim_camera/image_raw") >= 1
                and probe.count_subscribers("perception/state") >= 1
                and probe.count_subscribers("sim/decision_point") >= 2
                and episode.get_subscription_count() >= 2
            ),
            timeout_s=20.0,
        )
        result = spin_until_future(
            ex, reset.call_async(ResetWorld.Request(scenario="1v2", seed=3)), timeout_s=20.0
        )
        assert result.success, result.message
        # Frames up to the reset's stamp go through; the next, decision 1's, is lost.
        relay.armed = sim.bridge.clock.now
        episode.publish(EpisodeStatus(episode_id=1, state=EpisodeStatus.STATE_RUNNING))

        assert spin_until(ex, lambda: any(a.decision_id == 1 for a in actions), timeout_s=20.0)
        first = [p for p in points if p.decision_id == 1]
        assert relay.dropped == [time_to_stamp(first[0].header.stamp)]
        assert len(first) >= 2  # decision point 1 went out again, with its frame
        assert time_to_stamp(first[0].header.stamp) in relay.forwarded
        stats = sim.bridge.stats
        assert stats.resent_decisions >= 1 and stats.missed_decisions == 0
        # The loop goes on: the next decision point, or the end of the episode.
        assert spin_until(
            ex, lambda: any(p.decision_id == 2 for p in points) or stats.episodes_ended
        )
        assert stats.missed_decisions == 0
    finally:
        for node in nodes:
            ros_executor.remove_node(node)
            node.destroy_node()
