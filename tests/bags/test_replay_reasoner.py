"""Offline reasoner replay: same case base and seed -> the recorded decisions (no rclpy)."""

from __future__ import annotations

import shutil

import numpy as np

from qcbrl_core.domains.soccer.rules import Outcome
from qcbrl_reasoner.reasoner_core import ActionChoice, Reasoner, StateInput
from qcbrl_ros.bags.typestore import qcbrl_typestore
from qcbrl_ros.bags.writer import BagWriter
from qcbrl_tools.bags.cli import replay_main
from qcbrl_tools.bags.replay import reasoner_config, replay_reasoner

T = qcbrl_typestore().types


def _header(i: int):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](i, 0), frame_id="")


def _states(rng: np.random.Generator, episode: int, n: int) -> list[StateInput]:
    return [
        StateInput(
            episode,
            d + 1,
            True,
            *rng.uniform([0.5, -1, 0.05, 0.3, -1], [4, 1, 0.6, 3, 1]),
            True,
            True,
        )
        for d in range(n)
    ]


def _record(tmp_path, start_case_base, flip: int | None = None):
    """Play two episodes through a reasoner; write what a recorder would have seen."""
    live_cb = tmp_path / "live.sqlite"
    shutil.copyfile(start_case_base, live_cb)
    reasoner = Reasoner(reasoner_config(live_cb, seed=3))
    rng = np.random.default_rng(7)
    store = qcbrl_typestore()
    bag = tmp_path / ("bag" if flip is None else f"bag_flip{flip}")
    t = 0
    with BagWriter(bag) as w:
        for topic, msgtype in (
            ("/referee/episode", "qcbrl_interfaces/msg/EpisodeStatus"),
            ("/perception/state", "qcbrl_interfaces/msg/SoccerState"),
            ("/reasoner/action", "qcbrl_interfaces/msg/HighLevelAction"),
        ):
            w.add_topic(topic, msgtype)

        def put(topic, msg):
            nonlocal t
            t += 1
            w.write(topic, t * 10**6, bytes(store.serialize_cdr(msg, msg.__msgtype__)))

        for episode, outcome in ((1, Outcome.GOAL), (2, Outcome.OUT_OF_BOUNDS)):
            put(
                "/referee/episode",
                T["qcbrl_interfaces/msg/EpisodeStatus"](
                    _header(t), episode, 1, 0, False, 0, 0.0, 0, ""
                ),
            )
            reasoner.on_episode_running(episode)
            for s in _states(rng, episode, 6):
                put(
                    "/perception/state",
                    T["qcbrl_interfaces/msg/SoccerState"](
                        _header(t),
                        s.episode_id,
                        s.decision_id,
                        True,
                        s.goal_distance,
                        s.goal_angle,
                        s.open_goal_angle,
                        s.opponent_distance,
                        s.opponent_angle,
                        True,
                        True,
                    ),
                )
                c = reasoner.decide(s)
                assert isinstance(c, ActionChoice)
                action = 1 - c.action if flip == c.decision_id and episode == 2 else c.action
                put(
                    "/reasoner/action",
                    T["qcbrl_interfaces/msg/HighLevelAction"](
                        _header(t), c.episode_id, c.decision_id, action, 1
                    ),
                )
            put(
                "/referee/episode",
                T["qcbrl_interfaces/msg/EpisodeStatus"](
                    _header(t), episode, 2, int(outcome), False, 6, 1.0, 1, ""
                ),
            )
            reasoner.on_episode_ended(episode, outcome)
    reasoner.close()
    return bag


def _start_case_base(tmp_path):
    path = tmp_path / "start.sqlite"
    r = Reasoner(reasoner_config(path, seed=1))
    r.on_episode_running(1)
    for s in _states(np.random.default_rng(1), 1, 5):
        r.decide(s)
    r.on_episode_ended(1, Outcome.GOAL)
    r.close()
    return path


def test_replay_reproduces_the_recorded_decisions(tmp_path, capsys):
    start = _start_case_base(tmp_path)
    before = start.read_bytes()
    bag = _record(tmp_path, start)
    result = replay_reasoner(bag, start, seed=3)
    assert result.decisions == 12 and result.compared == 12 and result.agree == 12
    assert result.episodes == 2 and not result.rejected
    assert start.read_bytes() == before  # the saved case base is never written
    assert (
        replay_main(["reasoner", str(bag), "--case-base", str(start), "--seed", "3", "--strict"])
        == 0
    )
    assert "same action: 12" in capsys.readouterr().out


def test_a_different_decision_is_reported(tmp_path, capsys):
    start = _start_case_base(tmp_path)
    bag = _record(tmp_path, start, flip=4)
    result = replay_reasoner(bag, start, seed=3)
    assert result.disagreed == 1 and "episode 2 decision 4" in result.disagreements[0]
    args = ["reasoner", str(bag), "--case-base", str(start), "--seed", "3"]
    assert replay_main(args) == 0
    assert replay_main([*args, "--strict"]) == 1
    assert replay_main(["reasoner", str(bag), "--case-base", str(tmp_path / "none")]) == 1
    assert "no case base at" in capsys.readouterr().err
