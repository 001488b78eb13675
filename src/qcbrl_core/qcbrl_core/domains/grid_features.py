"""Qualitative state of a grid cell: EOPRA relations of the goal and of the nearest hazards.

The Qualitative World Discretisation (paper section 4.2) of the gridworlds of section 5.2. The
problem description is ``P = {Ag: [goal, hazard_north, hazard_south, hazard_east, hazard_west]}``
(eq. 4), seen from the agent's cell. Cell ids never appear, so a case learned next to one lava
cell is retrieved next to any lava cell in the same relation, wherever the lava lies.

Choices (documented in docs/design/gridworld.md):

* Reference orientation: a grid agent has no heading, so the front is fixed to **north**; angles
  are counter-clockwise from north (west = left = 90 degrees, east = right = -90 degrees).
* Distance scale: one cell = 1 distance unit and the EOPRA elevation is 2.5, so the distance
  region boundaries (0.33, 0.66, 1.0, 1.5, 3.0) x 2.5 lie at 0.825, 1.65, 2.5, 3.75 and 7.5 cells:
  *very close* = a neighbouring cell (also diagonal), *close* = two cells, *far* = three,
  *very far* = four to seven, *farthest* = beyond. *at* only holds at distance 0 (EQ), which an
  agent never observes, because entering the goal or a hazard ends the episode. No cell distance
  (a square root of an integer) lies on a boundary.
* Goal: one full EOPRA_6 relation (8 orientation x 6 distance regions + EQ; the CND of Fig. 5).
* Hazards (default ``hazards="rays"``): one object per move direction, the nearest obstacle/lava
  cell straight ahead in that direction (the ray stops at a wall or the grid edge). Its EOPRA
  orientation is fixed by the slot (north = front, south = back, east = right, west = left), so
  the slot holds the distance region, compared on the distance chain of the CND; no hazard
  ahead reads *farthest*. "Lava right next to me in the direction I would move" is thus never
  similar to "nothing there" (4 CND steps), whereas a hazard one region farther is.
* ``hazards="nearest"`` (an alternative kept for comparison): slot 1 is the nearest hazard
  (Euclidean; ties to the hazard closest in angle to the goal direction, then the lowest cell
  index), every further slot the nearest hazard in an orientation region not yet taken, each a
  full EOPRA relation; a slot with no hazard left reads ``front, farthest``.

Example:
    >>> from qcbrl_core.domains.gridworld import standard_layout
    >>> cfg = GridFeatureConfig()
    >>> table = qualitative_table(standard_layout(5), cfg)
    >>> describe_state(table[0], cfg)  # the start cell: goal right-back, nothing straight ahead
    'goal=rb,f north=ft south=ft east=ft west=ft'
    >>> describe_state(table[2], cfg)  # cell (0, 2): the obstacle (1, 2) right below
    'goal=b,c north=ft south=vc east=ft west=ft'
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from qcbrl_core.cbr.builder import ObjectSlot, QualitativeStateBuilder
from qcbrl_core.domains.grid_layout import GridLayout
from qcbrl_core.qualitative import Cnd, EopraConfig, relation_name

GRID_ELEVATION = 2.5


HAZARD_MODES = ("rays", "nearest")
RAY_NAMES = ("north", "south", "east", "west")  # the move directions, in action order
RAYS = ((-1, 0), (1, 0), (0, 1), (0, -1))


@dataclass(frozen=True)
class GridFeatureConfig:
    """Objects and granularity of the grid qualitative state.

    Attributes:
        elevation: EOPRA elevation in cells (distance boundaries are multiplied by it).
        hazards: ``"rays"``: one slot per move direction, the nearest hazard straight ahead in
            that direction (the ray stops at a wall or the grid edge); ``"nearest"``: the nearest
            hazards (see :func:`qualitative_table`).
        hazard_slots: Number of hazard slots in ``"nearest"`` mode (0 or more).
    """

    elevation: float = GRID_ELEVATION
    hazards: str = "rays"
    hazard_slots: int = 2

    def __post_init__(self) -> None:
        if not (math.isfinite(self.elevation) and self.elevation > 0):
            raise ValueError(f"grid elevation must be finite and > 0, got {self.elevation!r}")
        if self.hazards not in HAZARD_MODES:
            raise ValueError(f"hazards must be one of {HAZARD_MODES}, got {self.hazards!r}")
        if not isinstance(self.hazard_slots, int) or self.hazard_slots < 0:
            raise ValueError(f"hazard_slots must be an integer >= 0, got {self.hazard_slots!r}")

    @property
    def eopra(self) -> EopraConfig:
        """The EOPRA_6 discretisation at this elevation."""
        return _eopra(self.elevation)

    @property
    def n_hazard_slots(self) -> int:
        """Hazard objects in the problem description."""
        return len(RAYS) if self.hazards == "rays" else self.hazard_slots

    @property
    def n_slots(self) -> int:
        """Objects in the problem description: the goal and the hazard slots."""
        return 1 + self.n_hazard_slots

    @property
    def slot_names(self) -> tuple[str, ...]:
        """Names of the object slots."""
        if self.hazards == "rays":
            return ("goal", *(f"hazard_{n}" for n in RAY_NAMES))
        return ("goal", *(f"hazard_{i + 1}" for i in range(self.hazard_slots)))

    @property
    def absent(self) -> int:
        """Index standing for "no hazard in this slot": farthest (front, farthest if nearest)."""
        return self.eopra.n_distances - 1

    @property
    def builder(self) -> QualitativeStateBuilder:
        """The :class:`QualitativeStateBuilder` of this state: the goal as a full relation, the
        hazard slots distance-only (``"rays"``) or full (``"nearest"``), absent = farthest."""
        return _builder(self)


@functools.lru_cache(maxsize=8)
def _builder(config: GridFeatureConfig) -> QualitativeStateBuilder:
    hazard = "distance" if config.hazards == "rays" else "full"
    slots = [ObjectSlot("goal")]
    slots += [ObjectSlot(n, hazard, absent=config.absent) for n in config.slot_names[1:]]
    return QualitativeStateBuilder(slots, config.eopra)


@functools.lru_cache(maxsize=8)
def _eopra(elevation: float) -> EopraConfig:
    return EopraConfig(elevation=elevation)


def describe_relation(index: int, config: GridFeatureConfig | None = None) -> str:
    """Short name (``"orientation,distance"``) of a relation index."""
    return relation_name(index, (config or GridFeatureConfig()).eopra)


def describe_state(problem: Sequence[int], config: GridFeatureConfig | None = None) -> str:
    """People-readable problem description, one ``slot=relation`` per object."""
    cfg = config or GridFeatureConfig()
    parts = []
    for name, value in zip(cfg.slot_names, problem, strict=True):
        if name == "goal" or cfg.hazards == "nearest":
            text = relation_name(int(value), cfg.eopra)
        else:
            text = cfg.eopra.distance_names[int(value)]
        parts.append(f"{name.removeprefix('hazard_')}={text}")
    return " ".join(parts)


def grid_relations(
    d_row: np.ndarray, d_col: np.ndarray, config: GridFeatureConfig, slot: int = 0
) -> np.ndarray:
    """EOPRA relation indices of objects at cell offsets ``(d_row, d_col)`` from the agent.

    Row offsets grow southwards, column offsets eastwards; north is the front. The builder's
    observer frame is x = north (-row), y = west (-column), heading 0 (north), so that its
    angles are counter-clockwise from north; ``slot`` is the builder slot whose relation kind
    and discretisation are used (default the goal's, a full relation).

    Example:
        >>> cfg = GridFeatureConfig()
        >>> rel = grid_relations(np.array([-1, 0, 2]), np.array([0, 1, 0]), cfg)
        >>> [describe_relation(int(r)) for r in rel]
        ['f,vc', 'r,vc', 'b,c']
    """
    north = -np.asarray(d_row, dtype=np.float64)
    west = -np.asarray(d_col, dtype=np.float64)
    return config.builder.relations(slot, np.hypot(north, west), np.arctan2(west, north))


def qualitative_table(layout: GridLayout, config: GridFeatureConfig) -> np.ndarray:
    """Problem description of every cell: int64 array ``(n_cells, config.n_slots)``, read-only.

    Cached per (layout, config): switching between lava layouts costs a dictionary lookup.
    """
    return _qualitative_table(layout, config)


@functools.lru_cache(maxsize=64)
def _qualitative_table(layout: GridLayout, config: GridFeatureConfig) -> np.ndarray:
    h, w = layout.height, layout.width
    rows, cols = np.divmod(np.arange(h * w), w)
    table = np.full((h * w, config.n_slots), config.absent, dtype=np.int64)
    goal_r, goal_c = layout.goal
    table[:, 0] = grid_relations(goal_r - rows, goal_c - cols, config)
    if config.hazards == "rays":
        _ray_slots(layout, config, table)
        table.setflags(write=False)
        return table
    hazards = sorted(layout.hazards)
    if config.hazard_slots == 0 or not hazards:
        table.setflags(write=False)
        return table
    hz = np.array(hazards, dtype=np.int64)
    n_dist = config.eopra.n_distances
    goal_angle = np.arctan2(-(goal_c - cols), -(goal_r - rows))
    for cell in range(h * w):
        dr = hz[:, 0] - rows[cell]
        dc = hz[:, 1] - cols[cell]
        dist = np.hypot(dr, dc)
        ang = np.arctan2(-dc, -dr)
        off = np.abs((ang - goal_angle[cell] + np.pi) % (2 * np.pi) - np.pi)
        order = np.lexsort((np.arange(len(hz)), np.round(off, 9), np.round(dist, 9)))
        rel = grid_relations(dr[order], dc[order], config, slot=1)
        taken: set[int] = set()
        slot = 1
        for r in rel.tolist():
            region = r // n_dist
            if region in taken:
                continue
            table[cell, slot] = r
            taken.add(region)
            slot += 1
            if slot > config.hazard_slots:
                break
    table.setflags(write=False)
    return table


def _ray_slots(layout: GridLayout, config: GridFeatureConfig, table: np.ndarray) -> None:
    """Fill slots 1-4: distance region of the nearest hazard straight ahead in each direction."""
    h, w = layout.height, layout.width
    relation = config.builder.relation
    for cell in range(h * w):
        r0, c0 = divmod(cell, w)
        for slot, (dr, dc) in enumerate(RAYS, start=1):
            r, c, k = r0 + dr, c0 + dc, 1
            while 0 <= r < h and 0 <= c < w and (r, c) not in layout.walls:
                if (r, c) in layout.hazards:
                    table[cell, slot] = relation(slot, float(k))
                    break
                r, c, k = r + dr, c + dc, k + 1


def problem_cnds(config: GridFeatureConfig) -> list[Cnd]:
    """The CND of every object slot, for the ProblemSpace of the case base.

    The goal uses the full EOPRA CND (Fig. 5). A ray slot's orientation is fixed by its
    direction, so only its distance varies: it uses the distance chain (at - ... - farthest).
    In ``"nearest"`` mode every hazard slot uses the full CND.
    """
    return list(config.builder.space.cnds)
