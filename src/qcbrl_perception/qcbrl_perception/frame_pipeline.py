"""What perception_node does with a frame, without rclpy: checks, pipeline, pairing, warnings.

- :func:`analyse_frame`: an Image (message or :class:`~qcbrl_perception.image_convert.RawImage`)
  and the latest camera model in, detections and the paper's state out, or the reason the frame
  cannot be used (unsupported encoding, zero size, step mismatch, missing or bad camera info).
- :func:`decision_sync`: the shared stamp synchronizer (:class:`qcbrl_ros.sync.StampSync`) set
  up for perception_node: camera frames, the sim bridge's decision points and the per-frame
  camera mounts of ``camera/pose`` (one with each frame, the same stamp) joined by
  ``header.stamp`` (either may arrive first; contracts.md, "Perception ids").
- :class:`WarningLimiter`: at most one warning of a kind per period, counting the ones held back.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

from qcbrl_core.domains.soccer.state import NOT_VISIBLE, StateInput
from qcbrl_perception.config import PerceptionConfig
from qcbrl_perception.detector import Detections, Detector
from qcbrl_perception.geometry import CameraModelError, CameraMount, PinholeCamera
from qcbrl_perception.image_convert import ImageFormatError, ImageLike, image_to_array
from qcbrl_perception.state import perceived_state
from qcbrl_ros.sync import Frame as SyncFrame
from qcbrl_ros.sync import StampSync, Stream

Frame = TypeVar("Frame")


@dataclass(frozen=True)
class FrameResult:
    """The outcome of one frame: detections and state, or ``problem`` when it was skipped.

    ``problem_kind`` names the kind of problem (for rate-limiting warnings); ``state`` is
    :data:`~qcbrl_core.domains.soccer.state.NOT_VISIBLE` for a skipped frame.
    """

    detections: Detections | None
    state: StateInput
    problem: str | None = None
    problem_kind: str | None = None

    @property
    def ok(self) -> bool:
        """True when the frame went through the pipeline."""
        return self.problem is None


def camera_from_info(info: object) -> PinholeCamera:
    """The camera model of a ``sensor_msgs/CameraInfo`` (duck-typed: ``k``, ``width``, ``height``).

    Raises:
        CameraModelError: K missing, not finite, non-positive focal lengths, zero size.
    """
    return PinholeCamera.from_k(getattr(info, "k", None), info.width, info.height)


def analyse_frame(
    image: ImageLike,
    camera: PinholeCamera | None,
    detector: Detector,
    camera_problem: str | None = None,
    mount: CameraMount | None = None,
) -> FrameResult:
    """Convert, check and run the pipeline on one frame; never raises for bad input.

    Args:
        image: the frame.
        camera: the latest valid camera model, or ``None``.
        detector: the pipeline.
        camera_problem: why the latest camera info was rejected, if it was.
        mount: the camera's pose for this frame (``camera/pose``); ``None``: the configured one.
    """
    if camera is None:
        why = camera_problem or "no camera info received yet"
        return FrameResult(None, NOT_VISIBLE, f"frame skipped: {why}", "camera_info")
    try:
        array = image_to_array(image)
    except ImageFormatError as exc:
        return FrameResult(None, NOT_VISIBLE, f"frame skipped: {exc}", "image")
    try:
        detections = detector.detect(array, image.encoding, camera, mount)
    except ImageFormatError as exc:
        return FrameResult(None, NOT_VISIBLE, f"frame skipped: {exc}", "image")
    except CameraModelError as exc:
        return FrameResult(None, NOT_VISIBLE, f"frame skipped: {exc}", "camera_info")
    state = perceived_state(detections, detector.config.goalpost.radius)
    if detections.empty:
        return FrameResult(detections, state, None, "empty")
    return FrameResult(detections, state)


def pipeline_config_problem(config: PerceptionConfig) -> str | None:
    """A sentence when nothing at all would be detected with ``config`` (all classes off)."""
    if not any(c.enabled for c in config.colours.values()):
        return "every colour class is disabled: nothing will be detected"
    return None


#: The streams of :func:`decision_sync`.
IMAGE, DECISION, POSE = "image", "decision", "pose"


@dataclass(frozen=True)
class Decision:
    """A decision point of the sim bridge: the frame stamp and the ids to copy."""

    stamp_ns: int
    episode_id: int
    decision_id: int


@dataclass(frozen=True)
class Job(Generic[Frame]):
    """A frame to process and the decision it answers (``None``: not a decision frame)."""

    frame: Frame
    decision: Decision | None


def decision_sync(
    frame_buffer: int, clock: Callable[[], float] = time.monotonic
) -> StampSync[object]:
    """perception_node's join of camera frames, camera poses and decision points by stamp.

    Either of a frame and its decision point may arrive first (contracts.md, "Perception ids"):

    - :data:`IMAGE`: the newest ``frame_buffer`` frames, the newest per stamp, kept after a
      join, so that a decision point sent again with its frame pairs once more;
    - :data:`DECISION` (:class:`Decision`): waits for its frame; a copy (re-sent, same stamp)
      replaces it; bounded by ``expire(DECISION, decision_timeout)`` with ``clock`` (monotonic:
      in lockstep sim time stands still while the sim waits for this very answer);
    - :data:`POSE` (:class:`~qcbrl_perception.geometry.CameraMount`, optional): the newest
      ``frame_buffer`` camera mounts, looked up by the frame's stamp (``peek``).

    >>> sync = decision_sync(4)
    >>> sync.add(IMAGE, 7, "frame"), sync.waiting(DECISION)
    ([], 0)
    >>> [f[IMAGE] for f in sync.add(DECISION, 7, Decision(7, 1, 1))]
    ['frame']
    """
    return StampSync(
        [
            Stream(IMAGE, replace=True, reuse=True),
            Stream(DECISION, replace=True, capacity=None),
            Stream(POSE, required=False, replace=True, reuse=True),
        ],
        capacity=max(1, int(frame_buffer)),
        clock=clock,
    )


def job_of(frame: SyncFrame[object]) -> Job[object]:
    """The job of a joined decision frame."""
    decision = frame[DECISION]
    assert isinstance(decision, Decision)
    return Job(frame[IMAGE], decision)


class WarningLimiter:
    """At most one warning per kind every ``period`` seconds.

    >>> t = [0.0]
    >>> w = WarningLimiter(5.0, clock=lambda: t[0])
    >>> w.admit("image"), w.admit("image"), w.admit("camera_info")
    ((True, 0), (False, 0), (True, 0))
    >>> t[0] = 6.0
    >>> w.admit("image")
    (True, 1)
    """

    def __init__(self, period: float, clock: Callable[[], float] = time.monotonic) -> None:
        self._period = period
        self._clock = clock
        self._last: dict[str, float] = {}
        self._held: dict[str, int] = {}

    def admit(self, kind: str) -> tuple[bool, int]:
        """Whether to emit a warning of ``kind`` now, and how many were held back since the last."""
        now = self._clock()
        last = self._last.get(kind)
        if last is not None and now - last < self._period:
            self._held[kind] = self._held.get(kind, 0) + 1
            return False, 0
        self._last[kind] = now
        return True, self._held.pop(kind, 0)
