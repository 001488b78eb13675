"""Goalpost candidates measured along their own vertical (no rclpy).

A goalpost is a vertical cylinder standing on the ground. In the image a vertical line does not
run along a pixel column: the camera's pitch makes verticals converge below the image (at the
image's sides they lean by up to about 17 degrees on the OP3's head camera) and its roll tilts
them all. So each yellow blob is measured in its own frame: the image direction in which a
vertical rises at its lowest pixel (from the camera pose, :meth:`View.vertical_direction`), and
the direction across it. Along that axis the blob has a length, across it a width per row (the
median is the post's width), and its *foot* is the lowest row's middle.

Pieces of one post cut apart by an object in front of it (a robot's arm) lie on one vertical
line: they are joined when the gap between them is filled by another object. The foot is on the
field when the pixels just below it look like the field (grass or line); when another object
touches it from below, the foot is taken as seen only if the post's width agrees with the
distance of the foot (a hidden foot would be nearer than its width says).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qcbrl_perception.ball import dark_like
from qcbrl_perception.geometry import View
from qcbrl_perception.segmentation import Blob, share

#: Rows below a post's foot looked at for the field (or another object touching it).
FOOT_ROWS = 3
#: Least share of those pixels that must look like the field for the foot to count as clear.
FOOT_FIELD_SHARE = 0.5
#: Largest relative disagreement of width and foot distances for a touched foot to count as seen.
TOUCHED_TOLERANCE = 0.3
#: Largest spread of the row centres across the axis, in post widths, for a straight upright.
MAX_LEAN_SPREAD = 0.6
#: Least share of the gap between two pieces of one post filled by another object.
GAP_FILLED = 0.5


@dataclass(frozen=True)
class Upright:
    """A blob measured along the local vertical.

    Attributes:
        foot: the middle of the lowest row's lower edge ``(u, v)`` [px].
        up: unit image direction in which the post rises.
        width: median width across the axis [px].
        length: extent along the axis [px].
        area: pixels.
        spread: standard deviation of the rows' centres across the axis [px].
        border: image borders the blob touches (``"ltrb"``).
        points: the middle ``(u, v)`` of each of its rows across the axis.
    """

    foot: tuple[float, float]
    up: tuple[float, float]
    width: float
    length: float
    area: int
    spread: float
    border: str
    points: np.ndarray


def measure_upright(view: View, blob: Blob) -> Upright | None:
    """The blob measured along the vertical at its lowest pixel (``None``: no ground there)."""
    rows, cols = np.nonzero(blob.region)
    if rows.size == 0:
        return None
    p0 = (blob.bottom_u, blob.bottom_v - 0.5)
    up = view.vertical_direction(*p0)
    if up is None:
        return None
    ux, uy = float(up[0]), float(up[1])
    du = cols + (blob.x - p0[0])
    dv = rows + (blob.y - p0[1])
    a = du * ux + dv * uy  # along the vertical (up), from the lowest pixel
    b = dv * ux - du * uy  # across it
    # 16-bit keys: numpy's stable sort is then a radix sort (the order is the same)
    bins = np.rint(a).astype(np.int16 if blob.w + blob.h < 32000 else np.int32)
    order = np.argsort(bins, kind="stable")
    bins_s, b_s = bins[order], b[order]
    starts = np.flatnonzero(bins_s[1:] != bins_s[:-1]) + 1
    starts = np.concatenate((np.zeros(1, starts.dtype), starts))
    b_min = np.minimum.reduceat(b_s, starts)
    b_max = np.maximum.reduceat(b_s, starts)
    widths = b_max - b_min + 1.0
    centres = 0.5 * (b_min + b_max)
    mid = len(widths) // 2
    width = float(np.partition(widths, mid)[mid])
    b_foot = float(centres[0]) if len(centres) == 1 else 0.5 * float(centres[0] + centres[1])
    a_foot = float(bins_s[0]) - 0.5
    foot = (p0[0] + a_foot * ux - b_foot * uy, p0[1] + a_foot * uy + b_foot * ux)
    n = len(centres)
    spread = math.sqrt(
        max(float((centres * centres).sum()) / n - (float(centres.sum()) / n) ** 2, 0.0)
    )
    along = bins_s[starts].astype(np.float64)
    points = np.empty((len(starts), 2))
    points[:, 0] = p0[0] + along * ux - centres * uy
    points[:, 1] = p0[1] + along * uy + centres * ux
    return Upright(
        foot=foot,
        up=(ux, uy),
        width=width,
        length=float(int(bins_s[-1]) - int(bins_s[0]) + 1),
        area=int(rows.size),
        spread=spread,
        border=blob.border,
        points=points,
    )


def is_upright(post: Upright, min_elongation: float, cut_elongation: float) -> bool:
    """Long and straight enough along its vertical to be a post (a post cut by the image's top
    or bottom may show only a short piece of itself)."""
    if post.spread > MAX_LEAN_SPREAD * max(post.width, 2.0):
        return False
    if "t" in post.border:
        return post.length >= cut_elongation * post.width
    need = 1.0 if "b" in post.border else min_elongation
    return post.length >= need * post.width


def same_post(lower: Upright, upper: Upright, foreign: np.ndarray) -> bool:
    """True when ``upper`` lies on ``lower``'s vertical line, above it, with the gap between
    them filled by another object (or at most two pixels)."""
    up = np.array(lower.up)
    across = np.array([-up[1], up[0]])
    rel = upper.points - np.array(lower.foot)
    a, b = rel @ up, rel @ across
    reach = max(lower.width, upper.width)
    if np.abs(b).max() > reach or a.min() < lower.length - 2.0:
        return False
    gap = float(a.min()) - lower.length
    if gap <= 2.0:
        return True
    steps = np.arange(lower.length, a.min(), 1.0)
    pts = np.array(lower.foot) + steps[:, None] * up
    h, w = foreign.shape
    ui = np.clip(np.round(pts[:, 0]).astype(int), 0, w - 1)
    vi = np.clip(np.round(pts[:, 1]).astype(int), 0, h - 1)
    return share(foreign[vi, ui] > 0) >= GAP_FILLED


def join(lower: Upright, upper: Upright) -> Upright:
    """One post of two pieces: the lower one's foot and axis, both lengths and areas."""
    top = float(((upper.points - np.array(lower.foot)) @ np.array(lower.up)).max())
    return Upright(
        foot=lower.foot,
        up=lower.up,
        width=lower.width if lower.area >= upper.area else upper.width,
        length=max(lower.length, top + 0.5),
        area=lower.area + upper.area,
        spread=lower.spread,
        border="".join(f for f in "ltrb" if f in lower.border or f in upper.border),
        points=np.concatenate([lower.points, upper.points]),
    )


def foot_clear(post: Upright, hsv: np.ndarray, foreign: np.ndarray) -> bool | None:
    """Whether nothing else is right below the foot (``True``: the field, a line, anything that
    is no other object), another object or a robot's dark sole is (``False``), or the image
    ends there (``None``)."""
    h, w = foreign.shape
    up = np.array(post.up)
    across = np.array([-up[1], up[0]])
    half = max(post.width / 2.0 - 0.5, 0.0)
    count = max(2, int(math.ceil(post.width)))
    offsets = np.arange(count) * (2.0 * half / (count - 1)) - half  # np.linspace(-half, half)
    offsets[-1] = half
    below = np.arange(FOOT_ROWS) + 0.5
    p = (np.array(post.foot) - below[:, None, None] * up + offsets[None, :, None] * across).reshape(
        -1, 2
    )
    inside = (p[:, 0] >= 0) & (p[:, 0] <= w - 1) & (p[:, 1] >= 0) & (p[:, 1] <= h - 1)
    if share(inside) < 0.5:
        return None
    ui = np.round(p[inside, 0]).astype(int)
    vi = np.round(p[inside, 1]).astype(int)
    hider = (foreign[vi, ui] > 0) | dark_like(hsv[vi, ui])
    return share(hider) <= 1.0 - FOOT_FIELD_SHARE


def width_angle(view: View, post: Upright, v: float | None = None) -> float:
    """The angle [rad] the post's width subtends at its foot (or at row ``v`` on its axis)."""
    up = np.array(post.up)
    across = np.array([-up[1], up[0]])
    centre = np.array(post.foot)
    if v is not None and abs(up[1]) > 1e-6:
        centre = centre + ((v - centre[1]) / up[1]) * up
    a = centre - 0.5 * post.width * across
    b = centre + 0.5 * post.width * across
    ra, rb = view.ray(*a), view.ray(*b)
    return math.acos(max(-1.0, min(1.0, float(ra @ rb))))


def inside_disc(post: Upright, u: float, v: float, radius: float) -> bool:
    """True when most of the piece's row middles lie inside the disc of ``radius`` at ``(u, v)``."""
    d = post.points - np.array([u, v])
    return share(np.hypot(d[:, 0], d[:, 1]) <= radius) > 0.5
