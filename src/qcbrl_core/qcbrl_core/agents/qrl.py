"""Tabular RL agents without CBR: QRL (SARSA(lambda) on qualitative states, Homem et al. [29])
and Q-learning on a hashable numeric key (the gridworld baseline of section 5.2)."""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable

import numpy as np

from ..rl.solvers import ProblemSolver
from ..rl.tables import QTable
from .base import Decision, EpisodeReport, GreedyView, Observation, observe_before_act


def qualitative_state(obs: Observation) -> Hashable:
    """The qualitative relation tuple as the RL state."""
    return obs.qualitative


def numeric_state(obs: Observation) -> Hashable:
    """The numeric features as a hashable key (e.g. the gridworld cell)."""
    return tuple(float(x) for x in obs.numeric.ravel())


def numeric_key(dim: int) -> Callable[[Observation], Hashable]:
    """:func:`numeric_state` for observations of ``dim`` finite numbers: another length, NaN
    or an infinity is a ``ValueError`` (a NaN key would be a new table row at every step).

    >>> key = numeric_key(1)
    >>> key(Observation((0,), [3.0]))
    (3.0,)
    >>> key(Observation((0,), [float("nan")]))
    Traceback (most recent call last):
    ...
    ValueError: Observation.numeric must hold 1 finite number(s), got [nan]
    """

    def state(obs: Observation) -> Hashable:
        key = tuple(float(x) for x in obs.numeric.ravel())
        if len(key) != dim or not all(map(math.isfinite, key)):
            raise ValueError(
                f"Observation.numeric must hold {dim} finite number(s), got {list(key)}"
            )
        return key

    return state


class TabularRlAgent:
    """An agent whose every action comes from one tabular learner.

    Args:
        solver: SARSA(lambda) (QRL) or Q-learning.
        state_of: Maps an observation to the table's state key.
        rng: Seeded generator (greedy-view tie-breaks).
    """

    def __init__(
        self,
        solver: ProblemSolver,
        state_of: Callable[[Observation], Hashable],
        rng: np.random.Generator,
    ) -> None:
        self.solver = solver
        self.state_of = state_of
        self.rng = rng
        self.episode = 0
        self._decisions = 0
        self._acted = False

    @property
    def q(self) -> QTable:
        """The learned Q-table (of SARSA(lambda) or Q-learning; a random solver has none)."""
        q = getattr(self.solver, "q", None)
        if not isinstance(q, QTable):
            raise AttributeError(f"{type(self.solver).__name__} learns no Q-table")
        return q

    def begin_episode(self) -> None:
        """Reset traces."""
        self.solver.begin_episode()
        self._decisions = 0
        self._acted = False

    def act(self, obs: Observation) -> Decision:
        """Epsilon-greedy action of the learner."""
        self._decisions += 1
        decision = Decision(self.solver.act(self.state_of(obs)), "problem_solver")
        self._acted = True
        return decision

    def observe(self, reward: float, obs: Observation | None, terminal: bool) -> None:
        """Learning update with the reward of the last action.

        Raises:
            RuntimeError: No :meth:`act` since the last ``observe`` (nothing to reward).
        """
        if not self._acted:
            raise observe_before_act(type(self).__name__)
        self._acted = False
        self.solver.learn(float(reward), None if obs is None else self.state_of(obs), terminal)

    def end_episode(self, success: bool) -> EpisodeReport:
        """Count the episode."""
        report = EpisodeReport(self.episode, bool(success), decisions=self._decisions)
        self.episode += 1
        return report

    def greedy(self) -> GreedyTabular:
        """Evaluation view: greedy actions, no learning."""
        return GreedyTabular(self)


class GreedyTabular(GreedyView["TabularRlAgent"]):
    """Greedy view of a :class:`TabularRlAgent`."""

    def act(self, obs: Observation) -> Decision:
        """Greedy action (ties broken by this view's own generator)."""
        self._decisions += 1
        s = self.agent.state_of(obs)
        return Decision(self.agent.solver.act(s, explore=False, rng=self.rng), "problem_solver")

    def end_episode(self, success: bool) -> EpisodeReport:
        """Report only."""
        return EpisodeReport(self.agent.episode, bool(success), decisions=self._decisions)
