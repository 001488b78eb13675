"""The live view: the running system in Foxglove (foxglove-sdk's WebSocket server on localhost).

Channels (advertised when the server starts; open ``ws://127.0.0.1:PORT`` in Foxglove):

- ``/camera/image`` (foxglove.RawImage): the attacker's head camera, from ``camera/preview``
  (:mod:`qcbrl_ros.preview`: the frame shrunk 2 x, at most 10 per wall second, published by the
  sim bridge only while someone subscribes), not from the full ``camera/image_raw``: a reader of
  every full frame beside the nodes costs the decision loop (docs/results/live_view.md);
- ``/qcbrl/scene`` (foxglove.SceneUpdate): field lines, goals, ball, robots with their roles and
  the attacker's EOPRA distance rings and orientation sectors (boundaries x elevation), its
  current goal relation outlined (from ``sim/world_state`` and ``reasoner/explanation``);
- ``/qcbrl/decision`` (JSON): the current qualitative problem, the decision and its source, the
  retrieved case with Sim_Q and trust (``reasoner/explanation``);
- ``/qcbrl/episode`` (JSON): the episode status and the case-base size (``referee/episode``,
  ``reasoner/case_base``).

:func:`scene_entities` (no rclpy) builds the scene from plain values, :func:`scene_update` makes
it a foxglove SceneUpdate and :func:`scene_png` draws the same entities from above with
matplotlib (the README's picture of the scene),
:class:`LiveView` is the node; ``qcbrl system --foxglove [PORT]`` runs one beside the system and
``live_view_node`` beside any of our nodes.
"""

from __future__ import annotations

import io
import json
import math
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from qcbrl_core.domains.soccer.rules import FieldGeometry
from qcbrl_core.qualitative import EopraConfig, relation_region
from qcbrl_ros import names

#: The default port of the live view (Foxglove's own default).
DEFAULT_PORT = 8765
#: Scene updates at most this often [s of sim time, the world state's stamps]: 10 per simulated
#: second whatever the speed of the run, so a recorded scene (``--record DIR --scene``) has the
#: same messages on every machine; the world state itself comes at 20 Hz.
SCENE_PERIOD_S = 0.1
#: The live view takes the messages that arrived every this many wall seconds (its own thread).
POLL_PERIOD_S = 0.05
#: Its world-state and explanation subscriptions keep this many unread messages: a period of a
#: run up to 100 times faster than real time (20 world states per simulated second).
POLL_BACKLOG = 100
#: Colours (r, g, b) by robot role (RobotState.role): the paper's Fig. 12 colours.
ROLE_COLOURS = {0: (0.7, 0.7, 0.7), 1: (1.0, 1.0, 1.0), 2: (1.0, 0.0, 1.0), 3: (1.0, 0.15, 0.15)}
ROLE_NAMES = {0: "unknown", 1: "attacker", 2: "defender", 3: "goalkeeper"}
ATTACKER = 1
#: JSON schemas of the two JSON channels.
DECISION_SCHEMA = {
    "type": "object",
    "properties": {
        "episode_id": {"type": "integer"},
        "decision_id": {"type": "integer"},
        "action": {"type": "string"},
        "source": {"type": "string"},
        "problem": {"type": "array", "items": {"type": "integer"}},
        "problem_names": {"type": "object"},
        "case_id": {"type": ["integer", "null"]},
        "sim_q": {"type": "number"},
        "trust": {"type": "number"},
    },
}
EPISODE_SCHEMA = {
    "type": "object",
    "properties": {
        "episode_id": {"type": "integer"},
        "state": {"type": "string"},
        "outcome": {"type": "string"},
        "near_miss": {"type": "boolean"},
        "decisions": {"type": "integer"},
        "cases": {"type": "integer"},
        "episodes_learned": {"type": "integer"},
    },
}
STATES = ("IDLE", "RUNNING", "ENDED")
OUTCOMES = ("NONE", "GOAL", "CAPTURED_BY_DEFENSE", "OUT_OF_BOUNDS", "OUT_OF_TIME")


@dataclass(frozen=True)
class RobotPose:
    """A robot on the field: name, role (RobotState.role), position [m] and heading [rad]."""

    name: str
    role: int
    x: float
    y: float
    yaw: float
    controls_ball: bool = False


@dataclass(frozen=True)
class WorldView:
    """What the scene shows: sim time [s], the ball's position [m] and the robots."""

    stamp: float
    ball: tuple[float, float, float]
    robots: tuple[RobotPose, ...]


RGB = tuple[float, float, float]


@dataclass(frozen=True)
class Line:
    """A line strip (or loop) on the ground."""

    points: tuple[tuple[float, float], ...]
    rgb: RGB
    width: float
    loop: bool = False


@dataclass(frozen=True)
class Solid:
    """A cylinder, cube or sphere centred at ``(x, y, z)`` of size ``(sx, sy, sz)``."""

    kind: str
    x: float
    y: float
    z: float
    sx: float
    sy: float
    sz: float
    rgb: RGB
    alpha: float = 1.0


@dataclass(frozen=True)
class Label:
    """A text (``arrow`` False) or a heading arrow of ``yaw`` at ``(x, y, z)``."""

    x: float
    y: float
    z: float
    rgb: RGB
    text: str = ""
    yaw: float | None = None


@dataclass(frozen=True)
class Entity:
    """One scene entity: its id and primitives."""

    id: str
    lines: tuple[Line, ...] = ()
    solids: tuple[Solid, ...] = ()
    labels: tuple[Label, ...] = ()


def _circle(cx: float, cy: float, r: float, n: int = 48) -> tuple[tuple[float, float], ...]:
    return tuple(
        (cx + r * math.cos(2 * math.pi * k / n), cy + r * math.sin(2 * math.pi * k / n))
        for k in range(n)
    )


def field_lines(field: FieldGeometry) -> tuple[Line, ...]:
    """The field's lines: touch and goal lines, halfway line, centre circle (white)."""
    hx, hy = field.length / 2.0, field.width / 2.0
    white = (1.0, 1.0, 1.0)
    return (
        Line(((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)), white, 0.05, loop=True),
        Line(((0.0, -hy), (0.0, hy)), white, 0.05),
        Line(_circle(0.0, 0.0, 0.75), white, 0.05, loop=True),
    )


def goal_solids(field: FieldGeometry) -> tuple[Solid, ...]:
    """The attacked goal (yellow posts, the paper's colours) and the own goal (white): posts
    (cylinders) and crossbars (cubes)."""
    out = []
    h, r = field.goal_height, field.post_radius
    for x, rgb in ((field.goal_x, (1.0, 0.85, 0.0)), (-field.goal_x, (0.9, 0.9, 0.9))):
        for y in (field.goal_width / 2.0 + r, -field.goal_width / 2.0 - r):
            out.append(Solid("cylinder", x, y, h / 2.0, 2 * r, 2 * r, h, rgb))
        out.append(Solid("cube", x, 0.0, h, 2 * r, field.goal_width + 4 * r, 2 * r, rgb))
    return tuple(out)


def eopra_lines(
    robot: RobotPose, eopra: EopraConfig, goal_relation: int | None = None
) -> tuple[Line, ...]:
    """The attacker's EOPRA regions on the ground: a circle per distance boundary (x elevation),
    a line per orientation edge (turned with the robot), and the goal relation's region
    (orientation sector x distance ring) outlined in yellow."""
    rings = tuple(eopra.scaled_distance_boundaries)
    outer = rings[-1] * 1.3
    cyan = (0.3, 0.9, 1.0)
    out = [Line(_circle(robot.x, robot.y, r), cyan, 0.02, loop=True) for r in rings]
    for e in eopra.orientation_edges_deg:
        a = robot.yaw + math.radians(e)
        tip = (robot.x + outer * math.cos(a), robot.y + outer * math.sin(a))
        out.append(Line(((robot.x, robot.y), tip), cyan, 0.015))
    region = None if goal_relation is None else relation_region(goal_relation, eopra, outer)
    if region is not None:
        a0_deg, a1_deg, lo, hi = region
        a0, a1 = math.radians(a0_deg), math.radians(a1_deg)
        arc = [a0 + (a1 - a0) * i / 16 for i in range(17)]
        pts = [(lo, a) for a in arc] + [(hi, a) for a in reversed(arc)]
        outline = tuple(
            (robot.x + d * math.cos(robot.yaw + a), robot.y + d * math.sin(robot.yaw + a))
            for d, a in pts
        )
        out.append(Line(outline, (1.0, 0.85, 0.0), 0.06, loop=True))
    return tuple(out)


def scene_entities(
    world: WorldView,
    eopra: EopraConfig,
    goal_relation: int | None = None,
    field: FieldGeometry | None = None,
) -> list[Entity]:
    """The live view's scene: entities ``field``, ``goals``, ``ball``, one per robot
    (``robot/<name>``: a cylinder in its role's colour, a heading arrow and a label) and
    ``eopra`` (the attacker's regions, the goal relation of its last decision outlined)."""
    f = field or FieldGeometry()
    d = 2 * f.ball_radius
    entities = [
        Entity("field", lines=field_lines(f)),
        Entity("goals", solids=goal_solids(f)),
        Entity("ball", solids=(Solid("sphere", *world.ball, d, d, d, (1.0, 0.5, 0.0)),)),
    ]
    for robot in world.robots:
        rgb = ROLE_COLOURS.get(robot.role, ROLE_COLOURS[0])
        label = ROLE_NAMES.get(robot.role, "unknown") + (" (ball)" if robot.controls_ball else "")
        entities.append(
            Entity(
                f"robot/{robot.name}",
                solids=(Solid("cylinder", robot.x, robot.y, 0.25, 0.3, 0.3, 0.5, rgb, 0.9),),
                labels=(
                    Label(robot.x, robot.y, 0.52, rgb, yaw=robot.yaw),
                    Label(robot.x, robot.y, 0.8, rgb, text=label),
                ),
            )
        )
    attacker = next((r for r in world.robots if r.role == ATTACKER), None)
    if attacker is not None:
        entities.append(Entity("eopra", lines=eopra_lines(attacker, eopra, goal_relation)))
    return entities


def _m() -> Any:
    from foxglove import messages

    return messages


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0, yaw: float = 0.0) -> Any:
    m = _m()
    return m.Pose(
        position=m.Vector3(x=x, y=y, z=z),
        orientation=m.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0)),
    )


def _colour(rgb: Sequence[float], a: float = 1.0) -> Any:
    return _m().Color(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=a)


def scene_update(entities: Sequence[Entity], stamp: float) -> Any:
    """The entities as a foxglove.SceneUpdate in frame ``field`` at sim time ``stamp`` [s]."""
    m = _m()
    sec = int(math.floor(stamp))
    ts = m.Timestamp(sec, int((stamp - sec) * 1e9))
    out = []
    for e in entities:
        lines = [
            m.LinePrimitive(
                type=m.LinePrimitiveLineType.LineLoop
                if ln.loop
                else m.LinePrimitiveLineType.LineStrip,
                pose=_pose(),
                thickness=ln.width,
                points=[m.Point3(x=float(x), y=float(y), z=0.01) for x, y in ln.points],
                color=_colour(ln.rgb),
            )
            for ln in e.lines
        ]
        parts: dict[str, list[Any]] = {"cylinders": [], "cubes": [], "spheres": []}
        for s in e.solids:
            size = m.Vector3(x=s.sx, y=s.sy, z=s.sz)
            kw = {"pose": _pose(s.x, s.y, s.z), "size": size, "color": _colour(s.rgb, s.alpha)}
            if s.kind == "cylinder":
                parts["cylinders"].append(
                    m.CylinderPrimitive(bottom_scale=1.0, top_scale=1.0, **kw)
                )
            elif s.kind == "cube":
                parts["cubes"].append(m.CubePrimitive(**kw))
            else:
                parts["spheres"].append(m.SpherePrimitive(**kw))
        arrows = [
            m.ArrowPrimitive(
                pose=_pose(a.x, a.y, a.z, a.yaw),
                shaft_length=0.3,
                shaft_diameter=0.04,
                head_length=0.1,
                head_diameter=0.1,
                color=_colour(a.rgb),
            )
            for a in e.labels
            if a.yaw is not None
        ]
        texts = [
            m.TextPrimitive(
                pose=_pose(t.x, t.y, t.z),
                billboard=True,
                font_size=14.0,
                scale_invariant=True,
                color=_colour(t.rgb),
                text=t.text,
            )
            for t in e.labels
            if t.yaw is None
        ]
        out.append(
            m.SceneEntity(
                timestamp=ts,
                frame_id="field",
                id=e.id,
                lines=lines,
                arrows=arrows,
                texts=texts,
                **parts,
            )
        )
    return m.SceneUpdate(entities=out)


def scene_png(entities: Sequence[Entity], title: str = "") -> bytes:
    """The scene seen from above (matplotlib): the same entities as the SceneUpdate, in their
    colours on a green field; what Foxglove's 3D panel shows, flattened."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    fig = Figure(figsize=(9.0, 6.4), dpi=100)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.9))
    ax.set_aspect("equal")
    ax.axis("off")
    ax.add_patch(Rectangle((-5.2, -3.7), 10.4, 7.4, color="#2e7d32", zorder=0))
    for e in entities:
        for ln in e.lines:
            pts = list(ln.points) + (list(ln.points[:1]) if ln.loop else [])
            ax.plot(*zip(*pts, strict=True), color=ln.rgb, lw=max(0.6, 40 * ln.width), zorder=2)
        for s in e.solids:
            if s.kind == "cube":
                xy = (s.x - s.sx / 2.0, s.y - s.sy / 2.0)
                ax.add_patch(Rectangle(xy, s.sx, s.sy, color=s.rgb, alpha=s.alpha, zorder=3))
            else:
                r = max(0.09, s.sx / 2.0) if s.kind == "sphere" else s.sx / 2.0
                ax.add_patch(Circle((s.x, s.y), r, color=s.rgb, alpha=s.alpha, zorder=3))
        for lb in e.labels:
            if lb.yaw is not None:
                dx, dy = 0.35 * math.cos(lb.yaw), 0.35 * math.sin(lb.yaw)
                ax.arrow(lb.x, lb.y, dx, dy, width=0.03, color=lb.rgb, zorder=5)
            else:
                ax.text(lb.x, lb.y + 0.25, lb.text, color=lb.rgb, ha="center", fontsize=9, zorder=6)
    ax.set_xlim(-5.0, 5.0)
    ax.set_ylim(-3.5, 3.5)
    if title:
        fig.suptitle(title, fontsize=11)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", facecolor="white")
    return buf.getvalue()


def image_from_cdr(buf: bytes) -> tuple[int, int, int, int, str, int, memoryview]:
    """The fields of a serialised sensor_msgs/Image (CDR, little endian) the live view sends:
    ``(sec, nanosec, height, width, encoding, step, data)``, ``data`` a view into ``buf``
    (no copy, no per-byte conversion as rclpy's deserialisation makes).

    Raises:
        ValueError: not a little-endian CDR Image, or truncated.
    """
    import struct

    if len(buf) < 4 or buf[1] != 1:
        raise ValueError("not a little-endian CDR message")
    view, base = memoryview(buf), 4
    pos = base

    def align(n: int) -> None:
        nonlocal pos
        pos += (-(pos - base)) % n

    def u32() -> int:
        nonlocal pos
        align(4)
        (value,) = struct.unpack_from("<I", buf, pos)
        pos += 4
        return value

    def string() -> str:
        nonlocal pos
        n = u32()
        text = bytes(view[pos : pos + n]).rstrip(b"\0").decode("utf-8")
        pos += n
        return text

    sec, nanosec = u32(), u32()
    string()  # frame_id
    height, width = u32(), u32()
    encoding = string()
    pos += 1  # is_bigendian
    step = u32()
    size = u32()
    if pos + size > len(buf):
        raise ValueError(f"truncated Image: {size} data bytes, {len(buf) - pos} left")
    return sec, nanosec, height, width, encoding, step, view[pos : pos + size]


def _ignore(_msg: Any) -> None:
    """The callback of a subscription that is never spun (the live view takes its messages)."""


def take_pending(sub: Any, limit: int = 1000) -> list[Any]:
    """The messages (bytes for a raw subscription) waiting on ``sub``, oldest first, at most
    ``limit``: taken without an executor, as ``rclpy.wait_for_message`` does."""
    out: list[Any] = []
    with sub.handle:
        while len(out) < limit:
            got = sub.handle.take_message(sub.msg_type, sub.raw)
            if got is None:
                break
            out.append(got[0])
    return out


def world_view(msg: Any) -> WorldView:
    """A WorldView from a qcbrl_interfaces/WorldState message."""
    robots = []
    for r in msg.robots:
        q = r.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        robots.append(
            RobotPose(
                r.name,
                int(r.role),
                r.pose.position.x,
                r.pose.position.y,
                yaw,
                bool(r.controls_ball),
            )
        )
    p = msg.ball.position
    stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    return WorldView(stamp, (p.x, p.y, p.z), tuple(robots))


class LiveView:
    """The live view node: ROS topics in, Foxglove channels out (see the module docstring).

    Runs on ``context`` with its own foxglove Context and server, so that several can live in one
    process (tests). No executor: its own thread takes what arrived every :data:`POLL_PERIOD_S`
    (:func:`take_pending`), so that the messages of a fast loop (an explanation per decision)
    cost it one wake-up per period instead of one per message, each of which would compete for
    the GIL with the nodes beside it (docs/results/live_view.md).
    """

    def __init__(
        self,
        context: Any,
        port: int | None = DEFAULT_PORT,
        eopra: EopraConfig | None = None,
        mcap: str | None = None,
        node_name: str = "live_view",
    ) -> None:
        import foxglove
        from foxglove.channels import RawImageChannel, SceneUpdateChannel
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image
        from std_msgs.msg import String

        from qcbrl_core.config import load_config
        from qcbrl_interfaces.msg import CaseBaseStats, EpisodeStatus, WorldState
        from qcbrl_ros import qos

        self.eopra = eopra or load_config().eopra
        self.fox = foxglove.Context()
        self.server = None
        self.port = None
        if port is not None:
            self.server = foxglove.start_server(
                name="qcbrl", host="127.0.0.1", port=port, context=self.fox
            )
            self.port = self.server.port
        # --record DIR --scene: the scene channel (only) into an MCAP file.
        self.mcap = foxglove.open_mcap(mcap, context=self.fox) if mcap else None
        self.image_ch = RawImageChannel("/camera/image", context=self.fox)
        self.scene_ch = SceneUpdateChannel("/qcbrl/scene", context=self.fox)
        self.decision_ch = foxglove.Channel(
            "/qcbrl/decision", schema=DECISION_SCHEMA, context=self.fox
        )
        self.episode_ch = foxglove.Channel(
            "/qcbrl/episode", schema=EPISODE_SCHEMA, context=self.fox
        )
        self.lock = threading.Lock()
        self.goal_relation: int | None = None
        self.episode: dict[str, Any] = {"cases": 0, "episodes_learned": 0}
        self._last_scene: float | None = None  # sim time of the last scene
        # No parameter services (the node has none to serve and is never spun).
        self.node = Node(node_name, context=context, start_parameter_services=False)
        n = self.node
        # Deep enough for every world state and explanation of one period of a fast run (the
        # scene of a recording takes every world state: its sim-time throttle stays exact).
        backlog = QoSProfile(depth=POLL_BACKLOG, reliability=ReliabilityPolicy.RELIABLE)
        # (subscription, handler, only the newest of those taken); the scene needs the world
        # states and the explanations (the goal relation); the camera, episode and case-base
        # inputs only a server shows (a scene recorder without one does not subscribe, so the
        # sim bridge makes no preview for it)
        self._inputs = [
            (
                n.create_subscription(WorldState, names.WORLD_STATE, _ignore, backlog),
                self._on_world,
                False,
            ),
            (
                n.create_subscription(String, names.EXPLANATION, _ignore, backlog),
                self._on_explain,
                False,
            ),
        ]
        if self.server is not None:
            self._inputs += [
                (
                    n.create_subscription(
                        Image, names.CAMERA_PREVIEW, _ignore, qos.SENSOR, raw=True
                    ),
                    self._on_image,
                    True,
                ),
                (
                    n.create_subscription(EpisodeStatus, names.EPISODE, _ignore, qos.LATCHED_SUB),
                    self._on_episode,
                    False,
                ),
                (
                    n.create_subscription(CaseBaseStats, names.CASE_BASE, _ignore, qos.LATCHED),
                    self._on_stats,
                    True,
                ),
            ]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True, name="live view")
        self._thread.start()

    @property
    def thread_id(self) -> int:
        """The native id of the thread that takes and forwards the messages."""
        return int(self._thread.native_id or 0)

    def _poll(self) -> None:
        """Every :data:`POLL_PERIOD_S`: take what arrived on each input and handle it, until
        :meth:`close` or the context's shutdown."""
        context = self.node.context
        while not self._stop.wait(POLL_PERIOD_S) and context.ok():
            if not self._take_and_handle():
                return

    def _take_and_handle(self) -> bool:
        """Take what waits on each input and handle it; False once the context has shut down."""
        for sub, handler, newest in self._inputs:
            try:
                msgs = take_pending(sub)
            except Exception:  # noqa: BLE001  (the context shut down meanwhile)
                return False
            for msg in msgs[-1:] if newest else msgs:
                try:
                    handler(msg)
                except Exception as exc:  # noqa: BLE001  (one bad message, not the view)
                    self.node.get_logger().warning(
                        f"{sub.topic_name}: {type(exc).__name__}: {exc}",
                        throttle_duration_sec=5.0,
                    )
        return True

    def _on_world(self, msg: Any) -> None:
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        last = self._last_scene
        if last is not None and 0.0 <= stamp - last < SCENE_PERIOD_S:
            return  # (a stamp before the last one is a restarted sim: drawn at once)
        if not self.scene_ch.has_sinks():
            return
        self._last_scene = stamp
        with self.lock:
            relation = self.goal_relation
        world = world_view(msg)
        self.scene_ch.log(
            scene_update(scene_entities(world, self.eopra, relation), world.stamp),
            log_time=time.time_ns(),  # receive time, as the rosbag2 recorder stamps messages
        )

    def _on_image(self, raw: bytes) -> None:
        if not self.image_ch.has_sinks():
            return
        try:
            sec, nsec, height, width, encoding, step, data = image_from_cdr(raw)
        except ValueError as exc:
            self.node.get_logger().warning(
                f"{names.CAMERA_PREVIEW}: {exc}", throttle_duration_sec=5.0
            )
            return
        m = _m()
        self.image_ch.log(
            m.RawImage(
                timestamp=m.Timestamp(sec, nsec),
                frame_id="attacker/camera",
                width=width,
                height=height,
                encoding=encoding,
                step=step,
                data=bytes(data),
            )
        )

    def _on_explain(self, msg: Any) -> None:
        data = json.loads(msg.data)
        with self.lock:
            problem = data.get("problem") or []
            self.goal_relation = int(problem[0]) if problem else None
        if self.server is not None:
            self.decision_ch.log(data)

    def _episode_log(self) -> None:
        with self.lock:
            data = dict(self.episode)
        self.episode_ch.log(data)

    def _on_episode(self, msg: Any) -> None:
        with self.lock:
            self.episode.update(
                episode_id=int(msg.episode_id),
                state=STATES[msg.state] if msg.state < len(STATES) else str(msg.state),
                outcome=OUTCOMES[msg.outcome] if msg.outcome < len(OUTCOMES) else str(msg.outcome),
                near_miss=bool(msg.near_miss),
                decisions=int(msg.decisions),
            )
        self._episode_log()

    def _on_stats(self, msg: Any) -> None:
        with self.lock:
            self.episode.update(cases=int(msg.cases), episodes_learned=int(msg.episodes))
        self._episode_log()

    def close(self) -> None:
        """Stop polling (what arrived since the last poll is still handled: the end of a
        recorded scene) and serving; destroy the node."""
        self._stop.set()
        self._thread.join(timeout=5.0)
        if not self._thread.is_alive() and self.node.context.ok():
            self._take_and_handle()
        self.node.destroy_node()
        if self.server is not None:
            self.server.stop()
        if self.mcap is not None:
            self.mcap.close()


class FoxgloveClient:
    """A protocol-level Foxglove WebSocket client (``websockets``, subprotocol
    ``foxglove.sdk.v1``) on its own thread: it subscribes to every channel the server
    advertises and keeps the first payload and the message count per topic (tests, benches)."""

    def __init__(self, port: int, connect_timeout: float = 60.0) -> None:
        self.port = port
        self.advertised: dict[int, dict[str, Any]] = {}
        self.first: dict[str, bytes] = {}
        self.counts: dict[str, int] = {}
        self.error: str | None = None
        self._stop = threading.Event()
        self._subscribed = threading.Event()
        self._timeout = connect_timeout
        self._thread = threading.Thread(target=self._run, daemon=True, name="foxglove client")
        self._thread.start()

    def _run(self) -> None:
        import struct

        from websockets.sync.client import connect

        deadline = time.monotonic() + self._timeout
        ws = None
        while ws is None and not self._stop.is_set():
            try:
                ws = connect(f"ws://127.0.0.1:{self.port}", subprotocols=["foxglove.sdk.v1"])
            except OSError as exc:
                if time.monotonic() > deadline:
                    self.error = f"no server on 127.0.0.1:{self.port}: {exc}"
                    return
                time.sleep(0.2)
        if ws is None:
            return
        with ws:
            while not self._stop.is_set():
                try:
                    frame = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                except Exception:  # noqa: BLE001  (the server stopped)
                    return
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg.get("op") == "advertise":
                        new = [c for c in msg["channels"] if c["id"] not in self.advertised]
                        self.advertised.update({c["id"]: c for c in new})
                        subs = [{"id": c["id"], "channelId": c["id"]} for c in new]
                        ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                        self._subscribed.set()
                    continue
                if frame[0] != 1:  # 1: message data (subscription id, log time, payload)
                    continue
                sub_id, _ = struct.unpack_from("<IQ", frame, 1)
                topic = self.advertised[sub_id]["topic"]
                self.first.setdefault(topic, bytes(frame[13:]))
                self.counts[topic] = self.counts.get(topic, 0) + 1

    def wait_subscribed(self, timeout: float) -> bool:
        """Whether the client subscribed to the advertised channels within ``timeout``."""
        return self._subscribed.wait(timeout)

    def close(self) -> None:
        """Disconnect and end the thread."""
        self._stop.set()
        self._thread.join(timeout=5.0)


def main(args: list[str] | None = None) -> None:
    """``live_view_node [--ros-args -p port:=8765]``: the live view beside running nodes."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node

    context = Context()
    rclpy.init(args=args, context=context)
    probe = Node("live_view_args", context=context)
    port = int(probe.declare_parameter("port", DEFAULT_PORT).value)
    probe.destroy_node()
    view = None
    try:
        try:
            view = LiveView(context, port)
        except RuntimeError as exc:  # the port is taken, ...
            print(f"live_view_node: cannot serve on 127.0.0.1:{port}: {exc}", file=sys.stderr)
            sys.exit(2)
        print(f"live view on ws://127.0.0.1:{view.port} (open it in Foxglove)", flush=True)
        while context.ok():
            time.sleep(0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if view is not None:
            view.close()
        context.try_shutdown()


if __name__ == "__main__":
    main()
