"""perception_node end to end, launch-free: Image + CameraInfo + decision in, SoccerState out."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ros_testing import spin_until

rclpy = pytest.importorskip("rclpy")
msgs = pytest.importorskip("qcbrl_interfaces.msg")

from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import CameraInfo, Image  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from qcbrl_interfaces.msg import DecisionPoint, Detections, SoccerState  # noqa: E402
from qcbrl_perception.adapter import camera_info_msg, image_msg  # noqa: E402
from qcbrl_perception.frame_pipeline import DECISION, POSE  # noqa: E402
from qcbrl_perception.perception_node import PerceptionNode  # noqa: E402
from qcbrl_tools.perception.synthetic_scene import Layout  # noqa: E402

LAYOUT = Layout(
    camera_xy=(0.8, 0.0),
    camera_yaw=0.0,
    camera_height=0.45,
    camera_pitch=0.2,
    ball=(2.6, -0.3),
    robots={"goalkeeper": (4.3, -0.6, math.pi)},
)


def header(sec: int) -> Header:
    h = Header(frame_id="attacker/camera")
    h.stamp.sec = sec
    return h


@pytest.fixture
def wired(ros_context, ros_executor, ros_node):
    """The perception node (mount of LAYOUT), a feeder node and the received messages."""
    params = [
        Parameter("camera.height", value=LAYOUT.camera_height),
        Parameter("camera.pitch", value=LAYOUT.camera_pitch),
        Parameter("node.decision_timeout", value=0.3),
    ]
    node = PerceptionNode(context=ros_context, parameter_overrides=params)
    ros_executor.add_node(node)
    feeder = ros_node("feeder")
    got = {"state": [], "detections": []}
    feeder.create_subscription(SoccerState, "perception/state", got["state"].append, 10)
    feeder.create_subscription(Detections, "perception/detections", got["detections"].append, 10)
    pubs = {
        "image": feeder.create_publisher(Image, "camera/image_raw", qos_profile_sensor_data),
        "info": feeder.create_publisher(CameraInfo, "camera/camera_info", qos_profile_sensor_data),
        "decision": feeder.create_publisher(DecisionPoint, "sim/decision_point", 10),
    }
    try:
        assert spin_until(
            ros_executor,
            lambda: (
                all(p.get_subscription_count() > 0 for p in pubs.values())
                and feeder.count_publishers("perception/state") > 0
            ),
        )
        yield node, pubs, got, ros_executor
    finally:
        ros_executor.remove_node(node)
        node.destroy_node()


def decision(sec: int, decision_id: int) -> DecisionPoint:
    return DecisionPoint(header=header(sec), episode_id=4, decision_id=decision_id)


def states(got, decision_id):
    return [s for s in got["state"] if s.decision_id == decision_id]


def test_frame_to_soccer_state(wired, scene) -> None:
    node, pubs, got, executor = wired
    frame = scene.render(LAYOUT)
    info = camera_info_msg(frame.camera, header(1))
    # the decision arrives before its frame; camera info first
    pubs["info"].publish(info)
    assert spin_until(executor, lambda: node._camera is not None)
    pubs["decision"].publish(decision(1, 1))
    assert spin_until(executor, lambda: node._sync.waiting(DECISION) == 1)
    pubs["image"].publish(image_msg(frame.image, "rgb8", header(1), step=320 * 3 + 8))
    assert spin_until(executor, lambda: states(got, 1))
    (state,) = states(got, 1)
    assert state.episode_id == 4 and state.has_ball and state.goal_visible
    truth_left = next(t for t in frame.truth if t.name == "post_left")
    truth_right = next(t for t in frame.truth if t.name == "post_right")
    centre = 0.5 * (
        np.array([truth_left.x, truth_left.y]) + np.array([truth_right.x, truth_right.y])
    )
    assert state.goal_angle == pytest.approx(math.atan2(centre[1], centre[0]), abs=0.02)
    assert state.opponent_visible and state.header.stamp.sec == 1
    assert spin_until(executor, lambda: got["detections"])
    assert len(got["detections"][-1].balls) == 1

    # a frame with no decision: ids 0, has_ball false
    pubs["image"].publish(image_msg(frame.image, "rgb8", header(2)))
    assert spin_until(executor, lambda: [s for s in got["state"] if s.header.stamp.sec == 2])
    (plain,) = [s for s in got["state"] if s.header.stamp.sec == 2]
    assert plain.decision_id == 0 and not plain.has_ball and plain.episode_id == 4


def test_bad_input_gives_not_visible_states(wired) -> None:
    node, pubs, got, executor = wired
    bad = Image(header=header(5), height=2, width=2, encoding="yuv422", step=4, data=bytes(8))
    pubs["image"].publish(bad)  # no camera info yet, bad encoding: skipped, no crash
    pubs["decision"].publish(decision(5, 2))
    assert spin_until(executor, lambda: states(got, 2))
    (state,) = states(got, 2)
    assert not state.goal_visible and math.isnan(state.goal_distance) and state.has_ball

    nan_info = CameraInfo(header=header(6), width=320, height=240, k=[math.nan] * 9)
    pubs["info"].publish(nan_info)
    assert spin_until(executor, lambda: node._camera_problem is not None)
    grass = np.full((240, 320, 3), (40, 130, 40), np.uint8)
    pubs["image"].publish(image_msg(grass, "rgb8", header(6)))
    pubs["decision"].publish(decision(6, 3))
    assert spin_until(executor, lambda: states(got, 3))
    assert not states(got, 3)[0].goal_visible
    # a decision whose frame never comes: answered as not visible after the timeout
    pubs["decision"].publish(decision(7, 4))
    assert spin_until(executor, lambda: states(got, 4), timeout_s=5.0)
    assert not states(got, 4)[0].opponent_visible
    assert not got["detections"]  # nothing was made up
    assert node._worker.is_alive()


def test_camera_pose_gives_the_frame_its_mount(wired, scene) -> None:
    """A camera/pose with a frame's stamp is that frame's mount: a head panned 0.3 rad left
    turns every bearing 0.3 rad left; a frame without a pose uses the configured mount."""
    from geometry_msgs.msg import PoseStamped
    from scipy.spatial.transform import Rotation

    from qcbrl_perception.geometry import CameraMount

    node, pubs, got, executor = wired
    pose_pub = node.create_publisher(PoseStamped, "camera/pose", qos_profile_sensor_data)
    frame = scene.render(LAYOUT)
    pubs["info"].publish(camera_info_msg(frame.camera, header(1)))
    assert spin_until(executor, lambda: node._camera is not None)
    panned = CameraMount(LAYOUT.camera_height, LAYOUT.camera_pitch, yaw=0.3)
    x, y, z, w = Rotation.from_matrix(panned.rotation()).as_quat()
    pose = PoseStamped(header=header(5))
    pose.header.frame_id = "attacker/base_footprint"
    pose.pose.position.z = LAYOUT.camera_height
    pose.pose.orientation.x, pose.pose.orientation.y = float(x), float(y)
    pose.pose.orientation.z, pose.pose.orientation.w = float(z), float(w)
    pose_pub.publish(pose)
    assert spin_until(executor, lambda: node._sync.peek(POSE, 5_000_000_000) is not None)
    for sec in (5, 6):  # 5 has its pose, 6 has none (configured mount)
        pubs["decision"].publish(decision(sec, sec))
        pubs["image"].publish(image_msg(frame.image, "rgb8", header(sec)))
        assert spin_until(executor, lambda sec=sec: states(got, sec))
    (with_pose,), (without,) = states(got, 5), states(got, 6)
    assert with_pose.goal_visible and without.goal_visible
    assert with_pose.goal_angle - without.goal_angle == pytest.approx(0.3, abs=0.01)
    assert with_pose.goal_distance == pytest.approx(without.goal_distance, rel=1e-6)


def test_the_node_logs_a_start_up_line_like_the_others(ros_context, capfd):
    """Every node says it is up (and how it is configured) when it has started."""
    node = PerceptionNode(context=ros_context)
    try:
        err = capfd.readouterr().err
        assert "[perception_node]: perception up: detecting ball, goalpost" in err, err
        assert "decision points from sim/decision_point" in err
    finally:
        node.destroy_node()
