"""Messages <-> core types for perception_node (qcbrl_interfaces, sensor_msgs)."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from qcbrl_interfaces.msg import Ball, Detections, Goalpost, Robot
from qcbrl_perception import detector as core
from qcbrl_perception.geometry import CameraModelError, CameraMount, PinholeCamera
from qcbrl_perception.image_convert import array_to_image


def _point(v: tuple[float, float, float]) -> Point:
    return Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def detections_to_msg(detections: core.Detections, header: Header) -> Detections:
    """A ``qcbrl_interfaces/Detections`` of one frame's detections."""
    msg = Detections(header=header)
    msg.balls = [
        Ball(
            center=_point(b.center),
            distance=float(b.distance),
            bearing=float(b.bearing),
            confidence=float(b.confidence),
        )
        for b in detections.balls
    ]
    msg.goalposts = [
        Goalpost(
            side=int(g.side),
            base=_point(g.base),
            distance=float(g.distance),
            bearing=float(g.bearing),
            confidence=float(g.confidence),
        )
        for g in detections.goalposts
    ]
    msg.robots = [
        Robot(
            role=int(r.role),
            center=_point(r.center),
            distance=float(r.distance),
            bearing=float(r.bearing),
            angular_width=float(r.angular_width),
            confidence=float(r.confidence),
        )
        for r in detections.robots
    ]
    return msg


def image_msg(array: np.ndarray, encoding: str, header: Header, step: int | None = None) -> Image:
    """A ``sensor_msgs/Image`` of ``array`` (rows padded to ``step`` bytes if given)."""
    raw = array_to_image(array, encoding, step=step)
    return Image(
        header=header,
        height=raw.height,
        width=raw.width,
        encoding=raw.encoding,
        is_bigendian=raw.is_bigendian,
        step=raw.step,
        data=raw.data,
    )


def camera_info_msg(camera: PinholeCamera, header: Header) -> CameraInfo:
    """A ``sensor_msgs/CameraInfo`` of an undistorted pinhole camera."""
    k = camera.k()
    return CameraInfo(
        header=header,
        width=camera.width,
        height=camera.height,
        distortion_model="plumb_bob",
        d=[0.0] * 5,
        k=k,
        r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p=[k[0], 0.0, k[2], 0.0, 0.0, k[4], k[5], 0.0, 0.0, 0.0, 1.0, 0.0],
    )


def quaternion_matrix(w: float, x: float, y: float, z: float) -> np.ndarray:
    """The 3x3 rotation of a quaternion (normalised first).

    Raises:
        CameraModelError: a zero-length or non-finite quaternion.

    >>> quaternion_matrix(0.0, 0.0, 0.0, 2.0).round(6).tolist()
    [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    q = np.array([w, x, y, z], dtype=np.float64)
    n = float(np.linalg.norm(q))
    if not np.all(np.isfinite(q)) or n < 1e-9:
        raise CameraModelError(
            f"camera pose orientation is not a rotation: quaternion {q.tolist()}"
        )
    w, x, y, z = q / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def mount_from_pose_msg(msg: PoseStamped) -> CameraMount:
    """The per-frame camera mount of a ``camera/pose`` message: the camera's optical frame
    (x right, y down, z forward) in the robot's base frame (``base_footprint``).

    Raises:
        CameraModelError: the pose is not finite, not a rotation, or the camera is not above
            the ground.
    """
    o, p = msg.pose.orientation, msg.pose.position
    rotation = quaternion_matrix(o.w, o.x, o.y, o.z)
    return CameraMount.from_pose(rotation, np.array([p.x, p.y, p.z], dtype=np.float64))
