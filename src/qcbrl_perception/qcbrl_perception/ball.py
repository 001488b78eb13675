"""Ball candidates and their geometric checks (no rclpy).

Every blob of the ball's colour is a candidate. Its outline is split into the *true edge* (the
ball against the field, a line or anything that is not another object) and the *cut* edge (the
image border, or another detected object: a robot or a post in front of it). The sphere's
silhouette is fitted to the true edge alone
(:func:`~qcbrl_perception.geometry.fit_sphere_silhouette`, exact under perspective), so a
ball cut by the image edge or partly hidden by a robot is fitted from what is seen of it, not
dropped. A candidate is a ball when

- its true edge is round (small RMS distance from the fitted silhouette, relative to its radius)
  and spans enough of the circumference;
- its apparent size matches a ball of the configured radius at the distance its centre's ray
  meets the plane ``z = radius`` (the ball lies on the ground: an orange robot part higher up,
  or a smaller or larger orange thing, fails this);
- the fitted disc is filled by the ball's colour where nothing hides it;
- it is seen against the field (grass or line colour around part of its true edge).

Its centre is where the fitted axis meets the plane ``z = radius``; the confidence combines the
checks. The detector reports the best candidate above ``ball.min_confidence``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from qcbrl_perception.config import BallConfig
from qcbrl_perception.geometry import View, fit_sphere_silhouette
from qcbrl_perception.segmentation import Blob, share

#: A contour pixel's true edge lies this far outside its centre [px] (the silhouette's half-pixel).
EDGE_PX = 0.5
#: Pixels around an edge point searched for another object (it cuts the edge there).
CUT_REACH = 2
#: A fitted ray farther than this from the cone [px] is dropped from the fit.
FIT_KEEP_PX = 1.0
_SMOOTH = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
_REACH_KERNEL = np.ones((2 * CUT_REACH + 1, 2 * CUT_REACH + 1), np.uint8)
#: Most edge points used for the fit (a long outline is thinned evenly).
MAX_EDGE_POINTS = 64
#: Least share of the fitted disc (where nothing hides it, inside the image) in the ball's colour.
MIN_FILL = 0.6
#: Least share of the true edge's outer neighbours that look like the field.
MIN_FIELD = 0.2
#: Field-like pixels (OpenCV HSV): grass hue range and least saturation, or line white.
GRASS_HUE, GRASS_S_MIN = (35, 85), 50
LINE_S_MAX, LINE_V_MIN = 60, 140
#: Dark, unsaturated pixels (a robot's sole, a shadow): they may hide part of an object.
DARK_S_MAX, DARK_V_MAX = 60, 90
#: At most this share of a blob may lie outside its fitted disc grown by this factor (+1.5 px).
MAX_OUTSIDE = 0.2
OUTSIDE_GROWTH = 1.15
#: A candidate hidden in part (more than PARTIAL_CUT of its outline next to another object or a
#: dark sole; the image border does not count) must pass the roundness and size checks at these
#: shares of their limits (what is left of a ball is a true circular arc; the piece of a robot
#: part between other parts is seldom that round) ...
PARTIAL_ROUNDNESS = 0.15
#: ... but not below the RMS a pixel outline has anyway [px] (relative to the radius).
EDGE_NOISE_PX = 0.4
PARTIAL_SIZE = 0.5
PARTIAL_CUT = 0.25
#: (and its true edge shorter than this share of the circumference, or more than MOSTLY_HIDDEN
#: of its outline next to another object)
PARTIAL_ARC = 0.5
MOSTLY_HIDDEN = 0.6
#: ... and have no more than this share of the disc grown by AROUND_GROWTH in the ball's colour
#: outside its own blob (a piece of a larger orange object seen between a robot's arms).
OTHER_COLOUR_SHARE = 0.04
AROUND_GROWTH = 3.0
#: A blob more than this many times the diameter of a ball at its place is not tried.
SIZE_SLACK = 3.0
#: Two ball-coloured blobs at most this far apart [px] are also tried as one (a leg between).
PAIR_GAP = 8
#: An uncut arc this long (share of the circumference) or longer counts as a whole outline.
FULL_ARC = 0.6


@dataclass(frozen=True)
class BallCandidate:
    """A blob that passed the checks: its centre (robot frame) and how well it fits.

    Attributes:
        centre: the ball's centre, robot frame [m] (z = the ball's radius).
        confidence: in [0, 1].
        size_error: relative difference of the size and ground distances.
        roundness: RMS distance of the true edge from the silhouette / the silhouette's radius.
        coverage: share of the circumference the true edge spans.
        cut_share: share of the outline cut by the image border or another object.
        disc: the fitted silhouette in the image, ``(u, v, radius)`` [px].
    """

    centre: np.ndarray
    confidence: float
    size_error: float
    roundness: float
    coverage: float
    cut_share: float
    disc: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _more_colour_around(
    colour: np.ndarray,
    own: np.ndarray,
    origin: tuple[int, int],
    uv: tuple[float, float],
    radius: float,
) -> bool:
    """True when the ball's colour, outside the candidate's own blob, fills more than
    :data:`OTHER_COLOUR_SHARE` of the disc around it grown by :data:`AROUND_GROWTH`."""
    height, width = colour.shape
    reach = AROUND_GROWTH * radius + 1.0
    x0, x1 = max(int(uv[0] - reach), 0), min(int(uv[0] + reach) + 2, width)
    y0, y1 = max(int(uv[1] - reach), 0), min(int(uv[1] + reach) + 2, height)
    if x0 >= x1 or y0 >= y1:
        return False
    disc = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.circle(
        disc, (round((uv[0] - x0) * 4), round((uv[1] - y0) * 4)), round(reach * 4), 1, -1, 8, 2
    )
    other = (colour[y0:y1, x0:x1] > 0).astype(np.uint8)
    ox, oy = origin
    ax0, ay0 = max(x0, ox), max(y0, oy)
    ax1, ay1 = min(x1, ox + own.shape[1]), min(y1, oy + own.shape[0])
    if ax0 < ax1 and ay0 < ay1:
        other[ay0 - y0 : ay1 - y0, ax0 - x0 : ax1 - x0] &= (
            1 - own[ay0 - oy : ay1 - oy, ax0 - ox : ax1 - ox]
        )
    inside = cv2.countNonZero(disc)
    return inside > 0 and cv2.countNonZero(other & disc) > OTHER_COLOUR_SHARE * inside


def pair_region(a: Blob, b: Blob) -> tuple[np.ndarray, tuple[int, int]] | None:
    """The union of two blobs' pixels (and its top-left corner) when their boxes are at most
    :data:`PAIR_GAP` pixels apart, else ``None``."""
    gap_x = max(a.x, b.x) - min(a.x + a.w, b.x + b.w)
    gap_y = max(a.y, b.y) - min(a.y + a.h, b.y + b.h)
    if max(gap_x, gap_y) > PAIR_GAP or a.region is None or b.region is None:
        return None
    x0, y0 = min(a.x, b.x), min(a.y, b.y)
    x1, y1 = max(a.x + a.w, b.x + b.w), max(a.y + a.h, b.y + b.h)
    region = np.zeros((y1 - y0, x1 - x0), bool)
    for blob in (a, b):
        region[blob.y - y0 : blob.y - y0 + blob.h, blob.x - x0 : blob.x - x0 + blob.w] |= (
            blob.region
        )
    return region, (x0, y0)


def plausible_size(view: View, blob: Blob, radius: float) -> bool:
    """A quick test before the fit: a blob far larger than a ball could look where it is (its
    middle row's ground distance, the ball at its nearest then) is no ball.

    The blob's middle row seen on the plane ``z = radius`` gives the farthest the ball can be
    if the blob is a ball; a ball nearer would sit lower in the image. So only "too large"
    rejects: at most :data:`SIZE_SLACK` times the ball's diameter there.
    """
    centre_row = blob.y + 0.5 * (blob.h - 1)
    point = view.ground_point(blob.x + 0.5 * (blob.w - 1), centre_row, radius)
    if point is None:
        return True
    slant = float(np.linalg.norm(point - view.origin))
    diameter = 2.0 * view.camera.fx * radius / max(slant, radius)
    return max(blob.w, blob.h) <= SIZE_SLACK * diameter + 2.0


def dark_like(hsv: np.ndarray) -> np.ndarray:
    """Which HSV pixels are dark and unsaturated (soles, shadows)."""
    return (hsv[..., 1] <= DARK_S_MAX) & (hsv[..., 2] <= DARK_V_MAX)


def field_like(hsv: np.ndarray) -> np.ndarray:
    """Which HSV pixels look like the field: grass or a white line."""
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    grass = (h >= GRASS_HUE[0]) & (h <= GRASS_HUE[1]) & (s >= GRASS_S_MIN)
    return grass | ((s <= LINE_S_MAX) & (v >= LINE_V_MIN))


def check_candidate(
    view: View,
    region: np.ndarray,
    origin: tuple[int, int],
    hsv: np.ndarray,
    foreign: np.ndarray,
    cfg: BallConfig,
    colour: np.ndarray | None = None,
) -> BallCandidate | None:
    """The checked ball of one blob, or ``None`` when it is no ball.

    Args:
        view: the camera and its pose for this frame.
        region: the blob's pixels (boolean, its bounding box), top-left at ``origin`` (x, y).
        hsv: the frame in OpenCV HSV (for the cut and field tests).
        foreign: the other objects' masks, joined (uint8, the frame's shape).
        cfg: the ball's configuration.
        colour: the frame's mask of the ball's colour (uint8): a candidate seen only in part
            must not have more of it around (the rest of a larger orange object).
    """
    height, width = foreign.shape
    x0, y0 = origin
    rh, rw = region.shape
    # the window around the blob that the cut and field tests look at
    m = CUT_REACH + 3
    wx0, wy0 = max(x0 - m, 0), max(y0 - m, 0)
    wx1, wy1 = min(x0 + rw + m, width), min(y0 + rh + m, height)
    own = np.zeros((wy1 - wy0, wx1 - wx0), np.uint8)
    own[y0 - wy0 : y0 - wy0 + rh, x0 - wx0 : x0 - wx0 + rw] = region
    # a ragged outline (noise, compression) is smoothed: closing, then opening
    own = cv2.morphologyEx(cv2.morphologyEx(own, cv2.MORPH_CLOSE, _SMOOTH), cv2.MORPH_OPEN, _SMOOTH)
    contours, _ = cv2.findContours(own, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    pts = np.concatenate(contours).reshape(-1, 2)  # window coordinates
    if len(pts) < 5:
        return None
    u, v = pts[:, 0], pts[:, 1]
    # another object next to the edge cuts it there, and so does a dark sole or shadow below
    # the ball's middle (above it, dark is more likely what lies beyond the field)
    window = hsv[wy0:wy1, wx0:wx1]
    near = cv2.dilate(foreign[wy0:wy1, wx0:wx1], _REACH_KERNEL)
    dark = cv2.dilate(cv2.inRange(window, (0, 0, 0), (179, DARK_S_MAX, DARK_V_MAX)), _REACH_KERNEL)
    gu, gv = u + wx0, v + wy0
    lower = v > (y0 - wy0) + rh / 2.0
    hidden = (near[v, u] > 0) | ((dark[v, u] > 0) & lower)
    cut = hidden
    if wx0 == 0 or wy0 == 0 or wx1 == width or wy1 == height:
        # the window reaches the image border: the edge is cut there too
        cut = cut | (gu == 0) | (gv == 0) | (gu == width - 1) | (gv == height - 1)
    edge = np.flatnonzero(~cut)
    if edge.size < 5:
        return None
    edge = edge[:: max(1, edge.size // MAX_EDGE_POINTS)]
    fx = view.camera.fx
    fit = fit_sphere_silhouette(view.rays(gu[edge], gv[edge]), FIT_KEEP_PX / fx)
    if fit is None or fit.coverage < cfg.min_arc:
        return None
    axis = fit.axis
    half_angle = fit.half_angle + EDGE_PX / fx
    roundness = fit.rms / half_angle
    if roundness > cfg.max_roundness:
        return None
    r, h = cfg.radius, view.origin[2]
    if axis[2] >= -1e-6 or h <= r:
        return None
    along = (r - h) / axis[2]  # the axis meets the plane z = r this far from the camera
    size_error = abs(r / math.sin(half_angle) / along - 1.0)
    if size_error > cfg.max_size_error:
        return None
    centre = view.origin + along * axis
    uv = view.pixel(centre)
    if uv is None:
        return None
    # off the image centre a sphere's image is an ellipse: its radius across the line to the
    # principal point is f tan(a) / cos(t), along it f tan(a) / cos(t)^2 (t: angle off axis)
    cos_off = max(float(axis @ view.optical_axis), 0.3)
    radius_px = fx * math.tan(half_angle) / cos_off
    long_px = radius_px / cos_off
    # the fitted disc must be the ball's colour where nothing hides it (window coordinates)
    cu, cv_ = uv[0] - wx0, uv[1] - wy0
    inner = np.zeros(own.shape, own.dtype)
    cv2.circle(inner, (round(cu * 4), round(cv_ * 4)), round(0.85 * radius_px * 4), 1, -1, 8, 2)
    # where another object or a dark pixel hides it: not counted (both masks are 0/255)
    cv2.bitwise_and(inner, cv2.bitwise_not(cv2.bitwise_or(near, dark)), dst=inner)
    seen = cv2.countNonZero(inner)
    if seen == 0 or cv2.countNonZero(cv2.bitwise_and(own, inner)) < MIN_FILL * seen:
        return None
    # and (nearly) all of the blob inside it: an elongated thing fits a circle only in part
    outer = np.zeros(own.shape, own.dtype)
    grown = OUTSIDE_GROWTH * long_px + 1.5
    cv2.circle(outer, (round(cu * 4), round(cv_ * 4)), round(grown * 4), 1, -1, 8, 2)
    if cv2.countNonZero(cv2.bitwise_and(own, 1 - outer)) > MAX_OUTSIDE * cv2.countNonZero(own):
        return None
    # hidden in part by another object (a robot part in the ball's colour would be too)
    hidden_share = float(np.count_nonzero(hidden)) / len(hidden)
    partial = hidden_share > MOSTLY_HIDDEN or (
        hidden_share > PARTIAL_CUT and fit.coverage < PARTIAL_ARC
    )
    if partial and (
        roundness > max(PARTIAL_ROUNDNESS * cfg.max_roundness, EDGE_NOISE_PX / radius_px)
        or size_error > PARTIAL_SIZE * cfg.max_size_error
        or (colour is not None and _more_colour_around(colour, own, (wx0, wy0), uv, radius_px))
    ):
        return None
    # seen against the field somewhere along its true edge (2 px outside it)
    ue, ve = u[edge][fit.inliers], v[edge][fit.inliers]
    du, dv = ue - cu, ve - cv_
    scale = 2.0 / np.maximum(np.hypot(du, dv), 1e-9)
    # (np.minimum/np.maximum: np.clip's own overhead is several times theirs on short arrays)
    ou = np.minimum(np.maximum(np.rint(ue + du * scale).astype(np.intp), 0), own.shape[1] - 1)
    ov = np.minimum(np.maximum(np.rint(ve + dv * scale).astype(np.intp), 0), own.shape[0] - 1)
    if share(field_like(window[ov, ou])) < MIN_FIELD:
        return None
    cut_share = float(np.count_nonzero(cut)) / len(cut)
    # each check halves the confidence at its limit; a short arc and a cut outline lower it (a
    # candidate hidden in part that passed the stricter checks: short only for what is seen)
    arc_expected = FULL_ARC * (1.0 - hidden_share) if partial else FULL_ARC
    arc_expected = max(arc_expected, cfg.min_arc)
    confidence = (
        0.5 ** (size_error / cfg.max_size_error)
        * 0.5 ** (roundness / cfg.max_roundness)
        * min(1.0, fit.coverage / arc_expected)
        * (1.0 - 0.5 * cut_share)
    )
    return BallCandidate(
        centre=centre,
        confidence=float(confidence),
        size_error=float(size_error),
        roundness=float(roundness),
        coverage=float(fit.coverage),
        cut_share=cut_share,
        disc=(float(uv[0]), float(uv[1]), float(radius_px)),
    )
