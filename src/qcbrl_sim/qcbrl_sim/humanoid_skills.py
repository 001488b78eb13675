"""HFO skills for walking OP3 robots: MOVE to a pre-kick pose, DRIBBLE, SHOOT, scripted defence.

The fast fidelity's behaviours (:mod:`qcbrl_sim.behaviours`) drive holonomic bodies that
kick the ball from anywhere within ``kickable_distance``. A humanoid is different: it walks
fastest forwards (sideways at 0.08 m/s at most), kicks only a ball lying in front of a foot, and
the ball leaves along its heading. So, on plain floats:

* **MOVE** walks to the *pre-kick pose* behind the ball, lined up with the target (the goal
  centre): the torso ``prekick_x`` behind and ``prekick_y`` beside the ball, facing the target.
  Far away it turns towards the waypoint and walks forwards; within ``slow_radius`` it turns to
  the target heading and steps omnidirectionally at ``near_speed``. A robot on the wrong side of
  the ball walks round it (a waypoint beside the ball) instead of through it.
* The agent **decides** only when the ball is in the *control zone* (ahead of the feet, at rest
  or slow, robot not kicking): :func:`in_control_zone`. First the robot **LOOKs** at the goal,
  as a real robot does before it decides: it stops, raises its head to ``look_tilt`` and pans it
  towards the goal centre (from its own pose: a robot's localisation), and after ``look_s``
  (head and gait at rest, the ball slower than ``decision_ball_speed``) the decision is due, so
  the decision frame shows the goal. So the attacker decides again after every touch while the
  ball is at its feet, HFO's rhythm: many decisions per episode.
* **SHOOT** re-aligns to the shot bearing (the same pre-kick approach), stops, then kicks; the
  controller lets the gait ramp down before the weight shift (see ``Op3Controller.start_kick``).
* **DRIBBLE** is one short push: it aligns to the dribble bearing with the ball centred, then
  walks into the ball with small steps, steering to keep it between the feet, and stops at the
  first touch (the ball rolls faster than ``dribble_touch_speed``) or once the ball or the robot
  has moved ``dribble_distance``; on the turf (``turf_deceleration``) the ball stops within
  ~0.25 m of where it lay.
* **Defender**: marks the goal: stands on the line from the ball to the goal centre,
  ``mark_distance`` in front of the ball (never nearer the goal than ``mark_goal_distance``), so
  that a shot has to pass it; it goes for the ball (its interception point) only when the ball
  is within ``engage_distance`` of it; while the ball rolls faster than ``control_ball_speed``
  it holds still (no walking robot reacts to a shot). Turn and walk when far, face the ball near.
  **Goalkeeper**: keep between ball and goal (``behaviours.goalkeeper_target``), side-stepping
  when the target is close, turning and walking when it is far.

Every command is ``(vx, vy, wz)`` in the robot frame, for ``Op3Player.command``. Pure: no MuJoCo.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

from qcbrl_core.domains.soccer.params import HfoParams
from qcbrl_core.domains.soccer.rules import FieldGeometry
from qcbrl_sim import behaviours
from qcbrl_sim.head_scan import HeadScan

Vec = tuple[float, float]
Pose = tuple[float, float, float]
Command = tuple[float, float, float]
_TURN = 2.0 * math.pi


class SkilledPlayer(Protocol):
    """What the skills use of a walking robot (``qcbrl_sim.humanoid_players.Op3Player``)."""

    def pose(self) -> tuple[float, float, float]:
        """Field-frame (x, y, yaw)."""

    def command(self, vx: float, vy: float, wz: float) -> None:
        """Planar velocity command in the player frame."""

    def kick(self, direction: float, power: float) -> bool:
        """Start a kick towards ``direction``; False when it cannot."""

    def look(self, pan: float, tilt: float) -> None:
        """Point the head."""

    def look_ahead(self) -> None:
        """Back to the walking head pose."""

    @property
    def fallen(self) -> bool:
        """True while fallen."""

    @property
    def standing(self) -> bool:
        """True when the gait has come to rest."""

    @property
    def kicking(self) -> bool:
        """True during a kick."""


@dataclass(frozen=True)
class SoccerSkillParams:
    """Humanoid HFO skill parameters (qcbrl_sim/data/humanoid.yaml ``soccer``); m, s, rad, m/s,
    rad/s.

    Attributes:
        behaviour_period: skills and rules run this often (simulated s; a multiple of the
            world's nominal timestep).
        prekick_x: ball centre ahead of the torso in the pre-kick pose.
        prekick_y: ball centre beside the torso (in front of the kicking foot).
        control_x_min, control_x_max: the control zone, ball ahead of the torso...
        control_y: ...and at most this far aside.
        control_ball_speed: ...and rolling slower than this.
        approach_speed: forward walking speed far from the pre-kick pose.
        near_speed: omnidirectional speed within ``slow_radius``.
        slow_radius: distance to the pre-kick pose below which the robot steps omnidirectionally.
        position_gain: 1/s, near-pose velocity per metre of position error.
        turn_gain: 1/s, turn rate per radian of heading error.
        max_turn: turn rate limit.
        walk_turn_limit: heading error above which the robot turns on the spot before walking.
        detour: lateral offset of the waypoint that leads round the ball.
        align_tolerance: heading error at which SHOOT kicks.
        kick_position_tolerance: pre-kick position error at which SHOOT kicks.
        kick_x_min, kick_x_max, kick_y_max: SHOOT kicks a ball this far ahead and aside (robot
            frame; where the bench's kicks travel furthest)...
        kick_ball_speed: ...lying still (slower than this), from standing.
        shoot_timeout: after this long aligning SHOOT kicks as soon as the ball is kickable
            (and gives up 4 s later).
        dribble_align_tolerance: heading error at which DRIBBLE starts walking.
        dribble_speed: forward speed while dribbling.
        dribble_distance: one DRIBBLE is a push: it stops walking once the ball has moved this
            far from where it lay at the decision (or the robot has walked this far); the
            gait's ramp-down adds a few cm, see ``tests/sim/test_humanoid_rhythm.py``.
        dribble_timeout: a DRIBBLE ends after this long.
        dribble_touch_speed: ...or as soon as a foot has sent the ball rolling faster than this
            (m/s; one touch per DRIBBLE; 0: no such end).
        dribble_lost_x: a DRIBBLE ends when the ball gets this far ahead of the torso.
        defender_speed, keeper_speed: walking speeds of the scripted defence.
        keeper_hold_ball_speed: the goalkeeper holds its place while the ball rolls faster than
            this (a walking OP3 cannot react to a shot; ``.inf`` disables the rule).
        defence_near: within this distance of its target a defender faces the ball and steps.
        look_s: the LOOK before a decision lasts at least this long (head raised and panned,
            gait at rest), s.
        look_tilt: head tilt of the LOOK (negative down; the walking head is ``gait.head_tilt``).
        mark_distance: the defender marks this far in front of the ball, towards the goal...
        mark_goal_distance: ...but never nearer the goal centre than this...
        engage_distance: ...and goes for the ball when it is this close to the defender.
        shot_speed: a ball leaving the attacker faster than this (m/s) is a shot, slower a
            DRIBBLE push; ``qcbrl system`` gives it to the referee (its ``shot_speed``, 2 m/s
            for the fast world's kicks) in a humanoid run.
        max_back_step: the attacker steps back to a target at most this far behind it (m);
            farther it turns and walks there (it stood stuck before a detour waypoint behind it).
        look_entry_margin: MOVE starts the LOOK only with the ball this much further inside
            the zone's sides than ``control_y`` (m), so the stop does not push it out.
        decision_ball_speed: the decision comes once the ball at the feet rolls slower than
            this (m/s), so a DRIBBLE's touch has ended before the next decision.
        turf_deceleration: m/s^2 a rolling ball loses on the humanoid field's turf
            (``humanoid_players.TurfResistance``; 0: only MuJoCo's rolling friction).

    The humanoid task's HFO values (start ranges, shot noise, capture distances, rules, ball)
    are not here but in the ``hfo`` section of qcbrl_sim/data/humanoid.yaml
    (``HumanoidParams.hfo``).
    """

    behaviour_period: float = 0.1
    prekick_x: float = 0.16
    prekick_y: float = 0.045
    control_x_min: float = 0.08
    control_x_max: float = 0.26
    control_y: float = 0.11
    control_ball_speed: float = 0.3
    approach_speed: float = 0.18
    near_speed: float = 0.07
    slow_radius: float = 0.3
    position_gain: float = 1.5
    turn_gain: float = 2.0
    max_turn: float = 0.7
    walk_turn_limit: float = 0.9
    detour: float = 0.3
    align_tolerance: float = 0.12
    kick_position_tolerance: float = 0.04
    kick_x_min: float = 0.12
    kick_x_max: float = 0.2
    kick_y_max: float = 0.09
    kick_ball_speed: float = 0.05
    shoot_timeout: float = 8.0
    dribble_align_tolerance: float = 0.3
    dribble_speed: float = 0.12
    dribble_distance: float = 0.5
    dribble_timeout: float = 6.0
    dribble_touch_speed: float = 0.0
    dribble_lost_x: float = 0.4
    defender_speed: float = 0.1
    keeper_speed: float = 0.1
    keeper_hold_ball_speed: float = 0.3
    defence_near: float = 0.4
    look_s: float = 0.4
    look_tilt: float = -0.2
    mark_distance: float = 3.0
    mark_goal_distance: float = 1.2
    engage_distance: float = 0.6
    shot_speed: float = 0.5
    decision_ball_speed: float = 0.3
    look_entry_margin: float = 0.0
    max_back_step: float = math.inf
    turf_deceleration: float = 0.0


def wrap(angle: float) -> float:
    """Angle wrapped to [-pi, pi].

    >>> round(wrap(3 * math.pi / 2), 6)
    -1.570796
    """
    return math.remainder(angle, _TURN)


def to_robot(pose: Pose, point: Vec) -> Vec:
    """Field point in the robot's heading frame (x forwards, y left).

    >>> [round(v, 6) for v in to_robot((1.0, 0.0, math.pi / 2), (1.0, 1.0))]
    [1.0, 0.0]
    """
    dx, dy = point[0] - pose[0], point[1] - pose[1]
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return (c * dx + s * dy, -s * dx + c * dy)


def _clip(v: float, limit: float) -> float:
    return limit if v > limit else -limit if v < -limit else v


def in_control_zone(pose: Pose, ball: Vec, ball_vel: Vec, p: SoccerSkillParams) -> bool:
    """True when the ball lies ahead of the feet, slow enough to be played (HFO's "controls").

    >>> p = SoccerSkillParams()
    >>> in_control_zone((0.0, 0.0, 0.0), (0.16, 0.04), (0.0, 0.0), p)
    True
    >>> in_control_zone((0.0, 0.0, 0.0), (-0.16, 0.0), (0.0, 0.0), p)
    False
    """
    x, y = to_robot(pose, ball)
    return (
        p.control_x_min <= x <= p.control_x_max
        and abs(y) <= p.control_y
        and math.hypot(*ball_vel) < p.control_ball_speed
    )


def _in_look_zone(pose: Pose, ball: Vec, p: SoccerSkillParams) -> bool:
    """The control zone widened by a few centimetres (the LOOK's hysteresis)."""
    x, y = to_robot(pose, ball)
    return p.control_x_min - 0.03 <= x <= p.control_x_max + 0.06 and abs(y) <= p.control_y + 0.04


def prekick_pose(ball: Vec, bearing: float, side: float, p: SoccerSkillParams) -> Pose:
    """Torso pose that puts the ball ``prekick_x`` ahead and ``side * prekick_y`` to the left,
    facing ``bearing`` (``side`` +1: left foot, -1: right foot, 0: centred).

    >>> [round(v, 3) for v in prekick_pose((1.0, 0.0), 0.0, 1.0, SoccerSkillParams())]
    [0.84, -0.045, 0.0]
    """
    c, s = math.cos(bearing), math.sin(bearing)
    ox, oy = p.prekick_x, side * p.prekick_y
    return (ball[0] - (c * ox - s * oy), ball[1] - (s * ox + c * oy), bearing)


def walk_to(
    pose: Pose,
    target: Vec,
    face: float,
    speed: float,
    near_speed: float,
    near: float,
    p: SoccerSkillParams,
    max_back: float = math.inf,
) -> Command:
    """Walk to ``target`` and end facing field bearing ``face``.

    Beyond ``near`` (or with the target more than ``max_back`` behind: an OP3 barely walks
    backwards, -0.1 m/s gives -0.02) the robot turns towards the target and walks forwards (on
    the spot while the heading error exceeds ``walk_turn_limit``); within it, it turns to
    ``face`` and steps omnidirectionally, proportionally to the error (``position_gain``):
    forwards at most ``speed``, backwards and sideways at most ``near_speed``.
    """
    ex, ey = to_robot(pose, target)
    d = math.hypot(ex, ey)
    if d > near or ex < -max_back:
        err = math.atan2(ey, ex)
        wz = _clip(p.turn_gain * err, p.max_turn)
        if abs(err) > p.walk_turn_limit:
            return (0.0, 0.0, wz)
        return (speed * math.cos(err) ** 2, 0.0, wz)
    wz = _clip(p.turn_gain * wrap(face - pose[2]), p.max_turn)
    vx = min(max(p.position_gain * ex, -near_speed), max(speed, near_speed))
    vy = _clip(p.position_gain * ey, near_speed)
    return (vx, vy, wz)


def approach_target(
    pose: Pose, ball: Vec, bearing: float, side: float, p: SoccerSkillParams
) -> Vec:
    """Where to walk now on the way to the pre-kick pose: the pose itself, or a waypoint beside
    the ball when the robot is level with or ahead of it (so it walks round, not through it)."""
    tx, ty, _ = prekick_pose(ball, bearing, side, p)
    c, s = math.cos(bearing), math.sin(bearing)
    rx, ry = pose[0] - ball[0], pose[1] - ball[1]
    along = c * rx + s * ry  # > 0: the robot is on the target's side of the ball
    across = -s * rx + c * ry
    if along > -0.6 * p.prekick_x and math.hypot(rx, ry) < 0.6 + p.detour:
        sgn = 1.0 if across >= 0.0 else -1.0
        # The waypoint lies well behind the switching line (1.5 vs 0.6 prekick_x), so a robot
        # that stops a little short of it (small steps barely move an OP3) still switches.
        back = 1.5 * p.prekick_x
        return (
            ball[0] - c * back - s * sgn * p.detour,
            ball[1] - s * back + c * sgn * p.detour,
        )
    return (tx, ty)


def approach(
    pose: Pose,
    ball: Vec,
    bearing: float,
    side: float,
    p: SoccerSkillParams,
    ball_vel: Vec = (0.0, 0.0),
) -> Command:
    """MOVE: walk to the pre-kick pose behind ``ball`` facing ``bearing``, slowing near it.

    The pose is taken behind where a ball rolling faster than ``control_ball_speed`` will be.
    """
    if math.hypot(*ball_vel) > p.control_ball_speed:
        ball = behaviours.intercept_point((pose[0], pose[1]), p.approach_speed, ball, ball_vel)
    target = approach_target(pose, ball, bearing, side, p)
    return walk_to(
        pose, target, bearing, p.approach_speed, p.near_speed, p.slow_radius, p, p.max_back_step
    )


def kick_side(pose: Pose, ball: Vec) -> float:
    """+1 (left foot) when the ball lies left of the robot's heading, else -1 (right foot)."""
    return 1.0 if to_robot(pose, ball)[1] >= 0.0 else -1.0


class Skill(enum.Enum):
    """What the humanoid attacker is doing."""

    MOVE = "move"
    LOOK = "look"
    SHOOT = "shoot"
    KICKING = "kicking"
    DRIBBLE_ALIGN = "dribble_align"
    DRIBBLE = "dribble"


class HumanoidOffense:
    """The attacker's skill state machine: MOVE until the ball is controlled, then the action.

    Args:
        params: skill parameters.
        goal: field point MOVE lines the pre-kick pose up with (the goal centre).
    """

    def __init__(self, params: SoccerSkillParams, goal: Vec) -> None:
        self.p = params
        self.goal = goal
        self.reset()

    def reset(self) -> None:
        """Forget any running action (episode start)."""
        self.skill = Skill.MOVE
        self.bearing = 0.0
        self.power = 0.0
        self.side = 1.0
        self.elapsed = 0.0
        self.start: Vec = (0.0, 0.0)
        self.ball_start: Vec = (0.0, 0.0)
        self.kicks = 0
        self.head: tuple[float, float] | None = None  # (pan, tilt) of a LOOK

    def look_pan(self, pose: Pose) -> float:
        """Head pan (robot frame, left positive) that centres the goal in view."""
        return wrap(math.atan2(self.goal[1] - pose[1], self.goal[0] - pose[0]) - pose[2])

    def begin(self, action: int, bearing: float, power: float, pose: Pose, ball: Vec) -> None:
        """Start DRIBBLE or SHOOT towards field bearing ``bearing`` (``power`` m/s for SHOOT)."""
        self.bearing, self.power, self.elapsed = bearing, power, 0.0
        self.ball_start = ball
        self.head = None
        if action == behaviours.SHOOT:
            self.skill = Skill.SHOOT
            self.side = kick_side(pose, ball)
        else:
            self.skill = Skill.DRIBBLE_ALIGN
            self.side = 0.0

    @property
    def busy(self) -> bool:
        """True while an action runs (no decision is due)."""
        return self.skill not in (Skill.MOVE, Skill.LOOK)

    def looked(self, standing: bool) -> bool:
        """True once the LOOK before a decision is done (head raised ``look_s``, at rest)."""
        return self.skill is Skill.LOOK and standing and self.elapsed >= self.p.look_s

    def tick(
        self, pose: Pose, ball: Vec, ball_vel: Vec, kicking: bool, standing: bool, dt: float
    ) -> tuple[Command, bool]:
        """One behaviour period: the robot-frame command and whether to start the kick now.

        Args:
            pose: attacker pose.
            ball, ball_vel: ball position and velocity.
            kicking: the controller is executing a kick.
            standing: the gait has come to rest (a kick starts from standing).
            dt: behaviour period, s.
        """
        p = self.p
        self.elapsed += dt
        if self.skill is Skill.KICKING:
            if kicking:
                return (0.0, 0.0, 0.0), False
            self.skill = Skill.MOVE
        if self.skill is Skill.LOOK:
            # While the gait comes to rest the ball may roll on a little (a looser zone); at
            # rest, after look_s, it must lie in the control zone, else the robot moves again.
            strict = in_control_zone(pose, ball, ball_vel, p)
            settled = standing and self.elapsed >= p.look_s
            if (strict or not settled) and _in_look_zone(pose, ball, p):
                self.head = (self.look_pan(pose), p.look_tilt)
                return (0.0, 0.0, 0.0), False
            self.skill, self.head = Skill.MOVE, None  # the ball got away while looking
        if self.skill is Skill.SHOOT:
            return self._shoot(pose, ball, ball_vel, standing)
        if self.skill in (Skill.DRIBBLE_ALIGN, Skill.DRIBBLE) and self._pushed(ball, ball_vel):
            self.skill = Skill.MOVE  # one touch per DRIBBLE (aligning may give it too)
        if self.skill is Skill.DRIBBLE_ALIGN:
            aligned = (
                abs(wrap(self.bearing - pose[2])) < p.dribble_align_tolerance
                and abs(to_robot(pose, ball)[1]) < p.prekick_y
            )
            if aligned and in_control_zone(pose, ball, ball_vel, p):
                self.skill, self.elapsed, self.start = Skill.DRIBBLE, 0.0, (pose[0], pose[1])
            elif self.elapsed > p.dribble_timeout:
                self.skill = Skill.MOVE
            else:
                return approach(pose, ball, self.bearing, 0.0, p), False
        if self.skill is Skill.DRIBBLE:
            bx, by = to_robot(pose, ball)
            walked = math.hypot(pose[0] - self.start[0], pose[1] - self.start[1])
            lost = bx > p.dribble_lost_x or bx < 0.0 or abs(by) > p.control_y
            if walked >= p.dribble_distance or lost or self.elapsed > p.dribble_timeout:
                self.skill = Skill.MOVE
            else:
                # Steer by turning only: towards the bearing, and towards the ball when it drifts
                # aside (lateral steps would sweep it away with a foot).
                err = wrap(self.bearing - pose[2]) + math.atan2(by, max(bx, 0.05))
                wz = _clip(p.turn_gain * err, p.max_turn)
                return (p.dribble_speed, 0.0, wz), False
        entry = abs(to_robot(pose, ball)[1]) <= p.control_y - p.look_entry_margin
        if not kicking and entry and in_control_zone(pose, ball, ball_vel, p):
            # The agent decides next: stop and look at the goal first. (Only with the ball well
            # inside the zone: at its edge, the last steps of the stop pushed it out again,
            # and the robot went LOOK, MOVE, LOOK... without a decision for tens of seconds.)
            self.skill, self.elapsed = Skill.LOOK, 0.0
            self.head = (self.look_pan(pose), p.look_tilt)
            return (0.0, 0.0, 0.0), False
        goal_bearing = math.atan2(self.goal[1] - ball[1], self.goal[0] - ball[0])
        return approach(pose, ball, goal_bearing, kick_side(pose, ball), p, ball_vel), False

    def _pushed(self, ball: Vec, ball_vel: Vec) -> bool:
        """The DRIBBLE's touch has happened: the ball moved ``dribble_distance`` from where it
        lay at the decision, or a foot sent it rolling faster than ``dribble_touch_speed``."""
        p = self.p
        moved = math.hypot(ball[0] - self.ball_start[0], ball[1] - self.ball_start[1])
        touched = p.dribble_touch_speed > 0.0 and math.hypot(*ball_vel) > p.dribble_touch_speed
        return moved >= p.dribble_distance or touched

    def _shoot(self, pose: Pose, ball: Vec, ball_vel: Vec, standing: bool) -> tuple[Command, bool]:
        """Align to the shot bearing in the pre-kick pose, stop, kick a ball at rest."""
        p = self.p
        tx, ty, _ = prekick_pose(ball, self.bearing, self.side, p)
        err = abs(wrap(self.bearing - pose[2]))
        off = math.hypot(tx - pose[0], ty - pose[1])
        bx, by = to_robot(pose, ball)
        late = self.elapsed > p.shoot_timeout
        kickable = p.kick_x_min <= bx <= p.kick_x_max and abs(by) <= p.kick_y_max
        if (err < p.align_tolerance and off < p.kick_position_tolerance) or (late and kickable):
            # Stop first: the kick starts from standing with the ball at rest in front of a foot.
            if standing and kickable and math.hypot(*ball_vel) < p.kick_ball_speed:
                self.skill = Skill.KICKING
                self.kicks += 1
                return (0.0, 0.0, 0.0), True
            if not standing or math.hypot(*ball_vel) >= p.kick_ball_speed:
                return (0.0, 0.0, 0.0), False
        if self.elapsed > p.shoot_timeout + 4.0:
            self.skill = Skill.MOVE
        return approach(pose, ball, self.bearing, self.side, p, ball_vel), False


def mark_point(ball: Vec, goal: Vec, p: SoccerSkillParams) -> Vec:
    """Where a marking defender stands: on the ball-goal line, ``mark_distance`` in front of the
    ball, at least ``mark_goal_distance`` from the goal centre.

    >>> p = SoccerSkillParams(mark_distance=1.0, mark_goal_distance=0.8)
    >>> [round(v, 3) for v in mark_point((2.0, 0.0), (4.5, 0.0), p)]
    [3.0, 0.0]
    >>> [round(v, 3) for v in mark_point((4.0, 0.0), (4.5, 0.0), p)]
    [3.7, 0.0]
    """
    dx, dy = goal[0] - ball[0], goal[1] - ball[1]
    d = math.hypot(dx, dy)
    if d < 1e-6:
        return ball
    along = min(p.mark_distance, d - p.mark_goal_distance)
    return (ball[0] + along * dx / d, ball[1] + along * dy / d)


def defender_command(
    pose: Pose, ball: Vec, ball_vel: Vec, p: SoccerSkillParams, goal: Vec = (4.5, 0.0)
) -> Command:
    """Defender: mark the goal (:func:`mark_point`), go for a ball within ``engage_distance``;
    hold still while the ball rolls fast (a shot is too quick for a walking robot)."""
    if math.hypot(*ball_vel) >= p.control_ball_speed:
        # A walking OP3 cannot react to a shot or a dribble touch in time: it holds its place.
        return (0.0, 0.0, 0.0)
    face = math.atan2(ball[1] - pose[1], ball[0] - pose[0])
    if math.hypot(ball[0] - pose[0], ball[1] - pose[1]) < p.engage_distance:
        target = behaviours.intercept_point((pose[0], pose[1]), p.defender_speed, ball, ball_vel)
    else:
        target = mark_point(ball, goal, p)
    return walk_to(pose, target, face, p.defender_speed, p.near_speed, p.defence_near, p)


def goalkeeper_command(
    pose: Pose,
    ball: Vec,
    ball_vel: Vec,
    hfo: HfoParams,
    geometry: FieldGeometry,
    p: SoccerSkillParams,
) -> Command:
    """Goalkeeper: keep between ball and goal (rush a close ball), facing the ball; hold still
    while the ball rolls faster than ``keeper_hold_ball_speed``."""
    if math.hypot(*ball_vel) >= p.keeper_hold_ball_speed:
        return (0.0, 0.0, 0.0)
    target, _, _ = behaviours.goalkeeper_target(pose, ball, ball_vel, hfo, geometry)
    face = math.atan2(ball[1] - pose[1], ball[0] - pose[0])
    return walk_to(pose, target, face, p.keeper_speed, p.near_speed, p.defence_near, p)


class HumanoidTeamSkills:
    """The skills of every OP3 of an HFO scene, run once per behaviour period by ``HfoEnv``.

    Args:
        attacker, goalkeeper, defenders: the scene's ``Op3Player`` objects (keeper may be None).
        hfo: HFO parameters (goalkeeper positioning).
        geometry: the field.
        params: skill parameters.
        nominal_timestep: the world's nominal step (``physics.timestep``), s.
        scan: looking for the ball (:mod:`qcbrl_sim.head_scan`): while the attacker MOVEs and
            ``ball_seen()`` says the ball is not in view, its head scans; ``None`` (default):
            the walking head throughout, as before.
        ball_seen: whether the attacker sees the ball now (its perception, or in the
            simulation :func:`qcbrl_sim.head_scan.ball_in_view`); needed with ``scan``.
    """

    def __init__(
        self,
        attacker: SkilledPlayer,
        goalkeeper: SkilledPlayer | None,
        defenders: Sequence[SkilledPlayer],
        hfo: HfoParams,
        geometry: FieldGeometry,
        params: SoccerSkillParams,
        nominal_timestep: float,
        scan: HeadScan | None = None,
        ball_seen: Callable[[], bool] | None = None,
    ) -> None:
        if scan is not None and ball_seen is None:
            raise ValueError("a head scan needs ball_seen (whether the ball is in view)")
        self.scan, self.ball_seen = scan, ball_seen
        self.attacker, self.keeper, self.defenders = attacker, goalkeeper, list(defenders)
        self.hfo = hfo
        self.geometry, self.p = geometry, params
        self.nstep = max(1, round(params.behaviour_period / nominal_timestep))
        self.period = self.nstep * nominal_timestep
        self.offense = HumanoidOffense(params, geometry.goal_centre)

    def reset(self) -> None:
        """Episode start: no action running."""
        self.offense.reset()
        if self.scan is not None:
            self.scan.reset()

    def begin(self, action: int, bearing: float, power: float, ball: Vec) -> None:
        """The agent chose ``action`` (DRIBBLE or SHOOT) towards ``bearing``."""
        self.offense.begin(action, bearing, power, self.attacker.pose(), ball)

    def control(self, ball: Vec, ball_vel: Vec) -> bool:
        """Command every robot for the next period; True if the attacker's kick started."""
        att = self.attacker
        pose = att.pose()
        cmd, kick = self.offense.tick(
            pose,
            ball,
            ball_vel,
            att.kicking,
            att.standing,
            self.period,
        )
        kicked = False
        if kick:
            kicked = att.kick(self.offense.bearing, self.offense.power)
            if not kicked:  # the ball moved out of the kick zone at the last moment
                self.offense.skill = Skill.SHOOT
        else:
            att.command(*cmd)
        head = self.offense.head
        if self.scan is not None:
            if head is None and self.offense.skill is Skill.MOVE:
                head = self.scan.update(self.period, self.ball_seen())  # type: ignore[misc]
            else:
                self.scan.reset()  # a LOOK or an action points the head itself
        if head is None:
            att.look_ahead()
        else:
            att.look(*head)
        if self.keeper is not None:
            kp = self.keeper.pose()
            self.keeper.command(
                *goalkeeper_command(kp, ball, ball_vel, self.hfo, self.geometry, self.p)
            )
        goal = self.geometry.goal_centre
        for d in self.defenders:
            d.command(*defender_command(d.pose(), ball, ball_vel, self.p, goal))
        return kicked

    def decision_ready(self, ball: Vec, ball_vel: Vec) -> bool:
        """True when the attacker controls the ball, has looked at the goal, the ball has come
        to rest at its feet (slower than ``decision_ball_speed``) and no action runs."""
        att = self.attacker
        if att.kicking or att.fallen or not self.offense.looked(att.standing):
            return False
        if math.hypot(*ball_vel) >= self.p.decision_ball_speed:
            return False  # still rolling from the last touch: keep looking
        return in_control_zone(att.pose(), ball, ball_vel, self.p)
