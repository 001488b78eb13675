"""Looking for the ball: the OP3's head scans (pan and tilt) while the ball is not in view.

With the walking head (``gait.head_tilt`` -0.5 rad, the camera ~0.45 rad down) the image's top
edge is about 4 degrees below the horizon: a ball farther than ~4 m lies above the image, and one
more than ~35 degrees aside is beside it. A robot that has lost the ball therefore moves its head
through a fixed pattern of *fixations* (RoboCup teams do the same): rows of tilt, the first raised
(``tilts[0]``, the camera ~0.1 rad down: from ~0.8 m out to beyond the field) and the next at the
walking tilt (the near field), each swept across ``pan_limit`` in steps of ``pan_step`` (less than
the camera's ~70 degree horizontal field of view, so neighbouring views overlap), right to left
and back on the next row. At each fixation the head dwells ``dwell_s`` (the servos settle and the
camera takes sharp frames: a panning head blurs them). The scan starts once the ball has not been
seen for ``lost_s``; when the ball is seen the head holds the fixation that sees it, and after
the ball is lost again for ``lost_s`` the scan goes on from there.

The angles stay within the OP3's head joint limits (ROBOTIS OP3: neck pan -135..+135 degrees,
head tilt -90..+135 degrees; :data:`OP3_PAN_LIMIT`, :data:`OP3_TILT_RANGE`) and within
``gait.max_head_pan`` (1.2 rad: beyond it the torso should turn instead).

Whether the ball is *in view* is the caller's: the perception of the robot (the test of this
module runs the perception pipeline on the head camera's frames), or in the simulation
:func:`ball_in_view`, the ball's projection into the head camera's image. The humanoid world's
attacker scans this way once its head camera exists (``qcbrl system``: the sim bridge makes it;
:meth:`qcbrl_sim.humanoid_players.HumanoidPlayerBuilder.hfo_skills`); a world without a camera
(the HFO experiments) keeps the walking head. Pure: no MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The OP3's neck pan limit (rad; +-135 degrees) and head tilt range (rad; negative looks down
#: in this model: -135..+90 degrees).
OP3_PAN_LIMIT = math.radians(135.0)
OP3_TILT_RANGE = (math.radians(-135.0), math.radians(90.0))


@dataclass(frozen=True)
class HeadScanParams:
    """The scan pattern (rad, s).

    Attributes:
        tilts: head tilt of each row of fixations, first row first (negative looks down).
        pan_limit: the pattern pans from ``-pan_limit`` to ``+pan_limit``.
        pan_step: pan between neighbouring fixations of a row.
        dwell_s: time at each fixation.
        lost_s: the scan starts (or goes on) once the ball has not been seen this long.
    """

    tilts: tuple[float, ...] = (-0.15, -0.5)
    pan_limit: float = 1.2
    pan_step: float = 0.6
    dwell_s: float = 0.5
    lost_s: float = 0.5

    def __post_init__(self) -> None:
        lo, hi = OP3_TILT_RANGE
        if not self.tilts or not all(lo <= t <= hi for t in self.tilts):
            raise ValueError(
                f"head scan tilts {self.tilts} must be within the OP3's head tilt range "
                f"[{lo:.3f}, {hi:.3f}] rad"
            )
        if not 0.0 <= self.pan_limit <= OP3_PAN_LIMIT:
            raise ValueError(
                f"head scan pan_limit {self.pan_limit} must be within the OP3's neck pan limit "
                f"[0, {OP3_PAN_LIMIT:.3f}] rad"
            )
        if self.pan_step <= 0.0 or self.dwell_s <= 0.0 or self.lost_s < 0.0:
            raise ValueError("head scan pan_step and dwell_s must be positive, lost_s >= 0")

    def fixations(self) -> list[tuple[float, float]]:
        """The (pan, tilt) of every fixation, in scan order (one period of the pattern).

        >>> [(round(p, 1), t) for p, t in HeadScanParams(tilts=(-0.2, -0.5)).fixations()]
        ... # doctest: +NORMALIZE_WHITESPACE
        [(-1.2, -0.2), (-0.6, -0.2), (0.0, -0.2), (0.6, -0.2), (1.2, -0.2),
         (1.2, -0.5), (0.6, -0.5), (0.0, -0.5), (-0.6, -0.5), (-1.2, -0.5)]
        """
        count = max(1, math.ceil(2.0 * self.pan_limit / self.pan_step - 1e-9)) + 1
        pans = [-self.pan_limit + 2.0 * self.pan_limit * i / (count - 1) for i in range(count)]
        if self.pan_limit == 0.0:
            pans = [0.0]
        out: list[tuple[float, float]] = []
        for row, tilt in enumerate(self.tilts):
            out.extend((p, tilt) for p in (pans if row % 2 == 0 else pans[::-1]))
        return out


class HeadScan:
    """The head's target while looking for the ball.

    Call :meth:`update` once per behaviour period with whether the ball is in view now; it
    returns the (pan, tilt) to point the head at, or ``None`` for the walking head (the ball is
    in view and no scan has moved the head).

    >>> scan = HeadScan(HeadScanParams(tilts=(-0.2,), pan_limit=0.6, dwell_s=0.2, lost_s=0.2))
    >>> [scan.update(0.1, False) for _ in range(2)]  # lost for 0.2 s: no scan yet
    [None, (-0.6, -0.2)]
    >>> [scan.update(0.1, False) for _ in range(2)]  # 0.2 s at each fixation
    [(-0.6, -0.2), (0.0, -0.2)]
    >>> [scan.update(0.1, True) for _ in range(3)]  # seen: hold the head where it sees the ball
    [(0.0, -0.2), (0.0, -0.2), (0.0, -0.2)]
    """

    def __init__(self, params: HeadScanParams | None = None) -> None:
        self.params = params or HeadScanParams()
        self._fixations = self.params.fixations()
        self.reset()

    def reset(self) -> None:
        """Forget the scan: the walking head, the ball taken as seen (episode start)."""
        self.index = 0
        self.at = 0.0  # time at the current fixation
        self.unseen = 0.0  # time since the ball was last in view
        self.target: tuple[float, float] | None = None
        self.scans = 0  # fixations moved to since the reset

    @property
    def scanning(self) -> bool:
        """True while the head is away from the walking pose for the scan."""
        return self.target is not None

    def update(self, dt: float, ball_seen: bool) -> tuple[float, float] | None:
        """One period of ``dt`` s: the head target (``None``: the walking head)."""
        if ball_seen:
            self.unseen = 0.0
            return self.target  # hold where it sees the ball (or keep the walking head)
        self.unseen += dt
        if self.unseen + 1e-9 < self.params.lost_s:
            return self.target
        if self.target is None:
            self.target, self.at, self.scans = self._fixations[self.index], 0.0, self.scans + 1
            return self.target
        self.at += dt
        if self.at + 1e-9 >= self.params.dwell_s:
            self.index = (self.index + 1) % len(self._fixations)
            self.target, self.at, self.scans = self._fixations[self.index], 0.0, self.scans + 1
        return self.target


def ball_in_view(
    rotation: np.ndarray,
    position: np.ndarray,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    width: int,
    height: int,
    ball: np.ndarray,
    radius: float,
    max_distance: float = math.inf,
) -> bool:
    """True when the ball's centre projects into the image (at least a radius inside it), in
    front of the camera and at most ``max_distance`` from it: what a camera whose optical frame
    has ``rotation`` and ``position`` (one frame for both, e.g. the robot's base frame, as in
    ``attacker_camera.CameraPose``) sees of a ball at ``ball`` (the same frame).

    >>> ball_in_view(np.eye(3), np.zeros(3), 300.0, 300.0, 212.0, 120.0, 426, 240,
    ...              np.array([0.0, 0.0, 2.0]), 0.07)
    True
    >>> ball_in_view(np.eye(3), np.zeros(3), 300.0, 300.0, 212.0, 120.0, 426, 240,
    ...              np.array([0.0, -1.0, 2.0]), 0.07)  # above the image
    False
    """
    p = np.asarray(rotation, dtype=float).T @ (np.asarray(ball, float) - np.asarray(position))
    z = float(p[2])
    if z <= radius or float(np.linalg.norm(p)) > max_distance:
        return False
    u, v = fx * float(p[0]) / z + cx, fy * float(p[1]) / z + cy
    r = fx * radius / z
    return r - 0.5 <= u <= width - 0.5 - r and r - 0.5 <= v <= height - 0.5 - r
