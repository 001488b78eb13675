"""Qualitative distance and similarity between problems (paper equations 7 and 8).

A :class:`ProblemSpace` holds one CND per object slot of the problem description. ``Dist_Q`` sums
the slots' ``Dmin`` (eq. 7). ``Sim_Q = (M - Dist_Q) / M`` (eq. 8) with ``M = sum of the slots'
CND_MaxDist``; when every slot uses the same CND this is exactly the paper's
``CND_MaxDist x v``, and with mixed CNDs it keeps Sim_Q in [0, 1] with 0 only for the farthest
problem in every slot.

Example:
    >>> from qcbrl_core.qualitative import full_cnd
    >>> space = ProblemSpace.uniform(full_cnd(), 4)
    >>> space.sim_q((0, 0, 0, 0), (0, 0, 0, 0))
    1.0
    >>> space.dist_q((0, 0, 0, 0), (1, 0, 0, 6)), space.max_total
    (2, 32)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..qualitative.cnd import Cnd


@dataclass(frozen=True)
class ProblemSpace:
    """The qualitative problem description: one CND per object slot.

    Attributes:
        cnds: The CND of each slot, in problem order.
        slot_names: Optional names of the slots (e.g. ``"goal"``), for people and files.
    """

    cnds: tuple[Cnd, ...]
    slot_names: tuple[str, ...] = ()
    _tables: tuple[np.ndarray, ...] = field(default=(), repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "cnds", tuple(self.cnds))
        if not self.cnds:
            raise ValueError("a ProblemSpace needs at least one slot")
        names = tuple(self.slot_names) or tuple(f"obj{i + 1}" for i in range(len(self.cnds)))
        if len(names) != len(self.cnds):
            raise ValueError(f"{len(names)} slot names for {len(self.cnds)} slots")
        object.__setattr__(self, "slot_names", names)
        object.__setattr__(self, "_tables", tuple(c.dmin for c in self.cnds))

    @classmethod
    def uniform(cls, cnd: Cnd, slots: int, slot_names: Sequence[str] = ()) -> ProblemSpace:
        """A space of ``slots`` objects that all use ``cnd``."""
        return cls(tuple([cnd] * slots), tuple(slot_names))

    @property
    def n_slots(self) -> int:
        """``v``, the number of objects in a problem."""
        return len(self.cnds)

    @property
    def sizes(self) -> tuple[int, ...]:
        """Number of relations of each slot."""
        return tuple(c.size for c in self.cnds)

    @property
    def max_total(self) -> int:
        """Normaliser of eq. 8: sum of the slots' ``CND_MaxDist``."""
        return sum(c.max_dist for c in self.cnds)

    @property
    def tables(self) -> tuple[np.ndarray, ...]:
        """Per-slot ``Dmin`` matrices (uint8, read-only)."""
        return self._tables

    def validate(self, problem: Sequence[int], what: str = "problem") -> tuple[int, ...]:
        """Check a problem against this space and return it as a tuple of ints.

        Raises:
            ValueError: Wrong length or a relation index outside its slot's CND.
        """
        p = tuple(int(x) for x in problem)
        if len(p) != self.n_slots:
            raise ValueError(f"{what} has {len(p)} slots, the problem space has {self.n_slots}")
        for i, (x, c) in enumerate(zip(p, self.cnds, strict=True)):
            if not 0 <= x < c.size:
                raise ValueError(
                    f"{what} slot {i} ({self.slot_names[i]}): relation {x} outside [0, {c.size})"
                )
        return p

    def dist_q(self, p: Sequence[int], c: Sequence[int]) -> int:
        """``Dist_Q(p, c) = sum_i Dmin(Obj_i^c, Obj_i^p)`` (eq. 7)."""
        return sum(int(t[a, b]) for t, a, b in zip(self._tables, c, p, strict=True))

    def sim_from_dist(self, dist: int) -> float:
        """``Sim_Q`` for a given ``Dist_Q`` (eq. 8)."""
        m = self.max_total
        return (m - dist) / m if m else 1.0

    def sim_q(self, p: Sequence[int], c: Sequence[int]) -> float:
        """``Sim_Q(p, c)`` in [0, 1] (eq. 8).

        Example:
            >>> from qcbrl_core.qualitative import orientation_cnd
            >>> ProblemSpace.uniform(orientation_cnd(), 2).sim_q((0, 0), (4, 4))
            0.0
        """
        return self.sim_from_dist(self.dist_q(p, c))

    def max_dist_within(self, threshold: float) -> int:
        """Largest ``Dist_Q`` whose ``Sim_Q >= threshold`` (-1 if none), from :meth:`sim_from_dist`.

        Used by the fast retrieval so that it agrees exactly with a float comparison of Sim_Q.

        Example:
            >>> from qcbrl_core.qualitative import full_cnd
            >>> ProblemSpace.uniform(full_cnd(), 4).max_dist_within(0.9)  # 32 * 0.1 = 3.2
            3
        """
        ok = [d for d in range(self.max_total + 1) if self.sim_from_dist(d) >= threshold]
        return max(ok) if ok else -1

    def encode(self, problem: Sequence[int] | np.ndarray) -> int:
        """A unique integer key of a (valid) problem, mixed-radix over the slot sizes."""
        key = 0
        for x, s in zip(problem, self.sizes, strict=True):
            key = key * s + int(x)
        return key

    def describe(self) -> dict[str, Any]:
        """JSON-able description of this space (stored in case-base files to refuse others)."""
        slots = zip(self.slot_names, self.cnds, strict=True)
        return {"slots": [{"name": n, **c.describe()} for n, c in slots]}
