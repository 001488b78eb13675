"""Humanoid HFO play: skills on the OP3 (pre-kick approach, SHOOT, DRIBBLE, defence), the
visual world, the humanoid benchmark's dispatch."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from qcbrl_sim import behaviours
from qcbrl_sim import humanoid_skills as hs
from qcbrl_sim.hfo_env import HfoEnv
from qcbrl_sim.locomotion import HumanoidParams, Mode, Op3Controller
from qcbrl_sim.op3_model import N_JOINTS

# Every test here runs the humanoid/system simulation (or shares a module fixture that does).
pytestmark = pytest.mark.slow

P = hs.SoccerSkillParams()


def test_prekick_pose_puts_the_ball_in_front_of_a_foot() -> None:
    ball = (2.0, 1.0)
    for bearing in (0.0, 0.7, -2.0):
        for side in (1.0, -1.0, 0.0):
            pose = hs.prekick_pose(ball, bearing, side, P)
            rel = hs.to_robot(pose, ball)
            assert rel == pytest.approx((P.prekick_x, side * P.prekick_y))
            assert hs.in_control_zone(pose, ball, (0.0, 0.0), P)
            assert pose[2] == bearing


def test_a_robot_ahead_of_the_ball_walks_round_it() -> None:
    ball = (2.0, 0.0)
    ahead = (2.3, 0.05, math.pi)  # between ball and goal, facing the ball
    target = hs.approach_target(ahead, ball, 0.0, 1.0, P)
    assert target[0] < ball[0] and abs(target[1]) >= P.detour - 1e-9
    behind = (1.4, 0.0, 0.0)
    assert hs.approach_target(behind, ball, 0.0, 1.0, P) == pytest.approx(
        hs.prekick_pose(ball, 0.0, 1.0, P)[:2]
    )


def test_walk_to_turns_before_walking_and_slows_near_the_target() -> None:
    far = hs.walk_to((0.0, 0.0, 0.0), (0.0, 2.0), 0.0, 0.18, 0.07, 0.3, P)
    assert far[0] == 0.0 and far[2] > 0.0  # target on the left: turn on the spot
    near = hs.walk_to((0.0, 0.0, 0.0), (0.02, 0.02), 0.0, 0.18, 0.07, 0.3, P)
    assert 0.0 < near[0] <= 0.18 and 0.0 < near[1] <= 0.07


def test_decisions_need_the_ball_slow_and_ahead() -> None:
    pose = (0.0, 0.0, 0.0)
    assert hs.in_control_zone(pose, (0.16, 0.0), (0.0, 0.0), P)
    assert not hs.in_control_zone(pose, (0.16, 0.0), (1.0, 0.0), P)  # rolling away
    assert not hs.in_control_zone(pose, (0.31, 0.0), (0.0, 0.0), P)  # within 0.32 m, too far
    assert not hs.in_control_zone(pose, (0.1, 0.2), (0.0, 0.0), P)  # beside the robot


def test_shoot_stops_and_kicks_only_from_standing() -> None:
    off = hs.HumanoidOffense(P, (4.5, 0.0))
    ball = (1.0, 0.0)
    pose = hs.prekick_pose(ball, 0.0, 1.0, P)
    off.begin(behaviours.SHOOT, 0.0, 4.5, pose, ball)
    cmd, kick = off.tick(pose, ball, (0.0, 0.0), False, False, 0.1)
    assert cmd == (0.0, 0.0, 0.0) and not kick  # aligned but still walking: stop first
    cmd, kick = off.tick(pose, ball, (0.0, 0.0), False, True, 0.1)
    assert kick and off.skill is hs.Skill.KICKING


def test_a_kick_asked_for_while_walking_waits_for_the_gait_to_stop() -> None:
    params = HumanoidParams()
    c = Op3Controller(params, np.zeros(N_JOINTS))
    upright = np.array([1.0, 0.0, 0.0, 0.0])
    c.set_command(0.15, 0.0, 0.0)
    for _ in range(60):
        c.update(0.01, upright, np.zeros(3), 0.25)
    assert c.blend > 0.0
    assert c.start_kick("l") and c.kick_settling
    for _ in range(100):
        c.update(0.01, upright, np.zeros(3), 0.25)
        if not c.kick_settling:
            break
    assert not c.kick_settling and c.blend == 0.0 and c.mode is Mode.KICK
    assert c.kick_time == 0.0  # the kick's weight shift starts only now


@pytest.fixture(scope="module")
def env_1v0() -> HfoEnv:
    return HfoEnv("1v0", fidelity="humanoid", seed=0)


def test_humanoid_shoot_moves_the_ball_towards_the_goal(env_1v0: HfoEnv) -> None:
    env = env_1v0
    env.reset(seed=0)
    x0 = env.world.ball_position()[0]
    kicks = env.skills.offense.kicks
    _, _, terminated, _, info = env.step(behaviours.SHOOT)
    assert env.skills.offense.kicks == kicks + 1  # the kick left the foot
    assert env.world.ball_position()[0] - x0 >= 1.0
    assert not env.attacker.fallen


def test_attacker_stays_upright_through_a_short_episode() -> None:
    env = HfoEnv("1v2", fidelity="humanoid", seed=1)
    samples: list[bool] = []

    class Watch:
        """A PeriodObserver sampling the attacker once per skill period."""

        def advance(self, nstep: int) -> None:
            env.world.step(nstep)
            samples.append(env.attacker.fallen)

        def period_end(self, facts: object) -> bool:
            return False

    env.observer = Watch()
    env.reset(seed=1)
    for k in range(6):
        _, _, terminated, _, info = env.step(k % 2)
        if terminated:
            break
    assert len(samples) > 50 and not any(samples)
    assert env.attacker.controller.falls == 0


def test_visual_world_has_field_lines_and_a_light() -> None:
    plain = HfoEnv("1v0", fidelity="fast")
    seen = HfoEnv("1v0", fidelity="fast", visual=True)
    assert plain.world.model.nlight == 0 and seen.world.model.nlight == 1
    assert seen.world.model.geom("line_halfway") is not None


def test_bench_sim_dispatches_the_humanoid_benchmark(monkeypatch, capsys) -> None:
    from qcbrl_tools.benches import humanoid as bench_humanoid
    from qcbrl_tools.benches import sim as bench

    seen = {}

    def fake(args):
        seen["seconds"] = args.seconds
        return {k: 1.0 for k in ("real_time_factor", "camera_fps", "upright_fraction")}

    monkeypatch.setattr(bench_humanoid, "run_humanoid_bench", fake)
    assert bench.main(["--fidelity", "humanoid", "--seconds", "5", "--json"]) == 0
    assert seen["seconds"] == 5.0
    assert json.loads(capsys.readouterr().out)["camera_fps"] == 1.0


def test_goalkeeper_holds_still_while_the_ball_rolls_fast() -> None:
    from qcbrl_core.domains.soccer.params import load_hfo_params
    from qcbrl_core.domains.soccer.rules import FieldGeometry

    hfo, geometry = load_hfo_params(), FieldGeometry()
    p = hs.SoccerSkillParams()
    pose, ball = (4.2, 0.6, math.pi), (2.5, -0.5)  # keeper off the ball-goal line
    rolling = hs.goalkeeper_command(pose, ball, (0.8, 0.0), hfo, geometry, p)
    still = hs.goalkeeper_command(pose, ball, (0.0, 0.0), hfo, geometry, p)
    assert rolling == (0.0, 0.0, 0.0)
    assert any(abs(c) > 1e-3 for c in still)
