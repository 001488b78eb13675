"""The HFO state features of the paper's section 5.1.1, numeric and normalised.

dist(Ag,G) and ang(Ag,G): distance and bearing (relative to the agent's heading) of the goal
centre; ang(Ag,OG): angular width of the largest gap of the goal mouth not blocked by an
opponent; dist(Ag,Op): distance to the nearest opponent (``none_distance`` when there is none).
"""

from __future__ import annotations

import bisect
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from qcbrl_core.cbr.builder import ObjectSlot, QualitativeStateBuilder
from qcbrl_core.cbr.similarity import ProblemSpace
from qcbrl_core.domains.soccer.rules import FieldGeometry
from qcbrl_core.qualitative import (
    DEFAULT_EOPRA,
    EopraConfig,
    relation_name,
)

#: Distance reported for the nearest opponent when there is none ("farthest").
NONE_DISTANCE = 10.0
#: Scales mapping each feature onto [-1, 1] for tile coding.
MAX_GOAL_DISTANCE = 6.0
MAX_OPPONENT_DISTANCE = 6.0
_TURN = 2.0 * math.pi


@dataclass(frozen=True)
class SoccerFeatures:
    """The four paper features plus two helpers for the skills and the SoccerState message.

    Attributes:
        goal_distance: dist(Ag,G) in m.
        goal_angle: ang(Ag,G) in rad, (-pi, pi], positive to the agent's left.
        open_goal_angle: ang(Ag,OG) in rad, width of the largest open gap (0 if none).
        opponent_distance: dist(Ag,Op) in m, ``NONE_DISTANCE`` without opponents.
        open_goal_direction: field-frame bearing of the middle of the largest gap (rad).
        opponent_angle: bearing of the nearest opponent relative to the heading (0 if none).
    """

    goal_distance: float
    goal_angle: float
    open_goal_angle: float
    opponent_distance: float
    open_goal_direction: float = 0.0
    opponent_angle: float = 0.0

    def as_array(self) -> np.ndarray:
        """The four paper features, in the paper's order."""
        return np.array(
            [self.goal_distance, self.goal_angle, self.open_goal_angle, self.opponent_distance]
        )


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi].

    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    """
    a = math.remainder(a, _TURN)
    return math.pi if a == -math.pi else a


def uncovered(gaps: list[tuple[float, float]], lo: float, hi: float) -> list[tuple[float, float]]:
    """The parts of the angular intervals ``gaps`` outside ``[lo, hi]`` (an opponent's cover),
    in order: what is left open of a goal mouth.

    >>> uncovered([(0.0, 1.0), (2.0, 3.0)], 0.5, 2.5)
    [(0.0, 0.5), (2.5, 3.0)]
    >>> uncovered([(0.0, 1.0)], -1.0, 2.0), uncovered([(0.0, 1.0)], 2.0, 3.0)
    ([], [(0.0, 1.0)])
    """
    out = []
    for a, b in gaps:
        if hi <= a or lo >= b:
            out.append((a, b))
            continue
        if lo > a:
            out.append((a, lo))
        if hi < b:
            out.append((hi, b))
    return out


def largest_open_gap(
    origin: tuple[float, float],
    geometry: FieldGeometry,
    opponents: Sequence[tuple[float, float]],
    blocker_radius: float,
) -> tuple[float, float]:
    """Largest gap of the goal mouth seen from ``origin`` not covered by an opponent.

    Each opponent in front of the goal covers the angular interval of a disc of radius
    ``blocker_radius`` (its body plus the ball) around its bearing.

    Returns:
        (width, middle): the gap's angular width and the field-frame bearing of its middle;
        width 0 when the mouth is fully blocked (middle is then the goal centre's bearing).

    >>> w, m = largest_open_gap((3.5, 0.0), FieldGeometry(), [], 0.2)
    >>> round(w, 4), round(m, 4)
    (1.8302, 0.0)
    """
    ox, oy = origin
    # The posts (geometry.posts) are (goal_x, +-goal_width / 2), read without building them.
    gx = geometry.goal_x
    post = geometry.goal_width / 2.0
    left = math.atan2(post - oy, gx - ox)
    right = math.atan2(-post - oy, gx - ox)
    if left < right:  # behind the goal line: no sensible mouth
        return 0.0, math.atan2(-oy, gx - ox)
    gaps = [(right, left)]
    for px, py in opponents:
        # Only opponents not behind the agent nor behind the goal line block a shot.
        if px < ox - blocker_radius or px > gx + blocker_radius:
            continue
        d = math.hypot(px - ox, py - oy)
        if d <= 1e-9:
            continue
        bearing = math.atan2(py - oy, px - ox)
        r = blocker_radius / d
        half = math.asin(r if r < 1.0 else 1.0)  # min(1.0, r)
        gaps = uncovered(gaps, bearing - half, bearing + half)
    if not gaps:
        return 0.0, math.atan2(-oy, gx - ox)
    # The widest gap, the first of equally wide ones (as max(gaps, key=width)).
    a, b = gaps[0]
    width = b - a
    for g in gaps[1:]:
        if g[1] - g[0] > width:
            a, b = g
            width = b - a
    return width, 0.5 * (a + b)


def compute_features(
    agent_pose: tuple[float, float, float],
    goal: FieldGeometry,
    opponents: Sequence[tuple[float, float]],
    blocker_radius: float = 0.19,
) -> SoccerFeatures:
    """The paper's four features of the agent at ``agent_pose`` = (x, y, yaw).

    Args:
        agent_pose: field-frame pose of the agent.
        goal: geometry of the field and of the attacked goal.
        opponents: field-frame positions of the defenders and the goalkeeper.
        blocker_radius: radius of the disc an opponent blocks (body + ball), m.

    >>> f = compute_features((2.5, 0.0, 0.0), FieldGeometry(), [])
    >>> round(f.goal_distance, 3), round(f.goal_angle, 3), f.opponent_distance
    (2.0, 0.0, 10.0)
    """
    x, y, yaw = agent_pose
    gx, gy = goal.goal_x, 0.0  # goal.goal_centre
    goal_distance = math.hypot(gx - x, gy - y)
    goal_angle = wrap_angle(math.atan2(gy - y, gx - x) - yaw)
    width, middle = largest_open_gap((x, y), goal, opponents, blocker_radius)
    opp_distance, nearest = NONE_DISTANCE, None
    for px, py in opponents:
        d = math.hypot(px - x, py - y)
        if d < opp_distance:
            opp_distance, nearest = d, (px, py)
    opp_angle = 0.0
    if nearest is not None:
        opp_angle = wrap_angle(math.atan2(nearest[1] - y, nearest[0] - x) - yaw)
    return SoccerFeatures(goal_distance, goal_angle, width, opp_distance, middle, opp_angle)


def normalise(features: SoccerFeatures) -> np.ndarray:
    """Map the four features onto [-1, 1] (the tile coder's input range).

    >>> normalise(SoccerFeatures(3.0, 0.0, math.pi / 2, 10.0)).tolist()
    [0.0, 0.0, 0.0, 1.0]
    """
    # "1.0 if 1.0 < x else x" is min(x, 1.0) (NaN included), without the call.
    d = features.goal_distance / MAX_GOAL_DISTANCE
    w = features.open_goal_angle / math.pi
    o = features.opponent_distance / MAX_OPPONENT_DISTANCE
    return np.array(
        (
            2.0 * (1.0 if 1.0 < d else d) - 1.0,
            features.goal_angle / math.pi,
            2.0 * (1.0 if 1.0 < w else w) - 1.0,
            2.0 * (1.0 if 1.0 < o else o) - 1.0,
        )
    )


# --- EOPRA-qualitative features (the qualitative methods' problem description) -------------
#
# Three object slots: the goal as a full EOPRA relation (dist(Ag,G) and ang(Ag,G), CND of
# Fig. 5), the largest open goal angle ang(Ag,OG) as an ordered, distance-like region on its own
# chain CND (width bins in degrees, below), and the nearest opponent dist(Ag,Op) as a
# distance-only relation ("farthest" when there is none).

#: Upper edges (degrees) of the open-goal-angle regions: closed, slit, narrow, medium, wide, open.
OPEN_GOAL_EDGES_DEG = (4.0, 8.0, 15.0, 25.0, 40.0)
OPEN_GOAL_NAMES = ("closed", "slit", "narrow", "medium", "wide", "open")


def open_goal_config() -> EopraConfig:
    """The EOPRA-style distance discretisation used for ang(Ag,OG) (values in degrees)."""
    return EopraConfig(distance_boundaries=OPEN_GOAL_EDGES_DEG, distance_names=OPEN_GOAL_NAMES)


def hfo_state_builder(eopra: EopraConfig | None = None) -> QualitativeStateBuilder:
    """The HFO problem as a :class:`QualitativeStateBuilder`: the goal (full EOPRA relation),
    the open goal angle (its width in degrees on :func:`open_goal_config`'s chain) and the
    nearest opponent (distance only; absent = farthest)."""
    return _hfo_builder(eopra or DEFAULT_EOPRA)


@functools.lru_cache(maxsize=8)
def _hfo_builder(eopra: EopraConfig) -> QualitativeStateBuilder:
    return QualitativeStateBuilder(
        (
            ObjectSlot("goal"),
            ObjectSlot("open_goal", "distance", config=open_goal_config()),
            ObjectSlot("opponent", "distance"),
        ),
        eopra,
    )


def hfo_problem_space(eopra: EopraConfig | None = None) -> ProblemSpace:
    """The HFO ProblemSpace: (goal: full EOPRA, open goal: chain, opponent: distance CND)."""
    return hfo_state_builder(eopra).space


class QualitativeDiscretiser:
    """Qualitative World Discretisation (QWD, Algorithm 2 line 7) of :class:`SoccerFeatures`.

    >>> q = QualitativeDiscretiser()
    >>> q(SoccerFeatures(2.0, 0.0, math.radians(30.0), NONE_DISTANCE))
    (4, 4, 5)
    """

    def __init__(self, eopra: EopraConfig | None = None) -> None:
        self.builder = hfo_state_builder(eopra)
        self._relation = self.builder.relation
        # What the builder's relations search, for the direct path of __call__ (the
        # orientation edges in radians as EopraConfig computes them).
        cfg = self.builder.config(0)
        self._dist_edges = cfg.scaled_distance_boundaries
        self._og_edges = self.builder.config(1).scaled_distance_boundaries
        self._ori_edges = tuple(math.radians(e) for e in cfg.orientation_edges_deg)
        self._ori_lo = self._ori_edges[0]
        self._ori_hi = self._ori_lo + 2.0 * math.pi
        self._n_dist = cfg.n_distances

    def __call__(self, f: SoccerFeatures) -> tuple[int, int, int]:
        """The three slot indices of ``f``.

        Values that need no wrapping nor checking (a positive finite distance, an angle inside
        the orientation edges' turn) are looked up directly with the bisections that the
        builder's :meth:`~QualitativeStateBuilder.relation` ends in; anything else goes through
        it (EQ, wrapping, errors). The indices are the same either way.
        """
        d, a = float(f.goal_distance), float(f.goal_angle)
        if 0.0 < d < math.inf and self._ori_lo <= a < self._ori_hi:
            o = bisect.bisect_left(self._ori_edges, a) - 1
            goal = (o if o > 0 else 0) * self._n_dist + bisect.bisect_right(self._dist_edges, d)
        else:
            goal = self._relation(0, f.goal_distance, f.goal_angle)
        x = float(math.degrees(f.open_goal_angle))
        if 0.0 <= x < math.inf:
            og = bisect.bisect_right(self._og_edges, x)
        else:
            og = self._relation(1, x)
        x = float(f.opponent_distance)
        if 0.0 <= x < math.inf:
            opp = bisect.bisect_right(self._dist_edges, x)
        else:
            opp = self._relation(2, f.opponent_distance)
        return (goal, og, opp)


def problem_names(problem: Sequence[int], eopra: EopraConfig | None = None) -> dict[str, str]:
    """The HFO problem's slots by name: the goal's EOPRA relation ``"orientation,distance"``,
    the open goal angle's region and the nearest opponent's distance region.

    >>> problem_names((4, 4, 5))
    {'goal': 'f,vf', 'open_goal': 'wide', 'opponent': 'ft'}
    """
    cfg = eopra or DEFAULT_EOPRA
    goal, og, opponent = (int(x) for x in problem)
    return {
        "goal": relation_name(goal, cfg),
        "open_goal": OPEN_GOAL_NAMES[og],
        "opponent": cfg.distance_names[opponent],
    }
