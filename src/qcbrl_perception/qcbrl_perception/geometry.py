"""Monocular geometry: pinhole camera, bearings and ground-plane distances.

Frames: the optical frame of the image (x right, y down, z forward; pixel centres at integer
coordinates, as in ``sensor_msgs/CameraInfo``) and the robot frame (REP-103: x forward, y left,
z up; origin on the ground below the robot). The camera is an *elevated observer* (EOPRA, paper
section 2.3): it sits ``height`` metres above the ground, pitched down by ``pitch``, so a pixel
known to lie on the ground fixes a distance by intersecting its ray with the ground plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class CameraModelError(ValueError):
    """Camera intrinsics or mounting that cannot be used (the message says why)."""


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics of an undistorted pinhole camera (from ``CameraInfo.k``)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @classmethod
    def from_k(cls, k: object, width: int, height: int) -> PinholeCamera:
        """Build from the row-major 3x3 matrix ``K`` of a CameraInfo.

        Raises:
            CameraModelError: K missing, not 9 finite numbers, non-positive focal lengths,
                or a zero image size.
        """
        values = np.asarray(list(k) if k is not None else [], dtype=np.float64).ravel()
        if values.size != 9:
            raise CameraModelError(f"camera matrix K has {values.size} values, expected 9")
        if not np.all(np.isfinite(values)):
            raise CameraModelError("camera matrix K contains NaN or infinite values")
        fx, fy, cx, cy = values[0], values[4], values[2], values[5]
        if fx <= 0 or fy <= 0:
            raise CameraModelError(
                f"camera matrix K has non-positive focal length (fx={fx}, fy={fy})"
            )
        if int(width) <= 0 or int(height) <= 0:
            raise CameraModelError(f"camera info has zero image size ({width}x{height})")
        return cls(float(fx), float(fy), float(cx), float(cy), int(width), int(height))

    @classmethod
    def from_fovy(cls, fovy_deg: float, width: int, height: int) -> PinholeCamera:
        """Camera with square pixels, vertical field of view ``fovy_deg``, centred principal point.

        >>> cam = PinholeCamera.from_fovy(90.0, 4, 2)
        >>> round(cam.fy, 6), cam.cx, cam.cy
        (1.0, 1.5, 0.5)
        """
        f = (height / 2.0) / math.tan(math.radians(fovy_deg) / 2.0)
        return cls(f, f, (width - 1) / 2.0, (height - 1) / 2.0, int(width), int(height))

    def k(self) -> list[float]:
        """The row-major 3x3 camera matrix."""
        return [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0]


@dataclass(frozen=True)
class CameraMount:
    """Where the camera sits on the robot.

    Attributes:
        height: optical centre above the ground [m].
        pitch: downward tilt of the optical axis [rad] (0 = horizontal, positive looks down).
        yaw: pan of the optical axis [rad], counter-clockwise from the robot's front.
        offset_x: optical centre ahead of the robot origin [m].
        roll: rotation about the optical axis [rad] (positive: the image's right side goes down).
        offset_y: optical centre left of the robot origin [m].
    """

    height: float
    pitch: float
    yaw: float = 0.0
    offset_x: float = 0.0
    roll: float = 0.0
    offset_y: float = 0.0

    def __post_init__(self) -> None:
        values = (self.height, self.pitch, self.yaw, self.offset_x, self.roll, self.offset_y)
        if not all(math.isfinite(v) for v in values):
            raise CameraModelError(f"camera mount has non-finite values {values}")
        if self.height <= 0:
            raise CameraModelError(f"camera height must be positive, got {self.height}")

    def rotation(self) -> np.ndarray:
        """Rotation taking optical-frame vectors to robot-frame vectors (3x3)."""
        # optical (x right, y down, z forward) -> camera body (x forward, y left, z up)
        body = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        pitch = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        if self.roll == 0.0:
            return yaw @ pitch @ body
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        roll = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
        return yaw @ pitch @ roll @ body

    @classmethod
    def from_pose(cls, rotation: np.ndarray, position: np.ndarray) -> CameraMount:
        """The mount of a camera whose optical frame has ``rotation`` and ``position`` in the
        robot frame (a TF ``base_footprint -> camera_optical_frame``, e.g. from the IMU and the
        joint encoders through the robot's kinematic model).

        Raises:
            CameraModelError: not a rotation matrix, non-finite values, camera not above ground.

        >>> m = CameraMount(0.43, 0.45, yaw=0.1, offset_x=0.03, roll=-0.05, offset_y=0.01)
        >>> back = CameraMount.from_pose(m.rotation(), np.array([0.03, 0.01, 0.43]))
        >>> [round(v, 9) for v in (back.pitch, back.yaw, back.roll, back.offset_y)]
        [0.45, 0.1, -0.05, 0.01]
        """
        r = np.asarray(rotation, dtype=np.float64)
        p = np.asarray(position, dtype=np.float64).ravel()
        if r.shape != (3, 3) or p.shape != (3,):
            raise CameraModelError(
                f"camera pose needs a 3x3 rotation and a 3-vector, got {r.shape} and {p.shape}"
            )
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(p))):
            raise CameraModelError("camera pose contains NaN or infinite values")
        if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise CameraModelError("camera pose rotation is not a rotation matrix")
        body = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        m = r @ body.T  # camera body (x forward, y left, z up) -> robot: Rz(yaw) Ry(pitch) Rx(roll)
        pitch = math.asin(max(-1.0, min(1.0, -m[2, 0])))
        return cls(
            height=float(p[2]),
            pitch=pitch,
            yaw=math.atan2(m[1, 0], m[0, 0]),
            offset_x=float(p[0]),
            roll=math.atan2(m[2, 1], m[2, 2]),
            offset_y=float(p[1]),
        )


@dataclass(frozen=True)
class View:
    """A camera together with its mounting: turns pixels into robot-frame rays."""

    camera: PinholeCamera
    mount: CameraMount

    def __post_init__(self) -> None:
        rot = self.mount.rotation()
        origin = np.array([self.mount.offset_x, self.mount.offset_y, self.mount.height])
        origin.setflags(write=False)
        object.__setattr__(self, "_rot", rot)
        # the same numbers as plain floats: the per-pixel methods below are called a few
        # hundred times per frame, and scalar arithmetic beats numpy's per-call overhead there
        object.__setattr__(self, "_r", tuple(float(x) for x in rot.ravel()))
        object.__setattr__(self, "_origin", origin)
        object.__setattr__(self, "_o", (float(origin[0]), float(origin[1]), float(origin[2])))

    @property
    def optical_axis(self) -> np.ndarray:
        """The unit direction (robot frame) the camera looks along."""
        return self._rot[:, 2]

    @property
    def origin(self) -> np.ndarray:
        """The optical centre in the robot frame (read-only)."""
        return self._origin

    def _ray(self, u: float, v: float) -> tuple[float, float, float]:
        c = self.camera
        x = (u - c.cx) / c.fx
        y = (v - c.cy) / c.fy
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = self._r
        dx, dy, dz = r0 * x + r1 * y + r2, r3 * x + r4 * y + r5, r6 * x + r7 * y + r8
        n = math.sqrt(dx * dx + dy * dy + dz * dz)
        return dx / n, dy / n, dz / n

    def ray(self, u: float, v: float) -> np.ndarray:
        """Unit direction (robot frame) of the ray through pixel ``(u, v)``."""
        return np.array(self._ray(u, v))

    def rays(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unit directions (robot frame), one row per pixel ``(u[i], v[i])``."""
        c = self.camera
        pts = np.empty((len(u), 3))
        pts[:, 0] = (np.asarray(u, dtype=np.float64) - c.cx) / c.fx
        pts[:, 1] = (np.asarray(v, dtype=np.float64) - c.cy) / c.fy
        pts[:, 2] = 1.0
        d = pts @ self._rot.T
        d /= np.sqrt(np.einsum("ij,ij->i", d, d))[:, None]
        return d

    def _pixel(self, x: float, y: float, z: float) -> tuple[float, float] | None:
        ox, oy, oz = self._o
        x, y, z = x - ox, y - oy, z - oz
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = self._r
        pz = r2 * x + r5 * y + r8 * z
        if pz <= 1e-9:
            return None
        c = self.camera
        return (
            c.fx * (r0 * x + r3 * y + r6 * z) / pz + c.cx,
            c.fy * (r1 * x + r4 * y + r7 * z) / pz + c.cy,
        )

    def pixel(self, point: np.ndarray) -> tuple[float, float] | None:
        """The pixel ``(u, v)`` of a robot-frame point (``None`` behind the camera)."""
        return self._pixel(float(point[0]), float(point[1]), float(point[2]))

    def vertical_direction(self, u: float, v: float) -> np.ndarray | None:
        """Unit image direction ``(du, dv)`` in which a vertical line standing on the ground
        at pixel ``(u, v)`` rises (camera pitch and roll lean the verticals in the image).

        Returns:
            ``None`` when the pixel does not see the ground.
        """
        foot = self._ground(u, v, 0.0)
        if foot is None:
            return None
        top = self._pixel(foot[0], foot[1], foot[2] + 0.25)
        if top is None:
            return None
        du, dv = top[0] - u, top[1] - v
        n = math.hypot(du, dv)
        return np.array((du / n, dv / n)) if n > 1e-9 else None

    def bearing(self, u: float, v: float) -> float:
        """Bearing [rad] of the vertical plane containing the ray of ``(u, v)`` (CCW positive).

        With the camera pitched, the bearing of an image column depends a little on the row;
        this uses both.
        """
        d = self._ray(u, v)
        return math.atan2(d[1], d[0])

    def _ground(self, u: float, v: float, plane_z: float) -> tuple[float, float, float] | None:
        dx, dy, dz = self._ray(u, v)
        ox, oy, oz = self._o
        if dz >= -1e-9 or plane_z >= oz:
            return None
        t = (plane_z - oz) / dz
        return ox + t * dx, oy + t * dy, oz + t * dz

    def ground_point(self, u: float, v: float, plane_z: float = 0.0) -> np.ndarray | None:
        """Where the ray of ``(u, v)`` meets the horizontal plane ``z = plane_z`` (robot frame).

        Returns:
            The 3D point, or ``None`` when the ray does not go down to the plane (at or above
            the horizon).
        """
        p = self._ground(u, v, plane_z)
        return None if p is None else np.array(p)

    def sphere_from_bottom_edge(self, u: float, v: float, radius: float) -> np.ndarray | None:
        """Centre of a sphere resting on the ground whose lowest image edge passes ``(u, v)``.

        The ray of the silhouette's lowest point is tangent to the sphere; in the vertical plane
        of the ray, with depression angle ``g`` and camera height ``h``, the centre lies at
        ``t = (h - r + r cos g) / sin g`` along the ray plus ``r`` perpendicular to it.

        Returns:
            The centre (robot frame), or ``None`` for a ray at or above the horizon.
        """
        d = self.ray(u, v)
        horizontal = math.hypot(d[0], d[1])
        g = math.atan2(-d[2], horizontal)
        h = self.mount.height
        if g <= 1e-6 or radius >= h:
            return None
        t = (h - radius + radius * math.cos(g)) / math.sin(g)
        planar = t * math.cos(g) + radius * math.sin(g)
        phi = math.atan2(d[1], d[0])
        o = self.origin
        return np.array([o[0] + planar * math.cos(phi), o[1] + planar * math.sin(phi), radius])

    def sphere_from_top_edge(self, u: float, v: float, radius: float) -> np.ndarray | None:
        """Centre of a sphere resting on the ground whose highest image edge passes ``(u, v)``.

        The mirror image of :meth:`sphere_from_bottom_edge` (for a ball whose lower edge is
        hidden): ``t = (h - r - r cos g) / sin g`` along the ray, ``r`` below it.

        Returns:
            The centre (robot frame), or ``None`` when the ray does not pass below the camera
            far enough to touch a sphere on the ground.
        """
        d = self.ray(u, v)
        g = math.atan2(-d[2], math.hypot(d[0], d[1]))
        h = self.mount.height
        if g <= 1e-6 or 2 * radius >= h:
            return None
        t = (h - radius - radius * math.cos(g)) / math.sin(g)
        planar = t * math.cos(g) - radius * math.sin(g)
        if planar <= 0:
            return None
        phi = math.atan2(d[1], d[0])
        o = self.origin
        return np.array([o[0] + planar * math.cos(phi), o[1] + planar * math.sin(phi), radius])

    def angle_between_columns(self, u0: float, u1: float, v: float) -> float:
        """Angle [rad] subtended between the rays of ``(u0, v)`` and ``(u1, v)``."""
        a, b = self.ray(u0, v), self.ray(u1, v)
        return math.acos(max(-1.0, min(1.0, float(a @ b))))


def planar_distance(point: np.ndarray) -> float:
    """Distance on the ground from the robot origin to ``point``."""
    return math.hypot(float(point[0]), float(point[1]))


def planar_bearing(point: np.ndarray) -> float:
    """Bearing [rad] of ``point`` from the robot origin, counter-clockwise from the front."""
    return math.atan2(float(point[1]), float(point[0]))


def distance_from_angular_size(size: float, angle: float, height_delta: float) -> float | None:
    """Planar distance of an object of known ``size`` subtending ``angle`` (the size cross-check).

    Args:
        size: the object's true extent across the line of sight [m] (e.g. a ball's diameter).
        angle: the angle it subtends [rad].
        height_delta: camera height minus the height of the object's centre [m].

    Returns:
        The planar distance, or ``None`` if the angle is not positive or the slant range is
        below ``height_delta``.

    >>> round(distance_from_angular_size(0.2, 2 * math.asin(0.1 / 5.0), 3.0), 6)
    4.0
    """
    if angle <= 0:
        return None
    slant = (size / 2.0) / math.sin(angle / 2.0)
    if slant <= abs(height_delta):
        return None
    return math.sqrt(slant * slant - height_delta * height_delta)


@dataclass(frozen=True)
class SphereSilhouette:
    """A sphere's silhouette fitted to rays of its edge: the cone around ``axis``.

    Attributes:
        axis: unit direction (robot frame) from the camera to the sphere's centre.
        half_angle: the cone's half angle [rad] (the sphere's angular radius).
        rms: root mean square angular distance of the rays from the cone [rad].
        inliers: which of the rays were kept (the fit drops rays far off the cone).
        coverage: the share of the silhouette's circumference the kept rays span (the largest
            gap between neighbouring rays, around the axis, left out).
    """

    axis: np.ndarray
    half_angle: float
    rms: float
    inliers: np.ndarray
    coverage: float

    def slant_distance(self, radius: float) -> float:
        """Distance from the camera to the centre of a sphere of ``radius`` seen this size."""
        return radius / math.sin(max(self.half_angle, 1e-9))


def _cone(rays: np.ndarray) -> tuple[np.ndarray, float]:
    """The plane ``x . n = k`` nearest (least squares) to the ray tips: axis ``n``, ``k``."""
    mean = rays.sum(axis=0) / len(rays)
    centred = rays - mean
    _, vectors = np.linalg.eigh(centred.T @ centred)
    n = vectors[:, 0]  # the direction of least spread: the plane's normal
    if n @ mean < 0:
        n = -n
    return n, float(mean @ n)


def fit_sphere_silhouette(
    rays: np.ndarray, keep: float, rounds: int = 2
) -> SphereSilhouette | None:
    """Fit the cone of a sphere's silhouette to unit ``rays`` through its visible edge.

    The rays of a sphere's outline make one angle with the ray to its centre: their tips lie on
    a plane (a small circle of the unit sphere), so a plane fit gives the axis and the angle,
    exactly for any perspective (the image of a sphere off the image centre is an ellipse, not
    a circle). ``rounds`` times, rays farther than ``keep`` [rad] (or three times the median
    distance, if larger) from the cone are dropped and the fit is repeated, so an edge piece
    that is not the sphere's (an object it touches) does not bend the fit.

    Returns:
        The fit, or ``None`` for fewer than five rays or a degenerate fit.

    >>> t = np.linspace(0.0, 2.0, 40)  # 115 degrees of a 0.1 rad circle around +z
    >>> r = np.stack([0.1 * np.cos(t), 0.1 * np.sin(t), np.ones_like(t)], 1)
    >>> fit = fit_sphere_silhouette(r / np.linalg.norm(r, axis=1, keepdims=True), 0.01)
    >>> [abs(round(float(x), 4)) for x in fit.axis], round(fit.half_angle, 4)
    ([0.0, 0.0, 1.0], 0.0997)
    >>> round(fit.coverage, 2)
    0.32
    """
    inliers: np.ndarray | None = None  # None: all of them (the first round)
    kept = rays
    for _ in range(rounds + 1):
        count = len(kept)
        if count < 5:
            return None
        n, k = _cone(kept)
        if not 0.0 < k < 1.0:
            return None
        angle = math.acos(k)
        # angular distance from the cone, to first order (d acos(x) = dx / sin)
        off = np.abs(rays @ n - k) * (1.0 / math.sin(angle))
        mid = np.partition(off if inliers is None else off[inliers], count // 2)[count // 2]
        new = off <= max(keep, 3.0 * float(mid))
        if new.all() if inliers is None else (new == inliers).all():
            break
        inliers = new
        kept = rays[inliers]
    if len(kept) < 5:
        return None
    if inliers is None:
        inliers = np.ones(len(rays), bool)
        rest = off
    else:
        rest = off[inliers]
    rms = math.sqrt(float(rest @ rest) / len(rest))
    # two unit vectors across the axis (n x z, or n x x when the axis is near z)
    if abs(n[2]) < 0.9:
        e1 = np.array([n[1], -n[0], 0.0])
    else:
        e1 = np.array([0.0, n[2], -n[1]])
    e1 /= math.sqrt(float(e1 @ e1))
    e2 = np.array(
        [n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2], n[0] * e1[1] - n[1] * e1[0]]
    )
    phi = np.sort(np.arctan2(kept @ e2, kept @ e1))
    wrap = float(phi[0]) + 2 * math.pi - float(phi[-1])
    gap = max(float(np.diff(phi).max()), wrap)
    coverage = 1.0 - gap / (2 * math.pi)
    return SphereSilhouette(n, angle, rms, inliers, coverage)
