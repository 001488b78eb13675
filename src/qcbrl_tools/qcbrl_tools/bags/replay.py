"""Offline replays of a bag (no rclpy): perception over its images, a reasoner over its states.

- :func:`replay_perception` runs qcbrl_perception's pipeline (the same ``analyse_frame`` as
  perception_node) over every ``camera/image_raw`` frame with the latest ``camera/camera_info``,
  and compares the result with the recorded ``perception/detections`` of that frame and with
  the ground truth of ``sim/world_state`` (the objects' distance and bearing from the attacker).
  A frame's detections (and its ``camera/pose``) carry the frame's header stamp, but stamps
  repeat (two frames taken in one simulation period), so messages are paired by stamp *and*
  order: the k-th frame with stamp s gets the k-th detections with stamp s (the shared
  :class:`~qcbrl_ros.sync.StampSync`, FIFO per stamp, unbounded for the one pass over a bag).
  Frames without recorded detections and recorded detections without a frame are counted.
- :func:`replay_reasoner` runs a :class:`~qcbrl_reasoner.reasoner_core.Reasoner` with a saved
  case base (a copy: the file itself is never written) over the bag's ``referee/episode`` and
  ``perception/state`` and compares its decisions with the recorded ``reasoner/action``.
"""

from __future__ import annotations

import math
import shutil
import statistics
import tempfile
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from qcbrl_core.domains.soccer.rules import FieldGeometry
from qcbrl_ros.bags.reader import BagReader, deserialize
from qcbrl_ros.bags.writer import BagError
from qcbrl_ros.soccer_state import state_from_msg
from qcbrl_ros.sync import StampSync, Stream, stamp_ns

IMAGE = "camera/image_raw"
CAMERA_POSE = "camera/pose"
CAMERA_INFO = "camera/camera_info"
WORLD_STATE = "sim/world_state"
DETECTIONS = "perception/detections"
STATE = "perception/state"
ACTION = "reasoner/action"
EPISODE = "referee/episode"

#: Largest stamp difference between a frame and the world state used as its ground truth [s].
GROUND_TRUTH_GAP_S = 0.1
ROLE_NAMES = {0: "unknown", 1: "attacker", 2: "defender", 3: "goalkeeper"}
SIDE_NAMES = {0: "unknown", 1: "left", 2: "right"}


def find_topic(topics: Iterable[str], name: str) -> str | None:
    """The bag topic that is ``name`` in any namespace (``/ns/camera/image_raw``), if any."""
    for topic in sorted(topics):
        if topic == "/" + name or topic.endswith("/" + name):
            return topic
    return None


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


# -- perception ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Seen:
    """One detected object reduced to what is compared: class key and values."""

    key: str  # "ball", "goalpost:left", "robot:defender"
    distance: float
    bearing: float
    confidence: float
    position: tuple[float, float, float]


def _seen(detections: Any, position: Callable[[Any], Any]) -> list[Seen]:
    """Comparable objects of one frame's detections; ``position`` reads a point."""
    out = [
        Seen("ball", b.distance, b.bearing, b.confidence, position(b.center))
        for b in detections.balls
    ]
    out += [
        Seen(
            f"goalpost:{SIDE_NAMES.get(int(g.side), '?')}",
            g.distance,
            g.bearing,
            g.confidence,
            position(g.base),
        )
        for g in detections.goalposts
    ]
    out += [
        Seen(
            f"robot:{ROLE_NAMES.get(int(r.role), '?')}",
            r.distance,
            r.bearing,
            r.confidence,
            position(r.center),
        )
        for r in detections.robots
    ]
    return out


def seen_from_core(detections: Any) -> list[Seen]:
    """Comparable objects of a qcbrl_perception ``Detections`` (points as they are)."""
    return _seen(detections, lambda p: p)


def _xyz(p: Any) -> tuple[float, float, float]:
    return (float(p.x), float(p.y), float(p.z))


def seen_from_msg(msg: Any) -> list[Seen]:
    """Comparable objects of a recorded ``qcbrl_interfaces/Detections``."""
    return _seen(msg, _xyz)


def compare_seen(replayed: list[Seen], recorded: list[Seen]) -> tuple[bool, float, str]:
    """Whether two frames' detections are the same objects, the largest value difference, why.

    Objects are paired per class in order of bearing; the values are compared as float32 (the
    message precision). Returns ``(same_objects, max_difference, description)``.
    """
    a, b = Counter(s.key for s in replayed), Counter(s.key for s in recorded)
    if a != b:
        return False, math.inf, f"objects differ: replayed {dict(a)}, recorded {dict(b)}"
    worst = 0.0
    for key in a:
        ra = sorted((s for s in replayed if s.key == key), key=lambda s: s.bearing)
        rb = sorted((s for s in recorded if s.key == key), key=lambda s: s.bearing)
        for x, y in zip(ra, rb, strict=True):
            values = [
                (x.distance, y.distance),
                (x.bearing, y.bearing),
                (x.confidence, y.confidence),
            ]
            values += list(zip(x.position, y.position, strict=True))
            for u, v in values:
                worst = max(worst, abs(_f32(u) - _f32(v)))
    return True, worst, ""


def _f32(x: float) -> float:
    import numpy as np

    return float(np.float32(x))


def ground_truth_objects(world: Any, geometry: FieldGeometry | None = None) -> list[Seen]:
    """The objects the attacker could see, in its robot frame, from a WorldState message."""
    geometry = geometry or FieldGeometry()
    attacker = next((r for r in world.robots if int(r.role) == 1), None)
    if attacker is None:
        attacker = next((r for r in world.robots if r.name == "attacker"), None)
    if attacker is None:
        return []
    q = attacker.pose.orientation
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    ax, ay = attacker.pose.position.x, attacker.pose.position.y
    c, s = math.cos(-yaw), math.sin(-yaw)

    def local(key: str, x: float, y: float, z: float = 0.0) -> Seen:
        dx, dy = x - ax, y - ay
        lx, ly = c * dx - s * dy, s * dx + c * dy
        return Seen(key, math.hypot(lx, ly), math.atan2(ly, lx), 1.0, (lx, ly, z))

    out = [local("ball", world.ball.position.x, world.ball.position.y, world.ball.position.z)]
    (lx, ly), (rx, ry) = geometry.posts
    r = geometry.post_radius
    out += [local("goalpost:left", lx, ly + r), local("goalpost:right", rx, ry - r)]
    for robot in world.robots:
        if robot is not attacker:
            key = f"robot:{ROLE_NAMES.get(int(robot.role), '?')}"
            out.append(local(key, robot.pose.position.x, robot.pose.position.y))
    return out


@dataclass
class ErrorStats:
    """Distance and bearing errors of one object class against the ground truth."""

    distance: list[float] = field(default_factory=list)
    bearing: list[float] = field(default_factory=list)

    def line(self, key: str) -> str:
        """One summary line."""
        return (
            f"  {key:<20} n={len(self.distance):>4}  distance error median "
            f"{statistics.median(self.distance):.3f} m max {max(self.distance):.3f} m  bearing "
            f"error median {math.degrees(statistics.median(self.bearing)):.2f} deg max "
            f"{math.degrees(max(self.bearing)):.2f} deg"
        )


@dataclass
class PerceptionReplay:
    """The outcome of :func:`replay_perception`."""

    frames: int = 0
    analysed: int = 0
    problems: Counter = field(default_factory=Counter)
    recorded: int = 0
    compared: int = 0
    same: int = 0
    max_difference: float = 0.0
    mismatches: list[str] = field(default_factory=list)
    ground_truth: dict[str, ErrorStats] = field(default_factory=dict)
    ground_truth_frames: int = 0
    #: Analysed frames without recorded detections (perception skipped or dropped them).
    frames_without_detections: int = 0
    #: Recorded detections whose frame is not in the bag or could not be analysed here.
    unmatched_detections: int = 0

    @property
    def mismatched(self) -> int:
        """Frames whose replayed detections differ from the recorded ones."""
        return self.compared - self.same

    def summary(self) -> str:
        """Human-readable summary."""
        lines = [
            f"frames: {self.frames}, analysed: {self.analysed}, skipped: "
            f"{sum(self.problems.values())}"
            + (f" ({dict(self.problems)})" if self.problems else ""),
            f"recorded detections: {self.recorded}, compared: {self.compared}, identical: "
            f"{self.same}, different: {self.mismatched}, largest value difference: "
            f"{self.max_difference:.3g}",
            f"unmatched: {self.frames_without_detections} analysed frame(s) without recorded "
            f"detections, {self.unmatched_detections} recorded detection(s) without an analysed "
            "frame",
        ]
        lines += [f"  mismatch: {m}" for m in self.mismatches[:10]]
        if self.ground_truth:
            lines.append(f"against ground truth ({self.ground_truth_frames} frames):")
            lines += [s.line(k) for k, s in sorted(self.ground_truth.items())]
        return "\n".join(lines)


def replay_perception(
    bag: str | Path, config_path: str | Path | None = None, tolerance: float = 1e-4
) -> PerceptionReplay:
    """Run the perception pipeline over a bag's frames and compare (see the module docstring).

    Args:
        bag: the bag.
        config_path: perception parameters (default: qcbrl_perception/data/perception.yaml).
        tolerance: largest value difference of a frame still counted as identical.

    Raises:
        BagError: the bag is unreadable or has no camera/image_raw topic.
    """
    from qcbrl_perception.adapter import mount_from_pose_msg
    from qcbrl_perception.config import load_config
    from qcbrl_perception.detector import Detector
    from qcbrl_perception.frame_pipeline import analyse_frame, camera_from_info
    from qcbrl_perception.geometry import CameraModelError

    detector = Detector(load_config(config_path))
    out = PerceptionReplay()
    with BagReader(bag) as reader:
        image_t = find_topic(reader.topics, IMAGE)
        if image_t is None:
            raise BagError(f"bag {reader.path} has no {IMAGE} topic: nothing to replay")
        info_t = find_topic(reader.topics, CAMERA_INFO)
        world_t = find_topic(reader.topics, WORLD_STATE)
        det_t = find_topic(reader.topics, DETECTIONS)
        pose_t = find_topic(reader.topics, CAMERA_POSE)
        used = [t for t in (image_t, info_t, world_t, det_t, pose_t) if t]
        reader.check_types(used)
        # A frame's camera pose and recorded detections by stamp and order: the frames come
        # in the second pass and take theirs (the pose for every frame, as perception_node
        # pairs them; the detections for analysed frames only, as only those got some).
        by_stamp: StampSync[Any] = StampSync(
            [
                Stream(IMAGE),
                Stream(DETECTIONS, required=False),
                Stream(CAMERA_POSE, required=False),
            ],
            capacity=None,
        )
        worlds: list[tuple[int, Any]] = []
        if det_t or world_t or pose_t:
            for m in reader.messages([t for t in (det_t, world_t, pose_t) if t]):
                msg = deserialize(m)
                if m.topic == det_t:
                    by_stamp.add(DETECTIONS, stamp_ns(msg.header.stamp), seen_from_msg(msg))
                elif m.topic == pose_t:
                    try:
                        mount = mount_from_pose_msg(msg)
                    except CameraModelError:
                        mount = None  # the node, too, uses the configured mount for that frame
                    by_stamp.add(CAMERA_POSE, stamp_ns(msg.header.stamp), mount)
                else:
                    worlds.append((stamp_ns(msg.header.stamp), msg))
        worlds.sort(key=lambda w: w[0])
        camera, camera_problem = None, None
        for m in reader.messages([t for t in (image_t, info_t) if t]):
            msg = deserialize(m)
            if m.topic == info_t:
                try:
                    camera, camera_problem = camera_from_info(msg), None
                except CameraModelError as err:
                    camera, camera_problem = None, f"bad camera info: {err}"
                continue
            out.frames += 1
            stamp = stamp_ns(msg.header.stamp)
            mount = by_stamp.take(CAMERA_POSE, stamp)
            result = analyse_frame(msg, camera, detector, camera_problem, mount)
            if result.detections is None:
                out.problems[result.problem_kind or "unknown"] += 1
                continue
            out.analysed += 1
            seen = seen_from_core(result.detections)
            theirs = by_stamp.take(DETECTIONS, stamp)
            if theirs is None:
                out.frames_without_detections += 1
            else:
                out.compared += 1
                same, diff, why = compare_seen(seen, theirs)
                if same and diff <= tolerance:
                    out.same += 1
                else:
                    why = why or f"values differ by {diff:.3g}"
                    out.mismatches.append(f"frame {stamp / 1e9:.3f} s: {why}")
                if math.isfinite(diff):
                    out.max_difference = max(out.max_difference, diff)
            world = _nearest(worlds, stamp)
            if world is not None:
                out.ground_truth_frames += 1
                _add_ground_truth(out.ground_truth, seen, ground_truth_objects(world))
    recorded = by_stamp.stats(DETECTIONS)
    out.recorded = recorded.added
    out.unmatched_detections = recorded.waiting
    return out


def _nearest(worlds: list[tuple[int, Any]], stamp: int) -> Any | None:
    if not worlds:
        return None
    import bisect

    i = bisect.bisect_left([w[0] for w in worlds], stamp)
    best = min(
        (worlds[j] for j in (i - 1, i) if 0 <= j < len(worlds)), key=lambda w: abs(w[0] - stamp)
    )
    return best[1] if abs(best[0] - stamp) <= GROUND_TRUTH_GAP_S * 1e9 else None


def _add_ground_truth(stats: dict[str, ErrorStats], seen: list[Seen], truth: list[Seen]) -> None:
    for s in seen:
        candidates = [t for t in truth if t.key == s.key]
        if not candidates:
            continue
        t = min(candidates, key=lambda t: math.dist(t.position[:2], s.position[:2]))
        e = stats.setdefault(s.key, ErrorStats())
        e.distance.append(abs(s.distance - t.distance))
        e.bearing.append(abs(_wrap(s.bearing - t.bearing)))


# -- reasoner -----------------------------------------------------------------------------------
@dataclass
class ReasonerReplay:
    """The outcome of :func:`replay_reasoner`."""

    decisions: int = 0
    compared: int = 0
    agree: int = 0
    unanswered: int = 0
    rejected: list[str] = field(default_factory=list)
    disagreements: list[str] = field(default_factory=list)
    episodes: int = 0
    sources: Counter = field(default_factory=Counter)

    @property
    def disagreed(self) -> int:
        """Decisions whose action differs from the recorded one."""
        return self.compared - self.agree

    def summary(self) -> str:
        """Human-readable summary."""
        lines = [
            f"episodes ended: {self.episodes}, decisions: {self.decisions} "
            f"(sources {dict(self.sources)}), rejected states: {len(self.rejected)}",
            f"recorded actions compared: {self.compared}, same action: {self.agree}, "
            f"different: {self.disagreed}, without a recorded action: {self.unanswered}",
        ]
        lines += [f"  different: {d}" for d in self.disagreements[:10]]
        lines += [f"  rejected: {r}" for r in self.rejected[:5]]
        return "\n".join(lines)


ACTION_NAMES = {0: "DRIBBLE", 1: "SHOOT"}


def reasoner_config(
    case_base: Path, params_file: str | Path | None = None, seed: int | None = None
) -> Any:
    """The reasoner's configuration: reasoner_node's defaults, a parameters file, a case base."""
    from qcbrl_reasoner.reasoner_node import SCHEMA, config_from_params
    from qcbrl_ros.params import load_params_file

    given = load_params_file(params_file, SCHEMA.node_name) if params_file is not None else {}
    given["case_base_path"] = str(case_base)
    if seed is not None:
        given["seed"] = int(seed)
    return config_from_params(SCHEMA.check_all(given))  # checked as the node checks them


def replay_reasoner(
    bag: str | Path,
    case_base: str | Path,
    params_file: str | Path | None = None,
    seed: int | None = None,
) -> ReasonerReplay:
    """Run a reasoner over a bag's states and compare its actions (see the module docstring).

    Args:
        bag: the bag.
        case_base: the saved SQLite case base the recorded reasoner started from (it is copied;
            the file itself is never changed).
        params_file: reasoner parameters (default: reasoner_node's defaults).
        seed: the reasoner's seed (default: the parameters').

    Raises:
        BagError: unreadable bag, no perception/state topic.
        FileNotFoundError: no case base at ``case_base``.
    """
    from qcbrl_reasoner.reasoner_core import ActionChoice, Reasoner

    case_base = Path(case_base)
    if not case_base.is_file():
        raise FileNotFoundError(f"no case base at {case_base}")
    out = ReasonerReplay()
    with tempfile.TemporaryDirectory(prefix="qcbrl-replay-") as tmp, BagReader(bag) as reader:
        copy = Path(tmp) / case_base.name
        shutil.copyfile(case_base, copy)
        state_t = find_topic(reader.topics, STATE)
        if state_t is None:
            raise BagError(f"bag {reader.path} has no {STATE} topic: nothing to replay")
        action_t = find_topic(reader.topics, ACTION)
        episode_t = find_topic(reader.topics, EPISODE)
        reader.check_types([t for t in (state_t, action_t, episode_t) if t])
        recorded: dict[tuple[int, int], int] = {}
        if action_t:
            for m in reader.messages([action_t]):
                a = deserialize(m)
                recorded[(int(a.episode_id), int(a.decision_id))] = int(a.action)
        reasoner = Reasoner(reasoner_config(copy, params_file, seed))
        try:
            for m in reader.messages([t for t in (state_t, episode_t) if t]):
                msg = deserialize(m)
                if m.topic == episode_t:
                    if int(msg.state) == 1:
                        reasoner.on_episode_running(int(msg.episode_id))
                    elif int(msg.state) == 2:
                        result = reasoner.on_episode_ended(int(msg.episode_id), int(msg.outcome))
                        out.episodes += int(not hasattr(result, "reason"))
                    continue
                if int(msg.decision_id) == 0:
                    continue
                choice = reasoner.decide(state_from_msg(msg))
                if not isinstance(choice, ActionChoice):
                    out.rejected.append(choice.reason)
                    continue
                out.decisions += 1
                out.sources[choice.source] += 1
                key = (choice.episode_id, choice.decision_id)
                if key not in recorded:
                    out.unanswered += 1
                    continue
                out.compared += 1
                if recorded[key] == choice.action:
                    out.agree += 1
                else:
                    out.disagreements.append(
                        f"episode {key[0]} decision {key[1]}: replayed "
                        f"{ACTION_NAMES.get(choice.action, choice.action)} ({choice.source}), "
                        f"recorded {ACTION_NAMES.get(recorded[key], recorded[key])}"
                    )
        finally:
            reasoner.close()
    return out
