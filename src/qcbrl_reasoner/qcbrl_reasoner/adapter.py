"""Conversions between qcbrl_interfaces messages and the reasoner core's plain types."""

from __future__ import annotations

from typing import Any

from qcbrl_core.domains.soccer.features import problem_names
from qcbrl_interfaces.msg import CaseBaseStats, HighLevelAction
from qcbrl_reasoner.reasoner_core import ActionChoice, ReasonerStats

#: Decision.source -> HighLevelAction.source.
SOURCE_CODES = {
    "case": HighLevelAction.SOURCE_CASE,
    "problem_solver": HighLevelAction.SOURCE_PROBLEM_SOLVER,
    "random": HighLevelAction.SOURCE_RANDOM,
    "fallback": HighLevelAction.SOURCE_FALLBACK,
}


def action_msg(choice: ActionChoice, header: Any) -> HighLevelAction:
    """The HighLevelAction answering a decision point (``header`` copied from its state)."""
    msg = HighLevelAction()
    msg.header = header
    msg.episode_id = choice.episode_id
    msg.decision_id = choice.decision_id
    msg.action = choice.action
    msg.source = SOURCE_CODES[choice.source]
    return msg


def explanation(choice: ActionChoice, eopra: Any = None) -> dict[str, Any]:
    """Why the reasoner chose its action, as the ``reasoner/explanation`` JSON: the decision,
    its source, the qualitative problem (indices and names) and, for a reused case, the
    retrieved case's id, problem, Sim_Q and trust."""
    out: dict[str, Any] = {
        "episode_id": choice.episode_id,
        "decision_id": choice.decision_id,
        "action": "SHOOT" if choice.action == 1 else "DRIBBLE",
        "source": choice.source,
        "problem": list(choice.problem),
        "problem_names": problem_names(choice.problem, eopra) if choice.problem else {},
        "case_id": choice.case_id,
    }
    if choice.case_problem:
        out.update(
            case_problem=list(choice.case_problem),
            case_problem_names=problem_names(choice.case_problem, eopra),
            sim_q=choice.sim_q,
            trust=choice.trust,
        )
    return out


def stats_msg(stats: ReasonerStats, stamp: Any = None) -> CaseBaseStats:
    """CaseBaseStats from the reasoner's counters."""
    msg = CaseBaseStats()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.cases = stats.cases
    msg.episodes = stats.episodes
    msg.goals = stats.goals
    msg.retrieved = stats.retrieved
    msg.created = stats.created
    msg.removed = stats.removed
    return msg
