"""Agents on a tiny corridor domain: a full QCBRL cycle learns and stores cases; determinism."""

import numpy as np
import pytest

from qcbrl_core.agents import AgentParams, Observation, make_agent, methods, register_method
from qcbrl_core.agents.random_agent import RandomAgent
from qcbrl_core.cbr.similarity import ProblemSpace
from qcbrl_core.qualitative.cnd import distance_cnd

from .toy import Corridor, run_episode

SPACE = ProblemSpace.uniform(distance_cnd(), 1)  # M = 5
PARAMS = AgentParams(epsilon=0.1, gamma=0.95, alpha=0.2, lam=0.9, similarity_threshold=0.75)


def _train(method, seed, episodes=80, **kw):
    agent = make_agent(method, SPACE, 2, PARAMS, np.random.default_rng(seed), **kw)
    env = Corridor()
    env.reset(seed)
    runs = [run_episode(agent, env) for _ in range(episodes)]
    return agent, runs


def test_qcbrl_learns_and_stores_cases():
    agent, runs = _train("qcbrl", seed=1)
    reports = [r for r, _ in runs]
    assert len(agent.case_base) > 0
    assert sum(r.created for r in reports) >= len(agent.case_base)
    assert any(d.source == "case" for _, ds in runs for d in ds)
    assert any(d.source == "problem_solver" for _, ds in runs for d in ds)
    assert np.mean([r.success for r in reports[-30:]]) >= 0.75
    # the stored solution for every cell is "right"
    assert all(c.action == 1 for c in agent.case_base)
    # case decisions name their case
    assert all(d.case_id in agent.case_base or d.source != "case" for d in runs[-1][1])


def test_same_seed_same_run_and_other_seed_differs():
    def trace(seed):
        agent, runs = _train("qcbrl", seed, episodes=40)
        return [(r, tuple(ds)) for r, ds in runs], [
            (c.problem, c.action, c.trust) for c in agent.case_base
        ]

    assert trace(7) == trace(7)
    assert trace(7) != trace(8)


def test_greedy_view_changes_nothing():
    agent, _ = _train("qcbrl", seed=2, episodes=30)
    before = [(c.case_id, c.trust, c.last_used_episode) for c in agent.case_base]
    q_before = {s: r.copy() for s, r in agent.solver.q.items()}
    env = Corridor(slip=0.0)
    g = agent.greedy()
    for i in range(5):
        report, decisions = run_episode(g, env, seed=100 + i)
        assert report.created == report.removed == 0
        assert all(d.source in ("case", "problem_solver") for d in decisions)
    assert [(c.case_id, c.trust, c.last_used_episode) for c in agent.case_base] == before
    assert {s: r.tolist() for s, r in agent.solver.q.items()} == {
        s: r.tolist() for s, r in q_before.items()
    }


def test_maintenance_removes_bad_cases_and_qcbrwm_keeps_them():
    from qcbrl_core.cbr.case_base import CaseBase

    results = {}
    for method in ("qcbrl", "qcbrwm"):
        cb = CaseBase(SPACE)
        bad = [cb.insert((r,), 0) for r in range(5)]  # "left" everywhere: always falls
        agent, runs = _train(method, seed=3, episodes=60, case_base=cb)
        results[method] = (sum(r.removed for r, _ in runs), [b in cb for b in bad], runs)
    removed, still_there, runs = results["qcbrl"]
    assert removed >= 3 and not any(still_there[1:4])  # cells 2..4 are visited
    assert np.mean([r.success for r, _ in runs[-20:]]) >= 0.7
    removed, still_there, runs = results["qcbrwm"]
    assert removed == 0 and all(still_there)
    assert np.mean([r.success for r, _ in runs[-20:]]) <= 0.2


@pytest.mark.parametrize("method", ["qrl", "qlearning", "random", "random-qcbrl"])
def test_other_methods_run(method):
    # Q-learning keys its table on Observation.numeric: the corridor's one number.
    agent, runs = _train(method, seed=4, episodes=40, numeric_dim=1)
    sources = {d.source for _, ds in runs for d in ds}
    if method == "random":
        assert sources == {"random"}
    elif method == "random-qcbrl":
        assert "random" in sources
    else:
        assert sources == {"problem_solver"}
        assert len(agent.q) > 0
    if method in ("qrl", "qlearning"):
        assert np.mean([r.success for r, _ in runs[-20:]]) >= 0.6


def test_qrl_plus_qcbrl_uses_the_pretrained_table():
    qrl, _ = _train("qrl", seed=5, episodes=60)
    agent, runs = _train("qrl+qcbrl", seed=6, episodes=30, qrl_agent=qrl)
    assert len(agent.case_base) > 0
    assert np.mean([r.success for r, _ in runs]) >= 0.7
    with pytest.raises(ValueError, match="q_table"):
        make_agent("qrl+qcbrl", SPACE, 2, PARAMS, np.random.default_rng(0))


def test_register_method_and_unknown_method():
    register_method(
        "test-random",
        lambda space, n, params, rng, numeric_dim=0: RandomAgent(n, rng),
        override=True,
    )
    assert "test-random" in methods() and "rl" in methods()
    agent = make_agent("test-random", SPACE, 3, PARAMS, np.random.default_rng(0))
    assert agent.act(Observation((0,))).source == "random"
    with pytest.raises(ValueError, match="unknown agent method 'nope'"):
        make_agent("nope", SPACE, 2, PARAMS, np.random.default_rng(0))


def test_observation_outside_the_space_is_refused():
    agent = make_agent("qcbrl", SPACE, 2, PARAMS, np.random.default_rng(0))
    with pytest.raises(ValueError, match="observation"):
        agent.act(Observation((9,)))


def test_agent_params_validation():
    with pytest.raises(ValueError, match="removal_threshold"):
        AgentParams(removal_threshold=0.75)
    with pytest.raises(ValueError, match="problem_solver"):
        AgentParams(problem_solver="dqn")


def test_qcbrl_plus_is_qcbrl_with_the_three_improvements():
    from qcbrl_core.agents.qcbrl import Improvements

    plain = make_agent("qcbrl", SPACE, 2, PARAMS, np.random.default_rng(0))
    plus = make_agent("qcbrl+", SPACE, 2, PARAMS, np.random.default_rng(0))
    assert plain.improvements == Improvements()
    assert plus.improvements == Improvements(True, PARAMS.epsilon, True)
    with pytest.raises(ValueError, match="cbr_epsilon"):
        Improvements(cbr_epsilon=1.5)


def test_qcbrl_plus_learns_from_reused_steps_and_explores_past_retrieve():
    agent, runs = _train("qcbrl+", seed=3, episodes=120)
    decisions = [d for _, ds in runs for d in ds]
    assert len(agent.case_base) > 0
    # the solver's table holds values for the actions of reused cases (it learned from them)
    case_states = {(c.problem, c.action) for c in agent.case_base}
    assert any(agent.solver.q.value(p, a) != 0.0 for p, a in case_states)
    # with a full case base, some decisions still came from the solver (Retrieve skipped)
    late = [d for _, ds in runs[60:] for d in ds]
    assert any(d.source == "case" for d in late)
    assert any(d.source == "problem_solver" for d in late)
    assert np.mean([r.success for r, _ in runs[-40:]]) >= 0.75
    assert len(decisions) > 0


def test_the_papers_qcbrl_solver_never_learns_from_reused_steps():
    agent, _ = _train("qcbrl", seed=3, episodes=120)
    late_q = {s: r.copy() for s, r in agent.solver.q.items()}
    env = Corridor()
    env.reset(99)
    # Episodes made only of reused cases leave the Q-table as it is.
    for _ in range(10):
        report, ds = run_episode(agent, env)
        if all(d.source == "case" for d in ds):
            assert {s: r.tolist() for s, r in agent.solver.q.items()} == {
                s: r.tolist() for s, r in late_q.items()
            }
        late_q = {s: r.copy() for s, r in agent.solver.q.items()}


def test_adding_qcbrl_plus_changes_no_other_methods_run():
    def trace(method):
        _, runs = _train(method, 5, episodes=40)
        return [(r, tuple(ds)) for r, ds in runs]

    before = {m: trace(m) for m in ("qcbrl", "qcbrwm", "qrl")}
    trace("qcbrl+")
    assert {m: trace(m) for m in before} == before
