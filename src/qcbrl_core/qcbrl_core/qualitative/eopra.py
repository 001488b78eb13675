"""EOPRA_m qualitative world discretisation (paper section 4.2 and 5.1.1).

EOPRA_m splits the plane around an elevated observer into ``4n`` orientation sectors (``2n`` lines
at multiples of ``180/n`` degrees and the ``2n`` open sectors between them) and ``2m`` distance
sectors (``m`` distance lines, the first at 0, and the ``m`` open intervals after them). The paper
(m = n = 6) groups these sectors into 8 orientation and 6 distance *regions*; this module returns
region indices (and the fine sector indices, for completeness).

Distances are metres for an observer of elevation scale 1.0; the region boundaries scale linearly
with :attr:`EopraConfig.elevation` (the ratio of this observer's elevated point to the one the
boundaries were defined for), so a robot twice as tall sees "close" twice as far.
Angles are radians, counter-clockwise from the observer's front (REP-103), wrapped to one turn.

Example:
    >>> cfg = EopraConfig()
    >>> DISTANCE_NAMES[discretise_distance(1.2, cfg)]
    'far'
    >>> ORIENTATION_NAMES[discretise_orientation(90.0, cfg, degrees=True)]
    'left'
    >>> relation_name(relation_index(1.2, 90.0, cfg, degrees=True), cfg)
    'l,f'
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

DISTANCE_NAMES: tuple[str, ...] = ("at", "very_close", "close", "far", "very_far", "farthest")
DISTANCE_SHORT: tuple[str, ...] = ("a", "vc", "c", "f", "vf", "ft")
ORIENTATION_NAMES: tuple[str, ...] = (
    "front",
    "left_front",
    "left",
    "left_back",
    "back",
    "right_back",
    "right",
    "right_front",
)
ORIENTATION_SHORT: tuple[str, ...] = ("f", "lf", "l", "lb", "b", "rb", "r", "rf")


@dataclass(frozen=True)
class EopraConfig:
    """Granularity and region boundaries of the EOPRA_m discretisation.

    Attributes:
        m: Distance granularity: ``m`` distance lines (0 and ``m - 1`` boundaries), ``2m`` sectors.
        n: Orientation granularity: ``2n`` lines every ``180/n`` degrees, ``4n`` sectors.
        elevation: Scale of the observer's elevated point; distance boundaries are multiplied by it.
        distance_boundaries: Upper edges (metres at elevation 1.0) of all but the last distance
            region; region ``i`` is ``[b[i-1], b[i])`` with ``b[-1] = 0``, the last is unbounded.
        orientation_edges_deg: Lower edges (degrees, counter-clockwise from the front) of the
            orientation regions, increasing and spanning less than one turn. Region 0 is
            ``[e[0], e[1]]`` (both edges included), region ``i > 0`` is ``(e[i], e[i+1]]`` and the
            last is ``(e[-1], e[0] + 360)``: the paper's front [-30, 30], left-front (30, 60], ...
        distance_names: One name per distance region.
        orientation_names: One name per orientation region.
    """

    m: int = 6
    n: int = 6
    elevation: float = 1.0
    distance_boundaries: tuple[float, ...] = (0.33, 0.66, 1.00, 1.50, 3.00)
    orientation_edges_deg: tuple[float, ...] = (
        -30.0,
        30.0,
        60.0,
        120.0,
        150.0,
        210.0,
        240.0,
        300.0,
    )
    distance_names: tuple[str, ...] = DISTANCE_SHORT
    orientation_names: tuple[str, ...] = ORIENTATION_SHORT
    _dist_edges: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _ori_edges: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "distance_boundaries", tuple(map(float, self.distance_boundaries)))
        object.__setattr__(
            self, "orientation_edges_deg", tuple(map(float, self.orientation_edges_deg))
        )
        object.__setattr__(self, "distance_names", tuple(self.distance_names))
        object.__setattr__(self, "orientation_names", tuple(self.orientation_names))
        self._validate()
        object.__setattr__(
            self, "_dist_edges", tuple(self.elevation * b for b in self.distance_boundaries)
        )
        object.__setattr__(
            self, "_ori_edges", tuple(math.radians(e) for e in self.orientation_edges_deg)
        )

    def _validate(self) -> None:
        if not isinstance(self.m, int) or self.m < 2:
            raise ValueError(f"EOPRA m must be an integer >= 2, got {self.m!r}")
        if not isinstance(self.n, int) or self.n < 1:
            raise ValueError(f"EOPRA n must be an integer >= 1, got {self.n!r}")
        if not (math.isfinite(self.elevation) and self.elevation > 0):
            raise ValueError(f"EOPRA elevation must be finite and > 0, got {self.elevation!r}")
        b = self.distance_boundaries
        if len(b) != self.m - 1:
            raise ValueError(
                f"distance_boundaries needs m - 1 = {self.m - 1} values (m distance lines), "
                f"got {len(b)}"
            )
        if any(not math.isfinite(x) or x <= 0 for x in b) or list(b) != sorted(set(b)):
            raise ValueError(f"distance_boundaries must be finite, > 0, increasing: {b}")
        e = self.orientation_edges_deg
        if len(e) < 2 or list(e) != sorted(set(e)) or e[-1] - e[0] >= 360.0:
            raise ValueError(f"orientation_edges_deg must increase and span < 360 degrees: {e}")
        step = 180.0 / self.n
        if any(abs(x / step - round(x / step)) > 1e-9 for x in e):
            raise ValueError(
                f"orientation_edges_deg must lie on EOPRA lines (multiples of 180/n = {step:g}), "
                f"got {e}"
            )
        if len(self.distance_names) != self.n_distances:
            raise ValueError(f"distance_names needs {self.n_distances} names")
        if len(self.orientation_names) != self.n_orientations:
            raise ValueError(f"orientation_names needs {self.n_orientations} names")

    @property
    def n_distances(self) -> int:
        """Number of distance regions (``m``)."""
        return len(self.distance_boundaries) + 1

    @property
    def n_orientations(self) -> int:
        """Number of orientation regions."""
        return len(self.orientation_edges_deg)

    @property
    def n_relations(self) -> int:
        """Number of full relations: orientations x distances + EQ."""
        return self.n_orientations * self.n_distances + 1

    @property
    def eq_index(self) -> int:
        """Relation index of EQ (coincident points), the last index."""
        return self.n_orientations * self.n_distances

    @property
    def scaled_distance_boundaries(self) -> tuple[float, ...]:
        """Distance boundaries in metres for this elevation."""
        return self._dist_edges


DEFAULT_EOPRA = EopraConfig()


def _check_distance(d: float, name: str) -> float:
    d = float(d)
    if not math.isfinite(d) or d < 0:
        raise ValueError(f"{name} must be a finite non-negative distance, got {d!r}")
    return d


def _check_angle(a: float, name: str) -> float:
    a = float(a)
    if not math.isfinite(a):
        raise ValueError(f"{name} must be a finite angle, got {a!r}")
    return a


_SNAP = 1e-12  # relative tolerance that puts a wrapped angle back on an edge it should hit


def _wrap(a: float, lo: float, turn: float, edges: tuple[float, ...] = ()) -> float:
    """Wrap ``a`` into ``[lo, lo + turn)``; values already there are untouched (exact edges).

    A wrapped value within rounding error of an edge is put on it, so that 390 degrees given in
    radians is the 30-degree edge (front), as 30 degrees is.
    """
    if lo <= a < lo + turn:
        return a
    w = (a - lo) % turn + lo
    for e in (*edges, lo + turn):
        if abs(w - e) <= _SNAP * max(1.0, abs(a)):
            w = e
    return lo if w >= lo + turn else w


def discretise_distance(
    distance: float, config: EopraConfig = DEFAULT_EOPRA, *, name: str = "distance"
) -> int:
    """Qualitative distance region of a metric distance (0 = at ... m-1 = farthest).

    Args:
        distance: Metres from the observer, finite and non-negative.
        config: The discretisation.
        name: Name of the input, used in error messages.

    Raises:
        ValueError: ``distance`` is NaN, infinite or negative.

    Example:
        >>> [discretise_distance(d) for d in (0.0, 0.32, 0.33, 0.99, 1.0, 2.9, 3.0, 50.0)]
        [0, 0, 1, 2, 3, 4, 5, 5]
    """
    return bisect.bisect_right(config.scaled_distance_boundaries, _check_distance(distance, name))


def discretise_orientation(
    angle: float,
    config: EopraConfig = DEFAULT_EOPRA,
    *,
    degrees: bool = False,
    name: str = "angle",
) -> int:
    """Qualitative orientation region of an angle counter-clockwise from the observer's front.

    Args:
        angle: Radians (or degrees with ``degrees=True``); any finite value, wrapped to one turn.
        config: The discretisation.
        degrees: ``angle`` is in degrees.
        name: Name of the input, used in error messages.

    Raises:
        ValueError: ``angle`` is NaN or infinite.

    Example:
        >>> [discretise_orientation(a, degrees=True) for a in (-30, 30, 30.5, 180, 330, 359, 390)]
        [0, 0, 1, 4, 0, 0, 0]
    """
    a = _check_angle(angle, name)
    if degrees:
        edges, turn = config.orientation_edges_deg, 360.0
    else:
        edges, turn = config._ori_edges, 2.0 * math.pi
    a = _wrap(a, edges[0], turn, edges)
    return max(0, bisect.bisect_left(edges, a) - 1)


def relation_index(
    distance: float,
    angle: float,
    config: EopraConfig = DEFAULT_EOPRA,
    *,
    degrees: bool = False,
    name: str = "object",
) -> int:
    """Full EOPRA relation index ``orientation * n_distances + distance`` (EQ at distance 0).

    EQ (the last index) is returned only for a distance of exactly 0, where the orientation is
    undefined; any positive distance below the first boundary is "at" in its orientation.

    Example:
        >>> relation_index(0.0, 1.0) == DEFAULT_EOPRA.eq_index
        True
        >>> relation_index(0.1, 0.0)
        0
    """
    d = _check_distance(distance, f"{name} distance")
    if d == 0.0:
        _check_angle(angle, f"{name} angle")
        return config.eq_index
    o = discretise_orientation(angle, config, degrees=degrees, name=f"{name} angle")
    return o * config.n_distances + discretise_distance(d, config)


def relation_parts(index: int, config: EopraConfig = DEFAULT_EOPRA) -> tuple[int, int] | None:
    """``(orientation, distance)`` region indices of a relation index, ``None`` for EQ.

    Example:
        >>> relation_parts(15)
        (2, 3)
    """
    if not 0 <= index < config.n_relations:
        raise ValueError(f"relation index must be in [0, {config.n_relations}), got {index}")
    if index == config.eq_index:
        return None
    return divmod(index, config.n_distances)


def distance_ring(k: int, config: EopraConfig, outer: float) -> tuple[float, float]:
    """``(inner, outer)`` radius [m] of distance region ``k`` on the boundaries scaled by the
    elevation (``outer``: where a drawing ends the open outermost region).

    Example:
        >>> distance_ring(0, DEFAULT_EOPRA, 9.0)[0]
        0.0
    """
    rings = config.scaled_distance_boundaries
    return (0.0 if k == 0 else rings[k - 1]), (rings[k] if k < len(rings) else outer)


def relation_region(
    index: int, config: EopraConfig, outer: float
) -> tuple[float, float, float, float] | None:
    """The region of a relation index for drawing: ``(a0, a1, inner, outer)``, its orientation
    sector from ``a0`` to ``a1`` degrees (counter-clockwise from the front; the last sector's
    ``a1`` lies past 360) and its :func:`distance_ring`; ``None`` for EQ."""
    parts = relation_parts(index, config)
    if parts is None:
        return None
    o, k = parts
    edges = config.orientation_edges_deg
    a1 = edges[o + 1] if o + 1 < len(edges) else edges[0] + 360.0
    return (edges[o], a1, *distance_ring(k, config, outer))


def relation_name(index: int, config: EopraConfig = DEFAULT_EOPRA) -> str:
    """Short name ``"orientation,distance"`` of a relation index (``"EQ"`` for EQ)."""
    parts = relation_parts(index, config)
    if parts is None:
        return "EQ"
    return f"{config.orientation_names[parts[0]]},{config.distance_names[parts[1]]}"


def distance_sector(
    distance: float, config: EopraConfig = DEFAULT_EOPRA, *, name: str = "distance"
) -> int:
    """Fine EOPRA_m distance sector in ``[0, 2m)``: even = on a distance line, odd = between.

    Example:
        >>> [distance_sector(d) for d in (0.0, 0.1, 0.33, 0.5, 3.0, 4.0)]
        [0, 1, 2, 3, 10, 11]
    """
    d = _check_distance(distance, name)
    lines = (0.0, *config.scaled_distance_boundaries)
    i = bisect.bisect_right(lines, d) - 1
    return 2 * i + (0 if d == lines[i] else 1)


def orientation_sector(
    angle: float, config: EopraConfig = DEFAULT_EOPRA, *, degrees: bool = False
) -> int:
    """Fine EOPRA orientation sector in ``[0, 4n)`` counted from the front line (0).

    Even sectors are the lines at multiples of ``180/n`` degrees, odd ones the open sectors.

    Example:
        >>> [orientation_sector(a, degrees=True) for a in (0, 10, 30, 359)]
        [0, 1, 2, 23]
    """
    a = _check_angle(angle, "angle")
    turn = 360.0 if degrees else 2.0 * math.pi
    step = turn / (2 * config.n)
    k = _wrap(a, 0.0, turn) / step
    line = math.floor(k)
    return (2 * line + (0 if k == line else 1)) % (4 * config.n)


# --- vectorised variants -------------------------------------------------------------------------


def _as_checked_array(x: np.ndarray | float, name: str, *, distance: bool) -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64)
    bad = ~np.isfinite(arr)
    if distance:
        bad |= arr < 0
    if bad.any():
        pos = np.flatnonzero(bad.ravel())[0]
        kind = "finite non-negative distance" if distance else "finite angle"
        raise ValueError(
            f"{name}[{pos}] must be a {kind}, got {arr.ravel()[pos]!r} ({int(bad.sum())} bad)"
        )
    return arr


def discretise_distances(
    distances: np.ndarray, config: EopraConfig = DEFAULT_EOPRA, *, name: str = "distances"
) -> np.ndarray:
    """Vectorised :func:`discretise_distance` (int64 array of the same shape).

    Example:
        >>> discretise_distances(np.array([0.2, 0.7, 5.0])).tolist()
        [0, 2, 5]
    """
    arr = _as_checked_array(distances, name, distance=True)
    return np.searchsorted(np.asarray(config.scaled_distance_boundaries), arr, side="right")


def discretise_orientations(
    angles: np.ndarray,
    config: EopraConfig = DEFAULT_EOPRA,
    *,
    degrees: bool = False,
    name: str = "angles",
) -> np.ndarray:
    """Vectorised :func:`discretise_orientation` (int64 array of the same shape).

    Example:
        >>> discretise_orientations(np.array([0.0, 45.0, -90.0]), degrees=True).tolist()
        [0, 1, 6]
    """
    arr = _as_checked_array(angles, name, distance=False)
    if degrees:
        edges, turn = np.asarray(config.orientation_edges_deg), 360.0
    else:
        edges, turn = np.asarray(config._ori_edges), 2.0 * math.pi
    lo = edges[0]
    inside = (arr >= lo) & (arr < lo + turn)
    wrapped = np.where(inside, arr, (arr - lo) % turn + lo)
    tol = _SNAP * np.maximum(1.0, np.abs(arr))
    for e in (*edges, lo + turn):
        wrapped = np.where(~inside & (np.abs(wrapped - e) <= tol), e, wrapped)
    wrapped = np.where(wrapped >= lo + turn, lo, wrapped)
    return np.maximum(np.searchsorted(edges, wrapped, side="left") - 1, 0)


def relation_indices(
    distances: np.ndarray,
    angles: np.ndarray,
    config: EopraConfig = DEFAULT_EOPRA,
    *,
    degrees: bool = False,
    name: str = "objects",
) -> np.ndarray:
    """Vectorised :func:`relation_index`.

    Example:
        >>> relation_indices(np.array([1.2, 0.0]), np.array([90.0, 0.0]), degrees=True).tolist()
        [15, 48]
    """
    d = discretise_distances(distances, config, name=f"{name} distances")
    o = discretise_orientations(angles, config, degrees=degrees, name=f"{name} angles")
    rel = o * config.n_distances + d
    return np.where(np.asarray(distances, dtype=np.float64) == 0.0, config.eq_index, rel)
