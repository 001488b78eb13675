"""qcbrl_ros.preview: ``camera/preview`` is the frame shrunk by area averaging, published over
real rclpy only while someone subscribes and at most once per period."""

from __future__ import annotations

import time

import numpy as np
from ros_testing import spin_until
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from qcbrl_ros import names, qos
from qcbrl_ros.preview import PreviewPublisher, shrink


def frame(h: int = 240, w: int = 426) -> np.ndarray:
    return np.random.default_rng(3).integers(0, 256, size=(h, w, 3), dtype=np.uint8)


def test_shrink_averages_each_two_by_two_block():
    image = frame(4, 6)
    small = shrink(image)
    assert small.shape == (2, 3, 3) and small.dtype == np.uint8
    blocks = image.astype(float).reshape(2, 2, 3, 2, 3).mean(axis=(1, 3))
    assert np.abs(small.astype(float) - blocks).max() <= 0.5 + 1e-9
    assert shrink(frame(1, 1)).shape == (1, 1, 3)


def test_preview_only_while_subscribed_and_at_most_once_per_period(ros_node, ros_executor):
    camera, viewer = ros_node("camera"), ros_node("viewer")
    preview = PreviewPublisher(camera, period_s=0.3)
    image = frame()
    header = Header(frame_id="attacker/camera")
    header.stamp.sec, header.stamp.nanosec = 12, 500
    assert not preview.publish(image, header)  # nobody subscribes: nothing built, nothing sent
    got: list[Image] = []
    viewer.create_subscription(Image, names.CAMERA_PREVIEW, got.append, qos.SENSOR)
    assert spin_until(ros_executor, lambda: preview._pub.get_subscription_count() > 0)
    assert preview.publish(image, header)
    assert not preview.publish(image, header)  # within the period
    assert spin_until(ros_executor, lambda: got)
    msg = got[0]
    assert (msg.width, msg.height, msg.encoding, msg.step) == (213, 120, "rgb8", 3 * 213)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 500)
    assert msg.header.frame_id == "attacker/camera"
    data = np.frombuffer(bytes(msg.data), np.uint8).reshape(120, 213, 3)
    assert np.array_equal(data, shrink(image))
    time.sleep(0.3)
    assert preview.publish(image, header)
    assert spin_until(ros_executor, lambda: len(got) == 2)
    assert preview.published == 2
