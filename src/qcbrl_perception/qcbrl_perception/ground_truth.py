"""The paper's soccer state from ground truth (for the ``fast`` fidelity, which has no camera).

The HFO experiments compute their features from the simulator's ground truth; with the ``fast``
fidelity the ROS system does the same: :class:`GroundTruthState` turns the ``sim/world_state``
snapshot taken at a decision point into the SoccerState perception would publish, with
:func:`qcbrl_core.domains.soccer.features.compute_features` (the HFO environment's features).

Example:
    >>> s = state_from_world((2.5, 0.0, 0.0), [(3.5, 0.0)], 7, 3)
    >>> s.decision_id, round(s.goal_distance, 3), round(s.opponent_distance, 3)
    (3, 2.0, 1.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from qcbrl_core.domains.soccer.features import compute_features
from qcbrl_core.domains.soccer.rules import FieldGeometry
from qcbrl_core.domains.soccer.state import StateInput

#: Radius an opponent blocks in the open-goal angle: player body plus ball, as in HfoEnv.
BLOCKER_RADIUS = 0.19
#: The KidSize field of the HFO world.
GEOMETRY = FieldGeometry()


def yaw_of(w: float, x: float, y: float, z: float) -> float:
    """Yaw (rotation about +z) of a unit quaternion.

    >>> round(yaw_of(math.cos(0.5), 0.0, 0.0, math.sin(0.5)), 6)
    1.0
    """
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def state_from_world(
    attacker: tuple[float, float, float],
    opponents: Sequence[tuple[float, float]],
    episode_id: int,
    decision_id: int,
    geometry: FieldGeometry = GEOMETRY,
) -> StateInput:
    """The SoccerState of the attacker at field pose ``attacker`` = (x, y, yaw)."""
    f = compute_features(attacker, geometry, opponents, BLOCKER_RADIUS)
    return StateInput(
        episode_id=episode_id,
        decision_id=decision_id,
        has_ball=True,
        goal_distance=f.goal_distance,
        goal_angle=f.goal_angle,
        open_goal_angle=f.open_goal_angle,
        opponent_distance=f.opponent_distance,
        opponent_angle=f.opponent_angle,
        goal_visible=True,
        opponent_visible=bool(opponents),
    )
