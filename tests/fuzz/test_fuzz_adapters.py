"""Fuzz every node's message adapter and the core behind it with arbitrary field values.

NaN, infinities, huge and negative numbers, empty and long arrays, odd ids and enum codes: the
adapters convert them and the cores answer with a result or a named rejection; nothing raises
out of a callback (which would take the node down).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import Point, Pose, Quaternion, Twist, Vector3
from hypothesis import given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import CameraInfo, Image

from qcbrl_core.domains.soccer.rules import Outcome
from qcbrl_interfaces.msg import HighLevelAction, RobotState, SoccerState, WorldState
from qcbrl_perception.config import config_from_values
from qcbrl_perception.detector import Detector
from qcbrl_perception.frame_pipeline import analyse_frame, camera_from_info
from qcbrl_perception.geometry import CameraModelError
from qcbrl_perception.image_convert import RawImage
from qcbrl_reasoner.adapter import action_msg
from qcbrl_reasoner.reasoner_core import ActionChoice, Reasoner, ReasonerConfig, Rejected
from qcbrl_referee.adapter import snapshot_from_msg, status_msg
from qcbrl_referee.referee_core import RefereeConfig, RefereeCore, StatusData
from qcbrl_ros.soccer_state import state_from_msg
from qcbrl_sim_bridge.adapter import action_fields, image_array, stamp_to_time
from qcbrl_sim_bridge.bridge import validate_action_code

FUZZ = settings.get_profile("qcbrl-fuzz")
F32 = st.floats(width=32, allow_nan=True, allow_infinity=True) | st.sampled_from(
    [0.0, -1.0, 3.4e38, -3.4e38, 1e-45, math.pi, -math.pi, 20.0, 20.001]
)
F64 = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0.0, -1e308, 1e308, 4.6])
U32 = st.integers(0, 2**32 - 1) | st.integers(0, 5)


@st.composite
def soccer_states(draw, episode_id=None):
    return SoccerState(
        episode_id=draw(U32) if episode_id is None else draw(st.just(episode_id) | U32),
        decision_id=draw(st.integers(0, 6) | U32),
        has_ball=draw(st.booleans()),
        goal_distance=draw(F32),
        goal_angle=draw(F32),
        open_goal_angle=draw(F32),
        opponent_distance=draw(F32),
        opponent_angle=draw(F32),
        goal_visible=draw(st.booleans()),
        opponent_visible=draw(st.booleans()),
    )


@pytest.mark.slow
@FUZZ
@given(
    st.lists(
        st.one_of(
            st.tuples(st.just("run"), st.integers(1, 4) | U32),
            st.tuples(st.just("end"), st.integers(1, 4) | U32, st.integers(0, 255)),
            st.tuples(st.just("state"), soccer_states()),
            st.tuples(st.just("state"), st.integers(1, 4).flatmap(soccer_states)),
        ),
        max_size=30,
    ),
    st.sampled_from(["qcbrl", "qrl", "random", "qcbrwm"]),
)
def test_reasoner_answers_or_rejects_every_input(events, method):
    core = Reasoner(ReasonerConfig(method=method, seed=3))
    try:
        for event in events:
            if event[0] == "run":
                core.on_episode_running(event[1])
            elif event[0] == "end":
                result = core.on_episode_ended(event[1], event[2])
                assert isinstance(result, Rejected) or result.outcome != Outcome.NONE
            else:
                result = core.decide(state_from_msg(event[1]))
                assert isinstance(result, ActionChoice | Rejected)
                if isinstance(result, ActionChoice):
                    assert result.action in (0, 1)
                    action_msg(result, event[1].header)  # a publishable message
                else:
                    assert result.reason
        cb = core.case_base
        if cb is not None:
            assert all(0 <= c.trust.tenths <= 10 for c in cb)
            assert len({c.problem for c in cb}) == len(cb)
    finally:
        core.close()


def _pose(x, y, z) -> Pose:
    return Pose(position=Point(x=x, y=y, z=z), orientation=Quaternion())


@st.composite
def world_states(draw):
    robots = [
        RobotState(
            name=draw(st.text(max_size=8)),
            role=draw(st.integers(0, 255)),
            pose=_pose(draw(F64), draw(F64), draw(F64)),
            fallen=draw(st.booleans()),
            controls_ball=draw(st.booleans()),
        )
        for _ in range(draw(st.integers(0, 5)))
    ]
    msg = WorldState(
        ball=_pose(draw(F64), draw(F64), draw(F64)),
        ball_velocity=Twist(linear=Vector3(x=draw(F64), y=draw(F64), z=draw(F64))),
        robots=robots,
    )
    msg.header.stamp.sec = draw(st.integers(-(2**31), 2**31 - 1))
    msg.header.stamp.nanosec = draw(U32)
    return msg


@pytest.mark.slow
@FUZZ
@given(st.lists(world_states(), max_size=15), st.integers(0, 2**32 - 1))
def test_referee_judges_or_ignores_every_world_state(msgs, seed):
    now = [0.0]
    ref = RefereeCore(RefereeConfig(), clock=lambda: now[0])
    assert ref.request("1v1", 3, seed=seed)[0]
    start = ref.next_episode()
    ref.started(start.episode_id)
    for msg in msgs:
        now[0] += 0.1
        status = ref.on_world(snapshot_from_msg(msg))
        assert status is None or isinstance(status, StatusData)
        if status is not None:
            assert status.outcome != Outcome.NONE and math.isfinite(status.duration)
            status_msg(status)  # a publishable message (float32 duration in range)
            nxt = ref.next_episode()
            if nxt is not None:
                ref.started(nxt.episode_id)
    now[0] += 100.0
    status, _ = ref.check_watchdog()
    if status is not None:
        status_msg(status)


@FUZZ
@given(F64.filter(lambda x: not (math.isfinite(x) and x >= 2**31)))
def test_sim_bridge_stamps(stamp):
    try:
        t = stamp_to_time(stamp)
    except ValueError as exc:
        assert "stamp" in str(exc)
        assert not (math.isfinite(stamp) and 0 <= stamp < 2**31)
        return
    assert 0 <= t.nanosec < 10**9 and abs(t.sec + t.nanosec * 1e-9 - stamp) <= 1e-9 * max(1, stamp)


def test_sim_bridge_huge_stamp_is_a_clear_error():
    with pytest.raises(ValueError, match="stamp"):
        stamp_to_time(1.797693134862316e299)


@FUZZ
@given(
    st.integers(0, 255),
    st.integers(0, 2**32 - 1),
    st.integers(0, 2**32 - 1),
    st.one_of(st.integers(-5, 5), st.floats(), st.booleans(), st.none(), st.text(max_size=3)),
)
def test_sim_bridge_actions(code, episode_id, decision_id, raw):
    assert action_fields(
        HighLevelAction(episode_id=episode_id, decision_id=decision_id, action=code)
    ) == (episode_id, decision_id, code)
    for value in (code, raw):
        try:
            assert validate_action_code(value) in (0, 1)
        except ValueError as exc:
            assert "action" in str(exc)


@FUZZ
@given(
    st.integers(0, 20),
    st.integers(0, 20),
    st.integers(0, 80),
    st.binary(max_size=1500),
    st.sampled_from(["rgb8", "bgr8", "mono8", ""]),
)
def test_sim_bridge_image_array(h, w, step, data, encoding):
    msg = Image(height=h, width=w, step=step, encoding=encoding, data=data)
    try:
        arr = image_array(msg)
    except ValueError as exc:
        assert str(exc)
        return
    assert arr.shape == (h, w, 3)


DETECTOR = Detector(config_from_values())


@st.composite
def camera_infos(draw):
    k = draw(
        st.lists(F64, min_size=0, max_size=12) | st.just([200.0, 0, 16, 0, 200.0, 12, 0, 0, 1])
    )
    return CameraInfo(width=draw(st.integers(0, 64)), height=draw(st.integers(0, 64)), k=k)


@FUZZ
@given(
    camera_infos(),
    st.integers(-1, 24),
    st.integers(-1, 32),
    st.sampled_from(["rgb8", "bgr8", "mono8", "rgba8", "mono16", "yuv422", ""]),
    st.integers(-5, 200),
    st.binary(max_size=4000),
    st.integers(0, 1),
)
def test_perception_frame_never_raises(info, h, w, encoding, step, data, big):
    try:
        camera = camera_from_info(info)
        problem = None
    except CameraModelError as exc:
        camera, problem = None, str(exc)
    if encoding in ("rgb8", "bgr8") and h > 0 and w > 0 and step < 0:
        # a consistent frame of noise: exercise the detector itself, not only the checks
        step = 3 * w
        data = np.random.default_rng(len(data)).integers(0, 256, h * step, np.uint8).tobytes()
    result = analyse_frame(RawImage(h, w, encoding, big, step, data), camera, DETECTOR, problem)
    if not result.ok:
        assert result.problem and result.problem_kind
    s = result.state
    if s.goal_visible:
        assert math.isfinite(s.goal_distance) and math.isfinite(s.goal_angle)
