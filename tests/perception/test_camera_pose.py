"""camera/pose -> per-frame CameraMount (adapter), the pose buffer and analyse_frame's mount."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("geometry_msgs.msg")
from geometry_msgs.msg import PoseStamped  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from qcbrl_perception.adapter import mount_from_pose_msg, quaternion_matrix  # noqa: E402
from qcbrl_perception.frame_pipeline import IMAGE, POSE, decision_sync  # noqa: E402
from qcbrl_perception.geometry import CameraModelError, CameraMount  # noqa: E402


def pose_msg(mount: CameraMount) -> PoseStamped:
    msg = PoseStamped()
    x, y, z, w = Rotation.from_matrix(mount.rotation()).as_quat()
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = float(x), float(y), float(z), float(w)
    p = msg.pose.position
    p.x, p.y, p.z = mount.offset_x, mount.offset_y, mount.height
    return msg


@pytest.mark.parametrize(
    "mount",
    [
        CameraMount(0.44, 0.2, yaw=0.6, offset_x=0.03, roll=0.05, offset_y=-0.01),
        CameraMount(0.43, 0.5, yaw=-1.1),
        CameraMount(0.45, -0.1),
    ],
)
def test_pose_message_round_trips_to_the_mount(mount: CameraMount) -> None:
    back = mount_from_pose_msg(pose_msg(mount))
    for name in ("height", "pitch", "yaw", "offset_x", "roll", "offset_y"):
        assert getattr(back, name) == pytest.approx(getattr(mount, name), abs=1e-9), name


def test_quaternion_matrix_is_a_rotation_and_normalises() -> None:
    r = quaternion_matrix(2.0, 0.0, 0.0, 2.0)  # 90 deg about z, not unit length
    assert r @ np.array([1.0, 0.0, 0.0]) == pytest.approx([0.0, 1.0, 0.0])
    with pytest.raises(CameraModelError, match="not a rotation"):
        quaternion_matrix(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(CameraModelError, match="not a rotation"):
        quaternion_matrix(math.nan, 0.0, 0.0, 1.0)


def test_a_camera_below_the_ground_is_rejected() -> None:
    msg = pose_msg(CameraMount(0.44, 0.2))
    msg.pose.position.z = -0.1
    with pytest.raises(CameraModelError, match="height"):
        mount_from_pose_msg(msg)


def test_pose_buffer_keeps_the_newest() -> None:
    sync = decision_sync(2)
    mounts = [CameraMount(0.4 + 0.01 * i, 0.2) for i in range(3)]
    for i, m in enumerate(mounts):
        assert sync.add(POSE, i, m) == []  # a pose alone completes no frame
    assert sync.peek(POSE, 0) is None and sync.peek(POSE, 2) is mounts[2]
    assert sync.stats(POSE).evicted == 1 and sync.waiting(IMAGE) == 0
    newer = CameraMount(0.5, 0.2)
    sync.add(POSE, 2, newer)  # the newest pose of a stamp wins
    assert sync.peek(POSE, 2) is newer and sync.peek(POSE, 2) is newer  # and is kept
