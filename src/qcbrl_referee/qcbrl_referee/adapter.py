"""Conversions between qcbrl_interfaces messages and the referee core's plain types."""

from __future__ import annotations

from typing import Any

from qcbrl_interfaces.msg import EpisodeStatus, WorldState
from qcbrl_referee.referee_core import RobotSnapshot, StatusData, WorldSnapshot


def stamp_seconds(stamp: Any) -> float:
    """A builtin_interfaces/Time as float seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def snapshot_from_msg(msg: WorldState) -> WorldSnapshot:
    """A WorldState message as :class:`WorldSnapshot`."""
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
    return WorldSnapshot(stamp_seconds(msg.header.stamp), (b.x, b.y, b.z), (v.x, v.y), robots)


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
