"""The soccer state a decision is taken on, as plain data: the one definition of the
``qcbrl_interfaces/SoccerState`` fields (the message's, in its order, header aside).

Perception's per-frame state, the ground truth's, the reasoner's input and the message adapter
(:mod:`qcbrl_ros.soccer_state`) all use :class:`StateInput` and :data:`STATE_FIELDS`; a test
checks the message against this table (tests/ros/test_soccer_state.py).

>>> [name for name, _ in STATE_FIELDS][:4]
['episode_id', 'decision_id', 'has_ball', 'goal_distance']
>>> NOT_VISIBLE.for_decision(3, 2).decision_id, NOT_VISIBLE.goal_visible
(2, False)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from qcbrl_core.domains.soccer.features import NONE_DISTANCE


@dataclass(frozen=True)
class StateInput:
    """A SoccerState as plain data (SI units, radians CCW from the attacker's front).

    The ids and ``has_ball`` say which decision the state answers (0, 0, False: a plain
    frame's); then the paper's features (section 5.1): dist(Ag,G), ang(Ag,G), ang(Ag,OG),
    dist(Ag,Op), ang(Ag,Op), and whether goal and opponent were seen. Goal features are NaN when
    ``goal_visible`` is false; without a seen opponent ``opponent_distance`` is
    :data:`~qcbrl_core.domains.soccer.features.NONE_DISTANCE` and ``opponent_angle`` 0.
    """

    episode_id: int
    decision_id: int
    has_ball: bool
    goal_distance: float
    goal_angle: float
    open_goal_angle: float
    opponent_distance: float
    opponent_angle: float
    goal_visible: bool
    opponent_visible: bool

    def for_decision(self, episode_id: int, decision_id: int, has_ball: bool = True) -> StateInput:
        """The same features answering decision ``decision_id`` of episode ``episode_id``."""
        return dataclasses.replace(
            self, episode_id=int(episode_id), decision_id=int(decision_id), has_ball=has_ball
        )


_TYPES = {"int": int, "bool": bool, "float": float}
#: (name, Python type) of every field, in the message's order: the one field table.
STATE_FIELDS: tuple[tuple[str, type], ...] = tuple(
    (f.name, _TYPES[str(f.type)]) for f in dataclasses.fields(StateInput)
)

#: Nothing seen: goal features NaN, no opponent (a skipped frame, a decision without a frame).
NOT_VISIBLE = StateInput(
    episode_id=0,
    decision_id=0,
    has_ball=False,
    goal_distance=math.nan,
    goal_angle=math.nan,
    open_goal_angle=math.nan,
    opponent_distance=NONE_DISTANCE,
    opponent_angle=0.0,
    goal_visible=False,
    opponent_visible=False,
)
