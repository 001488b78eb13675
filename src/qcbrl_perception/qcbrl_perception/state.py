"""The paper's soccer state (section 5.1) from one frame's detections, in the robot frame.

dist(Ag,G), ang(Ag,G): the goal centre is the middle of the goal mouth between the two posts;
ang(Ag,OG): the largest part of the mouth not covered by an opponent; dist(Ag,Op): the nearest
defender or goalkeeper. The mouth edges and the blocking discs follow
:mod:`qcbrl_core.domains.soccer.features` (the HFO simulation's features), so cases learned in
simulation read the same on the robot; its ``largest_open_gap`` works in the field frame with the
goal's known position, which a robot does not have, so the gap is computed here from the posts
as seen. The state is the one soccer state of the system,
:class:`qcbrl_core.domains.soccer.state.StateInput` (:data:`NOT_VISIBLE` when nothing is seen).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from qcbrl_core.domains.soccer.features import uncovered
from qcbrl_core.domains.soccer.state import NOT_VISIBLE, StateInput
from qcbrl_perception.detector import (
    OPPONENT_ROLES,
    Detections,
    GoalpostDetection,
    RobotDetection,
    Side,
)

#: Radius of the disc an opponent blocks (body plus ball), as in the HFO features [m].
BLOCKER_RADIUS = 0.19


def goal_mouth(
    left: np.ndarray, right: np.ndarray, post_radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Inner front edges of the two posts (the HFO goal mouth) from their base centres.

    >>> l, r = goal_mouth(np.array([4.55, 1.35]), np.array([4.55, -1.35]), 0.05)
    >>> [round(float(v), 6) for v in (*l, *r)]
    [4.5, 1.3, 4.5, -1.3]
    """
    across = right - left
    span = float(np.hypot(*across))
    if span <= 2 * post_radius:
        return left, right
    u = across / span
    normal = np.array([-u[1], u[0]])
    mid = 0.5 * (left + right)
    if float(normal @ (-mid)) < 0:  # point the normal towards the observer at the origin
        normal = -normal
    shift = post_radius * normal
    return left + post_radius * u + shift, right - post_radius * u + shift


def largest_open_angle(
    left: np.ndarray,
    right: np.ndarray,
    opponents: Sequence[RobotDetection],
    blocker_radius: float = BLOCKER_RADIUS,
) -> float:
    """ang(Ag,OG): the widest part of the mouth from ``right`` to ``left`` no opponent covers.

    An opponent in front of the goal line covers its seen angular extent, at least the disc of
    ``blocker_radius`` around its centre. Returns 0 when the mouth is covered or seen from
    behind the goal line.

    >>> largest_open_angle(np.array([2.0, 1.0]), np.array([2.0, -1.0]), []) == 2 * math.atan(0.5)
    True
    """
    a_left = math.atan2(left[1], left[0])
    a_right = math.atan2(right[1], right[0])
    if a_left <= a_right:
        return 0.0
    gaps = [(a_right, a_left)]
    line = left - right
    for robot in opponents:
        c = np.array(robot.center[:2])
        d = float(np.hypot(*c))
        if d <= 1e-9:
            continue
        # in front of the goal line: on the observer's side of the line through the posts
        cross_robot = line[0] * (c[1] - right[1]) - line[1] * (c[0] - right[0])
        cross_origin = line[0] * (-right[1]) - line[1] * (-right[0])
        margin = blocker_radius * float(np.hypot(*line))
        if np.sign(cross_robot) != np.sign(cross_origin) and abs(cross_robot) > margin:
            continue
        half = max(robot.angular_width / 2.0, math.asin(min(1.0, blocker_radius / d)))
        gaps = uncovered(gaps, robot.bearing - half, robot.bearing + half)
    return max((b - a for a, b in gaps), default=0.0)


def _posts(goalposts: Sequence[GoalpostDetection]) -> tuple[np.ndarray, np.ndarray] | None:
    left = [p for p in goalposts if p.side == Side.LEFT]
    right = [p for p in goalposts if p.side == Side.RIGHT]
    if len(left) != 1 or len(right) != 1:
        return None
    return np.array(left[0].base[:2]), np.array(right[0].base[:2])


def perceived_state(
    detections: Detections, post_radius: float = 0.05, blocker_radius: float = BLOCKER_RADIUS
) -> StateInput:
    """The paper's features from one frame's detections (a plain frame's state: ids 0, no
    ball; :meth:`~qcbrl_core.domains.soccer.state.StateInput.for_decision` gives a decision's).

    The goal is visible when one left and one right post were seen; opponents are the robots
    seen as defenders or goalkeepers.
    """
    opponents = [r for r in detections.robots if r.role in OPPONENT_ROLES]
    if opponents:
        nearest = min(opponents, key=lambda r: r.distance)
        opp_distance, opp_angle = float(nearest.distance), float(nearest.bearing)
    else:
        opp_distance, opp_angle = NOT_VISIBLE.opponent_distance, NOT_VISIBLE.opponent_angle
    posts = _posts(detections.goalposts)
    if posts is None:
        goal = (math.nan, math.nan, math.nan)
    else:
        left, right = goal_mouth(posts[0], posts[1], post_radius)
        centre = 0.5 * (left + right)
        goal = (
            float(np.hypot(*centre)),
            math.atan2(centre[1], centre[0]),
            largest_open_angle(left, right, opponents, blocker_radius),
        )
    return StateInput(
        episode_id=0,
        decision_id=0,
        has_ball=False,
        goal_distance=goal[0],
        goal_angle=goal[1],
        open_goal_angle=goal[2],
        opponent_distance=opp_distance,
        opponent_angle=opp_angle,
        goal_visible=posts is not None,
        opponent_visible=bool(opponents),
    )
