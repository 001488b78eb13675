"""Fidelity ``fast``: players as cylinders on planar joints (slide x, slide y, hinge yaw)
driven by velocity actuators. No gait, no camera: the HFO experiments use this fidelity.
"""

from __future__ import annotations

import math

import mujoco

from qcbrl_core.domains.soccer.params import HfoParams
from qcbrl_sim.world import (
    PLAYER_CONAFFINITY,
    PLAYER_CONTYPE,
    ROLE_RGBA,
    Role,
    SoccerWorld,
    float_view,
)

PLAYER_MASS = 3.0  # kg, a KidSize robot
SPEED_LIMIT = 3.0  # m/s, actuator control range (skills limit themselves further)


def servo_bandwidth(timestep: float) -> float:
    """Velocity-servo bandwidth (1/s) of a fast player: ``kv dt / m = 1``, so a commanded
    velocity is reached in one physics step (deadbeat and stable with semi-implicit Euler)."""
    return 1.0 / timestep


class FastPlayer:
    """A fast-fidelity player bound to its joints and actuators in ``world``.

    ``qpos_address`` and ``ctrl_address`` locate its (x, y, yaw) in ``data.qpos`` and its
    field-frame (vx, vy, wz) commands in ``data.ctrl`` (three consecutive entries each), for
    loops that read or command every player at once (``HfoEnv``).
    """

    def __init__(self, world: SoccerWorld, name: str, role: Role) -> None:
        self.name = name
        self.role = role
        self._world = world
        m = world.model
        self._qx = int(m.joint(f"{name}_x").qposadr[0])
        self._vx = int(m.joint(f"{name}_x").dofadr[0])
        self._ax = int(m.actuator(f"{name}_vx").id)
        # Float views of the state and controls: item access without numpy scalars.
        self._qpos_mv = float_view(world.data.qpos)
        self._qvel_mv = float_view(world.data.qvel)
        self._ctrl_mv = float_view(world.data.ctrl)
        self.reach = world.params.player.kickable_distance
        self.qpos_address = self._qx
        self.ctrl_address = self._ax

    def pose(self) -> tuple[float, float, float]:
        """Field-frame (x, y, yaw)."""
        q, i = self._qpos_mv, self._qx
        return (q[i], q[i + 1], q[i + 2])

    def velocity(self) -> tuple[float, float]:
        """Field-frame planar velocity."""
        v, i = self._qvel_mv, self._vx
        return (v[i], v[i + 1])

    def command(self, vx: float, vy: float, wz: float) -> None:
        """Planar velocity command in the player frame."""
        yaw = self._qpos_mv[self._qx + 2]
        c, s = math.cos(yaw), math.sin(yaw)
        ctrl, i = self._ctrl_mv, self._ax
        ctrl[i] = float(c * vx - s * vy)
        ctrl[i + 1] = float(s * vx + c * vy)
        ctrl[i + 2] = float(wz)

    def command_field(self, vx: float, vy: float, wz: float) -> None:
        """Planar velocity command in the field frame (the fast path of the behaviours)."""
        ctrl, i = self._ctrl_mv, self._ax
        ctrl[i] = float(vx)
        ctrl[i + 1] = float(vy)
        ctrl[i + 2] = float(wz)

    def kick(self, direction: float, power: float) -> bool:
        """Kick the ball towards field bearing ``direction`` at ``power`` m/s, if in reach."""
        if self._world.ball_distance(self) > self.reach:
            return False
        self._world.request_kick(power * math.cos(direction), power * math.sin(direction))
        return True

    def set_pose(self, x: float, y: float, yaw: float) -> None:
        """Place the player at rest."""
        q, v, c = self._qpos_mv, self._qvel_mv, self._ctrl_mv
        i, j, k = self._qx, self._vx, self._ax
        q[i], q[i + 1], q[i + 2] = float(x), float(y), float(yaw)
        v[j] = v[j + 1] = v[j + 2] = 0.0
        c[k] = c[k + 1] = c[k + 2] = 0.0


class FastPlayerBuilder:
    """PlayerBuilder of the ``fast`` fidelity.

    ``contact_pairs``: the world lists its few possible contacts (ball with the goals and the
    players) as explicit pairs instead of sweeping every body each step (see ``build_spec``).
    """

    contact_pairs = True

    def add(self, spec: mujoco.MjSpec, name: str, role: Role, params: HfoParams) -> None:
        """Add a cylinder player with planar joints and velocity actuators."""
        p = params.player
        body = spec.worldbody.add_body(name=name, pos=[0, 0, p.height / 2])
        for suffix, jtype, axis in (
            ("x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
            ("y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
            ("yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1]),
        ):
            body.add_joint(name=f"{name}_{suffix}", type=jtype, axis=axis)
        body.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[p.radius, p.height / 2, 0],
            mass=PLAYER_MASS,
            rgba=list(ROLE_RGBA[role]),
            contype=PLAYER_CONTYPE,
            conaffinity=PLAYER_CONAFFINITY,
        )
        # A marker showing the player's front (+x of its frame), visual only.
        body.add_geom(
            name=f"{name}_front",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[p.radius, 0, p.height / 4],
            size=[0.02, 0.04, 0.04],
            rgba=[0.1, 0.1, 0.1, 1],
            contype=0,
            conaffinity=0,
            mass=0.0,
        )
        inertia_z = 0.5 * PLAYER_MASS * p.radius**2
        bandwidth = servo_bandwidth(params.physics.timestep)
        for suffix, kv in (
            ("vx", bandwidth * PLAYER_MASS),
            ("vy", bandwidth * PLAYER_MASS),
            ("wz", bandwidth * inertia_z),
        ):
            act = spec.add_actuator(
                name=f"{name}_{suffix}",
                target=f"{name}_{'yaw' if suffix == 'wz' else suffix[1]}",
                trntype=mujoco.mjtTrn.mjTRN_JOINT,
            )
            act.set_to_velocity(kv=kv)
            act.ctrllimited = True
            act.ctrlrange = (
                [-SPEED_LIMIT * 4, SPEED_LIMIT * 4]
                if suffix == "wz"
                else [-SPEED_LIMIT, SPEED_LIMIT]
            )

    def tune_options(self, spec: mujoco.MjSpec) -> None:
        """No BVH mid-phase: with a few geoms per body, testing every candidate geom pair's
        bounding volumes directly is cheaper than the tree; it finds the same contacts. (Only
        bitmask contacts use it: with ``contact_pairs``, it fixes the order of the pairs.)"""
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_MIDPHASE

    def bind(self, world: SoccerWorld, name: str, role: Role) -> FastPlayer:
        """A FastPlayer for ``name``."""
        return FastPlayer(world, name, role)
