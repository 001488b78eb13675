"""perception_node: camera frames in, ``perception/detections`` and ``perception/state`` out.

A thin node (docs/design/perception.md): the image callback only stores the frame (paired with its
decision point and camera pose by stamp, :func:`~qcbrl_perception.frame_pipeline.decision_sync`,
the shared :class:`~qcbrl_ros.sync.StampSync`); a worker thread runs
the OpenCV pipeline on the newest frame, decision frames first, and publishes. Parameters are the
schema of :mod:`qcbrl_perception.config`, read once at start (``--params-file
qcbrl_perception/data/perception.yaml``). Ids: a frame whose ``header.stamp`` equals a
``sim/decision_point``'s
gets its episode and decision ids and ``has_ball``; other frames decision_id 0 (contracts.md,
"Perception ids"). Camera pose: a ``camera/pose`` (geometry_msgs/PoseStamped, the optical frame
in the robot's base frame) with a frame's stamp gives that frame's mount
(``CameraMount.from_pose``); a frame without one uses the configured ``camera.*`` mount. Once
poses come, the worker waits up to :data:`POSE_WAIT_S` for a frame's pose.
"""

from __future__ import annotations

import sys
import threading
import time
from collections import deque

import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from qcbrl_core.domains.soccer.state import NOT_VISIBLE
from qcbrl_interfaces.msg import DecisionPoint, Detections, SoccerState
from qcbrl_perception.adapter import detections_to_msg, mount_from_pose_msg
from qcbrl_perception.config import NODE_NAME, SCHEMA, ConfigError, config_from_values
from qcbrl_perception.detector import Detector
from qcbrl_perception.frame_pipeline import (
    DECISION,
    IMAGE,
    POSE,
    Decision,
    FrameResult,
    Job,
    WarningLimiter,
    analyse_frame,
    camera_from_info,
    decision_sync,
    job_of,
    pipeline_config_problem,
)
from qcbrl_perception.geometry import CameraModelError, CameraMount, PinholeCamera
from qcbrl_ros import names, qos
from qcbrl_ros.node import run_node
from qcbrl_ros.params import ParamError
from qcbrl_ros.soccer_state import state_to_msg
from qcbrl_ros.sync import stamp_ns

#: Wall seconds the worker waits for a frame's camera pose (published with the frame) once
#: poses have been seen; then the frame uses the configured mount.
POSE_WAIT_S = 0.2


class PerceptionNode(Node):
    """The perception node; ``node_kwargs`` go to :class:`rclpy.node.Node` (context, overrides)."""

    def __init__(self, **node_kwargs: object) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        values = SCHEMA.declare(self)
        try:
            self.config = config_from_values(values)
        except ConfigError as exc:  # a combination (s_min > s_max...): the values are checked
            raise ParamError(None, str(exc)) from None
        node_cfg = self.config.node
        self.detector = Detector(self.config)
        self._warnings = WarningLimiter(node_cfg.warn_period)
        self._sync = decision_sync(node_cfg.frame_buffer)
        self._camera: PinholeCamera | None = None
        self._camera_problem: str | None = None
        self._episode_id = 0
        self._lock = threading.Condition()
        self._latest: Image | None = None
        self._decision_jobs: deque[Job[object]] = deque()
        self._stop = False

        self._detections_pub = self.create_publisher(Detections, names.DETECTIONS, qos.RELIABLE)
        self._state_pub = self.create_publisher(SoccerState, names.PERCEPTION_STATE, qos.RELIABLE)
        self.create_subscription(Image, names.CAMERA_IMAGE, self._on_image, qos.SENSOR)
        self.create_subscription(CameraInfo, names.CAMERA_INFO, self._on_camera_info, qos.SENSOR)
        self.create_subscription(PoseStamped, names.CAMERA_POSE, self._on_pose, qos.SENSOR)
        self.create_subscription(
            DecisionPoint, node_cfg.decision_topic, self._on_decision, qos.RELIABLE
        )
        # Wall clock (steady), never sim time: in lockstep sim time stands still while the sim
        # waits for the answer to the very decision whose frame is missing.
        self.create_timer(
            min(0.5, node_cfg.decision_timeout / 2),
            self._expire_decisions,
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )
        problem = pipeline_config_problem(self.config)
        if problem:
            self.get_logger().warning(problem)
        self._worker = threading.Thread(target=self._work, name="perception_worker", daemon=True)
        self._worker.start()
        enabled = [c.name for c in self.config.colours.values() if c.enabled]
        self.get_logger().info(
            f"perception up: detecting {', '.join(enabled) or 'nothing'}; decision points from "
            f"{node_cfg.decision_topic}, states on {names.PERCEPTION_STATE}"
        )

    # -- callbacks: store and hand over, nothing heavy ------------------------------------------
    def _on_camera_info(self, msg: CameraInfo) -> None:
        try:
            camera = camera_from_info(msg)
        except CameraModelError as exc:
            with self._lock:
                self._camera, self._camera_problem = None, f"bad camera info: {exc}"
            self._warn("camera_info", f"camera info rejected: {exc}")
            return
        with self._lock:
            self._camera, self._camera_problem = camera, None

    def _on_pose(self, msg: PoseStamped) -> None:
        try:
            mount = mount_from_pose_msg(msg)
        except CameraModelError as exc:
            self._warn(
                "pose", f"camera pose rejected ({exc}): that frame uses the configured mount"
            )
            return
        with self._lock:
            self._sync.add(POSE, stamp_ns(msg.header.stamp), mount)
            self._lock.notify_all()

    def _mount_for(self, stamp: int) -> CameraMount | None:
        """The frame's camera mount (``_lock`` held): waits up to POSE_WAIT_S once poses come."""
        mount = self._sync.peek(POSE, stamp)
        if mount is None and self._sync.stats(POSE).added:  # poses come: worth waiting for
            deadline = time.monotonic() + POSE_WAIT_S
            while mount is None and not self._stop:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._lock.wait(left)
                mount = self._sync.peek(POSE, stamp)
        assert mount is None or isinstance(mount, CameraMount)
        return mount

    def _on_image(self, msg: Image) -> None:
        with self._lock:
            frames = self._sync.add(IMAGE, stamp_ns(msg.header.stamp), msg)
            if frames:
                self._decision_jobs.extend(job_of(f) for f in frames)
            else:
                self._latest = msg
            self._lock.notify()

    def _on_decision(self, msg: DecisionPoint) -> None:
        with self._lock:
            self._episode_id = int(msg.episode_id)
            stamp = stamp_ns(msg.header.stamp)
            decision = Decision(stamp, int(msg.episode_id), int(msg.decision_id))
            for frame in self._sync.add(DECISION, stamp, decision):
                job = job_of(frame)
                if self._latest is job.frame:
                    self._latest = None
                self._decision_jobs.append(job)
                self._lock.notify()

    def _expire_decisions(self) -> None:
        with self._lock:
            late = self._sync.expire(DECISION, self.config.node.decision_timeout)
        for entry in late:
            decision = entry.item
            assert isinstance(decision, Decision)
            self._warn(
                "decision_timeout",
                f"no camera frame with the stamp of decision {decision.decision_id} of episode "
                f"{decision.episode_id}: state sent as not visible",
            )
            header = Header(frame_id=self.config.node.output_frame_id)
            header.stamp.sec = decision.stamp_ns // 1_000_000_000
            header.stamp.nanosec = decision.stamp_ns % 1_000_000_000
            self._state_pub.publish(
                state_to_msg(
                    NOT_VISIBLE.for_decision(decision.episode_id, decision.decision_id), header
                )
            )

    # -- worker: the OpenCV work ----------------------------------------------------------------
    def _work(self) -> None:
        while True:
            with self._lock:
                while not self._stop and not self._decision_jobs and self._latest is None:
                    self._lock.wait()
                if self._stop:
                    return
                if self._decision_jobs:
                    job = self._decision_jobs.popleft()
                else:
                    job, self._latest = Job(self._latest, None), None
                camera, camera_problem = self._camera, self._camera_problem
                episode_id = self._episode_id
                frame = job.frame
                assert isinstance(frame, Image)
                mount = self._mount_for(stamp_ns(frame.header.stamp))
            try:
                result = analyse_frame(frame, camera, self.detector, camera_problem, mount)
                self._publish(frame, result, job.decision, episode_id)
            except Exception as exc:  # noqa: BLE001 - the worker must outlive any one frame
                self.get_logger().error(f"perception worker: frame failed: {exc!r}")

    def _publish(
        self, image: Image, result: FrameResult, decision: Decision | None, episode_id: int
    ) -> None:
        if result.problem_kind is not None:
            problem = result.problem or "nothing detected in the frame: state not visible"
            self._warn(result.problem_kind, problem)
        header = Header(stamp=image.header.stamp, frame_id=self.config.node.output_frame_id)
        if result.detections is not None:
            self._detections_pub.publish(detections_to_msg(result.detections, header))
        elif decision is None:
            return  # a bad frame that answers no decision: skipped
        if decision is not None:
            state = result.state.for_decision(decision.episode_id, decision.decision_id)
        else:
            state = result.state.for_decision(episode_id, 0, has_ball=False)
        msg = state_to_msg(state, header)
        if rclpy.ok(context=self.context):
            self._state_pub.publish(msg)

    def _warn(self, kind: str, text: str) -> None:
        emit, held = self._warnings.admit(kind)
        if emit:
            more = f" ({held} more like it since the last warning)" if held else ""
            self.get_logger().warning(text + more)

    def destroy_node(self) -> None:
        """Stop the worker, then destroy the node."""
        with self._lock:
            self._stop = True
            self._lock.notify_all()
        if self._worker.is_alive() and threading.current_thread() is not self._worker:
            self._worker.join(timeout=2.0)
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Run perception_node (``--ros-args --params-file qcbrl_perception/data/perception.yaml``)."""
    return run_node(PerceptionNode, NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
