"""What ``qcbrl system`` keeps of a run for its report: how often each case was reused (from
``reasoner/explanation``) and a few head-camera decision frames with perception's detections
drawn (``camera/image_raw`` + ``camera/pose`` + ``perception/detections`` of a
``sim/decision_point``'s stamp joined by the shared :class:`~qcbrl_ros.sync.StampSync`, drawn
with the latest ``camera/camera_info``).

The frames are taken at the first decision of episodes spread over the run (the 1st, the last and
evenly between) and written as PNGs with ``frames.json`` (file, caption) into the run folder.
"""

from __future__ import annotations

import json
import threading
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from qcbrl_bringup.live_view import image_from_cdr
from qcbrl_bringup.report import CASE_USES, FRAMES_DIR, FRAMES_INDEX
from qcbrl_ros import names
from qcbrl_ros.node import spin_quietly
from qcbrl_ros.sync import Frame, StampSync, Stream, stamp_ns

#: Frames, poses, decisions and detections kept (per stream) while waiting for their partners.
KEEP = 16
DECISION, IMAGE, POSE, DETECTIONS = "decision", "image", "pose", "detections"
#: Colours (RGB) of the detections drawn, by kind and robot role.
BALL_RGB = (255, 140, 0)
POST_RGB = (255, 230, 0)
ROLE_RGB = {0: (200, 200, 200), 1: (255, 255, 255), 2: (255, 0, 255), 3: (255, 40, 40)}
ROLE_NAMES = {0: "robot", 1: "attacker", 2: "defender", 3: "goalkeeper"}


def frame_episodes(episodes: int, frames: int) -> set[int]:
    """Which episodes (1-based, in the order played) give a frame: the first, the last and
    evenly between.

    >>> sorted(frame_episodes(50, 4)), sorted(frame_episodes(2, 4))
    ([1, 17, 34, 50], [1, 2])
    """
    if episodes < 1 or frames < 1:
        return set()
    return {int(round(x)) for x in np.linspace(1, episodes, min(frames, episodes))}


def draw_detections(rgb: np.ndarray, view: Any, detections: Any) -> np.ndarray:
    """A copy of ``rgb`` with the detections of a Detections message drawn through ``view``
    (robot-frame positions projected to pixels): ball circles, post lines, robot boxes."""
    import cv2

    out = np.ascontiguousarray(rgb.copy())

    def px(point: np.ndarray) -> tuple[int, int] | None:
        uv = view.pixel(point)
        return None if uv is None else (int(round(uv[0])), int(round(uv[1])))

    for ball in detections.balls:
        c = np.array([ball.center.x, ball.center.y, ball.center.z])
        centre, edge = px(c), px(c + np.array([0.0, 0.0, max(c[2], 0.05)]))
        if centre and edge:
            radius = max(3, int(np.hypot(edge[0] - centre[0], edge[1] - centre[1])))
            cv2.circle(out, centre, radius, BALL_RGB, 2)
    for post in detections.goalposts:
        b = np.array([post.base.x, post.base.y, 0.0])
        foot, top = px(b), px(b + np.array([0.0, 0.0, 0.6]))
        if foot and top:
            cv2.line(out, foot, top, POST_RGB, 3)
    for robot in detections.robots:
        c = np.array([robot.center.x, robot.center.y, 0.0])
        half = max(0.1, 0.5 * float(robot.angular_width) * float(robot.distance))
        side = np.array([-c[1], c[0], 0.0]) / max(1e-6, float(np.hypot(c[0], c[1])))
        corners = [px(c - half * side), px(c + half * side + np.array([0.0, 0.0, 0.5]))]
        if all(corners):
            colour = ROLE_RGB.get(int(robot.role), ROLE_RGB[0])
            cv2.rectangle(out, corners[0], corners[1], colour, 2)
            label = ROLE_NAMES.get(int(robot.role), "robot")
            x, y = min(corners[0][0], corners[1][0]), min(corners[0][1], corners[1][1])
            cv2.putText(out, label, (x, max(10, y - 3)), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1)
    return out


class RunCapture:
    """A node (own executor thread) that keeps what the report needs of a run."""

    def __init__(
        self, context: Any, out_dir: Path, episodes: int, frames: int = 4, camera: bool = True
    ) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from std_msgs.msg import String

        self.out_dir = out_dir
        self.wanted = frame_episodes(episodes, frames) if camera else set()
        self.lock = threading.Lock()
        self.uses: Counter[int] = Counter()
        self.episode_order: list[int] = []
        # a wanted decision's (episode, decision id) with its frame, pose and detections; the
        # newest decision, frame and pose of a stamp count (a re-sent decision point comes
        # with copies), frame and pose stay for the copy's detections
        self.sync: StampSync[Any] = StampSync(
            [
                Stream(DECISION, replace=True),
                Stream(IMAGE, replace=True, reuse=True),
                Stream(POSE, replace=True, reuse=True),
                Stream(DETECTIONS),
            ],
            capacity=KEEP,
        )
        self.camera_info: Any = None
        self.saved: list[dict[str, str]] = []
        self.errors: list[str] = []
        self.node = Node("qcbrl_report_capture", context=context)
        reliable = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(String, names.EXPLANATION, self._on_explain, reliable)
        if self.wanted:
            from geometry_msgs.msg import PoseStamped
            from sensor_msgs.msg import CameraInfo, Image

            from qcbrl_interfaces.msg import DecisionPoint, Detections

            sensor = qos_profile_sensor_data
            # raw: only the stamp of a frame is read on arrival; the few frames the report
            # keeps are deserialised when drawn (a full 426 x 240 frame costs ~1.8 ms to
            # deserialise, on the decision loop's interpreter lock: docs/results/live_view.md)
            self.node.create_subscription(
                Image, names.CAMERA_IMAGE, self._on_image, sensor, raw=True
            )
            self.node.create_subscription(CameraInfo, names.CAMERA_INFO, self._on_info, sensor)
            self.node.create_subscription(PoseStamped, names.CAMERA_POSE, self._on_pose, sensor)
            self.node.create_subscription(
                DecisionPoint, names.DECISION_POINT, self._on_decision, reliable
            )
            self.node.create_subscription(
                Detections, names.DETECTIONS, self._on_detections, reliable
            )
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True, name="report capture")
        self._thread.start()

    def _spin(self) -> None:
        spin_quietly(self.executor)

    def _on_explain(self, msg: Any) -> None:
        data = json.loads(msg.data)
        if data.get("source") == "case" and data.get("case_id") is not None:
            with self.lock:
                self.uses[int(data["case_id"])] += 1

    def _on_info(self, msg: Any) -> None:
        self.camera_info = msg

    def _on_image(self, raw: bytes) -> None:
        try:
            sec, nanosec = image_from_cdr(raw)[:2]
        except ValueError as exc:
            self.errors.append(f"camera frame: {exc}")
            return
        self._add(IMAGE, sec * 1_000_000_000 + nanosec, raw)

    def _on_pose(self, msg: Any) -> None:
        self._add(POSE, stamp_ns(msg.header.stamp), msg)

    def _on_decision(self, msg: Any) -> None:
        with self.lock:
            episode = int(msg.episode_id)
            if episode not in self.episode_order:
                self.episode_order.append(episode)
            position = self.episode_order.index(episode) + 1
            wanted = position in self.wanted and int(msg.decision_id) == 1
        if wanted:
            self._add(DECISION, stamp_ns(msg.header.stamp), (episode, int(msg.decision_id)))

    def _on_detections(self, msg: Any) -> None:
        self._add(DETECTIONS, stamp_ns(msg.header.stamp), msg)

    def _add(self, stream: str, stamp: int, item: Any) -> None:
        """Queue a message (``stamp`` in ns); draw the decision frames it completes."""
        with self.lock:
            frames = self.sync.add(stream, stamp, item)
        for frame in frames:
            self._frame(frame)

    def _frame(self, frame: Frame[Any]) -> None:
        decision = frame[DECISION]
        if self.camera_info is None:
            return
        try:
            self._save(decision, frame[IMAGE], frame[POSE], frame[DETECTIONS])
        except Exception as exc:  # noqa: BLE001  (a frame the report cannot draw is left out)
            self.errors.append(f"frame of episode {decision[0]}: {exc}")

    def _save(self, decision: tuple[int, int], raw: bytes, pose: Any, detections: Any) -> None:
        """Draw the detections on the frame (``raw``: its serialised Image) and write it with
        its caption."""
        import cv2
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import Image

        from qcbrl_perception.adapter import mount_from_pose_msg
        from qcbrl_perception.geometry import PinholeCamera, View
        from qcbrl_perception.image_convert import image_to_array

        rgb = image_to_array(deserialize_message(raw, Image), "rgb8")
        info = self.camera_info
        camera = PinholeCamera.from_k(info.k, int(info.width), int(info.height))
        drawn = draw_detections(rgb, View(camera, mount_from_pose_msg(pose)), detections)
        folder = self.out_dir / FRAMES_DIR
        folder.mkdir(parents=True, exist_ok=True)
        name = f"episode_{decision[0]:04d}_decision_{decision[1]}.png"
        cv2.imwrite(str(folder / name), cv2.cvtColor(drawn, cv2.COLOR_RGB2BGR))
        caption = (
            f"episode {decision[0]}, decision {decision[1]}: {len(detections.balls)} ball, "
            f"{len(detections.goalposts)} posts, {len(detections.robots)} robots detected"
        )
        with self.lock:
            self.saved.append({"file": name, "caption": caption})
            (folder / FRAMES_INDEX).write_text(json.dumps(self.saved, indent=1), encoding="utf-8")

    def write_uses(self) -> Path:
        """Write ``case_uses.json`` (case id -> decisions that reused it) into the run folder."""
        path = self.out_dir / CASE_USES
        self.out_dir.mkdir(parents=True, exist_ok=True)
        with self.lock:
            path.write_text(json.dumps(dict(sorted(self.uses.items())), indent=1), "utf-8")
        return path

    def close(self) -> None:
        """Stop spinning, wait for the thread, destroy the node."""
        self.executor.shutdown(timeout_sec=1.0)
        self._thread.join(timeout=5.0)
        self.node.destroy_node()
