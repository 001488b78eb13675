"""The episodic agent API shared by the reasoner node and the experiments.

An episode is ``begin_episode()``, then for every decision ``act(obs)`` followed by
``observe(reward, next_obs, terminal)``, and finally ``end_episode(success)``, which runs Revise
and Retain for CBR agents (Algorithm 2, lines 16-17).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, Protocol, Self, TypeVar, runtime_checkable

import numpy as np

from ..cbr.report import EpisodeReport

__all__ = [
    "PRESETS",
    "SOURCES",
    "TRACES",
    "SOLVERS",
    "Agent",
    "AgentParams",
    "Decision",
    "EpisodeReport",
    "Observation",
]

SOURCES = ("case", "problem_solver", "random")
TRACES = ("accumulating", "replacing")
SOLVERS = ("sarsa_lambda", "q_learning", "random")


@dataclass(frozen=True)
class Observation:
    """What an agent perceives at a decision point.

    Attributes:
        qualitative: One relation index per object slot of the ProblemSpace.
        numeric: Float64 features (HFO: the four paper features; gridworld: the cell).
    """

    qualitative: tuple[int, ...]
    numeric: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        object.__setattr__(self, "qualitative", _relation_indices(self.qualitative))
        object.__setattr__(self, "numeric", np.asarray(self.numeric, dtype=np.float64))

    @classmethod
    def from_valid(cls, qualitative: tuple[int, ...], numeric: np.ndarray) -> Observation:
        """An Observation of ``qualitative`` and ``numeric`` as they are, without the
        conversions of ``__post_init__``: only for a producer that builds exactly what those
        give (a tuple of ints, a float64 array), as ``HfoEnv`` does at every decision."""
        obs = object.__new__(cls)
        object.__setattr__(obs, "qualitative", qualitative)
        object.__setattr__(obs, "numeric", numeric)
        return obs


def _relation_indices(values: object) -> tuple[int, ...]:
    """``values`` as a tuple of ints; a value that is not a whole number is an error (no
    silent truncation of 1.7 to 1)."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ValueError(f"Observation.qualitative must be a sequence of integers, got {values!r}")
    out = []
    for slot, v in enumerate(values):
        try:
            i = int(v)
        except (TypeError, ValueError, OverflowError):
            i = None
        if i is None or isinstance(v, bool) or i != v:
            raise ValueError(
                f"Observation.qualitative[{slot}] must be an integer relation index, got {v!r}"
            )
        out.append(i)
    return tuple(out)


def require_generator(rng: object, where: str) -> np.random.Generator:
    """``rng`` if it is a ``numpy.random.Generator``, else a ``TypeError`` naming ``where``.

    >>> require_generator(0, "make_agent")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    TypeError: make_agent: rng must be a numpy.random.Generator (...), got int 0
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"{where}: rng must be a numpy.random.Generator (e.g. numpy.random.default_rng(0)), "
            f"got {type(rng).__name__} {rng!r}"
        )
    return rng


def observe_before_act(agent: str) -> RuntimeError:
    """The error of an ``observe()`` that has no ``act()`` to reward."""
    return RuntimeError(
        f"{agent}.observe() called without a preceding act(): every observe(reward, ...) "
        "rewards the action of the act() before it"
    )


@dataclass(frozen=True)
class Decision:
    """An action and where it came from.

    Attributes:
        action: The action index.
        source: ``"case"`` (reused case), ``"problem_solver"`` or ``"random"``.
        case_id: The retrieved case, if any.
    """

    action: int
    source: str
    case_id: int | None = None

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ValueError(f"Decision source must be one of {SOURCES}, got {self.source!r}")


@dataclass(frozen=True)
class AgentParams:
    """Learning and CBR parameters (the paper's values are in qcbrl_core/data/qcbrl.yaml).

    Attributes:
        epsilon: Exploration rate of the epsilon-greedy policies.
        gamma: Discount factor.
        alpha: Learning rate.
        lam: Eligibility-trace decay lambda of SARSA(lambda).
        similarity_threshold: Retrieve keeps candidates with ``Sim_Q >= similarity_threshold``.
        removal_threshold: Retain removes cases whose trust is below this value.
        problem_solver: ``"sarsa_lambda"``, ``"q_learning"`` or ``"random"``.
        traces: ``"accumulating"`` (e += 1, Algorithm 4) or ``"replacing"`` (e = 1).
    """

    epsilon: float = 0.10
    gamma: float = 0.95
    alpha: float = 0.10
    lam: float = 0.9375
    similarity_threshold: float = 0.9
    removal_threshold: float = 0.7
    problem_solver: str = "sarsa_lambda"
    traces: str = "accumulating"

    def __post_init__(self) -> None:
        for name in ("epsilon", "gamma", "alpha", "lam", "similarity_threshold"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not 0.0 <= float(v) <= 1.0:
                raise ValueError(f"AgentParams.{name} must be a number in [0, 1], got {v!r}")
        r = self.removal_threshold
        if (
            not isinstance(r, (int, float))
            or not 0.0 <= r <= 1.0
            or abs(r * 10 - round(r * 10)) > 1e-9
        ):
            raise ValueError(f"AgentParams.removal_threshold must be a tenth in [0, 1], got {r!r}")
        if self.problem_solver not in SOLVERS:
            raise ValueError(
                f"AgentParams.problem_solver must be one of {SOLVERS}, got {self.problem_solver!r}"
            )
        if self.traces not in TRACES:
            raise ValueError(f"AgentParams.traces must be one of {TRACES}, got {self.traces!r}")

    @property
    def removal_tenths(self) -> int:
        """The removal threshold in trust tenths."""
        return round(self.removal_threshold * 10)

    @classmethod
    def preset(cls, name: str) -> AgentParams:
        """The named per-domain parameters (:data:`PRESETS`): ``"hfo"`` (section 5.1.2) or
        ``"gridworld"`` (sections 5.2.2-5.2.3: one-step Q-learning, gamma 0.9).

        >>> AgentParams.preset("gridworld").problem_solver
        'q_learning'
        >>> AgentParams.preset("chess")
        Traceback (most recent call last):
        ...
        ValueError: unknown AgentParams preset 'chess'; known: gridworld, hfo
        """
        try:
            return PRESETS[name]
        except KeyError:
            known = ", ".join(sorted(PRESETS))
            raise ValueError(f"unknown AgentParams preset {name!r}; known: {known}") from None


#: The paper's parameters per domain (also the defaults of qcbrl_core/data/qcbrl.yaml's sections);
#: ``AgentParams()`` equals the ``"hfo"`` preset.
PRESETS: dict[str, AgentParams] = {
    "hfo": AgentParams(),
    "gridworld": AgentParams(gamma=0.9, lam=0.0, problem_solver="q_learning"),
}


@runtime_checkable
class Agent(Protocol):
    """One small episodic API (see the module docstring)."""

    def begin_episode(self) -> None:
        """Start an episode (empties the temporary case base)."""

    def act(self, obs: Observation) -> Decision:
        """Choose the action for ``obs``."""

    def observe(self, reward: float, obs: Observation | None, terminal: bool) -> None:
        """Receive the reward of the last action and the next observation (None when terminal);
        a learning agent raises ``RuntimeError`` when no ``act`` precedes it."""

    def end_episode(self, success: bool) -> EpisodeReport:
        """Finish the episode (Revise and Retain for CBR agents)."""

    def greedy(self) -> Agent:
        """An evaluation view: no exploration, no learning, no case-base change."""


class _Seeded(Protocol):
    rng: np.random.Generator


_A = TypeVar("_A", bound=_Seeded)


class GreedyView(Generic[_A]):
    """What the greedy evaluation views of the QCBRL and tabular agents (``agent.greedy()``)
    share: the agent, a generator of their own for ties (one draw from the agent's), a count of
    the episode's decisions, and no learning."""

    def __init__(self, agent: _A) -> None:
        self.agent = agent
        self.rng = np.random.default_rng(agent.rng.integers(2**63))
        self._decisions = 0

    def begin_episode(self) -> None:
        """Start counting decisions."""
        self._decisions = 0

    def observe(self, reward: float, obs: Observation | None, terminal: bool) -> None:
        """No learning."""

    def greedy(self) -> Self:
        """Already greedy."""
        return self
