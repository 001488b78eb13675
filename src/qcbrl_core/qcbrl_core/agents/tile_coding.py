"""The paper's "RL" baseline as an agent: linear SARSA(lambda) on the tiles of
:class:`qcbrl_core.rl.tile_coding.TileCoder` (Hausknecht et al.'s HFO agent, after Stone et al.'s
Keepaway learner), method ``"rl"`` of :func:`qcbrl_core.agents.make_agent`.
"""

from __future__ import annotations

import numpy as np

from ..rl.tile_coding import TileCoder
from .base import AgentParams, Decision, EpisodeReport, Observation, observe_before_act


class TileCodingSarsaAgent:
    """Linear SARSA(lambda) with tile coding over ``Observation.numeric`` (method ``"rl"``).

    Args:
        n_features: Dimension of the numeric observation.
        n_actions: Number of actions.
        params: epsilon, gamma, alpha and lam (``params.traces`` is the tabular solvers'
            trace kind, Algorithm 4; this agent has its own, ``traces``).
        rng: Seeded generator (exploration, ties).
        tilings: Tilings per feature (32 as Hausknecht et al.).
        width: Tile width over features normalised to [-1, 1] (0.1).
        traces: ``"replacing"`` (default: the Keepaway / HFO linear SARSA of Stone et al. and
            Hausknecht et al. sets the active tiles' traces to 1 and clears the other actions'
            traces of those tiles) or ``"accumulating"``. With tile coding, consecutive states
            share most tiles, and accumulating traces would multiply the step size by up to
            ``1 / (1 - gamma * lam)``.
    """

    def __init__(
        self,
        n_features: int,
        n_actions: int,
        params: AgentParams,
        rng: np.random.Generator,
        tilings: int = 32,
        width: float = 0.1,
        traces: str = "replacing",
    ) -> None:
        if traces not in ("accumulating", "replacing"):
            raise ValueError(f"traces must be 'accumulating' or 'replacing', got {traces!r}")
        self.traces = traces
        self.coder = TileCoder(n_features, tilings, width)
        self.n_actions = n_actions
        self.params = params
        self.rng = rng
        self.w = np.zeros((n_actions, self.coder.size))
        self.e = np.zeros_like(self.w)
        self._scratch = np.zeros_like(self.w)
        self._step = params.alpha / self.coder.n_active
        self._phi: np.ndarray | None = None
        self._a: int | None = None
        self._next: tuple[np.ndarray, int] | None = None
        self._acted = False
        self.episode = 0
        self._decisions = 0

    def q_values(self, obs: Observation) -> np.ndarray:
        """Q(s, .) of an observation."""
        return self.w[:, self.coder.active(obs.numeric)].sum(axis=1)

    def _choose(self, phi: np.ndarray, explore: bool) -> int:
        if explore and self.rng.random() < self.params.epsilon:
            return int(self.rng.integers(self.n_actions))
        q = self.w[:, phi].sum(axis=1).tolist()
        top = max(q)
        best = [a for a, v in enumerate(q) if v == top]
        return best[0] if len(best) == 1 else int(self.rng.choice(np.array(best)))

    def begin_episode(self) -> None:
        """Clear the eligibility traces."""
        self.e[:] = 0.0
        self._phi, self._a, self._next = None, None, None
        self._decisions = 0
        self._acted = False

    def act(self, obs: Observation) -> Decision:
        """epsilon-greedy action (the a' chosen by the last update, if any)."""
        if self._next is not None:
            self._phi, self._a = self._next
            self._next = None
        else:
            self._phi = self.coder.active(obs.numeric)
            self._a = self._choose(self._phi, True)
        self._decisions += 1
        self._acted = True
        return Decision(self._a, "problem_solver")

    def observe(self, reward: float, obs: Observation | None, terminal: bool) -> None:
        """SARSA(lambda) update of the last action (Algorithm 4, lines 4-13, on features).

        Raises:
            RuntimeError: No :meth:`act` since the last ``observe`` (nothing to reward).
        """
        if not self._acted:
            raise observe_before_act(type(self).__name__)
        self._acted = False
        if self._phi is None or self._a is None:
            return
        p = self.params
        phi, a = self._phi, self._a
        delta = float(reward) - self.w[a, phi].sum()
        if not terminal and obs is not None:
            phi2 = self.coder.active(obs.numeric)
            a2 = self._choose(phi2, True)
            delta += p.gamma * self.w[a2, phi2].sum()
            self._next = (phi2, a2)
        if self.traces == "replacing":
            self.e[:, phi] = 0.0
            self.e[a, phi] = 1.0
        else:
            self.e[a, phi] += 1.0
        np.multiply(self.e, self._step * delta, out=self._scratch)
        self.w += self._scratch
        self.e *= p.gamma * p.lam
        if terminal:
            self._phi, self._a, self._next = None, None, None

    def end_episode(self, success: bool) -> EpisodeReport:
        """Finish the episode (no case base)."""
        report = EpisodeReport(self.episode, bool(success), decisions=self._decisions)
        self.episode += 1
        self.begin_episode()
        return report

    def greedy(self) -> GreedyTileCoding:
        """Evaluation view: greedy actions, no learning."""
        return GreedyTileCoding(self)


class GreedyTileCoding:
    """Greedy, non-learning view of a :class:`TileCodingSarsaAgent`."""

    def __init__(self, agent: TileCodingSarsaAgent) -> None:
        self.agent = agent

    def begin_episode(self) -> None:
        """Nothing to reset."""

    def act(self, obs: Observation) -> Decision:
        """The greedy action."""
        return Decision(
            self.agent._choose(self.agent.coder.active(obs.numeric), False), "problem_solver"
        )

    def observe(self, reward: float, obs: Observation | None, terminal: bool) -> None:
        """No learning."""

    def end_episode(self, success: bool) -> EpisodeReport:
        """No change."""
        return EpisodeReport(self.agent.episode, bool(success))

    def greedy(self) -> GreedyTileCoding:
        """Itself."""
        return self


def tile_coding_agent(
    space: object,
    n_actions: int,
    params: AgentParams,
    rng: np.random.Generator,
    numeric_dim: int = 0,
    tilings: int = 32,
    width: float = 0.1,
    traces: str = "replacing",
) -> TileCodingSarsaAgent:
    """Factory of method ``"rl"`` (the problem space is unused: the agent sees numbers)."""
    if numeric_dim < 1:
        raise ValueError("method 'rl' needs numeric_dim >= 1 (the numeric features' dimension)")
    return TileCodingSarsaAgent(numeric_dim, n_actions, params, rng, tilings, width, traces)
