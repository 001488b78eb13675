"""The pipeline on frames of the real humanoid world (OP3 head camera) against its ground truth."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from qcbrl_perception.config import load_config
from qcbrl_perception.detector import Detector, Side
from qcbrl_tools.benches.perception import frame_mount
from qcbrl_tools.perception.humanoid_scene import HumanoidLayout, HumanoidSoccerScene

# Every test here runs the humanoid/system simulation (or shares a module fixture that does).
pytestmark = pytest.mark.slow

CONFIG = load_config()
DETECTOR = Detector(CONFIG)

LAYOUTS = [
    # standing 1.2 m before the ball, goal ahead with a goalkeeper
    HumanoidLayout((2.6, 0.0, 0.0), ball=(3.5, 0.1), robots={"goalkeeper": (4.3, -0.5, math.pi)}),
    # standing, ball 1.9 m ahead to the left, a defender on the right
    HumanoidLayout((1.0, -0.5, 0.3), ball=(2.8, 0.3), robots={"defender1": (2.6, -0.4, math.pi)}),
    # walking and turning while the ball lies 0.9 m ahead to the right, the left post in view
    HumanoidLayout((2.0, 1.0, -0.2), ball=(2.8, 0.6), walk=(0.15, 0.0, 0.3), walk_s=0.9),
]


@pytest.fixture(scope="module")
def humanoid() -> Iterator[HumanoidSoccerScene]:
    with HumanoidSoccerScene() as scene:
        yield scene


@pytest.mark.parametrize("layout", LAYOUTS)
def test_ball_on_humanoid_frames(humanoid: HumanoidSoccerScene, layout: HumanoidLayout) -> None:
    frame = humanoid.render(layout)
    assert not frame.fallen
    assert abs(frame.mount.height - CONFIG.mount.height) < 0.01  # the configured OP3 height
    ball = next(t for t in frame.truth if t.name == "ball")
    assert ball.full_view
    # configured height and offset, the frame's orientation (IMU + head joints)
    mount = frame_mount(frame, CONFIG.mount, "imu")
    detections = DETECTOR.detect(frame.image, "rgb8", frame.camera, mount)
    assert len(detections.balls) == 1
    found = detections.balls[0]
    assert abs(found.distance - ball.distance) <= 0.10 * ball.distance
    assert abs(math.degrees(found.bearing - ball.bearing)) <= 2.0


def test_goalkeeper_and_post_in_view(humanoid: HumanoidSoccerScene) -> None:
    for layout, name in ((LAYOUTS[0], "goalkeeper"), (LAYOUTS[1], "defender")):
        frame = humanoid.render(layout)
        mount = frame_mount(frame, CONFIG.mount, "imu")
        detections = DETECTOR.detect(frame.image, "rgb8", frame.camera, mount)
        robots = [r for r in detections.robots if r.role.name == name.upper()]
        assert len(robots) == 1  # arms and legs are one robot
        truth = next(t for t in frame.truth if t.name == name)
        assert abs(truth.distance - robots[0].distance) <= 0.15 * truth.distance
    frame = humanoid.render(LAYOUTS[2])
    post = next(t for t in frame.truth if t.name == "post_left")
    assert post.full_view
    mount = frame_mount(frame, CONFIG.mount, "imu")
    detections = DETECTOR.detect(frame.image, "rgb8", frame.camera, mount)
    near = [
        g
        for g in detections.goalposts
        if g.side in (Side.LEFT, Side.UNKNOWN) and abs(g.bearing - post.bearing) < math.radians(2)
    ]
    assert len(near) == 1 and abs(near[0].distance - post.distance) <= 0.10 * post.distance
