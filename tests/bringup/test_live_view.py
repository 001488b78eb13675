"""The live view: its scene (pure), and ``qcbrl system --foxglove PORT`` served to a
protocol-level client (``websockets``, subprotocol ``foxglove.sdk.v1``) that subscribes to every
advertised channel and must receive messages on each while the humanoid system plays."""

from __future__ import annotations

import json
import math
import socket
import threading
import time

import pytest
from ros_testing import ros_domain_id

from qcbrl_bringup import live_view, system
from qcbrl_core.qualitative import DEFAULT_EOPRA, EopraConfig

CHANNELS = {
    "/camera/image": "foxglove.RawImage",
    "/qcbrl/scene": "foxglove.SceneUpdate",
    "/qcbrl/decision": "",
    "/qcbrl/episode": "",
}


def world(yaw: float = 0.0) -> live_view.WorldView:
    return live_view.WorldView(
        3.5,
        (1.2, 0.1, 0.07),
        (
            live_view.RobotPose("attacker", 1, 1.0, 0.0, yaw, True),
            live_view.RobotPose("defender", 2, 2.5, -0.4, math.pi),
            live_view.RobotPose("goalkeeper", 3, 4.2, 0.0, math.pi),
        ),
    )


def ring_radii(entities) -> list[float]:
    eopra = next(e for e in entities if e.id == "eopra")
    loops = [ln for ln in eopra.lines if ln.loop and len(ln.points) == 48]
    return [round(math.hypot(ln.points[0][0] - 1.0, ln.points[0][1]), 6) for ln in loops]


def test_scene_has_every_part_and_the_eopra_regions_scale_with_elevation():
    entities = live_view.scene_entities(world(), DEFAULT_EOPRA, goal_relation=9)
    ids = [e.id for e in entities]
    assert ids == [
        "field",
        "goals",
        "ball",
        "robot/attacker",
        "robot/defender",
        "robot/goalkeeper",
        "eopra",
    ]
    labels = [lb.text for e in entities for lb in e.labels if lb.text]
    assert labels == ["attacker (ball)", "defender", "goalkeeper"]
    assert ring_radii(entities) == list(DEFAULT_EOPRA.scaled_distance_boundaries)
    high = EopraConfig(elevation=2.0)
    assert ring_radii(live_view.scene_entities(world(), high)) == [
        2.0 * b for b in DEFAULT_EOPRA.distance_boundaries
    ]
    eopra = next(e for e in entities if e.id == "eopra")
    sectors = [ln for ln in eopra.lines if not ln.loop]
    assert len(sectors) == len(DEFAULT_EOPRA.orientation_edges_deg)
    outlined = [ln for ln in eopra.lines if ln.rgb == (1.0, 0.85, 0.0)]
    assert len(outlined) == 1  # the goal relation's region
    # The sectors turn with the attacker.
    turned = live_view.scene_entities(world(yaw=1.0), DEFAULT_EOPRA)
    tip = next(e for e in turned if e.id == "eopra").lines[len(DEFAULT_EOPRA.distance_boundaries)]
    x, y = tip.points[1][0] - 1.0, tip.points[1][1]
    assert math.isclose(math.atan2(y, x), 1.0 + math.radians(-30.0), abs_tol=1e-9)
    update = live_view.scene_update(entities, 3.5)
    assert "SceneUpdate" in type(update).__name__
    png = live_view.scene_png(entities, "scene")
    assert png.startswith(b"\x89PNG") and len(png) > 10_000


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_system_serves_every_channel_to_a_foxglove_client(tmp_path):
    port = free_port()
    argv = ["--scenario", "1v2", "--episodes", "3", "--seed", "1", "--camera-rate", "2"]
    argv += ["--out", str(tmp_path / "run"), "--domain-id", str(ros_domain_id()), "--quiet"]
    argv += ["--foxglove", str(port), "--no-report"]
    result: list[int] = []
    thread = threading.Thread(target=lambda: result.append(system.main(argv)), daemon=True)
    thread.start()
    client = live_view.FoxgloveClient(port, connect_timeout=100)
    try:
        deadline = time.monotonic() + 150
        while len(client.first) < len(CHANNELS) and time.monotonic() < deadline:
            assert client.error is None, client.error
            time.sleep(0.2)
    finally:
        client.close()
    thread.join(timeout=180)
    assert result == [0]
    advertised = client.advertised.values()
    assert {c["topic"] for c in advertised} == set(CHANNELS)
    for c in advertised:
        assert c["schemaName"] == (CHANNELS[c["topic"]] or c["schemaName"])
        assert c["encoding"] == ("protobuf" if CHANNELS[c["topic"]] else "json")
    got = client.first
    assert set(got) == set(CHANNELS), f"no message on {set(CHANNELS) - set(got)}"
    decision = json.loads(got["/qcbrl/decision"])
    assert decision["source"] in ("case", "problem_solver", "random", "fallback")
    assert decision["action"] in ("DRIBBLE", "SHOOT")
    episode = json.loads(got["/qcbrl/episode"])
    assert "cases" in episode
    # one camera/preview frame (the 426 x 240 frame shrunk to 213 x 120) and its header fields
    assert 213 * 120 * 3 < len(got["/camera/image"]) < 426 * 240 * 3
    assert len(got["/qcbrl/scene"]) > 1000


def test_live_view_port_in_use_is_one_clear_error(tmp_path, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        argv = ["--fidelity", "fast", "--episodes", "1", "--out", str(tmp_path / "run")]
        argv += ["--domain-id", str(ros_domain_id()), "--quiet", "--foxglove", str(port)]
        assert system.main(argv) == 1
    err = capsys.readouterr().err
    assert f"--foxglove {port}: cannot serve" in err and "Traceback" not in err


@pytest.mark.parametrize("port", ["-1", "70000"])
def test_bad_port_is_refused(port, capsys):
    with pytest.raises(SystemExit) as exc:
        system.parse_args(["--foxglove", port])
    assert exc.value.code == 2
    assert "--foxglove PORT must be in [0, 65535]" in capsys.readouterr().err


def test_image_fields_read_from_cdr_match_rclpy():
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Image

    msg = Image(height=3, width=5, encoding="rgb8", is_bigendian=0, step=15)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.header.frame_id = "attacker/camera"
    msg.data = bytes(range(45))
    raw = serialize_message(msg)
    sec, nsec, h, w, enc, step, data = live_view.image_from_cdr(raw)
    assert (sec, nsec, h, w, enc, step) == (12, 345, 3, 5, "rgb8", 15)
    assert bytes(data) == bytes(range(45))
    with pytest.raises(ValueError, match="truncated"):
        live_view.image_from_cdr(raw[:-10])


def test_record_scene_writes_the_scene_into_the_bag_folder(tmp_path):
    """``--record DIR --scene``: DIR is still a rosbag2 bag (rosbags reads it) and DIR/scene.mcap
    holds foxglove.SceneUpdate messages on /qcbrl/scene (protobuf), for Foxglove."""
    from mcap.reader import make_reader

    from qcbrl_ros.bags.reader import bag_info

    bag = tmp_path / "bag"
    argv = ["--fidelity", "fast", "--scenario", "1v1", "--episodes", "2", "--seed", "4"]
    argv += ["--out", str(tmp_path / "run"), "--domain-id", str(ros_domain_id()), "--quiet"]
    argv += ["--record", str(bag), "--scene", "--no-report"]
    assert system.main(argv) == 0
    info = bag_info(bag)
    assert any(t.name == "/sim/world_state" for t in info.topics)
    with (bag / system.SCENE_FILE).open("rb") as f:
        reader = make_reader(f)
        schemas = {s.name for s in reader.get_summary().schemas.values()}
        messages = [(c.topic, s.encoding) for s, c, _ in reader.iter_messages()]
    assert schemas == {"foxglove.SceneUpdate"}
    assert len(messages) >= 5 and set(messages) == {("/qcbrl/scene", "protobuf")}
    assert not list(tmp_path.glob("*.part"))


def test_scene_needs_record(capsys):
    with pytest.raises(SystemExit):
        system.parse_args(["--scene"])
    assert "--scene needs --record DIR" in capsys.readouterr().err


def test_take_pending_takes_every_waiting_message_in_order_without_an_executor(ros_context):
    from rclpy.node import Node
    from std_msgs.msg import String

    from qcbrl_ros import qos

    pub_node, sub_node = Node("talker", context=ros_context), Node("view", context=ros_context)
    try:
        sub = sub_node.create_subscription(String, "chatter", lambda _: None, qos.RELIABLE)
        pub = pub_node.create_publisher(String, "chatter", qos.RELIABLE)
        deadline = time.monotonic() + 10
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert live_view.take_pending(sub) == []
        for i in range(5):
            pub.publish(String(data=str(i)))
        got: list[str] = []
        while len(got) < 5 and time.monotonic() < deadline:
            got += [m.data for m in live_view.take_pending(sub)]
            time.sleep(0.02)
        assert got == ["0", "1", "2", "3", "4"]
        pub.publish(String(data="5"))
        pub.publish(String(data="6"))
        time.sleep(0.2)
        assert [m.data for m in live_view.take_pending(sub, limit=1)] == ["5"]
    finally:
        pub_node.destroy_node()
        sub_node.destroy_node()
