"""Frames of the real humanoid world seen by the attacker OP3's head camera, with ground truth.

The world is the sim bridge's own (:class:`qcbrl_sim.world.SoccerWorld`, fidelity
``humanoid``, ``visual=True``: field lines, goals, light, OP3 robots tinted in the role colours)
and the camera its own (:func:`qcbrl_sim.attacker_camera.make_attacker_camera`: the OP3
head camera ``attacker_egocentric``, at the system's 426 x 240 by default, fast visual
settings). A
:class:`HumanoidLayout` is put in with ``SoccerWorld.reset``; the robots then stand (or the
attacker walks) under their own controllers for a moment, so head tilt, torso lean and gait
phase are the ones the robots really have. The ground truth is read from MjData afterwards:
ball, posts and robots in the attacker's robot frame (its torso's ground point and heading, the
frame of ``Op3Player.ball_in_robot_frame``), each object's visible pixels from a segmentation
render, and the head camera's true pose (:attr:`HumanoidFrame.mount`). A layout may recolour
one part of the defender in the ball's colour (:attr:`HumanoidLayout.distractor`): a real object
of the scene that is not the ball, for the benchmark's ``distractor`` condition.

Pure (no rclpy); nothing of the sim bridge is changed except the state of this scene's own world.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from qcbrl_perception.geometry import CameraMount, PinholeCamera  # noqa: E402
from qcbrl_tools.perception.synthetic_scene import (  # noqa: E402
    PARTIAL_SHARE,
    Truth,
    point_ahead_on_field,
    touches_border,
)

ATTACKER = "attacker"
#: The system's head-camera image (``camera_width`` x ``camera_height`` of
#: qcbrl_sim_bridge/data/sim_bridge.yaml: the OP3's Logitech C920 at 16:9).
SYSTEM_WIDTH, SYSTEM_HEIGHT = 426, 240
#: The robot that carries a distractor, and its parts that a layout may recolour in the ball's
#: colour (bodies of the OP3 model): the foot and the lower leg on or near the ground, the thigh,
#: forearm and torso above it. Not the head: it is above the head camera's view (the camera is
#: 0.43 m high and looks down, the head is at 0.45 m).
DISTRACTOR_HOST = "defender1"
DISTRACTOR_PARTS = {
    "foot": ("l_ank_roll_link",),
    "lower_leg": ("l_knee_link", "l_ank_pitch_link"),
    "thigh": ("l_hip_pitch_link",),
    "forearm": ("l_el_link",),
    "torso": ("body_link",),
}
#: Player name -> role name (the sim bridge's 1v2 scenario).
OPPONENTS = {"goalkeeper": "goalkeeper", "defender1": "defender"}
GOAL_X = 4.5
#: Where unused robots and an absent ball are parked (behind the own goal line; they stay in
#: the ground truth, since a frame looking back may see them).
PARKED = {"goalkeeper": (-5.2, -3.6, 0.0), "defender1": (-5.2, 3.6, 0.0)}
PARKED_BALL = (-5.2, 0.0)
#: Seconds the robots stand after a reset before anything else (head tilt and knees settle).
SETTLE_S = 0.4
#: Optical frame (x right, y down, z forward) -> MuJoCo camera frame (x right, y up, z back).
_OPTICAL_TO_MJ = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class HumanoidLayout:
    """A scene in the field frame (x to the attacked goal, y left; m, rad).

    Attributes:
        attacker: attacker torso (x, y, yaw) at the reset.
        ball: ball (x, y), or ``None`` (parked behind the own goal).
        robots: player name (``goalkeeper``, ``defender1``) -> (x, y, yaw); absent ones parked.
        walk: the attacker's velocity command (vx, vy, wz) after settling, or ``None`` to stand.
        walk_s: how long it walks [s] (the gait phase of the frame).
        distractor: a key of :data:`DISTRACTOR_PARTS`: that part of the defender is drawn in
            the ball's colour; ``None``: no distractor.
    """

    attacker: tuple[float, float, float]
    ball: tuple[float, float] | None = None
    robots: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    walk: tuple[float, float, float] | None = None
    walk_s: float = 0.0
    distractor: str | None = None


@dataclass(frozen=True)
class HumanoidFrame:
    """A rendered frame: rgb8 image, intrinsics, the head camera's true mount, ground truth.

    ``mount`` is the head camera's true pose in the attacker's robot frame (height, pitch,
    yaw, roll, offsets); ``fallen``: the attacker lies on the ground (its view is no use).
    """

    image: np.ndarray
    camera: PinholeCamera
    mount: CameraMount
    truth: tuple[Truth, ...]
    layout: HumanoidLayout
    walking: bool
    fallen: bool


class HumanoidSoccerScene:
    """The sim bridge's humanoid world (attacker, goalkeeper, defender) and the attacker's camera.

    Building it compiles three OP3s (a few seconds); :meth:`render` then costs the settling
    simulation (about 0.1 s) plus two renders.

    Args:
        width, height: the head camera's image size (default: the system's, 426 x 240).
    """

    def __init__(self, width: int = SYSTEM_WIDTH, height: int = SYSTEM_HEIGHT) -> None:
        from qcbrl_sim.attacker_camera import make_attacker_camera
        from qcbrl_sim.camera import CameraSettings, scene_option
        from qcbrl_sim.scenarios import get_scenario
        from qcbrl_sim.world import SoccerWorld

        self.world = SoccerWorld(get_scenario("1v2").players(), fidelity="humanoid", visual=True)
        m = self.world.model
        settings = CameraSettings(width=width, height=height)
        self._camera = make_attacker_camera(self.world, settings)
        k = self._camera.intrinsics
        self.camera = PinholeCamera(k.fx, k.fy, k.cx, k.cy, k.width, k.height)
        self._cam = int(m.camera(f"{ATTACKER}_egocentric").id)
        self._segmenter = mujoco.Renderer(m, settings.height, settings.width)
        self._segmenter.enable_segmentation_rendering()
        self._seg_option = scene_option(hulls_only=settings.hulls_only)
        self._ball_geom = int(m.geom("ball").id)
        self._post_geom = {
            side: int(m.geom(f"goal_attacked_post_{side}").id) for side in ("left", "right")
        }
        self._post_radius = float(m.geom_size[self._post_geom["left"]][0])
        self._ball_radius = float(m.geom_size[self._ball_geom][0])
        roots = m.body_rootid[m.geom_bodyid]
        self._robot_geoms = {
            name: np.flatnonzero(roots == m.body(f"{name}_body_link").id) for name in OPPONENTS
        }
        players = [m.body(f"{p.name}_body_link").id for p in self.world.players]
        self._foreign = np.concatenate(
            [[self._ball_geom], np.flatnonzero(np.isin(roots, players))]
        ).astype(int)
        names = [m.geom(i).name for i in range(m.ngeom)]
        self._nets = np.array([i for i, n in enumerate(names) if "_net_" in n], dtype=int)
        self._net_alpha = m.geom_rgba[self._nets, 3].copy()
        self.attacker = self.world.by_name[ATTACKER]
        body_names = [m.body(int(b)).name for b in m.geom_bodyid]
        self._distractor_geoms = {
            part: np.array(
                [
                    g
                    for g, b in enumerate(body_names)
                    if b in {f"{DISTRACTOR_HOST}_{n}" for n in bodies}
                ],
                dtype=int,
            )
            for part, bodies in DISTRACTOR_PARTS.items()
        }
        self._ball_rgba = m.geom_rgba[self._ball_geom].copy()

    def close(self) -> None:
        """Free the renderers' GL contexts."""
        self._camera.close()
        self._segmenter.close()

    def __enter__(self) -> HumanoidSoccerScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _simulate(self, layout: HumanoidLayout) -> None:
        w = self.world
        poses = {ATTACKER: layout.attacker}
        for name in OPPONENTS:
            poses[name] = layout.robots.get(name, PARKED[name])
        w.reset(layout.ball if layout.ball is not None else PARKED_BALL, poses)
        for p in w.players:
            p.command(0.0, 0.0, 0.0)
        nominal = float(w.params.physics.timestep)
        w.step(max(1, round(SETTLE_S / nominal)))
        if layout.walk is not None and layout.walk_s > 0:
            self.attacker.command(*layout.walk)
            w.step(max(1, round(layout.walk_s / nominal)))

    def true_mount(self) -> CameraMount:
        """The head camera's pose in the attacker's robot frame, from MjData."""
        d = self.world.data
        x, y, yaw = self.attacker.pose()
        c, s = math.cos(yaw), math.sin(yaw)
        heading = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # robot -> field
        rot = heading.T @ d.cam_xmat[self._cam].reshape(3, 3) @ _OPTICAL_TO_MJ
        pos = heading.T @ (d.cam_xpos[self._cam] - np.array([x, y, 0.0]))
        return CameraMount.from_pose(rot, pos)

    def render(self, layout: HumanoidLayout) -> HumanoidFrame:
        """Put ``layout`` in, let the robots move, render the head camera and read the truth."""
        self._simulate(layout)
        d = self.world.data
        m = self.world.model
        if layout.distractor is not None:
            geoms = self._distractor_geoms[layout.distractor]
            painted = m.geom_rgba[geoms].copy()
            m.geom_rgba[geoms] = self._ball_rgba
            image = self._camera.render().copy()
            m.geom_rgba[geoms] = painted
        else:
            image = self._camera.render().copy()
        # the see-through nets hide nothing: leave them out of the segmentation (alpha 0)
        m.geom_rgba[self._nets, 3] = 0.0
        self._segmenter.update_scene(d, camera=self._cam, scene_option=self._seg_option)
        m.geom_rgba[self._nets, 3] = self._net_alpha
        seg = self._segmenter.render()
        ids = np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
        mount = self.true_mount()
        ax, ay, ayaw = self.attacker.pose()
        c, s = math.cos(ayaw), math.sin(ayaw)

        def to_robot(x: float, y: float) -> tuple[float, float]:
            dx, dy = x - ax, y - ay
            return c * dx + s * dy, -s * dx + c * dy

        truth = []  # parked objects too: they are in the world and may be in view
        bx, by, bz = self.world.ball_position()
        x, y = to_robot(bx, by)
        mask = ids == self._ball_geom
        full, partial = self._ball_view(mask, np.array([bx, by, bz]))
        truth.append(
            Truth("ball", "ball", x, y, int(mask.sum()), full, self._ball_radius, partial=partial)
        )
        for side, gid in self._post_geom.items():
            px, py, _ = d.geom_xpos[gid]
            x, y = to_robot(float(px), float(py))
            mask = ids == gid
            full = self._post_full(mask, np.array([px, py]), np.array([ax, ay]))
            name = f"post_{side}"
            clear = _foot_clear(mask, ids, self._foreign) if full else True
            truth.append(
                Truth(name, "goalpost", x, y, int(mask.sum()), full, self._post_radius, clear)
            )
        for name, role in OPPONENTS.items():
            rx, ry, _ = self.world.by_name[name].pose()
            x, y = to_robot(rx, ry)
            mask = np.isin(ids, self._robot_geoms[name])
            truth.append(
                Truth(role, "robot", x, y, int(mask.sum()), not touches_border(mask), 0.13)
            )
        if layout.distractor is not None:
            geoms = self._distractor_geoms[layout.distractor]
            px, py, _ = d.geom_xpos[geoms].mean(axis=0)
            x, y = to_robot(float(px), float(py))
            mask = np.isin(ids, geoms)
            truth.append(Truth("distractor", "distractor", x, y, int(mask.sum()), False, 0.0))
        return HumanoidFrame(
            image=image,
            camera=self.camera,
            mount=mount,
            truth=tuple(truth),
            layout=layout,
            walking=layout.walk is not None and layout.walk_s > 0,
            fallen=bool(self.attacker.fallen),
        )

    def _pixel(self, point: np.ndarray) -> tuple[float, float] | None:
        """Pixel of a field-frame point in the head camera (``None`` behind it)."""
        d = self.world.data
        rot = d.cam_xmat[self._cam].reshape(3, 3)
        p = rot.T @ (point - d.cam_xpos[self._cam])
        if p[2] >= -1e-6:  # MuJoCo cameras look along -z
            return None
        cam = self.camera
        return cam.cx + cam.fx * p[0] / -p[2], cam.cy - cam.fy * p[1] / -p[2]

    def _ball_view(self, mask: np.ndarray, centre: np.ndarray) -> tuple[bool, str]:
        """Whether the whole ball is in view, else how it is seen in part.

        Full view: in the image and at least 80% of its disc visible. Partly seen (at least
        :data:`PARTIAL_SHARE` of the disc visible): ``"edge"`` when the image border cuts it and
        at least 80% of its disc's part inside the image is visible, ``"occluded"`` when it does
        not touch the border but another object hides more than 20% of it.
        """
        if not mask.any():
            return False, ""
        slant = float(np.linalg.norm(centre - self.world.data.cam_xpos[self._cam]))
        radius_px = self.camera.fy * math.tan(math.asin(min(1.0, self._ball_radius / slant)))
        disc = math.pi * radius_px**2
        visible = float(mask.sum())
        if not touches_border(mask):
            if visible >= 0.8 * disc:
                return True, ""
            return False, "occluded" if visible >= PARTIAL_SHARE * disc else ""
        uv = self._pixel(centre)
        if uv is None or visible < PARTIAL_SHARE * disc:
            return False, ""
        inside = _disc_pixels_inside(uv, radius_px, mask.shape)
        return False, "edge" if visible >= 0.8 * inside else ""

    def _post_full(self, mask: np.ndarray, post: np.ndarray, robot: np.ndarray) -> bool:
        """The post's base and width are in view: no left/right/bottom border, base unoccluded."""
        if not mask.any():
            return False
        rows, cols = np.nonzero(mask)
        h, w = mask.shape
        if cols.min() == 0 or cols.max() == w - 1 or rows.max() == h - 1:
            return False
        towards = (robot - post) / max(float(np.linalg.norm(robot - post)), 1e-9)
        front = post + self._post_radius * towards
        uv = self._pixel(np.array([front[0], front[1], 0.02]))
        if uv is None:
            return False
        ui, vi = int(round(uv[0])), int(round(uv[1]))
        if not (0 <= ui < w and 0 <= vi < h):
            return False
        near = mask[:, max(ui - 1, 0) : ui + 2]
        rows_near = np.nonzero(near.any(axis=1))[0]
        return rows_near.size > 0 and rows_near.max() >= vi - 2


def _disc_pixels_inside(uv: tuple[float, float], radius: float, shape: tuple[int, int]) -> int:
    """Pixels of the disc of ``radius`` around ``uv`` that lie inside an image of ``shape``."""
    h, w = shape
    u0, u1 = max(int(uv[0] - radius), 0), min(int(uv[0] + radius) + 1, w)
    v0, v1 = max(int(uv[1] - radius), 0), min(int(uv[1] + radius) + 1, h)
    if u0 >= u1 or v0 >= v1:
        return 0
    vv, uu = np.mgrid[v0:v1, u0:u1]
    return int(((uu - uv[0]) ** 2 + (vv - uv[1]) ** 2 <= radius * radius).sum())


#: Rows under a post's lowest pixel looked at for an object touching its foot.
FOOT_ROWS = 3


def _foot_clear(mask: np.ndarray, ids: np.ndarray, foreign: np.ndarray) -> bool:
    """True when no pixel of a ``foreign`` geom (ball, robots) lies just under the post's foot."""
    rows, cols = np.nonzero(mask)
    bottom = int(rows.max())
    base = cols[rows >= bottom - 2]
    below = ids[bottom + 1 : bottom + 1 + FOOT_ROWS, int(base.min()) : int(base.max()) + 1]
    return not np.isin(below, foreign).any()


def random_humanoid_layout(rng: np.random.Generator) -> HumanoidLayout:
    """A random scene in the attacked half (all draws from ``rng``).

    The attacker stands 0.5-4 m before the goal, facing it within ±0.6 rad (one frame in ten
    looking away by 1.2-2.5 rad); the ball lies 0.3-4 m ahead within ±0.4 rad of the heading in
    70% of the frames, anywhere around the attacker in 10%, and is absent in 20%; a defender is
    placed ahead in 70% and a goalkeeper on the goal line in 70% of the frames; in a fifth of
    the frames with a ball the defender stands instead between the attacker and the ball, a
    little to the side (so that it hides part of the ball, or all of it). In 70% the attacker
    then walks 0.3-1.5 s (random forward, side and turn command), else it stands.
    """
    ax = float(rng.uniform(0.5, GOAL_X - 0.5))
    ay = float(rng.uniform(-2.5, 2.5))
    towards = math.atan2(-ay, GOAL_X - ax)
    yaw = towards + float(rng.uniform(-0.6, 0.6))
    if rng.random() < 0.1:
        yaw = towards + float(rng.choice([-1, 1])) * float(rng.uniform(1.2, 2.5))
    ball = None
    u = rng.random()
    if u < 0.7:
        ball = point_ahead_on_field(rng, ax, ay, yaw, (0.3, 4.0), 0.4)
    elif u < 0.8:
        ball = point_ahead_on_field(rng, ax, ay, yaw, (0.3, 4.0), math.pi)
    robots: dict[str, tuple[float, float, float]] = {}
    if rng.random() < 0.7:
        spot = point_ahead_on_field(rng, ax, ay, yaw, (0.8, 4.0), 0.6)
        if spot is not None:
            robots["defender1"] = (*spot, float(rng.uniform(-math.pi, math.pi)))
    if rng.random() < 0.7:
        robots["goalkeeper"] = (
            float(rng.uniform(GOAL_X - 0.5, GOAL_X - 0.15)),
            float(rng.uniform(-1.0, 1.0)),
            math.pi + float(rng.uniform(-0.3, 0.3)),
        )
    if ball is not None and rng.random() < 0.2:
        spot = _between(rng, (ax, ay), ball)
        if spot is not None:
            robots["defender1"] = (*spot, float(rng.uniform(-math.pi, math.pi)))
    for name, (rx, ry, _) in list(robots.items()):  # no robot on the ball or the attacker
        near_ball = ball is not None and math.hypot(rx - ball[0], ry - ball[1]) < 0.35
        if near_ball or math.hypot(rx - ax, ry - ay) < 0.6:
            del robots[name]
    if "defender1" in robots and "goalkeeper" in robots:
        (dx, dy, _), (gx, gy, _) = robots["defender1"], robots["goalkeeper"]
        if math.hypot(dx - gx, dy - gy) < 0.4:
            del robots["defender1"]
    walk = None
    walk_s = 0.0
    if rng.random() < 0.7:
        walk = (
            float(rng.uniform(0.0, 0.2)),
            float(rng.uniform(-0.05, 0.05)),
            float(rng.uniform(-0.5, 0.5)),
        )
        walk_s = float(rng.uniform(0.3, 1.5))
    return HumanoidLayout((ax, ay, yaw), ball, robots, walk, walk_s)


def _between(
    rng: np.random.Generator, attacker: tuple[float, float], ball: tuple[float, float]
) -> tuple[float, float] | None:
    """A spot 35-70% of the way from the attacker to the ball, 0.05-0.2 m to either side of
    the line (``None`` when the ball is too near for a robot to fit in between)."""
    dx, dy = ball[0] - attacker[0], ball[1] - attacker[1]
    dist = math.hypot(dx, dy)
    share = float(rng.uniform(0.35, 0.7))
    side = float(rng.choice([-1.0, 1.0])) * float(rng.uniform(0.05, 0.2))
    if share * dist < 0.6 or (1.0 - share) * dist < 0.35:
        return None
    nx, ny = -dy / dist, dx / dist
    return attacker[0] + share * dx + side * nx, attacker[1] + share * dy + side * ny


def random_distractor_layout(rng: np.random.Generator) -> HumanoidLayout:
    """A :func:`random_humanoid_layout` with a distractor: the defender stands 0.7-3 m ahead
    of the attacker within ±0.35 rad (turned at random), one of its :data:`DISTRACTOR_PARTS`
    (drawn uniformly) in the ball's colour. All draws from ``rng``.
    """
    parts = sorted(DISTRACTOR_PARTS)
    while True:
        layout = random_humanoid_layout(rng)
        ax, ay, yaw = layout.attacker
        spot = point_ahead_on_field(rng, ax, ay, yaw, (0.7, 3.0), 0.35)
        if spot is None:
            continue
        keeper = layout.robots.get("goalkeeper")
        if layout.ball is not None and math.dist(spot, layout.ball) < 0.35:
            continue
        if keeper is not None and math.dist(spot, keeper[:2]) < 0.4:
            continue
        robots = {**layout.robots, DISTRACTOR_HOST: (*spot, float(rng.uniform(-math.pi, math.pi)))}
        part = parts[int(rng.integers(len(parts)))]
        return HumanoidLayout(
            layout.attacker, layout.ball, robots, layout.walk, layout.walk_s, distractor=part
        )
