"""``qcbrl bench perception``: accuracy and speed of the pipeline on rendered frames, clean and
degraded as a real camera degrades them.

Renders ``--frames`` random scenes, seeded, at the system's 426 x 240, and compares the
detections with the simulator's ground truth under every named condition of
:data:`qcbrl_tools.perception.degrade.CONDITIONS` (clean, sensor noise, JPEG, exposure, gamma, white
balance, motion blur, a mix of milder ones, a distractor object in the ball's colour). The image
conditions degrade the same rendered frames, each with its own seeded generator; the
``distractor`` condition renders frames of its own (a recoloured robot part in the scene).
``--scene humanoid`` (default): the sim bridge's OP3 world seen by the attacker's head camera
(:mod:`qcbrl_tools.perception.humanoid_scene`); the pipeline gets the camera pose that ``--mount``
says: ``config`` (the configured height and pitch: the node's fallback), ``imu`` (configured
height and offset, the frame's true orientation) or ``true`` (default: the head camera's pose, as
the sim bridge publishes it on ``camera/pose``). ``--scene synthetic``: box robots and a camera
of known pose (:mod:`qcbrl_tools.perception.synthetic_scene`; no distractor condition).

Seeds: the detector was tuned on frames of seeds 1 and 2 (``qcbrl perception tune`` defaults to
seed 1); the benchmark measures on seed 15 by default, scenes the detector was not tuned on.

Figures per condition (``conditions.<name>``):

- ``ball_found_rate``: share of the frames with the whole ball in view where a detection matches
  it; ``ball_distance_rel_err_median``: median |d - d*| / d* over those matches;
- ``ball_found_rate_edge_cut`` / ``ball_found_rate_occluded``: the same for a ball cut by the
  image border / partly hidden by another object (at least a quarter of its disc in view);
- ``bearing_err_median_deg``: median bearing error of the matched ball and goalpost detections;
- ``goalpost_recall``: share of the goalposts whose foot and width are in view and whose foot is
  not hidden (a ball or robot may touch it or hide the post above its foot) that were detected;
  ``goalpost_recall_foot_clear``: only those with nothing touching the foot in the image;
- ``false_ball_rate``: share of the frames without a visible ball that report one;
- ``false_detection_rate``: share of frames with at least one detection that matches no visible
  object of its class (or calls a post by the wrong side).

``ms_per_frame_median``: median wall-clock time of the pipeline alone (colour correction and
conversion, segmentation, geometry, state; not the rendering or the degradation), on one OpenCV
thread, over the frames of all conditions; ``cpu_ms_per_frame_median``: the same in the thread's
CPU time (less affected by other jobs on a shared machine).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np

from qcbrl_perception.config import load_config
from qcbrl_perception.detector import Detections, Detector, Placement, Side
from qcbrl_perception.geometry import CameraMount
from qcbrl_perception.state import perceived_state
from qcbrl_tools.perception.degrade import CONDITIONS, condition_rng

#: A detection matches a visible object when its bearing is this close [rad] ...
BEARING_GATE = math.radians(4.0)
#: ... and its distance is within this relative error.
DISTANCE_GATE = 0.35
#: Pixels an object needs in the frame to count as visible (below: no detection expected).
VISIBLE_PIXELS = 4
#: Frame sources: the real humanoid world, the synthetic box scene.
SCENES = ("humanoid", "synthetic")
#: The seed the benchmark measures on (the detector was tuned on seeds 1 and 2).
MEASURE_SEED = 15
#: The system's head-camera frame size (qcbrl_sim_bridge/data/sim_bridge.yaml).
FRAME_SIZE = (426, 240)
MOUNTS = ("config", "imu", "true")


@dataclass
class Tally:
    """Running sums of one condition."""

    ball_rel_err: list[float] = field(default_factory=list)
    bearing_err: list[float] = field(default_factory=list)
    ball_bearing_err: list[float] = field(default_factory=list)
    post_bearing_err: list[float] = field(default_factory=list)
    robot_rel_err: list[float] = field(default_factory=list)
    ms: list[float] = field(default_factory=list)
    cpu_ms: list[float] = field(default_factory=list)
    ball_full: int = 0
    ball_found: int = 0
    ball_partial: dict[str, int] = field(default_factory=lambda: {"edge": 0, "occluded": 0})
    ball_partial_found: dict[str, int] = field(default_factory=lambda: {"edge": 0, "occluded": 0})
    ball_free: int = 0
    false_ball: int = 0
    posts_in_view: int = 0  # foot and width in view, foot not hidden (may be touched)
    posts_found: int = 0
    posts_clear: int = 0  # ... and nothing touching the foot in the image
    posts_found_clear: int = 0
    goals_full: int = 0
    goals_visible: int = 0
    distractor_visible: int = 0
    false_frames: int = 0
    frames: int = 0


def _matches(truth, distance: float, bearing: float, slack: float = 0.0) -> bool:
    gate = BEARING_GATE + slack
    return (
        abs(_wrap(bearing - truth.bearing)) <= gate
        and abs(distance - truth.distance) <= DISTANCE_GATE * truth.distance
    )


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _score_ball(ball, detections: Detections, tally: Tally, max_ball_distance: float) -> bool:
    """Add the ball's figures; True when a reported ball matches nothing visible."""
    visible = ball is not None and ball.pixels >= VISIBLE_PIXELS
    false = any(not visible or not _matches(ball, d.distance, d.bearing) for d in detections.balls)
    if not visible:
        tally.ball_free += 1
        tally.false_ball += bool(detections.balls)
        return false
    matched = [d for d in detections.balls if _matches(ball, d.distance, d.bearing)]
    if ball.full_view and ball.distance <= max_ball_distance:
        tally.ball_full += 1
        if matched:
            tally.ball_found += 1
            d = matched[0]
            tally.ball_rel_err.append(abs(d.distance - ball.distance) / ball.distance)
            err = abs(_wrap(d.bearing - ball.bearing))
            tally.ball_bearing_err.append(err)
            tally.bearing_err.append(err)
    elif ball.partial in tally.ball_partial:
        tally.ball_partial[ball.partial] += 1
        tally.ball_partial_found[ball.partial] += bool(matched)
    return false


def score_frame(
    frame, detections: Detections, tally: Tally, max_ball_distance: float = math.inf
) -> None:
    """Compare one frame's detections with its ground truth and add to ``tally``."""
    truth = {t.name: t for t in frame.truth}
    false = _score_ball(truth.get("ball"), detections, tally, max_ball_distance)
    posts = {Side.LEFT: truth["post_left"], Side.RIGHT: truth["post_right"]}
    found = set()
    for det in detections.goalposts:
        candidates = [posts[det.side]] if det.side != Side.UNKNOWN else list(posts.values())
        hit = [
            t
            for t in candidates
            if t.pixels >= VISIBLE_PIXELS and _matches(t, det.distance, det.bearing)
        ]
        if not hit:
            false = True
            continue
        t = min(hit, key=lambda t: abs(_wrap(det.bearing - t.bearing)))
        found.add(t.name)
        if t.full_view:
            err = abs(_wrap(det.bearing - t.bearing))
            tally.post_bearing_err.append(err)
            tally.bearing_err.append(err)
    for t in posts.values():
        if t.full_view:
            tally.posts_in_view += 1
            tally.posts_found += t.name in found
        if t.full_view and t.foot_clear:
            tally.posts_clear += 1
            tally.posts_found_clear += t.name in found
    for det in detections.robots:
        t = truth.get(det.role.name.lower())
        if t is None or t.pixels < VISIBLE_PIXELS:
            false = True
            continue
        slack = det.angular_width / 2
        bearing_ok = abs(_wrap(det.bearing - t.bearing)) <= BEARING_GATE + slack
        if det.placed_by == Placement.UPPER_BOUND:
            ok = bearing_ok and det.distance >= (1 - DISTANCE_GATE) * t.distance
        elif det.placed_by == Placement.LOWER_BOUND:
            ok = bearing_ok and det.distance <= (1 + DISTANCE_GATE) * t.distance
        else:
            ok = _matches(t, det.distance, det.bearing, slack)
            if ok and t.full_view:
                tally.robot_rel_err.append(abs(det.distance - t.distance) / t.distance)
        false |= not ok
    distractor = truth.get("distractor")
    tally.distractor_visible += distractor is not None and distractor.pixels >= VISIBLE_PIXELS
    if posts[Side.LEFT].full_view and posts[Side.RIGHT].full_view:
        tally.goals_full += 1
    tally.false_frames += false
    tally.frames += 1


def _median(values: Sequence[float]) -> float | None:
    return float(np.median(values)) if len(values) else None


def _rate(hits: int, total: int) -> float | None:
    return hits / total if total else None


def _deg(values: Sequence[float]) -> float | None:
    return None if not len(values) else math.degrees(float(np.median(values)))


def summary(tally: Tally) -> dict[str, object]:
    """The figures of one condition (``None`` where nothing was there to measure)."""
    return {
        "ball_found_rate": _rate(tally.ball_found, tally.ball_full),
        "ball_distance_rel_err_median": _median(tally.ball_rel_err),
        "bearing_err_median_deg": _deg(tally.bearing_err),
        "goalpost_recall": _rate(tally.posts_found, tally.posts_in_view),
        "false_ball_rate": _rate(tally.false_ball, tally.ball_free),
        "ball_found_rate_edge_cut": _rate(
            tally.ball_partial_found["edge"], tally.ball_partial["edge"]
        ),
        "ball_found_rate_occluded": _rate(
            tally.ball_partial_found["occluded"], tally.ball_partial["occluded"]
        ),
        "false_detection_rate": _rate(tally.false_frames, tally.frames),
        "frames": tally.frames,
        "ball_frames_full_view": tally.ball_full,
        "ball_frames_edge_cut": tally.ball_partial["edge"],
        "ball_frames_occluded": tally.ball_partial["occluded"],
        "ball_free_frames": tally.ball_free,
        "ball_distance_rel_err_p90": float(np.percentile(tally.ball_rel_err, 90))
        if tally.ball_rel_err
        else None,
        "ball_bearing_err_median_deg": _deg(tally.ball_bearing_err),
        "goalpost_bearing_err_median_deg": _deg(tally.post_bearing_err),
        "goalposts_in_view": tally.posts_in_view,
        "goalpost_recall_foot_clear": _rate(tally.posts_found_clear, tally.posts_clear),
        "goal_state_recall": _rate(tally.goals_visible, tally.goals_full),
        "robot_distance_rel_err_median": _median(tally.robot_rel_err),
        "distractor_frames_visible": tally.distractor_visible,
        "ms_per_frame_median": _median(tally.ms),
    }


def humanoid_frames(
    count: int,
    seed: int,
    stats: dict[str, list[float]],
    size: tuple[int, int] = FRAME_SIZE,
    distractor: bool = False,
) -> Iterator[object]:
    """``count`` frames of random humanoid layouts (a frame whose attacker fell is redrawn).

    With ``distractor`` every frame also has a distractor
    (:func:`~qcbrl_tools.perception.humanoid_scene.random_distractor_layout`), else the layouts are
    :func:`~qcbrl_tools.perception.humanoid_scene.random_humanoid_layout`. Adds the true head-camera
    pose of each frame to ``stats`` (``height``, ``pitch``, ``roll``, ``yaw``, ``offset_x``,
    ``offset_y``) and counts the redrawn frames in ``stats["fallen"]``.
    """
    from qcbrl_tools.perception.humanoid_scene import (
        HumanoidSoccerScene,
        random_distractor_layout,
        random_humanoid_layout,
    )

    layouts = random_distractor_layout if distractor else random_humanoid_layout
    rng = np.random.default_rng(seed)
    with HumanoidSoccerScene(*size) as scene:
        made = 0
        while made < count:
            frame = scene.render(layouts(rng))
            if frame.fallen:
                stats.setdefault("fallen", []).append(1.0)
                continue
            m = frame.mount
            for key in ("height", "pitch", "roll", "yaw", "offset_x", "offset_y"):
                stats.setdefault(key, []).append(getattr(m, key))
            stats.setdefault("walking", []).append(float(frame.walking))
            made += 1
            yield frame


def synthetic_frames(
    count: int, seed: int, offsamples: int, size: tuple[int, int] = FRAME_SIZE
) -> Iterator[object]:
    """``count`` frames of random synthetic layouts (box robots, known camera mount)."""
    from qcbrl_tools.perception.synthetic_scene import SyntheticScene, random_layout

    rng = np.random.default_rng(seed)
    with SyntheticScene(*size, offsamples=offsamples) as scene:
        for _ in range(count):
            yield scene.render(random_layout(rng))


def frame_mount(frame, config_mount: CameraMount, mode: str) -> CameraMount:
    """The camera mount the pipeline is given for ``frame``.

    ``config``: the configured parameters (what a robot knows without a pose input); ``imu``:
    the configured height and offset with the frame's true camera orientation (what the torso
    IMU and the head joint encoders give through the robot's kinematic model); ``true``: the
    frame's exact camera pose.
    """
    if mode == "config":
        return config_mount
    if mode == "true":
        return frame.mount
    if mode == "imu":
        m = frame.mount
        return replace(config_mount, pitch=m.pitch, yaw=m.yaw, roll=m.roll)
    raise ValueError(f"unknown mount mode {mode!r} (known: {', '.join(MOUNTS)})")


#: The seed of the distractor condition's own frames is derived from the benchmark's seed.
DISTRACTOR_STREAM = 1


def _example_wanted(frame, name: str) -> bool:
    """A frame worth showing: the whole ball and a goalpost in view (and the distractor)."""
    truth = {t.name: t for t in frame.truth}
    ball = truth.get("ball")
    posts = any(t.kind == "goalpost" and t.full_view for t in frame.truth)
    ok = ball is not None and ball.full_view and posts
    if name == "distractor":
        d = truth.get("distractor")
        ok = ok and d is not None and d.pixels >= 40
    return ok


def _write_example(path: Path, image: np.ndarray, frame, detections, mount) -> None:
    from qcbrl_perception.geometry import View
    from qcbrl_tools.perception.tune import draw

    bgr = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    cv2.imwrite(str(path), draw(bgr, detections, View(frame.camera, mount)))


def run(
    frames: int,
    seed: int = MEASURE_SEED,
    max_ball_distance: float = math.inf,
    offsamples: int = 4,
    scene: str = "humanoid",
    mount: str = "true",
    conditions: Sequence[str] = tuple(CONDITIONS),
    detector: Detector | None = None,
    size: tuple[int, int] = FRAME_SIZE,
    examples: Path | None = None,
) -> dict[str, object]:
    """Render ``frames`` scenes of ``scene`` and return the benchmark's figures per condition.

    ``detector``: the pipeline to measure (default: ``Detector(load_config())``); ``examples``:
    a folder that gets one annotated PNG per condition (the first frame with the whole ball and
    a goalpost in view).
    """
    if scene not in SCENES:
        raise ValueError(f"unknown scene {scene!r} (known: {', '.join(SCENES)})")
    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        raise ValueError(f"unknown condition(s) {unknown} (known: {', '.join(CONDITIONS)})")
    if scene == "synthetic":
        conditions = [c for c in conditions if not CONDITIONS[c].scene]
        mount = "true"  # the synthetic scene's camera mount is exact by construction
    cv2.setNumThreads(1)
    config = load_config()
    detector = detector or Detector(config)
    tallies = {name: Tally() for name in conditions}
    stats: dict[str, list[float]] = {}
    sources: list[tuple[list[str], Iterator[object]]] = []
    common = [c for c in conditions if not CONDITIONS[c].scene]
    own = [c for c in conditions if CONDITIONS[c].scene]
    if scene == "humanoid":
        if common:
            sources.append((common, humanoid_frames(frames, seed, stats, size)))
        for name in own:
            stream = humanoid_frames(frames, [seed, DISTRACTOR_STREAM], {}, size, distractor=True)
            sources.append(([name], stream))
    else:
        sources.append((common, synthetic_frames(frames, seed, offsamples, size)))
    shown: set[str] = set()
    if examples is not None:
        examples.mkdir(parents=True, exist_ok=True)
    for names, source in sources:
        for index, frame in enumerate(source):
            given = frame_mount(frame, config.mount, mount)
            for name in names:
                image = CONDITIONS[name].apply(frame.image, condition_rng(seed, index, name))
                tally = tallies[name]
                t0, c0 = time.perf_counter(), time.thread_time()
                detections = detector.detect(image, "rgb8", frame.camera, given)
                state = perceived_state(detections, config.goalpost.radius)
                tally.cpu_ms.append((time.thread_time() - c0) * 1e3)
                tally.ms.append((time.perf_counter() - t0) * 1e3)
                score_frame(frame, detections, tally, max_ball_distance)
                both_full = all(t.full_view for t in frame.truth if t.kind == "goalpost")
                tally.goals_visible += bool(state.goal_visible and both_full)
                if examples is not None and name not in shown and _example_wanted(frame, name):
                    _write_example(examples / f"{name}.png", image, frame, detections, given)
                    shown.add(name)
    all_ms = [ms for t in tallies.values() for ms in t.ms]
    cpu_ms = [ms for t in tallies.values() for ms in t.cpu_ms]
    out: dict[str, object] = {
        "ms_per_frame_median": _median(all_ms),
        "ms_per_frame_p95": float(np.percentile(all_ms, 95)) if all_ms else None,
        "cpu_ms_per_frame_median": _median(cpu_ms),
        "frame_size": list(size),
        "scene": scene,
        "mount": mount,
        "frames": frames,
        "seed": seed,
        "conditions": {name: summary(t) for name, t in tallies.items()},
        "condition_descriptions": {name: CONDITIONS[name].description for name in tallies},
    }
    if stats:
        out["frames_redrawn_fallen"] = len(stats.pop("fallen", []))
        out["walking_share"] = float(np.mean(stats.pop("walking")))
        for key, values in stats.items():
            a = np.asarray(values)
            out[f"true_camera_{key}_mean"] = float(a.mean())
            out[f"true_camera_{key}_std"] = float(a.std())
        cm = config.mount
        out["config_camera_height_err_median"] = float(
            np.median(np.abs(np.asarray(stats["height"]) - cm.height))
        )
        out["config_camera_pitch_err_median_deg"] = math.degrees(
            float(np.median(np.abs(np.asarray(stats["pitch"]) - cm.pitch)))
        )
    return out


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from exc
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"frame size must be 16..4096 pixels, got {text!r}")
    return w, h


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``qcbrl bench perception``."""
    parser = argparse.ArgumentParser(
        prog="qcbrl bench perception", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--frames", type=int, default=500, help="frames to render (default 500)")
    parser.add_argument(
        "--seed",
        type=int,
        default=MEASURE_SEED,
        help=f"seed of the random scenes and degradations (default {MEASURE_SEED}; the detector "
        "was tuned on seeds 1 and 2)",
    )
    parser.add_argument(
        "--max-ball-distance",
        type=float,
        default=math.inf,
        help="count the whole-ball frames up to this distance [m] (default: all)",
    )
    parser.add_argument(
        "--scene",
        choices=SCENES,
        default="humanoid",
        help="humanoid: the sim bridge's OP3 world and head camera (default); synthetic: box "
        "robots and a camera of known pose",
    )
    parser.add_argument(
        "--mount",
        choices=MOUNTS,
        default="true",
        help="humanoid scene: camera pose given to the pipeline: config parameters, "
        "imu (configured height, per-frame orientation) or true (default: the pose the sim "
        "bridge publishes on camera/pose, as perception_node uses it)",
    )
    parser.add_argument(
        "--condition",
        action="append",
        choices=tuple(CONDITIONS),
        help="measure only this condition (repeatable; default: all)",
    )
    parser.add_argument(
        "--size",
        type=_size,
        default=FRAME_SIZE,
        help="frame size WIDTHxHEIGHT (default 426x240, the system's head camera)",
    )
    parser.add_argument(
        "--offsamples", type=int, default=4, help="MuJoCo multisampling (synthetic scene)"
    )
    parser.add_argument(
        "--examples", type=Path, help="write one annotated PNG per condition to this folder"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.frames < 1:
        parser.error("--frames must be at least 1")
    result = run(
        args.frames,
        args.seed,
        args.max_ball_distance,
        args.offsamples,
        args.scene,
        args.mount,
        args.condition or tuple(CONDITIONS),
        size=args.size,
        examples=args.examples,
    )
    if args.json:
        print(json.dumps(result))
        return 0
    conditions = result.pop("conditions")
    result.pop("condition_descriptions")
    for key, value in result.items():
        print(f"{key:36s} {value}")
    for name, figures in conditions.items():
        print(f"\n[{name}]")
        for key, value in figures.items():
            print(f"  {key:34s} {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
