"""``qcbrl perception tune``: the configured colour thresholds' masks as PNGs, and a fit of the
colour ranges to the frames.

For each frame (rendered with ``--render``, the camera images of a rosbag2 recording with
``--bag``, or the PNG/JPEG files of a folder with ``--images``) it writes ``frame_NNN.png``: the
image with the detections drawn on it, next to the raw mask of every enabled colour class (white:
in range) and its cleaned mask (after the morphology), so a user can see the HSV ranges of
``qcbrl_perception/data/perception.yaml`` at work on a camera's frames. With ``--fit`` it also fits
the field's
reference colour and the ball's and goalposts' ranges to the frames
(:mod:`qcbrl_tools.perception.calibrate`) and writes ``perception_fitted.yaml``: the parameter file
with the fitted values, ready for ``--config`` or the node's ``--params-file``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import yaml

from qcbrl_perception.config import (
    NODE_NAME,
    ConfigError,
    config_from_values,
    default_config_path,
    defaults,
    load_config,
    read_parameter_file,
)
from qcbrl_perception.detector import Detections, Detector
from qcbrl_perception.geometry import PinholeCamera, View
from qcbrl_perception.image_convert import ImageFormatError, convert_encoding, image_to_array
from qcbrl_perception.segmentation import to_hsv
from qcbrl_ros import names
from qcbrl_ros.bags.writer import BagError

#: BGR colours of the drawn detections.
_DRAW = {"ball": (0, 140, 255), "goalpost": (0, 230, 255), "robot": (255, 0, 255)}


def render_frames(
    count: int,
    seed: int,
    scene: str = "humanoid",
    mount: str = "config",
    config=None,
    conditions: tuple[str, ...] = ("clean",),
) -> Iterator[tuple[np.ndarray, str, PinholeCamera, object]]:
    """Random rendered frames: (image, encoding, camera, mount), each under every condition of
    ``conditions`` (:data:`qcbrl_tools.perception.degrade.CONDITIONS`; image conditions only).

    ``scene``: ``humanoid`` (the sim bridge's OP3 world and head camera at 426 x 240; the camera
    mount as ``qcbrl bench perception --mount`` gives it) or ``synthetic`` (box robots, exact
    mount).
    """
    from qcbrl_tools.benches.perception import frame_mount, humanoid_frames, synthetic_frames
    from qcbrl_tools.perception.degrade import CONDITIONS, condition_rng

    known = (config or load_config()).mount
    if scene == "humanoid":
        source = humanoid_frames(count, seed, {})
    else:
        source = synthetic_frames(count, seed, 4)
    for index, frame in enumerate(source):
        given = frame_mount(frame, known, mount) if scene == "humanoid" else frame.mount
        for name in conditions:
            image = CONDITIONS[name].apply(frame.image, condition_rng(seed, index, name))
            yield image, "rgb8", frame.camera, given


def image_files(
    folder: Path, count: int, fovy: float
) -> Iterator[tuple[np.ndarray, str, PinholeCamera, object]]:
    """The PNG and JPEG files of ``folder`` (sorted by name), bgr8, a pinhole camera of vertical
    field of view ``fovy`` [deg] and the configured camera pose."""
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg"))
    if not files:
        raise ValueError(f"{folder}: no .png or .jpg files")
    for path in files[:count]:
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError(f"{path}: not a readable image")
        yield image, "bgr8", PinholeCamera.from_fovy(fovy, image.shape[1], image.shape[0]), None


def bag_frames(
    path: Path, topic: str, count: int, camera: PinholeCamera | None
) -> Iterator[tuple[np.ndarray, str, PinholeCamera, object]]:
    """Camera images of a rosbag2 recording (:class:`~qcbrl_ros.bags.reader.BagReader`; MCAP
    or sqlite3 storage).

    Intrinsics come from the bag's ``camera_info`` topic next to ``topic`` when recorded, else
    from ``camera`` (a 43.3 degree field of view by default).

    Raises:
        BagError: not a readable bag, or a damaged message.
        ValueError: the bag has no ``topic``.
    """
    from qcbrl_ros.bags.reader import BagReader, deserialize, normalise_topic

    topic = normalise_topic(topic)
    info_topic = topic.rsplit("/", 1)[0] + "/camera_info"
    with BagReader(path) as reader:
        if topic not in reader.topics:
            raise ValueError(f"{path}: no topic {topic!r} (topics: {', '.join(reader.topics)})")
        wanted = [t for t in (topic, info_topic) if t in reader.topics]
        seen = 0
        for recorded in reader.messages(wanted):
            msg = deserialize(recorded)
            if recorded.topic == info_topic:
                camera = PinholeCamera.from_k(msg.k, msg.width, msg.height)
                continue
            image = image_to_array(msg)
            cam = camera or PinholeCamera.from_fovy(43.3, msg.width, msg.height)
            yield image, msg.encoding, cam, None
            seen += 1
            if seen >= count:
                return


def draw(image_bgr: np.ndarray, detections: Detections, view: View) -> np.ndarray:
    """The image with each detection's bearing line and distance label."""
    out = image_bgr.copy()
    cam = view.camera
    rot = view.mount.rotation()

    def pixel(x: float, y: float, z: float) -> tuple[int, int] | None:
        p = rot.T @ (np.array([x, y, z]) - view.origin)
        if p[2] <= 1e-6:
            return None
        return int(round(cam.fx * p[0] / p[2] + cam.cx)), int(round(cam.fy * p[1] / p[2] + cam.cy))

    items = [("ball", b.center, b.distance, "") for b in detections.balls]
    items += [("goalpost", g.base, g.distance, g.side.name[0]) for g in detections.goalposts]
    items += [("robot", r.center, r.distance, r.role.name[0]) for r in detections.robots]
    for kind, point, distance, tag in items:
        p = pixel(*point)
        if p is None:
            continue
        cv2.drawMarker(out, p, _DRAW[kind], cv2.MARKER_CROSS, 10, 1)
        cv2.putText(
            out,
            f"{tag}{distance:.2f}",
            (p[0] + 4, p[1] - 4),
            cv2.FONT_HERSHEY_PLAIN,
            0.8,
            _DRAW[kind],
            1,
        )
    return out


def sheet(image: np.ndarray, encoding: str, camera: PinholeCamera, mount, detector: Detector):
    """One PNG page: the annotated image, then each class's raw and cleaned mask below it."""
    bgr = convert_encoding(image, encoding, "bgr8")
    detections = detector.detect(image, encoding, camera, mount)
    view = View(camera, mount or detector.config.mount)
    masks = detector.masks(to_hsv(image, encoding))
    h, w = bgr.shape[:2]
    tiles = [draw(bgr, detections, view)]
    for name in masks.raw:
        for stage, mask in (("raw", masks.raw[name]), ("cleaned", masks.cleaned[name])):
            tile = cv2.cvtColor(mask, cv2.COLOR_GRAY2BGR)
            cv2.putText(tile, f"{name} {stage}", (4, 14), cv2.FONT_HERSHEY_PLAIN, 1, (0, 0, 255), 1)
            tiles.append(tile)
    cols = 3
    rows = math.ceil(len(tiles) / cols)
    page = np.zeros((rows * h, cols * w, 3), np.uint8)
    for i, tile in enumerate(tiles):
        r, c = divmod(i, cols)
        page[r * h : (r + 1) * h, c * w : (c + 1) * w] = tile
    return page, detections


def fitted_parameter_file(fit, config_path: Path | None) -> str:
    """The parameter file (ROS ``--params-file`` layout) of ``config_path`` (default: the
    repository's, else the defaults) with the fitted values in place."""
    path = config_path or default_config_path()
    values = defaults()
    if path is not None:
        values.update(read_parameter_file(path))
    values.update(fit.values())
    config_from_values(values)  # the fitted file must load
    tree: dict = {}
    for name, value in values.items():
        node = tree
        *parents, leaf = name.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    header = (
        "# Written by `qcbrl perception tune --fit`: the field's reference colour and the ball's\n"
        "# and goalposts' HSV ranges fitted to the frames; everything else as in "
        f"{path or 'the defaults'}.\n"
    )
    return header + yaml.safe_dump({NODE_NAME: {"ros__parameters": tree}}, sort_keys=False)


def fit_report(fit) -> str:
    """What the fit saw and changed, a few lines."""
    lines = [
        f"frames {fit.frames}; field reference colour (r, g, b) = "
        + ", ".join(f"{c:.1f}" for c in fit.field_rgb)
    ]
    for name in ("ball", "goalpost"):
        rng = fit.ranges.get(name)
        got = (
            f"H {rng.h_min}-{rng.h_max}, S {rng.s_min}-{rng.s_max}, V {rng.v_min}-{rng.v_max}"
            if rng
            else "kept (too few samples)"
        )
        lines.append(
            f"{name}: {fit.used[name]} detections, {fit.samples[name]} pixels; {got}; samples "
            f"inside the range {fit.inside_before[name]:.1%} before, "
            f"{fit.inside_after[name]:.1%} after"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``qcbrl perception tune``."""
    from qcbrl_tools.perception.degrade import CONDITIONS

    image_conditions = [name for name, c in CONDITIONS.items() if not c.scene]
    parser = argparse.ArgumentParser(
        prog="qcbrl perception tune", description=__doc__.split("\n")[0]
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--render", action="store_true", help="render random scenes")
    source.add_argument("--bag", type=Path, help="a rosbag2 recording with camera images")
    source.add_argument("--images", type=Path, help="a folder of PNG or JPEG frames")
    parser.add_argument("--out", type=Path, required=True, help="folder for the output")
    parser.add_argument("--frames", type=int, default=6, help="frames to read (default 6)")
    parser.add_argument(
        "--seed", type=int, default=1, help="seed of the rendered scenes (default 1, a tuning seed)"
    )
    parser.add_argument(
        "--scene",
        choices=("humanoid", "synthetic"),
        default="humanoid",
        help="--render: the OP3 world's head camera (default) or the synthetic box scene",
    )
    parser.add_argument(
        "--mount",
        choices=("config", "imu", "true"),
        default="config",
        help="--render --scene humanoid: camera pose given to the pipeline (see the bench)",
    )
    parser.add_argument(
        "--condition",
        action="append",
        choices=[*image_conditions, "all"],
        help="--render: degrade each frame so (repeatable; all: every image condition of the "
        "benchmark; default clean)",
    )
    parser.add_argument("--topic", default="/" + names.CAMERA_IMAGE, help="image topic in the bag")
    parser.add_argument(
        "--fovy", type=float, default=43.3, help="--images: vertical field of view [deg]"
    )
    parser.add_argument(
        "--config",
        type=Path,
        help="parameter file (default qcbrl_perception/data/perception.yaml)",
    )
    parser.add_argument(
        "--fit",
        action="store_true",
        help="fit the field colour and the ball's and posts' ranges; write perception_fitted.yaml",
    )
    parser.add_argument(
        "--sheets", type=int, help="mask sheets to write (default: every frame; 6 with --fit)"
    )
    args = parser.parse_args(argv)
    if args.frames < 1:
        parser.error("--frames must be at least 1")
    conditions = tuple(args.condition or ["clean"])
    if "all" in conditions:
        conditions = tuple(image_conditions)
    try:
        config = load_config(args.config)
        detector = Detector(config)
    except ConfigError as exc:
        print(f"qcbrl perception tune: {exc}", file=sys.stderr)
        return 2
    for given in (args.bag, args.images):
        if given is not None and not given.exists():
            print(f"qcbrl perception tune: no such file or folder {given}", file=sys.stderr)
            return 2
    if args.render:
        frames = render_frames(args.frames, args.seed, args.scene, args.mount, config, conditions)
    elif args.bag is not None:
        frames = bag_frames(args.bag, args.topic, args.frames, None)
    else:
        frames = image_files(args.images, args.frames, args.fovy)
    sheets = args.sheets if args.sheets is not None else (6 if args.fit else math.inf)
    args.out.mkdir(parents=True, exist_ok=True)
    written = 0
    kept = []
    try:
        for i, (image, encoding, camera, mount) in enumerate(frames):
            if args.fit:
                kept.append((image, encoding, camera, mount))
            if i >= sheets:
                continue
            page, detections = sheet(image, encoding, camera, mount, detector)
            path = args.out / f"frame_{i:03d}.png"
            cv2.imwrite(str(path), page)
            written += 1
            print(
                f"{path}: {len(detections.balls)} ball, {len(detections.goalposts)} goalposts, "
                f"{len(detections.robots)} robots"
            )
        if args.fit:
            from qcbrl_tools.perception.calibrate import fit_colours

            fit = fit_colours(kept, config)
            target = args.out / "perception_fitted.yaml"
            target.write_text(fitted_parameter_file(fit, args.config), encoding="utf-8")
            print(fit_report(fit))
            print(f"wrote {target}")
    except (ImageFormatError, ValueError, ConfigError, BagError) as exc:
        print(f"qcbrl perception tune: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {written} PNG(s) to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
