"""reasoner_node with fake publishers: decisions, bad input, episode ends, startup faults."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

import pytest
from rclpy.parameter import Parameter
from ros_testing import spin_until, spin_until_future
from std_srvs.srv import Trigger

from qcbrl_interfaces.msg import CaseBaseStats, EpisodeStatus, HighLevelAction, SoccerState
from qcbrl_reasoner.reasoner_core import ReasonerStartError
from qcbrl_reasoner.reasoner_node import ReasonerNode
from qcbrl_ros.qos import LATCHED as LATCHED_QOS
from qcbrl_ros.qos import RELIABLE as RELIABLE_QOS


def soccer_state(episode: int, decision: int, goal_distance: float = 2.0) -> SoccerState:
    msg = SoccerState(episode_id=episode, decision_id=decision, has_ball=True)
    msg.goal_distance, msg.goal_angle, msg.open_goal_angle = goal_distance, 0.1, 0.5
    msg.opponent_distance, msg.opponent_angle = 1.0, -0.2
    msg.goal_visible = msg.opponent_visible = True
    return msg


@pytest.fixture
def reasoner(ros_context, ros_executor, tmp_path):
    made = []

    def make(path=None, **params):
        params.setdefault("case_base_path", str(path or tmp_path / "cb.sqlite"))
        node = ReasonerNode(
            context=ros_context,
            parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
        )
        made.append(node)
        ros_executor.add_node(node)
        return node

    yield make
    for node in made:
        ros_executor.remove_node(node)
        node.destroy_node()


def test_decisions_bad_input_and_episode_end(reasoner, ros_node, ros_executor):
    node = reasoner(seed=4)
    fake = ros_node("fake_loop")
    actions, stats = [], []
    fake.create_subscription(HighLevelAction, "reasoner/action", actions.append, RELIABLE_QOS)
    fake.create_subscription(CaseBaseStats, "reasoner/case_base", stats.append, LATCHED_QOS)
    state_pub = fake.create_publisher(SoccerState, "perception/state", RELIABLE_QOS)
    status_pub = fake.create_publisher(EpisodeStatus, "referee/episode", LATCHED_QOS)
    assert spin_until(ros_executor, lambda: state_pub.get_subscription_count() and stats)
    assert stats[-1].cases == 0
    status_pub.publish(EpisodeStatus(episode_id=5, state=EpisodeStatus.STATE_RUNNING))
    assert spin_until(ros_executor, lambda: node.core.running_episode == 5)

    bad = [
        soccer_state(5, 1, goal_distance=math.nan),  # NaN
        soccer_state(5, 1, goal_distance=-3.0),  # out of range
        soccer_state(9, 1),  # not the running episode
        soccer_state(5, 0),  # not a decision point
    ]
    for msg in bad:
        state_pub.publish(msg)
    state_pub.publish(soccer_state(5, 1))
    assert spin_until(ros_executor, lambda: actions)
    # The same decision again (the sim re-sent its decision point): the same answer again,
    # decided once; an older decision id after a newer one is stale and ignored.
    state_pub.publish(soccer_state(5, 1))
    state_pub.publish(soccer_state(5, 2))
    assert spin_until(ros_executor, lambda: len(actions) >= 3)
    state_pub.publish(soccer_state(5, 1))
    spin_until(ros_executor, lambda: False, timeout_s=0.3)
    assert [(a.episode_id, a.decision_id) for a in actions] == [(5, 1), (5, 1), (5, 2)]
    assert (actions[1].action, actions[1].source) == (actions[0].action, actions[0].source)
    assert actions[0].source == HighLevelAction.SOURCE_PROBLEM_SOLVER

    status_pub.publish(EpisodeStatus(episode_id=42, state=EpisodeStatus.STATE_ENDED, outcome=1))
    spin_until(ros_executor, lambda: False, timeout_s=0.3)
    assert node.core.running_episode == 5  # an unknown episode's end changes nothing
    status_pub.publish(EpisodeStatus(episode_id=5, state=EpisodeStatus.STATE_ENDED, outcome=1))
    assert spin_until(ros_executor, lambda: stats[-1].episodes == 1)
    assert stats[-1].cases == 1 and stats[-1].goals == 1 and stats[-1].created == 1

    client = fake.create_client(Trigger, "reasoner/save_case_base")
    assert spin_until(ros_executor, client.service_is_ready)
    result = spin_until_future(ros_executor, client.call_async(Trigger.Request()))
    assert result.success and "1 cases saved" in result.message


def test_a_second_reasoner_on_the_same_file_refuses(reasoner, tmp_path):
    reasoner(tmp_path / "shared.sqlite")
    with pytest.raises(ReasonerStartError, match="in use"):
        reasoner(tmp_path / "shared.sqlite")


def _run_node(args, tmp_path, wait_for: str, timeout: float = 30.0):
    env = dict(os.environ, ROS_LOG_DIR=str(tmp_path / "log"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "qcbrl_reasoner.reasoner_node", "--ros-args", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines = []
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line and proc.poll() is not None:
                break
            lines.append(line)
            if wait_for in line:
                break
        return proc.poll(), "".join(lines)
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=10)


@pytest.mark.slow
def test_a_corrupt_case_base_file_refuses_to_start_with_a_message(tmp_path):
    path = tmp_path / "corrupt.sqlite"
    path.write_bytes(b"not a database at all")
    rc, out = _run_node(["-p", f"case_base_path:={path}"], tmp_path, "refusing to start")
    assert "refusing to start" in out
    assert path.read_bytes() == b"not a database at all"


@pytest.mark.slow
def test_a_missing_parameter_file_is_one_line_and_exit_code_2(tmp_path):
    missing = tmp_path / "nope.yaml"
    rc, out = _run_node(["--params-file", str(missing)], tmp_path, "stored episodes")
    assert rc == 2, out
    assert out.strip() == f"reasoner_node: parameter file {missing} not found", out


def test_the_case_base_path_is_logged_resolved(reasoner, tmp_path, capfd):
    (tmp_path / "a" / "b").mkdir(parents=True)
    reasoner(tmp_path / "a" / "b" / ".." / ".." / "cb.sqlite")
    err = capfd.readouterr().err
    assert f"case base {(tmp_path / 'cb.sqlite').resolve()} with 0 cases" in err, err
