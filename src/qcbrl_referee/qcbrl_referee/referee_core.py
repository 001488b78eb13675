"""The referee's core: episode bookkeeping and judging from world-state snapshots (no rclpy).

Outcomes come from the HFO rule module shared with the experiments
(:func:`qcbrl_core.domains.soccer.rules.judge`: GOAL, CAPTURED_BY_DEFENSE, OUT_OF_BOUNDS,
OUT_OF_TIME), applied to exactly the facts the sim reports at the end of each control period of
play (WorldState ``period_end`` and the fields after it: the ball now and at the period's
start, whether the defence took the ball, the episode time and the time since the attacker's
last counted touch), the facts the sim's own rules judge: one function on the same numbers, so
the two never disagree (docs/design/contracts.md, "One judge"). The episode's duration is the
sim's episode time. The near miss of the paper's section 5.1.3 (a shot that passes close to a
post or stops just before the line) comes from
:func:`~qcbrl_core.domains.soccer.rules.near_miss`; a shot is seen in the world states as the
ball leaving the attacker faster than ``shot_speed``. A watchdog ends an episode whose world
state stops arriving (OUT_OF_TIME, with the reason). An episode interrupted by a fault (the sim
restarted under it: its clock went back) is *voided*: ENDED with outcome NONE, not judged, and
its seed is played again with the next episode id.

Example:
    >>> ref = RefereeCore(RefereeConfig(), clock=lambda: 0.0)
    >>> ref.request("1v0", 2, seed=5)
    (True, 'running 2 episodes of 1v0 from seed 5')
    >>> start = ref.next_episode(); start.episode_id, start.scenario
    (1, '1v0')
    >>> ref.started(start.episode_id).state == EpisodeState.RUNNING
    True
    >>> ref.on_world(WorldSnapshot(0.0, (1.0, 0.0, 0.07), (0.0, 0.0), ())) is None
    True
    >>> facts = PlaySnapshot((4.7, 0.0, 0.07), False, 0.4, 2.0, (4.3, 0.0, 0.07))
    >>> end = ref.on_world(WorldSnapshot(2.0, facts.ball, (0.0, 0.0), (), facts))
    >>> end.outcome, end.duration
    (<Outcome.GOAL: 1>, 2.0)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from qcbrl_core.domains.soccer.rules import FieldGeometry, Outcome, PlaySnapshot, judge, near_miss

#: Robot roles, as in Robot.msg / RobotState.msg.
ROLE_ATTACKER, ROLE_DEFENDER, ROLE_GOALKEEPER = 1, 2, 3
#: Sim seconds a world-state stamp may lie below the newest one seen before the referee takes it
#: for a new sim clock (a restarted sim bridge starts again near 0; one sim's clock never goes
#: back, it only repeats a stamp while it waits).
CLOCK_RESTART_S = 1.0
#: Largest episode id (EpisodeStatus.episode_id is a uint32).
MAX_EPISODE_ID = 2**32 - 1


class EndReason(IntEnum):
    """Why an episode ended (EpisodeStatus.end_reason, EpisodeStatus.END_*)."""

    NONE = 0  # not ended
    RULES = 1  # the HFO rules decided the outcome
    WATCHDOG = 2  # no sim-time progress: the watchdog ended it OUT_OF_TIME
    VOID = 3  # a restart interrupted it: outcome NONE, its seed played again


class EpisodeState(IntEnum):
    """Episode states, values as in EpisodeStatus.msg."""

    IDLE = 0
    RUNNING = 1
    ENDED = 2


@dataclass(frozen=True)
class RefereeConfig:
    """Referee parameters (qcbrl_referee/data/referee.yaml).

    Attributes:
        untouched_limit: Sim seconds without the attacker touching the ball -> OUT_OF_TIME.
        episode_limit: Sim seconds of an episode -> OUT_OF_TIME.
        near_miss_margin: Metres outside a post or short of the line that count as a near miss.
        shot_speed: Ball speed (m/s) leaving the attacker that counts as a shot, not a dribble.
        world_state_timeout: Wall-clock seconds without world state before the watchdog ends
            a running episode.
        reset_timeout: Wall-clock seconds to wait for ``sim/reset`` (all attempts) before the
            run is aborted.
        reset_resend: Wall-clock seconds to wait for the answer to one ``sim/reset`` request
            before it is sent again (a request to a sim that died, or whose service is not
            matched yet, is never answered).
        geometry: The field.
    """

    untouched_limit: float = 8.0
    episode_limit: float = 40.0
    near_miss_margin: float = 0.5
    shot_speed: float = 2.0
    world_state_timeout: float = 10.0
    reset_timeout: float = 120.0
    reset_resend: float = 10.0
    geometry: FieldGeometry = field(default_factory=FieldGeometry)

    def __post_init__(self) -> None:
        for name in (
            "untouched_limit",
            "episode_limit",
            "shot_speed",
            "world_state_timeout",
            "reset_timeout",
            "reset_resend",
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"RefereeConfig.{name} must be a number > 0, got {v!r}")
        m = self.near_miss_margin
        if not (isinstance(m, int | float) and math.isfinite(m) and m >= 0):
            raise ValueError(f"RefereeConfig.near_miss_margin must be a number >= 0, got {m!r}")


@dataclass(frozen=True)
class RobotSnapshot:
    """One robot of a world-state snapshot (field frame)."""

    name: str
    role: int
    x: float
    y: float
    controls_ball: bool


@dataclass(frozen=True)
class WorldSnapshot:
    """A world-state snapshot as plain data (sim time stamp in s, field frame, SI units).

    ``facts``: at the end of a control period of play (WorldState ``period_end``), the rules'
    facts the sim reported there, which the referee judges; None elsewhere.
    """

    stamp: float
    ball: tuple[float, float, float]
    ball_velocity: tuple[float, float]
    robots: tuple[RobotSnapshot, ...]
    facts: PlaySnapshot | None = None

    def problem(self) -> str | None:
        """Why this snapshot cannot be judged (non-finite values), or None."""
        values = [self.stamp, *self.ball, *self.ball_velocity]
        for r in self.robots:
            values += [r.x, r.y]
        f = self.facts
        if f is not None:
            values += f.numbers()
        if not all(math.isfinite(float(v)) for v in values):
            return "world state with a non-finite value (NaN or inf)"
        return None


@dataclass(frozen=True)
class EpisodeStart:
    """The next episode to reset the world for."""

    episode_id: int
    scenario: str
    seed: int
    index: int
    count: int


@dataclass(frozen=True)
class StatusData:
    """An EpisodeStatus as plain data."""

    episode_id: int
    state: EpisodeState
    outcome: Outcome = Outcome.NONE
    near_miss: bool = False
    decisions: int = 0
    duration: float = 0.0
    reason: str = ""
    end_reason: EndReason = EndReason.NONE


class EpisodeJudge:
    """Judges one episode: :func:`rules.judge` on the facts of each period-end snapshot; the
    near miss from the shots seen in all snapshots."""

    def __init__(self, config: RefereeConfig) -> None:
        self.config = config
        self.t0: float | None = None
        self.last_stamp: float | None = None
        self.episode_time: float | None = None  # the sim's, at the last period end judged
        self.touch_ball: tuple[float, float] | None = None
        self.shot_from: tuple[float, float] | None = None
        self.ball: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def elapsed(self) -> float:
        """Sim seconds of the episode: the sim's episode time at the last period end judged
        (before the first, the stamps' time since the episode's first snapshot)."""
        if self.episode_time is not None:
            return self.episode_time
        if self.t0 is None or self.last_stamp is None:
            return 0.0
        return self.last_stamp - self.t0

    def update(self, snap: WorldSnapshot) -> Outcome:
        """Judge ``snap``: its facts with :func:`rules.judge` (:attr:`Outcome.NONE` while play
        goes on, and for a snapshot without facts)."""
        if self.t0 is None:
            self.t0 = snap.stamp
        self.last_stamp = snap.stamp
        self.ball = tuple(float(v) for v in snap.ball)  # type: ignore[assignment]
        bx, by = self.ball[0], self.ball[1]
        attacker = any(r.controls_ball and r.role == ROLE_ATTACKER for r in snap.robots)
        if attacker:
            self.touch_ball = (bx, by)
        elif self.touch_ball is not None:
            vx, vy = snap.ball_velocity
            if math.hypot(vx, vy) >= self.config.shot_speed and vx > 0.0:
                # The ball left the attacker fast, towards the goal: a shot from the touch point.
                self.shot_from = self.touch_ball
                self.touch_ball = None
        facts = snap.facts
        if facts is None:
            return Outcome.NONE
        self.episode_time = facts.elapsed
        cfg = self.config
        return judge(facts, cfg.geometry, cfg.untouched_limit, cfg.episode_limit)

    def near_miss(self, outcome: Outcome) -> bool:
        """Whether the episode's last shot nearly scored (paper section 5.1.3)."""
        if self.shot_from is None:
            return False
        cfg = self.config
        return near_miss(
            self.shot_from,
            (self.ball[0], self.ball[1]),
            outcome,
            cfg.geometry,
            cfg.near_miss_margin,
        )


class SeedStream:
    """The episode seeds of a run, drawn lazily: ``seed`` first, then ``SeedSequence(seed)``.

    Seed ``i > 0`` is word ``i`` of ``np.random.SeedSequence(seed).generate_state(count)`` (the
    words do not depend on ``count``), so a run of 2**31 episodes costs nothing up front. Words
    are generated in blocks that double, so playing ``n`` episodes costs O(n) time and memory.

    >>> s = SeedStream(7)
    >>> [s[0], s[1]] == [7, int(np.random.SeedSequence(7).generate_state(2)[1])]
    True
    """

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)
        self._words = np.zeros(0, dtype=np.uint32)

    def __getitem__(self, index: int) -> int:
        if index < 0:
            raise IndexError(f"seed index {index} < 0")
        if index == 0:
            return self.seed
        if index >= len(self._words):
            size = max(64, 2 * len(self._words), index + 1)
            self._words = np.random.SeedSequence(self.seed).generate_state(size)
        return int(self._words[index])


@dataclass
class _Run:
    scenario: str
    count: int
    seeds: SeedStream
    done: int = 0


class RefereeCore:
    """Runs requested episodes one after another and judges each.

    Args:
        config: Referee parameters.
        clock: Wall-clock seconds (monotonic) for the watchdogs; injected for tests.
        first_episode_id: Id of the first episode (ids increase by one per episode).
    """

    def __init__(
        self,
        config: RefereeConfig,
        clock: Callable[[], float],
        first_episode_id: int = 1,
        scenarios: Collection[str] | None = None,
    ) -> None:
        self.config = config
        #: The scenarios a run may ask for (None: any; the node passes the simulator's).
        self.scenarios = tuple(scenarios) if scenarios is not None else None
        self.clock = clock
        self._next_id = first_episode_id
        self._run: _Run | None = None
        self.state = EpisodeState.IDLE
        self.resetting = False
        self.episode_id = 0
        self.decisions = 0
        self.judge: EpisodeJudge | None = None
        self._since = clock()
        self.results: list[StatusData] = []
        self.last_abort = ""
        self._end_stamp = -math.inf
        self._reset_stamp: float | None = None
        # Watchdog of a RUNNING episode (wall clock): when sim time last moved on, when the
        # last world state came, and the last decision point / action seen, to say what stopped.
        self._progress_at = self._world_at = self._since
        self.last_decision = 0
        self.last_action = 0
        self._newest_stamp = -math.inf
        self.voided: list[StatusData] = []

    @property
    def next_id(self) -> int:
        """The id the next episode will get."""
        return self._next_id

    @property
    def busy(self) -> bool:
        """A run of episodes is in progress."""
        return self._run is not None

    def request(self, scenario: str, count: int, seed: int) -> tuple[bool, str]:
        """Accept a run of ``count`` episodes of ``scenario`` (RunEpisodes.srv)."""
        if self._run is not None:
            left = self._run.count - self._run.done
            return False, f"busy: {left} episodes of {self._run.scenario} still to run"
        if not scenario or not scenario.strip():
            return False, "empty scenario name"
        if self.scenarios is not None and scenario.strip() not in self.scenarios:
            return False, (
                f"unknown scenario {scenario.strip()!r} (known: {', '.join(self.scenarios)})"
            )
        if count < 1:
            return False, f"episodes must be >= 1, got {count}"
        room = MAX_EPISODE_ID - self._next_id + 1
        if count > room:
            return False, (
                f"episodes must be <= {room}, got {count}: episode ids from {self._next_id} "
                f"would pass {MAX_EPISODE_ID} (EpisodeStatus.episode_id is a uint32)"
            )
        if not 0 <= seed <= MAX_EPISODE_ID:
            return False, f"seed must be in 0..{MAX_EPISODE_ID}, got {seed}"
        self._run = _Run(scenario.strip(), int(count), SeedStream(seed))
        return True, f"running {count} episodes of {scenario} from seed {seed}"

    def next_episode(self) -> EpisodeStart | None:
        """The next episode of the run (the world must be reset for it), or None when done."""
        run = self._run
        if run is None:
            return None
        if run.done >= run.count:
            self._run = None
            return None
        self.resetting = True
        self._reset_stamp = None
        self._since = self.clock()
        return EpisodeStart(self._next_id, run.scenario, run.seeds[run.done], run.done, run.count)

    def started(self, episode_id: int) -> StatusData:
        """The world was reset for ``episode_id``: it is RUNNING now."""
        self.resetting = False
        self.episode_id = episode_id
        self._next_id = episode_id + 1
        self.state = EpisodeState.RUNNING
        self.decisions = 0
        self.last_decision = self.last_action = 0
        self.judge = EpisodeJudge(self.config)
        if self._reset_stamp is not None:
            # The world state published by the reset is the episode's time 0.
            self.judge.t0 = self._reset_stamp
        self._since = self._progress_at = self._world_at = self.clock()
        return self.status()

    def abort(self, reason: str) -> None:
        """Give up the run (e.g. ``sim/reset`` failed); a running episode is not judged."""
        self._run = None
        self.resetting = False
        if self.state == EpisodeState.RUNNING:
            self.state = EpisodeState.IDLE
        self.judge = None
        self.last_abort = reason

    def status(
        self,
        outcome: Outcome = Outcome.NONE,
        reason: str = "",
        end_reason: EndReason = EndReason.NONE,
    ) -> StatusData:
        """The current episode's status."""
        j = self.judge
        return StatusData(
            self.episode_id,
            self.state,
            outcome,
            j.near_miss(outcome) if (j is not None and outcome != Outcome.NONE) else False,
            self.decisions,
            j.elapsed if j is not None else 0.0,
            reason,
            end_reason,
        )

    def on_decision(self, episode_id: int, decision_id: int | None = None) -> str | None:
        """Count a decision point; returns a warning for a decision of another episode.

        With ``decision_id``, a decision point sent again (the sim re-sends one whose action
        does not come) is not counted twice.
        """
        if self.state != EpisodeState.RUNNING or episode_id != self.episode_id:
            return f"decision point of episode {episode_id} while episode {self.episode_id} is " + (
                "running" if self.state == EpisodeState.RUNNING else "not running"
            )
        if decision_id is None:
            self.decisions += 1
        elif decision_id > self.last_decision:
            self.decisions += 1
            self.last_decision = int(decision_id)
        return None

    def on_action(self, episode_id: int, decision_id: int) -> None:
        """Note a ``reasoner/action`` (for the watchdog's account of what the loop waits for)."""
        if self.state == EpisodeState.RUNNING and episode_id == self.episode_id:
            self.last_action = max(self.last_action, int(decision_id))

    def on_sim_restart(self, snap: WorldSnapshot) -> tuple[StatusData | None, str | None]:
        """Notice a new sim clock (call before :meth:`on_world`); void a RUNNING episode.

        One sim's world-state stamps never go back (physics time restarts at each reset, its
        clock does not). A stamp more than :data:`CLOCK_RESTART_S` below the newest one seen is
        a sim bridge that was restarted: the referee forgets the old clock (else it would ignore
        every snapshot until the new clock passed the old one), and a RUNNING episode is voided,
        since the world it was judged in is gone.

        Returns:
            (the voided episode's ENDED status or None, a message for the log or None).
        """
        if snap.problem() is not None:
            return None, None
        newest, self._newest_stamp = self._newest_stamp, max(self._newest_stamp, snap.stamp)
        if snap.stamp >= newest - CLOCK_RESTART_S:
            return None, None
        self._newest_stamp = snap.stamp
        self._end_stamp = -math.inf
        said = (
            f"the sim's clock went back from {newest:.2f} s to {snap.stamp:.2f} s (a restarted sim)"
        )
        if self.state != EpisodeState.RUNNING:
            return None, f"{said}; its new clock is followed"
        return self.void(f"{said} during the episode")

    def void(self, why: str) -> tuple[StatusData, str]:
        """Void the RUNNING episode: ENDED with outcome NONE, not judged, its seed played again.

        Returns:
            (the ENDED status, a message for the log).
        """
        self.state = EpisodeState.ENDED
        reason = (
            f"void: {why}: episode {self.episode_id} is voided (not judged, nothing to learn); "
            "its seed is played again"
        )
        status = self.status(Outcome.NONE, reason, EndReason.VOID)
        self.voided.append(status)
        return status, reason

    def on_world(self, snap: WorldSnapshot) -> StatusData | None:
        """Judge a snapshot; the ENDED status when it ends the episode, else None."""
        if snap.problem() is not None:
            return None  # not finite
        self._newest_stamp = max(self._newest_stamp, snap.stamp)
        if snap.stamp <= self._end_stamp:
            return None  # from before the last episode's end
        if self.resetting:
            self._reset_stamp = snap.stamp
            return None
        if self.state != EpisodeState.RUNNING or self.judge is None:
            return None
        j = self.judge
        if j.last_stamp is not None and snap.stamp < j.last_stamp:
            return None
        self._since = self._world_at = self.clock()
        if j.last_stamp is None or snap.stamp > j.last_stamp:
            self._progress_at = self._world_at
        outcome = j.update(snap)
        if outcome == Outcome.NONE:
            return None
        return self._end(outcome, "", EndReason.RULES)

    def _end(self, outcome: Outcome, reason: str, end_reason: EndReason) -> StatusData:
        self.state = EpisodeState.ENDED
        if self.judge is not None and self.judge.last_stamp is not None:
            self._end_stamp = self.judge.last_stamp
        status = self.status(outcome, reason, end_reason)
        self.results.append(status)
        if self._run is not None:
            self._run.done += 1
        return status

    def check_watchdog(self) -> tuple[StatusData | None, str | None]:
        """End a RUNNING episode whose sim time stopped moving on; abort a hung reset.

        A RUNNING episode ends OUT_OF_TIME when no world state with a newer stamp came for
        ``world_state_timeout`` wall seconds: none at all, or only repeats of the last one (the
        sim re-sends a decision's world state while it waits for the action). The message says
        which, and what the loop was waiting for (decision points and actions seen).

        Returns:
            (ENDED status or None, a message for the log or None).
        """
        now = self.clock()
        stalled = now - self._progress_at
        if self.state == EpisodeState.RUNNING and stalled > self.config.world_state_timeout:
            reason = (
                f"watchdog: {self._stall_account(now)}: episode {self.episode_id} ends OUT_OF_TIME"
            )
            return self._end(Outcome.OUT_OF_TIME, reason, EndReason.WATCHDOG), reason
        quiet = now - self._since
        if self.resetting and quiet > self.config.reset_timeout:
            reason = f"sim/reset did not answer in {quiet:.1f} s; run aborted"
            self.abort(reason)
            return None, reason
        return None, None

    def _stall_account(self, now: float) -> str:
        """Which message stopped, for the watchdog's log line."""
        stalled, silent = now - self._progress_at, now - self._world_at
        limit = f"limit {self.config.world_state_timeout:g} s"
        j = self.judge
        at = "" if j is None or j.last_stamp is None else f", last at sim time {j.last_stamp:.2f} s"
        if silent >= stalled - 1e-9:
            what = f"no world state for {silent:.1f} s ({limit}{at})"
        else:
            what = (
                f"sim time stood still for {stalled:.1f} s ({limit}{at}; the same world state "
                f"repeated, the last {silent:.1f} s ago)"
            )
        d, a = self.last_decision, self.last_action
        if d > a:
            waiting = (
                f"; the sim was waiting for reasoner/action of decision {d} (sim/decision_point "
                f"seen, {'no action yet' if a == 0 else f'last action for decision {a}'})"
            )
        elif d == 0:
            waiting = "; no sim/decision_point seen yet in this episode"
        else:
            waiting = (
                f"; decision {d} was answered by reasoner/action, then the sim went quiet (did "
                "its own rules end the episode where the referee's did not? see its log)"
            )
        return what + waiting
