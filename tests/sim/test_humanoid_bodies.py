"""OP3 bodies (issue 18): robot-robot contact, falls and get-ups, the incapable-player rule, and
a defender's body blocking a shot."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported

import dataclasses  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from qcbrl_sim.humanoid_players import (  # noqa: E402
    BODY_LINKS,
    DEFAULT_TOUCHLINE_Y,
    OFF_FIELD_MARGIN,
    HumanoidScene,
    load_humanoid_params,
)
from qcbrl_sim.locomotion import Mode, lying_on_front  # noqa: E402
from qcbrl_tools.benches.humanoid import robot_contacts  # noqa: E402


def test_each_robot_has_body_primitives_that_skip_itself_and_the_ball() -> None:
    scene = HumanoidScene([("a", "attacker"), ("d", "defender")], ball=True)
    m = scene.model
    shapes = [g for g in range(m.ngeom) if m.geom(g).name.endswith("_shape")]
    assert len(shapes) == 2 * len(BODY_LINKS)
    ball = m.geom("ball").id
    for g in shapes:
        ct, ca = int(m.geom_contype[g]), int(m.geom_conaffinity[g])
        assert not ct & ca  # never with the robot's own primitives
        assert not (ct & m.geom_conaffinity[ball] or m.geom_contype[ball] & ca)


@pytest.mark.slow  # seconds of humanoid physics
def test_a_walking_robot_collides_with_a_standing_one() -> None:
    scene = HumanoidScene([("a", "attacker"), ("d", "defender")], ball=False)
    walker, standing = scene.players
    walker.set_pose(0.0, 0.0, 0.0)
    standing.set_pose(0.8, 0.0, math.pi)
    scene.step(0.5)
    walker.command(0.15, 0.0, 0.0)
    deepest, touched = 0.0, 0
    for _ in range(700):
        scene.step(0.01)
        depths = robot_contacts(scene.model, scene.data)
        touched += bool(depths)
        deepest = max([deepest, *depths])
    assert touched > 0
    assert deepest <= 0.01
    # Without bodies the walker went through: 7 s at ~0.15 m/s is ~1 m, past the other robot.
    assert walker.pose()[0] < standing.pose()[0] - 0.15


def test_a_fallen_robot_lies_on_its_body_not_in_the_ground() -> None:
    scene = HumanoidScene([("a", "attacker")], ball=False)
    p = scene.players[0]
    p.set_pose(0.0, 0.0, 0.0)
    q = p._q
    scene.data.qpos[q + 2] = 0.15
    scene.data.qpos[q + 3 : q + 7] = (math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0)
    scene.step(0.4)
    assert p.fallen
    assert scene.data.qpos[q + 2] > 0.04  # the torso box (0.07 m deep in front) rests on the floor


def _push_over(scene: HumanoidScene, forwards: bool) -> None:
    p = scene.players[0]
    p.set_pose(0.0, 0.0, 0.3)
    scene.step(0.5)
    yaw = p.pose()[2] + (0.0 if forwards else math.pi)
    force = scene.data.xfrc_applied[p.body_id]
    force[:2] = (12.0 * math.cos(yaw), 12.0 * math.sin(yaw))
    scene.step(0.3)
    force[:] = 0.0


def test_a_pushed_robot_falls_and_tries_to_get_up() -> None:
    scene = HumanoidScene([("a", "attacker")], ball=False)
    p = scene.players[0]
    _push_over(scene, forwards=False)
    scene.step(0.4)
    assert p.fallen and p.controller.falls == 1
    assert p.down and not p.kicking
    assert not p.kick(0.0, 1.0)
    scene.step(0.6)
    assert p.controller.mode is Mode.GETUP and p.controller.attempts == 1


@pytest.mark.parametrize("forwards", [True, False], ids=["front", "back"])
def test_a_forced_fall_gets_up_by_itself_within_10_s(forwards: bool) -> None:
    scene = HumanoidScene([("a", "attacker")], ball=False)
    p = scene.players[0]
    _push_over(scene, forwards)
    fell_at = None
    for _ in range(150):
        scene.step(0.1)
        if fell_at is None and p.fallen:
            fell_at = scene.time
            assert lying_on_front(scene.data.qpos[p._q + 3 : p._q + 7]) is forwards
        if fell_at is not None and p.standing:
            break
    assert fell_at is not None and p.standing and not p.off_field
    assert p.controller.getups == 1 and p.controller.getup_failures == 0
    assert scene.time - fell_at <= 10.0
    p.command(0.15, 0.0, 0.0)  # it walks again
    x0 = p.pose()
    scene.step(2.0)
    assert not p.fallen and math.hypot(p.pose()[0] - x0[0], p.pose()[1] - x0[1]) > 0.15


def test_incapable_player_is_taken_off_and_comes_back_on_the_touchline() -> None:
    params = load_humanoid_params()
    fall = dataclasses.replace(params.fall, getup_attempts=1.0, penalty_s=2.0)
    scene = HumanoidScene(
        [("a", "attacker")], ball=False, params=dataclasses.replace(params, fall=fall)
    )
    p = scene.players[0]
    p.set_pose(1.0, 0.5, 0.0)
    q = p._q
    # Pinned on its back by a weight on the chest: the get-up cannot succeed.
    scene.data.qpos[q + 2] = 0.12
    scene.data.qpos[q + 3 : q + 7] = (math.cos(-math.pi / 4), 0.0, math.sin(-math.pi / 4), 0.0)
    force = scene.data.xfrc_applied[p.body_id]
    force[2] = -60.0
    for _ in range(120):
        scene.step(0.1)
        if p.off_field or p.standing:
            break
    force[:] = 0.0
    assert p.off_field and p.down and p.resets == 1
    assert p.controller.getup_failures == 1
    x, y, _ = p.pose()
    assert math.isclose(y, DEFAULT_TOUCHLINE_Y + OFF_FIELD_MARGIN, abs_tol=0.05)
    assert "incapable" in p.referee_log[0]
    p.command(0.2, 0.0, 0.0)  # ignored while off the field
    scene.step(1.0)
    assert p.off_field and math.isclose(p.pose()[1], y, abs_tol=0.05)
    scene.step(1.2)
    assert not p.off_field and not p.down
    assert math.isclose(p.pose()[1], DEFAULT_TOUCHLINE_Y, abs_tol=0.05)
    assert math.isclose(p.pose()[2], -math.pi / 2, abs_tol=0.1)  # facing into the field
    assert "touchline" in p.referee_log[-1]
    p._remove()  # taken off again, then an episode reset: every robot starts on the field
    assert p.off_field
    p.set_pose(0.0, 0.0, 0.0)
    assert not p.off_field and not p.down


def test_a_ball_shot_at_a_standing_defender_is_stopped_by_its_body() -> None:
    """The ball hits the defender's shins at ~0.65 m/s and stops there (MuJoCo's soft contact
    is nearly inelastic: it bounces back by a few mm/s), never passing the defender."""
    scene = HumanoidScene([("d", "defender")], ball=True)
    d = scene.players[0]
    d.set_pose(1.0, 0.0, math.pi)  # facing the shot
    scene.step(0.5)
    scene.place_ball(0.4, 0.0)
    dof = int(scene.model.joint("ball").dofadr[0])
    scene.data.qvel[dof] = 1.0  # a full OP3 kick's speed, straight at the defender
    xs, vx = [], []
    for _ in range(200):
        scene.step(0.01)
        xs.append(scene.ball_position()[0])
        vx.append(float(scene.data.qvel[dof]))
    hit = int(np.argmax(np.array(vx) < 0.0))
    assert hit > 0 and max(vx[:hit]) > 0.5  # it arrived fast and its velocity turned round
    assert max(xs) < d.pose()[0] - 0.1  # never past the defender's shins
    assert abs(vx[-1]) < 0.02 and not d.fallen


@pytest.mark.slow  # seconds of humanoid physics
def test_a_defender_that_is_down_takes_no_ball() -> None:
    """HfoEnv's capture rule skips a robot that is down: the same start captures at once with
    the defender standing by the ball and not while it lies there (the ball is free)."""
    from qcbrl_sim import behaviours
    from qcbrl_sim.hfo_env import HfoEnv

    env = HfoEnv("1v2", fidelity="humanoid")
    outcomes = []
    for lying in (False, True):
        env.reset(seed=1000)
        bx, by, _ = env.world.ball_position()
        d = env.defenders[0]
        d.set_pose(bx + 0.12, by, math.pi)
        if lying:  # on its back beside the ball
            q = d._q
            env.world.data.qpos[q + 2] = 0.12
            env.world.data.qpos[q + 3 : q + 7] = (
                math.cos(-math.pi / 4),
                0,
                math.sin(-math.pi / 4),
                0,
            )
        _, _, terminated, _, info = env.step(behaviours.DRIBBLE)
        outcomes.append(info.get("outcome") if terminated else None)
        if lying:
            assert d.controller.falls == 1
    assert outcomes[0] == "CAPTURED_BY_DEFENSE"
    assert outcomes[1] != "CAPTURED_BY_DEFENSE"
