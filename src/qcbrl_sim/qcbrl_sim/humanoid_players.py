"""Fidelity ``humanoid``: ROBOTIS OP3 players, tinted per role, walking with the OP3 gait.

Each OP3 is attached into the scene spec with ``frame.attach_body`` under the prefix
``"<name>_"``. The convex collision hulls of the body and legs collide with the ball only
(contype 4, like the fast players); the feet boxes with the ground, the goals and the ball.
Every geom is tinted with its role's colour (attacker white, defender magenta, goalkeeper red)
so that an HSV detector can tell robots apart.

Robot bodies (issue 18): each OP3 also carries 13 invisible primitives (a box for the torso and
the head, capsules for the upper arms, forearms, thighs and shins, boxes for the ankles) fitted
to its hulls; they collide with the other robots' primitives (one contype bit per robot, so a
robot never collides with itself) and, all but the ankles, with the ground (a fallen robot lies
on its body and pushes itself up with its arms and knees). See :func:`body_shapes`.

The players implement the :class:`qcbrl_sim.world.Player` protocol; their controllers run
at ``control_hz`` through :func:`step_players`, which advances physics with ``mj_step(nstep=k)``
between control updates (no Python in the per-step loop).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import yaml

from qcbrl_core.config import data_file
from qcbrl_core.domains.soccer.params import HfoParams, hfo_params_with
from qcbrl_sim.head_scan import HeadScan, HeadScanParams, ball_in_view
from qcbrl_sim.humanoid_skills import HumanoidTeamSkills
from qcbrl_sim.locomotion import HumanoidParams, Mode, Op3Controller
from qcbrl_sim.op3_model import JOINTS, N_JOINTS, ROOT_BODY, load_op3_spec, op3_poses

if TYPE_CHECKING:  # the camera module sets up MuJoCo's GL backend when imported
    from qcbrl_sim.attacker_camera import AttackerCamera

#: Role colours (the paper's Fig. 12), keyed by role name.
ROLE_TINT: dict[str, tuple[float, float, float, float]] = {
    "attacker": (1.0, 1.0, 1.0, 1.0),
    "defender": (1.0, 0.0, 1.0, 1.0),
    "goalkeeper": (1.0, 0.0, 0.0, 1.0),
}
FOOT_RGBA = (0.25, 0.25, 0.25, 1.0)  # soles, so the feet read as feet
HULL_CONTYPE, HULL_CONAFFINITY = 4, 0  # hulls touch the ball (conaffinity 1|4) only
FOOT_CONTYPE, FOOT_CONAFFINITY = 2, 1  # feet touch ground, goals and ball, never other feet
#: The ground's contype gains this bit: body primitives with it in their conaffinity lie on it.
BODY_GROUND_BIT = 16
#: Robot i's body primitives have contype ``ROBOT_BIT0 << i`` and every other robot's bit in
#: their conaffinity: robots collide with each other, never with themselves, never the ball.
ROBOT_BIT0 = 32
MAX_ROBOTS = 26  # bits 5..30 of MuJoCo's 32-bit contype
BODY_GROUP = 5  # geom group of the primitives: no camera draws it
#: Contact of the body primitives (robot-robot, robot-ground): a stiffer, nearly hard contact
#: than MuJoCo's default (solref 0.02, solimp 0.9/0.95), so a robot lying on the ground or
#: pushing another sinks in by millimetres; friction of rubber-like plastic on turf.
BODY_SOLREF = (0.01, 1.0)
BODY_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
BODY_FRICTION = (0.8, 0.02, 0.01)
#: Half the field's width where no field is known (the standalone scene): KidSize, 6 m wide.
DEFAULT_TOUCHLINE_Y = 3.0
#: An incapable robot waits this far outside the touchline, m.
OFF_FIELD_MARGIN = 0.5
HUMANOID_TIMESTEP = 0.004  # s; the gait is stable at 4 ms with 3 solver iterations
#: The humanoid world's nominal step (what its callers count steps of), independent of the fast
#: fidelity's ``physics`` section of qcbrl_sim/data/hfo.yaml: five OP3 physics steps, so the 0.1 s
#: skill
#: period is five nominal steps (qcbrl_sim/data/humanoid.yaml ``hfo.physics`` may set another).
HUMANOID_NOMINAL_TIMESTEP = 0.02
HUMANOID_ITERATIONS = 3
HUMANOID_LS_ITERATIONS = 5
STAND_POSE = "stand_bent_knees"
DEFAULT_CONFIG = data_file("qcbrl_sim", "humanoid.yaml")


def load_humanoid_params(path: str | Path | None = None) -> HumanoidParams:
    """Load controller parameters from YAML (``qcbrl_sim/data/humanoid.yaml`` when it exists)."""
    if path is None:
        if not DEFAULT_CONFIG.is_file():
            return HumanoidParams()
        path = DEFAULT_CONFIG
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"humanoid parameters file not found: {path}")
    with path.open(encoding="utf-8") as fh:
        return HumanoidParams.from_dict(yaml.safe_load(fh) or {})


def role_name(role: object) -> str:
    """Normalise a role (enum with a ``name``, or a string) to ``attacker|defender|goalkeeper``."""
    name = str(getattr(role, "name", role)).lower()
    if name not in ROLE_TINT:
        raise ValueError(f"unknown humanoid role {role!r}; expected one of {sorted(ROLE_TINT)}")
    return name


@dataclass(frozen=True)
class BodyShape:
    """A collision primitive of one OP3 link, in the link's frame.

    Attributes:
        link: body name in the OP3 model.
        kind: ``"box"`` (``size`` = half extents at ``pos``) or ``"capsule"`` (``fromto``, radius
            ``size[0]``).
        pos, size, fromto: geometry, m.
        ground: it also collides with the ground.
    """

    link: str
    kind: str
    pos: tuple[float, float, float]
    size: tuple[float, float, float]
    fromto: tuple[float, ...]
    ground: bool


#: Links that get a primitive: (link, kind, touches the ground). The hip yaw/roll links sit
#: inside the torso box's footprint; the ankle-pitch links' boxes stay off the ground (they
#: come within 2 cm of it in every step; the feet boxes are the soles).
BODY_LINKS: tuple[tuple[str, str, bool], ...] = (
    ("body_link", "box", True),
    ("head_tilt_link", "box", True),
    ("l_sho_roll_link", "capsule", True),
    ("r_sho_roll_link", "capsule", True),
    ("l_el_link", "capsule", True),
    ("r_el_link", "capsule", True),
    ("l_hip_pitch_link", "capsule", True),
    ("r_hip_pitch_link", "capsule", True),
    ("l_knee_link", "capsule", True),
    ("r_knee_link", "capsule", True),
    ("l_ank_pitch_link", "box", False),
    ("r_ank_pitch_link", "box", False),
)


def body_shapes(spec: mujoco.MjSpec) -> list[BodyShape]:
    """Fit a primitive to each link of :data:`BODY_LINKS` from its convex hulls (group 3).

    A box is the hulls' bounding box in the link frame. A capsule runs along the bounding box's
    longest axis, its radius the larger of the two other half extents, its ends inset by the
    radius so that it stays inside the box's length.
    """
    model = spec.compile()
    shapes = []
    for link, kind, ground in BODY_LINKS:
        b = int(model.body(link).id)
        pts = []
        for g in range(model.ngeom):
            if model.geom_bodyid[g] != b or model.geom_group[g] != 3:
                continue
            if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            mid = int(model.geom_dataid[g])
            a, n = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, model.geom_quat[g])
            pts.append(model.mesh_vert[a : a + n] @ rot.reshape(3, 3).T + model.geom_pos[g])
        if not pts:
            raise ValueError(f"OP3 link {link!r} has no convex hull to fit a body shape to")
        cloud = np.vstack(pts)
        lo, hi = cloud.min(axis=0), cloud.max(axis=0)
        centre, half = (lo + hi) / 2.0, (hi - lo) / 2.0
        if kind == "box":
            shapes.append(BodyShape(link, kind, tuple(centre), tuple(half), (), ground))
            continue
        axis = int(np.argmax(half))
        radius = float(max(half[i] for i in range(3) if i != axis))
        inset = max(half[axis] - radius, 0.0)
        end_a, end_b = centre.copy(), centre.copy()
        end_a[axis] -= inset
        end_b[axis] += inset
        size = (radius, 0.0, 0.0)
        shapes.append(BodyShape(link, kind, tuple(centre), size, (*end_a, *end_b), ground))
    return shapes


def robot_slot(scene: mujoco.MjSpec) -> int:
    """How many OP3s ``scene`` holds already (the next one's contact bit)."""
    return sum(1 for b in scene.bodies if b.name.endswith(f"_{ROOT_BODY}"))


def add_body_shapes(
    child: mujoco.MjSpec, shapes: Sequence[BodyShape], slot: int, rgba: Sequence[float]
) -> None:
    """Add the collision primitives to the OP3 spec ``child`` for robot number ``slot``."""
    if not 0 <= slot < MAX_ROBOTS:
        raise ValueError(f"at most {MAX_ROBOTS} OP3 robots per scene, got robot #{slot + 1}")
    own = ROBOT_BIT0 << slot
    others = sum(ROBOT_BIT0 << i for i in range(MAX_ROBOTS)) & ~own
    for s in shapes:
        kw: dict = {"pos": list(s.pos), "size": list(s.size)}
        if s.kind == "capsule":
            kw = {"fromto": list(s.fromto), "size": [s.size[0], 0.0, 0.0]}
        child.body(s.link).add_geom(
            name=f"{s.link}_shape",
            type=mujoco.mjtGeom.mjGEOM_BOX if s.kind == "box" else mujoco.mjtGeom.mjGEOM_CAPSULE,
            group=BODY_GROUP,
            rgba=list(rgba),
            contype=own,
            conaffinity=others | (BODY_GROUND_BIT if s.ground else 0),
            condim=3,
            friction=list(BODY_FRICTION),
            solref=list(BODY_SOLREF),
            solimp=list(BODY_SOLIMP),
            density=0.0,
            **kw,
        )


def ground_for_bodies(geom: object) -> None:
    """Let the body primitives lie on ``geom`` (a ground plane): add :data:`BODY_GROUND_BIT`."""
    geom.contype |= BODY_GROUND_BIT  # type: ignore[attr-defined]


class Op3Template:
    """The OP3 spec loaded once; :meth:`attach` adds tinted copies to a scene spec."""

    def __init__(self) -> None:
        self.spec = load_op3_spec()
        self.poses = op3_poses(self.spec)
        for key in list(self.spec.keys):
            self.spec.delete(key)
        self.shapes = body_shapes(self.spec)

    def attach(
        self, scene: mujoco.MjSpec, name: str, role: object, pos: Sequence[float] = (0, 0, 0)
    ) -> None:
        """Attach a copy of the OP3 named ``name`` (prefix ``name_``), tinted for ``role``, with
        its body primitives (:func:`add_body_shapes`; the scene's ground needs
        :func:`ground_for_bodies`)."""
        rgba = list(ROLE_TINT[role_name(role)])
        child = self.spec.copy()
        child.option.timestep = scene.option.timestep
        child.option.iterations = scene.option.iterations
        child.option.ls_iterations = scene.option.ls_iterations
        for light in list(child.lights):
            child.delete(light)
        for geom in child.geoms:
            is_foot = geom.type == mujoco.mjtGeom.mjGEOM_BOX
            geom.material = ""
            geom.rgba = list(FOOT_RGBA) if is_foot else rgba
            if is_foot:
                geom.contype, geom.conaffinity = FOOT_CONTYPE, FOOT_CONAFFINITY
            elif geom.group == 3:
                geom.contype, geom.conaffinity = HULL_CONTYPE, HULL_CONAFFINITY
        add_body_shapes(child, self.shapes, robot_slot(scene), rgba)
        frame = scene.worldbody.add_frame(pos=list(pos))
        frame.attach_body(child.body(ROOT_BODY), f"{name}_", "")


def humanoid_timestep(nominal: float | None = None) -> float:
    """The largest step <= :data:`HUMANOID_TIMESTEP` that divides ``nominal`` evenly."""
    if nominal is None:
        return HUMANOID_TIMESTEP
    if not (math.isfinite(nominal) and nominal > 0.0):
        raise ValueError(f"physics timestep must be a positive number, got {nominal!r}")
    return nominal / math.ceil(nominal / HUMANOID_TIMESTEP - 1e-9)


def configure_humanoid_options(spec: mujoco.MjSpec, nominal: float | None = None) -> None:
    """Physics options the OP3 gait is tuned for (timestep dividing ``nominal``, iterations)."""
    spec.option.timestep = humanoid_timestep(nominal)
    spec.option.iterations = HUMANOID_ITERATIONS
    spec.option.ls_iterations = HUMANOID_LS_ITERATIONS


@dataclass
class BallRef:
    """Where a player finds the ball in MjData (qpos address of its free joint)."""

    qpos_adr: int


class Op3Player:
    """One OP3 bound to a compiled model: implements the world's Player protocol.

    Args:
        model: compiled scene containing ``name_body_link`` and the ``name_*_act`` actuators.
        data: its MjData.
        name: player name (the attach prefix without the underscore).
        role: role (enum or name).
        params: controller parameters.
        stand: 20 joint angles of the standing pose.
        stand_height: torso height over the ground when standing, m.
        ball: the ball's qpos address, or None if the scene has no ball.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        name: str,
        role: object,
        params: HumanoidParams,
        stand: np.ndarray,
        stand_height: float,
        ball: BallRef | None,
        touchline_y: float = DEFAULT_TOUCHLINE_Y,
    ) -> None:
        self.name = name
        self.role = role
        self.model, self.data = model, data
        self.params = params
        root = model.body(f"{name}_{ROOT_BODY}")
        self.body_id = int(root.id)
        jnt = int(model.body_jntadr[self.body_id])
        self._q = int(model.jnt_qposadr[jnt])
        self._v = int(model.jnt_dofadr[jnt])
        acts = [int(model.actuator(f"{name}_{j}_act").id) for j in JOINTS]
        if acts != list(range(acts[0], acts[0] + N_JOINTS)):
            raise ValueError(f"{name}: OP3 actuators are not contiguous")
        self._u = acts[0]
        self.stand = np.asarray(stand, dtype=float)
        self.stand_height = stand_height
        self.ball = ball
        self.controller = Op3Controller(params, self.stand)
        self.resets = 0  # incapable-player removals by the referee
        self.reach = params.kick.reach_m
        self.touchline_y = touchline_y
        self.penalty_left = 0.0  # > 0 while the referee keeps the robot off the field, s
        self.referee_log: list[str] = []  # what the referee did to this robot, in order

    # Player protocol -------------------------------------------------------------------------
    def pose(self) -> tuple[float, float, float]:
        """Field-frame (x, y, yaw) of the torso."""
        q = self.data.qpos[self._q : self._q + 7]
        w, x, y, z = q[3:7]
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return (float(q[0]), float(q[1]), yaw)

    def velocity(self) -> tuple[float, float]:
        """Field-frame planar velocity of the torso, m/s."""
        v = self.data.qvel
        return (float(v[self._v]), float(v[self._v + 1]))

    def command(self, vx: float, vy: float, wz: float) -> None:
        """Planar velocity command in the player frame; the gait tracks it.

        Raises:
            ValueError: a component is NaN or infinite.
        """
        self.controller.set_command(vx, vy, wz)

    def ball_in_robot_frame(self) -> tuple[float, float] | None:
        """Ball centre in the robot's heading frame (x forwards, y left), or None."""
        if self.ball is None:
            return None
        x, y, yaw = self.pose()
        bq = self.data.qpos[self.ball.qpos_adr : self.ball.qpos_adr + 2]
        dx, dy = float(bq[0]) - x, float(bq[1]) - y
        c, s = math.cos(yaw), math.sin(yaw)
        return (c * dx + s * dy, -s * dx + c * dy)

    def kick(self, direction: float, power: float) -> bool:
        """Swing a leg into the ball if it lies in front of a foot.

        The ball leaves along the robot's heading (``direction`` is reached by turning first, see
        :meth:`aim_error`); ``power`` (m/s) shortens the swing up to the full kick.

        Returns:
            False if the ball is out of reach, the robot is busy kicking or has fallen.
        """
        if not (math.isfinite(direction) and math.isfinite(power)):
            raise ValueError(f"kick direction and power must be finite, got {(direction, power)}")
        rel = self.ball_in_robot_frame()
        k = self.params.kick
        if rel is None or not (0.0 < rel[0] <= k.reach_m and abs(rel[1]) <= k.max_lateral):
            return False
        side = "l" if rel[1] >= 0.0 else "r"
        strength = min(1.0, max(k.min_strength, power / max(k.full_power, 1e-6)))
        return self.controller.start_kick(side, strength)

    def aim_error(self, direction: float) -> float:
        """Signed heading error to field bearing ``direction``, rad (wrapped to [-pi, pi))."""
        return (direction - self.pose()[2] + math.pi) % (2.0 * math.pi) - math.pi

    def _remove(self) -> None:
        """Incapable-player rule: every get-up failed, so the referee takes the robot off the
        field, beside the touchline nearer to it, for ``fall.penalty_s``."""
        x, y, _ = self.pose()
        side = 1.0 if y >= 0.0 else -1.0
        self.set_pose(x, side * (self.touchline_y + OFF_FIELD_MARGIN), -side * math.pi / 2)
        self.penalty_left = self.params.fall.penalty_s
        self.resets += 1
        self.referee_log.append(
            f"t={self.data.time:.2f}s {self.name}: incapable (get-up failed "
            f"{self.controller.getup_failures}x), off the field for {self.penalty_left:.0f} s"
        )

    def _reenter(self) -> None:
        """The penalty is over: the robot re-enters standing on the touchline, facing the
        field."""
        x, y, _ = self.pose()
        side = 1.0 if y >= 0.0 else -1.0
        self.set_pose(x, side * self.touchline_y, -side * math.pi / 2)
        self.referee_log.append(f"t={self.data.time:.2f}s {self.name}: back on the touchline")

    def set_pose(self, x: float, y: float, yaw: float) -> None:
        """Stand the robot upright at rest at (x, y) facing ``yaw`` (clears any fall state and
        penalty: an episode reset starts every robot on the field)."""
        self.penalty_left = 0.0
        q = self.data.qpos
        q[self._q : self._q + 3] = (x, y, self.stand_height)
        q[self._q + 3 : self._q + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        q[self._q + 7 : self._q + 7 + N_JOINTS] = self.stand
        self.data.qvel[self._v : self._v + 6 + N_JOINTS] = 0.0
        self.data.ctrl[self._u : self._u + N_JOINTS] = self.stand
        self.controller.reset()

    # Humanoid extras -------------------------------------------------------------------------
    @property
    def fallen(self) -> bool:
        """True while the robot lies on the ground or gets up (the controller's fall state)."""
        return self.controller.down

    @property
    def off_field(self) -> bool:
        """True while the referee keeps the robot off the field (incapable-player rule)."""
        return self.penalty_left > 0.0

    @property
    def down(self) -> bool:
        """True while the robot cannot play: fallen, getting up or off the field. A robot that
        is down takes no ball (``HfoEnv``'s capture rule skips it): the ball is free."""
        return self.controller.down or self.penalty_left > 0.0

    @property
    def standing(self) -> bool:
        """True when the gait has come to rest (standing pose, no kick, not fallen)."""
        return self.controller.mode is Mode.STAND

    @property
    def kicking(self) -> bool:
        """True during a kick."""
        return self.controller.mode is Mode.KICK

    def look(self, pan: float, tilt: float) -> None:
        """Point the head (pan left positive, tilt negative down), see ``Op3Controller.look``."""
        self.controller.look(pan, tilt)

    def look_ahead(self) -> None:
        """Back to the walking head pose."""
        self.controller.look_ahead()

    def base_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """The robot frame (``base_footprint``: the torso's ground point, heading = torso yaw)
        as (rotation robot -> field, origin) in field coordinates."""
        x, y, yaw = self.pose()
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([x, y, 0.0])

    def update(self, dt: float) -> None:
        """One control period: the referee's incapable-player rule, then the controller (fall
        check, get-up, gait or kick) writes the joint targets."""
        if self.penalty_left > 0.0:
            self.penalty_left -= dt
            if self.penalty_left <= 0.0:
                self.penalty_left = 0.0
                self._reenter()
            else:
                self.controller.set_command(0.0, 0.0, 0.0)
        elif self.controller.incapable:
            self._remove()
            return
        q = self.data.qpos
        gyro = self.data.qvel[self._v + 3 : self._v + 6]  # free joint: body-frame angular vel.
        targets = self.controller.update(dt, q[self._q + 3 : self._q + 7], gyro, q[self._q + 2])
        self.data.ctrl[self._u : self._u + N_JOINTS] = targets


def control_steps(model: mujoco.MjModel, params: HumanoidParams) -> int:
    """Physics steps per control period."""
    return max(1, int(round(1.0 / (params.control_hz * model.opt.timestep))))


def step_players(
    players: Sequence[Op3Player],
    nstep: int,
    k: int,
    physics: Callable[[int], None],
) -> None:
    """Advance ``nstep`` physics steps, updating every controller each ``k`` steps.

    Args:
        players: the OP3 players.
        nstep: physics steps to simulate.
        k: physics steps per control period.
        physics: advances the physics by n steps (``mj_step(m, d, nstep=n)`` or a world's step).
    """
    dt = k * players[0].model.opt.timestep if players else 0.0
    done = 0
    while done < nstep:
        n = min(k, nstep - done)
        for p in players:
            p.update(dt)
        physics(n)
        done += n


class HumanoidScene:
    """A standalone scene: a floor, OP3 players and optionally a ball (tests and benchmarks).

    Args:
        players: (name, role) pairs.
        ball: add a ball at the origin: a free sphere with rolling friction, as the world's
            humanoid-fidelity ball (radius ``ball_radius``, mass ``ball_mass``).
        params: controller parameters (``qcbrl_sim/data/humanoid.yaml`` by default).
    """

    def __init__(
        self,
        players: Sequence[tuple[str, object]],
        ball: bool = True,
        params: HumanoidParams | None = None,
        ball_radius: float = 0.07,
        ball_mass: float = 0.15,
        ball_rolling_friction: float = 0.002,
    ) -> None:
        self.params = params or load_humanoid_params()
        template = Op3Template()
        spec = mujoco.MjSpec()
        spec.modelname = "op3_standalone"
        configure_humanoid_options(spec)
        floor = spec.worldbody.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[10, 10, 0.1],
            rgba=[0.15, 0.5, 0.15, 1],
            condim=6,
        )
        ground_for_bodies(floor)
        spec.worldbody.add_light(
            name="sun", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, dir=[0.3, 0.2, -1]
        )
        for name, role in players:
            template.attach(spec, name, role)
        if ball:
            body = spec.worldbody.add_body(name="ball", pos=[0, 0, ball_radius])
            body.add_freejoint(name="ball")
            body.add_geom(
                name="ball",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[ball_radius, 0, 0],
                mass=ball_mass,
                rgba=[1.0, 0.5, 0.0, 1.0],
                conaffinity=1 | HULL_CONTYPE,
                condim=6,
                friction=[0.6, 0.005, ball_rolling_friction],
            )
        self.spec = spec
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.ball_radius = ball_radius
        ref = BallRef(int(self.model.joint("ball").qposadr[0])) if ball else None
        self._ball = ref
        stand = template.poses[STAND_POSE]
        self.players = [
            Op3Player(self.model, self.data, n, r, self.params, stand.joints, stand.height, ref)
            for n, r in players
        ]
        self.by_name = {p.name: p for p in self.players}
        self.k = control_steps(self.model, self.params)
        for i, p in enumerate(self.players):
            p.set_pose(0.0, float(i), 0.0)
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return float(self.data.time)

    def place_ball(self, x: float, y: float) -> None:
        """Put the ball at rest at (x, y)."""
        if self._ball is None:
            raise ValueError("this scene has no ball")
        a = self._ball.qpos_adr
        self.data.qpos[a : a + 7] = (x, y, self.ball_radius, 1.0, 0.0, 0.0, 0.0)
        dof = int(self.model.joint("ball").dofadr[0])
        self.data.qvel[dof : dof + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def ball_position(self) -> tuple[float, float, float]:
        """Ball centre, m."""
        if self._ball is None:
            raise ValueError("this scene has no ball")
        a = self._ball.qpos_adr
        return tuple(float(v) for v in self.data.qpos[a : a + 3])  # type: ignore[return-value]

    def step(self, seconds: float) -> None:
        """Simulate ``seconds`` (rounded down to whole control periods)."""
        nstep = int(round(seconds / self.model.opt.timestep))
        nstep -= nstep % self.k
        step_players(
            self.players, nstep, self.k, lambda n: mujoco.mj_step(self.model, self.data, nstep=n)
        )


class HumanoidPlayerBuilder:
    """PlayerBuilder of the ``humanoid`` fidelity for :class:`qcbrl_sim.world.SoccerWorld`.

    ``add`` switches the scene to the humanoid physics options and attaches a tinted OP3; ``bind``
    returns an :class:`Op3Player` and, for the first player, makes the world's ``step`` run the
    controllers at the control rate (see :func:`install_controlled_step`).
    """

    def __init__(self, params: HumanoidParams | None = None) -> None:
        self.params = params or load_humanoid_params()
        self.template = Op3Template()
        self.players: list[Op3Player] = []
        #: the attacker's head camera once one is made for this world
        #: (:func:`qcbrl_sim.attacker_camera.make_attacker_camera` registers it): the head scan
        #: looks for the ball only in a world whose camera is in use
        self.camera: AttackerCamera | None = None

    def attach_camera(self, camera: AttackerCamera | None) -> None:
        """The attacker's head camera of this world (``None``: no camera any more)."""
        self.camera = camera

    def add(self, spec: mujoco.MjSpec, name: str, role: object, params: object) -> None:
        """Attach the OP3 ``name`` for ``role`` to ``spec`` (and switch to the OP3 physics)."""
        physics = getattr(params, "physics", None)
        configure_humanoid_options(spec, getattr(physics, "timestep", None))
        self.template.attach(spec, name, role)

    def tune_options(self, spec: mujoco.MjSpec) -> None:
        """Once every OP3 is in: the robots' body primitives lie on the world's ground."""
        ground_for_bodies(spec.geom("ground"))

    def bind(self, world: object, name: str, role: object) -> Op3Player:
        """An Op3Player for ``name`` in the compiled ``world``."""
        model, data = world.model, world.data  # type: ignore[attr-defined]
        ball = BallRef(int(model.joint("ball").qposadr[0])) if _has_joint(model, "ball") else None
        stand = self.template.poses[STAND_POSE]
        touchline = float(world.geometry.width) / 2.0  # type: ignore[attr-defined]
        player = Op3Player(
            model, data, name, role, self.params, stand.joints, stand.height, ball, touchline
        )
        if not self.players:
            nominal = float(world.params.physics.timestep)  # type: ignore[attr-defined]
            turf = None
            if ball is not None and self.params.soccer.turf_deceleration > 0.0:
                turf = TurfResistance(model, data, self.params.soccer.turf_deceleration)
            k = control_steps(model, self.params)
            install_controlled_step(world, self.players, k, nominal, turf)
        self.players.append(player)
        player.set_pose(0.0, 0.0, 0.0)
        return player

    def world_params(self, params: HfoParams) -> HfoParams:
        """The humanoid task's HFO values in place of those keys of ``params``
        (qcbrl_sim/data/hfo.yaml:
        the fast world's, which the humanoid must not follow): the world's own nominal step
        (:data:`HUMANOID_NOMINAL_TIMESTEP`), then qcbrl_sim/data/humanoid.yaml ``hfo`` (timing,
        ball,
        capture distances, rules, starts)."""
        physics = dataclasses.replace(params.physics, timestep=HUMANOID_NOMINAL_TIMESTEP)
        return hfo_params_with(dataclasses.replace(params, physics=physics), self.params.hfo)

    def hfo_skills(self, env: object) -> HumanoidTeamSkills:
        """The humanoid HFO skills (MOVE, DRIBBLE, SHOOT, defence) for an ``HfoEnv``'s players
        (its parameters are the world's: :meth:`world_params`)."""
        world = env.world  # type: ignore[attr-defined]
        attacker = env.attacker  # type: ignore[attr-defined]
        scan = HeadScan(
            HeadScanParams(pan_limit=min(HeadScanParams.pan_limit, self.params.gait.max_head_pan))
        )
        return HumanoidTeamSkills(
            attacker,
            env.keeper,  # type: ignore[attr-defined]
            env.defenders,  # type: ignore[attr-defined]
            world.params,
            world.geometry,
            self.params.soccer,
            float(world.params.physics.timestep),
            scan,
            lambda: self.ball_in_camera_view(world, attacker),
        )

    def ball_in_camera_view(self, world: object, attacker: Op3Player) -> bool:
        """Whether the attacker's head camera sees the ball now: the ball's projection lies in
        the image (:func:`qcbrl_sim.head_scan.ball_in_view`, at most :data:`BALL_VIEW_DISTANCE`
        away). Without a camera (a world nothing renders, as in the HFO experiments) the ball
        counts as seen, so the head keeps its walking pose there as before.

        The simulation stands in for the robot here: a real OP3 would take this fact from its
        perception (a ball detected in the last frames), which the camera's frustum
        approximates (it ignores a ball hidden behind a robot).
        """
        camera = self.camera
        if camera is None:
            return True
        pose, k = camera.pose(), camera.intrinsics
        rotation, origin = attacker.base_frame()
        ball = rotation.T @ (np.array(world.ball_position()) - origin)  # type: ignore[attr-defined]
        radius = float(world.params.ball.radius)  # type: ignore[attr-defined]
        return ball_in_view(
            pose.rotation,
            pose.position,
            k.fx,
            k.fy,
            k.cx,
            k.cy,
            k.width,
            k.height,
            ball,
            radius,
            BALL_VIEW_DISTANCE,
        )


#: The farthest ball the head camera counts as seen [m]: at 426 x 240 (f ~302 px) a 0.07 m ball
#: 6.5 m away is a disc of ~3 px radius, about the smallest perception finds reliably.
BALL_VIEW_DISTANCE = 6.5


def _has_joint(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0


class TurfResistance:
    """The rolling resistance of turf: a rolling ball decelerates at a constant rate.

    MuJoCo's rolling friction (a soft constraint) acts nearly like viscous damping: a slow ball
    creeps on for metres (a foot's 0.4 m/s touch rolled ~2 m with the 0.002 m the kick needs),
    while a ball on turf stops after a distance that grows with the square of its speed.
    Called before every control period (:func:`install_controlled_step`), it sets a horizontal
    force against the ball's planar velocity, ``7/5 m a`` (a rolling sphere: its spin takes
    2/5 of it), so the ball slows at ``deceleration`` m/s^2; below ``creep_speed`` the force
    shrinks in proportion, so the ball comes to rest instead of rocking.

    Args:
        model, data: the compiled world with a free body ``ball``.
        deceleration: m/s^2 (qcbrl_sim/data/humanoid.yaml ``soccer.turf_deceleration``).
        creep_speed: m/s.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        deceleration: float,
        creep_speed: float = 0.02,
    ) -> None:
        body = int(model.body("ball").id)
        self.force = data.xfrc_applied[body]
        self.qvel = data.qvel
        self.dof = int(model.joint("ball").dofadr[0])
        self.push = 1.4 * float(model.body_mass[body]) * deceleration
        self.creep_speed = creep_speed

    def __call__(self) -> None:
        """Set the force for the next control period from the ball's velocity now."""
        vx, vy = float(self.qvel[self.dof]), float(self.qvel[self.dof + 1])
        gain = self.push / max(math.hypot(vx, vy), self.creep_speed)
        self.force[0], self.force[1] = -gain * vx, -gain * vy


def install_controlled_step(
    world: object,
    players: list[Op3Player],
    k: int,
    nominal_timestep: float,
    before_period: Callable[[], None] | None = None,
) -> None:
    """Wrap ``world.step(nstep)`` so that the OP3 controllers run every ``k`` physics steps.

    Callers of the world count steps of ``nominal_timestep`` (``params.physics.timestep``, e.g.
    20 ms) while the OP3 physics runs at :data:`HUMANOID_TIMESTEP`; one nominal step becomes
    ``nominal_timestep / HUMANOID_TIMESTEP`` physics steps, so simulated time stays what the
    caller asked for. The world's own step (kick impulses, ``mj_step``) does the stepping;
    ``before_period`` (e.g. :class:`TurfResistance`) runs before each control period's steps.
    """
    model = world.model  # type: ignore[attr-defined]
    ratio = nominal_timestep / model.opt.timestep
    scale = max(1, int(round(ratio)))
    if abs(ratio - scale) > 1e-6 and ratio > 1.0:
        raise ValueError(
            f"physics.timestep {nominal_timestep} must be a multiple of the humanoid timestep "
            f"{model.opt.timestep}"
        )
    physics = world.step  # type: ignore[attr-defined]
    if before_period is not None:
        inner = physics

        def physics(n: int) -> None:
            before_period()
            inner(n)

    def controlled_step(nstep: int = 1) -> None:
        step_players(players, nstep * scale, k, physics)

    world.step = controlled_step  # type: ignore[attr-defined]
    # A caller may split a step(n) into steps of a multiple of this many nominal steps without
    # changing the simulation: the controllers' k-step chunks stay where they were.
    world.step_quantum = math.lcm(k, scale) // scale  # type: ignore[attr-defined]
