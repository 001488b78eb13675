"""The soccer world, built with ``mujoco.MjSpec``: field, goals, ball and players.

Fidelity-independent parts live here (field, goals, ball, kicks, resets, the colours of the
paper's Fig. 12); players are added by a *fidelity* (``fast``: simple bodies driven by planar
velocity, see :mod:`qcbrl_sim.fast_players`; the humanoid fidelity plugs OP3 robots in
through :func:`register_fidelity`). Pure: no rclpy.

Field frame: origin at the centre spot, +x towards the attacked goal (goal line at x = 4.5),
+y to the left; z up.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, Protocol, cast

import mujoco

from qcbrl_core.domains.soccer.params import HfoParams
from qcbrl_core.domains.soccer.rules import FieldGeometry
from qcbrl_sim.contact_pairs import remove_idle_geoms, use_contact_pairs


class Role(IntEnum):
    """Player roles, values as in the Robot message."""

    UNKNOWN = 0
    ATTACKER = 1
    DEFENDER = 2
    GOALKEEPER = 3


# The colours of the paper's Fig. 12 (RGBA).
ROLE_RGBA = {
    Role.ATTACKER: (1.0, 1.0, 1.0, 1.0),  # white
    Role.DEFENDER: (1.0, 0.0, 1.0, 1.0),  # magenta
    Role.GOALKEEPER: (1.0, 0.0, 0.0, 1.0),  # red
    Role.UNKNOWN: (0.5, 0.5, 0.5, 1.0),
}
BALL_RGBA = (1.0, 0.5, 0.0, 1.0)  # orange
ATTACKED_POST_RGBA = (1.0, 0.9, 0.0, 1.0)  # yellow
OWN_POST_RGBA = (0.9, 0.9, 0.9, 1.0)  # white
GRASS_RGBA = (0.15, 0.5, 0.15, 1.0)
LINE_RGBA = (1.0, 1.0, 1.0, 1.0)
NET_RGBA = (0.8, 0.8, 0.8, 0.35)

# Collision bits. GROUND: the ground plane; GOAL: posts, crossbars, nets; PLAYER: fast players.
# The free ball collides with ground, goals and players; the planar ball (fast fidelity) with
# goals and players only (its height is a joint constraint). Fast players collide with the ball
# only (no player-player or player-ground contacts). Humanoid fidelities choose their own bits.
GROUND_BIT, GOAL_BIT, PLAYER_BIT = 1, 2, 4
GROUND_CONTYPE, GROUND_CONAFFINITY = GROUND_BIT, GROUND_BIT
STATIC_CONTYPE, STATIC_CONAFFINITY = GOAL_BIT, GOAL_BIT
BALL_CONTYPE, BALL_CONAFFINITY = GROUND_BIT | GOAL_BIT, GROUND_BIT | GOAL_BIT | PLAYER_BIT
PLANAR_BALL_CONTYPE, PLANAR_BALL_CONAFFINITY = GOAL_BIT, GOAL_BIT | PLAYER_BIT
PLAYER_CONTYPE, PLAYER_CONAFFINITY = PLAYER_BIT, 0
#: Names of the own goal's geoms (x = -length / 2) start with this.
OWN_GOAL_PREFIX = "goal_own_"


def float_view(array: Any) -> memoryview[float]:
    """A memoryview of a contiguous float64 array (MjData's ``qpos``, ``ctrl``, ...).

    Item reads give Python floats and item writes take them, without numpy scalars (the hot
    loops' reason for views); typeshed types ``memoryview(x)`` as a view of ints.
    """
    return cast("memoryview[float]", memoryview(array))


class Player(Protocol):
    """One simulated player, whatever the fidelity."""

    name: str
    role: Role

    def pose(self) -> tuple[float, float, float]:
        """Field-frame (x, y, yaw)."""

    def velocity(self) -> tuple[float, float]:
        """Field-frame planar velocity (m/s)."""

    def command(self, vx: float, vy: float, wz: float) -> None:
        """Planar velocity command in the player frame (m/s, m/s, rad/s)."""

    def kick(self, direction: float, power: float) -> bool:
        """Kick the ball towards field-frame bearing ``direction`` at ``power`` m/s.

        Returns False (and does nothing) when the ball is out of the player's reach.
        """

    def set_pose(self, x: float, y: float, yaw: float) -> None:
        """Place the player at rest (episode resets only)."""


class PlayerBuilder(Protocol):
    """A fidelity: adds player bodies to the spec, then binds Player objects to the model.

    A fidelity whose players need skills of their own in HFO play (walking robots) also has a
    method ``hfo_skills(env)`` returning an object with ``period``, ``nstep``, ``reset()``,
    ``begin(action, bearing, power, ball)``, ``control(ball, ball_vel) -> kicked`` and
    ``decision_ready(ball, ball_vel)`` (see ``HfoEnv``); without it the behaviours of
    :mod:`qcbrl_sim.behaviours` drive the players.
    """

    def add(self, spec: mujoco.MjSpec, name: str, role: Role, params: HfoParams) -> None:
        """Add the player ``name`` to ``spec``."""

    def bind(self, world: SoccerWorld, name: str, role: Role) -> Player:
        """A Player for the compiled ``world``."""

    # Optional: ``tune_options(spec)``, called by build_spec once all players are added, may set
    # simulation options that suit the fidelity's bodies (``spec.option``). A fidelity with
    # ``contact_pairs = True`` gets explicit contact pairs instead of the bitmask broad phase
    # (:func:`qcbrl_sim.contact_pairs.use_contact_pairs`): the same contacts, found faster.


#: Fidelity name -> "module:Class" of its PlayerBuilder (imported on first use).
FIDELITIES: dict[str, str] = {
    "fast": "qcbrl_sim.fast_players:FastPlayerBuilder",
    "humanoid": "qcbrl_sim.humanoid_players:HumanoidPlayerBuilder",
}


def register_fidelity(name: str, entry_point: str) -> None:
    """Register a player fidelity by string entry point ``"package.module:Class"``."""
    if ":" not in entry_point:
        raise ValueError(
            f"fidelity {name!r}: entry point must be 'module:Class', got {entry_point!r}"
        )
    FIDELITIES[name] = entry_point


def load_fidelity(name: str) -> PlayerBuilder:
    """Instantiate the PlayerBuilder registered as ``name``."""
    if name not in FIDELITIES:
        raise ValueError(f"unknown fidelity {name!r} (known: {', '.join(sorted(FIDELITIES))})")
    module, cls = FIDELITIES[name].split(":")
    return getattr(importlib.import_module(module), cls)()


@dataclass(frozen=True)
class PlayerSpec:
    """A player of the scene: unique name and role."""

    name: str
    role: Role


def _add_box(body, name: str, pos, half, rgba, contype: int, conaffinity: int) -> None:
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=list(pos),
        size=list(half),
        rgba=list(rgba),
        contype=contype,
        conaffinity=conaffinity,
    )


def add_field(spec: mujoco.MjSpec, geometry: FieldGeometry, visual: bool = True) -> None:
    """Ground and, with ``visual``, the field lines (no collisions) and a light."""
    wb = spec.worldbody
    border = 1.0
    wb.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[geometry.length / 2 + border, geometry.width / 2 + border, 0.1],
        rgba=list(GRASS_RGBA),
        contype=GROUND_CONTYPE,
        conaffinity=GROUND_CONAFFINITY,
        condim=6,
    )
    if not visual:
        return
    hl, hw, lw = geometry.length / 2, geometry.width / 2, 0.025
    lines = {
        "line_touch_left": ((0, hw, 0), (hl, lw, 0.001)),
        "line_touch_right": ((0, -hw, 0), (hl, lw, 0.001)),
        "line_goal_attacked": ((hl, 0, 0), (lw, hw, 0.001)),
        "line_goal_own": ((-hl, 0, 0), (lw, hw, 0.001)),
        "line_halfway": ((0, 0, 0), (lw, hw, 0.001)),
        "line_penalty_mark": ((hl - 1.5, 0, 0), (0.05, 0.05, 0.001)),
        "line_goal_area": ((hl - 1.0, 0, 0), (lw, 1.5, 0.001)),
        "line_goal_area_left": ((hl - 0.5, 1.5, 0), (0.5, lw, 0.001)),
        "line_goal_area_right": ((hl - 0.5, -1.5, 0), (0.5, lw, 0.001)),
    }
    for name, (pos, half) in lines.items():
        _add_box(wb, name, pos, half, LINE_RGBA, 0, 0)
    # Centre circle (radius 0.75 m) as visual segments.
    n, r = 24, 0.75
    for i in range(n):
        a = 2 * math.pi * (i + 0.5) / n
        wb.add_geom(
            name=f"line_circle_{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[r * math.cos(a), r * math.sin(a), 0.0],
            size=[lw, math.pi * r / n, 0.001],
            euler=[0, 0, a],
            rgba=list(LINE_RGBA),
            contype=0,
            conaffinity=0,
        )
    wb.add_light(
        name="sun",
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        pos=[0, 0, 6],
        dir=[0.3, 0.2, -1],
        castshadow=False,
    )


def add_goal(spec: mujoco.MjSpec, geometry: FieldGeometry, side: int) -> None:
    """A goal on the goal line ``x = side * length / 2``: posts, crossbar and nets.

    ``side = +1`` is the attacked goal (yellow posts).
    """
    wb = spec.worldbody
    tag = "attacked" if side > 0 else "own"  # geom names: OWN_GOAL_PREFIX for the own goal
    rgba = ATTACKED_POST_RGBA if side > 0 else OWN_POST_RGBA
    r, h, d = geometry.post_radius, geometry.goal_height, geometry.goal_depth
    gx = side * (geometry.goal_x + r)
    half = geometry.goal_width / 2 + r
    for pname, py in (("left", half), ("right", -half)):
        if side < 0:
            pname = "right" if pname == "left" else "left"
        wb.add_geom(
            name=f"goal_{tag}_post_{pname}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=[gx, py, h / 2],
            size=[r, h / 2, 0],
            rgba=list(rgba),
            contype=STATIC_CONTYPE,
            conaffinity=STATIC_CONAFFINITY,
        )
    wb.add_geom(
        name=f"goal_{tag}_crossbar",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        pos=[gx, 0, h],
        size=[r, half, 0],
        euler=[math.pi / 2, 0, 0],
        rgba=list(rgba),
        contype=STATIC_CONTYPE,
        conaffinity=STATIC_CONAFFINITY,
    )
    nt = 0.02
    back = side * (geometry.goal_x + d + nt)
    mid = side * (geometry.goal_x + d / 2)
    half_in = geometry.goal_width / 2
    nets = {
        "back": ((back, 0, h / 2), (nt, half_in, h / 2)),
        "left": ((mid, half_in + nt, h / 2), (d / 2, nt, h / 2)),
        "right": ((mid, -half_in - nt, h / 2), (d / 2, nt, h / 2)),
        "top": ((mid, 0, h + nt), (d / 2, half_in, nt)),
    }
    for nname, (pos, hsize) in nets.items():
        _add_box(
            wb, f"goal_{tag}_net_{nname}", pos, hsize, NET_RGBA, STATIC_CONTYPE, STATIC_CONAFFINITY
        )


def add_ball(spec: mujoco.MjSpec, params: HfoParams, planar: bool) -> None:
    """The ball.

    ``planar=False``: a free sphere on the ground with sliding and rolling friction, so kicks
    roll and stop (for humanoid feet). ``planar=True`` (fast fidelity): the sphere rides on two
    slide joints at its resting height, with a linear drag ``ball.drag`` (1/s, HFO's ball decay)
    instead of a ground contact: its flight, its bounces off posts, nets and players are still
    simulated, but the ground contact that dominated the cost of a step is gone.
    """
    b = params.ball
    body = spec.worldbody.add_body(name="ball", pos=[0, 0, b.radius])
    if planar:
        for axis, vec in (("x", [1, 0, 0]), ("y", [0, 1, 0])):
            j = body.add_joint(name=f"ball_{axis}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=vec)
            j.damping = [b.drag * b.mass, 0.0, 0.0]
    else:
        body.add_freejoint(name="ball")
    body.add_geom(
        name="ball",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[b.radius, 0, 0],
        mass=b.mass,
        rgba=list(BALL_RGBA),
        contype=PLANAR_BALL_CONTYPE if planar else BALL_CONTYPE,
        conaffinity=PLANAR_BALL_CONAFFINITY if planar else BALL_CONAFFINITY,
        condim=1 if planar else 6,
        friction=[0.6, 0.005, b.rolling_friction],
    )


def build_spec(
    players: Sequence[PlayerSpec],
    fidelity: str = "fast",
    params: HfoParams | None = None,
    geometry: FieldGeometry | None = None,
    visual: bool = True,
    planar_ball: bool = False,
    half_field: bool = False,
    builder: PlayerBuilder | None = None,
) -> tuple[mujoco.MjSpec, PlayerBuilder]:
    """An MjSpec of the whole scene and the fidelity that added the players.

    ``visual=False`` leaves out what only a camera sees (field lines, light): the HFO
    experiments never render. ``planar_ball`` selects the fast ball model (see :func:`add_ball`).
    ``half_field``: play stops as soon as the ball leaves the attacked half (HFO), so the ball
    never reaches the own goal. A fidelity with contact pairs gives no pair to what the ball
    cannot reach (that goal then; the crossbars and top nets for the planar ball), and leaves
    out of a non-visual world the geoms that then touch nothing and weigh nothing (see
    :func:`qcbrl_sim.contact_pairs.remove_idle_geoms`). Bitmask fidelities ignore it.
    """
    params = params or HfoParams()
    geometry = geometry or FieldGeometry(ball_radius=params.ball.radius)
    names = [p.name for p in players]
    if len(set(names)) != len(names):
        raise ValueError(f"player names must be unique, got {names}")
    builder = builder if builder is not None else load_fidelity(fidelity)
    spec = mujoco.MjSpec()
    spec.modelname = "qcbrl_soccer"
    spec.compiler.degree = False
    spec.option.timestep = params.physics.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    add_field(spec, geometry, visual)
    add_goal(spec, geometry, +1)
    add_goal(spec, geometry, -1)
    add_ball(spec, params, planar_ball)
    for p in players:
        builder.add(spec, p.name, p.role, params)
    tune = getattr(builder, "tune_options", None)
    if tune is not None:
        tune(spec)
    if getattr(builder, "contact_pairs", False):
        use_contact_pairs(spec, _out_of_reach(spec, geometry, params, planar_ball, half_field))
        if not visual:
            remove_idle_geoms(spec)
    return spec, builder


def _out_of_reach(
    spec: mujoco.MjSpec,
    geometry: FieldGeometry,
    params: HfoParams,
    planar_ball: bool,
    half_field: bool,
) -> set[str]:
    """Names of the goal geoms the ball cannot touch: the own goal in half-field play, and, for
    the planar ball (its centre held at its radius), the crossbars and top nets when their
    underside is higher than the ball's top."""
    over_ball = geometry.goal_height - geometry.post_radius > 2.0 * params.ball.radius
    return {
        g.name
        for g in spec.geoms
        if (half_field and g.name.startswith(OWN_GOAL_PREFIX))
        or (planar_ball and over_ball and g.name.endswith(("_crossbar", "_net_top")))
    }


class SoccerWorld:
    """A compiled soccer scene: model, data, ball helpers and the players.

    Args:
        players: the players to add (unique names).
        fidelity: ``"fast"`` or a fidelity registered with :func:`register_fidelity`.
        params: HFO parameters (ball, player bodies, timing).
        geometry: field geometry (KidSize by default).
        visual: include what only a camera sees (field lines, light; with a fidelity that uses
            contact pairs, also the geoms nothing touches: see :func:`build_spec`).
        planar_ball: the fast ball model (default: planar for the ``fast`` fidelity).
        half_field: the ball is never let past the half-way line (see :func:`build_spec`).
    """

    def __init__(
        self,
        players: Sequence[PlayerSpec],
        fidelity: str = "fast",
        params: HfoParams | None = None,
        geometry: FieldGeometry | None = None,
        visual: bool = True,
        planar_ball: bool | None = None,
        half_field: bool = False,
    ) -> None:
        builder = load_fidelity(fidelity)
        # A fidelity may adapt the parameters (the humanoid one keeps its own nominal step).
        adapt = getattr(builder, "world_params", None)
        self.params = params or HfoParams()
        if adapt is not None:
            self.params = adapt(self.params)
        self.geometry = geometry or FieldGeometry(ball_radius=self.params.ball.radius)
        self.fidelity = fidelity
        self.planar_ball = fidelity == "fast" if planar_ball is None else planar_ball
        self.visual = visual
        self.spec, builder = build_spec(
            players,
            fidelity,
            self.params,
            self.geometry,
            visual,
            self.planar_ball,
            half_field,
            builder,
        )
        self.builder = builder
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        # Float views of the state: item reads give Python floats without numpy scalars.
        self._qpos_mv = float_view(self.data.qpos)
        self._qvel_mv = float_view(self.data.qvel)
        # What reset() restores (MjData's and MjModel's arrays never move).
        self._qpos0 = float_view(self.model.qpos0)
        d = self.data
        self._cleared_on_reset = (d.qvel, d.ctrl, d.act, d.qacc_warmstart, d.xfrc_applied)
        ball_joint = self.model.joint("ball_x" if self.planar_ball else "ball")
        self._bq = int(ball_joint.qposadr[0])
        self._bv = int(ball_joint.dofadr[0])
        self._ball_z = self.params.ball.radius
        self._ball_body = int(self.model.body("ball").id)
        self._ball_mass = float(self.model.body_mass[self._ball_body])
        self._ball_inertia = float(self.model.body_inertia[self._ball_body][0])
        self._ball_force = self.data.xfrc_applied[self._ball_body]  # a kick's force, torque
        self._ball_force_mv = float_view(self._ball_force)
        self._opt = self.model.opt
        self._pending_kick: tuple[float, float] | None = None
        self.players: list[Player] = [builder.bind(self, p.name, p.role) for p in players]
        self.by_name = {p.name: p for p in self.players}
        mujoco.mj_forward(self.model, self.data)

    @property
    def ball_qpos_address(self) -> int:
        """Index of the ball's x in ``data.qpos`` (y follows; z too for the free ball)."""
        return self._bq

    @property
    def ball_dof_address(self) -> int:
        """Index of the ball's x velocity in ``data.qvel`` (the y velocity follows)."""
        return self._bv

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return float(self.data.time)

    def ball_position(self) -> tuple[float, float, float]:
        """Field-frame ball centre."""
        q = self._qpos_mv
        i = self._bq
        if self.planar_ball:
            return (q[i], q[i + 1], self._ball_z)
        return (q[i], q[i + 1], q[i + 2])

    def ball_velocity(self) -> tuple[float, float]:
        """Field-frame planar ball velocity."""
        v, i = self._qvel_mv, self._bv
        return (v[i], v[i + 1])

    def request_kick(self, vx: float, vy: float) -> None:
        """Kick the ball to the planar velocity (vx, vy) during the next physics step.

        The kick is a real impulse (force and rolling torque on the ball over one step), so the
        ball's motion afterwards is simulated, never set.
        """
        self._pending_kick = (vx, vy)

    def _apply_kick(self) -> None:
        if self._pending_kick is None:
            return
        vx, vy = self._pending_kick
        self._pending_kick = None
        dt = self._opt.timestep
        m, inertia, r = self._ball_mass, self._ball_inertia, self.params.ball.radius
        i = self._bv
        if self.planar_ball:
            # The implicit drag of this step divides the velocity by (1 + dt * drag).
            gain = 1.0 + dt * self.params.ball.drag
            v, f = self._qvel_mv, self._ball_force_mv
            f[0] = m * (gain * vx - v[i]) / dt
            f[1] = m * (gain * vy - v[i + 1]) / dt
            return
        v = self.data.qvel
        f = self._ball_force
        f[0] = m * (vx - v[i]) / dt
        f[1] = m * (vy - v[i + 1]) / dt
        # World-frame angular velocity (free-joint qvel[3:6] is in the body frame).
        w = self.data.xmat[self._ball_body].reshape(3, 3) @ v[i + 3 : i + 6]
        f[2] = 0.0
        f[3] = inertia * (-vy / r - w[0]) / dt
        f[4] = inertia * (vx / r - w[1]) / dt
        f[5] = inertia * (0.0 - w[2]) / dt

    def step(self, nstep: int = 1) -> None:
        """Advance the physics ``nstep`` steps (a pending kick acts during the first)."""
        if nstep <= 0:
            return
        if self._pending_kick is not None:
            self._apply_kick()
            mujoco.mj_step(self.model, self.data)
            self._ball_force.fill(0.0)
            nstep -= 1
            if nstep == 0:
                return
        mujoco.mj_step(self.model, self.data, nstep)

    def reset(
        self,
        ball: tuple[float, float],
        poses: dict[str, tuple[float, float, float]],
        forward: bool = True,
    ) -> None:
        """Put the ball at rest at ``ball`` and each named player at its pose.

        Resets only the state (positions, velocities, controls, applied forces, warm start and
        time) rather than all of MjData: an HFO episode starts a few hundred times per second.
        ``forward=False`` leaves out the final ``mj_forward``, for a caller that steps before it
        reads anything derived from the state (``mj_step`` recomputes all of it from the state,
        so the simulation is the same either way).
        """
        self.data.time = 0.0
        self._qpos_mv[:] = self._qpos0
        for a in self._cleared_on_reset:
            a.fill(0.0)
        q = self.data.qpos
        if self.planar_ball:
            qv = self._qpos_mv
            qv[self._bq], qv[self._bq + 1] = float(ball[0]), float(ball[1])
        else:
            q[self._bq : self._bq + 3] = (ball[0], ball[1], self.params.ball.radius)
            q[self._bq + 3 : self._bq + 7] = (1.0, 0.0, 0.0, 0.0)
        self._pending_kick = None
        for name, pose in poses.items():
            if name not in self.by_name:
                raise ValueError(f"reset: unknown player {name!r}")
            self.by_name[name].set_pose(*pose)
        if forward:
            mujoco.mj_forward(self.model, self.data)

    def ball_distance(self, player: Player) -> float:
        """Planar distance between a player's centre and the ball centre."""
        x, y, _ = player.pose()
        bx, by, _ = self.ball_position()
        return math.hypot(bx - x, by - y)


def player_frame_command(yaw: float, vx_field: float, vy_field: float) -> tuple[float, float]:
    """Rotate a field-frame velocity into the player frame.

    >>> [round(v, 6) for v in player_frame_command(math.pi / 2, 1.0, 0.0)]
    [0.0, -1.0]
    """
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * vx_field + s * vy_field, -s * vx_field + c * vy_field)


__all__ = [
    "ATTACKED_POST_RGBA",
    "BALL_RGBA",
    "FIDELITIES",
    "ROLE_RGBA",
    "Player",
    "PlayerBuilder",
    "PlayerSpec",
    "Role",
    "SoccerWorld",
    "build_spec",
    "load_fidelity",
    "player_frame_command",
    "register_fidelity",
]
