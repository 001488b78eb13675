"""The one monitor of ``qcbrl system`` and ``qcbrl bench soak`` (qcbrl_bringup.system.Monitor),
on a real graph: a probe node plays the referee, the sim and the reasoner."""

from __future__ import annotations

import time

import pytest

pytest.importorskip("rclpy")
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402

from qcbrl_bringup.system import Monitor  # noqa: E402
from qcbrl_interfaces.msg import DecisionPoint, EpisodeStatus, HighLevelAction  # noqa: E402
from qcbrl_ros import names, qos  # noqa: E402


def _wait(condition, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.02)
    return condition()


def test_episodes_decisions_and_drops_are_counted_once(ros_context) -> None:
    monitor = Monitor(ros_context, node_name="qcbrl_soak_monitor", answer_timeout=1.0)
    probe = Node("probe", context=ros_context)
    status = probe.create_publisher(EpisodeStatus, names.EPISODE, qos.LATCHED)
    points = probe.create_publisher(DecisionPoint, names.DECISION_POINT, qos.RELIABLE)
    actions = probe.create_publisher(HighLevelAction, names.ACTION, qos.RELIABLE)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    try:
        assert _wait(
            lambda: (
                points.get_subscription_count() >= 1
                and actions.get_subscription_count() >= 1
                and status.get_subscription_count() >= 1
            )
        )
        points.publish(DecisionPoint(episode_id=1, decision_id=1))
        assert _wait(lambda: monitor.decision_points == 1)
        actions.publish(HighLevelAction(episode_id=1, decision_id=1, source=0))
        actions.publish(HighLevelAction(episode_id=1, decision_id=2, source=1))  # before its point
        assert _wait(lambda: monitor.decisions == 2)
        points.publish(DecisionPoint(episode_id=1, decision_id=2))
        points.publish(DecisionPoint(episode_id=1, decision_id=3))  # never answered
        assert _wait(lambda: monitor.decision_points == 3)
        assert monitor.expire() == 0  # not late yet
        assert monitor.expire(time.monotonic() + 2.0) == 1
        assert monitor.dropped == 1 and monitor.reasons == ["episode 1 decision 3: no action"]
        for episode, outcome in (
            (1, EpisodeStatus.OUTCOME_GOAL),
            (1, EpisodeStatus.OUTCOME_GOAL),
            (2, EpisodeStatus.OUTCOME_NONE),  # voided: not an episode
            (3, EpisodeStatus.OUTCOME_OUT_OF_TIME),
        ):
            status.publish(
                EpisodeStatus(episode_id=episode, state=EpisodeStatus.STATE_ENDED, outcome=outcome)
            )
            executor.spin_once(timeout_sec=0.05)
        status.publish(EpisodeStatus(episode_id=4, state=EpisodeStatus.STATE_RUNNING))
        assert _wait(lambda: monitor.running == 4)
        assert (monitor.episodes, monitor.played, monitor.last_ended) == (2, 1, 3)
        assert dict(monitor.outcomes) == {1: 1, 4: 1} and set(monitor.ended) == {1, 3}
        assert monitor.sources == {1: {1: 0, 2: 1}} and monitor.stats is None
    finally:
        executor.shutdown(timeout_sec=1.0)
        probe.destroy_node()
        monitor.close()


def test_the_monitors_own_subscriptions_do_not_count_as_the_graph(ros_context) -> None:
    """Alone on the graph, nothing is ready: its own reasoner/action and sim/decision_point
    subscriptions are not the sim bridge's (the wait once counted the monitor itself)."""
    monitor = Monitor(ros_context, answer_timeout=1.0)
    try:
        missing = monitor.wait_ready([], 0.5)
        assert missing is not None and "sim bridge (reasoner/action)" in missing
        assert "decision points (sim/decision_point)" in missing
    finally:
        monitor.close()


def test_observers_subscriptions_do_not_count_as_the_systems_nodes(ros_context, tmp_path) -> None:
    """The report capture listens to camera/image_raw and sim/decision_point: named as an
    observer, its subscriptions do not stand in for perception's and the referee's."""
    from qcbrl_bringup.run_capture import RunCapture

    monitor = Monitor(ros_context)
    capture = RunCapture(ros_context, tmp_path, episodes=1, camera=True)
    try:
        observer = capture.node.get_name()
        assert _wait(lambda: monitor.node.count_subscribers(names.CAMERA_IMAGE) >= 1)
        missing = monitor.wait_ready(["camera"], 0.5, observers=[observer])
        assert missing is not None and "perception (camera/image_raw)" in missing
        unfiltered = monitor.wait_ready(["camera"], 0.5)
        assert unfiltered is not None and "perception (camera/image_raw)" not in unfiltered
    finally:
        capture.close()
        monitor.close()
