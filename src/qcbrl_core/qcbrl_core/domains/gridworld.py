"""Standard gridworld of the paper's section 5.2.2 (Fig. 14, after rlcode's 5 x 5 gridworld).

Cells are ``(row, col)`` with row 0 the northern edge. Four moves: north, south, east, west; a move
off the grid (or into a ``#`` wall) leaves the agent in place. Entering the goal ends the episode
with +100, entering an obstacle (or lava) ends it with -100, every other step gives 0 (section
5.2.2). A per-episode step cap truncates the episode (``outcome = "out_of_time"``), which counts
as unsuccessful.

The 5 x 5 layout is rlcode's (the paper's footnote 2): agent in the north-west corner, goal at
(2, 2) guarded by two obstacles on its north (1, 2) and west (2, 1) sides, so the shortest path (6
steps) goes around them. The 10 x 10 and 15 x 15 layouts scale it by k = size / 5: every cell of
the 5 x 5 layout becomes a k x k block, obstacles fill their blocks and the goal is the block's
north-west cell (2k, 2k), again guarded on its north and west sides (shortest path 6k steps)::

    5 x 5        10 x 10
    S....        S.........
    ..X..        ..........
    .XG..        ....XX....
    .....        ....XX....
    .....        ..XXG.....
                 ..XX......
                 ..........
                 ..........   (and two more empty rows)

Legend of every layout: ``S`` start, ``G`` goal, ``X`` obstacle, ``L`` lava, ``#`` wall, ``.`` or
space free. Observations (see :mod:`qcbrl_core.domains.grid_features`) are precomputed per cell,
so a step allocates nothing.

Example:
    >>> env = GridWorld(standard_layout(5))
    >>> obs, info = env.reset(seed=0)
    >>> int(obs.numeric[0]), env.cell
    (0, (0, 0))
    >>> env.step(EAST)[1:4]
    (0.0, False, False)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from qcbrl_core.agents.base import Observation
from qcbrl_core.domains.grid_features import GridFeatureConfig, qualitative_table
from qcbrl_core.domains.grid_layout import GridLayout

NORTH, SOUTH, EAST, WEST = 0, 1, 2, 3
ACTION_NAMES: tuple[str, ...] = ("north", "south", "east", "west")
MOVES: tuple[tuple[int, int], ...] = ((-1, 0), (1, 0), (0, 1), (0, -1))
N_ACTIONS = 4

GOAL_REWARD = 100.0
HAZARD_REWARD = -100.0
STEP_REWARD = 0.0
DEFAULT_MAX_STEPS = 500
SIZES = (5, 10, 15)


def standard_layout(size: int) -> GridLayout:
    """The standard gridworld of side ``size`` (5, 10 or 15): rlcode's 5 x 5 scaled by size / 5.

    Raises:
        ValueError: ``size`` is not a positive multiple of 5.

    Example:
        >>> print(standard_layout(5).ascii())
        S....
        ..X..
        .XG..
        .....
        .....
    """
    if not isinstance(size, int) or size < 5 or size % 5:
        raise ValueError(
            f"gridworld size must be a positive multiple of 5 (5, 10, 15), got {size!r}"
        )
    k = size // 5
    rows = []
    for r in range(size):
        line = []
        for c in range(size):
            if (r, c) == (0, 0):
                line.append("S")
            elif (r, c) == (2 * k, 2 * k):
                line.append("G")
            elif (r // k, c // k) in ((1, 2), (2, 1)):
                line.append("X")
            else:
                line.append(".")
        rows.append("".join(line))
    return GridLayout.parse(f"gridworld_{size}x{size}", rows)


class GridWorld:
    """Gymnasium-style episodic gridworld on a :class:`GridLayout`.

    ``reset(seed)`` returns ``(Observation, info)``; ``step(action)`` returns ``(Observation,
    reward, terminated, truncated, info)``. The dynamics are deterministic, so ``seed`` only
    re-seeds :attr:`np_random` (kept for the Gymnasium contract). ``info`` carries ``cell``,
    ``layout`` and, at the end of an episode, ``success`` and ``outcome`` (``"goal"``,
    ``"obstacle"``/``"lava"`` or ``"out_of_time"``).

    Args:
        layout: The grid.
        max_steps: Step cap per episode (truncation); ``None`` for no cap.
        features: Qualitative-state configuration (objects, EOPRA granularity).
        goal_reward: Reward for entering the goal.
        hazard_reward: Reward for entering an obstacle or lava.
        step_reward: Reward of every other step (also of the step that hits the cap).
    """

    # Set by set_layout (from __init__ on).
    layout: GridLayout
    height: int
    width: int
    _start: int
    _goal: int
    _kind: tuple[int, ...]
    _next: tuple[tuple[int, ...], ...]

    n_actions = N_ACTIONS
    action_names = ACTION_NAMES

    def __init__(
        self,
        layout: GridLayout,
        max_steps: int | None = DEFAULT_MAX_STEPS,
        features: GridFeatureConfig | None = None,
        *,
        goal_reward: float = GOAL_REWARD,
        hazard_reward: float = HAZARD_REWARD,
        step_reward: float = STEP_REWARD,
    ) -> None:
        if max_steps is not None and (not isinstance(max_steps, int) or max_steps < 1):
            raise ValueError(f"max_steps must be a positive integer or None, got {max_steps!r}")
        self.max_steps = max_steps
        self.goal_reward = float(goal_reward)
        self.hazard_reward = float(hazard_reward)
        self.step_reward = float(step_reward)
        self.features = features or GridFeatureConfig()
        self.np_random = np.random.default_rng()
        self._observations: tuple[Observation, ...] = ()
        self._compiled: dict[GridLayout, _Compiled] = {}
        self.set_layout(layout)
        self._pos = self._start
        self._steps = 0

    def set_layout(self, layout: GridLayout) -> None:
        """Switch to another layout of the same size (takes effect at the next reset).

        Raises:
            ValueError: The layout's size differs from the current one.
        """
        if self._observations and (layout.height, layout.width) != (self.height, self.width):
            raise ValueError(
                f"layout {layout.name!r} is {layout.height}x{layout.width}, "
                f"expected {self.height}x{self.width}"
            )
        self.layout = layout
        self.height, self.width = layout.height, layout.width
        compiled = self._compiled.get(layout)
        if compiled is None:
            compiled = self._compiled[layout] = _compile(layout, self.features)
        self._start, self._goal, self._kind, self._next, self._observations = compiled
        self.qualitative_states = qualitative_table(layout, self.features)

    @property
    def cell(self) -> tuple[int, int]:
        """The agent's cell ``(row, col)``."""
        return divmod(self._pos, self.width)

    def observation(self, cell: int) -> Observation:
        """The (cached) observation of cell index ``cell``."""
        return self._observations[cell]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Start an episode at the layout's start cell."""
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        self._pos = self._start
        self._steps = 0
        return self._observations[self._pos], {"cell": self.cell, "layout": self.layout.name}

    def step(self, action: int) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        """Move one cell (reward rules in the module docstring).

        Raises:
            ValueError: ``action`` is not in ``[0, 4)``.
        """
        if not 0 <= action < N_ACTIONS:
            raise ValueError(f"gridworld action must be in [0, {N_ACTIONS}), got {action!r}")
        self._pos = pos = self._next[self._pos][action]
        self._steps += 1
        kind = self._kind[pos]
        obs = self._observations[pos]
        if kind == 1:
            return obs, self.goal_reward, True, False, self._end(True, "goal")
        if kind == 2:
            return obs, self.hazard_reward, True, False, self._end(False, self.layout.hazard_kind)
        if self.max_steps is not None and self._steps >= self.max_steps:
            return obs, self.step_reward, False, True, self._end(False, "out_of_time")
        return obs, self.step_reward, False, False, {}

    def _end(self, success: bool, outcome: str) -> dict[str, Any]:
        return {"success": success, "outcome": outcome, "cell": self.cell, "steps": self._steps}

    def shortest_path_length(self) -> int | None:
        """Length of the shortest hazard-free path from start to goal (BFS), ``None`` if none."""
        dist = {self._start: 0}
        frontier = [self._start]
        while frontier:
            nxt = []
            for cell in frontier:
                for target in self._next[cell]:
                    if target in dist or self._kind[target] == 2:
                        continue
                    dist[target] = dist[cell] + 1
                    if target == self._goal:
                        return dist[target]
                    nxt.append(target)
            frontier = nxt
        return None


#: What :func:`_compile` gives: start, goal, cell kinds, next-cell table, observations.
_Compiled = tuple[int, int, tuple[int, ...], tuple[tuple[int, ...], ...], tuple[Observation, ...]]


def _compile(layout: GridLayout, features: GridFeatureConfig) -> _Compiled:
    """Start, goal, cell kinds, next-cell table and cached observations of a layout."""
    width = layout.width
    n = layout.n_cells
    start = layout.start[0] * width + layout.start[1]
    goal = layout.goal[0] * width + layout.goal[1]
    kind = [0] * n  # 0 free, 1 goal, 2 hazard, 3 wall
    kind[goal] = 1
    for r, c in layout.hazards:
        kind[r * width + c] = 2
    for r, c in layout.walls:
        kind[r * width + c] = 3
    nxt = []
    for cell in range(n):
        r, c = divmod(cell, width)
        row = []
        for dr, dc in MOVES:
            rr, cc = r + dr, c + dc
            inside = 0 <= rr < layout.height and 0 <= cc < width
            target = rr * width + cc if inside else cell
            row.append(cell if kind[target] == 3 else target)  # walls and edges: stay
        nxt.append(tuple(row))
    table = qualitative_table(layout, features)
    observations = tuple(
        Observation(qualitative=tuple(table[cell].tolist()), numeric=_numeric(cell))
        for cell in range(n)
    )
    return start, goal, tuple(kind), tuple(nxt), observations


def _numeric(cell: int) -> np.ndarray:
    arr = np.array([float(cell)], dtype=np.float64)
    arr.setflags(write=False)
    return arr
