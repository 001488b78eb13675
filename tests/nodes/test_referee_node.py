"""referee_node with a fake simulator: runs, judges, watchdog, bad requests."""

from __future__ import annotations

from geometry_msgs.msg import Point
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from ros_testing import spin_until, spin_until_future

from qcbrl_interfaces.msg import DecisionPoint, EpisodeStatus, RobotState, WorldState
from qcbrl_interfaces.srv import ResetWorld, RunEpisodes
from qcbrl_referee.referee_node import RefereeNode
from qcbrl_ros.qos import RELIABLE as RELIABLE_QOS


def world(t: float, ball: tuple[float, float], period_end: bool = True) -> WorldState:
    """A world state at sim time ``t``; at a period end with the rules' facts (episode time
    ``t``, just touched, the ball where it was at the period's start)."""
    msg = WorldState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int((t % 1) * 1e9)
    msg.ball.position = Point(x=ball[0], y=ball[1], z=0.07)
    attacker = RobotState(name="attacker", role=1)
    attacker.pose.position = Point(x=ball[0] - 0.3, y=ball[1], z=0.0)
    msg.robots = [attacker]
    if period_end:
        msg.period_end, msg.episode_time, msg.since_touch = True, t, 0.0
        msg.ball_before = Point(x=ball[0], y=ball[1], z=0.07)
    return msg


def test_runs_judges_and_times_out_a_silent_world(ros_context, ros_executor, ros_node):
    referee = RefereeNode(
        context=ros_context,
        parameter_overrides=[
            Parameter("world_state_timeout", value=0.6),
            Parameter("watchdog_period", value=0.05),
            Parameter("first_episode_id", value=10),
        ],
    )
    ros_executor.add_node(referee)
    try:
        fake = ros_node("fake_sim")
        resets, statuses = [], []

        def on_reset(request, response):
            resets.append((request.scenario, request.seed))
            response.success, response.message = True, "ok"
            return response

        fake.create_service(ResetWorld, "sim/reset", on_reset)
        sub_qos = QoSProfile(
            depth=10,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        fake.create_subscription(EpisodeStatus, "referee/episode", statuses.append, sub_qos)
        world_pub = fake.create_publisher(WorldState, "sim/world_state", RELIABLE_QOS)
        decision_pub = fake.create_publisher(DecisionPoint, "sim/decision_point", RELIABLE_QOS)
        run = fake.create_client(RunEpisodes, "referee/run_episodes")
        assert spin_until(ros_executor, lambda: run.service_is_ready() and statuses)
        assert statuses[-1].state == EpisodeStatus.STATE_IDLE

        bad = spin_until_future(
            ros_executor, run.call_async(RunEpisodes.Request(scenario="1v2", episodes=0))
        )
        assert not bad.accepted and "episodes must be >= 1" in bad.message
        unknown = spin_until_future(
            ros_executor, run.call_async(RunEpisodes.Request(scenario="humanoid", episodes=1))
        )
        assert not unknown.accepted
        assert unknown.message == "unknown scenario 'humanoid' (known: 1v0, 1v1, 1v2)"
        ok = spin_until_future(
            ros_executor,
            run.call_async(RunEpisodes.Request(scenario="1v2", episodes=2, seed=3)),
        )
        assert ok.accepted
        busy = spin_until_future(
            ros_executor, run.call_async(RunEpisodes.Request(scenario="1v2", episodes=1))
        )
        assert not busy.accepted and "busy" in busy.message

        def last(state):
            return statuses and statuses[-1].state == state

        assert spin_until(ros_executor, lambda: last(EpisodeStatus.STATE_RUNNING))
        assert statuses[-1].episode_id == 10 and resets == [("1v2", 3)]
        assert spin_until(ros_executor, lambda: world_pub.get_subscription_count() > 0)
        decision_pub.publish(DecisionPoint(episode_id=10, decision_id=1))
        decision_pub.publish(DecisionPoint(episode_id=99, decision_id=1))  # logged, not counted
        world_pub.publish(world(1.0, (1.0, 0.0)))
        world_pub.publish(world(1.5, (float("nan"), 0.0)))  # ignored
        world_pub.publish(world(1.8, (4.8, 0.3), period_end=False))  # between period ends
        spin_until(ros_executor, lambda: False, timeout_s=0.2)
        world_pub.publish(world(2.0, (4.8, 0.3)))
        assert spin_until(ros_executor, lambda: any(s.state == 2 for s in statuses))
        ended = [s for s in statuses if s.state == EpisodeStatus.STATE_ENDED][0]
        assert (ended.episode_id, ended.outcome, ended.decisions) == (10, 1, 1)
        assert ended.duration == 2.0  # the sim's episode time of the period end judged
        assert (ended.end_reason, ended.reason) == (EpisodeStatus.END_RULES, "")

        # Episode 11: the world falls silent, the watchdog ends it.
        assert spin_until(ros_executor, lambda: statuses[-1].episode_id == 11 and last(1))
        world_pub.publish(world(3.0, (1.0, 0.0)))
        assert spin_until(ros_executor, lambda: last(EpisodeStatus.STATE_ENDED), timeout_s=5)
        assert statuses[-1].outcome == EpisodeStatus.OUTCOME_OUT_OF_TIME
        # Why it ended travels in the status, not only in the log.
        assert statuses[-1].end_reason == EpisodeStatus.END_WATCHDOG
        assert statuses[-1].reason.startswith("watchdog: ")
        assert "episode 11 ends OUT_OF_TIME" in statuses[-1].reason
        assert len(resets) == 2 and resets[1][1] != 3
        assert not referee.core.busy
    finally:
        ros_executor.remove_node(referee)
        referee.destroy_node()


def test_a_lost_reset_is_sent_again_and_a_restart_numbers_on(
    ros_context, ros_executor, ros_node, tmp_path
):
    state_file = tmp_path / "referee_state.json"
    params = [
        Parameter("reset_resend", value=0.3),
        Parameter("watchdog_period", value=0.05),
        Parameter("state_file", value=str(state_file)),
    ]
    fake = ros_node("fake_sim")
    resets, statuses = [], []

    async def on_reset(request, response):
        resets.append(request.seed)
        if len(resets) == 1:
            await Future()  # the first request is lost: never answered
        response.success, response.message = True, "ok"
        return response

    # Reentrant: the lost request's pending task must not keep the next one from being served.
    fake.create_service(ResetWorld, "sim/reset", on_reset, callback_group=ReentrantCallbackGroup())
    sub_qos = QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    fake.create_subscription(EpisodeStatus, "referee/episode", statuses.append, sub_qos)
    world_pub = fake.create_publisher(WorldState, "sim/world_state", RELIABLE_QOS)
    run = fake.create_client(RunEpisodes, "referee/run_episodes")

    referee = RefereeNode(context=ros_context, parameter_overrides=params)
    ros_executor.add_node(referee)
    try:
        assert spin_until(ros_executor, run.service_is_ready)
        request = RunEpisodes.Request(scenario="1v1", episodes=5, seed=4)
        assert spin_until_future(ros_executor, run.call_async(request)).accepted
        assert spin_until(ros_executor, lambda: statuses and statuses[-1].state == 1, timeout_s=5)
        assert resets == [4, 4] and statuses[-1].episode_id == 1  # answered at the 2nd attempt
        # The sim restarts under episode 1 (its clock goes back): the episode is voided and
        # its seed played again as episode 2.
        assert spin_until(ros_executor, lambda: world_pub.get_subscription_count() > 0)
        world_pub.publish(world(30.0, (1.0, 0.0)))
        world_pub.publish(world(0.1, (1.0, 0.0)))
        assert spin_until(ros_executor, lambda: any(s.state == 2 for s in statuses), timeout_s=5)
        void = next(s for s in statuses if s.state == EpisodeStatus.STATE_ENDED)
        assert (void.episode_id, void.outcome) == (1, EpisodeStatus.OUTCOME_NONE)
        assert spin_until(ros_executor, lambda: statuses[-1].episode_id == 2, timeout_s=5)
        assert resets == [4, 4, 4] and statuses[-1].state == EpisodeStatus.STATE_RUNNING
    finally:
        ros_executor.remove_node(referee)
        referee.destroy_node()
    # A new referee (same parameters) numbers on after episode 2 and voids it (left RUNNING).
    statuses.clear()
    referee = RefereeNode(context=ros_context, parameter_overrides=params)
    ros_executor.add_node(referee)
    try:
        assert spin_until(ros_executor, lambda: statuses and statuses[-1].episode_id == 2)
        assert (statuses[-1].state, statuses[-1].outcome) == (2, EpisodeStatus.OUTCOME_NONE)
        assert referee.core.next_id == 3
        request = RunEpisodes.Request(scenario="1v1", episodes=1, seed=8)
        assert spin_until_future(ros_executor, run.call_async(request)).accepted
        assert spin_until(ros_executor, lambda: statuses[-1].state == 1, timeout_s=5)
        assert statuses[-1].episode_id == 3
    finally:
        ros_executor.remove_node(referee)
        referee.destroy_node()


def test_the_removed_touch_tolerance_is_an_unknown_parameter():
    """One judge: the referee has no margin parameter any more; an old params file naming it
    gets the ordinary unknown-parameter error (exit code 2 from the node)."""
    import pytest

    from qcbrl_referee.referee_node import SCHEMA
    from qcbrl_ros.params import ParamError

    with pytest.raises(ParamError, match="'touch_tolerance': unknown parameter of referee_node"):
        SCHEMA.check_all({"touch_tolerance": 0.2})
