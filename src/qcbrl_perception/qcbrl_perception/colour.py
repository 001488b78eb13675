"""Colour under changing light: white balance and exposure from the field's green, noise (no rclpy).

A real camera's colours drift with the light and its own settings (white balance, exposure,
gain). The field is the one large surface of known colour in every frame, so the pipeline
measures it (the median colour of the grass-like pixels of a coarse grid) and scales the
channels so that it looks as it did when the colour ranges were set (``colour.field_r/g/b``):

- the overall gain brings the field's green to its reference (an exposure error; hue and
  saturation do not depend on it, the ranges' lower value bounds do);
- the red/blue balance is corrected along the colour-temperature axis only (red up and blue
  down, or the reverse, by the same factor) until the field's red/blue ratio is its
  reference's. A tone-curve change (gamma) moves red and blue *together* relative to green; it
  is left alone, since undoing it with gains would turn a yellow goalpost green.

Sensor noise is estimated from the second differences along a few rows (Immerkær's idea with a
median, robust to the few edges), and an image noisier than ``denoise.sigma`` is smoothed
(3 x 3 box filter, about a third of the noise left) before the colour conversion; a 3 x 3
filter keeps posts a few pixels wide.

>>> img = np.zeros((32, 32, 3), np.uint8); img[...] = (40, 120, 32)
>>> field_colour(img, "rgb8")
(40.0, 120.0, 32.0)
>>> [round(g, 3) for g in balance_gains((40.0, 120.0, 32.0), (36.0, 120.0, 36.0), 2.0)]
[0.894, 1.0, 1.118]
>>> noise_sigma(img)
0.0
"""

from __future__ import annotations

import math

import cv2
import numpy as np

#: Grass-like pixels in OpenCV HSV: hue range, least saturation and value (broad on purpose:
#: they only need to find the field under any light, the median does the rest).
FIELD_HUE = (35, 85)
FIELD_S_MIN = 50
FIELD_V_MIN = 25
#: The coarse grid the field colour is measured on (every N-th row and column).
FIELD_STRIDE = 8
#: Least share of the grid that must be grass-like for a correction (else none is made).
FIELD_MIN_SHARE = 0.05
#: Rows sampled for the noise estimate (evenly spread).
NOISE_ROWS = 10
#: Channel order per encoding: index of red, green, blue.
RGB_INDEX = {
    "rgb8": (0, 1, 2),
    "rgba8": (0, 1, 2),
    "bgr8": (2, 1, 0),
    "bgra8": (2, 1, 0),
}
_HSV_CODE = {"rgb8": cv2.COLOR_RGB2HSV, "rgba8": cv2.COLOR_RGB2HSV}


def field_colour(image: np.ndarray, encoding: str) -> tuple[float, float, float] | None:
    """Mean (red, green, blue) of the grass-like pixels of a coarse grid, or ``None`` when
    too few pixels look like grass (the camera does not see the field)."""
    # the grid's columns by index (faster than copying a doubly strided view)
    columns = np.arange(0, image.shape[1], FIELD_STRIDE)
    sub = np.take(image[::FIELD_STRIDE, :, :3], columns, axis=1)
    code = _HSV_CODE.get(encoding, cv2.COLOR_BGR2HSV)
    hsv = cv2.cvtColor(sub, code)
    grass = cv2.inRange(hsv, (FIELD_HUE[0], FIELD_S_MIN, FIELD_V_MIN), (FIELD_HUE[1], 255, 255))
    if cv2.countNonZero(grass) < max(8, FIELD_MIN_SHARE * grass.size):
        return None
    mean = cv2.mean(sub, grass)
    r, g, b = (float(mean[i]) for i in RGB_INDEX[encoding])
    return r, g, b


def balance_gains(
    measured: tuple[float, float, float],
    reference: tuple[float, float, float],
    max_gain: float,
) -> tuple[float, float, float]:
    """Red, green and blue gains that bring the ``measured`` field colour to the ``reference``
    in brightness (green) and red/blue balance (each gain within ``[1/max_gain, max_gain]``)."""
    r, g, b = (max(v, 1.0) for v in measured)
    rr, rg, rb = reference
    gain = min(max(rg / g, 1.0 / max_gain), max_gain)
    # colour temperature: red x e^t, blue x e^-t so that red/blue matches the reference's
    t = 0.5 * math.log((rr / rb) / (r / b))
    lo, hi = 1.0 / max_gain, max_gain
    return (
        min(max(gain * math.exp(t), lo), hi),
        gain,
        min(max(gain * math.exp(-t), lo), hi),
    )


def gain_matrix(channels: int, encoding: str, gains: tuple[float, float, float]) -> np.ndarray:
    """The ``cv2.transform`` matrix of :func:`apply_gains` for an image of ``channels``."""
    scale = np.zeros((3, channels), np.float32)
    for colour, index in enumerate(RGB_INDEX[encoding]):
        scale[index, index] = gains[colour]
    return scale


def apply_gains(
    image: np.ndarray,
    encoding: str,
    gains: tuple[float, float, float],
    matrix: np.ndarray | None = None,
) -> np.ndarray:
    """The first three channels of ``image`` scaled by the (red, green, blue) ``gains``
    (rounded, saturated at 255), in the same channel order (``matrix``: their
    :func:`gain_matrix`, when known)."""
    if matrix is None:
        matrix = gain_matrix(image.shape[2], encoding, gains)
    return cv2.transform(image, matrix)


def noise_rows(height: int) -> slice:
    """The rows :func:`noise_sigma` looks at in an image ``height`` rows high."""
    step = max(1, height // NOISE_ROWS)
    return slice(step // 2, None, step)


def noise_sigma(image: np.ndarray, rows_only: bool = False) -> float:
    """The sensor noise [grey levels] of the green channel, from the median absolute second
    difference along :data:`NOISE_ROWS` rows (``sqrt(6)`` times sigma for white noise).

    ``rows_only``: ``image`` holds just those rows (``image[noise_rows(height)]``), e.g. after a
    correction applied to them alone.
    """
    picked = image if rows_only else image[noise_rows(image.shape[0])]
    rows = picked[:, :, 1].astype(np.int16)
    d = np.abs(rows[:, :-2] - 2 * rows[:, 1:-1] + rows[:, 2:]).ravel()
    if d.size == 0:
        return 0.0
    mid = d.size // 2
    return float(np.partition(d, mid)[mid]) / (0.6745 * math.sqrt(6.0))


def denoise(image: np.ndarray) -> np.ndarray:
    """A 3 x 3 box filter (white noise down to a third)."""
    return cv2.blur(image, (3, 3))
