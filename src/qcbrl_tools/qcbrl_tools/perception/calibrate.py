"""Fit the colour ranges to recorded or rendered frames, labelled by the geometry (no rclpy).

What ``qcbrl perception tune --fit`` runs. Nobody labels the frames: the pipeline itself, with
the current ranges, finds the ball and the goalposts, and only detections the geometry vouches
for are used (a ball whose silhouette fits a ball on the ground, a post standing on the field).
Their pixels are then read *inside the fitted shape*, not through the current masks: the
inner 70 % of the ball's disc, the middle half of each post along its vertical. So pixels the
current ranges miss (a shaded side, a compressed or noisy frame) are sampled too, and the fitted
ranges grow to cover them. The steps:

1. the field's reference colour: the median over the frames of the field's measured colour
   (``colour.field_r/g/b``; colour constancy then brings every frame to it);
2. the detections and samples, with the frames corrected to that reference;
3. per class, hue from the 2nd to the 98th percentile (one step of margin); the saturation and
   value bounds are lowered (never raised) to take in the 1st percentile; where the ball's and
   the posts' hues meet, the boundary goes where the fewer samples of both fall on the wrong
   side; the posts' hue stays below the field's.

The robots' ranges are left as they are (their parts' shapes vouch for nothing).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

import cv2
import numpy as np

from qcbrl_perception.colour import field_colour
from qcbrl_perception.config import HsvRange, PerceptionConfig
from qcbrl_perception.detector import Detector, Placement
from qcbrl_perception.geometry import CameraMount, PinholeCamera

#: Least confidence of a detection whose pixels are sampled.
MIN_CONFIDENCE = {"ball": 0.5, "goalpost": 0.3}
#: Share of the ball's fitted radius sampled, and of a post's width.
BALL_CORE, POST_CORE = 0.9, 0.6
#: Percentiles of the hue range; margins added to the hue, saturation and value bounds.
HUE_PERCENTILES = (2.0, 98.0)
HUE_MARGIN, SV_MARGIN = 1, 10
#: Lowest saturation and value bounds the fit gives.
S_FLOOR, V_FLOOR = 40, 20
#: The posts' highest hue stays this far below the field's (2nd percentile) hue.
FIELD_GAP = 3
#: Least samples of a class for a fit (else its range is kept).
MIN_SAMPLES = 200

Frame = tuple[np.ndarray, str, PinholeCamera, CameraMount | None]


@dataclass(frozen=True)
class ColourFit:
    """The fitted reference field colour and ranges, with what they were fitted on.

    Attributes:
        field_rgb: the field's reference colour (``colour.field_r/g/b``).
        ranges: the fitted HSV ranges by class (``ball``, ``goalpost``; a class with too few
            samples is missing).
        samples: pixels sampled per class.
        frames: frames read; ``used``: detections sampled per class.
        inside_before, inside_after: share of each class's samples inside its configured and
            its fitted range.
    """

    field_rgb: tuple[float, float, float]
    ranges: dict[str, HsvRange]
    samples: dict[str, int]
    frames: int
    used: dict[str, int]
    inside_before: dict[str, float]
    inside_after: dict[str, float]

    def values(self) -> dict[str, float | int]:
        """The fitted parameters by dotted name (as in qcbrl_perception/data/perception.yaml)."""
        out: dict[str, float | int] = {
            "colour.field_r": round(self.field_rgb[0], 1),
            "colour.field_g": round(self.field_rgb[1], 1),
            "colour.field_b": round(self.field_rgb[2], 1),
        }
        for name, rng in self.ranges.items():
            for key in ("h_min", "h_max", "s_min", "s_max", "v_min", "v_max"):
                out[f"{name}.{key}"] = int(getattr(rng, key))
        return out


def _inside(samples: np.ndarray, rng: HsvRange) -> float:
    h, s, v = samples[:, 0], samples[:, 1], samples[:, 2]
    hue = (h >= rng.h_min) | (h <= rng.h_max) if rng.wraps else (h >= rng.h_min) & (h <= rng.h_max)
    ok = hue & (s >= rng.s_min) & (s <= rng.s_max) & (v >= rng.v_min) & (v <= rng.v_max)
    return float(ok.mean()) if len(samples) else 0.0


def _ball_pixels(hsv: np.ndarray, disc: tuple[float, float, float]) -> np.ndarray:
    u, v, r = disc
    mask = np.zeros(hsv.shape[:2], np.uint8)
    cv2.circle(mask, (round(u * 4), round(v * 4)), round(BALL_CORE * r * 4), 1, -1, 8, 2)
    return hsv[mask > 0]


def _post_pixels(hsv: np.ndarray, post) -> np.ndarray:
    """The pixels along the middle of a post, from its foot up to its top (in the image)."""
    up = np.array(post.up)
    across = np.array([-up[1], up[0]])
    half = max(POST_CORE * post.width / 2.0, 0.5)
    steps = np.arange(1.0, max(post.length - 1.0, 1.0))
    offsets = np.linspace(-half, half, max(2, int(math.ceil(2 * half))))
    pts = np.array(post.foot) + steps[:, None, None] * up + offsets[None, :, None] * across
    pts = np.rint(pts.reshape(-1, 2)).astype(int)
    h, w = hsv.shape[:2]
    ok = (pts[:, 0] >= 0) & (pts[:, 0] < w) & (pts[:, 1] >= 0) & (pts[:, 1] < h)
    return hsv[pts[ok, 1], pts[ok, 0]]


def _boundary(low: np.ndarray, high: np.ndarray) -> int:
    """The hue between two classes' hues (``low`` below ``high``) with the fewest samples of
    either on the wrong side (each class weighed by its own count)."""
    best, best_err = int(np.median(low)), math.inf
    for t in range(int(np.median(low)), int(np.median(high)) + 1):
        err = float((low > t).mean()) + float((high <= t).mean())
        if err < best_err:
            best, best_err = t, err
    return best


def _fit_range(samples: np.ndarray, current: HsvRange) -> HsvRange:
    """The hue range of the samples; saturation and value bounds lowered (never raised) to
    take in their 1st percentile."""
    lo, hi = np.percentile(samples[:, 0], HUE_PERCENTILES)
    s_min = max(S_FLOOR, min(current.s_min, int(np.percentile(samples[:, 1], 1)) - SV_MARGIN))
    v_min = max(V_FLOOR, min(current.v_min, int(np.percentile(samples[:, 2], 1)) - SV_MARGIN))
    return HsvRange(
        max(0, int(lo) - HUE_MARGIN),
        min(179, int(math.ceil(hi)) + HUE_MARGIN),
        s_min,
        255,
        v_min,
        255,
    )


def fit_colours(frames: Iterable[Frame], config: PerceptionConfig) -> ColourFit:
    """Fit the field's reference colour and the ball's and posts' ranges to ``frames``."""
    frames = list(frames)
    measured = [c for c in (field_colour(img, enc) for img, enc, _, _ in frames) if c is not None]
    if not measured:
        raise ValueError("no frame shows enough of the field to measure its colour")
    field_rgb = tuple(float(x) for x in np.median(np.array(measured), axis=0))
    fitted = replace(config, colour=replace(config.colour, field_rgb=field_rgb))
    detector = Detector(fitted)
    samples: dict[str, list[np.ndarray]] = {"ball": [], "goalpost": [], "field": []}
    used = {"ball": 0, "goalpost": 0}
    for image, encoding, camera, mount in frames:
        detections = detector.detect(image, encoding, camera, mount)
        trace = detector.trace
        if trace.ball_disc and detections.balls[0].confidence >= MIN_CONFIDENCE["ball"]:
            samples["ball"].append(_ball_pixels(trace.hsv, trace.ball_disc))
            used["ball"] += 1
        for det, post in zip(detections.goalposts, trace.posts, strict=True):
            if det.placed_by == Placement.GROUND and det.confidence >= MIN_CONFIDENCE["goalpost"]:
                samples["goalpost"].append(_post_pixels(trace.hsv, post))
                used["goalpost"] += 1
        grid = trace.hsv[::8, ::8].reshape(-1, 3)
        samples["field"].append(grid[(grid[:, 0] >= 35) & (grid[:, 0] <= 85) & (grid[:, 1] >= 50)])
    pooled = {k: np.concatenate(v) if v else np.empty((0, 3), np.uint8) for k, v in samples.items()}
    ranges: dict[str, HsvRange] = {}
    for name in ("ball", "goalpost"):
        if len(pooled[name]) >= MIN_SAMPLES:
            ranges[name] = _fit_range(pooled[name], config.colours[name].hsv)
    if "ball" in ranges and "goalpost" in ranges:
        ball, post = ranges["ball"], ranges["goalpost"]
        if ball.h_max >= post.h_min:
            t = _boundary(pooled["ball"][:, 0], pooled["goalpost"][:, 0])
            ranges["ball"] = replace(ball, h_max=t)
            ranges["goalpost"] = replace(post, h_min=t + 1)
    if "goalpost" in ranges and len(pooled["field"]):
        top = int(np.percentile(pooled["field"][:, 0], 2)) - FIELD_GAP
        ranges["goalpost"] = replace(ranges["goalpost"], h_max=min(ranges["goalpost"].h_max, top))
    return ColourFit(
        field_rgb=field_rgb,
        ranges=ranges,
        samples={k: len(pooled[k]) for k in ("ball", "goalpost")},
        frames=len(frames),
        used=used,
        inside_before={k: _inside(pooled[k], config.colours[k].hsv) for k in ("ball", "goalpost")},
        inside_after={
            k: _inside(pooled[k], ranges[k]) if k in ranges else 0.0 for k in ("ball", "goalpost")
        },
    )
