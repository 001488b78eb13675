"""HSV colour segmentation and blob extraction (OpenCV).

A colour class (ball orange, goalpost yellow, defender magenta, goalkeeper red, attacker white)
is a box in HSV space (:class:`~qcbrl_perception.config.HsvRange`); its mask is cleaned by a
morphological opening (and, for robots, a closing that joins a robot's parts), then split into
connected components. A blob's geometry (its lowest row, its extent) is read from the *raw* mask
inside the component's box, so the opening does not shave the edge the distance depends on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from qcbrl_perception.config import HsvRange
from qcbrl_perception.image_convert import ImageFormatError

_RIM = np.ones((3, 3), np.uint8)

_TO_HSV = {
    "rgb8": (None, cv2.COLOR_RGB2HSV),
    "bgr8": (None, cv2.COLOR_BGR2HSV),
    "rgba8": (cv2.COLOR_RGBA2RGB, cv2.COLOR_RGB2HSV),
    "bgra8": (cv2.COLOR_BGRA2BGR, cv2.COLOR_BGR2HSV),
}


@dataclass(frozen=True)
class Blob:
    """One connected region of a colour mask (pixel coordinates, pixel centres at integers).

    Attributes:
        x, y, w, h: bounding box of the region in the raw mask.
        area: pixels in the region (raw mask).
        centroid: mean ``(u, v)`` of its pixels.
        bottom_u: mean column of its lowest row (the ground contact for objects on the ground).
        border: which image borders it touches, a subset of ``"ltrb"``.
        base: leftmost and rightmost column of its lowest rows (a fifth of its height, at
            least three rows): the width of an upright object at its foot.
        region: its pixels (boolean, the bounding box's shape), when asked for.
    """

    x: int
    y: int
    w: int
    h: int
    area: int
    centroid: tuple[float, float]
    bottom_u: float
    border: str
    base: tuple[int, int]
    region: np.ndarray | None = field(default=None, compare=False, repr=False)

    @property
    def bottom_v(self) -> float:
        """Row coordinate of the region's lower edge (the lowest pixel's lower boundary)."""
        return self.y + self.h - 0.5

    @property
    def fill(self) -> float:
        """Area over bounding-box area."""
        return self.area / float(self.w * self.h)


def share(mask: np.ndarray) -> float:
    """The share of true (non-zero) elements of ``mask`` (``nan`` when it is empty): ``mask.mean()``
    for a boolean mask, without numpy's per-call overhead of ``mean``.

    >>> share(np.array([True, False, False, True]))
    0.5
    """
    return int(np.count_nonzero(mask)) / mask.size if mask.size else math.nan


def check_colour_encoding(encoding: str) -> tuple[int | None, int]:
    """The OpenCV conversions (to three channels, then to HSV) of a colour ``encoding``.

    Raises:
        ImageFormatError: a mono or unknown encoding (colour segmentation needs colour).
    """
    codes = _TO_HSV.get(encoding)
    if codes is None:
        raise ImageFormatError(
            f"colour segmentation needs an rgb8/bgr8/rgba8/bgra8 image, got {encoding!r}"
        )
    return codes


def to_hsv(image: np.ndarray, encoding: str) -> np.ndarray:
    """Convert a colour image in ``encoding`` (rgb8, bgr8, rgba8, bgra8) to OpenCV HSV.

    Raises:
        ImageFormatError: a mono or unknown encoding (colour segmentation needs colour).
    """
    pre, code = check_colour_encoding(encoding)
    if pre is not None:
        image = cv2.cvtColor(image, pre)
    return cv2.cvtColor(image, code)


def colour_mask(hsv: np.ndarray, rng: HsvRange) -> np.ndarray:
    """Binary mask (uint8, 0/255) of the pixels inside ``rng``; hue wraps when h_min > h_max."""
    if not rng.wraps:
        return cv2.inRange(
            hsv, (rng.h_min, rng.s_min, rng.v_min), (rng.h_max, rng.s_max, rng.v_max)
        )
    upper = cv2.inRange(hsv, (rng.h_min, rng.s_min, rng.v_min), (179, rng.s_max, rng.v_max))
    lower = cv2.inRange(hsv, (0, rng.s_min, rng.v_min), (rng.h_max, rng.s_max, rng.v_max))
    return cv2.bitwise_or(upper, lower)


#: Hue intervals of several colour classes at most this far apart are first tested together.
GROUP_HUE_GAP = 12

Box = tuple[int, int, int, int]


def _hue_parts(rng: HsvRange) -> list[tuple[int, int]]:
    """The hue intervals of a range (two for one that wraps through 0)."""
    return [(rng.h_min, 179), (0, rng.h_max)] if rng.wraps else [(rng.h_min, rng.h_max)]


Bounds = tuple[tuple[int, int, int], tuple[int, int, int]]


def _bounds(h: tuple[int, int], rng: HsvRange) -> Bounds:
    return (h[0], rng.s_min, rng.v_min), (h[1], rng.s_max, rng.v_max)


def subsample(image: np.ndarray, step: int) -> np.ndarray:
    """Every ``step``-th row and column of ``image`` (from the first), contiguous.

    >>> img = np.arange(36, dtype=np.uint8).reshape(6, 6)
    >>> subsample(img, 3).tolist(), subsample(img[:5], 3).tolist()
    ([[0, 3], [18, 21]], [[0, 3], [18, 21]])
    """
    height, width = image.shape[:2]
    if height % step == 0 and width % step == 0:
        # nearest-neighbour resizing by an exact factor picks these pixels, and fast
        size = (width // step, height // step)
        return cv2.resize(image, size, interpolation=cv2.INTER_NEAREST)
    return np.ascontiguousarray(image[::step, ::step])


def group_boxes(
    small: np.ndarray, groups: list[tuple[Group, Bounds]], step: int, margin: int, shape
) -> list[Box | None]:
    """Per hue group, the box of the full frame (``shape``) where its hull finds pixels in
    ``small`` (the frame's HSV at every ``step``-th row and column), grown by ``margin`` full
    pixels (``None``: none found).

    With ``step`` at most 3 any object that a 3 x 3 opening keeps (it holds a 3 x 3 block of
    pixels) has pixels in ``small``; only thin or single pixels away from every found one can be
    missed.
    """
    height, width = shape[:2]
    out: list[Box | None] = []
    for _, (lo, hi) in groups:
        x, y, w, h = cv2.boundingRect(cv2.inRange(small, lo, hi))
        if w == 0:
            out.append(None)
            continue
        out.append(
            (
                max(x * step - margin, 0),
                max(y * step - margin, 0),
                min((x + w - 1) * step + 1 + margin, width),
                min((y + h - 1) * step + 1 + margin, height),
            )
        )
    return out


Group = list[tuple[tuple[int, int], int]]


def hue_groups(ranges: list[HsvRange]) -> list[tuple[Group, Bounds]]:
    """The ranges' hue intervals in groups (:func:`colour_masks`), each ``[(hue interval, index
    of its range), ...]`` with its hull: the one range that holds them all."""
    parts = sorted(
        ((h, i) for i, rng in enumerate(ranges) for h in _hue_parts(rng)), key=lambda p: p[0]
    )
    groups: list[Group] = []
    for part in parts:
        if groups and part[0][0] <= max(h[1] for h, _ in groups[-1]) + GROUP_HUE_GAP:
            groups[-1].append(part)
        else:
            groups.append([part])
    out = []
    for group in groups:
        lo = (
            min(h[0] for h, _ in group),
            min(ranges[i].s_min for _, i in group),
            min(ranges[i].v_min for _, i in group),
        )
        hi = (
            max(h[1] for h, _ in group),
            max(ranges[i].s_max for _, i in group),
            max(ranges[i].v_max for _, i in group),
        )
        out.append((group, (lo, hi)))
    return out


def range_boxes(
    groups: list[tuple[Group, Bounds]], where: list[Box | None], count: int
) -> list[Box | None]:
    """Per range (of ``count``), the bounding box of the boxes ``where`` of the groups that hold
    one of its hue intervals (a red range wrapping through hue 0 lies in two groups): a range's
    pixels may be found anywhere in it (``None``: in none of them)."""
    out: list[Box | None] = [None] * count
    for (group, _), box in zip(groups, where, strict=True):
        if box is None:
            continue
        for _, i in group:
            old = out[i]
            out[i] = box if old is None else union_box(old, box)
    return out


def union_box(a: Box, b: Box) -> Box:
    """The bounding box ``(x0, y0, x1, y1)`` of boxes ``a`` and ``b``."""
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def disjoint_boxes(boxes: list[Box | None]) -> list[Box]:
    """The boxes, those that overlap joined into their bounding box (each pixel covered once)."""
    out = [b for b in boxes if b is not None]
    merged = True
    while merged and len(out) > 1:
        merged = False
        for i in range(len(out)):
            for j in range(i + 1, len(out)):
                a, b = out[i], out[j]
                if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]:
                    out[i] = union_box(a, b)
                    del out[j]
                    merged = True
                    break
            if merged:
                break
    return out


def colour_masks(
    hsv: np.ndarray,
    ranges: list[HsvRange],
    groups: list[tuple[Group, Bounds]] | None = None,
    where: list[Box | None] | None = None,
) -> list[tuple[np.ndarray, Box | None]]:
    """:func:`colour_mask` of every range, and the box ``(x0, y0, x1, y1)`` of each mask's pixels
    (``None``: empty).

    The same masks in fewer passes over the frame: ranges whose hue intervals overlap or lie
    within :data:`GROUP_HUE_GAP` of each other are tested together first, with one range that
    holds them all (the hull of their hue, saturation and value bounds); each is then tested
    alone only inside the box where that hull found pixels. Every pixel of a range lies in its
    group's hull, so the masks are exactly :func:`colour_mask`'s.

    ``groups`` and ``where``: :func:`hue_groups` of ``ranges`` and, per group, the box in which
    to test its ranges (``None``: nowhere), found beforehand (:func:`group_boxes` on a reduced
    frame); ``hsv`` need only hold the frame inside those boxes then.
    """
    height, width = hsv.shape[:2]
    groups = groups if groups is not None else hue_groups(ranges)
    masks = [np.zeros((height, width), np.uint8) for _ in ranges]
    boxes: list[Box | None] = [None] * len(ranges)
    per_range = range_boxes(groups, where, len(ranges)) if where is not None else None
    for group, (lo, hi) in groups:
        where_g: Box | None = None  # with per_range, each range in its own box, below
        if per_range is None:
            if len(group) == 1:
                where_g = (0, 0, width, height)
            else:
                x, y, w, h_ = cv2.boundingRect(cv2.inRange(hsv, lo, hi))
                if w == 0:
                    continue
                where_g = (x, y, x + w, y + h_)
        for h, i in group:
            own = where_g if per_range is None else per_range[i]
            if own is None:
                continue
            x0, y0, x1, y1 = own
            lo, hi = _bounds(h, ranges[i])
            part = cv2.inRange(hsv[y0:y1, x0:x1], lo, hi)
            px, py, pw, ph = cv2.boundingRect(part)
            if pw == 0:
                continue
            window = masks[i][y0:y1, x0:x1]
            old = boxes[i]
            if old is None:
                window[...] = part  # nothing of this range yet: the window is all zero
            else:
                cv2.bitwise_or(window, part, dst=window)
            found = (x0 + px, y0 + py, x0 + px + pw, y0 + py + ph)
            boxes[i] = found if old is None else union_box(old, found)
    return list(zip(masks, boxes, strict=True))


def _kernel(size: int) -> np.ndarray | None:
    return cv2.getStructuringElement(cv2.MORPH_RECT, (size, size)) if size >= 2 else None


def clean_mask(mask: np.ndarray, open_kernel: int, close_kernel: int = 0) -> np.ndarray:
    """Opening (removes specks smaller than the kernel), then an optional closing (joins parts).

    Done only on the box around the mask's pixels (and a margin the kernels cannot cross):
    most masks hold a few small objects, and an empty mask costs nothing.
    """
    return clean_mask_box(mask, open_kernel, close_kernel)[0]


def clean_mask_box(
    mask: np.ndarray, open_kernel: int, close_kernel: int = 0, pixels: Box | None = ()
) -> tuple[np.ndarray, tuple[int, int, int, int] | None]:
    """:func:`clean_mask`, and the box ``(x0, y0, x1, y1)`` outside which the cleaned mask is
    empty (``None`` for an empty mask): :func:`find_blobs` looks only there.

    ``pixels``: the box of the mask's pixels when known (from :func:`colour_masks`; ``None``:
    the mask is empty).
    """
    if pixels is None:
        return np.zeros(mask.shape, mask.dtype), None
    if pixels == ():
        x, y, w, h = cv2.boundingRect(mask)
    else:
        x, y, w, h = pixels[0], pixels[1], pixels[2] - pixels[0], pixels[3] - pixels[1]
    if w == 0 or h == 0:
        return np.zeros(mask.shape, mask.dtype), None
    margin = max(open_kernel, close_kernel) + 1
    height, width = mask.shape[:2]
    x0, y0 = max(x - margin, 0), max(y - margin, 0)
    x1, y1 = min(x + w + margin, width), min(y + h + margin, height)
    roi = mask[y0:y1, x0:x1]
    k = _kernel(open_kernel)
    if k is not None:
        roi = cv2.morphologyEx(roi, cv2.MORPH_OPEN, k)
    k = _kernel(close_kernel)
    if k is not None:
        roi = cv2.morphologyEx(roi, cv2.MORPH_CLOSE, k)
    out = np.zeros(mask.shape, mask.dtype)
    out[y0:y1, x0:x1] = roi
    return out, (x0, y0, x1, y1)


def find_blobs(
    raw: np.ndarray,
    cleaned: np.ndarray,
    min_area: int,
    regions: bool = False,
    box: tuple[int, int, int, int] | None = None,
) -> list[Blob]:
    """Connected components of ``cleaned`` with at least ``min_area`` pixels, largest first.

    Each blob is measured on ``raw`` within its component's box grown by one pixel; with
    ``regions`` it keeps its pixels (:attr:`Blob.region`). ``box`` ``(x0, y0, x1, y1)``: where
    ``cleaned`` may hold pixels (from :func:`clean_mask_box`), so only that part is searched.
    """
    height, width = raw.shape[:2]
    # label only the box around the mask's pixels (mostly a small part of the frame)
    if box is None:
        bx, by, bw, bh = cv2.boundingRect(cleaned)
    else:
        x0, y0, x1, y1 = box
        bx, by, bw, bh = cv2.boundingRect(cleaned[y0:y1, x0:x1])
        bx, by = bx + x0, by + y0
    if bw == 0 or bh == 0:
        return []
    cx, cy = max(bx - 1, 0), max(by - 1, 0)
    cw, ch = min(bx + bw + 1, width) - cx, min(by + bh + 1, height) - cy
    n, labels, stats, _ = cv2.connectedComponentsWithStats(
        cleaned[cy : cy + ch, cx : cx + cw], connectivity=8
    )
    blobs: list[Blob] = []
    rows = stats.tolist()
    for label in range(1, n):
        x, y, w, h, area = rows[label]
        if area < min_area:
            continue
        lx0, ly0 = max(x - 1, 0), max(y - 1, 0)
        lx1, ly1 = min(x + w + 1, cw), min(y + h + 1, ch)
        x0, y0 = cx + lx0, cy + ly0
        own = (labels[ly0:ly1, lx0:lx1] == label).view(np.uint8)  # 0/1
        # grown by one pixel: the raw mask's rim that the opening shaved off
        grown = cv2.dilate(own, _RIM, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        region = raw[y0 : cy + ly1, x0 : cx + lx1] > 0
        region &= grown.view(bool)
        blob = _measure(region, x0, y0, width, height, min_area, regions)
        if blob is not None:
            blobs.append(blob)
    blobs.sort(key=lambda b: b.area, reverse=True)
    return blobs


def _measure(
    region: np.ndarray,
    x0: int,
    y0: int,
    width: int,
    height: int,
    min_area: int,
    keep: bool = False,
) -> Blob | None:
    """Measure the pixels of boolean ``region`` (placed at ``(x0, y0)`` in the image)."""
    rows, cols = np.nonzero(region)  # row-major: rows ascending
    area = rows.size
    if area < min_area or area == 0:
        return None
    top, bottom = int(rows[0]), int(rows[-1])
    left, right = int(cols.min()), int(cols.max())
    bx, by = x0 + left, y0 + top
    bw, bh = right - left + 1, bottom - top + 1
    lowest = cols[int(np.searchsorted(rows, bottom)) :]
    base_cols = cols[int(np.searchsorted(rows, bottom - max(3, bh // 5), side="right")) :]
    border = "".join(
        flag
        for flag, hit in (
            ("l", bx == 0),
            ("t", by == 0),
            ("r", bx + bw == width),
            ("b", by + bh == height),
        )
        if hit
    )
    return Blob(
        x=bx,
        y=by,
        w=bw,
        h=bh,
        area=int(area),
        centroid=(x0 + float(cols.sum()) / area, y0 + float(rows.sum()) / area),
        bottom_u=x0 + float(lowest.sum()) / float(lowest.size),
        border=border,
        base=(x0 + int(base_cols.min()), x0 + int(base_cols.max())),
        region=region[top : bottom + 1, left : right + 1] if keep else None,
    )


def split_uprights(raw: np.ndarray, blob: Blob, min_area: int) -> list[Blob]:
    """Split a goal seen with its crossbar (a wide, gate-shaped blob) into its uprights.

    A column belongs to an upright when it holds clearly more mask pixels than the thin
    crossbar: more than 2.5 times (and 4 pixels more than) the lower quartile of the blob's
    column counts. Runs of such columns become blobs of their own, largest first.
    """
    height, width = raw.shape[:2]
    box = raw[blob.y : blob.y + blob.h, blob.x : blob.x + blob.w] > 0
    counts = box.sum(axis=0)
    filled = counts[counts > 0]
    if filled.size == 0:
        return []
    bar = float(np.percentile(filled, 25))
    upright = counts > max(2.5 * bar, bar + 4)
    parts: list[Blob] = []
    c = 0
    while c < upright.size:
        if not upright[c]:
            c += 1
            continue
        start = c
        while c < upright.size and upright[c]:
            c += 1
        part = _measure(box[:, start:c], blob.x + start, blob.y, width, height, min_area, True)
        if part is not None:
            parts.append(part)
    parts.sort(key=lambda b: b.area, reverse=True)
    return parts


def merge_blobs(a: Blob, b: Blob) -> Blob:
    """One blob from two parts of the same object (boxes joined, lowest row kept)."""
    x0, y0 = min(a.x, b.x), min(a.y, b.y)
    x1, y1 = max(a.x + a.w, b.x + b.w), max(a.y + a.h, b.y + b.h)
    area = a.area + b.area
    cu = (a.centroid[0] * a.area + b.centroid[0] * b.area) / area
    cv = (a.centroid[1] * a.area + b.centroid[1] * b.area) / area
    a_bottom, b_bottom = a.y + a.h, b.y + b.h
    if a_bottom == b_bottom:
        bottom_u = 0.5 * (a.bottom_u + b.bottom_u)
    else:
        bottom_u = a.bottom_u if a_bottom > b_bottom else b.bottom_u
    border = "".join(f for f in "ltrb" if f in a.border or f in b.border)
    if a_bottom == b_bottom:
        base = (min(a.base[0], b.base[0]), max(a.base[1], b.base[1]))
    else:
        base = a.base if a_bottom > b_bottom else b.base
    return Blob(x0, y0, x1 - x0, y1 - y0, area, (cu, cv), bottom_u, border, base)


class Layers:
    """Several masks read as their union, worked out only where it is looked at (a window, or
    some pixels): most of a frame is never asked about, so no full-image pass is made.

    >>> a = np.zeros((2, 3), np.uint8); b = a.copy(); a[0, 0] = 255; b[1, 2] = 255
    >>> Layers(a, b)[:, 1:].tolist(), Layers(a, b)[np.array([0, 1]), np.array([0, 0])].tolist()
    ([[0, 0], [0, 255]], [255, 0])
    """

    def __init__(self, *masks: np.ndarray, shape: tuple[int, int] | None = None) -> None:
        self._masks = masks
        self.shape = shape if shape is not None else masks[0].shape[:2]

    def __getitem__(self, key) -> np.ndarray:
        if not self._masks:
            return np.zeros(self.shape, np.uint8)[key]
        out = np.array(self._masks[0][key], dtype=np.uint8, copy=True)
        for mask in self._masks[1:]:
            np.bitwise_or(out, mask[key], out=out)
        return out
