"""The SoccerState schema is defined once (qcbrl_core.domains.soccer.state.STATE_FIELDS): the
message has exactly those fields, and the one adapter (qcbrl_ros.soccer_state) round-trips."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("qcbrl_interfaces.msg")
from qcbrl_core.domains.soccer.state import NOT_VISIBLE, STATE_FIELDS, StateInput  # noqa: E402
from qcbrl_interfaces.msg import SoccerState  # noqa: E402
from qcbrl_ros.soccer_state import state_from_msg, state_to_msg  # noqa: E402

#: rosidl field type -> the table's Python type.
ROSIDL = {"uint32": int, "boolean": bool, "float": float}


def test_the_message_fields_are_the_tables_in_order_and_kind() -> None:
    fields = dict(SoccerState.get_fields_and_field_types())
    assert fields.pop("header") == "std_msgs/Header"
    assert [(name, ROSIDL[kind]) for name, kind in fields.items()] == list(STATE_FIELDS)


def test_a_state_round_trips_through_the_message_with_plain_types() -> None:
    state = StateInput(7, 3, True, 2.5, -0.25, 0.125, 1.5, 0.75, True, True)
    msg = state_to_msg(state)
    assert (msg.episode_id, msg.goal_angle, msg.opponent_visible) == (7, -0.25, True)
    back = state_from_msg(msg)
    assert back == state
    assert [type(getattr(back, name)) for name, _ in STATE_FIELDS] == [k for _, k in STATE_FIELDS]


def test_not_visible_keeps_its_nans_and_the_decisions_ids() -> None:
    msg = state_to_msg(NOT_VISIBLE.for_decision(4, 9))
    assert (msg.episode_id, msg.decision_id, msg.has_ball) == (4, 9, True)
    assert math.isnan(msg.goal_distance) and not msg.goal_visible
    back = state_from_msg(msg)
    assert math.isnan(back.open_goal_angle) and back.opponent_distance == 10.0


def test_the_header_is_copied() -> None:
    msg = SoccerState()
    msg.header.stamp.sec, msg.header.frame_id = 12, "base_footprint"
    out = state_to_msg(NOT_VISIBLE, msg.header)
    assert (out.header.stamp.sec, out.header.frame_id) == (12, "base_footprint")
