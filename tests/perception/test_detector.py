"""Segmentation and detection: painted images and rendered frames with known ground truth."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from qcbrl_perception.config import HsvRange, config_from_values, load_config
from qcbrl_perception.detector import Detector, Placement, Role, Side
from qcbrl_perception.geometry import CameraMount, PinholeCamera, View
from qcbrl_perception.image_convert import ImageFormatError
from qcbrl_perception.segmentation import (
    colour_mask,
    colour_masks,
    find_blobs,
    range_boxes,
    split_uprights,
    to_hsv,
)
from qcbrl_tools.perception.synthetic_scene import Layout

CONFIG = load_config()


def test_red_hue_wraps_through_zero() -> None:
    hsv = np.array([[[178, 200, 200], [2, 200, 200], [90, 200, 200]]], np.uint8)
    mask = colour_mask(hsv, HsvRange(170, 5, 100, 255, 50, 255))
    assert mask.tolist() == [[255, 255, 0]]


def test_grouped_colour_masks_equal_one_mask_per_range() -> None:
    """colour_masks tests overlapping hue ranges together first: the masks must be exactly
    colour_mask's, with the box of their pixels, for random frames and ranges (wrapping ones,
    ranges that overlap, touch, lie a few hues apart or far apart, and empty masks)."""
    rng = np.random.default_rng(15)
    hsv = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    hsv[..., 0] %= 180
    hsv[:20, :30, 0] = 60  # a patch no range below holds: some masks get small boxes
    for _ in range(60):
        ranges = []
        for _ in range(int(rng.integers(1, 6))):
            h0, h1 = (int(h) for h in rng.integers(0, 180, 2))
            s0, v0 = (int(v) for v in rng.integers(0, 250, 2))
            s1, v1 = int(rng.integers(s0, 256)), int(rng.integers(v0, 256))
            ranges.append(HsvRange(h0, h1, s0, s1, v0, v1))
        ranges.append(HsvRange(60, 60, 255, 255, 255, 255))  # empty: no pixel has S = V = 255
        for r, (mask, box) in zip(ranges, colour_masks(hsv, ranges), strict=True):
            expected = colour_mask(hsv, r)
            assert np.array_equal(mask, expected), r
            x, y, w, h = cv2.boundingRect(expected)
            assert box == ((x, y, x + w, y + h) if w else None), r


def test_blobs_and_gate_split() -> None:
    mask = np.zeros((60, 80), np.uint8)
    mask[5:8, 10:70] = 255  # crossbar
    mask[5:50, 10:15] = 255  # left upright
    mask[5:40, 64:70] = 255  # right upright
    (gate,) = find_blobs(mask, mask, 10)
    assert (gate.x, gate.w, gate.bottom_v) == (10, 60, 49.5)
    parts = split_uprights(mask, gate, 10)
    assert sorted((p.x, p.w, p.y + p.h) for p in parts) == [(10, 5, 50), (64, 6, 40)]


CAMERA = PinholeCamera.from_fovy(43.3, 426, 240)
MOUNT = CameraMount(height=0.45, pitch=0.4)


def _paint_ball(image: np.ndarray, x: float, y: float, scale: float = 1.0) -> None:
    """Paint the image of a ball of the configured radius at robot-frame (x, y): the cone of
    its silhouette projected (an ellipse off the image centre), ``scale`` times too wide or
    narrow for a ball there."""
    r = CONFIG.ball.radius
    view = View(CAMERA, MOUNT)
    centre = np.array([x, y, r]) - view.origin
    slant = float(np.linalg.norm(centre))
    n = centre / slant
    e1 = np.cross(n, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    a = math.atan(scale * math.tan(math.asin(r / slant)))
    rim = [
        math.cos(a) * n + math.sin(a) * (math.cos(t) * e1 + math.sin(t) * e2)
        for t in np.linspace(0.0, 2 * math.pi, 90, endpoint=False)
    ]
    outline = np.array([view.pixel(view.origin + d) for d in rim])
    cv2.fillPoly(image, [np.round(outline * 16).astype(np.int32)], (255, 128, 0), shift=4)


def _grass() -> np.ndarray:
    return np.full((240, 426, 3), (36, 119, 36), np.uint8)  # rgb, the reference field colour


def test_painted_ball_is_found_and_placed() -> None:
    image = _grass()
    _paint_ball(image, 1.5, -0.2)
    (ball,) = Detector(CONFIG).detect(image, "rgb8", CAMERA, MOUNT).balls
    assert abs(ball.distance - math.hypot(1.5, 0.2)) < 0.03 * math.hypot(1.5, 0.2)
    assert abs(ball.bearing - math.atan2(-0.2, 1.5)) < math.radians(0.5)
    assert ball.placed_by == Placement.GROUND and ball.confidence > 0.5


def test_ball_of_the_wrong_size_for_its_place_is_no_ball() -> None:
    for scale in (0.5, 1.8):  # an orange disc half or nearly twice a ball's size there
        image = _grass()
        _paint_ball(image, 1.5, -0.2, scale)
        assert not Detector(CONFIG).detect(image, "rgb8", CAMERA, MOUNT).balls


def test_one_ball_the_consistent_one_among_orange_things() -> None:
    image = _grass()
    _paint_ball(image, 2.0, 0.3)
    cv2.rectangle(image, (40, 150), (90, 175), (255, 128, 0), -1)  # an orange box, not round
    _paint_ball(image, 1.2, -0.4, 2.0)  # round, but twice a ball's size there
    balls = Detector(CONFIG).detect(image, "rgb8", CAMERA, MOUNT).balls
    assert len(balls) == 1
    assert abs(balls[0].distance - math.hypot(2.0, 0.3)) < 0.03 * math.hypot(2.0, 0.3)


def test_ball_cut_by_the_image_edge_is_fitted() -> None:
    image = _grass()
    view = View(CAMERA, MOUNT)
    # a ball whose centre is just left of the image: only part of its disc in view
    ray = view.ray(-4.0, 150.0)
    t = (view.origin[2] - CONFIG.ball.radius) / -ray[2]
    x, y, _ = view.origin + t * ray
    _paint_ball(image, x, y)
    (ball,) = Detector(CONFIG).detect(image, "rgb8", CAMERA, MOUNT).balls
    assert abs(ball.distance - math.hypot(x, y)) < 0.05 * math.hypot(x, y)
    assert abs(ball.bearing - math.atan2(y, x)) < math.radians(1.0)


def test_ball_partly_hidden_by_a_robot_is_fitted() -> None:
    image = _grass()
    _paint_ball(image, 1.5, 0.0)
    view = View(CAMERA, MOUNT)
    u, v = view.pixel(np.array([1.5, 0.0, CONFIG.ball.radius]))
    # a magenta leg in front of the ball's left third
    cv2.rectangle(image, (0, 0), (round(u) - 4, 239), (255, 0, 255), -1)
    (ball,) = Detector(CONFIG).detect(image, "rgb8", CAMERA, MOUNT).balls
    assert abs(ball.distance - 1.5) < 0.05 * 1.5
    assert abs(ball.bearing) < math.radians(1.0)


def test_mono_images_are_rejected() -> None:
    camera = PinholeCamera.from_fovy(43.3, 4, 4)
    with pytest.raises(ImageFormatError, match="needs an rgb8"):
        Detector(CONFIG).detect(np.zeros((4, 4, 1), np.uint8), "mono8", camera)


def _check(truth, det, rel: float) -> None:
    assert abs(det.distance - truth.distance) <= rel * truth.distance
    assert abs(det.bearing - truth.bearing) <= math.radians(1.0)


def test_rendered_frame_matches_ground_truth(scene) -> None:
    layout = Layout(
        camera_xy=(0.8, 0.0),
        camera_yaw=0.0,
        camera_height=0.45,
        camera_pitch=0.2,
        ball=(2.6, -0.3),
        robots={"defender": (2.9, 0.45, 0.4), "goalkeeper": (4.3, -0.6, math.pi)},
    )
    frame = scene.render(layout)
    truth = {t.name: t for t in frame.truth}
    dets = Detector(CONFIG).detect(frame.image, "rgb8", frame.camera, frame.mount)
    (ball,) = dets.balls
    _check(truth["ball"], ball, 0.03)
    sides = {p.side: p for p in dets.goalposts}
    assert set(sides) == {Side.LEFT, Side.RIGHT}
    _check(truth["post_left"], sides[Side.LEFT], 0.05)
    _check(truth["post_right"], sides[Side.RIGHT], 0.05)
    roles = {r.role: r for r in dets.robots}
    assert set(roles) == {Role.DEFENDER, Role.GOALKEEPER}
    for role in ("defender", "goalkeeper"):
        r = roles[Role[role.upper()]]
        assert abs(r.distance - truth[role].distance) <= 0.1 * truth[role].distance
        assert abs(r.bearing - truth[role].bearing) <= r.angular_width / 2


def test_empty_view_detects_nothing(scene) -> None:
    # looking away from the goal at bare grass and lines
    layout = Layout(camera_xy=(2.0, 0.0), camera_yaw=math.pi, camera_pitch=0.5)
    frame = scene.render(layout)
    dets = Detector(CONFIG).detect(frame.image, "rgb8", frame.camera, frame.mount)
    assert dets.empty


def test_disabled_classes_are_not_detected(scene) -> None:
    layout = Layout(camera_xy=(0.8, 0.0), camera_yaw=0.0, camera_pitch=0.2, ball=(2.5, 0.0))
    frame = scene.render(layout)
    config = config_from_values({"ball.enabled": False})
    dets = Detector(config).detect(frame.image, "rgb8", frame.camera, frame.mount)
    assert not dets.balls and dets.goalposts
    bgr = cv2.cvtColor(frame.image, cv2.COLOR_RGB2BGR)
    both = Detector(CONFIG).detect(bgr, "bgr8", frame.camera, frame.mount)
    assert len(both.balls) == 1
    assert to_hsv(bgr, "bgr8").tolist() == to_hsv(frame.image, "rgb8").tolist()


def test_partial_conversion_equals_the_whole_frame(scene) -> None:
    """detect converts and masks only the boxes where a colour group has pixels (a pre-pass on
    every 3rd row and column): inside them the HSV values are prepare()'s, the cleaned masks are
    those of the whole frame everywhere, and the raw masks too (in the noisy frame: inside the
    boxes; single noise pixels far from everything may be left out) — for a clean, a white-
    balance-shifted and a noisy frame, in rgb8, bgr8 and rgba8, at 320 x 240 and 426 x 240."""
    from qcbrl_tools.perception.degrade import CONDITIONS

    layout = Layout(
        camera_xy=(0.8, 0.0),
        camera_yaw=0.0,
        camera_height=0.45,
        camera_pitch=0.2,
        ball=(2.6, -0.3),
        robots={"defender": (2.9, 0.45, 0.4), "goalkeeper": (4.3, -0.6, math.pi)},
    )
    image = scene.render(layout).image
    wide = cv2.resize(image, (426, 240), interpolation=cv2.INTER_LINEAR)
    det = Detector(CONFIG)
    rng = np.random.default_rng(15)
    for base in (image, wide):
        for condition in ("clean", "white_balance_warm", "noise"):
            rgb = CONDITIONS[condition].apply(base, rng)
            variants = {
                "rgb8": rgb,
                "bgr8": cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                "rgba8": cv2.cvtColor(rgb, cv2.COLOR_RGB2RGBA),
            }
            for encoding, img in variants.items():
                part, where = det._prepare_parts(img, encoding)
                full = det.prepare(img, encoding)
                assert any(b is not None for b in where)
                inside = np.zeros(img.shape[:2], bool)  # where the ranges were tested
                for box in range_boxes(det._groups, where, len(det._enabled)):
                    if box is not None:
                        x0, y0, x1, y1 = box
                        inside[y0:y1, x0:x1] = True
                assert np.array_equal(part[inside], full[inside]), (condition, encoding)
                got, expected = det.masks(part, where), det.masks(full)
                for name in expected.raw:
                    assert np.array_equal(got.cleaned[name], expected.cleaned[name]), name
                    raw, ref = got.raw[name], expected.raw[name]
                    if condition != "noise":
                        assert np.array_equal(raw, ref), (condition, encoding, name)
                    assert np.array_equal(raw[inside], ref[inside]), (condition, encoding, name)
                    assert not raw[~inside].any()
