"""``make_agent``: build an agent by method name; other modules may register more methods.

Built in: ``"qcbrl"``, ``"qcbrwm"``, ``"qrl"``, ``"random-qcbrl"``, ``"random"``, ``"qlearning"``,
``"qrl+qcbrl"`` (the paper's) and ``"qcbrl+"`` (ours: QCBRL with the three
:class:`~qcbrl_core.agents.qcbrl.Improvements`, CBR-level exploration at ``params.epsilon``).
``"rl"`` is SARSA(lambda) with tile coding on the numeric features
(:mod:`qcbrl_core.agents.tile_coding`).

Example:
    >>> from qcbrl_core.qualitative import distance_cnd
    >>> from qcbrl_core.cbr.similarity import ProblemSpace
    >>> space = ProblemSpace.uniform(distance_cnd(), 2)
    >>> agent = make_agent("qcbrl", space, 2, AgentParams(), np.random.default_rng(0))
    >>> agent.act(Observation((1, 2))).source
    'problem_solver'
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..cbr.case_base import CaseBase
from ..cbr.similarity import ProblemSpace
from ..rl.q_learning import QLearning
from ..rl.sarsa_lambda import SarsaLambda
from ..rl.solvers import PretrainedQSolver, ProblemSolver, RandomSolver
from ..rl.tables import QTable
from .base import Agent, AgentParams, Observation, require_generator
from .qcbrl import Improvements, QcbrlAgent
from .qrl import TabularRlAgent, numeric_key, qualitative_state
from .random_agent import RandomAgent
from .tile_coding import tile_coding_agent

__all__ = [
    "AgentParams",
    "Observation",
    "make_agent",
    "make_solver",
    "methods",
    "pretrained_solver",
    "register_method",
]

AgentFactory = Callable[..., Agent]
"""``factory(space, n_actions, params, rng, numeric_dim, **kw) -> Agent``."""

_METHODS: dict[str, AgentFactory] = {}


def register_method(name: str, factory: AgentFactory, *, override: bool = False) -> None:
    """Make ``make_agent(name, ...)`` call ``factory(space, n_actions, params, rng, numeric_dim,
    **kw)``.

    Raises:
        ValueError: ``name`` is registered already (and ``override`` is false).
    """
    if name in _METHODS and not override and _METHODS[name] is not factory:
        raise ValueError(f"agent method {name!r} is already registered")
    _METHODS[name] = factory


def methods() -> list[str]:
    """Registered method names, sorted."""
    return sorted(_METHODS)


def make_solver(
    params: AgentParams, n_actions: int, rng: np.random.Generator, kind: str | None = None
) -> ProblemSolver:
    """The Problem Solver named by ``kind`` (default ``params.problem_solver``)."""
    kind = kind or params.problem_solver
    if kind == "sarsa_lambda":
        return SarsaLambda(
            n_actions,
            rng,
            alpha=params.alpha,
            gamma=params.gamma,
            lam=params.lam,
            epsilon=params.epsilon,
            traces=params.traces,
        )
    if kind == "q_learning":
        return QLearning(
            n_actions, rng, alpha=params.alpha, gamma=params.gamma, epsilon=params.epsilon
        )
    if kind == "random":
        return RandomSolver(n_actions, rng)
    raise ValueError(f"unknown problem solver {kind!r}")


def pretrained_solver(source: Any, rng: np.random.Generator) -> PretrainedQSolver:
    """A frozen greedy solver from a trained QRL agent (or any object with ``.q``) or a QTable."""
    q = source if isinstance(source, QTable) else getattr(source, "q", None)
    if not isinstance(q, QTable):
        raise TypeError(f"need a QTable or an agent with a .q QTable, got {type(source).__name__}")
    return PretrainedQSolver(q, rng)


def make_agent(
    method: str,
    space: ProblemSpace,
    n_actions: int,
    params: AgentParams,
    rng: np.random.Generator,
    numeric_dim: int = 0,
    **kw: Any,
) -> Agent:
    """Build the agent of ``method`` (see the module docstring).

    Keyword arguments: ``case_base`` (CaseBase) for the CBR methods; ``improvements``
    (:class:`~qcbrl_core.agents.qcbrl.Improvements`) for ``"qcbrl"``, ``"qcbrwm"``,
    ``"random-qcbrl"`` and ``"qcbrl+"`` (to study them one at a time); ``q_table`` (QTable) or
    ``qrl_agent`` for ``"qrl+qcbrl"``; anything a registered plug-in accepts.

    Raises:
        ValueError: Unknown method, a value out of range, or a missing argument of the method.
        TypeError: An argument of the wrong type (e.g. ``rng=0`` instead of a Generator).
    """
    factory = _METHODS.get(method) if isinstance(method, str) else None
    if factory is None:
        raise ValueError(
            f"make_agent: unknown agent method {method!r}; known: {', '.join(methods())}"
        )
    if not isinstance(space, ProblemSpace):
        raise TypeError(
            f"make_agent: space must be a ProblemSpace (e.g. QualitativeStateBuilder.space), "
            f"got {type(space).__name__}"
        )
    for name, value, low in (("n_actions", n_actions, 1), ("numeric_dim", numeric_dim, 0)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"make_agent: {name} must be an integer, got {value!r}")
        if value < low:
            raise ValueError(f"make_agent: {name} must be >= {low}, got {value}")
    if not isinstance(params, AgentParams):
        raise TypeError(
            f"make_agent: params must be an AgentParams (e.g. AgentParams.preset('gridworld')), "
            f"got {type(params).__name__}"
        )
    require_generator(rng, "make_agent")
    return factory(space, int(n_actions), params, rng, int(numeric_dim), **kw)


def _cbr(maintenance: bool, solver_kind: str | None = None, plus: bool = False) -> AgentFactory:
    def factory(
        space: ProblemSpace,
        n_actions: int,
        params: AgentParams,
        rng: np.random.Generator,
        numeric_dim: int = 0,
        case_base: CaseBase | None = None,
        improvements: Improvements | None = None,
    ) -> QcbrlAgent:
        if improvements is None and plus:
            improvements = Improvements.plus(params.epsilon)
        solver = make_solver(params, n_actions, rng, solver_kind)
        return QcbrlAgent(
            space,
            n_actions,
            params,
            rng,
            solver,
            maintenance=maintenance,
            case_base=case_base,
            improvements=improvements,
        )

    return factory


def _qrl_qcbrl(
    space: ProblemSpace,
    n_actions: int,
    params: AgentParams,
    rng: np.random.Generator,
    numeric_dim: int = 0,
    **kw: Any,
) -> QcbrlAgent:
    source = kw.pop("q_table", None) or kw.pop("qrl_agent", None)
    if source is None:
        raise ValueError("'qrl+qcbrl' needs q_table=QTable or qrl_agent=<trained QRL agent>")
    case_base = kw.pop("case_base", None)
    if kw:
        raise ValueError(f"unexpected arguments for 'qrl+qcbrl': {sorted(kw)}")
    return QcbrlAgent(
        space, n_actions, params, rng, pretrained_solver(source, rng), case_base=case_base
    )


def _qrl(
    space: ProblemSpace,
    n_actions: int,
    params: AgentParams,
    rng: np.random.Generator,
    numeric_dim: int = 0,
) -> TabularRlAgent:
    return TabularRlAgent(
        make_solver(params, n_actions, rng, "sarsa_lambda"), qualitative_state, rng
    )


def _qlearning(
    space: ProblemSpace,
    n_actions: int,
    params: AgentParams,
    rng: np.random.Generator,
    numeric_dim: int = 0,
) -> TabularRlAgent:
    if numeric_dim < 1:
        raise ValueError(
            "make_agent: method 'qlearning' learns on Observation.numeric: it needs "
            "numeric_dim >= 1 (the numeric features' dimension)"
        )
    return TabularRlAgent(
        make_solver(params, n_actions, rng, "q_learning"), numeric_key(numeric_dim), rng
    )


def _random(
    space: ProblemSpace,
    n_actions: int,
    params: AgentParams,
    rng: np.random.Generator,
    numeric_dim: int = 0,
) -> RandomAgent:
    return RandomAgent(n_actions, rng)


register_method("qcbrl", _cbr(True))
register_method("qcbrwm", _cbr(False))
register_method("qcbrl+", _cbr(True, plus=True))
register_method("random-qcbrl", _cbr(True, "random"))
register_method("qrl+qcbrl", _qrl_qcbrl)
register_method("qrl", _qrl)
register_method("qlearning", _qlearning)
register_method("random", _random)
register_method("rl", tile_coding_agent)
