"""Pure tests of the referee core: judging, near misses, bookkeeping and the watchdogs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from qcbrl_core.domains.soccer.rules import Outcome, PlaySnapshot
from qcbrl_referee.referee_core import (
    ROLE_ATTACKER,
    ROLE_DEFENDER,
    ROLE_GOALKEEPER,
    EndReason,
    EpisodeState,
    RefereeConfig,
    RefereeCore,
    RobotSnapshot,
    SeedStream,
    WorldSnapshot,
)
from qcbrl_referee.referee_state import (
    RefereeState,
    RefereeStateError,
    read_state,
    resume_point,
    write_state,
)


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


class Sim:
    """Period-end world states as the sim reports them: its rules' facts kept the way the sim
    keeps them (episode time from the first state, the time since the last state in which the
    attacker controlled the ball, the previous state's ball)."""

    def __init__(self) -> None:
        self.t0: float | None = None
        self.touch = 0.0
        self.ball: tuple[float, float, float] | None = None

    def __call__(
        self,
        t,
        ball=(1.0, 0.0, 0.07),
        vel=(0.0, 0.0),
        attacker=False,
        defender=False,
        keeper=False,
        period_end=True,
    ):
        robots = (
            RobotSnapshot("attacker", ROLE_ATTACKER, ball[0] - 0.2, ball[1], attacker),
            RobotSnapshot("defender1", ROLE_DEFENDER, 3.0, 0.5, defender),
            RobotSnapshot("goalkeeper", ROLE_GOALKEEPER, 4.2, 0.0, keeper),
        )
        if self.t0 is None:
            self.t0 = t
        elapsed = t - self.t0
        if attacker:
            self.touch = elapsed
        facts = PlaySnapshot(ball, defender or keeper, elapsed - self.touch, elapsed, self.ball)
        self.ball = ball
        return WorldSnapshot(t, ball, vel, robots, facts if period_end else None)


snap = Sim()  # a fresh one for each test and for each episode of running()


@pytest.fixture(autouse=True)
def _fresh_sim() -> None:
    global snap
    snap = Sim()


def running(config=None, clock=None):
    global snap
    snap = Sim()
    core = RefereeCore(config or RefereeConfig(), clock or FakeClock())
    assert core.request("1v2", 3, seed=11)[0]
    start = core.next_episode()
    core.started(start.episode_id)
    return core


def test_goal_captured_out_of_bounds_and_time_limits():
    core = running()
    assert core.on_world(snap(0.0)) is None
    goal = core.on_world(snap(1.0, ball=(4.7, 0.2, 0.07)))
    assert goal.outcome == Outcome.GOAL and goal.end_reason == EndReason.RULES

    core = running()
    core.on_world(snap(0.0))
    assert core.on_world(snap(0.5, keeper=True)).outcome == Outcome.CAPTURED_BY_DEFENSE

    core = running()
    core.on_world(snap(0.0))
    assert core.on_world(snap(0.5, ball=(2.0, 3.3, 0.07))).outcome == Outcome.OUT_OF_BOUNDS

    cfg = RefereeConfig(untouched_limit=2.0, episode_limit=5.0)
    core = running(cfg)
    core.on_world(snap(10.0))
    assert core.on_world(snap(11.9)) is None
    end = core.on_world(snap(12.1))
    assert end.outcome == Outcome.OUT_OF_TIME and end.duration == pytest.approx(2.1)

    core = running(cfg)
    for t in range(0, 5):
        assert core.on_world(snap(float(t), attacker=True)) is None
    assert core.on_world(snap(5.5, attacker=True)).outcome == Outcome.OUT_OF_TIME


def facts_state(t, since_touch, elapsed, ball=(1.0, 0.0, 0.07), defense=False, robots=()):
    """A period-end state whose facts are given as such."""
    return WorldSnapshot(
        t, ball, (0.0, 0.0), robots, PlaySnapshot(ball, defense, since_touch, elapsed, ball)
    )


def test_the_referee_judges_exactly_the_sims_facts_ties_included():
    """No tolerance: "untouched for exactly 8 s" goes on, the next float above ends it, and the
    duration is the sim's episode time, whatever the stamps say."""
    core = running(RefereeConfig(untouched_limit=8.0, episode_limit=40.0))
    assert core.on_world(facts_state(20.0, 8.0, 12.0)) is None
    end = core.on_world(facts_state(20.2, math.nextafter(8.0, 9.0), 12.2))
    assert end.outcome == Outcome.OUT_OF_TIME and end.duration == 12.2
    core = running(RefereeConfig(untouched_limit=8.0, episode_limit=40.0))
    assert core.on_world(facts_state(50.0, 0.0, 40.0)) is None
    assert core.on_world(facts_state(50.2, 0.0, 40.2)).outcome == Outcome.OUT_OF_TIME


def test_the_defense_has_the_ball_when_the_sim_says_so():
    """A capture along the ball's path: no robot is within control distance at the period's
    end, the sim's fact decides (and a robot within reach without the fact is no capture)."""
    far = (RobotSnapshot("defender1", ROLE_DEFENDER, 3.0, 0.5, False),)
    core = running()
    end = core.on_world(facts_state(1.0, 0.2, 1.0, defense=True, robots=far))
    assert end.outcome == Outcome.CAPTURED_BY_DEFENSE
    near = (RobotSnapshot("defender1", ROLE_DEFENDER, 1.0, 0.0, True),)
    core = running()
    assert core.on_world(facts_state(1.0, 0.2, 1.0, robots=near)) is None


def test_a_state_between_period_ends_is_not_judged():
    core = running()
    assert core.on_world(snap(1.0, ball=(4.7, 0.0, 0.07), period_end=False)) is None
    assert core.on_world(snap(1.2, ball=(2.0, 3.3, 0.07))).outcome == Outcome.OUT_OF_BOUNDS


def test_near_miss_is_a_shot_that_passes_close_to_a_post():
    core = running()
    core.on_world(snap(0.0, ball=(3.0, 0.0, 0.07), attacker=True))
    core.on_world(snap(0.1, ball=(3.4, 0.2, 0.07), vel=(4.0, 0.6)))
    end = core.on_world(snap(0.5, ball=(4.8, 1.6, 0.07), vel=(4.0, 0.6)))
    assert end.outcome == Outcome.OUT_OF_BOUNDS and end.near_miss


def test_a_dribble_out_of_bounds_and_a_wide_shot_are_no_near_miss():
    core = running()
    core.on_world(snap(0.0, ball=(3.0, 0.0, 0.07), attacker=True))
    core.on_world(snap(0.1, ball=(3.1, 0.0, 0.07), vel=(1.0, 0.0)))  # a dribble touch
    assert not core.on_world(snap(3.0, ball=(4.8, 1.6, 0.07), vel=(1.0, 0.0))).near_miss

    core = running()
    core.on_world(snap(0.0, ball=(3.0, 0.0, 0.07), attacker=True))
    core.on_world(snap(0.1, ball=(3.4, 0.5, 0.07), vel=(4.0, 2.0)))
    assert not core.on_world(snap(0.6, ball=(4.8, 2.8, 0.07), vel=(4.0, 2.0))).near_miss


def test_a_shot_that_stops_short_of_the_line_is_a_near_miss():
    core = running(RefereeConfig(untouched_limit=2.0))
    core.on_world(snap(0.0, ball=(3.0, 0.0, 0.07), attacker=True))
    core.on_world(snap(0.1, ball=(3.4, 0.0, 0.07), vel=(3.0, 0.0)))
    end = core.on_world(snap(2.5, ball=(4.3, 0.1, 0.07)))
    assert end.outcome == Outcome.OUT_OF_TIME and end.near_miss


def test_bookkeeping_ids_seeds_and_requests():
    global snap
    clock = FakeClock()
    core = RefereeCore(RefereeConfig(), clock, first_episode_id=5)
    assert core.request("1v2", 0, 1) == (False, "episodes must be >= 1, got 0")
    assert not core.request(" ", 2, 1)[0]
    assert core.request("1v2", 2, seed=7)[0]
    assert not core.request("1v2", 2, seed=7)[0]  # busy
    ids, seeds = [], []
    while (start := core.next_episode()) is not None:
        ids.append(start.episode_id)
        seeds.append(start.seed)
        assert core.started(start.episode_id).state == EpisodeState.RUNNING
        core.on_decision(start.episode_id)
        assert core.on_decision(start.episode_id + 100) is not None  # another episode's
        t = 10.0 * len(ids)
        snap = Sim()  # the sim's facts start again with each episode
        core.on_world(snap(t))
        end = core.on_world(snap(t + 1.0, ball=(4.7, 0.0, 0.07)))
        assert end.decisions == 1 and end.state == EpisodeState.ENDED
    assert ids == [5, 6] and seeds[0] == 7 and len(set(seeds)) == 2
    assert not core.busy and len(core.results) == 2
    assert core.request("1v2", 1, seed=7)[0]  # idle again
    # Seeds derive deterministically from the first.
    other = RefereeCore(RefereeConfig(), clock)
    other.request("1v2", 2, seed=7)
    assert [other.next_episode().seed] == seeds[:1]


def test_watchdog_ends_an_episode_without_world_state_and_says_so():
    clock = FakeClock()
    core = running(RefereeConfig(world_state_timeout=2.0), clock)
    core.on_world(snap(0.0))
    clock.t += 1.5
    assert core.check_watchdog() == (None, None)
    core.on_world(snap(0.1))
    clock.t += 2.5
    status, message = core.check_watchdog()
    assert status.outcome == Outcome.OUT_OF_TIME and "no world state for 2.5 s" in message
    assert status.end_reason == EndReason.WATCHDOG and status.reason == message
    assert core.state == EpisodeState.ENDED
    assert core.on_world(snap(0.2, ball=(4.7, 0.0, 0.07))) is None  # ended: nothing judged


def test_watchdog_aborts_a_run_whose_reset_never_answers():
    clock = FakeClock()
    core = RefereeCore(RefereeConfig(reset_timeout=3.0), clock)
    core.request("1v2", 2, 1)
    core.next_episode()
    clock.t += 4.0
    status, message = core.check_watchdog()
    assert status is None and "sim/reset did not answer" in message and not core.busy


def test_bad_and_out_of_order_snapshots_are_not_judged():
    core = running()
    core.on_world(snap(1.0))
    assert core.on_world(snap(2.0, ball=(math.nan, 0.0, 0.07))) is None
    assert core.on_world(snap(0.5, ball=(4.7, 0.0, 0.07))) is None  # older than the last
    assert core.state == EpisodeState.RUNNING


def test_world_state_outside_an_episode_is_ignored():
    core = RefereeCore(RefereeConfig(), FakeClock())
    assert core.on_world(snap(0.0, ball=(4.7, 0.0, 0.07))) is None
    assert core.state == EpisodeState.IDLE


def test_bad_config_is_named():
    with pytest.raises(ValueError, match="episode_limit"):
        RefereeConfig(episode_limit=-1.0)


def test_the_reset_world_state_is_time_zero_and_older_states_are_stale():
    core = RefereeCore(RefereeConfig(untouched_limit=2.0), FakeClock())
    core.request("1v2", 2, 1)
    start = core.next_episode()
    core.on_world(snap(5.0))  # published by sim/reset
    core.started(start.episode_id)
    assert core.on_world(snap(6.9)) is None
    end = core.on_world(snap(7.1))
    assert end.outcome == Outcome.OUT_OF_TIME and end.duration == pytest.approx(2.1)
    start = core.next_episode()
    core.started(start.episode_id)
    # A late snapshot from before the last end (ball in the goal) is not judged.
    assert core.on_world(snap(7.0, ball=(4.7, 0.0, 0.07))) is None
    assert core.state == EpisodeState.RUNNING


def test_a_ball_that_crossed_the_goal_line_between_snapshots_is_a_goal():
    core = running()
    core.on_world(snap(1.0, ball=(4.3, 0.0, 0.07), vel=(3.0, 0.0)))
    # Now behind the goal (out of bounds by position), but its path went in between the posts.
    end = core.on_world(snap(1.05, ball=(5.3, 0.2, 0.07), vel=(3.0, 0.0)))
    assert end is not None and end.outcome == Outcome.GOAL


# -- the watchdog says which message stopped ------------------------------------------------------
def test_watchdog_names_the_action_the_sim_was_waiting_for():
    clock = FakeClock()
    core = running(RefereeConfig(world_state_timeout=2.0), clock)
    core.on_world(snap(0.5))
    assert core.on_decision(core.episode_id, 1) is None
    core.on_action(core.episode_id, 1)
    core.on_decision(core.episode_id, 2)
    core.on_decision(core.episode_id, 2)  # re-sent by the sim: counted once
    # The sim re-sends the decision's world state (same stamp): time does not move on.
    for _ in range(5):
        clock.t += 0.5
        core.on_world(snap(0.5))
    status, message = core.check_watchdog()
    assert status.outcome == Outcome.OUT_OF_TIME and status.decisions == 2
    assert message.startswith("watchdog: sim time stood still for 2.5 s")
    assert "waiting for reasoner/action of decision 2" in message
    assert "last action for decision 1" in message and "ends OUT_OF_TIME" in message


def test_watchdog_tells_a_quiet_sim_after_an_answered_decision():
    clock = FakeClock()
    core = running(RefereeConfig(world_state_timeout=2.0), clock)
    core.on_world(snap(0.5))
    core.on_decision(core.episode_id, 1)
    core.on_action(core.episode_id, 1)
    core.on_action(core.episode_id + 1, 5)  # another episode's: ignored
    clock.t += 2.1
    status, message = core.check_watchdog()
    assert status is not None and "no world state for 2.1 s" in message
    assert "last at sim time 0.50 s" in message
    assert "decision 1 was answered by reasoner/action, then the sim went quiet" in message


def test_seeds_are_drawn_lazily_and_match_the_seed_sequence():
    core = RefereeCore(RefereeConfig(), FakeClock())
    assert core.request("1v1", 2**31, seed=9)[0]  # no seed drawn up front: answers at once
    expected = [int(s) for s in np.random.SeedSequence(9).generate_state(200)]
    expected[0] = 9
    seeds = []
    for i in range(200):  # across several of the stream's doubling blocks
        start = core.next_episode()
        assert (start.index, start.count) == (i, 2**31)
        seeds.append(start.seed)
        core.started(start.episode_id)
        core._end(Outcome.GOAL, "", EndReason.RULES)
    assert seeds == expected
    assert SeedStream(9)[150] == expected[150]  # a jump ahead gives the same word
    with pytest.raises(IndexError):
        SeedStream(9)[-1]


def test_run_requests_are_validated_against_the_id_space():
    core = RefereeCore(RefereeConfig(), FakeClock(), first_episode_id=2**32 - 10)
    ok, message = core.request("1v1", 11, seed=1)
    assert not ok and "episodes must be <= 10" in message and "uint32" in message
    assert core.request("1v1", 10, seed=1)[0]
    other = RefereeCore(RefereeConfig(), FakeClock())
    assert "seed must be in 0.." in other.request("1v1", 1, seed=-1)[1]
    assert not other.busy


def test_a_sim_restart_voids_the_running_episode_and_replays_its_seed():
    core = RefereeCore(RefereeConfig(), FakeClock())
    core.request("1v1", 2, seed=3)
    first = core.next_episode()
    core.started(first.episode_id)
    for t in (50.0, 50.1, 50.1, 49.5):  # a repeat and a small step back are not a restart
        assert core.on_sim_restart(snap(t)) == (None, None)
        core.on_world(snap(t))
    status, message = core.on_sim_restart(snap(0.2))  # a new sim's clock
    assert status.outcome == Outcome.NONE and status.state == EpisodeState.ENDED
    assert status.end_reason == EndReason.VOID
    assert message.startswith("void: the sim's clock went back from 50.10 s to 0.20 s")
    assert f"episode {first.episode_id} is voided" in message and core.voided == [status]
    assert core.results == []  # not judged
    again = core.next_episode()
    assert (again.episode_id, again.seed, again.index) == (first.episode_id + 1, 3, 0)
    assert core.on_sim_restart(snap(0.3)) == (None, None)
    core.on_world(snap(0.3))  # the reset's world state on the new clock is time 0
    core.started(again.episode_id)
    assert core.on_world(snap(1.0, ball=(4.7, 0.0, 0.07))).outcome == Outcome.GOAL


def test_a_sim_restart_between_episodes_follows_the_new_clock():
    core = running()
    core.on_world(snap(80.0))
    end = core.on_world(snap(81.0, ball=(4.7, 0.0, 0.07)))
    assert end.outcome == Outcome.GOAL
    status, message = core.on_sim_restart(snap(0.5))
    assert status is None and "its new clock is followed" in message
    core.request("1v1", 1, seed=1)
    core.next_episode()
    core.on_world(snap(0.5))
    core.started(core.episode_id + 1)
    assert core.on_world(snap(1.5, ball=(4.7, 0.0, 0.07))).outcome == Outcome.GOAL


def test_the_state_file_resumes_numbering_and_names_bad_content(tmp_path):
    path = tmp_path / "referee_state.json"
    assert resume_point(read_state(path), 1) == (1, None)
    write_state(path, RefereeState(41, "ENDED"))
    assert resume_point(read_state(path), 1) == (42, None)
    write_state(path, RefereeState(42, "RUNNING"))
    assert resume_point(read_state(path), 1) == (43, 42)
    assert not (tmp_path / "referee_state.json.tmp").exists()
    for text, what in (
        ("{", "not JSON"),
        ("[1]", "expected an object"),
        ('{"episode_id": -1, "state": "ENDED"}', "episode_id must be an integer"),
        ('{"episode_id": true, "state": "ENDED"}', "episode_id must be an integer"),
        ('{"episode_id": 3, "state": "PAUSED"}', "state must be one of RUNNING, ENDED"),
    ):
        path.write_text(text)
        with pytest.raises(RefereeStateError, match=what):
            read_state(path)
    path.write_bytes(b"\xff\xfe")
    with pytest.raises(RefereeStateError, match="cannot read"):
        read_state(path)


def test_a_run_of_an_unknown_scenario_is_refused_with_the_known_ones():
    core = RefereeCore(RefereeConfig(), FakeClock(), scenarios=("1v0", "1v1", "1v2"))
    assert core.request("2v2", 1, 0) == (False, "unknown scenario '2v2' (known: 1v0, 1v1, 1v2)")
    assert core.next_episode() is None  # nothing was started
    assert core.request(" 1v1 ", 1, 0)[0]
