"""The attacker's camera for either fidelity, and a top view of the field. Pure: no rclpy.

``humanoid``: the OP3 head camera ``attacker_egocentric`` (:class:`camera.HeadCamera`).
``fast``: the fast players have no camera, so a free MuJoCo camera follows the attacker at head
height (``HEAD_HEIGHT``), just in front of its body (``HEAD_AHEAD``), looking along its heading
tilted down by ``HEAD_TILT``; its field of view is the model's free-camera ``fovy``.
Either way frames are (height, width, 3) uint8 RGB and the intrinsics come from the vertical
field of view.

Renderers hold a GL context bound to the thread that made them: build and use an
:class:`AttackerCamera` in one thread (the simulation thread of the bridge).
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import dataclass  # noqa: E402
from typing import Protocol  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from qcbrl_sim.camera import (  # noqa: E402
    CameraIntrinsics,
    CameraSettings,
    HeadCamera,
    intrinsics_from_fovy,
    scene_option,
)

HEAD_HEIGHT = 0.45  # m, fast fidelity: the eye height of a KidSize robot
HEAD_TILT = math.radians(25.0)  # rad down from the horizontal, fast fidelity
HEAD_AHEAD = 0.14  # m ahead of the player's centre (its cylinder has a 0.12 m radius)
ATTACKER = "attacker"
HEADLIGHT_AMBIENT = (0.45, 0.45, 0.45)  # a scene without lights: MuJoCo's head light, brighter
HEADLIGHT_DIFFUSE = (0.6, 0.6, 0.6)


class AttackerCamera(Protocol):
    """Renders what the attacker sees."""

    intrinsics: CameraIntrinsics

    def render(self) -> np.ndarray:
        """The current view, (height, width, 3) uint8 RGB."""

    def pose(self) -> CameraPose:
        """The camera's current pose relative to the robot's base (see :class:`CameraPose`)."""

    def close(self) -> None:
        """Release the renderer."""


@dataclass(frozen=True)
class CameraPose:
    """The camera's optical frame (x right, y down, z forward: the image's frame) in the
    robot's ``base_footprint`` (REP-103: origin on the ground below the torso, x along the
    torso's heading, z up) — what a robot computes from its IMU and joint encoders.

    Attributes:
        rotation: 3x3, optical-frame vectors to base-frame vectors.
        position: the optical centre in the base frame, m.
    """

    rotation: np.ndarray
    position: np.ndarray

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """The rotation as a unit quaternion (w, x, y, z)."""
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(self.rotation, dtype=np.float64).ravel())
        return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


#: Optical frame (x right, y down, z forward) -> MuJoCo camera frame (x right, y up, z back).
OPTICAL_TO_MUJOCO = np.diag([1.0, -1.0, -1.0])
#: Optical frame -> camera body frame (x forward, y left, z up).
OPTICAL_TO_BODY = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


class HumanoidHeadCamera:
    """The OP3 attacker's own head camera (``<name>_egocentric``).

    ``base_frame`` returns the robot frame (rotation robot -> field, origin) for :meth:`pose`
    (``Op3Player.base_frame``); without it the pose is the camera's in the field frame.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        settings: CameraSettings,
        name: str,
        base_frame=None,
    ) -> None:
        self._camera = HeadCamera(model, f"{name}_egocentric", settings)
        self._cam = int(model.camera(f"{name}_egocentric").id)
        self._data = data
        self._base_frame = base_frame
        self.intrinsics = self._camera.intrinsics

    def render(self) -> np.ndarray:
        """The current head-camera view."""
        return self._camera.render(self._data)

    def pose(self) -> CameraPose:
        """The head camera's pose in the attacker's base frame (:func:`head_camera_pose`)."""
        return head_camera_pose(self._data, self._cam, self._base_frame)

    def close(self) -> None:
        """Release the GL context."""
        self._camera.close()


def head_camera_pose(data: mujoco.MjData, camera_id: int, base_frame=None) -> CameraPose:
    """A MuJoCo camera's optical frame in a robot's base frame, from the simulated state (the
    camera pose of MjData is the one an image rendered now is taken from).

    Args:
        data: the world's MjData.
        camera_id: the camera's id.
        base_frame: returns (rotation robot -> field, origin) (``Op3Player.base_frame``);
            ``None``: the pose in the field frame.
    """
    rot = data.cam_xmat[camera_id].reshape(3, 3) @ OPTICAL_TO_MUJOCO
    pos = data.cam_xpos[camera_id].copy()
    if base_frame is not None:
        r_base, origin = base_frame()
        rot, pos = r_base.T @ rot, r_base.T @ (pos - origin)
    return CameraPose(rot, pos)


class FollowCamera:
    """A free camera at the head of a fast-fidelity player, looking along its heading.

    Args:
        model, data: the compiled world.
        settings: image size and visual switches.
        pose: returns the player's field-frame (x, y, yaw).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, settings: CameraSettings, pose):
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, settings.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, settings.height)
        model.vis.quality.offsamples = settings.offsamples
        self._renderer = mujoco.Renderer(model, height=settings.height, width=settings.width)
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = settings.shadows
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = settings.reflections
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = settings.skybox
        self._option = scene_option(hulls_only=settings.hulls_only)
        self._data = data
        self._pose = pose
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._cam.distance = 1.0
        self.intrinsics = intrinsics_from_fovy(
            float(model.vis.global_.fovy), settings.width, settings.height
        )

    def pose(self) -> CameraPose:
        """The fixed head pose: ``HEAD_AHEAD`` ahead, ``HEAD_HEIGHT`` up, tilted ``HEAD_TILT``."""
        c, s = math.cos(HEAD_TILT), math.sin(HEAD_TILT)
        pitch = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        return CameraPose(pitch @ OPTICAL_TO_BODY, np.array([HEAD_AHEAD, 0.0, HEAD_HEIGHT]))

    def render(self) -> np.ndarray:
        """The current view from the player's head."""
        x, y, yaw = self._pose()
        cam = self._cam
        forward = np.array(
            [
                math.cos(HEAD_TILT) * math.cos(yaw),
                math.cos(HEAD_TILT) * math.sin(yaw),
                -math.sin(HEAD_TILT),
            ]
        )
        # A free camera sits at lookat - distance * forward.
        eye = np.array(
            [x + HEAD_AHEAD * math.cos(yaw), y + HEAD_AHEAD * math.sin(yaw), HEAD_HEIGHT]
        )
        cam.lookat[:] = eye + cam.distance * forward
        cam.azimuth = math.degrees(yaw)
        cam.elevation = -math.degrees(HEAD_TILT)
        self._renderer.update_scene(self._data, camera=cam, scene_option=self._option)
        return self._renderer.render()

    def close(self) -> None:
        """Release the GL context."""
        self._renderer.close()


def light_unlit_scene(model: mujoco.MjModel) -> None:
    """Brighten the head light of a scene without lights (a world built with ``visual=False``),
    so that its pictures are not near-black. Scenes with lights are left as they are."""
    if model.nlight == 0:
        model.vis.headlight.ambient[:] = HEADLIGHT_AMBIENT
        model.vis.headlight.diffuse[:] = HEADLIGHT_DIFFUSE


def make_attacker_camera(world, settings: CameraSettings | None = None) -> AttackerCamera:
    """The attacker's camera of a :class:`qcbrl_sim.world.SoccerWorld`.

    A humanoid world's builder is told of its head camera (``attach_camera``): from then on the
    attacker's head scans for the ball when it is out of this camera's view
    (:meth:`qcbrl_sim.humanoid_players.HumanoidPlayerBuilder.ball_in_camera_view`).
    """
    settings = settings or CameraSettings()
    light_unlit_scene(world.model)
    attacker = world.by_name[ATTACKER]
    if world.fidelity == "fast":
        return FollowCamera(world.model, world.data, settings, attacker.pose)
    camera = HumanoidHeadCamera(
        world.model, world.data, settings, ATTACKER, getattr(attacker, "base_frame", None)
    )
    # the humanoid world's head scan looks for the ball in this camera's view
    attach = getattr(getattr(world, "builder", None), "attach_camera", None)
    if attach is not None:
        attach(camera)
    return camera


#: The top view shows the attacked half (x in [-0.6, 5.2] m, y in [-3.4, 3.4] m), +x to the right.
TOP_VIEW_CENTRE = (2.3, 0.0)
TOP_VIEW_HALF_HEIGHT = 3.4  # m of ground from the centre to the picture's top edge
TOP_VIEW_SIZE = (680, 800)  # width, height in pixels


def top_view_pixel(
    x: float,
    y: float,
    width: int = TOP_VIEW_SIZE[0],
    height: int = TOP_VIEW_SIZE[1],
    centre: tuple[float, float] = TOP_VIEW_CENTRE,
    half_height: float = TOP_VIEW_HALF_HEIGHT,
) -> tuple[int, int]:
    """Pixel (u, v) of the ground point (x, y) in :func:`render_top_view`'s picture.

    >>> top_view_pixel(2.3, 0.0)
    (340, 400)
    """
    scale = (height / 2.0) / half_height  # px per m on the ground plane
    return (
        round(width / 2.0 + (x - centre[0]) * scale),
        round(height / 2.0 - (y - centre[1]) * scale),
    )


def render_top_view(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    width: int = TOP_VIEW_SIZE[0],
    height: int = TOP_VIEW_SIZE[1],
    centre: tuple[float, float] = TOP_VIEW_CENTRE,
    half_height: float = TOP_VIEW_HALF_HEIGHT,
) -> np.ndarray:
    """A top view of the attacked half from a free camera (RGB uint8, +x to the right).

    The ground plane is mapped as :func:`top_view_pixel` says.
    """
    light_unlit_scene(model)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    fovy = math.radians(float(model.vis.global_.fovy))
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (centre[0], centre[1], 0.0)
    cam.distance = half_height / math.tan(fovy / 2.0)
    cam.azimuth, cam.elevation = 90.0, -90.0
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        renderer.update_scene(data, camera=cam, scene_option=scene_option(hulls_only=False))
        return renderer.render()
