"""OP3 humanoid fidelity: scene, standing, walking, kicking, determinism, head camera."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported

import cv2  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from qcbrl_sim import op3_model  # noqa: E402
from qcbrl_sim.camera import HeadCamera, intrinsics_from_fovy  # noqa: E402
from qcbrl_sim.humanoid_players import ROLE_TINT, HumanoidScene, Op3Player  # noqa: E402
from qcbrl_sim.locomotion import HumanoidParams, Mode, leg_ik  # noqa: E402

# Every test here runs the humanoid/system simulation (or shares a module fixture that does).
pytestmark = pytest.mark.slow

ROLES = (("attacker", "attacker"), ("defender", "defender"), ("goalkeeper", "goalkeeper"))


@pytest.fixture(scope="module")
def solo() -> HumanoidScene:
    return HumanoidScene([("attacker", "attacker")])


def _reset(scene: HumanoidScene, ball: tuple[float, float] = (3.0, 3.0)) -> Op3Player:
    mujoco.mj_resetData(scene.model, scene.data)
    p = scene.players[0]
    p.set_pose(0.0, 0.0, 0.0)
    p.controller.falls = 0
    scene.place_ball(*ball)
    return p


def test_scene_has_three_tinted_roles() -> None:
    scene = HumanoidScene(ROLES)
    m = scene.model
    assert m.nu == 3 * op3_model.N_JOINTS
    for name, role in ROLES:
        ids = [i for i in range(m.ngeom) if m.body(m.geom_bodyid[i]).name == f"{name}_body_link"]
        assert ids, name
        for i in ids:
            assert tuple(np.round(m.geom_rgba[i], 3)) == ROLE_TINT[role]
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, f"{name}_egocentric") >= 0
    assert len({tuple(v) for v in ROLE_TINT.values()}) == 3


def test_stands_for_ten_seconds(solo: HumanoidScene) -> None:
    p = _reset(solo)
    solo.step(10.0)
    x, y, yaw = p.pose()
    assert not p.fallen and p.controller.falls == 0
    assert solo.data.qpos[2] > 0.2
    assert math.hypot(x, y) < 0.05 and abs(yaw) < 0.05


def test_walks_forward_without_falling(solo: HumanoidScene) -> None:
    p = _reset(solo)
    p.command(0.15, 0.0, 0.0)
    solo.step(8.0)
    x, y, _ = p.pose()
    assert p.controller.falls == 0
    assert x > 0.6 and abs(y) < 0.3


def test_turns_on_the_spot(solo: HumanoidScene) -> None:
    p = _reset(solo)
    p.command(0.0, 0.0, 0.6)
    solo.step(2.0)
    assert 0.4 < p.pose()[2] < 1.6 and p.controller.falls == 0


def test_kick_moves_the_ball(solo: HumanoidScene) -> None:
    p = _reset(solo, ball=(0.17, -0.05))
    solo.step(0.5)
    start = np.array(solo.ball_position()[:2])
    assert p.kick(0.0, 1.0)
    assert p.kicking and not p.kick(0.0, 1.0)  # busy
    solo.step(4.0)
    moved = np.array(solo.ball_position()[:2]) - start
    assert moved[0] > 1.0 and abs(moved[1]) < 0.3 * moved[0]
    assert p.controller.falls == 0


def test_kick_refuses_a_ball_out_of_reach(solo: HumanoidScene) -> None:
    p = _reset(solo, ball=(0.8, 0.0))
    assert not p.kick(0.0, 1.0)
    with pytest.raises(ValueError, match="finite"):
        p.kick(float("nan"), 1.0)


def test_fall_is_detected_and_a_getup_starts(solo: HumanoidScene) -> None:
    p = _reset(solo)
    q = p._q
    solo.data.qpos[q + 2] = 0.08  # lying on the ground, tipped over
    solo.data.qpos[q + 3 : q + 7] = (math.cos(0.8), math.sin(0.8), 0.0, 0.0)
    solo.step(0.2)
    assert p.fallen and p.controller.falls == 1
    solo.step(0.6)
    assert p.controller.mode is Mode.GETUP and p.down


def test_same_seed_same_trajectory() -> None:
    def run(seed: int) -> np.ndarray:
        scene = HumanoidScene(ROLES[:2])
        rng = np.random.default_rng(seed)
        for _ in range(4):
            for p in scene.players:
                p.command(*rng.uniform([-0.05, -0.05, -0.5], [0.2, 0.05, 0.5]))
            scene.step(0.5)
        return scene.data.qpos.copy()

    a, b = run(7), run(7)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, run(8))


def test_bad_commands_and_parameters(solo: HumanoidScene) -> None:
    with pytest.raises(ValueError, match="finite"):
        solo.players[0].command(float("nan"), 0.0, 0.0)
    with pytest.raises(ValueError, match="unknown keys in 'gait'"):
        HumanoidParams.from_dict({"gait": {"speed": 1.0}})
    with pytest.raises(ValueError, match="finite number"):
        HumanoidParams.from_dict({"kick": {"lift": "high"}})


def test_leg_ik_reproduces_the_bent_knee_pose() -> None:
    # stand_bent_knees: hip -0.597, knee 1.131 about +y; the ankle keeps the foot flat.
    _, roll, hip, knee, ankle, _ = leg_ik(0.0059, 0.0, 0.186, 0.0)
    assert abs(roll) < 1e-9
    assert hip == pytest.approx(-0.597, abs=0.02) and knee == pytest.approx(1.131, abs=0.02)
    assert hip + knee + ankle == pytest.approx(0.0, abs=1e-9)


def test_missing_asset_wheel_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(op3_model.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(op3_model.Op3AssetsMissingError, match="pip install"):
        op3_model.op3_xml_path()


def test_intrinsics_follow_fovy() -> None:
    k = intrinsics_from_fovy(43.3, 320, 240)
    assert k.fx == k.fy == pytest.approx(120.0 / math.tan(math.radians(43.3) / 2))
    assert (k.cx, k.cy) == (159.5, 119.5)
    assert k.project(np.array([0.0, 0.0, 2.0])) == (159.5, 119.5)
    assert k.k.shape == (3, 3) and k.p.shape == (3, 4)


def test_head_camera_sees_the_ball_where_the_intrinsics_put_it() -> None:
    scene = HumanoidScene([("attacker", "attacker")])
    p = _reset(scene, ball=(0.6, 0.05))
    scene.step(0.5)
    cam = HeadCamera(scene.model, "attacker_egocentric")
    try:
        frame = cam.render(scene.data)
    finally:
        cam.close()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
    orange = cv2.inRange(hsv, (5, 150, 100), (20, 255, 255)) > 0
    assert orange.sum() > 200
    # The blob's centre matches the projection of the ball centre through K.
    d = scene.data
    cid = cam.camera_id
    rel = d.cam_xmat[cid].reshape(3, 3).T @ (np.array(scene.ball_position()) - d.cam_xpos[cid])
    u, v = cam.intrinsics.project(np.array([rel[0], -rel[1], -rel[2]]))
    vs, us = np.nonzero(orange)
    assert abs(us.mean() - u) < 6 and abs(vs.mean() - v) < 6
    assert p.name == "attacker"


def test_hfo_env_runs_with_humanoid_fidelity() -> None:
    from qcbrl_sim.hfo_env import HfoEnv

    env = HfoEnv("1v2", fidelity="humanoid", seed=3)
    assert all(isinstance(p, Op3Player) for p in env.world.players)
    m = env.world.model
    assert m.opt.timestep <= 0.004 + 1e-12
    env.reset(seed=3)
    t0 = env.world.time
    _, _, _, _, info = env.step(0)
    assert env.world.time > t0 and "features" in info
    assert not any(p.fallen for p in env.world.players)
