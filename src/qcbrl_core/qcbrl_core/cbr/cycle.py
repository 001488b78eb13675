"""Reuse, Revise and Retain (paper Algorithms 5, 6 and 7) over a temporary case base ``tc``.

``tc`` holds the cases of the current episode: the retrieved (reused) case ids, and the new
temporary cases proposed by the Problem Solver. When the same problem recurs within an episode
without a case-base match, ``tc`` keeps one temporary case per problem holding the *latest*
action (the one that finally led on towards the end of the episode); a case retrieved several
times in an episode is revised once (trust moves by 0.1 per episode).

Example:
    >>> from qcbrl_core.qualitative import orientation_cnd
    >>> from qcbrl_core.cbr.similarity import ProblemSpace
    >>> cb = CaseBase(ProblemSpace.uniform(orientation_cnd(), 1))
    >>> tc = TemporaryCaseBase()
    >>> reuse(Case((3,), 1), tc)
    1
    >>> revise(tc, cb, success=True); retain(tc, cb, success=True, removal_tenths=7)
    RetainResult(created=[0], removed=[])
    >>> cb.get(0).problem, cb.get(0).trust.value
    ((3,), 1.0)
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .case import Case, Trust
from .case_base import CaseBase

__all__ = ["RetainResult", "TemporaryCaseBase", "retain", "reuse", "revise"]


@dataclass
class TemporaryCaseBase:
    """``tc`` of Algorithm 2: the cases reused during one episode.

    Attributes:
        retrieved: Ids of case-base cases reused this episode (insertion order, no repeats).
        new: Temporary (Problem Solver) cases by problem, latest action kept.
        steps: Every reused case in step order.
    """

    retrieved: dict[int, None] = field(default_factory=dict)
    new: dict[tuple[int, ...], Case] = field(default_factory=dict)
    steps: list[Case] = field(default_factory=list)

    def insert(self, case: Case) -> None:
        """``insert(c, tc)`` of Algorithm 5."""
        self.steps.append(case)
        if case.case_id >= 0:
            self.retrieved[case.case_id] = None
        else:
            self.new.pop(case.problem, None)
            self.new[case.problem] = case

    def clear(self) -> None:
        """Empty ``tc`` (Algorithm 2, line 4)."""
        self.retrieved.clear()
        self.new.clear()
        self.steps.clear()


@dataclass(frozen=True)
class RetainResult:
    """Ids of the cases Retain created, removed and (``replace_shorter``) gave a new action."""

    created: list[int]
    removed: list[int]
    replaced: list[int] = field(default_factory=list)


def reuse(case: Case, tc: TemporaryCaseBase) -> int:
    """Reuse (Algorithm 5): store ``case`` in ``tc`` and return its action to perform."""
    tc.insert(case)
    return case.action


def revise(tc: TemporaryCaseBase, cb: CaseBase, success: bool) -> None:
    """Revise (Algorithm 6): +0.1 (max 1) to each reused case on success, -0.1 (min 0) otherwise.

    The new trust is written to the case base at once (Retain's ``update`` then only records the
    use), so that a failed episode can lower trust below the removal threshold.
    """
    for cid in tc.retrieved:
        if cid in cb:
            t = cb.get(cid).trust
            cb.set_trust(cid, t.increment() if success else t.decrement())


def retain(
    tc: TemporaryCaseBase,
    cb: CaseBase,
    success: bool,
    removal_tenths: int,
    *,
    episode: int = 0,
    maintenance: bool = True,
    decisions: int = 0,
    replace_shorter: bool = False,
) -> RetainResult:
    """Retain (Algorithm 7) with case-base maintenance.

    On success the new temporary cases are inserted with trust 1 and the reused ones updated;
    then (with ``maintenance``) every case whose trust is below ``removal_tenths`` is removed.

    ``replace_shorter`` (``qcbrl+``, not the paper's): on success a temporary case whose problem
    already has a case with another action replaces that action (trust 1 again) when this
    episode took fewer ``decisions`` than the shortest success known for the case
    (:attr:`Case.solved_in`); every case used in a success records the shorter length.

    Args:
        tc: The episode's temporary case base.
        cb: The case base.
        success: Whether the episode ended successfully.
        removal_tenths: The removal threshold in trust tenths (0.7 -> 7).
        episode: Episode index recorded as created/last-used.
        maintenance: Remove untrusted cases (False for QCBRwm).
        decisions: Decisions of this episode (recorded as a new case's ``solved_in``).
        replace_shorter: See above.
    """
    created: list[int] = []
    replaced: list[int] = []
    for cid in tc.retrieved:
        if cid in cb:
            cb.touch(cid, episode)
            if success and replace_shorter and _shorter(decisions, cb.get(cid).solved_in):
                cb.set_solved_in(cid, decisions)
    if success:
        for problem, case in tc.new.items():
            found = cb.find_exact(problem)
            if found is None:
                created.append(
                    cb.insert(
                        problem, case.action, Trust.full(), episode=episode, solved_in=decisions
                    )
                )
            elif replace_shorter:
                old = cb.get(found)
                if old.action != case.action and 0 < decisions < old.solved_in:
                    cb.replace_solution(found, case.action, decisions, episode)
                    replaced.append(found)
                elif old.action == case.action and _shorter(decisions, old.solved_in):
                    cb.set_solved_in(found, decisions)
    removed = cb.remove_below(removal_tenths) if maintenance else []
    return RetainResult(created, removed, replaced)


def _shorter(decisions: int, solved_in: int) -> bool:
    """Whether an episode of ``decisions`` improves on a case's known ``solved_in`` (0: none)."""
    return 0 < decisions and (solved_in == 0 or decisions < solved_in)
