"""Conversions between qcbrl_interfaces messages and the referee core's plain types."""

from __future__ import annotations

import math
from typing import Any

from qcbrl_core.domains.soccer.rules import PlaySnapshot
from qcbrl_interfaces.msg import EpisodeStatus, WorldState
from qcbrl_referee.referee_core import RobotSnapshot, StatusData, WorldSnapshot


def stamp_seconds(stamp: Any) -> float:
    """A builtin_interfaces/Time as float seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def facts_from_msg(msg: WorldState) -> PlaySnapshot | None:
    """The rules' facts of a period-end WorldState (None for any other state, and for one
    recorded before these fields, which has no ``period_end``): exactly the sim's numbers."""
    if not getattr(msg, "period_end", False):
        return None
    b, p = msg.ball.position, msg.ball_before
    before = (float(p.x), float(p.y), float(p.z))
    return PlaySnapshot(
        (float(b.x), float(b.y), float(b.z)),
        bool(msg.defense_has_ball),
        float(msg.since_touch),
        float(msg.episode_time),
        None if any(math.isnan(v) for v in before) else before,
    )


def snapshot_from_msg(msg: WorldState) -> WorldSnapshot:
    """A WorldState message as :class:`WorldSnapshot` (with its facts at a period end)."""
    b = msg.ball.position
    v = msg.ball_velocity.linear
    robots = tuple(
        RobotSnapshot(
            r.name,
            int(r.role),
            float(r.pose.position.x),
            float(r.pose.position.y),
            bool(r.controls_ball),
        )
        for r in msg.robots
    )
    return WorldSnapshot(
        stamp_seconds(msg.header.stamp), (b.x, b.y, b.z), (v.x, v.y), robots, facts_from_msg(msg)
    )


def status_msg(status: StatusData, stamp: Any = None) -> EpisodeStatus:
    """The EpisodeStatus message of ``status``."""
    msg = EpisodeStatus()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.episode_id = status.episode_id
    msg.state = int(status.state)
    msg.outcome = int(status.outcome)
    msg.near_miss = bool(status.near_miss)
    msg.decisions = status.decisions
    msg.duration = float(status.duration)
    msg.end_reason = int(status.end_reason)
    msg.reason = status.reason
    return msg
