"""Pure tests of the reasoner core: validation, the lockstep protocol, learning, persistence."""

from __future__ import annotations

import math
import os
import sqlite3

import pytest

from qcbrl_core.cbr.persistence import SqliteCaseStore
from qcbrl_core.domains.soccer.features import (
    NONE_DISTANCE,
    QualitativeDiscretiser,
    SoccerFeatures,
    hfo_problem_space,
)
from qcbrl_core.domains.soccer.rules import Outcome
from qcbrl_reasoner.reasoner_core import (
    METHODS,
    ActionChoice,
    Reasoner,
    ReasonerConfig,
    ReasonerStartError,
    Rejected,
    StateInput,
    state_features,
    validate_state,
)


def state(episode: int = 1, decision: int = 1, **kw) -> StateInput:
    values = dict(
        has_ball=True,
        goal_distance=2.0,
        goal_angle=0.1,
        open_goal_angle=0.4,
        opponent_distance=1.2,
        opponent_angle=-0.3,
        goal_visible=True,
        opponent_visible=True,
    )
    values.update(kw)
    return StateInput(episode, decision, **values)


def play(r: Reasoner, episode: int, decisions: int, outcome: Outcome, **kw) -> object:
    r.on_episode_running(episode)
    for d in range(1, decisions + 1):
        assert isinstance(r.decide(state(episode, d, **kw)), ActionChoice)
    return r.on_episode_ended(episode, outcome)


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("goal_distance", math.nan, "goal_distance is nan"),
        ("goal_distance", -1.0, "goal_distance is -1"),
        ("goal_distance", 50.0, "goal_distance is 50"),
        ("goal_angle", math.inf, "goal_angle is inf"),
        ("goal_angle", 3.5, "goal_angle is 3.5"),
        ("open_goal_angle", -0.2, "open_goal_angle is -0.2"),
        ("opponent_distance", math.nan, "opponent_distance is nan"),
        ("opponent_angle", -7.0, "opponent_angle is -7"),
    ],
)
def test_bad_states_are_rejected_with_the_field_named(field, value, needle):
    r = Reasoner(ReasonerConfig())
    r.on_episode_running(1)
    got = r.decide(state(**{field: value}))
    assert isinstance(got, Rejected)
    assert needle in got.reason
    # No decision was taken and nothing can be retained from the bad state.
    assert r.on_episode_ended(1, Outcome.GOAL).cases == 0


def test_unseen_opponent_reads_as_farthest_whatever_its_values():
    s = state(opponent_visible=False, opponent_distance=math.nan, opponent_angle=99.0)
    assert validate_state(s) is None
    assert state_features(s).opponent_distance == NONE_DISTANCE


def test_discretisation_is_the_hfo_experiments_one():
    cfg = ReasonerConfig()
    r = Reasoner(cfg)
    assert r.space == hfo_problem_space(cfg.eopra)
    r.on_episode_running(3)
    r.decide(state(3, 1))
    r.on_episode_ended(3, Outcome.GOAL)
    expected = QualitativeDiscretiser(cfg.eopra)(SoccerFeatures(2.0, 0.1, 0.4, 1.2))
    assert [c.problem for c in r.case_base] == [expected]


def test_protocol_rejects_other_episodes_stale_ids_and_unknown_ends():
    r = Reasoner(ReasonerConfig())
    assert isinstance(r.decide(state(1, 1)), Rejected)  # no episode running
    r.on_episode_running(1)
    assert isinstance(r.decide(state(2, 1)), Rejected)  # another episode
    assert isinstance(r.decide(state(1, 0)), Rejected)  # not a decision point
    assert isinstance(r.decide(state(1, 2)), ActionChoice)
    stale = r.decide(state(1, 2))
    assert isinstance(stale, Rejected) and "stale decision id 2" in stale.reason
    assert isinstance(r.decide(state(1, 1)), Rejected)
    unknown = r.on_episode_ended(9, Outcome.GOAL)
    assert isinstance(unknown, Rejected) and "unknown episode 9" in unknown.reason
    assert r.running_episode == 1  # still playing episode 1
    assert r.on_episode_ended(1, Outcome.GOAL).decisions == 1
    again = r.on_episode_ended(1, Outcome.GOAL)
    assert isinstance(again, Rejected) and "already ended" in again.reason
    assert r.stats.episodes == 1 and r.stats.goals == 1


def test_a_voided_episode_teaches_nothing_and_the_next_one_plays(tmp_path):
    path = tmp_path / "cb.sqlite"
    r = Reasoner(ReasonerConfig(case_base_path=str(path), seed=3))
    play(r, 1, 2, Outcome.GOAL)
    cases = sorted((c.problem, c.trust.tenths) for c in r.case_base)
    r.on_episode_running(2)
    r.decide(state(2, 1, goal_distance=0.5))
    void = r.on_episode_ended(2, Outcome.NONE)  # the referee voided it (a fault)
    assert isinstance(void, Rejected) and void.kind == "voided"
    assert "episode 2 voided" in void.reason and "1 decisions are dropped" in void.reason
    assert r.running_episode is None and r.has_ended(2) and r.stats.episodes == 1
    assert sorted((c.problem, c.trust.tenths) for c in r.case_base) == cases
    assert r.on_episode_ended(2, Outcome.GOAL).kind == "ended"  # not learned later either
    assert play(r, 3, 1, Outcome.GOAL).episode_id == 3
    r.close()
    with SqliteCaseStore.open(path, hfo_problem_space()) as store:
        assert [e["episode"] for e in store.episodes()] == [0, 1]


def test_goal_retains_cases_failure_does_not():
    r = Reasoner(ReasonerConfig(seed=3))
    lost = play(r, 1, 3, Outcome.CAPTURED_BY_DEFENSE)
    assert lost.created == 0 and r.case_base_size == 0
    won = play(r, 2, 2, Outcome.GOAL)
    assert won.created == 1 and won.cases == 1  # both decisions share one qualitative problem
    reused = play(r, 3, 2, Outcome.GOAL)
    assert reused.from_cases == 2 and reused.from_solver == 0
    assert r.stats.retrieved == 2 and r.stats.created == 1


def test_terminal_reward_reaches_the_problem_solver():
    r = Reasoner(ReasonerConfig(seed=0))
    rewards = []
    original = r.agent.solver.learn
    r.agent.solver.learn = lambda reward, nxt, terminal: (
        rewards.append((reward, terminal)),
        original(reward, nxt, terminal),
    )
    play(r, 1, 2, Outcome.OUT_OF_BOUNDS)
    assert rewards == [(-0.1, False), (pytest.approx(-500.1), True)]


@pytest.mark.parametrize("method", METHODS)
def test_every_method_plays_an_episode(method):
    r = Reasoner(ReasonerConfig(method=method, seed=1))
    result = play(r, 1, 2, Outcome.GOAL)
    assert result.decisions == 2
    assert result.from_cases + result.from_solver + result.from_random == 2


def test_case_base_persists_and_a_restart_continues(tmp_path):
    path = tmp_path / "cb" / "cases.sqlite"
    r = Reasoner(ReasonerConfig(case_base_path=str(path), seed=2))
    play(r, 1, 2, Outcome.GOAL)
    r.on_episode_running(2)
    r.decide(state(2, 1, goal_distance=0.5))  # killed mid-episode: this one is never committed
    before = sorted((c.problem, c.action, c.trust.tenths) for c in r.case_base)
    r.close()
    again = Reasoner(ReasonerConfig(case_base_path=str(path), seed=2))
    assert sorted((c.problem, c.action, c.trust.tenths) for c in again.case_base) == before
    assert again.stored_episodes == 1
    # The latched ENDED of the interrupted episode is not learned from after the restart.
    assert isinstance(again.on_episode_ended(2, Outcome.GOAL), Rejected)
    play(again, 3, 1, Outcome.GOAL, goal_distance=0.5)
    again.close()
    with SqliteCaseStore.open(path, hfo_problem_space()) as store:
        assert len(store.load()) == 2
        assert [e["episode"] for e in store.episodes()] == [0, 1]


def test_a_locked_case_base_refuses_to_start(tmp_path):
    path = tmp_path / "cases.sqlite"
    first = Reasoner(ReasonerConfig(case_base_path=str(path)))
    with pytest.raises(ReasonerStartError, match="in use by another process"):
        Reasoner(ReasonerConfig(case_base_path=str(path)))
    first.close()
    Reasoner(ReasonerConfig(case_base_path=str(path))).close()


def test_a_clean_close_leaves_no_lock_file(tmp_path):
    path = tmp_path / "cases.sqlite"
    lock = tmp_path / "cases.sqlite.lock"
    first = Reasoner(ReasonerConfig(case_base_path=str(path)))
    assert lock.is_file()
    with pytest.raises(ReasonerStartError, match="in use by another process"):
        Reasoner(ReasonerConfig(case_base_path=str(path)))
    assert lock.is_file()  # a refused start leaves the holder's lock alone
    play(first, 1, 1, Outcome.GOAL)
    first.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cases.sqlite"]


def test_a_lock_file_left_by_a_killed_holder_is_taken_over(tmp_path):
    path = tmp_path / "cases.sqlite"
    (tmp_path / "cases.sqlite.lock").write_text("12345\n")  # no process holds its flock
    r = Reasoner(ReasonerConfig(case_base_path=str(path)))
    assert (tmp_path / "cases.sqlite.lock").read_text().strip() == str(os.getpid())
    r.close()
    assert not (tmp_path / "cases.sqlite.lock").exists()


def test_corrupt_and_foreign_files_refuse_to_start_and_stay_untouched(tmp_path):
    corrupt = tmp_path / "corrupt.sqlite"
    corrupt.write_bytes(b"SQLite format 3\x00" + b"\xff" * 2000)
    foreign = tmp_path / "foreign.sqlite"
    with sqlite3.connect(foreign) as conn:
        conn.execute("CREATE TABLE other (x)")
    text = tmp_path / "notes.sqlite"
    text.write_text("hello")
    for path in (corrupt, foreign, text):
        data = path.read_bytes()
        with pytest.raises(ReasonerStartError, match="refusing to start"):
            Reasoner(ReasonerConfig(case_base_path=str(path)))
        assert path.read_bytes() == data
    # The failed start released the lock.
    Reasoner(ReasonerConfig(case_base_path=str(tmp_path / "fresh.sqlite"))).close()


def test_other_schema_version_refuses_to_start(tmp_path):
    path = tmp_path / "cases.sqlite"
    Reasoner(ReasonerConfig(case_base_path=str(path))).close()
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    with pytest.raises(ReasonerStartError, match="schema version"):
        Reasoner(ReasonerConfig(case_base_path=str(path)))


def test_save_writes_a_json_copy(tmp_path):
    path = tmp_path / "cases.sqlite"
    r = Reasoner(ReasonerConfig(case_base_path=str(path)))
    play(r, 1, 1, Outcome.GOAL)
    message = r.save()
    assert "1 cases saved" in message and (tmp_path / "cases.json").is_file()
    assert "1 cases saved" in r.save()  # replaces the older copy
    r.close()


def test_bad_config_is_named():
    with pytest.raises(ValueError, match="method must be one of"):
        ReasonerConfig(method="sarsa")


def test_a_reused_case_is_explained_with_its_sim_q_and_trust():
    """ActionChoice (and the node's reasoner/explanation JSON) name the decision's problem and,
    for a reused case, the case's problem, Sim_Q (eq. 8) and trust."""
    from qcbrl_reasoner.adapter import explanation

    r = Reasoner(ReasonerConfig(seed=3))
    play(r, 1, 2, Outcome.GOAL)  # retains the one problem both decisions share
    r.on_episode_running(2)
    first = r.decide(state(2, 1))
    assert first.source == "case" and first.case_id is not None
    assert first.case_problem == first.problem and first.sim_q == 1.0  # the same problem
    assert first.trust == r.case_base.get(first.case_id).trust.value
    near = r.decide(state(2, 2, goal_distance=1.2))  # another distance region of the goal
    assert near.problem != first.problem
    if near.source == "case":
        assert 0.9 <= near.sim_q < 1.0  # Retrieve's threshold, not an exact match
    info = explanation(first)
    assert info["source"] == "case" and info["sim_q"] == 1.0
    assert info["problem_names"]["goal"] == info["case_problem_names"]["goal"]
    nan = math.nan
    unseen = state(2, 3, goal_visible=False, goal_distance=nan, goal_angle=nan, open_goal_angle=nan)
    fallback = explanation(r.decide(unseen))
    assert fallback["source"] == "fallback" and fallback["problem"] == []
    assert "sim_q" not in fallback
