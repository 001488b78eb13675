"""``camera/preview``: a small, rate-limited copy of the head camera for viewers.

A viewer (the live view, ``qcbrl_bringup.live_view``) needs neither every frame nor every
pixel, and each message it receives costs the process it runs in a wake-up of its executor
(on the decision loop's path when it runs beside the nodes, as ``qcbrl system --foxglove``
does). So the camera's publisher (the sim bridge, the loop bench's probe) also publishes, while
anyone subscribes (``get_subscription_count()``), every :data:`PREVIEW_PERIOD_S` wall seconds at
most, the frame shrunk :data:`PREVIEW_SHRINK` times on each side by averaging (OpenCV's
INTER_AREA), with the full frame's header. With no subscriber it costs a clock read per frame.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from qcbrl_ros import names, qos

#: At most one preview per this many wall seconds (a viewer's 10 fps).
PREVIEW_PERIOD_S = 0.1
#: The preview is the frame shrunk this many times on each side (426 x 240 -> 213 x 120).
PREVIEW_SHRINK = 2


def shrink(image: np.ndarray, factor: int = PREVIEW_SHRINK) -> np.ndarray:
    """An (h, w, 3) uint8 image shrunk ``factor`` times on each side (area averaging; at least
    1 x 1 pixel)."""
    import cv2

    h, w = image.shape[:2]
    size = (max(1, w // factor), max(1, h // factor))
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA)


class PreviewPublisher:
    """Publishes ``camera/preview`` (sensor_msgs/Image rgb8, sensor-data QoS) on ``node``.

    Args:
        node: the node that publishes the full frames.
        period_s: the least wall time between two previews [s].
    """

    def __init__(self, node: Any, period_s: float = PREVIEW_PERIOD_S) -> None:
        from sensor_msgs.msg import Image

        self._image = Image
        self._pub = node.create_publisher(Image, names.CAMERA_PREVIEW, qos.SENSOR)
        self.period_s = period_s
        self._last = -float("inf")
        self.published = 0

    def publish(self, image: np.ndarray, header: Any) -> bool:
        """Publish the preview of ``image`` (an (h, w, 3) uint8 RGB frame) with ``header``
        (the full frame's) if it is time and someone subscribes; whether it did."""
        now = time.monotonic()
        if now - self._last < self.period_s or self._pub.get_subscription_count() == 0:
            return False
        self._last = now
        small = np.ascontiguousarray(shrink(image))
        h, w = small.shape[:2]
        msg = self._image(header=header, height=h, width=w, encoding="rgb8", step=3 * w)
        msg.data = small.tobytes()
        self._pub.publish(msg)
        self.published += 1
        return True
