"""The MuJoCo HFO environment: physics outcomes, determinism, world construction, learning."""

import math

import numpy as np
import pytest

from qcbrl_core.agents import make_agent
from qcbrl_core.config import load_config
from qcbrl_core.domains.soccer.features import hfo_problem_space
from qcbrl_core.domains.soccer.rules import Outcome
from qcbrl_sim.hfo_env import HfoEnv
from qcbrl_sim.world import (
    ATTACKED_POST_RGBA,
    BALL_RGBA,
    ROLE_RGBA,
    PlayerSpec,
    Role,
    SoccerWorld,
    load_fidelity,
)
from qcbrl_tools.experiments.hfo import play_episode


def _kick_from(env, ball, poses, bearing, power):
    """Place the scene, let the attacker kick, and simulate to the next event."""
    env.reset(seed=0)
    env.world.reset(ball, poses)
    env._t = env._last_touch = 0.0
    env._last_kick = -1e9
    env._kick = (bearing, power)
    return env._run()


def test_a_kick_into_the_empty_goal_rolls_in():
    env = HfoEnv("1v0")
    out = _kick_from(env, (3.0, 0.0), {"attacker": (2.8, 0.0, 0.0)}, 0.0, 3.0)
    assert out == Outcome.GOAL
    assert env.world.ball_position()[0] > env.geometry.goal_x


def test_a_kick_wide_of_the_post_is_out_of_bounds():
    env = HfoEnv("1v0")
    out = _kick_from(env, (3.0, 0.0), {"attacker": (2.8, 0.0, 0.0)}, math.atan2(2.2, 1.5), 4.0)
    assert out == Outcome.OUT_OF_BOUNDS


def test_the_goalkeeper_catches_a_shot_at_it():
    env = HfoEnv("1v1")
    poses = {"attacker": (2.8, 0.0, 0.0), "goalkeeper": (4.2, 0.0, math.pi)}
    assert _kick_from(env, (3.0, 0.0), poses, 0.0, 3.0) == Outcome.CAPTURED_BY_DEFENSE


def test_a_kick_out_of_reach_does_nothing():
    env = HfoEnv("1v0")
    env.reset(seed=0)
    env.world.reset((3.0, 0.0), {"attacker": (1.0, 0.0, 0.0)})
    assert not env.attacker.kick(0.0, 3.0)


def test_a_weak_kick_stops_in_the_field():
    env = HfoEnv("1v0")
    env.reset(seed=0)
    env.world.reset((1.0, 0.0), {"attacker": (-0.5, 2.5, 0.0)})
    env.world.request_kick(1.0, 0.0)
    env.world.step(round(8.0 / env.params.physics.timestep))  # 8 s
    x, y, _ = env.world.ball_position()
    assert 1.5 < x < 3.0 and abs(y) < 1e-6
    assert math.hypot(*env.world.ball_velocity()) < 0.05


def _trajectory(seed):
    env = HfoEnv("1v2", seed=seed)
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(5):
        obs, _ = env.reset()
        while True:
            obs, r, term, _, info = env.step(int(rng.integers(2)))
            rows.append((obs.qualitative, tuple(np.round(obs.numeric, 9)), r))
            if term:
                rows.append(info["outcome"])
                break
    return rows


def test_episodes_are_deterministic_per_seed():
    assert _trajectory(7) == _trajectory(7)
    assert _trajectory(7) != _trajectory(8)


def test_step_contract():
    env = HfoEnv("1v1", seed=1)
    obs, info = env.reset()
    assert len(obs.qualitative) == 3 and obs.numeric.shape == (4,)
    assert np.all(np.abs(obs.numeric) <= 1.0)
    with pytest.raises(ValueError, match="DRIBBLE"):
        env.step(2)
    while True:
        obs, r, term, trunc, info = env.step(1)
        if term:
            break
        assert r == pytest.approx(-0.1)
    assert info["outcome"] in {o.name for o in Outcome if o != Outcome.NONE}
    assert r == pytest.approx(-0.1 + (100.0 if info["success"] else -500.0))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


def test_world_carries_the_fig12_colours_and_rejects_unknown_fidelity():
    w = SoccerWorld(
        [
            PlayerSpec("a", Role.ATTACKER),
            PlayerSpec("d", Role.DEFENDER),
            PlayerSpec("g", Role.GOALKEEPER),
        ]
    )
    m = w.model
    np.testing.assert_allclose(m.geom("ball").rgba, BALL_RGBA)
    np.testing.assert_allclose(m.geom("goal_attacked_post_left").rgba, ATTACKED_POST_RGBA)
    np.testing.assert_allclose(m.geom("a").rgba, ROLE_RGBA[Role.ATTACKER])
    np.testing.assert_allclose(m.geom("d").rgba, ROLE_RGBA[Role.DEFENDER])
    np.testing.assert_allclose(m.geom("g").rgba, ROLE_RGBA[Role.GOALKEEPER])
    assert m.geom("line_halfway") is not None
    with pytest.raises(ValueError, match="unknown fidelity"):
        load_fidelity("nope")
    with pytest.raises(ValueError, match="unique"):
        SoccerWorld([PlayerSpec("a", Role.ATTACKER), PlayerSpec("a", Role.DEFENDER)])


def test_player_velocity_command_in_player_frame():
    w = SoccerWorld([PlayerSpec("a", Role.ATTACKER)], visual=False)
    w.reset((0.0, 0.0), {"a": (1.0, 1.0, math.pi / 2)})
    w.by_name["a"].command(0.5, 0.0, 0.0)  # forward = field +y
    w.step(50)
    x, y, yaw = w.by_name["a"].pose()
    assert abs(x - 1.0) < 0.01 and y > 1.8 and yaw == pytest.approx(math.pi / 2, abs=1e-3)


def _goal_rate(method, episodes, seed):
    cfg = load_config()
    env = HfoEnv("1v1", seed=seed, eopra=cfg.eopra)
    agent = make_agent(
        method, hfo_problem_space(cfg.eopra), 2, cfg.hfo.agent, np.random.default_rng(seed), 4
    )
    out = [play_episode(env, agent)["outcome"] for _ in range(episodes)]
    return sum(o == "GOAL" for o in out[episodes // 2 :]) / (episodes - episodes // 2)


@pytest.mark.slow
def test_the_rl_baseline_learns_to_beat_random_actions_on_1v1():
    # The calibrated world's defining property (docs/results/hfo.md): dribbling closer before
    # shooting pays, so a learner beats random actions by far.
    rl = np.mean([_goal_rate("rl", 300, s) for s in (1, 2)])
    rand = np.mean([_goal_rate("random", 300, s) for s in (1, 2)])
    assert rl > rand + 0.1, (rl, rand)


def test_registered_in_the_env_registry():
    import qcbrl_core.domains.soccer  # noqa: F401  (registers the environments)
    from qcbrl_core import envs

    env = envs.make("hfo-1v2", seed=3)
    assert isinstance(env, HfoEnv) and env.scenario.name == "1v2"
    assert isinstance(env, envs.Env)


def test_dribbling_decides_at_every_control_period_with_the_ball_at_the_feet():
    env = HfoEnv("1v0", seed=4)
    env.reset()
    period, t0 = env.period, env._t
    for k in range(1, 11):
        _, reward, terminated, _, _ = env.step(0)  # DRIBBLE
        assert not terminated and reward == pytest.approx(-0.1)
        assert env._t == pytest.approx(t0 + k * period)  # one decision per control period
        (bx, by, _), (ax, ay, _) = env.world.ball_position(), env.attacker.pose()
        assert math.hypot(bx - ax, by - ay) < 0.32  # the ball stays at the feet...
        assert bx > ax  # ...ahead of the attacker (on its way to the goal)


def test_a_shot_that_stops_short_keeps_the_episode_going():
    env = HfoEnv("1v0")
    out = _kick_from(env, (0.5, 0.0), {"attacker": (0.3, 0.0, 0.0)}, 0.0, 1.2)
    assert out == Outcome.NONE  # the attacker went to the ball and can decide again
    (bx, by, _), (ax, ay, _) = env.world.ball_position(), env.attacker.pose()
    assert 1.5 < bx < env.geometry.goal_x and math.hypot(bx - ax, by - ay) < 0.32


class _Watch:
    """A PeriodObserver that keeps every period's facts and interrupts after ``stop_after``
    period ends (None: never)."""

    def __init__(self, env, stop_after=None):
        self.env, self.stop_after, self.facts, self.steps = env, stop_after, [], 0

    def advance(self, nstep):
        self.steps += nstep
        self.env.world.step(nstep)

    def period_end(self, facts):
        self.facts.append(facts)
        return self.stop_after is not None and len(self.facts) >= self.stop_after


@pytest.mark.parametrize("scenario", ["1v1", "1v2"])
def test_the_observer_sees_the_facts_the_env_judges_and_changes_nothing(scenario):
    from qcbrl_core.domains.soccer.rules import judge

    plain, watched = HfoEnv(scenario, seed=3), HfoEnv(scenario, seed=3)
    watch = _Watch(watched)
    watched.observer = watch
    for seed in range(5):
        for env in (plain, watched):
            env.reset(seed=seed)
        while True:
            a = plain.step(0)
            b = watched.step(0)
            assert a[1:4] == b[1:4] and a[4]["features"] == b[4]["features"]
            if a[2]:
                break
        rules = watched.params.rules
        verdicts = [
            judge(f, watched.geometry, rules.untouched_limit, rules.episode_limit)
            for f in watch.facts
        ]
        # Play went on while the facts said NONE; the last period's facts are the outcome.
        assert verdicts[-1].name == b[4]["outcome"] and verdicts[-1] != Outcome.NONE
        assert b[4]["duration"] == watch.facts[-1].elapsed
        watch.facts.clear()
    assert watch.steps == watched.physics_steps == plain.physics_steps


def test_an_observer_interrupts_an_episode_through_the_return_value():
    env = HfoEnv("1v2", seed=0)
    env.reset(seed=4)
    env.observer = _Watch(env, stop_after=1)
    obs, reward, terminated, truncated, info = env.step(0)
    assert (terminated, truncated, info["interrupted"]) == (False, True, True)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(0)
    _, info = env.reset(seed=4)  # interrupted before the first decision too
    assert info["interrupted"]
    env.observer = None
    _, info = env.reset(seed=4)
    assert "interrupted" not in info and env.step(0)[4].get("interrupted") is None


def test_place_start_shows_resets_first_start_without_simulating():
    env = HfoEnv("1v2", seed=0)
    env.place_start(9)
    placed, steps = env.world.ball_position(), env.physics_steps
    assert steps == 0 and env.world.time == 0.0
    with pytest.raises(RuntimeError):
        env.step(0)
    env.observer = _Watch(env, stop_after=1)
    env.reset(seed=9)
    first = env.observer.facts[0]
    assert first.ball_before[:2] == placed[:2]  # the first period started from that layout
