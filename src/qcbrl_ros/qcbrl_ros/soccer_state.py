"""``qcbrl_interfaces/SoccerState`` <-> :class:`~qcbrl_core.domains.soccer.state.StateInput`,
field by field from the one table (:data:`~qcbrl_core.domains.soccer.state.STATE_FIELDS`).

perception_node and ground_truth_state publish with :func:`state_to_msg`; reasoner_node, the bag
replay and the renders read with :func:`state_from_msg`. The message definition is unchanged
(recorded bags stay readable); tests/ros/test_soccer_state.py checks that its fields are the
table's, in order and kind.
"""

from __future__ import annotations

from typing import Any

from qcbrl_core.domains.soccer.state import STATE_FIELDS, StateInput
from qcbrl_interfaces.msg import SoccerState


def state_to_msg(state: StateInput, header: Any = None) -> SoccerState:
    """A SoccerState message of ``state`` (``header`` copied when given)."""
    msg = SoccerState(**{name: kind(getattr(state, name)) for name, kind in STATE_FIELDS})
    if header is not None:
        msg.header = header
    return msg


def state_from_msg(msg: Any) -> StateInput:
    """The StateInput of a SoccerState message (or anything with its fields: a bag's)."""
    return StateInput(**{name: kind(getattr(msg, name)) for name, kind in STATE_FIELDS})
