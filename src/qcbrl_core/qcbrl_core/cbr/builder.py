"""The Qualitative World Discretisation (paper section 4.2) as a public builder.

(It lives in ``cbr/`` beside :class:`ProblemSpace`, which it builds: ``qualitative/`` is the
lowest layer of qcbrl_core and knows nothing of problems and cases.)

From an oriented observer (position, heading, elevation) and named objects (positions, or
``None`` for an object that is absent) a :class:`QualitativeStateBuilder` gives the problem tuple
``P = {Ag: [rel(Ag, o_1), ..., rel(Ag, o_v)]}`` (eq. 4) and the matching
:class:`~qcbrl_core.cbr.similarity.ProblemSpace` (one CND per object). Each object slot chooses
its relation:

* ``"full"``: the EOPRA relation (orientation region x distance region, plus EQ at distance 0),
  compared on the full CND (Fig. 5);
* ``"distance"``: the distance region only, on the chain at - very close - ... - farthest;
* ``"orientation"``: the orientation region only, on the ring front - left front - ... .

Conventions (the ones the soccer and grid features use):

* angles are radians counter-clockwise from the observer's heading (REP-103: x forward, y left);
  an object straight ahead is *front*, one on the left *left*;
* distances are in the units of the EOPRA boundaries times the observer's ``elevation`` (the
  scale of its elevated point, section 4.2): an observer twice as tall sees *close* twice as far;
* an absent object reads *front, farthest* (``"full"``), *farthest* (``"distance"``) or *front*
  (``"orientation"``) unless the slot names its own ``absent`` index;
* a slot may carry its own :class:`EopraConfig` (a scalar that is not a metric distance, e.g.
  the soccer features' open goal angle in degrees): it is used as given, elevation ignored.

Example:
    >>> b = QualitativeStateBuilder(["goal", ObjectSlot("lava", "distance")])
    >>> b.space.slot_names, b.space.sizes
    (('goal', 'lava'), (49, 6))
    >>> me = Observer(0.0, 0.0, heading=math.pi / 2)  # looking along +y
    >>> p = b.build(me, {"goal": (0.0, 2.0), "lava": None})
    >>> b.describe(p)
    'goal=f,vf lava=ft'
    >>> b.build(me, {"goal": (-1.2, 0.0), "lava": (0.0, -0.5)})  # goal to the left, lava behind
    (15, 1)
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..qualitative.cnd import KINDS, make_cnd
from ..qualitative.eopra import (
    DEFAULT_EOPRA,
    EopraConfig,
    discretise_distance,
    discretise_distances,
    discretise_orientation,
    discretise_orientations,
    relation_index,
    relation_indices,
    relation_name,
)
from .similarity import ProblemSpace

__all__ = ["RELATIONS", "ObjectSlot", "Observer", "QualitativeStateBuilder"]

#: The relation kinds an object slot may use.
RELATIONS: tuple[str, ...] = KINDS

Point = tuple[float, float]


@dataclass(frozen=True)
class Observer:
    """The agent that looks: position, heading and elevation.

    Attributes:
        x: Position along the frame's x axis.
        y: Position along the frame's y axis.
        heading: Direction of the observer's front, radians counter-clockwise from +x.
        elevation: Scale of the observer's elevated point (multiplies the distance boundaries);
            ``None`` keeps the builder's :attr:`EopraConfig.elevation`.
    """

    x: float
    y: float
    heading: float = 0.0
    elevation: float | None = None

    def __post_init__(self) -> None:
        for name in ("x", "y", "heading"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"Observer.{name} must be a finite number, got {v!r}")
        e = self.elevation
        if e is not None and (
            isinstance(e, bool) or not isinstance(e, (int, float)) or not (0 < e < math.inf)
        ):
            raise ValueError(f"Observer.elevation must be a finite number > 0, got {e!r}")


@dataclass(frozen=True)
class ObjectSlot:
    """One object of the problem description.

    Attributes:
        name: The object's name (a key of the mapping given to
            :meth:`QualitativeStateBuilder.build`).
        relation: ``"full"``, ``"distance"`` or ``"orientation"``.
        config: The slot's own discretisation (used as given); ``None``: the builder's, at the
            observer's elevation.
        absent: The index an absent object reads; ``None``: front/farthest (module docstring).
    """

    name: str
    relation: str = "full"
    config: EopraConfig | None = None
    absent: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"ObjectSlot.name must be a non-empty string, got {self.name!r}")
        if self.relation not in RELATIONS:
            raise ValueError(
                f"ObjectSlot {self.name!r}: relation must be one of {RELATIONS}, "
                f"got {self.relation!r}"
            )


class QualitativeStateBuilder:
    """Problem tuples and their ProblemSpace from an observer and named objects.

    Args:
        objects: The object slots, in problem order (a bare name is a ``"full"`` slot).
        eopra: The EOPRA discretisation of the slots without their own (the paper's by default).

    Raises:
        ValueError: No slot, duplicate names, or an ``absent`` index outside the slot's CND.
    """

    def __init__(
        self, objects: Sequence[ObjectSlot | str], eopra: EopraConfig = DEFAULT_EOPRA
    ) -> None:
        slots = tuple(o if isinstance(o, ObjectSlot) else ObjectSlot(o) for o in objects)
        if not slots:
            raise ValueError("a QualitativeStateBuilder needs at least one object slot")
        names = [s.name for s in slots]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"duplicate object names {dupes}")
        self.slots = slots
        self.eopra = eopra
        self.names = tuple(names)
        self._index = {n: i for i, n in enumerate(names)}
        self.space = ProblemSpace(
            tuple(make_cnd(s.relation, s.config or eopra) for s in slots), self.names
        )
        self.absent = tuple(
            self._absent_index(s, size) for s, size in zip(slots, self.space.sizes, strict=True)
        )

    def _absent_index(self, slot: ObjectSlot, size: int) -> int:
        if slot.absent is None:
            cfg = slot.config or self.eopra
            return 0 if slot.relation == "orientation" else cfg.n_distances - 1
        if isinstance(slot.absent, bool) or not isinstance(slot.absent, int):
            raise ValueError(f"ObjectSlot {slot.name!r}: absent must be an integer index")
        if not 0 <= slot.absent < size:
            raise ValueError(
                f"ObjectSlot {slot.name!r}: absent index {slot.absent} outside [0, {size})"
            )
        return slot.absent

    def slot(self, name: str) -> int:
        """Position of the object ``name`` in the problem.

        Raises:
            KeyError: No such object (the message lists the known ones).
        """
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"unknown object {name!r}; known: {', '.join(self.names)}") from None

    def config(self, slot: int, elevation: float | None = None) -> EopraConfig:
        """The discretisation of ``slot`` for an observer of ``elevation``."""
        own = self.slots[slot].config
        if own is not None:
            return own
        return _at_elevation(self.eopra, elevation)

    # -- one relation from polar coordinates -------------------------------------------------
    def relation(
        self, slot: int, distance: float, angle: float = 0.0, elevation: float | None = None
    ) -> int:
        """The relation index of an object at ``distance`` and ``angle`` (radians, from the
        observer's front) in ``slot``; the angle is ignored by a ``"distance"`` slot, the
        distance by an ``"orientation"`` slot.

        Raises:
            ValueError: NaN, infinite or negative distance, non-finite angle.
        """
        s = self.slots[slot]
        cfg = self.config(slot, elevation)
        if s.relation == "full":
            return relation_index(distance, angle, cfg, name=s.name)
        if s.relation == "distance":
            return discretise_distance(distance, cfg, name=f"{s.name} distance")
        return discretise_orientation(angle, cfg, name=f"{s.name} angle")

    def relations(
        self,
        slot: int,
        distances: np.ndarray,
        angles: np.ndarray,
        elevation: float | None = None,
    ) -> np.ndarray:
        """Vectorised :meth:`relation` (int64 array)."""
        s = self.slots[slot]
        cfg = self.config(slot, elevation)
        if s.relation == "full":
            return relation_indices(distances, angles, cfg, name=s.name)
        if s.relation == "distance":
            return discretise_distances(distances, cfg, name=f"{s.name} distances")
        return discretise_orientations(angles, cfg, name=f"{s.name} angles")

    # -- whole problems ----------------------------------------------------------------------
    def build_polar(
        self,
        objects: Mapping[str, tuple[float, float] | None],
        elevation: float | None = None,
    ) -> tuple[int, ...]:
        """The problem of objects given as ``(distance, angle)`` from the observer (``None``:
        absent). Every slot must be named, and nothing else.

        Raises:
            ValueError: A slot missing from ``objects``, an unknown name, or a bad value.
        """
        self._check_names(objects)
        out = []
        for i, name in enumerate(self.names):
            polar = objects[name]
            out.append(self.absent[i] if polar is None else self.relation(i, *polar, elevation))
        return tuple(out)

    def build(self, observer: Observer, objects: Mapping[str, Point | None]) -> tuple[int, ...]:
        """The problem seen by ``observer`` of objects at field positions ``(x, y)`` (``None``:
        absent). Every slot must be named, and nothing else.

        Raises:
            ValueError: A slot missing from ``objects``, an unknown name, or a bad position.
        """
        self._check_names(objects)
        polar: dict[str, tuple[float, float] | None] = {}
        for name, pos in objects.items():
            polar[name] = None if pos is None else self.polar(observer, pos, name)
        return self.build_polar(polar, observer.elevation)

    @staticmethod
    def polar(observer: Observer, position: Point, name: str = "object") -> tuple[float, float]:
        """``(distance, angle)`` of ``position`` from ``observer`` (angle from its heading).

        Raises:
            ValueError: ``position`` is not two finite numbers.
        """
        try:
            px, py = (float(v) for v in position)
        except (TypeError, ValueError):
            raise ValueError(f"position of {name!r} must be (x, y), got {position!r}") from None
        if not (math.isfinite(px) and math.isfinite(py)):
            raise ValueError(f"position of {name!r} must be finite, got {position!r}")
        dx, dy = px - observer.x, py - observer.y
        return math.hypot(dx, dy), math.atan2(dy, dx) - observer.heading

    def _check_names(self, objects: Mapping[str, object]) -> None:
        missing = [n for n in self.names if n not in objects]
        unknown = sorted(str(k) for k in objects if k not in self._index)
        if missing or unknown:
            raise ValueError(
                f"objects must name exactly {list(self.names)} (None for an absent one): "
                f"missing {missing}, unknown {unknown}"
            )

    def describe(self, problem: Sequence[int]) -> str:
        """People-readable problem, one ``name=relation`` per object."""
        problem = self.space.validate(problem)
        parts = []
        for i, (slot, v) in enumerate(zip(self.slots, problem, strict=True)):
            cfg = self.config(i)
            if slot.relation == "full":
                text = relation_name(v, cfg)
            elif slot.relation == "distance":
                text = cfg.distance_names[v]
            else:
                text = cfg.orientation_names[v]
            parts.append(f"{slot.name}={text}")
        return " ".join(parts)


@functools.lru_cache(maxsize=32)
def _at_elevation(eopra: EopraConfig, elevation: float | None) -> EopraConfig:
    """``eopra`` at ``elevation`` (itself for ``None`` or its own elevation)."""
    if elevation is None or elevation == eopra.elevation:
        return eopra
    return dataclasses.replace(eopra, elevation=float(elevation))
