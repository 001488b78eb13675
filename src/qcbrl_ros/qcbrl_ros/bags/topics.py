"""The system's topics, their QoS roles and QoS conversions for recording and playing.

QoS roles follow the topic table of docs/design/architecture.md. For lossless recording the
recorder adapts to the publishers it finds (as rosbag2 does): reliable only if every publisher is
reliable, transient local only if every publisher is, and KEEP_ALL history so that no burst
overwrites an unread message. The player offers what was recorded, with KEEP_ALL history on
volatile topics.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

from qcbrl_ros import names


@dataclass(frozen=True)
class TopicRole:
    """A system topic: its type and the QoS its publisher offers."""

    msgtype: str
    reliable: bool = True
    latched: bool = False
    depth: int = 10


SENSOR = {"reliable": False, "depth": 5}
LATCHED = {"latched": True, "depth": 1}

#: Every topic of the running system (names relative to the node namespace).
SYSTEM_TOPICS: dict[str, TopicRole] = {
    names.CLOCK: TopicRole("rosgraph_msgs/msg/Clock"),
    names.CAMERA_IMAGE: TopicRole("sensor_msgs/msg/Image", **SENSOR),
    names.CAMERA_INFO: TopicRole("sensor_msgs/msg/CameraInfo", **SENSOR),
    names.CAMERA_POSE: TopicRole("geometry_msgs/msg/PoseStamped", **SENSOR),
    names.WORLD_STATE: TopicRole("qcbrl_interfaces/msg/WorldState"),
    names.DECISION_POINT: TopicRole("qcbrl_interfaces/msg/DecisionPoint"),
    names.DETECTIONS: TopicRole("qcbrl_interfaces/msg/Detections"),
    names.PERCEPTION_STATE: TopicRole("qcbrl_interfaces/msg/SoccerState"),
    names.ACTION: TopicRole("qcbrl_interfaces/msg/HighLevelAction"),
    names.EPISODE: TopicRole("qcbrl_interfaces/msg/EpisodeStatus", **LATCHED),
    names.CASE_BASE: TopicRole("qcbrl_interfaces/msg/CaseBaseStats", **LATCHED),
}


def role_of(topic: str) -> TopicRole | None:
    """The system role of a topic given absolute or relative (``/camera/image_raw`` works)."""
    return SYSTEM_TOPICS.get(topic) or SYSTEM_TOPICS.get(topic.lstrip("/"))


def role_qos(role: TopicRole) -> QoSProfile:
    """The QoS a system topic's publisher offers."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=role.depth,
        reliability=ReliabilityPolicy.RELIABLE if role.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if role.latched else DurabilityPolicy.VOLATILE,
    )


def subscription_qos(offered: Sequence[QoSProfile]) -> QoSProfile:
    """A lossless subscription QoS compatible with every offered publisher QoS."""
    reliable = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def playback_qos(recorded: Sequence[Qos], role: TopicRole | None) -> QoSProfile:
    """The QoS the player offers: the recorded publisher's (else the role's), lossless."""
    if recorded:
        first = recorded[0]
        reliable = first.reliability != QosReliability.BEST_EFFORT
        latched = first.durability == QosDurability.TRANSIENT_LOCAL
        depth = max(1, int(first.depth))
    elif role is not None:
        reliable, latched, depth = role.reliable, role.latched, role.depth
    else:
        reliable, latched, depth = True, False, 10
    return QoSProfile(
        # A latched topic keeps its depth (late joiners get the latest only); others keep all.
        history=HistoryPolicy.KEEP_LAST if latched else HistoryPolicy.KEEP_ALL,
        depth=depth if latched else 1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _qos_time(d: Duration) -> QosTime:
    ns = int(d.nanoseconds)
    return QosTime(ns // 10**9, ns % 10**9)


def to_bag_qos(q: QoSProfile) -> Qos:
    """An rclpy QoS profile as stored in rosbag2 metadata (``offered_qos_profiles``)."""
    return Qos(
        history=QosHistory(int(q.history)),
        depth=int(q.depth),
        reliability=QosReliability(int(q.reliability)),
        durability=QosDurability(int(q.durability)),
        deadline=_qos_time(q.deadline),
        lifespan=_qos_time(q.lifespan),
        liveliness=QosLiveliness(int(q.liveliness)),
        liveliness_lease_duration=_qos_time(q.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(q.avoid_ros_namespace_conventions),
    )
