"""The live view: its scene (pure), and ``qcbrl system --foxglove PORT`` served to a
protocol-level client (``websockets``, subprotocol ``foxglove.sdk.v1``) that subscribes to every
advertised channel and must receive messages on each while the humanoid system plays."""

from __future__ import annotations

import json
import math
import socket
import struct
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


def test_system_serves_every_channel_to_a_foxglove_client(tmp_path):
    from websockets.sync.client import connect

    port = free_port()
    argv = ["--scenario", "1v2", "--episodes", "3", "--seed", "1", "--camera-rate", "2"]
    argv += ["--out", str(tmp_path / "run"), "--domain-id", str(ros_domain_id()), "--quiet"]
    argv += ["--foxglove", str(port), "--no-report"]
    result: list[int] = []
    thread = threading.Thread(target=lambda: result.append(system.main(argv)), daemon=True)
    thread.start()
    got: dict[str, bytes] = {}
    advertised: dict[int, dict] = {}
    deadline = time.monotonic() + 100
    ws = None
    while ws is None:
        try:
            ws = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"])
        except OSError:
            assert thread.is_alive() and time.monotonic() < deadline, "no live view server"
            time.sleep(0.2)
    with ws:
        while len(got) < len(CHANNELS) and time.monotonic() < deadline:
            try:
                frame = ws.recv(timeout=1.0)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get("op") == "advertise":
                    new = [c for c in msg["channels"] if c["id"] not in advertised]
                    advertised.update({c["id"]: c for c in new})
                    subs = [{"id": c["id"], "channelId": c["id"]} for c in new]
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            assert frame[0] == 1  # message data: opcode, subscription id, log time, payload
            sub_id, _ = struct.unpack_from("<IQ", frame, 1)
            got.setdefault(advertised[sub_id]["topic"], bytes(frame[13:]))
    thread.join(timeout=180)
    assert result == [0]
    assert {c["topic"] for c in advertised.values()} == set(CHANNELS)
    for c in advertised.values():
        assert c["schemaName"] == (CHANNELS[c["topic"]] or c["schemaName"])
        assert c["encoding"] == ("protobuf" if CHANNELS[c["topic"]] else "json")
    assert set(got) == set(CHANNELS), f"no message on {set(CHANNELS) - set(got)}"
    decision = json.loads(got["/qcbrl/decision"])
    assert decision["source"] in ("case", "problem_solver", "random", "fallback")
    assert decision["action"] in ("DRIBBLE", "SHOOT")
    episode = json.loads(got["/qcbrl/episode"])
    assert "cases" in episode
    assert len(got["/camera/image"]) > 426 * 240 * 3  # one rgb8 frame and its header fields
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
