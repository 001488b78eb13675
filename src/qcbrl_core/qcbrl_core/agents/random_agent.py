"""The Random Actions baseline (paper section 5.1.2)."""

from __future__ import annotations

import numpy as np

from .base import Decision, EpisodeReport, Observation, observe_before_act


class RandomAgent:
    """Uniformly random actions from a seeded generator."""

    def __init__(self, n_actions: int, rng: np.random.Generator) -> None:
        self.n_actions = n_actions
        self.rng = rng
        self.episode = 0
        self._decisions = 0
        self._acted = False

    def begin_episode(self) -> None:
        """Start counting decisions."""
        self._decisions = 0
        self._acted = False

    def act(self, obs: Observation) -> Decision:
        """A uniformly random action."""
        self._decisions += 1
        self._acted = True
        return Decision(int(self.rng.integers(self.n_actions)), "random")

    def observe(self, reward: float, obs: Observation | None, terminal: bool) -> None:
        """Nothing to learn (an ``observe`` without an ``act`` before it is a RuntimeError)."""
        if not self._acted:
            raise observe_before_act(type(self).__name__)
        self._acted = False

    def end_episode(self, success: bool) -> EpisodeReport:
        """Count the episode."""
        report = EpisodeReport(self.episode, bool(success), decisions=self._decisions)
        self.episode += 1
        return report

    def greedy(self) -> RandomAgent:
        """Random actions have no greedy policy: the same agent."""
        return self
