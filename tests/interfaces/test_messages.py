"""qcbrl_interfaces: every message crosses DDS between two nodes intact; every service answers.

Each message is filled field by field with distinct non-default values (nested messages and
sequences included), published by one node and received by another on the test's own context.
"""

from __future__ import annotations

import importlib
from typing import Any

import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from ros_testing import spin_until, spin_until_future
from rosidl_parser.definition import (
    AbstractGenericString,
    AbstractNestedType,
    BasicType,
    NamespacedType,
)

from qcbrl_interfaces import msg, srv

MESSAGE_TYPES = [
    msg.Ball,
    msg.Goalpost,
    msg.Robot,
    msg.Detections,
    msg.SoccerState,
    msg.HighLevelAction,
    msg.EpisodeStatus,
    msg.RobotState,
    msg.WorldState,
    msg.CaseBaseStats,
]

RELIABLE_10 = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10
)

_INTEGER_TYPES = {"octet", "uint8", "int8", "uint16", "int16", "uint32", "int32", "uint64", "int64"}


def _value(slot: Any, k: int) -> Any:
    """A non-default value of the rosidl type ``slot``; ``k`` makes values differ by field."""
    if isinstance(slot, BasicType):
        if slot.typename == "boolean":
            return True
        if slot.typename in ("float", "double"):
            return k + 0.25  # exactly representable in float32
        if slot.typename in _INTEGER_TYPES:
            return k % 100 + 1
        raise TypeError(f"no sample value for basic type {slot.typename!r}")
    if isinstance(slot, AbstractGenericString):
        return f"value-{k}"
    if isinstance(slot, NamespacedType):
        module = importlib.import_module(".".join(slot.namespaces))
        return sample_message(getattr(module, slot.name), 10 * k + 1)
    if isinstance(slot, AbstractNestedType):  # sequences and arrays: two elements
        return [_value(slot.value_type, k + j) for j in range(2)]
    raise TypeError(f"no sample value for rosidl type {slot!r}")


def sample_message(msg_type: type, seed: int = 1) -> Any:
    """An instance of ``msg_type`` whose every field differs from its default."""
    message = msg_type()
    fields = msg_type.get_fields_and_field_types()
    for i, (name, slot) in enumerate(zip(fields, msg_type.SLOT_TYPES, strict=True)):
        setattr(message, name, _value(slot, seed + i))
    return message


def test_sample_message_differs_from_default() -> None:
    for msg_type in MESSAGE_TYPES:
        filled = sample_message(msg_type)
        for name in msg_type.get_fields_and_field_types():
            assert getattr(filled, name) != getattr(msg_type(), name), (msg_type.__name__, name)


@pytest.mark.parametrize("msg_type", MESSAGE_TYPES, ids=lambda t: t.__name__)
def test_message_round_trip_between_nodes(msg_type: type, ros_node: Any, ros_executor: Any) -> None:
    topic = f"test_interfaces/{msg_type.__name__.lower()}"
    talker, listener = ros_node("talker"), ros_node("listener")
    received: list[Any] = []
    subscription = listener.create_subscription(msg_type, topic, received.append, RELIABLE_10)
    publisher = talker.create_publisher(msg_type, topic, RELIABLE_10)
    assert spin_until(
        ros_executor,
        lambda: publisher.get_subscription_count() > 0 and subscription.get_publisher_count() > 0,
    ), "publisher and subscription never matched"

    sent = sample_message(msg_type)
    publisher.publish(sent)
    assert spin_until(ros_executor, lambda: received), f"no {msg_type.__name__} received"
    assert received == [sent]


def _reset_world(request: srv.ResetWorld.Request, response: srv.ResetWorld.Response) -> Any:
    response.success = request.scenario == "1v2"
    response.message = f"{request.scenario}@{request.seed}"
    return response


def _run_episodes(request: srv.RunEpisodes.Request, response: srv.RunEpisodes.Response) -> Any:
    response.accepted = request.episodes > 0
    response.message = f"{request.episodes} x {request.scenario}@{request.seed}"
    return response


@pytest.mark.parametrize(
    ("srv_type", "handler", "request_fields", "expected"),
    [
        (
            srv.ResetWorld,
            _reset_world,
            {"scenario": "1v2", "seed": 7},
            {"success": True, "message": "1v2@7"},
        ),
        (
            srv.RunEpisodes,
            _run_episodes,
            {"scenario": "humanoid", "episodes": 10, "seed": 3},
            {"accepted": True, "message": "10 x humanoid@3"},
        ),
    ],
    ids=["ResetWorld", "RunEpisodes"],
)
def test_service_call_between_nodes(
    srv_type: type,
    handler: Any,
    request_fields: dict[str, Any],
    expected: dict[str, Any],
    ros_node: Any,
    ros_executor: Any,
) -> None:
    name = f"test_interfaces/{srv_type.__name__.lower()}"
    server, caller = ros_node("server"), ros_node("caller")
    server.create_service(srv_type, name, handler)
    client = caller.create_client(srv_type, name)
    assert spin_until(ros_executor, client.service_is_ready), "service never became ready"

    future = client.call_async(srv_type.Request(**request_fields))
    response = spin_until_future(ros_executor, future)
    assert {key: getattr(response, key) for key in expected} == expected


def test_constants_match_the_architecture() -> None:
    assert (msg.Goalpost.SIDE_UNKNOWN, msg.Goalpost.SIDE_LEFT, msg.Goalpost.SIDE_RIGHT) == (0, 1, 2)
    assert (
        msg.Robot.ROLE_UNKNOWN,
        msg.Robot.ROLE_ATTACKER,
        msg.Robot.ROLE_DEFENDER,
        msg.Robot.ROLE_GOALKEEPER,
    ) == (0, 1, 2, 3)
    assert (msg.HighLevelAction.DRIBBLE, msg.HighLevelAction.SHOOT) == (0, 1)
    assert (
        msg.HighLevelAction.SOURCE_CASE,
        msg.HighLevelAction.SOURCE_PROBLEM_SOLVER,
        msg.HighLevelAction.SOURCE_RANDOM,
    ) == (0, 1, 2)
    assert (
        msg.EpisodeStatus.STATE_IDLE,
        msg.EpisodeStatus.STATE_RUNNING,
        msg.EpisodeStatus.STATE_ENDED,
    ) == (0, 1, 2)
    assert (
        msg.EpisodeStatus.OUTCOME_NONE,
        msg.EpisodeStatus.OUTCOME_GOAL,
        msg.EpisodeStatus.OUTCOME_CAPTURED_BY_DEFENSE,
        msg.EpisodeStatus.OUTCOME_OUT_OF_BOUNDS,
        msg.EpisodeStatus.OUTCOME_OUT_OF_TIME,
    ) == (0, 1, 2, 3, 4)
    assert (
        msg.EpisodeStatus.END_NONE,
        msg.EpisodeStatus.END_RULES,
        msg.EpisodeStatus.END_WATCHDOG,
        msg.EpisodeStatus.END_VOID,
    ) == (0, 1, 2, 3)


def test_fields_match_the_architecture() -> None:
    expected = {
        msg.Ball: "center distance bearing confidence",
        msg.Goalpost: "side base distance bearing confidence",
        msg.Robot: "role center distance bearing angular_width confidence",
        msg.Detections: "header balls goalposts robots",
        msg.SoccerState: "header episode_id decision_id has_ball goal_distance goal_angle "
        "open_goal_angle opponent_distance opponent_angle goal_visible opponent_visible",
        msg.HighLevelAction: "header episode_id decision_id action source",
        msg.EpisodeStatus: "header episode_id state outcome near_miss decisions duration "
        "end_reason reason",
        msg.RobotState: "name role pose fallen controls_ball",
        msg.WorldState: "header ball ball_velocity robots period_end defense_has_ball "
        "episode_time since_touch ball_before",
        msg.CaseBaseStats: "header cases episodes goals retrieved created removed",
        srv.ResetWorld.Request: "scenario seed",
        srv.ResetWorld.Response: "success message",
        srv.RunEpisodes.Request: "scenario episodes seed",
        srv.RunEpisodes.Response: "accepted message",
    }
    for msg_type, names in expected.items():
        assert list(msg_type.get_fields_and_field_types()) == names.split(), msg_type.__name__
