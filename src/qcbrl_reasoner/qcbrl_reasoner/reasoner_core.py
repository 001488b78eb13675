"""The reasoner's core: a qcbrl_core agent driven by decision points and episode ends (no rclpy).

Per decision point (contracts.md, "The closed loop", step 5) the state is validated, discretised
with the HFO experiments' Qualitative World Discretisation (QWD, Algorithm 2 line 7) into the
:func:`~qcbrl_core.domains.soccer.features.hfo_problem_space`, so that cases carry over between
the HFO experiments and the robot, and the agent acts; the previous action is rewarded with the
per-action reward of section 5.1.2 (-0.1). At the end of an episode the terminal reward (+100 for
a goal, -500 otherwise) is given, ``end_episode`` runs Revise and Retain (Algorithms 6 and 7) and
the case base is committed to its SQLite file in one transaction, so a killed and restarted
reasoner continues from the last finished episode. A commit that fails (a full disk) is not fatal:
the episode's result says why, the case base stays in memory with its changes pending, and the
commit is tried again at the next episode end (the file keeps the last committed episode). An
episode the referee voids (ENDED without an outcome) is dropped: nothing is learned from it.

Example:
    >>> r = Reasoner(ReasonerConfig(seed=1))
    >>> r.on_episode_running(7)
    >>> choice = r.decide(StateInput(7, 1, True, 2.0, 0.1, 0.5, 1.2, -0.3, True, True))
    >>> choice.decision_id, choice.source
    (1, 'problem_solver')
    >>> r.on_episode_ended(7, Outcome.GOAL).cases
    1
    >>> r.decide(StateInput(7, 2, True, float("nan"), 0, 0, 1, 0, True, True)).reason
    'bad SoccerState (episode 7, decision 2): goal_distance is nan, expected a finite number'
"""

from __future__ import annotations

import fcntl
import math
import os
import sqlite3
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from qcbrl_core.agents import Agent, AgentParams, EpisodeReport, Observation, make_agent
from qcbrl_core.cbr.case_base import CaseBase
from qcbrl_core.cbr.persistence import CaseBaseFileError, SqliteCaseStore, export_json
from qcbrl_core.config import Rewards
from qcbrl_core.domains.soccer.features import (
    NONE_DISTANCE,
    QualitativeDiscretiser,
    SoccerFeatures,
    hfo_problem_space,
    normalise,
)
from qcbrl_core.domains.soccer.rules import Outcome
from qcbrl_core.domains.soccer.state import StateInput
from qcbrl_core.qualitative import EopraConfig

#: Methods the reasoner node offers (issue 7); all are qcbrl_core agents.
METHODS = ("qcbrl", "qcbrl+", "qcbrwm", "qrl", "random-qcbrl", "random")
#: HFO high-level actions, as in HighLevelAction.msg.
DRIBBLE, SHOOT = 0, 1
N_ACTIONS = 2
#: Numeric features of the HFO observation (the paper's four).
NUMERIC_DIM = 4
_ANGLE_SLACK = 1e-3


class ReasonerStartError(RuntimeError):
    """The reasoner cannot start (unusable case-base file, bad configuration)."""


@dataclass(frozen=True)
class ReasonerConfig:
    """Everything the reasoner needs (the node fills it from qcbrl_reasoner/data/reasoner.yaml).

    Attributes:
        method: One of :data:`METHODS`.
        case_base_path: SQLite file of the case base; empty keeps it in memory only.
        seed: Seed of the agent's generator (mixed with the number of stored episodes).
        agent: Learning and CBR parameters (paper section 5.1.2).
        rewards: Terminal and per-action rewards (section 5.1.2).
        eopra: EOPRA discretisation (must match the case base's problem space).
        max_distance: Largest plausible distance in a state (m); larger values are rejected.
        unobservable_action: The action (0 DRIBBLE, 1 SHOOT) taken at a decision point whose
            state says the goal is not in view (``goal_visible`` false, goal features NaN):
            source ``"fallback"``, the agent is not asked, so no case and no learning come
            of it; DRIBBLE carries the ball on, so the next decision point sees the goal again.
    """

    method: str = "qcbrl"
    case_base_path: str = ""
    seed: int = 0
    agent: AgentParams = field(default_factory=AgentParams)
    rewards: Rewards = field(default_factory=Rewards)
    eopra: EopraConfig = field(default_factory=EopraConfig)
    max_distance: float = 20.0
    unobservable_action: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if not self.max_distance > 0:
            raise ValueError(f"max_distance must be > 0, got {self.max_distance!r}")
        if self.unobservable_action not in (0, 1):
            raise ValueError(
                f"unobservable_action must be 0 (DRIBBLE) or 1 (SHOOT), "
                f"got {self.unobservable_action!r}"
            )


@dataclass(frozen=True)
class ActionChoice:
    """The reasoner's answer to one decision point."""

    episode_id: int
    decision_id: int
    action: int
    source: str
    case_id: int | None = None
    #: The qualitative problem of the decision (one relation index per slot; () for fallback).
    problem: tuple[int, ...] = ()
    #: The retrieved case's problem, its Sim_Q to ``problem`` (eq. 8) and its trust value.
    case_problem: tuple[int, ...] = ()
    sim_q: float | None = None
    trust: float | None = None


@dataclass(frozen=True)
class Rejected:
    """An input the reasoner did not act on, and why (for the log).

    ``kind``: ``"invalid"`` (bad values), ``"other_episode"`` (not the RUNNING episode),
    ``"not_a_decision"``, ``"stale"``, ``"unknown_episode"``, ``"ended"``, ``"no_outcome"`` or
    ``"voided"`` (the referee voided the running episode: ENDED with outcome NONE).
    """

    reason: str
    kind: str = "invalid"


@dataclass
class ReasonerStats:
    """Counters since start plus the case-base size (CaseBaseStats.msg)."""

    cases: int = 0
    episodes: int = 0
    goals: int = 0
    retrieved: int = 0
    created: int = 0
    removed: int = 0


@dataclass
class _Episode:
    episode_id: int
    last_decision: int = 0
    decisions: int = 0
    from_cases: int = 0
    from_solver: int = 0
    from_random: int = 0
    from_fallback: int = 0


@dataclass(frozen=True)
class EpisodeResult:
    """What one finished episode did (one line of ``qcbrl system``)."""

    episode_id: int
    outcome: Outcome
    decisions: int
    from_cases: int
    from_solver: int
    from_random: int
    created: int
    removed: int
    cases: int
    from_fallback: int = 0
    #: Why the case base could not be committed after this episode ("" when it was): the file
    #: keeps the last committed episode; the changes stay pending for the next episode end.
    commit_error: str = ""
    #: Episodes committed late with this one (their commit had failed before).
    recommitted: int = 0


def goal_unobserved(state: StateInput) -> bool:
    """True when the state says the goal is not in view and carries no goal features.

    >>> nan = float("nan")
    >>> goal_unobserved(StateInput(1, 1, True, nan, nan, nan, 10.0, 0.0, False, False))
    True
    >>> goal_unobserved(StateInput(1, 1, True, nan, 0.1, 0.2, 10.0, 0.0, True, False))
    False
    """
    goal = (state.goal_distance, state.goal_angle, state.open_goal_angle)
    return not state.goal_visible and not all(math.isfinite(float(v)) for v in goal)


def validate_state(state: StateInput, max_distance: float = 20.0) -> str | None:
    """Why ``state`` cannot be acted on, or None when it is usable.

    The goal features must be finite and in range (distance in [0, max_distance], angle in
    [-pi, pi], open goal angle in [0, pi]); the opponent's only when ``opponent_visible``.

    >>> validate_state(StateInput(1, 1, True, 2.0, 4.0, 0.1, 1.0, 0.0, True, True))
    'goal_angle is 4, expected an angle in [-pi, pi]'
    """
    if state.episode_id < 0 or state.decision_id < 0:
        return f"negative ids (episode {state.episode_id}, decision {state.decision_id})"
    checks = [
        ("goal_distance", state.goal_distance, 0.0, max_distance, "a distance in [0, {hi:g}] m"),
        ("goal_angle", state.goal_angle, -math.pi, math.pi, "an angle in [-pi, pi]"),
        ("open_goal_angle", state.open_goal_angle, 0.0, math.pi, "an angle in [0, pi]"),
    ]
    if state.opponent_visible:
        checks += [
            (
                "opponent_distance",
                state.opponent_distance,
                0.0,
                max_distance,
                "a distance in [0, {hi:g}] m",
            ),
            ("opponent_angle", state.opponent_angle, -math.pi, math.pi, "an angle in [-pi, pi]"),
        ]
    for name, value, lo, hi, what in checks:
        v = float(value)
        if not math.isfinite(v):
            return f"{name} is {v}, expected a finite number"
        slack = _ANGLE_SLACK if "angle" in name else 0.0
        if not lo - slack <= v <= hi + slack:
            return f"{name} is {v:g}, expected {what.format(hi=hi)}"
    return None


def state_features(state: StateInput) -> SoccerFeatures:
    """The paper's four features of a (valid) state; no opponent seen reads as "farthest"."""
    opp = float(state.opponent_distance) if state.opponent_visible else NONE_DISTANCE
    return SoccerFeatures(
        goal_distance=float(state.goal_distance),
        goal_angle=max(-math.pi, min(math.pi, float(state.goal_angle))),
        open_goal_angle=max(0.0, min(math.pi, float(state.open_goal_angle))),
        opponent_distance=min(opp, NONE_DISTANCE),
        opponent_angle=float(state.opponent_angle) if state.opponent_visible else 0.0,
    )


class CaseBaseLock:
    """An exclusive advisory lock (``flock``) on ``<case base>.lock``, held while the file is used.

    The kernel drops it when the holder dies, so a killed reasoner never blocks its restart (a
    killed holder leaves the file behind; the next holder takes it over). A clean
    :meth:`release` removes the file while still holding the lock; :meth:`acquire` therefore
    checks, after locking, that the path still names the file it locked (else it locked a file
    just removed by the previous holder, and tries again on the new one).
    """

    def __init__(self, path: Path) -> None:
        self.path = path.with_name(path.name + ".lock")
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the lock or raise :class:`ReasonerStartError` naming the holder."""
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
                os.close(fd)
                raise ReasonerStartError(
                    f"case base {self.path.with_suffix('')} is in use by another process "
                    f"(pid {holder}, lock {self.path}); refusing to start"
                ) from None
            if _same_file(fd, self.path):
                break
            os.close(fd)  # the previous holder removed that file as we locked it
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd

    def release(self) -> None:
        """Remove the lock file and drop the lock (idempotent)."""
        if self._fd is not None:
            if _same_file(self._fd, self.path):
                self.path.unlink(missing_ok=True)
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``path`` names the open file ``fd`` (same device and inode)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    own = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (own.st_dev, own.st_ino)


class Reasoner:
    """A qcbrl_core agent behind the lockstep protocol, with its case base on disk.

    Args:
        config: The reasoner's configuration.

    Raises:
        ReasonerStartError: The case-base file is locked by another process, corrupt, foreign or
            of another schema or problem space (the file is left untouched).
    """

    def __init__(self, config: ReasonerConfig) -> None:
        self.config = config
        self.space = hfo_problem_space(config.eopra)
        self.qwd = QualitativeDiscretiser(config.eopra)
        self.stats = ReasonerStats()
        self._store: SqliteCaseStore | None = None
        self._lock: CaseBaseLock | None = None
        # sqlite3 connections belong to the thread that made them; node callbacks may run on any
        # executor thread, so every file operation runs on this one worker thread.
        self._io = ThreadPoolExecutor(max_workers=1, thread_name_prefix="case-base")
        self._running: _Episode | None = None
        self._ended: set[int] = set()
        # Reports of episodes whose commit failed, oldest first: committed before the next one.
        self._unsaved: list[EpisodeReport] = []
        case_base: CaseBase | None = None
        stored_episodes = 0
        cbr = config.method not in ("qrl", "random")
        if cbr and config.case_base_path:
            case_base, stored_episodes = self._open_store(Path(config.case_base_path))
        rng = np.random.default_rng([config.seed, stored_episodes])
        kw = {"case_base": case_base} if cbr else {}
        self.agent: Agent = make_agent(
            config.method, self.space, N_ACTIONS, config.agent, rng, NUMERIC_DIM, **kw
        )
        if cbr and hasattr(self.agent, "episode"):
            self.agent.episode = stored_episodes
        self.stored_episodes = stored_episodes
        self.stats.cases = self.case_base_size

    def _open_store(self, path: Path) -> tuple[CaseBase, int]:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ReasonerStartError(f"case base {path}: cannot create its folder: {exc}") from exc
        self._lock = CaseBaseLock(path)
        self._lock.acquire()
        try:
            self._store = self._io.submit(SqliteCaseStore.open, path, self.space).result()
            return self._io.submit(lambda s: (s.load(), len(s.episodes())), self._store).result()
        except CaseBaseFileError as exc:
            self.close()
            raise ReasonerStartError(f"unusable case base: {exc}; refusing to start") from exc

    # -- state --------------------------------------------------------------------------------
    @property
    def case_base(self) -> CaseBase | None:
        """The agent's case base (None for the non-CBR methods)."""
        return getattr(self.agent, "case_base", None)

    @property
    def case_base_size(self) -> int:
        """Cases in the case base now."""
        cb = self.case_base
        return 0 if cb is None else len(cb)

    def has_ended(self, episode_id: int) -> bool:
        """Whether this reasoner finished ``episode_id``."""
        return episode_id in self._ended

    @property
    def unsaved_episodes(self) -> int:
        """Finished episodes not in the file yet (their commit failed; retried at the next)."""
        return len(self._unsaved)

    @property
    def running_episode(self) -> int | None:
        """The episode the reasoner is playing, if any."""
        return None if self._running is None else self._running.episode_id

    # -- protocol -----------------------------------------------------------------------------
    def on_episode_running(self, episode_id: int) -> str | None:
        """The referee started ``episode_id``; returns a warning for the log, if any."""
        if self._running is not None and self._running.episode_id == episode_id:
            return None
        if episode_id in self._ended:
            return f"episode {episode_id} is RUNNING again after it ended; ignored"
        warning = None
        if self._running is not None and self._running.decisions:
            warning = (
                f"episode {self._running.episode_id} never ended (episode {episode_id} started): "
                f"its {self._running.decisions} decisions are dropped, nothing learned from them"
            )
        self._running = _Episode(episode_id)
        self.agent.begin_episode()
        return warning

    def decide(self, state: StateInput) -> ActionChoice | Rejected:
        """Act on one decision point (``decision_id > 0`` of the RUNNING episode)."""
        unobserved = goal_unobserved(state)
        problem = None if unobserved else validate_state(state, self.config.max_distance)
        if problem is not None:
            return Rejected(
                f"bad SoccerState (episode {state.episode_id}, "
                f"decision {state.decision_id}): {problem}"
            )
        ep = self._running
        if ep is None or state.episode_id != ep.episode_id:
            return Rejected(
                f"SoccerState of episode {state.episode_id}, but the running episode is "
                f"{'none' if ep is None else ep.episode_id}; no action",
                "other_episode",
            )
        if state.decision_id == 0:
            return Rejected(
                "SoccerState with decision_id 0 is not a decision point", "not_a_decision"
            )
        if state.decision_id <= ep.last_decision:
            return Rejected(
                f"stale decision id {state.decision_id} in episode {ep.episode_id} "
                f"(already answered {ep.last_decision}); no action",
                "stale",
            )
        if unobserved:
            # Not bad data: the goal is out of view. Act without asking the agent, so that no
            # case and no update is made from a state the agent cannot describe.
            ep.last_decision = state.decision_id
            ep.from_fallback += 1
            return ActionChoice(
                ep.episode_id, state.decision_id, self.config.unobservable_action, "fallback"
            )
        feats = state_features(state)
        obs = Observation(self.qwd(feats), normalise(feats))
        if ep.decisions:
            self.agent.observe(self.config.rewards.step, obs, False)
        decision = self.agent.act(obs)
        ep.last_decision = state.decision_id
        ep.decisions += 1
        if decision.source == "case":
            ep.from_cases += 1
            self.stats.retrieved += 1
        elif decision.source == "problem_solver":
            ep.from_solver += 1
        else:
            ep.from_random += 1
        case = None
        if decision.case_id is not None and self.case_base is not None:
            case = self.case_base.get(decision.case_id)
        problem = tuple(int(x) for x in obs.qualitative)
        return ActionChoice(
            ep.episode_id,
            state.decision_id,
            int(decision.action),
            decision.source,
            decision.case_id,
            problem,
            tuple(case.problem) if case is not None else (),
            self.case_base.space.sim_q(problem, case.problem) if case is not None else None,
            case.trust.value if case is not None else None,
        )

    def on_episode_ended(self, episode_id: int, outcome: Outcome | int) -> EpisodeResult | Rejected:
        """The referee ended ``episode_id``: terminal reward, Revise, Retain, commit."""
        ep = self._running
        if ep is None or ep.episode_id != episode_id:
            if episode_id in self._ended:
                return Rejected(f"episode {episode_id} already ended; ignored", "ended")
            return Rejected(
                f"episode status ENDED for unknown episode {episode_id} (running: "
                f"{'none' if ep is None else ep.episode_id}); nothing learned",
                "unknown_episode",
            )
        try:
            outcome = Outcome(int(outcome))
        except ValueError:
            return Rejected(
                f"episode {episode_id} ended with unknown outcome {outcome!r}", "no_outcome"
            )
        if outcome == Outcome.NONE:
            # The referee voided the episode (a fault interrupted it): nothing to learn from it.
            self._running = None
            self._ended.add(episode_id)
            return Rejected(
                f"episode {episode_id} voided by the referee (ENDED without an outcome): its "
                f"{ep.decisions} decisions are dropped, nothing learned",
                "voided",
            )
        success = outcome == Outcome.GOAL
        r = self.config.rewards
        if ep.decisions:
            self.agent.observe(r.step + (r.success if success else r.failure), None, True)
        report = self.agent.end_episode(success)
        late = len(self._unsaved)
        commit_error = self._commit(report)
        self._running = None
        self._ended.add(episode_id)
        s = self.stats
        s.episodes += 1
        s.goals += int(success)
        s.created += report.created
        s.removed += report.removed
        s.cases = self.case_base_size
        return EpisodeResult(
            episode_id,
            outcome,
            ep.decisions,
            ep.from_cases,
            ep.from_solver,
            ep.from_random,
            report.created,
            report.removed,
            s.cases,
            ep.from_fallback,
            commit_error,
            0 if commit_error else late,
        )

    def _commit(self, report: EpisodeReport | None) -> str:
        """Commit the unsaved episodes, then ``report``; returns "" or why it failed.

        Each episode is one transaction; the first carries every pending case change. On a
        failure the reports not committed stay in :attr:`_unsaved` (in order) and the case
        changes stay pending in the case base (``SqliteCaseStore.commit_episode``).
        """
        cb = self.case_base
        if report is not None:
            self._unsaved.append(report)
        if self._store is None or cb is None:
            self._unsaved.clear()
            return ""
        # Commits and their bookkeeping both run on the file's thread: a KeyboardInterrupt in
        # the caller's wait (SIGINT) cannot leave a committed report in the list (which close()
        # would then commit a second time).
        return self._io.submit(self._commit_unsaved, self._store, cb).result()

    def _commit_unsaved(self, store: SqliteCaseStore, cb: CaseBase) -> str:
        while self._unsaved:
            try:
                store.commit_episode(self._unsaved[0], cb)
            except CaseBaseFileError as exc:
                return str(exc)
            self._unsaved.pop(0)
        return ""

    def retry_commit(self) -> str:
        """Commit the episodes whose commit failed; returns "" or why it failed again."""
        return self._commit(None) if self._unsaved else ""

    def save(self, json_path: str | Path | None = None) -> str:
        """Checkpoint the SQLite file and export the case base as JSON; returns what was done.

        Everything is committed at every episode end already; this also writes a readable JSON
        copy (``<case base>.json`` unless ``json_path`` is given), replacing an older one.
        """
        cb = self.case_base
        if cb is None:
            return f"method {self.config.method} keeps no case base; nothing to save"
        failed = self.retry_commit()
        if failed:
            raise OSError(f"case base not saved: {failed}")
        if self._store is None:
            if json_path is None:
                return f"{len(cb)} cases in memory (no case_base_path); nothing written"
            target = Path(json_path)
        else:
            conn = sqlite3.connect(str(self._store.path))
            try:
                conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            finally:
                conn.close()
            target = Path(json_path) if json_path else self._store.path.with_suffix(".json")
        tmp = target.with_name(target.name + ".tmp")
        tmp.unlink(missing_ok=True)
        self._io.submit(export_json, cb, tmp).result()
        os.replace(tmp, target)
        where = f"{self._store.path} and " if self._store is not None else ""
        return f"{len(cb)} cases saved to {where}{target}"

    def close(self) -> str:
        """Commit what is unsaved (if it can), close the case-base file and drop its lock.

        Returns:
            "" or, when episodes could not be committed (a disk still full), what was lost.
        """
        lost = ""
        if self._store is not None and self._unsaved:
            failed = self.retry_commit()
            if failed:
                lost = (
                    f"{len(self._unsaved)} finished episodes were never committed ({failed}); "
                    "the file keeps the last committed episode"
                )
        if self._store is not None:
            self._io.submit(self._store.close).result()
            self._store = None
        if self._lock is not None:
            self._lock.release()
            self._lock = None
        self._io.shutdown(wait=True)
        return lost
