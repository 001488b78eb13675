"""Core types of the sim bridge <-> ROS messages (WorldState, Image, CameraInfo, Clock, ...).

Small pure functions over message classes; rclpy itself is not imported, so they are testable
without a context.
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Twist, Vector3
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from qcbrl_interfaces.msg import DecisionPoint, HighLevelAction, RobotState, WorldState
from qcbrl_sim.camera import CameraIntrinsics
from qcbrl_sim_bridge.bridge import DecisionPointInfo, WorldSnapshot

FIELD_FRAME = "field"
CAMERA_FRAME = "attacker/camera"
BASE_FRAME = "attacker/base_footprint"


def stamp_to_time(stamp: float) -> Time:
    """A builtin_interfaces/Time from seconds (rounded to the nanosecond).

    >>> t = stamp_to_time(1.25)
    >>> (t.sec, t.nanosec)
    (1, 250000000)
    """
    if not math.isfinite(stamp) or not 0.0 <= stamp < 2.0**31:
        raise ValueError(f"stamp must be a finite time in [0, 2^31) s, got {stamp!r}")
    ns = round(stamp * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def time_to_stamp(t: Time) -> float:
    """Seconds of a builtin_interfaces/Time."""
    return t.sec + t.nanosec * 1e-9


def header(stamp: float, frame_id: str) -> Header:
    """A std_msgs/Header at ``stamp`` (s) in ``frame_id``."""
    return Header(stamp=stamp_to_time(stamp), frame_id=frame_id)


def clock_msg(stamp: float) -> Clock:
    """rosgraph_msgs/Clock of the simulation time ``stamp``."""
    return Clock(clock=stamp_to_time(stamp))


def _pose(position, orientation) -> Pose:
    w, x, y, z = orientation
    return Pose(
        position=Point(x=float(position[0]), y=float(position[1]), z=float(position[2])),
        orientation=Quaternion(w=float(w), x=float(x), y=float(y), z=float(z)),
    )


def world_state_msg(snapshot: WorldSnapshot) -> WorldState:
    """qcbrl_interfaces/WorldState (frame ``field``) of a ground-truth snapshot; with the
    snapshot's rules facts, ``period_end`` and the facts' fields (an unknown ``ball_before``
    as NaN)."""
    v, w = snapshot.ball_velocity, snapshot.ball_angular_velocity
    msg = WorldState(
        header=header(snapshot.stamp, FIELD_FRAME),
        ball=_pose(snapshot.ball_position, snapshot.ball_orientation),
        ball_velocity=Twist(
            linear=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])),
            angular=Vector3(x=float(w[0]), y=float(w[1]), z=float(w[2])),
        ),
        robots=[
            RobotState(
                name=r.name,
                role=r.role,
                pose=_pose(r.position, r.orientation),
                fallen=r.fallen,
                controls_ball=r.controls_ball,
            )
            for r in snapshot.robots
        ],
    )
    f = snapshot.facts
    if f is not None:
        msg.period_end = True
        msg.defense_has_ball = bool(f.defense_controls)
        msg.episode_time = float(f.elapsed)
        msg.since_touch = float(f.since_touch)
        before = f.ball_before if f.ball_before is not None else (math.nan,) * 3
        msg.ball_before = Point(x=float(before[0]), y=float(before[1]), z=float(before[2]))
    return msg


def image_msg(image: np.ndarray, stamp: float, frame_id: str = CAMERA_FRAME) -> Image:
    """sensor_msgs/Image (rgb8, rows packed: step = 3 * width) of an (h, w, 3) uint8 array."""
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"expected an (h, w, 3) uint8 RGB image, got {image.dtype} {image.shape}")
    h, w, _ = image.shape
    msg = Image(
        header=header(stamp, frame_id),
        height=h,
        width=w,
        encoding="rgb8",
        is_bigendian=0,
        step=3 * w,
    )
    msg.data = np.ascontiguousarray(image).tobytes()
    return msg


def image_array(msg: Image) -> np.ndarray:
    """The (h, w, 3) uint8 array of an rgb8 Image (row padding beyond 3 * width dropped)."""
    if msg.encoding != "rgb8":
        raise ValueError(f"expected an rgb8 image, got encoding {msg.encoding!r}")
    if msg.step < 3 * msg.width or len(msg.data) < msg.step * msg.height:
        raise ValueError(
            f"image data too short: step {msg.step}, {msg.width}x{msg.height}, {len(msg.data)} B"
        )
    rows = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.step)
    return rows[:, : 3 * msg.width].reshape(msg.height, msg.width, 3).copy()


def camera_info_msg(k: CameraIntrinsics, stamp: float, frame_id: str = CAMERA_FRAME) -> CameraInfo:
    """sensor_msgs/CameraInfo (plumb-bob, no distortion, R = I, P = [K | 0]) of the intrinsics."""
    return CameraInfo(
        header=header(stamp, frame_id),
        height=k.height,
        width=k.width,
        distortion_model="plumb_bob",
        d=[float(v) for v in k.d],
        k=[float(v) for v in k.k.ravel()],
        r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p=[float(v) for v in k.p.ravel()],
    )


def camera_pose_msg(pose: object, stamp: float, frame_id: str = BASE_FRAME) -> PoseStamped:
    """geometry_msgs/PoseStamped of the camera's optical frame (``attacker/camera``, x right,
    y down, z forward) in the attacker's base frame (``pose``: an ``attacker_camera.CameraPose``).
    """
    p = np.asarray(pose.position, dtype=float)  # type: ignore[attr-defined]
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"camera position must be 3 finite numbers, got {p!r}")
    return PoseStamped(header=header(stamp, frame_id), pose=_pose(p, pose.quaternion))  # type: ignore[attr-defined]


def decision_point_msg(point: DecisionPointInfo) -> DecisionPoint:
    """qcbrl_interfaces/DecisionPoint (stamp = that of the frame taken at the decision)."""
    return DecisionPoint(
        header=header(point.stamp, CAMERA_FRAME),
        episode_id=point.episode_id,
        decision_id=point.decision_id,
    )


def action_fields(msg: HighLevelAction) -> tuple[int, int, int]:
    """(episode_id, decision_id, action) of a HighLevelAction."""
    return int(msg.episode_id), int(msg.decision_id), int(msg.action)
