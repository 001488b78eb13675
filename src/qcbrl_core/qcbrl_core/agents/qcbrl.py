"""The QCBRL agent (paper Algorithm 2), its variants QCBRwm, Random QCBRL and QRL+QCBRL, and
our ``qcbrl+`` (three :class:`Improvements`, off for every paper method).

Per decision: ``sq = QWD(s)`` is the observation's qualitative tuple; ``c = Retrieve(sq, CB)``; if
NULL the Problem Solver proposes ``a`` and the temporary case ``<sq, a, 1>`` is made; Reuse
performs the case's action and stores it in ``tc``. At the end of an episode Revise and Retain
update the case base.

Problem-solver learning: the solver learns only from its own actions ("it waits for a reward ...
to perform the necessary updates", section 4.4). A step that reuses a case interrupts it: the
pending SARSA ``a'`` is dropped and its eligibility traces are cut, because the executed action
did not come from its policy. See docs/design/qualitative.md.

``qcbrl+`` (ours, reported beside the paper's methods, never instead of them):

1. *learn from reuse*: the Problem Solver also learns from the rewards of reused steps (the
   paper's future work, section 6): a reused case's action is passed to the solver with
   ``follow`` instead of ``interrupt``;
2. *CBR-level exploration*: with probability ``cbr_epsilon`` a decision skips Retrieve and asks
   the Problem Solver, so a problem's stored action is not the only one ever tried again;
3. *replace shorter*: Retain replaces a case's action when a shorter successful episode chose
   another action in the same problem (:func:`qcbrl_core.cbr.cycle.retain`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cbr.case import Case
from ..cbr.case_base import CaseBase
from ..cbr.cycle import TemporaryCaseBase, retain, reuse, revise
from ..cbr.similarity import ProblemSpace
from ..rl.solvers import ProblemSolver
from .base import (
    AgentParams,
    Decision,
    EpisodeReport,
    GreedyView,
    Observation,
    observe_before_act,
)


@dataclass(frozen=True)
class Improvements:
    """Our additions to QCBRL (see the module docstring); all off gives the paper's algorithm.

    Attributes:
        learn_from_reuse: The Problem Solver learns from reused steps too.
        cbr_epsilon: Probability that a decision skips Retrieve (0: never).
        replace_shorter: Retain replaces a case's action found by a shorter success.
    """

    learn_from_reuse: bool = False
    cbr_epsilon: float = 0.0
    replace_shorter: bool = False

    def __post_init__(self) -> None:
        e = self.cbr_epsilon
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not 0.0 <= e <= 1.0:
            raise ValueError(f"Improvements.cbr_epsilon must be a number in [0, 1], got {e!r}")

    @classmethod
    def plus(cls, epsilon: float) -> Improvements:
        """The three improvements of ``qcbrl+``, exploring at the CBR level with ``epsilon``."""
        return cls(learn_from_reuse=True, cbr_epsilon=epsilon, replace_shorter=True)


class QcbrlAgent:
    """QCBRL (Algorithm 2) with a pluggable Problem Solver.

    Args:
        space: The problem space of the qualitative observations.
        n_actions: Number of actions.
        params: Similarity and removal thresholds (the solver has its own parameters).
        rng: Seeded generator (greedy-view tie-breaks).
        solver: The Problem Solver (SARSA(lambda), Q-learning, random, pre-trained table).
        maintenance: Remove untrusted cases in Retain (False gives QCBRwm).
        case_base: An existing case base to continue from (e.g. loaded from SQLite).
        improvements: Our additions (``qcbrl+``); default none, the paper's algorithm.
    """

    def __init__(
        self,
        space: ProblemSpace,
        n_actions: int,
        params: AgentParams,
        rng: np.random.Generator,
        solver: ProblemSolver,
        *,
        maintenance: bool = True,
        case_base: CaseBase | None = None,
        improvements: Improvements | None = None,
    ) -> None:
        if case_base is not None and case_base.space != space:
            raise ValueError("the case base belongs to another problem space")
        self.space = space
        self.n_actions = n_actions
        self.params = params
        self.rng = rng
        self.solver = solver
        self.maintenance = maintenance
        self.improvements = improvements if improvements is not None else Improvements()
        self.case_base = case_base if case_base is not None else CaseBase(space)
        self.tc = TemporaryCaseBase()
        self.episode = 0
        self._in_episode = False
        self._last_source: str | None = None
        self._decisions = 0

    def begin_episode(self) -> None:
        """Algorithm 2, line 4: ``tc <- {}``."""
        self.tc.clear()
        self.solver.begin_episode()
        self._in_episode = True
        self._last_source = None
        self._decisions = 0

    def act(self, obs: Observation) -> Decision:
        """Algorithm 2, lines 6-14 for one decision."""
        if not self._in_episode:
            self.begin_episode()
        sq = self.space.validate(obs.qualitative, "observation")
        self._decisions += 1
        imp = self.improvements
        if imp.cbr_epsilon > 0.0 and self.rng.random() < imp.cbr_epsilon:
            c = None  # qcbrl+: explore at the CBR level, Retrieve skipped
        else:
            c = self.case_base.retrieve(sq, self.params.similarity_threshold)
        if c is not None:
            if imp.learn_from_reuse:
                self.solver.follow(sq, c.action)
            else:
                self.solver.interrupt()
            self._last_source = "case"
            return Decision(reuse(c, self.tc), "case", c.case_id)
        a = self.solver.act(sq)
        self._last_source = self.solver.source
        reuse(Case(sq, a), self.tc)
        return Decision(a, self.solver.source)

    def observe(self, reward: float, obs: Observation | None, terminal: bool) -> None:
        """Pass the reward to the Problem Solver when the last action was its own (or, with
        ``learn_from_reuse``, any action).

        Raises:
            RuntimeError: No :meth:`act` since the last ``observe`` (nothing to reward).
        """
        src = self._last_source
        if src is None:
            raise observe_before_act(type(self).__name__)
        self._last_source = None
        if src != "case" or self.improvements.learn_from_reuse:
            nxt = None if obs is None else self.space.validate(obs.qualitative, "observation")
            self.solver.learn(float(reward), nxt, terminal)

    def end_episode(self, success: bool) -> EpisodeReport:
        """Algorithm 2, lines 16-17: Revise and Retain."""
        if not self._in_episode:
            self.begin_episode()
        retrieved = len(self.tc.retrieved)
        revise(self.tc, self.case_base, success)
        res = retain(
            self.tc,
            self.case_base,
            success,
            self.params.removal_tenths,
            episode=self.episode,
            maintenance=self.maintenance,
            decisions=self._decisions,
            replace_shorter=self.improvements.replace_shorter,
        )
        report = EpisodeReport(
            episode=self.episode,
            success=bool(success),
            retrieved=retrieved,
            created=len(res.created),
            removed=len(res.removed),
            cases=len(self.case_base),
            decisions=self._decisions,
        )
        self.episode += 1
        self._in_episode = False
        self.tc.clear()
        return report

    def greedy(self) -> GreedyQcbrl:
        """Evaluation view: Retrieve and the solver's greedy action; nothing changes."""
        return GreedyQcbrl(self)


class GreedyQcbrl(GreedyView["QcbrlAgent"]):
    """QCBRL without exploration, learning or case-base changes (the gridworld evaluation)."""

    def act(self, obs: Observation) -> Decision:
        """Retrieve, else the Problem Solver's greedy action."""
        ag = self.agent
        sq = ag.space.validate(obs.qualitative, "observation")
        self._decisions += 1
        c = ag.case_base.retrieve(sq, ag.params.similarity_threshold)
        if c is not None:
            return Decision(c.action, "case", c.case_id)
        return Decision(ag.solver.act(sq, explore=False, rng=self.rng), ag.solver.source)

    def end_episode(self, success: bool) -> EpisodeReport:
        """Report only; the case base is untouched."""
        return EpisodeReport(
            episode=self.agent.episode,
            success=bool(success),
            cases=len(self.agent.case_base),
            decisions=self._decisions,
        )
