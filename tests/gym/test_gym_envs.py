"""The Gymnasium environments: registration, check_env, the qualitative wrapper, rendering, and
that each one replays the episodes of the class the experiments use."""

import doctest

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from qcbrl_core import gym_envs
from qcbrl_core.domains.gridworld import GridWorld, standard_layout
from qcbrl_core.domains.lava import LavaWorld
from qcbrl_core.gym_envs import ENV_IDS, QualitativeObservation
from qcbrl_sim.hfo_env import HfoEnv

GRID_IDS = ["qcbrl/Gridworld-5-v0", "qcbrl/Gridworld-10-v0", "qcbrl/Gridworld-15-v0"]
HFO_IDS = ["qcbrl/HFO-1v0-v0", "qcbrl/HFO-1v1-v0", "qcbrl/HFO-1v2-v0"]
ALL_IDS = [*GRID_IDS, "qcbrl/Lava-v0", *HFO_IDS]


def test_all_seven_registered():
    assert sorted(ENV_IDS) == sorted(ALL_IDS)
    assert all(i in gymnasium.registry for i in ALL_IDS)
    gym_envs.register_envs()  # idempotent


def test_module_prefix_of_the_id():
    env = gymnasium.make("qcbrl_core.gym_envs:qcbrl/Gridworld-5-v0")
    assert env.action_space == gymnasium.spaces.Discrete(4)
    env.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_check_env(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped)  # raises on any failed check
    frame = env.unwrapped.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    env.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_qualitative_wrapper_and_outcome(env_id):
    env = QualitativeObservation(gymnasium.make(env_id))
    space = env.unwrapped.problem_space
    assert env.observation_space == gymnasium.spaces.MultiDiscrete(space.sizes)
    obs, info = env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(2000):
        assert obs in env.observation_space
        assert tuple(obs.tolist()) == info["qualitative"] == space.validate(obs.tolist())
        obs, reward, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
        if terminated or truncated:
            assert isinstance(info["success"], bool)
            assert isinstance(info["outcome"], str) and info["outcome"]
            break
    else:
        pytest.fail("no episode end in 2000 random steps")
    with pytest.raises(TypeError, match="wraps a qcbrl environment"):
        QualitativeObservation(gymnasium.make("CartPole-v1"))


def _trace(env, reset, actions):
    obs, _ = reset()
    out = [np.asarray(getattr(obs, "numeric", obs)).tolist()]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((np.asarray(getattr(obs, "numeric", obs)).tolist(), reward, info.get("outcome")))
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(np.asarray(getattr(obs, "numeric", obs)).tolist())
    return out


@pytest.mark.parametrize("scenario", ["1v0", "1v2"])
def test_hfo_replays_the_experiments_env(scenario):
    actions = np.random.default_rng(1).integers(2, size=120).tolist()
    core = HfoEnv(scenario, seed=11)
    gym_env = gymnasium.make(f"qcbrl/HFO-{scenario}-v0").unwrapped
    assert _trace(core, core.reset, actions) == _trace(
        gym_env, lambda: gym_env.reset(seed=11), actions
    )


def test_grids_replay_the_experiments_env():
    actions = np.random.default_rng(2).integers(4, size=300).tolist()
    core = GridWorld(standard_layout(10))
    gym_env = gymnasium.make("qcbrl/Gridworld-10-v0").unwrapped
    assert _trace(core, lambda: core.reset(seed=4), actions) == _trace(
        gym_env, lambda: gym_env.reset(seed=4), actions
    )
    lava = LavaWorld(phase="test")
    gym_lava = gymnasium.make("qcbrl/Lava-v0", phase="test").unwrapped
    assert _trace(lava, lambda: lava.reset(seed=4), actions) == _trace(
        gym_lava, lambda: gym_lava.reset(seed=4), actions
    )
    _, info = gym_lava.reset(options={"layout": "lava_test_up"})
    assert info["layout"] == "lava_test_up"


@pytest.mark.slow  # a humanoid episode
def test_hfo_fidelity_kwarg():
    env = gymnasium.make("qcbrl/HFO-1v0-v0", fidelity="humanoid", render_mode="rgb_array")
    assert env.unwrapped.core.world.fidelity == "humanoid"
    obs, info = env.reset(seed=1)  # the OP3 attacker walks to the ball
    assert obs in env.observation_space and len(info["qualitative"]) == 3
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(1)  # SHOOT
        if terminated:
            break
    assert terminated and info["outcome"] in ("GOAL", "OUT_OF_BOUNDS", "OUT_OF_TIME")
    assert env.render().shape == (330, 285, 3)
    env.close()


def test_bad_arguments():
    with pytest.raises(ValueError, match="render_mode must be None or one of"):
        gym_envs.GridworldEnv(render_mode="human")
    env = gymnasium.make("qcbrl/Gridworld-5-v0").unwrapped
    with pytest.raises(RuntimeError, match="call reset"):
        _ = env.qualitative
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be in \[0, 4\)"):
        env.step(4)


def test_hfo_render_shows_the_players():
    env = gymnasium.make("qcbrl/HFO-1v2-v0", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    frame = env.render()
    colours = {tuple(c) for c in frame.reshape(-1, 3).tolist()}
    for role_colour in ((250, 250, 250), (220, 40, 200), (220, 30, 30), (255, 140, 0)):
        assert role_colour in colours


def test_doctests():
    result = doctest.testmod(gym_envs)
    assert result.attempted > 0 and result.failed == 0
