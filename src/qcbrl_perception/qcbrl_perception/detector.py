"""The perception pipeline: one colour image in, :class:`Detections` out (no rclpy).

Per colour class: HSV mask, morphology, blobs, shape filter; then each blob's ground contact
(its lowest pixel) is projected onto the ground from the elevated camera (EOPRA's elevated
observer, paper section 2.3), with the apparent size as a cross-check that sets the confidence.
A blob whose contact point is cut off by the image's lower border or hidden behind another
object is placed by its size alone, with a lower confidence. Nothing is reported for a blob that
neither can place.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum
from functools import cached_property
from itertools import combinations

import numpy as np

from qcbrl_perception.ball import check_candidate, pair_region, plausible_size
from qcbrl_perception.colour import (
    apply_gains,
    balance_gains,
    denoise,
    field_colour,
    gain_matrix,
    noise_rows,
    noise_sigma,
)
from qcbrl_perception.config import PerceptionConfig
from qcbrl_perception.geometry import (
    CameraModelError,
    CameraMount,
    PinholeCamera,
    View,
    distance_from_angular_size,
    planar_bearing,
    planar_distance,
)
from qcbrl_perception.goalposts import (
    TOUCHED_TOLERANCE,
    Upright,
    foot_clear,
    inside_disc,
    is_upright,
    join,
    measure_upright,
    same_post,
    width_angle,
)
from qcbrl_perception.segmentation import (
    Blob,
    Layers,
    check_colour_encoding,
    clean_mask_box,
    colour_masks,
    disjoint_boxes,
    find_blobs,
    group_boxes,
    hue_groups,
    merge_blobs,
    range_boxes,
    share,
    split_uprights,
    subsample,
    to_hsv,
)

#: The three-channel encoding colour correction turns a four-channel one into.
_THREE = {"rgba8": "rgb8", "bgra8": "bgr8"}
#: Confidence factor of an object placed by its apparent size alone.
SIZE_ONLY = 0.5
#: Confidence of a robot whose distance is only a bound (feet below the image or hidden).
BOUND_ONLY = 0.3
#: Confidence of an object placed by its ground contact whose size could not be checked.
NO_CROSS_CHECK = 0.75
#: Least height / width of a goalpost blob cut by the image's top (only its foot in view).
CUT_POST_ELONGATION = 0.3
#: Largest ratio of ground and size distances of a post, or of a robot's expected and seen
#: heights, before the blob is taken as no post / a robot with its feet hidden.
MAX_SIZE_RATIO = 2.0
#: Rows under a blob searched for another object hiding its lowest part ...
OCCLUSION_ROWS = 3
#: ... and the share of the blob's base columns such an object must fill.
OCCLUDED_SHARE = 0.5
#: Share of a robot blob's base columns with soles under them for its feet to count as seen.
SOLE_SHARE = 0.3
#: Largest ratio of a post's foot and width distances when its foot is on the field (the width
#: is the weaker figure: a shaded side or a compressed frame can lose half of it).
CLEAR_SIZE_RATIO = 3.0
#: Confidence factor of a post whose foot another object touches (width and foot agree).
TOUCHED = 0.6
#: Channel gains closer to 1 than this are not applied (the colour ranges absorb them).
GAIN_DEADBAND = 0.0
#: Yellow pieces inside the detected ball's disc grown by this factor are the ball's own.
BALL_DISC_MARGIN = 1.2
#: Ball-coloured blobs checked per frame, largest first ...
MAX_BALL_CANDIDATES = 6
#: ... and the largest of them tried in pairs when no single one is this confident.
MAX_BALL_PAIRS = 4
CONFIDENT_BALL = 0.5


class Placement:
    """How a detection's distance was found (``placed_by`` of the detection dataclasses)."""

    GROUND = "ground"  # ground contact projected onto the ground plane (cross-checked by size)
    SIZE = "size"  # apparent size only (contact cut off by the image border or hidden)
    UPPER_BOUND = "upper_bound"  # robot's feet below the image: at most this far
    LOWER_BOUND = "lower_bound"  # at least this far (kept for consumers; not produced now)


class Side(IntEnum):
    """Goalpost side, values as in ``qcbrl_interfaces/Goalpost``."""

    UNKNOWN = 0
    LEFT = 1
    RIGHT = 2


class Role(IntEnum):
    """Robot role, values as in ``qcbrl_interfaces/Robot``."""

    UNKNOWN = 0
    ATTACKER = 1
    DEFENDER = 2
    GOALKEEPER = 3


ROLE_OF_CLASS = {
    "attacker": Role.ATTACKER,
    "defender": Role.DEFENDER,
    "goalkeeper": Role.GOALKEEPER,
}
OPPONENT_ROLES = (Role.DEFENDER, Role.GOALKEEPER)

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class BallDetection:
    """The ball: centre (robot frame) [m], planar distance [m], bearing [rad], confidence.

    ``placed_by`` (a :class:`Placement`) says how the distance was found.
    """

    center: Vec3
    distance: float
    bearing: float
    confidence: float
    placed_by: str = Placement.GROUND


@dataclass(frozen=True)
class GoalpostDetection:
    """A goalpost: side, base on the ground (robot frame), distance, bearing, confidence."""

    side: Side
    base: Vec3
    distance: float
    bearing: float
    confidence: float
    placed_by: str = Placement.GROUND


@dataclass(frozen=True)
class RobotDetection:
    """A robot: role, footprint centre, distance, bearing, angular width [rad], confidence."""

    role: Role
    center: Vec3
    distance: float
    bearing: float
    angular_width: float
    confidence: float
    placed_by: str = Placement.GROUND


@dataclass(frozen=True)
class Detections:
    """Everything found in one frame."""

    balls: tuple[BallDetection, ...] = ()
    goalposts: tuple[GoalpostDetection, ...] = ()
    robots: tuple[RobotDetection, ...] = ()

    @property
    def empty(self) -> bool:
        """True when nothing was found."""
        return not (self.balls or self.goalposts or self.robots)


@dataclass
class Masks:
    """The raw and cleaned mask of every enabled colour class of one frame (for tuning)."""

    raw: dict[str, np.ndarray] = field(default_factory=dict)
    cleaned: dict[str, np.ndarray] = field(default_factory=dict)
    #: where each cleaned mask may hold pixels, ``(x0, y0, x1, y1)``; ``None``: empty
    box: dict[str, tuple[int, int, int, int] | None] = field(default_factory=dict)


@dataclass(frozen=True)
class Trace:
    """What the last :meth:`Detector.detect` measured, for calibration tools.

    Attributes:
        masks: the colour masks.
        ball_disc: the reported ball's silhouette in the image ``(u, v, radius)``, or ``None``.
        posts: the reported goalposts measured along their vertical, in the order reported.
        full_hsv: makes :attr:`hsv` (the pipeline converts only the parts of a frame it looks at).
    """

    masks: Masks
    ball_disc: tuple[float, float, float] | None
    posts: tuple[Upright, ...]
    full_hsv: Callable[[], np.ndarray]

    @cached_property
    def hsv(self) -> np.ndarray:
        """The whole frame in OpenCV HSV after colour constancy (and smoothing, if it was noisy):
        :meth:`Detector.prepare`."""
        return self.full_hsv()


def _agreement(a: float, b: float | None, tolerance: float) -> float:
    """1 when two estimates agree; halves at each relative disagreement of ``tolerance``.

    >>> _agreement(2.0, 2.0, 0.25), _agreement(2.5, 2.0, 0.25)
    (1.0, 0.5)
    """
    if b is None or b <= 0 or a <= 0:
        return NO_CROSS_CHECK
    return 0.5 ** (abs(math.log(a / b)) / math.log1p(tolerance))


def _vec(p: np.ndarray) -> Vec3:
    return (float(p[0]), float(p[1]), float(p[2]))


def _push_along_ray(point: np.ndarray, origin: np.ndarray, by: float) -> np.ndarray:
    """Move a ground point ``by`` metres further away from ``origin`` horizontally."""
    d = point[:2] - origin[:2]
    n = float(np.hypot(d[0], d[1]))
    out = point.copy()
    if n > 0:
        out[:2] += d / n * by
    return out


class Detector:
    """Colour-blob detector for ball, goalposts and robots.

    Args:
        config: the perception configuration (thresholds, shapes, camera mount).
    """

    def __init__(self, config: PerceptionConfig) -> None:
        self.config = config
        self._enabled = [(name, c.hsv) for name, c in config.colours.items() if c.enabled]
        self._ranges = [rng for _, rng in self._enabled]
        self._groups = hue_groups(self._ranges)

    def masks(
        self, hsv: np.ndarray, where: list[tuple[int, int, int, int] | None] | None = None
    ) -> Masks:
        """Raw and cleaned masks of every enabled colour class (``where``: per hue group, the
        box to look in, as :meth:`_prepare_parts` finds it; default: the whole frame)."""
        cfg = self.config
        out = Masks()
        enabled = self._enabled
        found = colour_masks(hsv, self._ranges, self._groups, where)
        for (name, _), (raw, pixels) in zip(enabled, found, strict=True):
            close = cfg.robot.close_kernel if name in ROLE_OF_CLASS else 0
            out.raw[name] = raw
            out.cleaned[name], box = clean_mask_box(raw, cfg.open_kernel, close, pixels)
            out.box[name] = box
        return out

    def _gains(self, image: np.ndarray, encoding: str) -> tuple[float, float, float] | None:
        """The colour constancy's channel gains for this frame (``None``: none to apply)."""
        cfg = self.config.colour
        check_colour_encoding(encoding)  # rejects mono and unknown encodings
        if not cfg.constancy:
            return None
        measured = field_colour(image, encoding)
        if measured is None:
            return None
        gains = balance_gains(measured, cfg.field_rgb, cfg.max_gain)
        return gains if max(abs(g - 1.0) for g in gains) > GAIN_DEADBAND else None

    def prepare(self, image: np.ndarray, encoding: str) -> np.ndarray:
        """The frame in OpenCV HSV after colour constancy and, if it is noisy, smoothing.

        Raises:
            ImageFormatError: not a colour encoding.
        """
        gains = self._gains(image, encoding)
        work = image
        if gains is not None:
            work = apply_gains(image, encoding, gains)
            encoding = _THREE.get(encoding, encoding)
        if noise_sigma(work) > self.config.colour.denoise_sigma:
            work = denoise(work)
        return to_hsv(work, encoding)

    def _prepare_parts(
        self, image: np.ndarray, encoding: str
    ) -> tuple[np.ndarray, list[tuple[int, int, int, int] | None]]:
        """:meth:`prepare`, converted only where it is looked at: the frame's HSV inside the box
        of every hue group (:data:`ROI_MARGIN` around the pixels of the group's hull found on
        every :data:`PREPASS_STEP`-th row and column), zero elsewhere, and those boxes.

        The same HSV values as :meth:`prepare` inside the boxes: the gains (and the 3 x 3 blur
        of a noisy frame) are per pixel, and the noise is estimated on the corrected rows.
        """
        cfg = self.config.colour
        gains = self._gains(image, encoding)
        matrix = None if gains is None else gain_matrix(image.shape[2], encoding, gains)

        def corrected(part: np.ndarray) -> np.ndarray:
            return part if gains is None else apply_gains(part, encoding, gains, matrix)

        space = encoding if gains is None else _THREE.get(encoding, encoding)
        rows = corrected(np.ascontiguousarray(image[noise_rows(image.shape[0])]))
        source, convert = image, corrected
        if noise_sigma(rows, rows_only=True) > cfg.denoise_sigma:
            # a noisy frame: corrected and smoothed whole (the blur reads its neighbours)
            source, convert = denoise(corrected(image)), _unchanged

        step = PREPASS_STEP
        small = to_hsv(convert(subsample(source, step)), space)
        where = group_boxes(small, self._groups, step, ROI_MARGIN, image.shape)
        hsv = np.zeros((image.shape[0], image.shape[1], 3), np.uint8)
        for box in disjoint_boxes(range_boxes(self._groups, where, len(self._enabled))):
            x0, y0, x1, y1 = box
            hsv[y0:y1, x0:x1] = to_hsv(convert(source[y0:y1, x0:x1]), space)
        return hsv, where

    def detect(
        self,
        image: np.ndarray,
        encoding: str,
        camera: PinholeCamera,
        mount: CameraMount | None = None,
    ) -> Detections:
        """Run the pipeline on one colour image.

        Args:
            image: ``(H, W, C)`` uint8 image in ``encoding`` (rgb8, bgr8, rgba8 or bgra8).
            encoding: the image's channel order.
            camera: intrinsics; its size must match the image.
            mount: camera height/pitch/yaw for this frame (default: the configured one).

        Raises:
            ImageFormatError: not a colour encoding.
            CameraModelError: the camera's size differs from the image's.
        """
        hsv, where = self._prepare_parts(image, encoding)
        if image.shape[0] != camera.height or image.shape[1] != camera.width:
            raise CameraModelError(
                f"camera info is for {camera.width}x{camera.height} but the image is "
                f"{image.shape[1]}x{image.shape[0]}"
            )
        view = View(camera, mount or self.config.mount)
        masks = self.masks(hsv, where)
        self._hsv = hsv
        shape = image.shape[:2]
        robot_masks = [masks.cleaned[n] for n in ROLE_OF_CLASS if n in masks.cleaned]
        ball_mask = [masks.cleaned["ball"]] if "ball" in masks.cleaned else []
        post_mask = [masks.cleaned["goalpost"]] if "goalpost" in masks.cleaned else []
        union = Layers(*robot_masks, *ball_mask, *post_mask, shape=shape)
        # what may hide a ball: robots and upright yellow pieces (not a yellow fringe around the
        # ball itself); a post's foot: robots and the ball
        pieces: list[Upright] = []
        uprights: list[np.ndarray] = []
        if "goalpost" in masks.raw:
            pieces, upright = self._pieces(
                view, masks.raw["goalpost"], masks.cleaned["goalpost"], masks.box.get("goalpost")
            )
            uprights = [upright]
        ball_hiders = Layers(*uprights, *robot_masks, shape=shape)
        post_hiders = Layers(*robot_masks, *ball_mask, shape=shape)
        self._ball_disc = None
        self._post_uprights: list[Upright] = []
        balls = self._balls(view, masks, ball_hiders) if "ball" in masks.raw else ()
        posts = self._goalposts(view, pieces, post_hiders) if "goalpost" in masks.raw else ()
        robots: list[RobotDetection] = []
        for name, role in ROLE_OF_CLASS.items():
            if name in masks.raw:
                robots.extend(self._robots(view, masks, union, name, role))
        self.trace = Trace(
            masks,
            self._ball_disc,
            tuple(self._post_uprights),
            lambda: self.prepare(image, encoding),
        )
        return Detections(balls=balls, goalposts=posts, robots=tuple(robots))

    @staticmethod
    def _occluded(blob: Blob, own: np.ndarray, union: np.ndarray, below: bool = True) -> bool:
        """True when another object fills the rows right under the blob's base (or above it)."""
        if below:
            y0, y1 = blob.y + blob.h, blob.y + blob.h + OCCLUSION_ROWS
            x0, x1 = blob.base[0], blob.base[1] + 1
        else:
            y0, y1 = blob.y - OCCLUSION_ROWS, blob.y
            x0, x1 = blob.x, blob.x + blob.w
        y0, x0 = max(y0, 0), max(x0, 0)
        if y0 >= y1:
            return False
        window = np.s_[y0:y1, x0:x1]
        foreign = ((union[window] > 0) & (own[window] == 0)).any(axis=0)
        return bool(foreign.size) and share(foreign) >= OCCLUDED_SHARE

    def _soles_below(self, blob: Blob) -> bool:
        """True when dark, unsaturated pixels (a robot's soles) lie under the blob's base.

        Looks :data:`OCCLUSION_ROWS` rows under the base columns; at least
        :data:`SOLE_SHARE` of them must hold a sole pixel. ``robot.sole_v_max = 0``: always true.
        """
        cfg = self.config.robot
        if cfg.sole_v_max <= 0:
            return True
        hsv = self._hsv
        y0, y1 = blob.y + blob.h, min(blob.y + blob.h + OCCLUSION_ROWS, hsv.shape[0])
        if y0 >= y1:
            return True
        window = hsv[y0:y1, blob.base[0] : blob.base[1] + 1]
        sole = (window[..., 1] <= cfg.sole_s_max) & (window[..., 2] <= cfg.sole_v_max)
        return bool(sole.size) and share(sole.any(axis=0)) >= SOLE_SHARE

    def _balls(self, view: View, masks: Masks, others: np.ndarray) -> tuple[BallDetection, ...]:
        """The best ball candidate (:mod:`qcbrl_perception.ball`): at most one ball."""
        cfg = self.config.ball
        best = None
        if masks.box.get("ball", ()) is None:
            return ()
        blobs = find_blobs(
            masks.raw["ball"], masks.cleaned["ball"], cfg.min_area, True, masks.box.get("ball")
        )
        blobs = [b for b in blobs[:MAX_BALL_CANDIDATES] if plausible_size(view, b, cfg.radius)]

        def check(region: np.ndarray, origin: tuple[int, int]) -> None:
            nonlocal best
            found = check_candidate(view, region, origin, self._hsv, others, cfg, masks.raw["ball"])
            if found is not None and (best is None or found.confidence > best.confidence):
                best = found

        for blob in blobs:
            check(blob.region, (blob.x, blob.y))
        if best is None or best.confidence < CONFIDENT_BALL:
            # a ball seen on both sides of a robot's leg is two blobs: try their union
            for a, b in combinations(blobs[:MAX_BALL_PAIRS], 2):
                joined = pair_region(a, b)
                if joined is not None:
                    check(*joined)
        if best is None or best.confidence < cfg.min_confidence:
            return ()
        self._ball_disc = best.disc
        return (
            BallDetection(
                center=_vec(best.centre),
                distance=planar_distance(best.centre),
                bearing=planar_bearing(best.centre),
                confidence=_unit(best.confidence),
                placed_by=Placement.GROUND,
            ),
        )

    def _pieces(
        self,
        view: View,
        raw: np.ndarray,
        cleaned: np.ndarray,
        box: tuple[int, int, int, int] | None = None,
    ) -> tuple[list[Upright], np.ndarray]:
        """Yellow blobs measured along their vertical (a gate shape split into its uprights),
        and the mask of the upright ones' pixels."""
        cfg = self.config.goalpost
        pieces: list[Upright] = []
        uprights = np.zeros(raw.shape, raw.dtype)

        def stamp(blob: Blob) -> None:
            box = uprights[blob.y : blob.y + blob.h, blob.x : blob.x + blob.w]
            box[blob.region] = 255

        for blob in find_blobs(raw, cleaned, cfg.min_area, True, box):
            piece = measure_upright(view, blob)
            if piece is None:
                continue
            if piece.width > 2.0 * piece.length and "t" not in piece.border:
                parts = [
                    (measure_upright(view, p), p) for p in split_uprights(raw, blob, cfg.min_area)
                ]
                parts = [(m, p) for m, p in parts if m is not None and self._upright(m)]
                if parts:
                    for m, p in parts:
                        pieces.append(m)
                        stamp(p)
                    continue
            pieces.append(piece)
            if self._upright(piece):
                stamp(blob)
        return pieces, uprights

    def _upright(self, post: Upright) -> bool:
        return is_upright(post, self.config.goalpost.min_elongation, CUT_POST_ELONGATION)

    def _goalposts(
        self, view: View, pieces: list[Upright], others: np.ndarray
    ) -> tuple[GoalpostDetection, ...]:
        """The two largest yellow uprights, sides from their order if their spacing fits."""
        cfg = self.config.goalpost
        if self._ball_disc is not None:
            # the ball's highlight or rim may hold the posts' colour: not a post
            u, v, r = self._ball_disc
            pieces = [p for p in pieces if not inside_disc(p, u, v, BALL_DISC_MARGIN * r)]
        # pieces of one post cut apart by an object in front: lowest foot first
        pieces.sort(key=lambda p: p.foot[1], reverse=True)
        posts: list[Upright] = []
        for piece in pieces:
            for i, kept in enumerate(posts):
                if same_post(kept, piece, others):
                    posts[i] = join(kept, piece)
                    break
            else:
                posts.append(piece)
        posts.sort(key=lambda p: p.area, reverse=True)
        found: list[tuple[np.ndarray, float, str]] = []
        for post in posts:
            if not self._upright(post):
                continue
            placed = self._place_post(view, post, others)
            if placed is None or planar_distance(placed[0]) > cfg.max_distance:
                continue
            found.append(placed)
            self._post_uprights.append(post)
            if len(found) == 2:
                break
        sides = [Side.UNKNOWN] * len(found)
        if len(found) == 2:
            spacing = float(np.hypot(*(found[0][0][:2] - found[1][0][:2])))
            if abs(spacing - cfg.goal_width) <= cfg.width_tolerance * cfg.goal_width:
                left = 0 if planar_bearing(found[0][0]) > planar_bearing(found[1][0]) else 1
                sides[left], sides[1 - left] = Side.LEFT, Side.RIGHT
        return tuple(
            GoalpostDetection(
                side=side,
                base=_vec(base),
                distance=planar_distance(base),
                bearing=planar_bearing(base),
                confidence=_unit(conf if side != Side.UNKNOWN else conf * SIZE_ONLY),
                placed_by=placed,
            )
            for (base, conf, placed), side in zip(found, sides, strict=True)
        )

    def _place_post(
        self, view: View, post: Upright, others: np.ndarray
    ) -> tuple[np.ndarray, float, str] | None:
        """A post's base (robot frame), confidence and placement, or ``None``.

        Foot on the field: projected onto the ground (cross-checked by the width). Foot touched
        by another object from below: the same if the width agrees, else the width alone places
        it (when wide enough). Foot below the image: the width alone (when wide enough).
        """
        cfg = self.config.goalpost
        u, v = post.foot
        bottom = "b" in post.border
        row = view.camera.height - 1.0 if bottom else v - 1.0
        size_d = distance_from_angular_size(
            2 * cfg.radius, width_angle(view, post, row), view.origin[2]
        )
        clear = None if bottom else foot_clear(post, self._hsv, others)
        contact = view.ground_point(u, v) if clear is not None else None
        if contact is not None:
            base = _push_along_ray(contact, view.origin, cfg.radius)
            d = planar_distance(base)
            if clear and (size_d is None or max(d / size_d, size_d / d) <= CLEAR_SIZE_RATIO):
                return base, _agreement(d, size_d, self.config.size_tolerance), Placement.GROUND
            if (
                not clear
                and size_d is not None
                and abs(math.log(d / size_d)) <= math.log1p(TOUCHED_TOLERANCE)
            ):
                confidence = _agreement(d, size_d, self.config.size_tolerance) * TOUCHED
                return base, confidence, Placement.GROUND
            if clear:
                return None  # foot and width disagree: not a post standing on the ground
        if size_d is None or post.width < cfg.min_size_px:
            return None
        # foot below the image or hidden: only the width can place the post
        up = np.array(post.up)
        at = np.array(post.foot) if not bottom else np.array(post.foot) - (row - v) / up[1] * up
        base = _along(view, view.bearing(at[0], min(at[1], row)), size_d, 0.0)
        return base, SIZE_ONLY * SIZE_ONLY, Placement.SIZE

    def _robots(
        self, view: View, masks: Masks, union: np.ndarray, name: str, role: Role
    ) -> list[RobotDetection]:
        """Every robot-sized blob of a role's colour, placed by the foot of the blob."""
        cfg = self.config.robot
        raw = masks.raw[name]
        out: list[RobotDetection] = []
        if masks.box.get(name, ()) is None:
            return []
        blobs = find_blobs(raw, masks.cleaned[name], 1, box=masks.box.get(name))
        blobs = _join_across_occluders(blobs, raw, union)
        blobs = _group_robot_parts(blobs, view, cfg.foot_height, cfg.half_width, cfg.height)
        for blob in (b for b in blobs if b.area >= cfg.min_area):
            vc = blob.centroid[1]
            u = blob.x + 0.5 * (blob.w - 1)
            left = view.bearing(blob.x - 0.5, vc)
            right = view.bearing(blob.x + blob.w - 0.5, vc)
            contact = None
            occluded = "b" not in blob.border and self._occluded(blob, raw, union)
            # a piece in a top corner may be any part of a robot (a hand): like hidden feet
            occluded |= "t" in blob.border and ("l" in blob.border or "r" in blob.border)
            if "b" not in blob.border:
                contact = view.ground_point(u, blob.bottom_v, cfg.foot_height)
            if contact is not None and not occluded and not self._soles_below(blob):
                # no soles under the lowest coloured pixel: an arm or a hand, not the legs
                placed, confidence = Placement.UPPER_BOUND, BOUND_ONLY
            elif contact is not None and not occluded:
                placed = Placement.GROUND
                confidence = NO_CROSS_CHECK
                if "t" not in blob.border:
                    top = np.array([contact[0], contact[1], cfg.height])
                    expected = _angle_between(view, contact, top)
                    seen = _angle(view.ray(u, blob.bottom_v), view.ray(u, blob.y - 0.5))
                    confidence = _agreement(expected, seen, self.config.size_tolerance)
                    if seen * MAX_SIZE_RATIO < expected:
                        # much shorter than a robot there: its lowest visible pixel is not a
                        # foot (the legs are hidden or out of view), so the robot is nearer
                        placed, confidence = Placement.UPPER_BOUND, BOUND_ONLY
            elif contact is not None:
                # feet hidden behind another object: the lowest visible pixel is above the
                # ground, its ray meets the ground beyond the robot: at most this far
                placed, confidence = Placement.UPPER_BOUND, BOUND_ONLY
            else:
                # feet below the image: at most as far as the lowest visible ground row
                contact = view.ground_point(u, view.camera.height - 0.5, cfg.foot_height)
                if contact is None:
                    continue
                placed, confidence = Placement.UPPER_BOUND, BOUND_ONLY
            centre = _push_along_ray(contact, view.origin, cfg.radius)
            centre[2] = 0.0
            distance = planar_distance(centre)
            bearing = planar_bearing(centre)
            if "l" in blob.border or "r" in blob.border:
                # cut by the image's side: the centre lies half a body beyond the visible edge
                half = math.asin(min(1.0, cfg.half_width / max(distance, cfg.half_width)))
                if "l" in blob.border and "r" not in blob.border:
                    bearing = right + half
                elif "r" in blob.border and "l" not in blob.border:
                    bearing = left - half
                reach = float(np.hypot(*(centre[:2] - view.origin[:2])))
                centre = _along(view, bearing, reach, 0.0)
                confidence *= SIZE_ONLY
            out.append(
                RobotDetection(
                    role=role,
                    center=_vec(centre),
                    distance=planar_distance(centre),
                    bearing=planar_bearing(centre),
                    angular_width=float(left - right),
                    confidence=_unit(confidence),
                    placed_by=placed,
                )
            )
        return out


#: The pre-pass that finds where each colour group has pixels looks at every this many rows and
#: columns (any object a 3 x 3 opening keeps holds a 3 x 3 block, so one of its pixels) ...
PREPASS_STEP = 3
#: ... and the frame is converted to HSV this far [px] around what it found: more than any test
#: reaches beyond an object's pixels (the ball's window, soles and a post's foot below it).
ROI_MARGIN = 12


def _unchanged(part: np.ndarray) -> np.ndarray:
    return part


def _unit(x: float) -> float:
    return float(min(1.0, max(0.0, x)))


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two unit vectors."""
    return math.acos(max(-1.0, min(1.0, float(a @ b))))


def _along(view: View, bearing: float, distance: float, z: float) -> np.ndarray:
    """The point ``distance`` ahead of the camera's foot along ``bearing``, at height ``z``."""
    o = view.origin
    return np.array([o[0] + distance * math.cos(bearing), o[1] + distance * math.sin(bearing), z])


def _angle_between(view: View, p: np.ndarray, q: np.ndarray) -> float:
    a = p - view.origin
    b = q - view.origin
    return _angle(a / np.linalg.norm(a), b / np.linalg.norm(b))


#: Parts of one robot (arms, head beside the legs) are joined when the joined box is at most this
#: many robot widths wide at the distance of the lowest part (a humanoid's arms reach out).
PART_WIDTHS = 2.0


def _group_robot_parts(
    blobs: list[Blob], view: View, foot_height: float, half_width: float, height: float
) -> list[Blob]:
    """Join the blobs of one robot's parts (a humanoid's arms and head beside its legs).

    Lowest first (the part with the feet), a blob joins a kept one when together they are no
    wider than :data:`PART_WIDTHS` robot widths at the kept one's distance (placed by its lowest
    pixel or the image's lowest row) and it lies within a robot's height above its feet.
    """
    kept: list[Blob] = []
    for blob in sorted(blobs, key=lambda b: (b.y + b.h, b.area), reverse=True):
        for i, k in enumerate(kept):
            v = k.bottom_v if "b" not in k.border else view.camera.height - 0.5
            contact = view.ground_point(k.x + 0.5 * (k.w - 1), v, foot_height)
            if contact is None:
                continue
            slant = float(np.linalg.norm(contact - view.origin))
            width_px = view.camera.fx * 2 * half_width / slant
            height_px = view.camera.fy * height / slant
            x0, x1 = min(k.x, blob.x), max(k.x + k.w, blob.x + blob.w)
            if x1 - x0 <= PART_WIDTHS * width_px and blob.y >= k.y + k.h - height_px:
                kept[i] = merge_blobs(k, blob)
                break
        else:
            kept.append(blob)
    kept.sort(key=lambda b: b.area, reverse=True)
    return kept


def _join_across_occluders(blobs: list[Blob], own: np.ndarray, union: np.ndarray) -> list[Blob]:
    """Join blobs of one robot cut in two by an object in front of it.

    Two blobs sharing rows are joined when the columns between them, in those rows, are
    filled (at least :data:`OCCLUDED_SHARE`) by another colour class.
    """
    blobs = list(blobs)
    joined = True
    while joined and len(blobs) > 1:
        joined = False
        for i in range(len(blobs)):
            for j in range(i + 1, len(blobs)):
                a, b = sorted((blobs[i], blobs[j]), key=lambda k: k.x)
                y0, y1 = max(a.y, b.y), min(a.y + a.h, b.y + b.h)
                x0, x1 = a.x + a.w, b.x
                if y1 - y0 < 2 or x1 <= x0:
                    continue
                gap = (union[y0:y1, x0:x1] > 0) & (own[y0:y1, x0:x1] == 0)
                if share(gap.any(axis=0)) >= OCCLUDED_SHARE and share(gap) >= 0.5:
                    blobs[i] = merge_blobs(a, b)
                    del blobs[j]
                    joined = True
                    break
            if joined:
                break
    blobs.sort(key=lambda k: k.area, reverse=True)
    return blobs
