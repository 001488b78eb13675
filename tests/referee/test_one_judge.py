"""One judge: the referee's outcome and duration are HfoEnv's for every episode.

The sim bridge runs seeded episodes of the real HfoEnv (fast world, and one humanoid episode);
its world states go through the real message conversions (``world_state_msg`` ->
``snapshot_from_msg``) into a :class:`RefereeCore`, as in the ROS system. The referee judges
the facts the sim reports at each control-period end with the same ``rules.judge`` the
environment uses, so it must agree with the environment's ``info`` on every episode, including
the ties that a referee judging from stamps and distances got wrong: "untouched for exactly the
limit" decided by float rounding, and a capture along the ball's path by an opponent that is
beyond its control distance at the period's end. A plain HfoEnv (no observer) replays the same
seeds and actions: the bridge's observer does not change the play.
"""

from __future__ import annotations

import dataclasses
import os
import threading
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402

from qcbrl_core.domains.soccer.rules import Outcome  # noqa: E402
from qcbrl_referee.adapter import snapshot_from_msg  # noqa: E402
from qcbrl_referee.referee_core import (  # noqa: E402
    ROLE_ATTACKER,
    RefereeConfig,
    RefereeCore,
    StatusData,
)
from qcbrl_sim_bridge.adapter import world_state_msg  # noqa: E402
from qcbrl_sim_bridge.bridge import BridgeConfig, SimBridge, make_hfo_env  # noqa: E402

WAIT = 120.0  # wall s for one episode (a humanoid one on a loaded 2-core machine)


def action_of(seed: int, decision_id: int) -> int:
    """The seeded policy: DRIBBLE or SHOOT drawn from (episode seed, decision id)."""
    return int(np.random.default_rng([seed, decision_id]).integers(2))


class RefereeSink:
    """A BridgeSink feeding the referee core with WorldState messages, answering decision points
    with :func:`action_of` and keeping the environment's end info."""

    def __init__(self, core: RefereeCore) -> None:
        self.core = core
        self.bridge: SimBridge | None = None
        self.seed = 0
        self.judged: list[StatusData] = []
        self.ends: list[dict[str, Any]] = []
        self.final: Any = None  # the last period-end message judged
        self.changed = threading.Condition()

    def _note(self) -> None:
        with self.changed:
            self.changed.notify_all()

    def on_clock(self, stamp: float) -> None:
        pass

    def on_world_state(self, snapshot: Any) -> None:
        msg = world_state_msg(snapshot)
        status = self.core.on_world(snapshot_from_msg(msg))
        if msg.period_end and status is not None:
            self.final = msg
        if status is not None:
            self.judged.append(status)
            self._note()

    def on_camera_frame(self, stamp: float, image: Any, intrinsics: Any) -> None:
        pass

    def on_decision_point(self, point: Any) -> None:
        self.core.on_decision(point.episode_id, point.decision_id)
        assert self.bridge is not None
        self.bridge.submit_action(
            point.episode_id, point.decision_id, action_of(self.seed, point.decision_id)
        )

    def on_episode_end(self, episode_id: int, outcome: str, info: dict) -> None:
        self.ends.append(dict(info))
        self._note()

    def on_log(self, level: str, key: str, message: str) -> None:
        pass


def play(config: BridgeConfig, referee: RefereeConfig, episodes: int, seed: int) -> list:
    """Run ``episodes`` through bridge and referee; [(referee status, env info, final msg)]."""
    core = RefereeCore(referee, clock=lambda: 0.0)
    sink = RefereeSink(core)
    bridge = SimBridge(config, sink)
    sink.bridge = bridge
    bridge.start()
    results = []
    try:
        assert core.request(config.scenario, episodes, seed)[0]
        while (start := core.next_episode()) is not None:
            sink.seed = start.seed
            n_judged, n_ends = len(sink.judged), len(sink.ends)
            assert bridge.request_reset(start.scenario, start.seed)[0]
            core.started(start.episode_id)
            bridge.set_episode(start.episode_id, True)
            with sink.changed:
                both = sink.changed.wait_for(
                    lambda j=n_judged, e=n_ends: len(sink.judged) > j and len(sink.ends) > e,
                    WAIT,
                )
            assert both, (
                f"episode {start.episode_id} (seed {start.seed}): the referee judged "
                f"{sink.judged[n_judged:]}, the sim ended {sink.ends[n_ends:]}"
            )
            bridge.set_episode(start.episode_id, False)
            results.append((start.seed, sink.judged[-1], sink.ends[-1], sink.final))
    finally:
        bridge.stop()
    return results


def replay(config: BridgeConfig, seed: int) -> dict[str, Any]:
    """The same episode on a plain HfoEnv (no observer): its end info."""
    env = make_hfo_env(config.scenario, config)
    assert env.observer is None
    env.reset(seed=seed)
    decision = 1
    while True:
        _, _, terminated, truncated, info = env.step(action_of(seed, decision))
        assert not truncated
        if terminated:
            return info
        decision += 1


def assert_agree(results: list, config: BridgeConfig) -> None:
    for seed, status, info, _ in results:
        assert (status.outcome.name, status.duration) == (info["outcome"], info["duration"]), seed
        assert status.decisions == info["decisions"], seed
        alone = replay(config, seed)
        assert (alone["outcome"], alone["duration"], alone["decisions"]) == (
            info["outcome"],
            info["duration"],
            info["decisions"],
        ), seed


def test_the_referee_agrees_with_hfo_env_on_seeded_fast_episodes_ties_included(
    tmp_path: Path,
) -> None:
    """60 seeded 1v2 episodes with a 3 s untouched limit (ties are frequent: the time since the
    last touch is a difference of sums of 0.2 s periods)."""
    from qcbrl_sim.hfo_env import default_params

    limit = 3.0
    rules = dataclasses.asdict(default_params().rules) | {"untouched_limit": limit}
    params = tmp_path / "hfo.yaml"
    params.write_text(yaml.safe_dump({"rules": rules}), encoding="utf-8")
    config = BridgeConfig(
        fidelity="fast", scenario="1v2", camera_enabled=False, hfo_params_file=str(params)
    )
    referee = RefereeConfig(untouched_limit=limit, episode_limit=rules["episode_limit"])
    results = play(config, referee, episodes=60, seed=11)
    assert_agree(results, config)
    outcomes = {status.outcome for _, status, _, _ in results}
    assert {Outcome.CAPTURED_BY_DEFENSE, Outcome.OUT_OF_TIME, Outcome.GOAL} <= outcomes
    # Ties decided by float rounding: untouched for the limit plus an ulp or two (the stamps,
    # rounded to the ns, say exactly the limit: not more).
    ties = [
        seed
        for seed, status, _, msg in results
        if status.outcome == Outcome.OUT_OF_TIME and 0.0 < msg.since_touch - limit < 1e-9
    ]
    assert ties, "no untouched-limit tie among the seeded episodes"
    # Captures along the ball's path: at the period's end no opponent is within control
    # distance (RobotState.controls_ball), the sim's fact defense_has_ball says it took it.
    far = [
        seed
        for seed, status, _, msg in results
        if status.outcome == Outcome.CAPTURED_BY_DEFENSE
        and msg.defense_has_ball
        and not any(r.controls_ball for r in msg.robots if r.role != ROLE_ATTACKER)
    ]
    assert far, "no capture beyond control distance among the seeded episodes"


@pytest.mark.slow
def test_the_referee_agrees_with_hfo_env_on_a_humanoid_episode() -> None:
    """One humanoid 1v2 episode (the OP3 world, its own skills, 0.1 s behaviour period, the
    humanoid rules of humanoid.yaml as qcbrl system gives them to the referee)."""
    from qcbrl_bringup.system import humanoid_referee_params
    from qcbrl_core.config import data_file

    config = BridgeConfig(fidelity="humanoid", scenario="1v2", camera_enabled=False)
    params = humanoid_referee_params(data_file("qcbrl_sim", "humanoid.yaml"))
    referee = RefereeConfig(**params)
    results = play(config, referee, episodes=1, seed=3)
    assert len(results) == 1
    assert_agree(results, config)
