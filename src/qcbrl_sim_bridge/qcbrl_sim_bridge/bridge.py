"""The sim bridge's core: lockstep / realtime stepping of the HFO world, decision ids, action
validation and a monotonic simulation clock. Pure: no rclpy (the node is a thin shell over it).

The world is :class:`qcbrl_sim.hfo_env.HfoEnv`, so episodes, behaviours and rules are the
ones of the experiments. The bridge is the environment's period observer
(:class:`qcbrl_sim.hfo_env.PeriodObserver`): it simulates each control period's physics steps,
split where a world state or camera frame is due on its sim-time grid, publishes (through a
:class:`BridgeSink`) the clock, those world states and frames, and at every period end of play a
world state with the rules' facts of that period (the referee judges exactly these, with the
same function, docs/design/contracts.md "One judge"); it paces real time and interrupts the
episode when asked (the environment then returns ``truncated`` with ``info["interrupted"]``).
The lockstep protocol is the one of docs/design/contracts.md ("The closed loop between the nodes"):

1. :meth:`SimBridge.request_reset` puts the world into the start layout of (scenario, seed) and
   publishes it; nothing is simulated yet.
2. :meth:`SimBridge.set_episode` with ``running=True`` (the referee's RUNNING status) starts the
   episode: the attacker walks to the ball by itself.
3. When the attacker controls the ball the bridge renders a frame and emits a decision point with
   the same stamp, the episode id and the next decision id (1, 2, ...).
4. ``lockstep``: simulation stops until :meth:`SimBridge.submit_action` brings the action with that
   episode and decision id. A lost message must not stall the loop (the camera is best effort;
   a reader may match late), so after ``decision_resend_s`` wall seconds without the action the
   decision point is published again with its camera frame and world state (same stamp, same
   ids), up to ``decision_resends`` times; when the last re-send times out too, an error is
   logged and **the decision counts as DRIBBLE** (``stats.missed_decisions``).
   ``realtime``: the bridge waits at most one control period of wall time (the time that period
   takes at the real-time factor); **a missing action counts as DRIBBLE** (the attacker keeps
   carrying the ball towards the goal, the cautious choice) and is counted in
   ``stats.missed_decisions``; its late answer is then stale. An action repeated for the
   decision answered last (an answer to a re-sent decision point) is a ``duplicate``, not an
   error.
5. When the HFO rules end the episode (the environment's own judgement of the facts it
   published) the world stays frozen until the next reset; the referee, judging the same facts,
   publishes the outcome. A referee's ENDED (or a new reset) stops a running episode at the
   next control period's end.

Bad input never stops the simulation: actions with an unknown code, for another episode or a
stale decision id are rejected with a :class:`Verdict` naming what was wrong; a reset with an
unknown scenario fails with a message; a NaN in the simulated state ends the episode (reported).
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import enum  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Mapping  # noqa: E402
from dataclasses import dataclass, field, fields  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Protocol  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from qcbrl_core.config import data_file  # noqa: E402
from qcbrl_core.domains.soccer.params import load_hfo_params  # noqa: E402
from qcbrl_core.domains.soccer.rules import PlaySnapshot  # noqa: E402
from qcbrl_ros.params import Param, ParamError, Schema, load_params_file  # noqa: E402
from qcbrl_sim import behaviours  # noqa: E402
from qcbrl_sim.camera import CameraIntrinsics, CameraSettings  # noqa: E402
from qcbrl_sim.scenarios import SCENARIOS  # noqa: E402
from qcbrl_sim.world import Role  # noqa: E402

MODES = ("lockstep", "realtime")
FIDELITIES = ("humanoid", "fast")
ACTIONS = {behaviours.DRIBBLE: "DRIBBLE", behaviours.SHOOT: "SHOOT"}
#: What a missing action counts as in realtime mode (see the module docstring).
REALTIME_DEFAULT_ACTION = behaviours.DRIBBLE
#: What a decision counts as in lockstep mode once its last re-send went unanswered.
LOCKSTEP_DEFAULT_ACTION = behaviours.DRIBBLE
UINT32_MAX = 2**32 - 1
DEFAULT_CONFIG_FILE = data_file("qcbrl_sim_bridge", "sim_bridge.yaml")


NODE_NAME = "sim_bridge_node"
#: The node's name before it was named after its executable: parameter files keyed with it
#: still apply (read by :meth:`BridgeConfig.from_yaml`; ``qcbrl system`` maps it).
LEGACY_NODE_NAME = "sim_bridge"


def _param(default: Any, description: str, *, low=None, high=None, choices=()) -> Any:
    """A BridgeConfig field that is also a parameter of the schema (:data:`SCHEMA`)."""
    return field(default=default, metadata={"param": (description, low, high, tuple(choices))})


@dataclass(frozen=True)
class BridgeConfig:
    """The sim bridge's parameters (ROS parameters of the same names,
    qcbrl_sim_bridge/data/sim_bridge.yaml)."""

    mode: str = _param(
        "lockstep",
        "lockstep: wait at each decision point for the matching action (deterministic); "
        "realtime: never wait longer than one control period, a missing action counts as DRIBBLE",
        choices=MODES,
    )
    fidelity: str = _param(
        "humanoid",
        "world fidelity: humanoid (OP3 robots, head camera) or fast (planar players)",
        choices=FIDELITIES,
    )
    scenario: str = _param(
        "1v2",
        "scenario of the world built at start-up (sim/reset changes it)",
        choices=tuple(SCENARIOS),
    )
    seed: int = _param(0, "seed of the start-up world's layout", low=0, high=UINT32_MAX)
    real_time_factor: float = _param(
        1.0, "realtime mode: simulated seconds per wall-clock second", low=0.01, high=100.0
    )
    camera_rate_hz: float = _param(
        10.0,
        "camera frames per simulated second (0: only at decision points, which always get one)",
        low=0.0,
        high=60.0,
    )
    world_state_rate_hz: float = _param(
        20.0,
        "sim/world_state messages per simulated second on their grid (plus one at every "
        "control-period end of play, with the rules' facts the referee judges)",
        low=0.1,
        high=200.0,
    )
    camera_width: int = _param(
        426,
        "camera image width, pixels (426 x 240: the OP3's Logitech C920 at 16:9, 70 deg wide)",
        low=16,
        high=1280,
    )
    camera_height: int = _param(240, "camera image height, pixels", low=16, high=960)
    camera_enabled: bool = _param(True, "render and publish the attacker's camera")
    hfo_params_file: str = _param(
        "",
        "HFO parameters YAML (empty: qcbrl_sim/data/hfo.yaml, package data of qcbrl_sim)",
    )
    reset_timeout_s: float = _param(
        120.0, "sim/reset: wall seconds to wait for the simulation thread", low=1.0, high=600.0
    )
    decision_resend_s: float = _param(
        1.0,
        "lockstep: wall seconds without the action before the decision point, its camera frame "
        "and world state are published again",
        low=0.05,
        high=600.0,
    )
    decision_resends: int = _param(
        3,
        "lockstep: re-sends of an unanswered decision point; when the last one times out too, "
        "the decision counts as DRIBBLE (logged as an error)",
        low=0,
        high=1000,
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, check_value(f.name, getattr(self, f.name)))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> BridgeConfig:
        """A config from a mapping of parameter names (unknown names are a ParamError)."""
        return cls(**SCHEMA.check_all(values))

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> BridgeConfig:
        """Load a ROS parameters file (``sim_bridge_node``, ``/**`` or the legacy ``sim_bridge``
        section).

        Raises:
            ValueError: a ParamsFileError or ParamError naming the file and the parameter.
        """
        path = Path(path) if path is not None else DEFAULT_CONFIG_FILE
        values = load_params_file(path, LEGACY_NODE_NAME)
        values.update(load_params_file(path, NODE_NAME))
        try:
            return cls.from_mapping(values)
        except ParamError as exc:
            raise ParamError(exc.name, f"{exc.problem} (in {path})") from None

    @property
    def camera_settings(self) -> CameraSettings:
        """Image size and (fast) visual switches of the camera."""
        return CameraSettings(width=self.camera_width, height=self.camera_height)


#: The sim bridge's parameters, one per BridgeConfig field (descriptions, ranges, choices).
SCHEMA = Schema(
    NODE_NAME,
    (Param(f.name, f.default, *f.metadata["param"]) for f in fields(BridgeConfig)),
)


def check_value(name: str, value: Any) -> Any:
    """``value`` checked against the BridgeConfig field ``name`` (an int for a float converted).

    >>> check_value("real_time_factor", 2)
    2.0
    >>> check_value("mode", "fastest")
    Traceback (most recent call last):
    ...
    qcbrl_ros.params.ParamError: parameter 'mode': must be one of lockstep, realtime, got 'fastest'
    """
    return SCHEMA.check(name, value)


# -- plain data the sink receives -----------------------------------------------------------------
@dataclass(frozen=True)
class RobotSnapshot:
    """Ground truth of one robot: pose as position + quaternion (w, x, y, z), field frame."""

    name: str
    role: int
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    fallen: bool
    controls_ball: bool


@dataclass(frozen=True)
class WorldSnapshot:
    """Ground truth of the world at ``stamp`` (bridge clock, s).

    ``facts``: at a control-period end of play, the rules' facts there (what the sim's own
    ``rules.judge`` decides on; WorldState ``period_end`` and the fields after it), else None.
    """

    stamp: float
    ball_position: tuple[float, float, float]
    ball_orientation: tuple[float, float, float, float]
    ball_velocity: tuple[float, float, float]
    ball_angular_velocity: tuple[float, float, float]
    robots: tuple[RobotSnapshot, ...]
    facts: PlaySnapshot | None = None

    def is_finite(self) -> bool:
        """False if any number in the snapshot is NaN or infinite."""
        nums = [
            *self.ball_position,
            *self.ball_orientation,
            *self.ball_velocity,
            *self.ball_angular_velocity,
        ]
        for r in self.robots:
            nums += [*r.position, *r.orientation]
        f = self.facts
        if f is not None:
            nums += f.numbers()
        return bool(np.all(np.isfinite(nums)))


@dataclass(frozen=True)
class DecisionPointInfo:
    """A decision point: its stamp (= the stamp of the frame taken there) and ids."""

    stamp: float
    episode_id: int
    decision_id: int


@dataclass(frozen=True)
class Verdict:
    """What became of a submitted action: ``kind`` is ``accepted`` or a rejection reason key
    (``unknown_action``, ``no_decision``, ``wrong_episode``, ``stale_decision``,
    ``already_answered``, ``duplicate``: the same action again for the decision answered last,
    as after a re-sent decision point; harmless)."""

    accepted: bool
    kind: str
    message: str


@dataclass
class BridgeStats:
    """Counters of the bridge (read by the node and tests)."""

    episodes_started: int = 0
    episodes_ended: int = 0
    decisions: int = 0
    actions_accepted: int = 0
    actions_rejected: int = 0
    missed_decisions: int = 0
    resent_decisions: int = 0
    resets: int = 0
    periods: int = 0


class BridgeSink(Protocol):
    """Where the bridge's outputs go (the node publishes them; tests record them).

    Called from the simulation thread only.
    """

    def on_clock(self, stamp: float) -> None:
        """The simulation clock advanced to ``stamp`` (also re-sent while idle)."""

    def on_world_state(self, snapshot: WorldSnapshot) -> None:
        """A ground-truth snapshot."""

    def on_camera_frame(
        self, stamp: float, image: np.ndarray, intrinsics: CameraIntrinsics
    ) -> None:
        """A camera frame (RGB uint8) taken at ``stamp``."""

    # Optional: ``on_camera_pose(stamp, pose)`` (an ``attacker_camera.CameraPose``: the camera's
    # optical frame in the attacker's base frame) is called just before ``on_camera_frame`` with
    # the same stamp by sinks that define it (the node publishes ``camera/pose``).

    def on_decision_point(self, point: DecisionPointInfo) -> None:
        """The attacker controls the ball: an action with these ids is due."""

    def on_episode_end(self, episode_id: int, outcome: str, info: dict[str, Any]) -> None:
        """The HFO rules ended the episode (``outcome`` as in ``Outcome`` names)."""

    def on_log(self, level: str, key: str, message: str) -> None:
        """A log line (``level`` in debug/info/warn/error; ``key`` groups repetitive ones)."""


class Phase(enum.Enum):
    """Where the bridge's episode stands."""

    NO_WORLD = "no world"
    READY = "ready (reset done, waiting for RUNNING)"
    SIMULATING = "simulating"
    DECIDING = "waiting for an action"
    ENDED = "ended (waiting for a reset)"


class SimClock:
    """Monotonic bridge time over episodes whose physics time restarts at 0 on every reset.

    When the physics time goes back (a reset), the clock goes on from where it was, one last
    physics increment later, so that /clock never runs backwards.

    >>> c = SimClock()
    >>> c.stamp(0.4), c.stamp(0.5)
    (0.4, 0.5)
    >>> c.stamp(0.0), c.stamp(0.2)
    (0.6, 0.8)
    """

    def __init__(self) -> None:
        self._offset = 0.0
        self._last_world = 0.0
        self._last_dt = 0.0
        self.now = 0.0

    def stamp(self, world_time: float) -> float:
        """Bridge time of the physics time ``world_time`` (also stored in ``now``)."""
        if world_time < self._last_world:
            self._offset = self.now + self._last_dt - world_time
        elif world_time > self._last_world:
            self._last_dt = world_time - self._last_world
        self._last_world = world_time
        self.now = round(self._offset + world_time, 9)
        return self.now


def validate_action_code(action: Any) -> int:
    """The action code as an int, or ValueError naming what was wrong.

    >>> validate_action_code(1)
    1
    >>> validate_action_code(float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: action must be an integer code, got nan
    """
    if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
        raise ValueError(f"action must be an integer code, got {action!r}")
    if int(action) not in ACTIONS:
        known = ", ".join(f"{k} ({v})" for k, v in ACTIONS.items())
        raise ValueError(f"unknown action code {int(action)} (known: {known})")
    return int(action)


class _DivergedError(Exception):
    """A world state to publish outside the environment's play holds a NaN or infinity."""


@dataclass(frozen=True)
class _Observer:
    """The bridge's :class:`qcbrl_sim.hfo_env.PeriodObserver` (``HfoEnv.observer``)."""

    advance: Callable[[int], None]
    period_end: Callable[[PlaySnapshot], bool]


EnvFactory = Callable[[str, BridgeConfig], Any]


def make_hfo_env(scenario: str, config: BridgeConfig) -> Any:
    """The HFO environment of ``scenario`` at the config's fidelity; with the camera enabled its
    world is the visual one (field lines and a light), so frames look like a soccer field."""
    from qcbrl_sim.hfo_env import HfoEnv, default_params

    params = load_hfo_params(config.hfo_params_file) if config.hfo_params_file else default_params()
    return HfoEnv(scenario, params=params, fidelity=config.fidelity, visual=config.camera_enabled)


@dataclass
class _Control:
    """Requests from other threads, guarded by ``SimBridge._cond``."""

    reset: tuple[str, int] | None = None
    reset_done: threading.Event | None = None
    reset_result: tuple[bool, str] = (False, "")
    episode_id: int = 0
    running: bool = False
    action: int | None = None
    stopping: bool = False


class SimBridge:
    """Runs the HFO world in its own thread, in lockstep or real time (see the module docstring).

    Args:
        config: the bridge's parameters.
        sink: receives clock, world states, frames, decision points, episode ends and log lines.
        env_factory: ``(scenario, config) -> HfoEnv``-like object (injected by tests).
        wall_clock: monotonic wall time, s.
        sleep: wall-clock sleep, s.
        camera_factory: ``(world, CameraSettings) -> AttackerCamera`` (default: the fidelity's).
    """

    IDLE_CLOCK_PERIOD = 0.1  # wall s between /clock re-sends while nothing is simulated

    def __init__(
        self,
        config: BridgeConfig,
        sink: BridgeSink,
        env_factory: EnvFactory = make_hfo_env,
        wall_clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        camera_factory: Callable[[Any, CameraSettings], Any] | None = None,
    ) -> None:
        self.config = config
        self.sink = sink
        self.stats = BridgeStats()
        self.lock = threading.RLock()  # guards the env's MjData (held by the simulation thread)
        self._cond = threading.Condition()
        self._ctl = _Control()
        self._env_factory = env_factory
        self._camera_factory = camera_factory
        self._wall = wall_clock
        self._sleep = sleep
        self.clock = SimClock()
        self.phase = Phase.NO_WORLD
        self.env: Any = None
        self.scenario = ""
        self.seed = 0
        self._camera: Any = None
        self._pending: DecisionPointInfo | None = None
        self._episode_id = 0
        self._episode_seed = 0
        self._started_ids: set[int] = set()
        self._decision_id = 0
        self._next_world_state = 0.0
        self._next_frame = 0.0
        self._pace: tuple[float, float] | None = None  # (wall, sim) anchor of realtime pacing
        self._deadline = 0.0  # realtime: wall time by which the pending action must arrive
        self._resend_at = 0.0  # lockstep: wall time of the pending decision's next re-send
        self._resends = 0  # re-sends of the pending decision so far
        self._answered: tuple[int, int, int] | None = None  # (episode, decision, action) last
        self._last_frame: tuple[float, np.ndarray, CameraIntrinsics, Any] | None = None
        self._in_play = False  # inside env.step: period ends are judged (period_end)
        self._stop: str | None = None  # why the observer interrupted the episode, if it did
        self._quantum = 1  # the world's step_quantum
        self._nominal_dt = 0.0  # simulated s of one step of the world (measured)
        self._last_state_stamp = -math.inf  # of the last world state published
        self._thread: threading.Thread | None = None

    # -- API for other threads ------------------------------------------------------------------
    def start(self) -> None:
        """Start the simulation thread and build the start-up world (config scenario and seed)."""
        if self._thread is not None:
            raise RuntimeError("SimBridge already started")
        with self._cond:
            self._ctl.reset = (self.config.scenario, self.config.seed)
            self._ctl.reset_done = None
        self._thread = threading.Thread(target=self._run, name="sim_bridge_sim", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the simulation thread (the running episode stops at the next control period)."""
        with self._cond:
            self._ctl.stopping = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    def request_reset(
        self, scenario: str, seed: int, timeout: float | None = None
    ) -> tuple[bool, str]:
        """Reset the world to the start of ``scenario`` with ``seed``; (success, message).

        Blocks until the simulation thread has done it (or ``timeout``, default the config's).
        """
        if scenario not in SCENARIOS:
            return False, f"unknown scenario {scenario!r} (known: {', '.join(SCENARIOS)})"
        if (
            isinstance(seed, bool)
            or not isinstance(seed, (int, np.integer))
            or not (0 <= int(seed) <= UINT32_MAX)
        ):
            return False, f"seed must be an integer in [0, {UINT32_MAX}], got {seed!r}"
        if self._thread is None or not self._thread.is_alive():
            return False, "the simulation thread is not running"
        if threading.current_thread() is self._thread:
            return False, "request_reset called from the simulation thread (a sink callback)"
        done = threading.Event()
        with self._cond:
            if self._ctl.stopping:
                return False, "the sim bridge is shutting down"
            self._ctl.reset = (scenario, int(seed))
            self._ctl.reset_done = done
            self._cond.notify_all()
        wait = self.config.reset_timeout_s if timeout is None else timeout
        if not done.wait(wait):
            return False, f"reset not done within {wait:.0f} s"
        with self._cond:
            return self._ctl.reset_result

    def set_episode(self, episode_id: int, running: bool) -> None:
        """The referee's episode status: ``running`` True for RUNNING, False for IDLE/ENDED."""
        with self._cond:
            self._ctl.episode_id = int(episode_id)
            self._ctl.running = bool(running)
            self._cond.notify_all()

    def submit_action(self, episode_id: int, decision_id: int, action: Any) -> Verdict:
        """Offer the action for a decision point; accepted only for the pending one."""
        try:
            code = validate_action_code(action)
        except ValueError as exc:
            return self._reject("unknown_action", f"{exc}; action ignored")
        with self._cond:
            last = self._answered
            if last is not None and (episode_id, decision_id) == last[:2]:
                if code == last[2]:
                    return self._reject(
                        "duplicate",
                        f"{ACTIONS[code]} for decision {decision_id} of episode {episode_id} "
                        "again (already applied); ignored",
                    )
                return self._reject(
                    "already_answered",
                    f"second, different action for decision {decision_id} of episode "
                    f"{episode_id} ignored",
                )
            pending = self._pending
            if pending is None:
                return self._reject(
                    "no_decision",
                    f"action for episode {episode_id} decision {decision_id} ignored: no decision "
                    f"pending ({self.phase.value})",
                )
            if episode_id != pending.episode_id:
                return self._reject(
                    "wrong_episode",
                    f"action for episode {episode_id} ignored: the current episode is "
                    f"{pending.episode_id}",
                )
            if decision_id != pending.decision_id:
                return self._reject(
                    "stale_decision",
                    f"action for decision {decision_id} of episode {episode_id} ignored: the "
                    f"pending decision is {pending.decision_id}",
                )
            if self._ctl.action is not None:
                return self._reject(
                    "already_answered",
                    f"second action for decision {decision_id} of episode {episode_id} ignored",
                )
            self._ctl.action = code
            self._answered = (episode_id, decision_id, code)
            self.stats.actions_accepted += 1
            self._cond.notify_all()
        return Verdict(True, "accepted", f"{ACTIONS[code]} for decision {decision_id}")

    def snapshot(self) -> WorldSnapshot | None:
        """The current world state (None before the first world is built)."""
        with self.lock:
            return None if self.env is None else self._snapshot()

    @property
    def pending_decision(self) -> DecisionPointInfo | None:
        """The decision point waiting for its action, if any."""
        with self._cond:
            return self._pending

    def _reject(self, kind: str, message: str) -> Verdict:
        self.stats.actions_rejected += 1
        return Verdict(False, kind, message)

    # -- the simulation thread ------------------------------------------------------------------
    def _run(self) -> None:
        try:
            while True:
                job = self._wait_for_job()
                if job == "stop":
                    return
                try:
                    with self.lock:
                        self._do(job)
                except _DivergedError:
                    self._diverged()
                except Exception as exc:  # a bug must not stop the simulation thread
                    self._log(
                        "error",
                        "sim_failed",
                        f"{job} failed in episode {self._episode_id}: {type(exc).__name__}: "
                        f"{exc}; episode abandoned, waiting for sim/reset",
                    )
                    self._end_phase(Phase.ENDED if self.env is not None else Phase.NO_WORLD)
        finally:
            with self.lock:
                if self._camera is not None:
                    self._camera.close()
                    self._camera = None

    def _wait_for_job(self) -> str:
        """Block until there is something to do; re-send the clock while idle."""
        while True:
            with self._cond:
                job = self._next_job()
                if job is None:
                    timeout = self.IDLE_CLOCK_PERIOD
                    if self.phase == Phase.DECIDING:
                        due = self._deadline if self.config.mode == "realtime" else self._resend_at
                        timeout = max(0.0, min(timeout, due - self._wall()))
                    self._cond.wait(timeout)
                    job = self._next_job()
            if job is not None:
                return job
            self.sink.on_clock(self.clock.now)

    def _next_job(self) -> str | None:
        """The next thing to do (called with ``_cond`` held)."""
        ctl = self._ctl
        if ctl.stopping:
            return "stop"
        if ctl.reset is not None:
            return "reset"
        if ctl.running and ctl.episode_id not in self._started_ids and self.phase != Phase.NO_WORLD:
            return "begin"
        if self.phase == Phase.DECIDING:
            if ctl.action is not None:
                return "act"
            if self.config.mode == "realtime" and self._wall() >= self._deadline:
                return "default_action"
            if not ctl.running or ctl.episode_id != self._episode_id:
                return "abandon"
            if self.config.mode == "lockstep" and self._wall() >= self._resend_at:
                return "resend" if self._resends < self.config.decision_resends else "give_up"
        return None

    def _do(self, job: str) -> None:
        if job == "reset":
            self._do_reset()
        elif job == "begin":
            self._begin_episode()
        elif job == "act":
            with self._cond:
                action, self._ctl.action = self._ctl.action, None
            self._act(action)
        elif job == "default_action":
            self.stats.missed_decisions += 1
            self._log(
                "warn",
                "missed_decision",
                f"realtime: no action for decision {self._decision_id} of episode "
                f"{self._episode_id} within one control period; it counts as "
                f"{ACTIONS[REALTIME_DEFAULT_ACTION]}",
            )
            self._act(REALTIME_DEFAULT_ACTION)
        elif job == "resend":
            self._resend_decision()
        elif job == "give_up":
            self.stats.missed_decisions += 1
            waited = self.config.decision_resend_s * (self._resends + 1)
            self._log(
                "error",
                "lockstep_default",
                f"lockstep: no action for decision {self._decision_id} of episode "
                f"{self._episode_id} after {self._resends} re-sends ({waited:.1f} s wall); it "
                f"counts as {ACTIONS[LOCKSTEP_DEFAULT_ACTION]}",
            )
            self._act(LOCKSTEP_DEFAULT_ACTION)
        elif job == "abandon":
            self._log("info", "abandon", f"episode {self._episode_id} is no longer running")
            self._end_phase(Phase.ENDED)

    def _do_reset(self) -> None:
        with self._cond:
            scenario, seed = self._ctl.reset  # type: ignore[misc]
            done, self._ctl.reset_done = self._ctl.reset_done, None
            self._ctl.reset = None
        try:
            self._reset_world(scenario, seed)
            result = (True, f"world reset to scenario {scenario} with seed {seed}")
            self._log("info", "reset", result[1])
        except Exception as exc:  # a failed build must not kill the simulation thread
            result = (False, f"reset to scenario {scenario} with seed {seed} failed: {exc}")
            self._log("error", "reset_failed", result[1])
        with self._cond:
            self._ctl.reset_result = result
        if done is not None:
            done.set()

    def _reset_world(self, scenario: str, seed: int) -> None:
        self._end_phase(Phase.NO_WORLD if self.env is None else Phase.ENDED)
        if self.env is None or self.scenario != scenario:
            self._build(scenario)
        self.seed = seed
        self.env.place_start(seed)
        self.stats.resets += 1
        self.phase = Phase.READY
        self._publish_now(frame=True)

    def _build(self, scenario: str) -> None:
        if self._camera is not None:
            self._camera.close()
            self._camera = None
        self.env = None
        env = self._env_factory(scenario, self.config)
        self._quantum = max(1, int(getattr(env.world, "step_quantum", 1)))
        self._nominal_dt = 0.0
        env.observer = _Observer(self._advance, self._period_end)
        self.env, self.scenario = env, scenario
        if self.config.camera_enabled:
            try:
                if self._camera_factory is not None:
                    self._camera = self._camera_factory(env.world, self.config.camera_settings)
                else:
                    from qcbrl_sim.attacker_camera import make_attacker_camera

                    self._camera = make_attacker_camera(env.world, self.config.camera_settings)
            except Exception as exc:  # no GL here: keep simulating without images
                self._camera = None
                self._log("error", "camera", f"camera disabled: {exc}")

    def _begin_episode(self) -> None:
        with self._cond:
            episode_id = self._ctl.episode_id
        self._started_ids.add(episode_id)
        if self.phase != Phase.READY:
            # RUNNING without a sim/reset since the last episode: start from the next seed.
            seed = (self.seed + 1) % (UINT32_MAX + 1)
            self._log(
                "warn",
                "auto_reset",
                f"episode {episode_id} is RUNNING without a sim/reset since the last episode: "
                f"resetting {self.scenario} with seed {seed}",
            )
            self._reset_world(self.scenario, seed)
        self._episode_id = episode_id
        self._decision_id = 0
        self.stats.episodes_started += 1
        self.phase = Phase.SIMULATING
        self._pace = None
        self._log("info", "begin", f"episode {episode_id}: {self.scenario}, seed {self.seed}")
        # HfoEnv.reset draws a start the rules end before the first decision again: its period
        # ends are not judged (period_end false), as in the experiments.
        self.env.reset(seed=self.seed)
        if not self._interrupted():
            self._decision_point()

    def _act(self, action: int) -> None:
        self.phase = Phase.SIMULATING
        with self._cond:
            self._pending = None
        self._pace = None
        self._in_play = True
        try:
            _, _, terminated, _, info = self.env.step(action)
        finally:
            self._in_play = False
        if self._interrupted():
            return
        if terminated:
            # The final state (period end, facts) is out: the referee judges it.
            outcome = str(info.get("outcome", ""))
            self._publish_now(frame=True)
            self.stats.episodes_ended += 1
            self._end_phase(Phase.ENDED)
            self._log(
                "info",
                "end",
                f"episode {self._episode_id} ended: {outcome} after {self._decision_id} decisions",
            )
            self.sink.on_episode_end(self._episode_id, outcome, dict(info))
        else:
            self._decision_point()

    def _decision_point(self) -> None:
        """The attacker controls the ball: publish a frame and the decision point."""
        self._decision_id += 1
        self.stats.decisions += 1
        stamp = self._publish_now(frame=True)
        point = DecisionPointInfo(stamp, self._episode_id, self._decision_id)
        with self._cond:
            self._pending = point
            self._ctl.action = None
            self.phase = Phase.DECIDING
            now = self._wall()
            self._deadline = now + self.env.period / self.config.real_time_factor
            self._resend_at = now + self.config.decision_resend_s
            self._resends = 0
        self.sink.on_decision_point(point)

    def _resend_decision(self) -> None:
        """Lockstep: publish the pending decision point again, after its world state and frame
        (the very image of the decision, same stamp), so that a lost message cannot stall."""
        with self._cond:
            point = self._pending
        if point is None:
            return
        self._resends += 1
        self.stats.resent_decisions += 1
        self._log(
            "warn",
            "resend",
            f"lockstep: no action for decision {point.decision_id} of episode "
            f"{point.episode_id} after {self.config.decision_resend_s:g} s wall; decision point, "
            f"its frame and world state sent again ({self._resends}/"
            f"{self.config.decision_resends})",
        )
        self.sink.on_clock(point.stamp)
        self._publish_world_state(point.stamp)
        if self._camera is not None:
            frame = self._last_frame
            if frame is not None and frame[0] == point.stamp:
                self._emit_frame(*frame)
            else:
                self._publish_frame(point.stamp)
        with self._cond:
            self._resend_at = self._wall() + self.config.decision_resend_s
        self.sink.on_decision_point(point)

    def _end_phase(self, phase: Phase) -> None:
        with self._cond:
            self._pending = None
            self._ctl.action = None
            self.phase = phase

    def _interrupted(self) -> bool:
        """After an environment call: True (and the episode abandoned) if the observer
        interrupted it (a stop, reset, ENDED, or a diverged state)."""
        why, self._stop = self._stop, None
        if why is None:
            return False
        if why == "diverged":
            self._diverged()
        else:
            self._log("info", "interrupted", f"episode {self._episode_id} stopped")
            self._end_phase(Phase.ENDED)
        return True

    def _diverged(self) -> None:
        self._log(
            "error",
            "diverged",
            f"episode {self._episode_id}: NaN or infinity in the simulated state; "
            "episode abandoned, waiting for sim/reset",
        )
        self._end_phase(Phase.ENDED)

    # -- per control period (the environment's observer, inside env calls, lock held) ----------
    def _advance(self, nstep: int) -> None:
        """A control period's ``nstep`` physics steps, split where a world state or camera
        frame is due (a split at a multiple of the world's ``step_quantum`` simulates exactly
        the same); what is due between the parts is published. A diverged state stops it."""
        world, quantum = self.env.world, self._quantum
        done = 0
        while done < nstep and self._stop is None:
            n = nstep - done
            due = self._next_due()
            if due is not None:
                dt = self._nominal_dt
                need = quantum if dt <= 0 else math.ceil((due - self.clock.now) / dt - 1e-6)
                n = min(n, max(quantum, -(-need // quantum) * quantum))
            warnings = _bad_state_warnings(world.data)
            t0 = world.time
            world.step(n)
            self._nominal_dt = (world.time - t0) / n
            done += n
            stamp = self.clock.stamp(world.time)
            if _bad_state_warnings(world.data) > warnings or not (
                math.isfinite(stamp) and np.all(np.isfinite(world.data.qpos))
            ):
                # MuJoCo replaces a NaN state by the model's rest state and counts a warning.
                self._stop = "diverged"
            elif done < nstep:
                self.sink.on_clock(stamp)
                self._publish_due(stamp)

    def _period_end(self, facts: PlaySnapshot) -> bool:
        """The end of a control period: the clock, the world state with the rules' ``facts``
        (judged by the referee where the episode is in play), a frame if due; True interrupts
        the episode (a stop, reset, ENDED or a diverged state)."""
        self.stats.periods += 1
        if self._stop is not None:
            return True
        stamp = self.clock.now
        self.sink.on_clock(stamp)
        snap = snapshot_world(self.env, stamp, facts if self._in_play else None)
        if not snap.is_finite():
            self._stop = "diverged"
            return True
        self._emit_world_state(snap)
        if self._camera is not None and self.config.camera_rate_hz > 0:
            if stamp + 1e-9 >= self._next_frame:
                self._publish_frame(stamp)
        with self._cond:
            if (
                self._ctl.stopping
                or self._ctl.reset is not None
                or not self._ctl.running
                or self._ctl.episode_id != self._episode_id
            ):
                self._stop = "interrupted"
                return True
        if self.config.mode == "realtime":
            self._pace_real_time(stamp)
        return False

    def _next_due(self) -> float | None:
        """Bridge time of the next scheduled world state or camera frame."""
        due = self._next_world_state
        if self._camera is not None and self.config.camera_rate_hz > 0:
            due = min(due, self._next_frame)
        return due

    def _publish_due(self, stamp: float) -> None:
        """Between the parts of a period: the world state and camera frame due at ``stamp``
        (a diverged state interrupts the episode instead), then real-time pacing."""
        if stamp + 1e-9 >= self._next_world_state:
            snap = self._snapshot()
            if not snap.is_finite():
                self._stop = "diverged"
                return
            self._emit_world_state(snap)
        if self._camera is not None and self.config.camera_rate_hz > 0:
            if stamp + 1e-9 >= self._next_frame:
                self._publish_frame(stamp)
        if self.config.mode == "realtime":
            self._pace_real_time(stamp)

    def _pace_real_time(self, stamp: float) -> None:
        now = self._wall()
        if self._pace is None:
            self._pace = (now, stamp)
            return
        wall0, sim0 = self._pace
        ahead = wall0 + (stamp - sim0) / self.config.real_time_factor - now
        if ahead > 0:
            self._sleep(ahead)

    def _publish_now(self, frame: bool) -> float:
        """Publish clock, world state (unless the period's end just published the state of
        this stamp) and (with ``frame``) a camera frame at the current time."""
        stamp = self.clock.stamp(self.env.world.time)
        self.sink.on_clock(stamp)
        if stamp != self._last_state_stamp:
            self._publish_world_state(stamp)
        if frame and self._camera is not None:
            self._publish_frame(stamp)
        return stamp

    def _publish_world_state(self, stamp: float) -> None:
        snap = self._snapshot()
        if not snap.is_finite():
            raise _DivergedError
        self._emit_world_state(snap)

    def _emit_world_state(self, snap: WorldSnapshot) -> None:
        """Publish ``snap`` (it fills its slot of the world-state grid, if due)."""
        self.sink.on_world_state(snap)
        self._last_state_stamp = snap.stamp
        self._next_world_state = next_deadline(
            self._next_world_state, snap.stamp, 1.0 / self.config.world_state_rate_hz
        )

    def _publish_frame(self, stamp: float) -> None:
        image = self._camera.render()
        pose_fn = getattr(self._camera, "pose", None)
        pose = pose_fn() if pose_fn is not None else None
        self._last_frame = (stamp, image, self._camera.intrinsics, pose)
        self._emit_frame(stamp, image, self._camera.intrinsics, pose)
        if self.config.camera_rate_hz > 0:
            self._next_frame = next_deadline(
                self._next_frame, stamp, 1.0 / self.config.camera_rate_hz
            )

    def _emit_frame(
        self, stamp: float, image: np.ndarray, intrinsics: CameraIntrinsics, pose: Any
    ) -> None:
        """The camera pose (to sinks that take it), then the frame, with one stamp."""
        on_pose = getattr(self.sink, "on_camera_pose", None)
        if pose is not None and on_pose is not None:
            on_pose(stamp, pose)
        self.sink.on_camera_frame(stamp, image, intrinsics)

    def _snapshot(self) -> WorldSnapshot:
        return snapshot_world(self.env, self.clock.now)

    def _log(self, level: str, key: str, message: str) -> None:
        self.sink.on_log(level, key, message)


def next_deadline(deadline: float, stamp: float, interval: float) -> float:
    """The next deadline of a fixed sim-time grid (``interval`` apart) after a publication at
    ``stamp``: a publication before ``deadline`` (one forced by a decision point) leaves it,
    one at or after it moves it to the first grid point after ``stamp``, so the scheduled rate
    is ``1 / interval`` whatever the control period is.

    >>> next_deadline(0.1, 0.12, 0.1), next_deadline(0.2, 0.15, 0.1), next_deadline(0.1, 0.35, 0.1)
    (0.2, 0.2, 0.4)
    """
    if stamp + 1e-9 < deadline:
        return deadline
    return round(deadline + (math.floor((stamp + 1e-9 - deadline) / interval) + 1) * interval, 9)


class LogRateLimiter:
    """Lets one log line per ``key`` through every ``period`` seconds and counts the rest.

    >>> t = [0.0]
    >>> limit = LogRateLimiter(2.0, clock=lambda: t[0])
    >>> limit("stale"), limit("stale"), limit("other")
    (0, None, 0)
    >>> t[0] = 2.5
    >>> limit("stale")  # one line was suppressed since the last one through
    1
    """

    def __init__(self, period: float = 2.0, clock: Callable[[], float] = time.monotonic) -> None:
        self.period = period
        self._clock = clock
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}

    def __call__(self, key: str) -> int | None:
        """None to drop this line, else the number of lines of ``key`` dropped before it."""
        now = self._clock()
        last = self._last.get(key)
        if last is not None and now - last < self.period:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return None
        self._last[key] = now
        return self._suppressed.pop(key, 0)


def _bad_state_warnings(data: mujoco.MjData) -> int:
    """How often MuJoCo found a NaN/huge qpos, qvel or qacc (and reset the state) so far."""
    w = mujoco.mjtWarning
    return sum(
        int(data.warning[k].number) for k in (w.mjWARN_BADQPOS, w.mjWARN_BADQVEL, w.mjWARN_BADQACC)
    )


# -- ground truth -------------------------------------------------------------------------------
def _yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0))


def control_distance(role: Role, params: Any) -> float:
    """Ball distance (player centre to ball centre) within which a player of ``role`` controls
    the ball: the attacker's kickable distance, the keeper's catch and the defender's tackle."""
    if role == Role.GOALKEEPER:
        return params.goalkeeper.catch_distance
    if role == Role.DEFENDER:
        return params.defender.tackle_distance
    return params.player.kickable_distance


def snapshot_world(env: Any, stamp: float, facts: PlaySnapshot | None = None) -> WorldSnapshot:
    """Ground truth of an HfoEnv's world (with the rules' ``facts`` of a period end of play).

    A robot's ``controls_ball`` is the physical "within its control distance now"; whether the
    defence took the ball in a period (HFO checks along the ball's path, so a capturing opponent
    may be beyond that distance at the period's end) is the facts' ``defense_controls``.
    """
    world = env.world
    data = world.data
    bx, by, bz = world.ball_position()
    ball_id = int(world.model.body("ball").id)
    ball_quat = tuple(float(v) for v in data.xquat[ball_id])
    vx, vy = world.ball_velocity()
    lin_ang = np.zeros(6)
    mujoco.mj_objectVelocity(
        world.model, data, mujoco.mjtObj.mjOBJ_BODY, ball_id, lin_ang, 0
    )  # [angular, linear] in the world frame
    robots = []
    for p in world.players:
        x, y, yaw = p.pose()
        body_id = getattr(p, "body_id", None)
        if body_id is not None:
            pos = tuple(float(v) for v in data.xpos[body_id])
            quat = tuple(float(v) for v in data.xquat[body_id])
        else:
            pos, quat = (x, y, 0.0), _yaw_quaternion(yaw)
        role = Role(int(p.role))
        controls = world.ball_distance(p) < control_distance(role, env.params)
        robots.append(
            RobotSnapshot(
                name=p.name,
                role=int(role),
                position=pos,  # type: ignore[arg-type]
                orientation=quat,  # type: ignore[arg-type]
                fallen=bool(getattr(p, "fallen", False)),
                controls_ball=bool(controls),
            )
        )
    return WorldSnapshot(
        stamp=stamp,
        ball_position=(bx, by, bz),
        ball_orientation=ball_quat,  # type: ignore[arg-type]
        ball_velocity=(vx, vy, float(lin_ang[5])),
        ball_angular_velocity=(float(lin_ang[0]), float(lin_ang[1]), float(lin_ang[2])),
        robots=tuple(robots),
        facts=facts,
    )
