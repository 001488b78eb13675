"""Before/after run of ``qcbrl bench perception``: two versions of the pipeline on the same frames.

Renders the bench's frames once (:func:`qcbrl_tools.benches.perception.humanoid_frames`, the same
seeds, conditions and degradations as ``qcbrl bench perception``), runs the pipeline of a git
revision (``--base``, extracted with ``git archive`` into a temporary package) and the working
tree's, interleaved frame by frame and ``--repeat`` times each (the order alternates), scores both
with the bench's own code and prints one JSON object: ``{"base": <bench JSON>, "new": <bench
JSON>, "repeats": {...}}``. Each side's ``ms_per_frame_median`` is the median over its repeats'
medians; ``repeats`` lists every repeat's wall and thread-CPU medians.

    MUJOCO_GL=egl .venv/bin/python scripts/perception_ab.py --frames 500 --base 671e02b > ab.json

Only the humanoid scene and ``--mount true`` (the bench's defaults).
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import math
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from qcbrl_perception.config import load_config
from qcbrl_perception.detector import Detector
from qcbrl_tools.benches import perception as bench
from qcbrl_tools.perception.degrade import CONDITIONS, condition_rng

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "src/qcbrl_perception/qcbrl_perception"


def load_base(ref: str, into: Path):
    """The pipeline of git revision ``ref`` as package ``qcbrl_perception_base``."""
    data = subprocess.run(
        ["git", "archive", ref, PACKAGE], cwd=ROOT, check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    pkg = into / "qcbrl_perception_base"
    (into / PACKAGE).rename(pkg)
    for py in pkg.glob("*.py"):
        text = py.read_text().replace("qcbrl_perception.", "qcbrl_perception_base.")
        py.write_text(
            text.replace("from qcbrl_perception import", "from qcbrl_perception_base import")
        )
    sys.path.insert(0, str(into))
    return {
        m: importlib.import_module(f"qcbrl_perception_base.{m}")
        for m in ("config", "detector", "geometry", "state")
    }


class Side:
    """One pipeline version: its detector, how it takes camera and pose, its tallies."""

    def __init__(self, detector, state, camera_type, mount_type, radius: float, names) -> None:
        self.detector, self.state = detector, state
        self.camera_type, self.mount_type, self.radius = camera_type, mount_type, radius
        self.tallies = {n: bench.Tally() for n in names}
        self.reps: list[list[float]] = []
        self.cpu: list[list[float]] = []

    def convert(self, frame):
        c, m = frame.camera, frame.mount
        camera = self.camera_type(c.fx, c.fy, c.cx, c.cy, c.width, c.height)
        mount = self.mount_type(m.height, m.pitch, m.yaw, m.offset_x, m.roll, m.offset_y)
        return camera, mount

    def run(self, image, camera, mount, rep: int):
        while len(self.reps) <= rep:
            self.reps.append([])
            self.cpu.append([])
        t0, c0 = time.perf_counter(), time.thread_time()
        detections = self.detector.detect(image, "rgb8", camera, mount)
        state = self.state.perceived_state(detections, self.radius)
        self.cpu[rep].append((time.thread_time() - c0) * 1e3)
        self.reps[rep].append((time.perf_counter() - t0) * 1e3)
        return detections, state

    def summary(self, frames: int, seed: int, stats) -> dict[str, object]:
        medians = [float(np.median(r)) for r in self.reps]
        out: dict[str, object] = {
            "ms_per_frame_median": float(np.median(medians)),
            "cpu_ms_per_frame_median": float(np.median([np.median(c) for c in self.cpu])),
            "frame_size": list(bench.FRAME_SIZE),
            "scene": "humanoid",
            "mount": "true",
            "frames": frames,
            "seed": seed,
            "conditions": {n: bench.summary(t) for n, t in self.tallies.items()},
        }
        for name in self.tallies:
            out["conditions"][name]["ms_per_frame_median"] = None  # timing: see repeats
        return out


def score(side: Side, frame, detections, state, name: str) -> None:
    tally = side.tallies[name]
    bench.score_frame(frame, detections, tally)
    both_full = all(t.full_view for t in frame.truth if t.kind == "goalpost")
    tally.goals_visible += bool(state.goal_visible and both_full)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=500)
    parser.add_argument("--seed", type=int, default=bench.MEASURE_SEED)
    parser.add_argument("--base", required=True, help="git revision of the 'before' pipeline")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs per frame and side")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    names = list(CONDITIONS)
    with tempfile.TemporaryDirectory() as tmp:
        base = load_base(args.base, Path(tmp))
        bcfg = base["config"].load_config()
        cfg = load_config()
        old = Side(
            base["detector"].Detector(bcfg),
            base["state"],
            base["geometry"].PinholeCamera,
            base["geometry"].CameraMount,
            bcfg.goalpost.radius,
            names,
        )
        import qcbrl_perception.geometry as geometry
        import qcbrl_perception.state as state_module

        new = Side(
            Detector(cfg),
            state_module,
            geometry.PinholeCamera,
            geometry.CameraMount,
            cfg.goalpost.radius,
            names,
        )
        stats: dict[str, list[float]] = {}
        common = [c for c in names if not CONDITIONS[c].scene]
        own = [c for c in names if CONDITIONS[c].scene]
        sources = [(common, bench.humanoid_frames(args.frames, args.seed, stats))]
        for name in own:
            seed = [args.seed, bench.DISTRACTOR_STREAM]
            sources.append(([name], bench.humanoid_frames(args.frames, seed, {}, distractor=True)))
        turn = 0
        for conditions, source in sources:
            for index, frame in enumerate(source):
                given = {id(s): s.convert(frame) for s in (old, new)}
                for name in conditions:
                    image = CONDITIONS[name].apply(
                        frame.image, condition_rng(args.seed, index, name)
                    )
                    for rep in range(args.repeat):
                        order = (old, new) if turn % 2 == 0 else (new, old)
                        turn += 1
                        for side in order:
                            detections, state = side.run(image, *given[id(side)], rep)
                            if rep == 0:
                                score(side, frame, detections, state, name)
    result = {
        "base": old.summary(args.frames, args.seed, stats),
        "new": new.summary(args.frames, args.seed, stats),
        "base_ref": args.base,
        "repeats": {
            side: {
                "ms_per_frame_median": [float(np.median(r)) for r in s.reps],
                "cpu_ms_per_frame_median": [float(np.median(c)) for c in s.cpu],
            }
            for side, s in (("base", old), ("new", new))
        },
    }
    result["new_over_base_cpu"] = (
        result["new"]["cpu_ms_per_frame_median"] / result["base"]["cpu_ms_per_frame_median"]
    )
    print(
        json.dumps(result, default=lambda v: None if isinstance(v, float) and math.isnan(v) else v)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
