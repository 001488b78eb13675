"""Bad input never crashes and never makes up a detection; pairing of frames and decisions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from qcbrl_perception.config import config_from_values, load_config
from qcbrl_perception.detector import Detector
from qcbrl_perception.frame_pipeline import (
    DECISION,
    IMAGE,
    Decision,
    WarningLimiter,
    analyse_frame,
    camera_from_info,
    decision_sync,
    job_of,
)
from qcbrl_perception.geometry import CameraModelError, PinholeCamera
from qcbrl_perception.image_convert import RawImage, array_to_image
from qcbrl_tools.perception.synthetic_scene import Layout

DETECTOR = Detector(load_config())
CAMERA = PinholeCamera.from_fovy(43.3, 320, 240)


@pytest.mark.parametrize(
    ("image", "camera", "kind", "words"),
    [
        (RawImage(240, 320, "yuv422", 0, 640, bytes(640 * 240)), CAMERA, "image", "encoding"),
        (RawImage(0, 0, "rgb8", 0, 0, b""), CAMERA, "image", "zero-size"),
        (RawImage(240, 320, "rgb8", 0, 900, bytes(900 * 240)), CAMERA, "image", "step 900"),
        (array_to_image(np.zeros((240, 320), np.uint8), "mono8"), CAMERA, "image", "rgb8"),
        (array_to_image(np.zeros((240, 320, 3), np.uint8), "rgb8"), None, "camera_info", "no"),
        (
            array_to_image(np.zeros((120, 160, 3), np.uint8), "rgb8"),
            CAMERA,
            "camera_info",
            "320x240 but the image is 160x120",
        ),
    ],
)
def test_bad_frames_are_skipped(image, camera, kind: str, words: str) -> None:
    result = analyse_frame(image, camera, DETECTOR)
    assert not result.ok and result.detections is None
    assert result.problem_kind == kind and words in result.problem
    assert not result.state.goal_visible and math.isnan(result.state.goal_distance)


def test_empty_frame_is_not_visible() -> None:
    grass = np.full((240, 320, 3), (40, 130, 40), np.uint8)
    result = analyse_frame(array_to_image(grass, "rgb8"), CAMERA, DETECTOR)
    assert result.ok and result.detections.empty and result.problem_kind == "empty"
    assert not result.state.goal_visible and not result.state.opponent_visible


def test_good_frame_and_wrong_mount(scene) -> None:
    frame = scene.render(Layout(camera_xy=(0.8, 0.0), camera_yaw=0.0, camera_pitch=0.2))
    image = array_to_image(frame.image, "rgb8", step=320 * 3 + 4)
    # the node places objects with the configured camera mount
    right = Detector(config_from_values({"camera.pitch": 0.2, "camera.height": 0.45}))
    result = analyse_frame(image, CAMERA, right)
    assert result.ok and {p.side.name for p in result.detections.goalposts} == {"LEFT", "RIGHT"}
    # 14 degrees of pitch error: foot and width disagree by > 2x, so no posts are made up
    wrong = Detector(config_from_values({"camera.pitch": 0.45}))
    assert not analyse_frame(image, CAMERA, wrong).detections.goalposts


class Info:
    def __init__(self, k, width=320, height=240) -> None:
        self.k, self.width, self.height = k, width, height


def test_camera_info_checks() -> None:
    assert camera_from_info(Info(CAMERA.k())) == CAMERA
    with pytest.raises(CameraModelError, match="NaN"):
        camera_from_info(Info([math.nan] * 9))
    with pytest.raises(CameraModelError, match="0 values"):
        camera_from_info(Info([]))


def test_pairing_either_order_and_timeout() -> None:
    now = [0.0]
    sync = decision_sync(2, clock=lambda: now[0])
    assert sync.add(IMAGE, 10, "a") == []
    (job,) = map(job_of, sync.add(DECISION, 10, Decision(10, 3, 1)))  # frame first
    assert job.frame == "a" and (job.decision.episode_id, job.decision.decision_id) == (3, 1)
    assert sync.add(DECISION, 20, Decision(20, 3, 2)) == []  # decision first
    (job,) = map(job_of, sync.add(IMAGE, 20, "b"))
    assert job.frame == "b" and job.decision.decision_id == 2
    # the decision sent again (same stamp) pairs with the kept frame once more
    (job,) = map(job_of, sync.add(DECISION, 20, Decision(20, 3, 2)))
    assert job.frame == "b"
    sync.add(IMAGE, 30, "c")
    sync.add(IMAGE, 40, "d")  # buffer of 2: frame 20 and 10 gone
    assert sync.add(DECISION, 10, Decision(10, 3, 9)) == []
    assert sync.expire(DECISION, 1.0) == []  # not late yet
    now[0] = 2.0
    (late,) = sync.expire(DECISION, 1.0)
    assert late.item.decision_id == 9 and sync.waiting(DECISION) == 0


def test_a_decision_sent_again_before_its_frame_is_answered_once() -> None:
    """The sim re-sends a decision point with its frame (same stamp, same ids) when the first
    frame was lost: the copy replaces the waiting one, so the frame makes one job and nothing
    expires later (no not-visible state for an answered decision)."""
    now = [0.0]
    sync = decision_sync(4, clock=lambda: now[0])
    sync.add(DECISION, 10, Decision(10, 1, 1))  # its frame is lost
    now[0] = 0.5
    sync.add(DECISION, 10, Decision(10, 1, 1))  # sent again...
    (job,) = map(job_of, sync.add(IMAGE, 10, "frame"))  # ...with its frame
    assert job.decision.decision_id == 1
    now[0] = 10.0
    assert sync.expire(DECISION, 1.0) == [] and sync.stats(DECISION).replaced == 1


def test_warning_limiter_counts_held_back() -> None:
    now = [0.0]
    limiter = WarningLimiter(5.0, clock=lambda: now[0])
    assert limiter.admit("x") == (True, 0)
    assert limiter.admit("x") == (False, 0)
    assert limiter.admit("x") == (False, 0)
    now[0] = 5.5
    assert limiter.admit("x") == (True, 2)


def test_analyse_frame_uses_the_frames_mount() -> None:
    """The per-frame mount (camera/pose) goes to the detector; None means the configured one."""
    from qcbrl_perception.geometry import CameraMount

    seen: list = []

    class Recording(Detector):
        def detect(self, image, encoding, camera, mount=None):
            seen.append(mount)
            return super().detect(image, encoding, camera, mount)

    detector = Recording(config_from_values())
    grass = array_to_image(np.full((240, 320, 3), (40, 130, 40), np.uint8), "rgb8")
    mount = CameraMount(0.44, 0.2, yaw=0.4)
    analyse_frame(grass, CAMERA, detector, None, mount)
    analyse_frame(grass, CAMERA, detector)
    assert seen == [mount, None]
