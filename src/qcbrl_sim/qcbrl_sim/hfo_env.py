"""The Half Field Offense environment on the MuJoCo soccer world (Gymnasium-style).

The offense agent moves to the ball by itself; the agent is asked for an action (DRIBBLE or
SHOOT) only when it controls the ball, as in HFO. Between decisions the physics runs in chunks
of one control period (``mj_step(..., nstep=k)``); behaviours and rules run once per period,
and interceptions by the defence are checked analytically along the ball's path.

Rewards (paper section 5.1.2): -0.1 per action, +100 at a goal, -500 at any other end.
``Observation.numeric`` holds the four paper features normalised to [-1, 1]
(:func:`qcbrl_core.domains.soccer.features.normalise`); the raw ones are in ``info["features"]``.

A :class:`PeriodObserver` (``HfoEnv.observer``; the ROS sim bridge is one, experiments have
none) simulates each control period's physics steps for the environment and sees the rules'
facts (a :class:`~qcbrl_core.domains.soccer.rules.PlaySnapshot`) at the end of every period:
the facts the environment's own :func:`~qcbrl_core.domains.soccer.rules.judge` decides on.
It may interrupt the episode (``step`` then returns ``truncated=True`` with
``info["interrupted"]``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from qcbrl_core.agents.base import Observation
from qcbrl_core.config import data_file
from qcbrl_core.domains.soccer.features import (
    QualitativeDiscretiser,
    SoccerFeatures,
    compute_features,
    normalise,
)
from qcbrl_core.domains.soccer.params import HfoParams, load_hfo_params
from qcbrl_core.domains.soccer.rules import (
    FieldGeometry,
    Outcome,
    PlaySnapshot,
    judge,
    near_miss,
    random_start,
    segment_point_distance,
)
from qcbrl_core.qualitative import EopraConfig
from qcbrl_sim import behaviours
from qcbrl_sim.mujoco_timers import disable_profiler
from qcbrl_sim.scenarios import get_scenario
from qcbrl_sim.world import Player, Role, SoccerWorld, float_view

DEFAULT_PARAMS_FILE = data_file("qcbrl_sim", "hfo.yaml")


def default_params() -> HfoParams:
    """``qcbrl_sim/data/hfo.yaml`` of the repository when present, else the built-in defaults."""
    return load_hfo_params(DEFAULT_PARAMS_FILE if DEFAULT_PARAMS_FILE.is_file() else None)


@runtime_checkable
class AddressedPlayer(Protocol):
    """A player that says where its (x, y, yaw) state and (vx, vy, wz) command live in MjData
    (the fast fidelity's players): the fast loop reads and writes those addresses directly."""

    qpos_address: int
    ctrl_address: int


class PeriodObserver(Protocol):
    """Watches an :class:`HfoEnv`'s play control period by control period (``HfoEnv.observer``).

    Each period the environment calls :meth:`advance` for the period's physics steps (instead
    of ``world.step``), then reads the state, computes the rules' facts and calls
    :meth:`period_end` with them, after its own :func:`judge` on the same facts.
    """

    def advance(self, nstep: int) -> None:
        """Simulate the next ``nstep`` physics steps of the environment's world:
        ``world.step(nstep)``, in one call or in parts (a split at a multiple of the world's
        ``step_quantum`` simulates the same)."""

    def period_end(self, facts: PlaySnapshot) -> bool:
        """A control period ended; ``facts`` are what the rules judge there. True interrupts
        the episode (unless the rules ended it in this very period)."""


def _addresses(player: Player) -> tuple[int, int]:
    """The (qpos, ctrl) addresses of a fast-path player."""
    if not isinstance(player, AddressedPlayer):
        raise TypeError(f"player {player.name} does not expose its qpos/ctrl addresses")
    return player.qpos_address, player.ctrl_address


class HfoEnv:
    """HFO 1v0 / 1v1 / 1v2 with a DRIBBLE/SHOOT action space.

    Args:
        scenario: ``"1v0"``, ``"1v1"`` or ``"1v2"``.
        params: HFO parameters (default: ``qcbrl_sim/data/hfo.yaml``).
        fidelity: player fidelity of the world (``"fast"`` for experiments).
        goal_reward: reward at a goal.
        fail_reward: reward at any other episode end.
        step_reward: reward of every action.
        seed: seed of the start and kick-noise generator (also settable through ``reset``).
        eopra: the EOPRA discretisation of the qualitative observation (paper's by default).
        visual: build the world with what only a camera sees (field lines, light).
        observer: a :class:`PeriodObserver` (also settable as ``env.observer``; None: the
            physics runs in ``world.step`` and nobody sees the periods).

    ``fast_path`` (set when every player exposes ``qpos_address`` and ``ctrl_address``, as the
    fast fidelity's do) selects the loop on the raw MuJoCo state; False runs the same play
    through the Player interface (the reference it is tested against). Such an environment also
    switches MuJoCo's profiler off, process-wide (:mod:`qcbrl_sim.mujoco_timers`).

    A fidelity whose PlayerBuilder has ``hfo_skills`` (the humanoid one) plays with its own
    skills (MOVE to a pre-kick pose, DRIBBLE by walking, SHOOT = align then kick, scripted
    defence), run every ``skills.period`` instead of the control period; the rules are the same.
    """

    n_actions = 2
    actions = behaviours.ACTION_NAMES

    def __init__(
        self,
        scenario: str = "1v0",
        params: HfoParams | None = None,
        fidelity: str = "fast",
        goal_reward: float = 100.0,
        fail_reward: float = -500.0,
        step_reward: float = -0.1,
        seed: int | None = None,
        eopra: EopraConfig | None = None,
        visual: bool = False,
        observer: PeriodObserver | None = None,
    ) -> None:
        self.scenario = get_scenario(scenario)
        self.params = params or default_params()
        # Play ends when the ball leaves the attacked half (judge: OUT_OF_BOUNDS at x < -r,
        # checked every control period), long before it could roll back to the own goal.
        self.world = SoccerWorld(
            self.scenario.players(), fidelity, self.params, visual=visual, half_field=True
        )
        self.params = self.world.params  # as the fidelity adapted them
        self.geometry = self.world.geometry
        self.rewards = (goal_reward, fail_reward, step_reward)
        ph = self.params.physics
        self.nstep = max(1, round(ph.control_period / ph.timestep))
        self.period = self.nstep * ph.timestep
        self.attacker = self.world.by_name["attacker"]
        self.keeper = self.world.by_name.get("goalkeeper")
        self.defenders = [p for p in self.world.players if p.role == Role.DEFENDER]
        self.opponents = [p for p in self.world.players if p.role != Role.ATTACKER]
        self._send = {p.name: _command_fn(p) for p in self.world.players}
        make_skills = getattr(self.world.builder, "hfo_skills", None)
        self.skills = make_skills(self) if make_skills is not None else None
        self.qwd = QualitativeDiscretiser(eopra)
        # Players that expose where their state and commands live (the fast fidelity) are run
        # by _run_fast, which reads the whole state once per control period.
        self.fast_path = self.skills is None and all(
            isinstance(p, AddressedPlayer) for p in self.world.players
        )
        if self.fast_path:
            disable_profiler()  # MuJoCo's step timers: a quarter of a fast step, never read
        self._fast_cache: _FastLoop | None = None
        self._qpos_view = float_view(self.world.data.qpos)
        self._opponent_addresses = (
            [_addresses(p)[0] for p in self.opponents] if self.fast_path else []
        )
        self._rng = np.random.default_rng(seed)
        self._ended = True
        self.physics_steps = 0
        self.observer = observer

    @property
    def rng(self) -> np.random.Generator:
        """The generator of the starts and the kick noise (seeded by ``seed`` or
        ``reset(seed)``)."""
        return self._rng

    # -- episode API -------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> tuple[Observation, dict[str, Any]]:
        """Draw a random HFO start and run until the agent controls the ball.

        A start that the rules end before that is drawn again. An observer's interruption
        leaves the episode ended (``step`` needs a new ``reset``): ``info["interrupted"]``.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._ended = True
        while True:
            self._place_start()
            outcome = self._run()
            if outcome is None:
                obs, feats = self._observe()
                return obs, {"features": feats, "interrupted": True}
            if outcome == Outcome.NONE:
                break
        self._ended = False
        obs, feats = self._observe()
        return obs, {"features": feats}

    def place_start(self, seed: int) -> None:
        """Put the world into the first start that ``reset(seed)`` draws, simulating nothing
        (the sim bridge shows it until the episode begins); the episode is not started."""
        self._rng = np.random.default_rng(seed)
        self._place_start()
        self._ended = True

    def _place_start(self) -> None:
        """Draw a start layout and put the world and the episode's counters into it."""
        s = self.params.start
        layout = random_start(
            self._rng,
            len(self.defenders),
            self.keeper is not None,
            s.ball_x,
            s.ball_y,
            s.offense_behind,
            s.keeper_jitter,
            s.defender_x,
            s.defender_y,
            self.geometry,
        )
        poses = {"attacker": layout.offense}
        if self.keeper is not None and layout.goalkeeper is not None:
            poses["goalkeeper"] = layout.goalkeeper
        for p, pose in zip(self.defenders, layout.defenders, strict=True):
            poses[p.name] = pose
        # _run steps the physics before it reads anything but the state; skills may not.
        self.world.reset(layout.ball, poses, forward=self.skills is not None)
        self._t = 0.0
        self._last_touch = 0.0
        self._last_kick = -1e9
        self._kick: tuple[float, float] | None = None
        self._shot_from: tuple[float, float] | None = None
        self._decisions = 0
        if self.skills is not None:
            self.skills.reset()

    def step(self, action: int) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        """Perform DRIBBLE (0) or SHOOT (1) and run to the next decision or the episode's end.

        An observer's interruption ends the episode unjudged: ``truncated`` True,
        ``info["interrupted"]`` True (a new ``reset`` is needed).
        """
        if self._ended:
            raise RuntimeError("HfoEnv.step called after the episode ended; call reset()")
        if action not in (behaviours.DRIBBLE, behaviours.SHOOT):
            raise ValueError(f"HFO action must be 0 (DRIBBLE) or 1 (SHOOT), got {action!r}")
        self._decisions += 1
        bx, by, _ = self.world.ball_position()
        opp = self._opponent_positions()
        if action == behaviours.SHOOT:
            self._kick = behaviours.shoot_kick((bx, by), opp, self.params, self.geometry, self._rng)
            self._shot_from = (bx, by)
        else:
            self._kick = behaviours.dribble_kick((bx, by), opp, self.params, self.geometry)
        if self.skills is not None:
            self.skills.begin(action, *self._kick, (bx, by))
            self._kick = None
        outcome = self._run()
        goal_r, fail_r, step_r = self.rewards
        obs, feats = self._observe()
        info: dict[str, Any] = {"features": feats}
        reward = step_r
        if outcome is None:
            self._ended = True
            info.update(interrupted=True, decisions=self._decisions, duration=self._t)
            return obs, reward, False, True, info
        terminated = outcome != Outcome.NONE
        if terminated:
            self._ended = True
            success = outcome == Outcome.GOAL
            reward += goal_r if success else fail_r
            ball = self.world.ball_position()
            info.update(
                success=success,
                outcome=outcome.name,
                near_miss=(
                    self._shot_from is not None
                    and near_miss(
                        self._shot_from,
                        (ball[0], ball[1]),
                        outcome,
                        self.geometry,
                        self.params.rules.near_miss_margin,
                    )
                ),
                decisions=self._decisions,
                duration=self._t,
            )
        return obs, reward, terminated, False, info

    # -- internals ---------------------------------------------------------------------------
    def _opponent_positions(self) -> list[tuple[float, float]]:
        if self.fast_path:
            q = self._qpos_view
            return [(q[i], q[i + 1]) for i in self._opponent_addresses]
        return [p.pose()[:2] for p in self.opponents]

    def _observe(self) -> tuple[Observation, SoccerFeatures]:
        opp = self._opponent_positions()
        feats = compute_features(
            self.attacker.pose(),
            self.geometry,
            opp,
            self.params.player.radius + self.params.ball.radius,
        )
        # qwd gives a tuple of ints and normalise a float64 array: what Observation converts to.
        return Observation.from_valid(self.qwd(feats), normalise(feats)), feats

    def _run(self) -> Outcome | None:
        """Simulate control periods until a decision point (NONE), an episode end or an
        observer's interruption (None).

        Hot loop: state is read once per period; the full :func:`judge` runs only when a cheap
        superset of its conditions holds (ball near a boundary, a capture, a time limit).
        """
        if self.skills is not None:
            return self._run_skills()
        if self.fast_path:
            return self._run_fast()
        return self._run_players()

    def _advance(self) -> Callable[[int], None]:
        """What simulates a period's physics steps: the observer's ``advance`` or the world's
        ``step``."""
        return self.world.step if self.observer is None else self.observer.advance

    def _run_players(self) -> Outcome | None:
        """:meth:`_run` through the Player interface (any fidelity without skills); the
        reference that :meth:`_run_fast` reproduces float for float."""
        world, params, geometry = self.world, self.params, self.geometry
        att, keeper, defenders = self.attacker, self.keeper, self.defenders
        reach = params.player.kickable_distance
        catch = params.goalkeeper.catch_distance
        tackle = params.defender.tackle_distance
        gap = params.offense.dribble_time - _TIME_SLACK
        rules = params.rules
        near_x = geometry.goal_x - 1.0
        near_y = geometry.width / 2 - 0.2
        time_limit = min(rules.untouched_limit, rules.episode_limit)
        nstep, period = self.nstep, self.period
        move, keep, mark = behaviours.move_to_ball, behaviours.goalkeeper, behaviours.defender
        send_att = self._send[att.name]
        send_keeper = self._send[keeper.name] if keeper is not None else None
        send_def = [self._send[d.name] for d in defenders]
        dist = segment_point_distance
        advance, observer = self._advance(), self.observer
        bx, by, _ = world.ball_position()
        while True:
            bv = world.ball_velocity()
            if self._kick is not None:
                if att.kick(*self._kick):
                    self._last_kick = self._t
                    self._last_touch = self._t
                self._kick = None
            ball = (bx, by)
            ap = att.pose()
            send_att(ap, move(ap, ball, bv, params, geometry.goal_centre))
            if keeper is not None and send_keeper is not None:
                kp = keeper.pose()
                send_keeper(kp, keep(kp, ball, bv, params, geometry))
            for d, send in zip(defenders, send_def, strict=True):
                dp = d.pose()
                send(dp, mark(dp, ball, bv, params, geometry.goal_centre))
            advance(nstep)
            self.physics_steps += nstep
            self._t += period
            ball3 = world.ball_position()
            nx, ny = ball3[0], ball3[1]
            captured = False
            if keeper is not None:
                kp = keeper.pose()
                captured = dist(ball, (nx, ny), (kp[0], kp[1])) < catch
            for d in defenders:
                dp = d.pose()
                captured = captured or dist(ball, (nx, ny), (dp[0], dp[1])) < tackle
            ap = att.pose()
            in_reach = math.hypot(nx - ap[0], ny - ap[1]) < reach
            if in_reach:
                self._last_touch = self._t
            bx, by = nx, ny
            check = (
                captured
                or nx > near_x
                or nx < 0.2
                or abs(ny) > near_y
                or self._t - self._last_touch > time_limit
                or self._t > time_limit
            )
            if check or observer is not None:
                facts = PlaySnapshot(
                    ball3, captured, self._t - self._last_touch, self._t, (*ball, ball3[2])
                )
                end = self._period_end(facts, check)
                if end is not Outcome.NONE:
                    return end
            if in_reach and self._t - self._last_kick >= gap:
                return Outcome.NONE

    def _period_end(self, facts: PlaySnapshot, check: bool) -> Outcome | None:
        """The end of a control period: the rules' verdict on its ``facts`` (judged only when
        ``check``, the loop's cheap superset of the rules' conditions), after the observer has
        been shown them. The outcome; ``None`` when the observer interrupts play without one;
        :attr:`Outcome.NONE` when play goes on."""
        rules = self.params.rules
        outcome = (
            judge(facts, self.geometry, rules.untouched_limit, rules.episode_limit)
            if check
            else Outcome.NONE
        )
        stop = self.observer is not None and self.observer.period_end(facts)
        if outcome == Outcome.NONE and stop:
            return None
        return outcome

    def _fast_loop(self) -> _FastLoop:
        """The :class:`_FastLoop` of this environment (rebuilt only if ``params`` or
        ``geometry`` are replaced)."""
        loop = self._fast_cache
        if loop is None or loop.params is not self.params or loop.geometry is not self.geometry:
            loop = self._fast_cache = _FastLoop.of(self)
        return loop

    def _run_fast(self) -> Outcome | None:
        """:meth:`_run_players` on the raw state: every period reads the positions once (one
        ``qpos.tolist()``), runs the scalar behaviours (:func:`behaviours.chase`,
        :class:`behaviours.Goalkeeper`) and writes the commands straight into ``data.ctrl``.
        Same arithmetic in the same order as the reference, so the same floats and outcomes."""
        f = self._fast_loop()
        qpos, qvel, ctrl, nstep, period = f.qpos, f.qvel, f.ctrl, f.nstep, f.period
        step, observer = self._advance(), self.observer
        (aq, ac), (kq, kc), defs, (bq, bv) = f.attacker, f.keeper, f.defenders, f.ball
        speed, turn, reach = f.speed, f.turn, f.reach
        gap = f.gap - _TIME_SLACK
        standoff = f.standoff
        gx, gy = self.geometry.goal_centre
        catch_box, tackle_box = f.catch + _BOX_SLACK, f.tackle + _BOX_SLACK
        near_x, near_y, time_limit = f.near_x, f.near_y, f.time_limit
        chase, keep, mark, hypot = behaviours.chase, f.keep, f.mark, math.hypot
        t, last_touch, last_kick = self._t, self._last_touch, self._last_kick
        steps = self.physics_steps
        q = qpos.tolist()
        bx, by = q[bq], q[bq + 1]
        bz = self.world.ball_position()[2]
        if self._kick is not None:
            if self.attacker.kick(*self._kick):
                last_kick = last_touch = t
            self._kick = None
        try:
            while True:
                bvx, bvy = qvel[bv], qvel[bv + 1]
                ctrl[ac], ctrl[ac + 1], ctrl[ac + 2] = chase(
                    q[aq],
                    q[aq + 1],
                    q[aq + 2],
                    bx,
                    by,
                    bvx,
                    bvy,
                    speed,
                    turn,
                    0.05,
                    standoff,
                    gx,
                    gy,
                )
                if kc >= 0:
                    ctrl[kc], ctrl[kc + 1], ctrl[kc + 2] = keep(
                        q[kq], q[kq + 1], q[kq + 2], bx, by, bvx, bvy
                    )
                for i, c in defs:
                    ctrl[c], ctrl[c + 1], ctrl[c + 2] = mark(
                        q[i], q[i + 1], q[i + 2], bx, by, bvx, bvy
                    )
                step(nstep)
                steps += nstep
                t += period
                q = qpos.tolist()
                nx, ny = q[bq], q[bq + 1]
                if not f.planar:
                    bz = q[bq + 2]
                # An opponent captures the ball if its path (bx, by) -> (nx, ny) passed within
                # reach; the exact test (segment_point_distance, as the reference loop) runs
                # only for an opponent inside the path's box widened by that reach (the only
                # place where it can hold).
                lo_x, hi_x = (bx, nx) if bx < nx else (nx, bx)
                lo_y, hi_y = (by, ny) if by < ny else (ny, by)
                captured = False
                if kq >= 0:
                    px, py = q[kq], q[kq + 1]
                    r = catch_box
                    if lo_x - r < px < hi_x + r and lo_y - r < py < hi_y + r:
                        captured = segment_point_distance((bx, by), (nx, ny), (px, py)) < f.catch
                for i, _ in defs:
                    if captured:
                        break
                    px, py = q[i], q[i + 1]
                    r = tackle_box
                    if lo_x - r < px < hi_x + r and lo_y - r < py < hi_y + r:
                        captured = segment_point_distance((bx, by), (nx, ny), (px, py)) < f.tackle
                in_reach = hypot(nx - q[aq], ny - q[aq + 1]) < reach
                if in_reach:
                    last_touch = t
                # judge() can end play only on a capture, with the ball over the goal line, the
                # half-way line or a touch line (each by its radius, >= 0), or after a time
                # limit (t - last_touch <= t): elsewhere it returns NONE and is not called.
                check = captured or nx > near_x or nx < 0.0 or abs(ny) > near_y or t > time_limit
                if check or observer is not None:
                    facts = PlaySnapshot((nx, ny, bz), captured, t - last_touch, t, (bx, by, bz))
                    end = self._period_end(facts, check)
                    if end is not Outcome.NONE:
                        return end
                bx, by = nx, ny
                if in_reach and t - last_kick >= gap:
                    return Outcome.NONE
        finally:
            self._t, self._last_touch, self._last_kick = t, last_touch, last_kick
            self.physics_steps = steps

    def _run_skills(self) -> Outcome | None:
        """:meth:`_run` for a fidelity with its own skills (one skill period per iteration)."""
        world, params, skills = self.world, self.params, self.skills
        assert skills is not None  # _run calls this only for a fidelity with skills
        reach = params.player.kickable_distance
        dist = segment_point_distance
        advance = self._advance()
        bx, by, _ = world.ball_position()
        while True:
            bv = world.ball_velocity()
            if skills.control((bx, by), bv):
                self._last_kick = self._last_touch = self._t
            advance(skills.nstep)
            self.physics_steps += skills.nstep
            self._t += skills.period
            ball3 = world.ball_position()
            nx, ny = ball3[0], ball3[1]
            captured = False
            # A robot that is down (fallen, getting up, off the field) takes no ball: it is free.
            if self.keeper is not None and not getattr(self.keeper, "down", False):
                kp = self.keeper.pose()
                captured = (
                    dist((bx, by), (nx, ny), (kp[0], kp[1])) < params.goalkeeper.catch_distance
                )
            for d in self.defenders:
                if getattr(d, "down", False):
                    continue
                dp = d.pose()
                captured = captured or (
                    dist((bx, by), (nx, ny), (dp[0], dp[1])) < params.defender.tackle_distance
                )
            ap = self.attacker.pose()
            if math.hypot(nx - ap[0], ny - ap[1]) < reach:
                self._last_touch = self._t
            facts = PlaySnapshot(
                ball3, captured, self._t - self._last_touch, self._t, (bx, by, ball3[2])
            )
            end = self._period_end(facts, True)
            if end is not Outcome.NONE:
                return end
            bx, by = nx, ny
            if skills.decision_ready((bx, by), world.ball_velocity()):
                return Outcome.NONE


#: Tolerance of the time comparisons of the loops (s): ``t`` sums control periods, so "one
#: period after the kick" may fall short of ``dribble_time`` by a rounding error.
_TIME_SLACK = 1e-9

#: Widening of the path box of HfoEnv._run_fast beyond the capture reach (m): far more than
#: the rounding of the distance it stands in for (about 1e-15 m on this field).
_BOX_SLACK = 1e-9


@dataclass(frozen=True)
class _FastLoop:
    """What :meth:`HfoEnv._run_fast` reads from the environment once.

    A player is located by the (qpos, ctrl) addresses of its (x, y, yaw) and of its (vx, vy,
    wz) command ((-1, -1): no goalkeeper); the ball by the qpos address of its x and the qvel
    address of its x velocity.
    """

    params: HfoParams
    geometry: FieldGeometry
    qpos: np.ndarray
    qvel: memoryview[float]
    ctrl: memoryview[float]
    nstep: int
    period: float
    planar: bool  # the planar ball (its z is not in qpos)
    attacker: tuple[int, int]
    keeper: tuple[int, int]
    defenders: tuple[tuple[int, int], ...]
    ball: tuple[int, int]
    keep: behaviours.Goalkeeper
    mark: behaviours.Defender
    speed: float
    standoff: float  # the attacker's MOVE stops this far from the ball
    turn: float
    reach: float  # the attacker controls the ball
    gap: float  # the least time between two kicks
    catch: float
    tackle: float
    near_x: float  # the goal line
    near_y: float  # the touch lines
    time_limit: float  # the earlier of the two below

    @classmethod
    def of(cls, env: HfoEnv) -> _FastLoop:
        """The loop's view of ``env`` (its parameters, geometry, world and players)."""
        params, geometry, world, keeper = env.params, env.geometry, env.world, env.keeper
        p, rules = params.player, params.rules
        return cls(
            params=params,
            geometry=geometry,
            qpos=world.data.qpos,
            qvel=float_view(world.data.qvel),
            ctrl=float_view(world.data.ctrl),
            nstep=env.nstep,
            period=env.period,
            planar=world.planar_ball,
            attacker=_addresses(env.attacker),
            keeper=_addresses(keeper) if keeper is not None else (-1, -1),
            defenders=tuple(_addresses(d) for d in env.defenders),
            ball=(world.ball_qpos_address, world.ball_dof_address),
            keep=behaviours.Goalkeeper(params, geometry),
            mark=behaviours.Defender(params, geometry.goal_centre),
            speed=p.speed,
            standoff=params.offense.approach_distance,
            turn=p.turn_rate,
            reach=p.kickable_distance,
            gap=params.offense.dribble_time,
            catch=params.goalkeeper.catch_distance,
            tackle=params.defender.tackle_distance,
            near_x=geometry.goal_x,
            near_y=geometry.width / 2,
            time_limit=min(rules.untouched_limit, rules.episode_limit),
        )


def _command_fn(player: Any) -> Any:
    """A function ``send(pose, cmd)`` giving ``player`` a field-frame command (vx, vy, wz):
    directly when the fidelity takes field-frame commands, else rotated into the player frame."""
    fast = getattr(player, "command_field", None)
    if fast is not None:
        return lambda pose, cmd: fast(*cmd)

    def send(pose: tuple[float, float, float], cmd: behaviours.Command) -> None:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        player.command(c * cmd[0] + s * cmd[1], -s * cmd[0] + c * cmd[1], cmd[2])

    return send
