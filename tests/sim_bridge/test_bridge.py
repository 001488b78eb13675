"""Pure tests of the sim bridge core (qcbrl_sim_bridge.bridge): no rclpy, fast fidelity."""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from qcbrl_sim.camera import intrinsics_from_fovy  # noqa: E402
from qcbrl_sim_bridge.bridge import (  # noqa: E402
    DEFAULT_CONFIG_FILE,
    LOCKSTEP_DEFAULT_ACTION,
    BridgeConfig,
    LogRateLimiter,
    Phase,
    SimBridge,
    SimClock,
    validate_action_code,
)

WAIT = 10.0  # wall s, generous on a loaded 2-core machine


class Recorder:
    """A BridgeSink that records everything and answers decisions with ``policy``."""

    def __init__(self, policy: Callable[[Any], int | None] | None = None) -> None:
        self.bridge: SimBridge | None = None
        self.policy = policy
        self.clock: list[float] = []
        self.states: list[Any] = []
        self.frames: list[tuple[float, tuple[int, ...]]] = []
        self.points: list[Any] = []
        self.ends: list[tuple[int, str]] = []
        self.logs: list[tuple[str, str, str]] = []
        self.verdicts: list[Any] = []
        self.changed = threading.Condition()

    def _note(self) -> None:
        with self.changed:
            self.changed.notify_all()

    def wait_for(self, condition: Callable[[], Any], timeout: float = WAIT) -> bool:
        with self.changed:
            return self.changed.wait_for(condition, timeout)

    def on_clock(self, stamp: float) -> None:
        self.clock.append(stamp)

    def on_world_state(self, snapshot: Any) -> None:
        self.states.append(snapshot)
        self._note()

    def on_camera_frame(self, stamp: float, image: np.ndarray, intrinsics: Any) -> None:
        self.frames.append((stamp, image.shape))

    def on_decision_point(self, point: Any) -> None:
        self.points.append(point)
        if self.policy is not None:
            action = self.policy(point)
            if action is not None:
                self.verdicts.append(
                    self.bridge.submit_action(point.episode_id, point.decision_id, action)
                )
        self._note()

    def on_episode_end(self, episode_id: int, outcome: str, info: dict) -> None:
        self.ends.append((episode_id, outcome))
        self._note()

    def on_log(self, level: str, key: str, message: str) -> None:
        self.logs.append((level, key, message))
        self._note()


class FakeCamera:
    """Stands in for the GL renderer: a grey frame of the configured size."""

    def __init__(self, world: Any, settings: Any) -> None:
        self.intrinsics = intrinsics_from_fovy(45.0, settings.width, settings.height)
        self._shape = (settings.height, settings.width, 3)

    def render(self) -> np.ndarray:
        return np.full(self._shape, 128, np.uint8)

    def close(self) -> None:
        pass


def make_bridge(sink: Recorder, **overrides: Any) -> SimBridge:
    values = {"fidelity": "fast", "camera_enabled": False, "scenario": "1v2", **overrides}
    bridge = SimBridge(BridgeConfig(**values), sink, camera_factory=FakeCamera)
    sink.bridge = bridge
    bridge.start()
    return bridge


@pytest.fixture
def running() -> Any:
    """Bridges started by a test are stopped after it."""
    bridges: list[SimBridge] = []

    def start(sink: Recorder, **overrides: Any) -> SimBridge:
        bridge = make_bridge(sink, **overrides)
        bridges.append(bridge)
        return bridge

    yield start
    for b in bridges:
        b.stop()


def alternate(point: Any) -> int:
    """DRIBBLE, SHOOT, DRIBBLE, ... by decision id (a fixed, seed-free policy)."""
    return 1 if point.decision_id % 2 == 0 else 0


def run_episode(bridge: SimBridge, sink: Recorder, episode_id: int, seed: int) -> None:
    assert bridge.request_reset("1v2", seed) == (
        True,
        f"world reset to scenario 1v2 with seed {seed}",
    )
    n_ends = len(sink.ends)
    bridge.set_episode(episode_id, True)
    assert sink.wait_for(lambda: len(sink.ends) > n_ends), "episode did not end"
    bridge.set_episode(episode_id, False)


# -- configuration ---------------------------------------------------------------------------------
def test_config_file_has_every_parameter_and_loads() -> None:
    config = BridgeConfig.from_yaml(DEFAULT_CONFIG_FILE)
    assert config == BridgeConfig()  # the file states the defaults


@pytest.mark.parametrize(
    ("values", "needle"),
    [
        ({"mode": "fastest"}, "'mode': must be one of"),
        ({"fidelity": "cartoon"}, "'fidelity': must be one of"),
        ({"real_time_factor": math.nan}, "must be finite"),
        ({"real_time_factor": 0.0}, "0.0 is outside [0.01, 100]"),
        ({"camera_width": 8}, "'camera_width': 8 is outside"),
        ({"seed": -1}, "'seed': -1 is outside"),
        ({"camera_enabled": "yes"}, "must be a bool"),
        ({"frobnicate": 1}, "'frobnicate': unknown parameter of sim_bridge_node"),
        ({"camera_rate_hz": "high"}, "'camera_rate_hz': must be a double, got 'high'"),
        ({"camera_width": 426.0}, "'camera_width': must be an integer"),
    ],
)
def test_config_rejects_bad_values(values: dict, needle: str) -> None:
    with pytest.raises(ValueError) as err:
        BridgeConfig.from_mapping(values)
    assert needle in str(err.value)


def test_action_codes() -> None:
    assert validate_action_code(0) == 0 and validate_action_code(np.uint8(1)) == 1
    for bad in (2, -1, 255, math.nan, 1.0, True, "1", None):
        with pytest.raises(ValueError):
            validate_action_code(bad)


def test_sim_clock_never_runs_backwards_over_resets() -> None:
    clock, stamps = SimClock(), []
    for episode in range(3):
        for k in range(5 + episode):
            stamps.append(clock.stamp(0.1 * k))
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))


def test_log_rate_limiter_counts_suppressed_lines() -> None:
    now = [0.0]
    limit = LogRateLimiter(1.0, clock=lambda: now[0])
    assert [limit("a") for _ in range(4)] == [0, None, None, None]
    now[0] = 1.5
    assert limit("a") == 3 and limit("b") == 0


# -- the lockstep protocol ---------------------------------------------------------------------
def test_decision_ids_count_from_one_per_episode(running: Any) -> None:
    sink = Recorder(alternate)
    bridge = running(sink)
    run_episode(bridge, sink, episode_id=4, seed=1)
    first = [p.decision_id for p in sink.points if p.episode_id == 4]
    run_episode(bridge, sink, episode_id=5, seed=2)
    second = [p.decision_id for p in sink.points if p.episode_id == 5]
    assert first == list(range(1, len(first) + 1)) and first
    assert second == list(range(1, len(second) + 1)) and second
    assert all(v.accepted for v in sink.verdicts)
    assert [e for e, _ in sink.ends] == [4, 5]
    assert all(b >= a for a, b in zip(sink.clock, sink.clock[1:], strict=False))


def test_lockstep_waits_for_the_matching_action(running: Any) -> None:
    sink = Recorder(policy=None)
    bridge = running(sink)
    assert bridge.request_reset("1v2", 7)[0]
    bridge.set_episode(1, True)
    assert sink.wait_for(lambda: sink.points)
    point = sink.points[0]
    assert point.decision_id == 1 and point.episode_id == 1
    periods = bridge.stats.periods
    time.sleep(0.3)  # lockstep: nothing may be simulated while the decision is open
    assert bridge.stats.periods == periods and bridge.phase == Phase.DECIDING
    assert bridge.snapshot().stamp == point.stamp

    bad = [
        bridge.submit_action(1, 1, 7),  # unknown action code
        bridge.submit_action(1, 1, math.nan),  # NaN
        bridge.submit_action(1, 9, 0),  # stale / future decision id
        bridge.submit_action(2, 1, 0),  # another episode
    ]
    assert [v.kind for v in bad] == [
        "unknown_action",
        "unknown_action",
        "stale_decision",
        "wrong_episode",
    ]
    assert all(not v.accepted and v.message for v in bad)
    assert bridge.stats.periods == periods  # still waiting, still alive

    assert bridge.submit_action(1, 1, 0).accepted
    assert bridge.submit_action(1, 1, 1).kind in ("already_answered", "no_decision")
    assert sink.wait_for(lambda: len(sink.points) > 1 or sink.ends)
    assert bridge.stats.periods > periods
    # The same answer again (to a re-sent decision point) is a harmless duplicate.
    assert bridge.submit_action(1, 1, 0).kind == "duplicate"
    assert bridge.submit_action(1, 1, 1).kind == "already_answered"


def test_decision_frame_has_the_decision_stamp(running: Any) -> None:
    sink = Recorder(alternate)
    bridge = running(
        sink, camera_enabled=True, camera_rate_hz=0.0, camera_width=64, camera_height=48
    )
    run_episode(bridge, sink, episode_id=1, seed=3)
    frame_stamps = {stamp for stamp, _ in sink.frames}
    assert all(p.stamp in frame_stamps for p in sink.points)
    assert all(shape == (48, 64, 3) for _, shape in sink.frames)


def test_same_seed_same_world_states(running: Any) -> None:
    def states(seed: int) -> list[tuple]:
        sink = Recorder(alternate)
        bridge = running(sink)
        run_episode(bridge, sink, episode_id=1, seed=seed)
        bridge.stop()
        return [
            (s.stamp, s.ball_position, tuple(r.position for r in s.robots)) for s in sink.states
        ]

    a, b, c = states(11), states(11), states(12)
    assert len(a) > 3 and a == b
    assert a != c


def test_unknown_scenario_fails_and_the_simulation_goes_on(running: Any) -> None:
    sink = Recorder(alternate)
    bridge = running(sink)
    ok, message = bridge.request_reset("bogus", 1)
    assert not ok and "bogus" in message and "1v2" in message
    ok, message = bridge.request_reset("1v1", 2**32)
    assert not ok and "seed" in message
    run_episode(bridge, sink, episode_id=1, seed=1)


def test_realtime_missing_action_counts_as_dribble(running: Any) -> None:
    sink = Recorder(policy=None)
    bridge = running(sink, mode="realtime", real_time_factor=100.0)
    assert bridge.request_reset("1v0", 5)[0]
    bridge.set_episode(1, True)
    assert sink.wait_for(lambda: sink.ends, timeout=30.0)
    assert bridge.stats.missed_decisions == len(sink.points) >= 1
    assert any(key == "missed_decision" for _, key, _ in sink.logs)


def test_referee_end_stops_a_waiting_episode(running: Any) -> None:
    sink = Recorder(policy=None)
    bridge = running(sink)
    assert bridge.request_reset("1v2", 4)[0]
    bridge.set_episode(3, True)
    assert sink.wait_for(lambda: sink.points)
    bridge.set_episode(3, False)  # the referee ended it
    assert sink.wait_for(lambda: bridge.phase == Phase.ENDED or not bridge.pending_decision)
    assert bridge.submit_action(3, 1, 0).kind == "no_decision"


def test_nan_state_ends_the_episode_and_reset_recovers(running: Any) -> None:
    def poison(point: Any) -> int:
        # Called in the simulation thread with the world's lock held.
        sink.bridge.env.world.data.qvel[:] = math.nan
        return 0

    sink = Recorder(poison)
    bridge = running(sink)
    assert bridge.request_reset("1v2", 6)[0]
    bridge.set_episode(1, True)
    assert sink.wait_for(lambda: any(key == "diverged" for _, key, _ in sink.logs))
    assert sink.wait_for(lambda: bridge.phase == Phase.ENDED)
    sink.policy = alternate
    run_episode(bridge, sink, episode_id=2, seed=6)


# -- lockstep re-sends: an unanswered decision point is sent again, then counts as DRIBBLE --------
@pytest.fixture
def start() -> Any:
    """``start(sink, **config)``: a started fast-fidelity bridge with a fake camera."""
    bridges: list[SimBridge] = []

    def make(sink: Recorder, **overrides: Any) -> SimBridge:
        values = {"fidelity": "fast", "scenario": "1v2", "camera_rate_hz": 0.0, **overrides}
        bridge = SimBridge(BridgeConfig(**values), sink, camera_factory=FakeCamera)
        sink.bridge = bridge
        bridges.append(bridge)
        bridge.start()
        return bridge

    yield make
    for b in bridges:
        b.stop()


def test_an_unanswered_decision_is_resent_then_counts_as_dribble(start: Any) -> None:
    sink = Recorder(policy=None)
    bridge = start(sink, decision_resend_s=0.15, decision_resends=2)
    assert bridge.request_reset("1v2", 3)[0]
    frames_before = len(sink.frames)
    bridge.set_episode(1, True)
    assert sink.wait_for(lambda: sink.points)
    first = sink.points[0]
    # Two re-sends of the same point, then the default action: simulation goes on.
    assert sink.wait_for(lambda: bridge.stats.missed_decisions == 1)
    assert sink.wait_for(lambda: len(sink.points) > 3 or sink.ends)
    resent = [p for p in sink.points if p.decision_id == first.decision_id]
    assert resent == [first] * 3
    assert bridge.stats.resent_decisions == 2
    # Each re-send came with the decision's frame and world state, at the decision's stamp.
    decision_frames = [f for f in sink.frames[frames_before:] if f[0] == first.stamp]
    assert len(decision_frames) == 3
    assert sum(s.stamp == first.stamp for s in sink.states) >= 3
    levels = [(level, key) for level, key, _ in sink.logs]
    assert levels.count(("warn", "resend")) == 2 and ("error", "lockstep_default") in levels
    give_up = next(m for _, key, m in sink.logs if key == "lockstep_default")
    assert "decision 1 of episode 1 after 2 re-sends" in give_up and "DRIBBLE" in give_up
    assert LOCKSTEP_DEFAULT_ACTION == 0
    # A late answer for the defaulted decision is not applied.
    assert not bridge.submit_action(1, 1, 1).accepted


def test_an_answer_to_a_resent_decision_is_taken_and_repeats_are_duplicates(start: Any) -> None:
    answered: list[int] = []

    def answer_second_copy(point: Any) -> int | None:
        answered.append(point.decision_id)
        return 0 if answered.count(point.decision_id) == 2 else None

    sink = Recorder(policy=answer_second_copy)
    bridge = start(sink, decision_resend_s=0.15, decision_resends=3)
    assert bridge.request_reset("1v2", 3)[0]
    bridge.set_episode(1, True)
    assert sink.wait_for(lambda: any(p.decision_id == 2 for p in sink.points) or sink.ends)
    assert bridge.stats.missed_decisions == 0
    assert sink.verdicts[0].accepted
    # The reasoner answering the copy again is harmless, a different answer is not taken.
    assert bridge.submit_action(1, 1, 0).kind == "duplicate"
    assert bridge.submit_action(1, 1, 1).kind == "already_answered"


def test_an_answered_decision_is_never_resent(start: Any) -> None:
    sink = Recorder(policy=lambda point: 0)
    bridge = start(sink, decision_resend_s=0.05)
    assert bridge.request_reset("1v2", 4)[0]
    bridge.set_episode(1, True)
    assert sink.wait_for(lambda: sink.ends)
    time.sleep(0.2)  # ended: the world is frozen and nothing is re-sent
    ids = [p.decision_id for p in sink.points]
    assert ids == list(range(1, len(ids) + 1))
    assert bridge.stats.resent_decisions == 0 and bridge.phase == Phase.ENDED


class PosedCamera(FakeCamera):
    """A fake camera that also knows its pose (as the humanoid head camera does)."""

    def pose(self) -> Any:
        from qcbrl_sim.attacker_camera import CameraPose

        return CameraPose(np.eye(3), np.array([0.03, 0.0, 0.44]))


class PoseRecorder(Recorder):
    def __init__(self) -> None:
        super().__init__()
        self.order: list[tuple[str, float]] = []

    def on_camera_pose(self, stamp: float, pose: Any) -> None:
        self.order.append(("pose", stamp))

    def on_camera_frame(self, stamp: float, image: np.ndarray, intrinsics: Any) -> None:
        self.order.append(("frame", stamp))
        super().on_camera_frame(stamp, image, intrinsics)


def test_every_frame_comes_after_its_camera_pose_with_the_same_stamp() -> None:
    sink = PoseRecorder()
    bridge = SimBridge(
        BridgeConfig(fidelity="fast", camera_enabled=True, scenario="1v2", camera_rate_hz=5.0),
        sink,
        camera_factory=PosedCamera,
    )
    sink.bridge = bridge
    sink.policy = alternate
    bridge.start()
    try:
        run_episode(bridge, sink, 1, 4)
    finally:
        bridge.stop()
    frames = [i for i, (kind, _) in enumerate(sink.order) if kind == "frame"]
    assert len(frames) > 2
    for i in frames:
        assert i > 0 and sink.order[i - 1] == ("pose", sink.order[i][1])


# -- publication rates ---------------------------------------------------------------------------
def _slots_without(stamps: list[float], start: float, end: float, rate: float) -> list[int]:
    """Grid slots [k/rate, (k+1)/rate) inside [start, end] holding none of ``stamps``."""
    first, last = math.ceil(start * rate - 1e-6), math.floor(end * rate + 1e-6) - 1
    filled = {math.floor(s * rate + 1e-6) for s in stamps}
    return [k for k in range(first, last + 1) if k not in filled]


@pytest.mark.parametrize(("camera_hz", "state_hz"), [(10.0, 20.0), (4.0, 7.0)])
def test_frames_and_world_states_come_at_the_configured_sim_time_rates(
    running: Any, camera_hz: float, state_hz: float
) -> None:
    """The fast world's control period is 0.2 s: the bridge must still publish camera frames
    and world states at their configured rates in sim time (on a fixed grid, one per slot; a
    decision point adds its own frame and world state, a period end of play its world state
    with the rules' facts)."""
    sink = Recorder(lambda point: 0)  # DRIBBLE: a long episode
    bridge = running(
        sink, camera_enabled=True, camera_rate_hz=camera_hz, world_state_rate_hz=state_hz
    )
    run_episode(bridge, sink, episode_id=1, seed=3)
    assert bridge.env.period == pytest.approx(0.2)
    start, end = sink.points[0].stamp, sink.states[-1].stamp
    forced = {p.stamp for p in sink.points} | {end}  # decision points and the episode's end
    # Every control-period end of play has its world state too (the rules' facts).
    period_ends = {s.stamp for s in sink.states if s.facts is not None}
    assert end - start > 2.0, "episode too short to measure a rate"
    for stamps, rate, extra_stamps in (
        ([s for s, _ in sink.frames], camera_hz, set()),
        ([s.stamp for s in sink.states], state_hz, period_ends),
    ):
        forced_here = forced | extra_stamps
        inside = [s for s in stamps if start <= s <= end]
        assert _slots_without(inside, start, end, rate) == []
        scheduled = [s for s in inside if s not in forced_here]
        slots = [math.floor(s * rate + 1e-6) for s in scheduled]
        assert len(slots) == len(set(slots)), "two scheduled publications in one slot"
        measured = len(inside) / (end - start)  # all of them, per simulated second
        extra = len(forced_here) / (end - start)
        assert rate * 0.9 <= measured <= rate * 1.1 + extra, (rate, measured)


@pytest.mark.parametrize("fidelity", ["fast", pytest.param("humanoid", marks=pytest.mark.slow)])
def test_splitting_a_world_step_at_its_quantum_simulates_the_same(fidelity: str) -> None:
    """The bridge splits the world's steps where a publication is due: the episode must be
    simulated exactly as without the split (the humanoid's controllers keep their phase)."""
    from qcbrl_sim_bridge.bridge import make_hfo_env

    env = make_hfo_env("1v1", BridgeConfig(fidelity=fidelity, camera_enabled=False))
    quantum = getattr(env.world, "step_quantum", 1)
    whole = env.world.step

    class InPieces:
        """A PeriodObserver that simulates each period in steps of one quantum."""

        def advance(self, nstep: int) -> None:
            while nstep > 0:
                n = min(quantum, nstep)
                whole(n)
                nstep -= n

        def period_end(self, facts: Any) -> bool:
            return False

    runs = []
    for observer in (None, InPieces(), None):  # the same seeded episode start, three times
        env.observer = observer
        env.reset(seed=5)
        for _ in range(3):
            if env.step(0)[2]:
                break
        runs.append((env.world.time, env.world.data.qpos.copy(), env.world.data.qvel.copy()))
    assert runs[0][0] == runs[2][0] and np.array_equal(runs[0][1], runs[2][1])  # reproducible
    assert runs[0][0] == runs[1][0]
    assert np.array_equal(runs[0][1], runs[1][1]) and np.array_equal(runs[0][2], runs[1][2])
