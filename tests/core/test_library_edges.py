"""The library edges of issue 14: what a new user of qcbrl_core's API runs into first.

Each test failed before its fix: ``Observation`` truncated 1.7 to 1, ``make_agent(..., rng=0)``
failed with "'int' object has no attribute 'random'" deep inside an agent, the qlearning method
ignored ``numeric_dim`` and took NaN as a table key, ``observe()`` before ``act()`` was silent.
"""

import doctest

import numpy as np
import pytest

from qcbrl_core.agents import AgentParams, Observation, make_agent
from qcbrl_core.agents import base as agents_base
from qcbrl_core.agents import qrl as agents_qrl
from qcbrl_core.cbr.similarity import ProblemSpace
from qcbrl_core.config import load_config_text
from qcbrl_core.qualitative.cnd import distance_cnd

SPACE = ProblemSpace.uniform(distance_cnd(), 2)
RNG = np.random.default_rng


@pytest.mark.parametrize("value", [1.7, float("nan"), "1", None, True, 2.5])
def test_observation_rejects_what_is_not_a_whole_relation_index(value):
    with pytest.raises(ValueError, match=r"Observation.qualitative\[1\] must be an integer"):
        Observation((0, value))


def test_observation_keeps_whole_numbers_of_any_type():
    obs = Observation((np.int64(3), 2.0, np.float32(1.0)))
    assert obs.qualitative == (3, 2, 1)
    assert all(type(v) is int for v in obs.qualitative)
    with pytest.raises(ValueError, match="sequence of integers"):
        Observation(5)  # type: ignore[arg-type]


def test_make_agent_says_what_rng_must_be():
    with pytest.raises(TypeError, match=r"make_agent: rng must be a numpy.random.Generator"):
        make_agent("qcbrl", SPACE, 2, AgentParams(), 0)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"method": "qcbr"}, ValueError, "unknown agent method 'qcbr'; known: .*qcbrl"),
        ({"space": [distance_cnd()]}, TypeError, "space must be a ProblemSpace"),
        ({"n_actions": 0}, ValueError, "n_actions must be >= 1, got 0"),
        ({"n_actions": 2.0}, TypeError, "n_actions must be an integer"),
        ({"n_actions": True}, TypeError, "n_actions must be an integer"),
        ({"numeric_dim": -1}, ValueError, "numeric_dim must be >= 0"),
        ({"params": {"epsilon": 0.1}}, TypeError, "params must be an AgentParams"),
    ],
)
def test_make_agent_validates_its_arguments(kwargs, error, message):
    args = {
        "method": "qcbrl",
        "space": SPACE,
        "n_actions": 2,
        "params": AgentParams(),
        "rng": RNG(0),
        **kwargs,
    }
    with pytest.raises(error, match=f"make_agent: {message}"):
        make_agent(**args)


def test_qlearning_needs_numeric_dim():
    with pytest.raises(ValueError, match="'qlearning' .* needs numeric_dim >= 1"):
        make_agent("qlearning", SPACE, 2, AgentParams.preset("gridworld"), RNG(0))


@pytest.mark.parametrize("numeric", [[np.nan], [np.inf], [1.0, 2.0]])
def test_qlearning_rejects_nan_and_wrong_length(numeric):
    agent = make_agent("qlearning", SPACE, 2, AgentParams.preset("gridworld"), RNG(0), 1)
    agent.begin_episode()
    with pytest.raises(ValueError, match=r"Observation.numeric must hold 1 finite number"):
        agent.act(Observation((0, 0), numeric))
    assert agent.act(Observation((0, 0), [3.0])).action in (0, 1)  # a good one still works


@pytest.mark.parametrize(
    "method", ["qcbrl", "qcbrwm", "qcbrl+", "qrl", "qlearning", "random", "rl"]
)
def test_observe_before_act_raises(method):
    agent = make_agent(method, SPACE, 2, AgentParams.preset("gridworld"), RNG(0), 1)
    obs = Observation((1, 2), [1.0])
    agent.begin_episode()
    with pytest.raises(RuntimeError, match=r"observe\(\) called without a preceding act\(\)"):
        agent.observe(-1.0, obs, False)
    agent.act(obs)
    agent.observe(-1.0, obs, False)  # the one allowed
    with pytest.raises(RuntimeError, match="without a preceding act"):
        agent.observe(-1.0, obs, False)  # a second reward for the same action
    agent.act(obs)
    agent.begin_episode()  # a new episode forgets the pending action
    with pytest.raises(RuntimeError, match="without a preceding act"):
        agent.observe(-1.0, None, True)


def test_presets_are_the_config_sections_defaults():
    cfg = load_config_text("{}")
    assert AgentParams.preset("hfo") == cfg.hfo.agent == AgentParams()
    assert AgentParams.preset("gridworld") == cfg.gridworld.agent
    assert cfg.gridworld.agent.problem_solver == "q_learning"
    with pytest.raises(ValueError, match="unknown AgentParams preset 'go'; known: gridworld, hfo"):
        AgentParams.preset("go")


@pytest.mark.parametrize("module", [agents_base, agents_qrl])
def test_doctests(module):
    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0
