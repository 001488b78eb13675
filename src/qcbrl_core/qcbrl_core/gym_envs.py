"""Gymnasium environments of qcbrl's worlds, registered under the ``qcbrl/`` namespace.

Importing this module registers seven environments with :func:`gymnasium.register`:
``qcbrl/Gridworld-5-v0``, ``qcbrl/Gridworld-10-v0``, ``qcbrl/Gridworld-15-v0`` and
``qcbrl/Lava-v0`` (classes below) and ``qcbrl/HFO-1v0-v0``, ``qcbrl/HFO-1v1-v0``,
``qcbrl/HFO-1v2-v0`` (:class:`qcbrl_sim.gym_env.HfoGymEnv`, found by string entry point, so that
qcbrl_core never imports the simulator). Gymnasium 1.x loads no plugins by itself: import this
module first, or name it in the id, ``gymnasium.make("qcbrl_core.gym_envs:qcbrl/HFO-1v1-v0")``.

Every environment wraps the very class the project's experiments use (:class:`GridWorld`,
:class:`LavaWorld`, :class:`qcbrl_sim.hfo_env.HfoEnv`): the same seed and actions give the same
episodes. Observations are ``Observation.numeric`` as a float64 ``Box`` (HFO: the paper's four
features normalised to [-1, 1]; grids: the cell index); :class:`QualitativeObservation` turns
them into the qualitative problem, a ``MultiDiscrete`` of the ProblemSpace's sizes. Actions are
``Discrete``. ``info`` carries ``qualitative`` at every step and, at the end of an episode,
``success`` and ``outcome``. ``render_mode="rgb_array"`` draws an overview of the world.

Example:
    >>> import gymnasium
    >>> env = QualitativeObservation(gymnasium.make("qcbrl/Gridworld-5-v0"))
    >>> obs, info = env.reset(seed=0)
    >>> obs.tolist(), env.observation_space
    ([33, 5, 5, 5, 5], MultiDiscrete([49  6  6  6  6]))
    >>> obs, reward, terminated, truncated, info = env.step(2)  # east
    >>> reward, terminated, info["qualitative"]
    (0.0, False, (26, 5, 2, 5, 5))
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from .agents.base import Observation
from .cbr.similarity import ProblemSpace
from .domains.grid_features import GridFeatureConfig
from .domains.gridworld import ACTION_NAMES, DEFAULT_MAX_STEPS, GridWorld, standard_layout
from .domains.lava import LavaWorld
from .domains.soccer import HFO_SCENARIOS
from .envs import Env

__all__ = [
    "GridworldEnv",
    "LavaEnv",
    "QcbrlGymEnv",
    "QualitativeObservation",
    "register_envs",
]

NAMESPACE = "qcbrl"


class QcbrlGymEnv(gymnasium.Env[np.ndarray, np.int64]):
    """A qcbrl environment (the :class:`~qcbrl_core.envs.Env` protocol) as a Gymnasium ``Env``.

    Args:
        core: The wrapped environment (its ``reset(seed)`` seeds its own generator).
        problem_space: The ProblemSpace of ``Observation.qualitative``.
        low: Lower bounds of ``Observation.numeric``.
        high: Upper bounds of ``Observation.numeric``.
        n_actions: Size of the ``Discrete`` action space.
        render_mode: ``None`` or ``"rgb_array"``.

    Subclasses draw the overview in :meth:`_frame`.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        core: Env,
        problem_space: ProblemSpace,
        low: np.ndarray,
        high: np.ndarray,
        n_actions: int,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.core = core
        self.problem_space = problem_space
        self.observation_space = spaces.Box(
            np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64), dtype=np.float64
        )
        self.action_space = spaces.Discrete(n_actions)
        self._n_actions = n_actions
        self.qualitative_space = spaces.MultiDiscrete(np.array(problem_space.sizes))
        self.render_mode = render_mode
        self._last: Observation | None = None

    @property
    def qualitative(self) -> tuple[int, ...]:
        """The qualitative problem of the last observation.

        Raises:
            RuntimeError: Before the first ``reset``.
        """
        if self._last is None:
            raise RuntimeError(f"{type(self).__name__}: call reset() before reading observations")
        return self._last.qualitative

    def _core_reset(
        self, seed: int | None, options: dict[str, Any] | None
    ) -> tuple[Observation, dict[str, Any]]:
        return self.core.reset(seed=seed)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``seed`` seeds the wrapped environment (as the experiments do)."""
        super().reset(seed=seed)
        obs, info = self._core_reset(seed, options)
        self._last = obs
        return self._numeric(obs), {**info, "qualitative": obs.qualitative}

    def step(
        self, action: np.int64 | int
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One decision of the wrapped environment.

        Raises:
            ValueError: ``action`` is not in the action space.
        """
        a = int(action)
        if not 0 <= a < self._n_actions:
            raise ValueError(f"action must be in [0, {self._n_actions}), got {action!r}")
        obs, reward, terminated, truncated, info = self.core.step(a)
        self._last = obs
        info = {**info, "qualitative": obs.qualitative}
        return self._numeric(obs), float(reward), bool(terminated), bool(truncated), info

    @staticmethod
    def _numeric(obs: Observation) -> np.ndarray:
        """A fresh float64 copy (the wrapped environments may cache their arrays)."""
        return np.array(obs.numeric, dtype=np.float64)

    def render(self) -> np.ndarray | None:
        """An RGB overview (H x W x 3 uint8) with ``render_mode="rgb_array"``, else ``None``."""
        if self.render_mode != "rgb_array":
            return None
        return self._frame()

    def _frame(self) -> np.ndarray:
        raise NotImplementedError


class QualitativeObservation(gymnasium.ObservationWrapper[np.ndarray, np.int64, np.ndarray]):
    """Observations as the qualitative problem (``MultiDiscrete``, one relation per object).

    Args:
        env: A qcbrl Gymnasium environment (possibly wrapped, e.g. by ``gymnasium.make``).

    Raises:
        TypeError: ``env`` is not a qcbrl environment.
    """

    def __init__(self, env: gymnasium.Env[np.ndarray, np.int64]) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, QcbrlGymEnv):
            raise TypeError(
                f"QualitativeObservation wraps a qcbrl environment, got {type(base).__name__}"
            )
        self._base = base
        self.observation_space = base.qualitative_space

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """The qualitative problem of the observation just returned (int64)."""
        return np.array(self._base.qualitative, dtype=np.int64)


# --- grid worlds --------------------------------------------------------------------------------

_GRID_COLOURS = {
    "free": (245, 245, 240),
    "obstacle": (90, 90, 90),
    "lava": (230, 90, 20),
    "wall": (40, 40, 40),
    "goal": (60, 180, 75),
    "agent": (30, 90, 220),
}
_CELL_PX = 16


class _GridGymEnv(QcbrlGymEnv):
    """A :class:`GridWorld` (or subclass) as a Gymnasium environment."""

    core: GridWorld

    def __init__(self, world: GridWorld, render_mode: str | None) -> None:
        n = world.height * world.width
        super().__init__(
            world,
            world.features.builder.space,
            np.zeros(1),
            np.full(1, n - 1.0),
            world.n_actions,
            render_mode,
        )
        self.action_names = ACTION_NAMES

    def _frame(self) -> np.ndarray:
        """The grid, one 16 x 16 px square per cell, the agent as a blue square."""
        world = self.core
        layout = world.layout
        img = np.empty((world.height * _CELL_PX, world.width * _CELL_PX, 3), dtype=np.uint8)
        hazard = "lava" if layout.hazard_kind == "lava" else "obstacle"
        for r in range(world.height):
            for c in range(world.width):
                kind = "free"
                if (r, c) in layout.walls:
                    kind = "wall"
                elif (r, c) in layout.hazards:
                    kind = hazard
                elif (r, c) == layout.goal:
                    kind = "goal"
                block = img[r * _CELL_PX : (r + 1) * _CELL_PX, c * _CELL_PX : (c + 1) * _CELL_PX]
                block[:] = _GRID_COLOURS[kind]
                block[0, :] = block[:, 0] = (200, 200, 200)
        r, c = world.cell
        m = _CELL_PX // 4
        img[
            r * _CELL_PX + m : (r + 1) * _CELL_PX - m, c * _CELL_PX + m : (c + 1) * _CELL_PX - m
        ] = _GRID_COLOURS["agent"]
        return img


class GridworldEnv(_GridGymEnv):
    """The standard gridworld of section 5.2.2 (``qcbrl/Gridworld-{5,10,15}-v0``).

    Args:
        size: 5, 10 or 15.
        max_steps: Step cap (truncation), as :class:`GridWorld`.
        features: Qualitative-state configuration (default: the experiments').
        render_mode: ``None`` or ``"rgb_array"``.
        **rewards: ``goal_reward``, ``hazard_reward``, ``step_reward``.
    """

    def __init__(
        self,
        size: int = 5,
        max_steps: int | None = DEFAULT_MAX_STEPS,
        features: GridFeatureConfig | None = None,
        render_mode: str | None = None,
        **rewards: float,
    ) -> None:
        world = GridWorld(standard_layout(size), max_steps, features, **rewards)
        super().__init__(world, render_mode)


class LavaEnv(_GridGymEnv):
    """The lava world of section 5.2.3 (``qcbrl/Lava-v0``).

    Args:
        phase: ``"train"`` (training layout) or ``"test"`` (a test layout drawn per episode from
            the seeded generator); ``reset(options={"layout": name})`` picks one.
        max_steps: Step cap (truncation).
        features: Qualitative-state configuration.
        render_mode: ``None`` or ``"rgb_array"``.
        **rewards: ``goal_reward``, ``hazard_reward``, ``step_reward``.
    """

    core: LavaWorld

    def __init__(
        self,
        phase: str = "train",
        max_steps: int | None = DEFAULT_MAX_STEPS,
        features: GridFeatureConfig | None = None,
        render_mode: str | None = None,
        **rewards: float,
    ) -> None:
        super().__init__(LavaWorld(phase, max_steps, features, **rewards), render_mode)

    def _core_reset(
        self, seed: int | None, options: dict[str, Any] | None
    ) -> tuple[Observation, dict[str, Any]]:
        return self.core.reset(seed=seed, options=options)


# --- registration ---------------------------------------------------------------------------------


def register_envs() -> list[str]:
    """Register the seven environments (again: idempotent); returns their ids."""
    ids = []
    entries: list[tuple[str, str, dict[str, Any]]] = [
        (f"Gridworld-{s}", f"{__name__}:GridworldEnv", {"size": s}) for s in (5, 10, 15)
    ]
    entries.append(("Lava", f"{__name__}:LavaEnv", {}))
    entries += [(f"HFO-{s}", "qcbrl_sim.gym_env:HfoGymEnv", {"scenario": s}) for s in HFO_SCENARIOS]
    for name, entry_point, kwargs in entries:
        env_id = f"{NAMESPACE}/{name}-v0"
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=entry_point, kwargs=kwargs)
        ids.append(env_id)
    return ids


ENV_IDS: tuple[str, ...] = tuple(register_envs())
