"""Half Field Offense rules on plain data, shared by the HFO environment and the referee node.

Field frame: origin at the centre spot, +x towards the attacked goal (goal line at
``x = length / 2``), +y to the left; the attacked half is ``x >= 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np


class Outcome(IntEnum):
    """Episode outcome, values as in the HighLevelAction / EpisodeStatus messages."""

    NONE = 0
    GOAL = 1
    CAPTURED_BY_DEFENSE = 2
    OUT_OF_BOUNDS = 3
    OUT_OF_TIME = 4


@dataclass(frozen=True)
class FieldGeometry:
    """RoboCup Humanoid KidSize field and goal (m)."""

    length: float = 9.0
    width: float = 6.0
    goal_width: float = 2.6
    goal_height: float = 1.2
    goal_depth: float = 0.6
    post_radius: float = 0.05
    ball_radius: float = 0.07

    @property
    def goal_x(self) -> float:
        """x of the attacked goal line."""
        return self.length / 2.0

    @property
    def goal_centre(self) -> tuple[float, float]:
        """Centre of the attacked goal mouth."""
        return (self.goal_x, 0.0)

    @property
    def posts(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Inner edges of the left (+y) and right (-y) posts on the goal line."""
        half = self.goal_width / 2.0
        return ((self.goal_x, half), (self.goal_x, -half))


@dataclass(frozen=True)
class PlaySnapshot:
    """What the rules need to know at one instant.

    Attributes:
        ball: ball centre (x, y, z) in the field frame.
        defense_controls: a defender or the goalkeeper controls (has caught) the ball.
        since_touch: seconds since the offense last touched the ball.
        elapsed: seconds since the episode started.
        ball_before: where the ball was at the previous check (``None``: unknown); a ball whose
            path from there crossed the goal line between the posts is a goal even if it
            bounced out of the net before this check.
    """

    ball: tuple[float, float, float]
    defense_controls: bool
    since_touch: float
    elapsed: float
    ball_before: tuple[float, float, float] | None = None

    def numbers(self) -> list[float]:
        """Every number of the snapshot (for a finiteness check of data from outside)."""
        return [self.since_touch, self.elapsed, *self.ball, *(self.ball_before or ())]


def ball_in_goal(ball: tuple[float, float, float], geometry: FieldGeometry) -> bool:
    """True when the whole ball is over the goal line, between the posts and under the bar."""
    x, y, z = ball
    r = geometry.ball_radius
    half = geometry.goal_width / 2.0
    return (
        x > geometry.goal_x + r
        and abs(y) < half
        and z < geometry.goal_height - r
        and x < geometry.goal_x + geometry.goal_depth + r
    )


def crossed_goal_line(
    before: tuple[float, float, float],
    after: tuple[float, float, float],
    geometry: FieldGeometry,
) -> bool:
    """True when the straight path ``before`` -> ``after`` took the whole ball over the goal line
    between the posts and under the bar.

    >>> crossed_goal_line((4.3, 0.0, 0.07), (5.3, 0.2, 0.07), FieldGeometry())
    True
    >>> crossed_goal_line((4.3, 1.2, 0.07), (5.3, 2.2, 0.07), FieldGeometry())
    False
    """
    line = geometry.goal_x + geometry.ball_radius
    if not (before[0] <= line < after[0]):
        return False
    t = (line - before[0]) / (after[0] - before[0])
    y = before[1] + t * (after[1] - before[1])
    z = before[2] + t * (after[2] - before[2])
    return abs(y) < geometry.goal_width / 2 and z < geometry.goal_height - geometry.ball_radius


def ball_out_of_bounds(ball: tuple[float, float, float], geometry: FieldGeometry) -> bool:
    """True when the whole ball has left the attacked half field and is not a goal."""
    x, y, _ = ball
    r = geometry.ball_radius
    if x < -r or abs(y) > geometry.width / 2.0 + r:
        return True
    return x > geometry.goal_x + r and not ball_in_goal(ball, geometry)


def judge(
    state: PlaySnapshot,
    geometry: FieldGeometry = FieldGeometry(),
    untouched_limit: float = 8.0,
    episode_limit: float = 40.0,
) -> Outcome:
    """Decide the HFO outcome of ``state`` (``Outcome.NONE`` while play goes on).

    Precedence: GOAL, CAPTURED_BY_DEFENSE, OUT_OF_BOUNDS, OUT_OF_TIME.

    >>> judge(PlaySnapshot((4.7, 0.0, 0.07), False, 0.5, 3.0))
    <Outcome.GOAL: 1>
    >>> judge(PlaySnapshot((4.7, 2.0, 0.07), False, 0.5, 3.0))
    <Outcome.OUT_OF_BOUNDS: 3>
    """
    if ball_in_goal(state.ball, geometry) or (
        state.ball_before is not None and crossed_goal_line(state.ball_before, state.ball, geometry)
    ):
        return Outcome.GOAL
    if state.defense_controls:
        return Outcome.CAPTURED_BY_DEFENSE
    if ball_out_of_bounds(state.ball, geometry):
        return Outcome.OUT_OF_BOUNDS
    if state.since_touch > untouched_limit or state.elapsed > episode_limit:
        return Outcome.OUT_OF_TIME
    return Outcome.NONE


def segment_point_distance(
    a: tuple[float, float], b: tuple[float, float], p: tuple[float, float]
) -> float:
    """Distance from point ``p`` to the segment ``a``-``b`` (an analytic interception check).

    >>> segment_point_distance((0.0, 0.0), (2.0, 0.0), (1.0, 0.5))
    0.5
    """
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    den = dx * dx + dy * dy
    t = 0.0 if den == 0.0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / den))
    return math.hypot(ax + t * dx - p[0], ay + t * dy - p[1])


def near_miss(
    shot_from: tuple[float, float],
    ball: tuple[float, float],
    outcome: Outcome,
    geometry: FieldGeometry = FieldGeometry(),
    margin: float = 0.5,
) -> bool:
    """A shot that nearly scored: it crossed the goal line within ``margin`` outside a post,
    or stopped on the goal's axis less than ``margin`` short of the line.

    "Crossed" is the whole ball over the line (its centre beyond it by the ball's radius, as for
    a goal or an out of bounds); a ball that stopped on the line between the posts, its centre
    just past it but not wholly over, stopped short: a near miss (a slow humanoid shot does).

    Args:
        shot_from: where the ball was kicked.
        ball: where the ball ended (or where it was when the episode ended).
        outcome: the episode's outcome; a GOAL is never a near miss.
        geometry: the field.
        margin: metres.

    >>> near_miss((3.0, 0.0), (4.8, 1.6), Outcome.OUT_OF_BOUNDS)
    True
    >>> near_miss((3.0, 0.0), (4.8, 2.5), Outcome.OUT_OF_BOUNDS)
    False
    >>> near_miss((3.0, 0.0), (4.53, 0.3), Outcome.OUT_OF_TIME)  # on the line, not over it
    True
    """
    if outcome == Outcome.GOAL:
        return False
    half = geometry.goal_width / 2.0
    gx = geometry.goal_x
    sx, sy = shot_from
    bx, by = ball
    if bx > gx + geometry.ball_radius and bx != sx:
        # Where the shot line crossed the goal line.
        y_line = sy + (by - sy) * (gx - sx) / (bx - sx) if bx > sx else by
        return half <= abs(y_line) <= half + margin
    return gx - margin <= bx and abs(by) < half


@dataclass(frozen=True)
class StartLayout:
    """A random HFO start: ball, attacker pose (x, y, yaw) and defence poses."""

    ball: tuple[float, float]
    offense: tuple[float, float, float]
    goalkeeper: tuple[float, float, float] | None
    defenders: tuple[tuple[float, float, float], ...]


def random_start(
    rng: np.random.Generator,
    n_defenders: int,
    with_goalkeeper: bool,
    ball_x: tuple[float, float] = (0.3, 1.2),
    ball_y: tuple[float, float] = (-2.0, 2.0),
    offense_behind: float = 0.4,
    keeper_jitter: float = 0.3,
    defender_x: tuple[float, float] = (2.0, 3.6),
    defender_y: tuple[float, float] = (-1.5, 1.5),
    geometry: FieldGeometry = FieldGeometry(),
) -> StartLayout:
    """Draw a start like HFO's: the ball near the half-way line at a random lateral position,
    the attacker just behind it, the goalkeeper on its line and defenders between ball and goal.
    """
    u = rng.random(2 + 2 * n_defenders + 1).tolist()  # one draw for the whole layout
    bx, by = _lerp(ball_x, u[0]), _lerp(ball_y, u[1])
    offense = (bx - offense_behind, by, 0.0)
    keeper = None
    if with_goalkeeper:
        keeper = (geometry.goal_x - 0.3, _lerp((-keeper_jitter, keeper_jitter), u[2]), math.pi)
    defenders = tuple(
        [
            (_lerp(defender_x, u[3 + 2 * i]), _lerp(defender_y, u[4 + 2 * i]), math.pi)
            for i in range(n_defenders)
        ]
    )
    return StartLayout(ball=(bx, by), offense=offense, goalkeeper=keeper, defenders=defenders)


def _lerp(r: tuple[float, float], v: float) -> float:
    """The point a fraction ``v`` of the way through the interval ``r``."""
    return float(r[0] + (r[1] - r[0]) * v)
