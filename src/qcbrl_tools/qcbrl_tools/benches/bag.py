"""``qcbrl bench bag``: do record and play sustain the system's rates with zero loss?

One process publishes the system's topics at their real rates for ``--seconds`` (30 frames/s of
320 x 240 rgb8 images and camera info with sensor-data QoS, as the sim bridge; 100 Hz /clock;
20 Hz world state; 30 Hz detections and states; 2 Hz actions; latched episode status) while
``qcbrl bag record`` runs as a separate process; then ``qcbrl bag play`` (a separate process)
plays the bag back into raw subscriptions of this process. Every message is identified by a
digest of its bytes, so loss, duplicates, reordering and corruption are all counted.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from qcbrl_ros import names
from qcbrl_ros.bags.reader import BagReader
from qcbrl_ros.bags.reader import normalise_topic as absolute


@dataclass(frozen=True)
class Stream:
    """One benchmark topic: name, rate [Hz], QoS and a message factory (frame index -> msg)."""

    topic: str
    rate: float
    qos: Any
    make: Callable[[int], Any]


def _digest(data: bytes) -> bytes:
    """Digest of a CDR message padded with zeros to a multiple of 4 bytes.

    Fast DDS pads a payload that crosses processes to a multiple of 4 bytes, so a subscriber
    can take up to 3 zero bytes more than ``serialize_message`` made; the message is the same.
    """
    return hashlib.blake2b(data + b"\0" * (-len(data) % 4), digest_size=16).digest()


def _streams(width: int, height: int, rng: np.random.Generator) -> list[Stream]:
    from geometry_msgs.msg import Point
    from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import CameraInfo, Image

    from qcbrl_interfaces.msg import (
        Ball,
        Detections,
        EpisodeStatus,
        HighLevelAction,
        RobotState,
        SoccerState,
        WorldState,
    )

    reliable = QoSProfile(depth=10)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    base = rng.integers(0, 256, size=(height, width, 3), dtype=np.uint8)

    def stamp(msg: Any, i: int, rate: float) -> Any:
        ns = int(i * 1e9 / rate)
        msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 10**9, ns % 10**9
        return msg

    def image(i: int) -> Any:
        frame = np.roll(base, i, axis=1)
        msg = Image(height=height, width=width, encoding="rgb8", step=3 * width)
        msg.data = frame.tobytes()
        return stamp(msg, i, 30.0)

    def info(i: int) -> Any:
        msg = CameraInfo(height=height, width=width, distortion_model="plumb_bob")
        msg.k = [300.0, 0.0, width / 2, 0.0, 300.0, height / 2, 0.0, 0.0, 1.0]
        return stamp(msg, i, 30.0)

    def clock(i: int) -> Any:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = i // 100, (i % 100) * 10**7
        return msg

    def world(i: int) -> Any:
        msg = WorldState()
        msg.ball.position.x = 0.01 * i
        msg.robots = [RobotState(name=n, role=r) for n, r in (("a", 1), ("d", 2), ("g", 3))]
        return stamp(msg, i, 20.0)

    def detections(i: int) -> Any:
        msg = Detections(balls=[Ball(center=Point(x=1.0 + 0.001 * i), distance=1.0)])
        return stamp(msg, i, 30.0)

    def state(i: int) -> Any:
        return stamp(SoccerState(episode_id=1, decision_id=i, goal_distance=float(i)), i, 30.0)

    def action(i: int) -> Any:
        return stamp(HighLevelAction(episode_id=1, decision_id=i, action=i % 2), i, 2.0)

    def episode(i: int) -> Any:
        return stamp(EpisodeStatus(episode_id=i + 1, state=1), i, 0.2)

    return [
        Stream(absolute(names.CAMERA_IMAGE), 30.0, qos_profile_sensor_data, image),
        Stream(absolute(names.CAMERA_INFO), 30.0, qos_profile_sensor_data, info),
        Stream(absolute(names.CLOCK), 100.0, reliable, clock),
        Stream(absolute(names.WORLD_STATE), 20.0, reliable, world),
        Stream(absolute(names.DETECTIONS), 30.0, reliable, detections),
        Stream(absolute(names.PERCEPTION_STATE), 30.0, reliable, state),
        Stream(absolute(names.ACTION), 2.0, reliable, action),
        Stream(absolute(names.EPISODE), 0.2, latched, episode),
    ]


def _compare(sent: dict[str, list[bytes]], got: dict[str, list[bytes]]) -> dict[str, dict]:
    out = {}
    for topic, digests in sent.items():
        have = got.get(topic, [])
        out[topic] = {
            "sent": len(digests),
            "received": len(have),
            "lost": len(set(digests) - set(have)),
            "identical_in_order": have == digests,
        }
    return out


def _command(*args: str) -> list[str]:
    return [sys.executable, "-m", "qcbrl_core.cli", "bag", *args]


def main(argv: list[str]) -> int:
    """Entry point of ``qcbrl bench bag``."""
    p = argparse.ArgumentParser(prog="qcbrl bench bag", description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0, help="publishing time (default 60)")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    p.add_argument("--compress", action="store_true", help="record with zstd compression")
    p.add_argument("--keep", help="keep the bag here (default: a temporary folder)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile
    from rclpy.serialization import serialize_message

    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 80))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    tmp = tempfile.TemporaryDirectory(prefix="qcbrl-bench-bag-")
    bag = Path(args.keep) if args.keep else Path(tmp.name) / "bench"
    context = Context()
    rclpy.init(context=context)
    node = Node("qcbrl_bench_bag", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    streams = _streams(args.width, args.height, np.random.default_rng(args.seed))
    result: dict[str, Any] = {
        "seconds": args.seconds,
        "image": f"{args.width}x{args.height} rgb8",
        "storage": args.storage,
        "compress": args.compress,
    }
    try:
        # -- record ------------------------------------------------------------------------------
        pubs = {s.topic: node.create_publisher(type(s.make(0)), s.topic, s.qos) for s in streams}
        rec_cmd = _command("record", "--out", str(bag), "--storage", args.storage)
        rec_cmd += ["--topics", *pubs, "--status-period", "1000"]
        rec_cmd += ["--compress"] if args.compress else []
        recorder = subprocess.Popen(rec_cmd, env=env, stdout=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 30
        while not all(p.get_subscription_count() for p in pubs.values()):
            if time.monotonic() > deadline or recorder.poll() is not None:
                raise RuntimeError("the recorder did not subscribe to every topic within 30 s")
            time.sleep(0.05)
        sent: dict[str, list[bytes]] = {s.topic: [] for s in streams}
        sent_bytes = 0
        t0 = time.monotonic()
        late = 0.0
        next_i = {s.topic: 0 for s in streams}
        while True:
            now = time.monotonic() - t0
            if now >= args.seconds:
                break
            for s in streams:
                while next_i[s.topic] / s.rate <= now:
                    data = serialize_message(s.make(next_i[s.topic]))
                    pubs[s.topic].publish(data)
                    late = max(late, now - next_i[s.topic] / s.rate)
                    sent[s.topic].append(_digest(data))
                    sent_bytes += len(data)
                    next_i[s.topic] += 1
            time.sleep(0.002)
        for pub in pubs.values():
            pub.wait_for_all_acked()
        time.sleep(1.0)  # the recorder drains its queues
        recorder.send_signal(signal.SIGINT)
        recorder.communicate(timeout=120)
        if recorder.returncode != 0:
            raise RuntimeError(f"qcbrl bag record exited with {recorder.returncode}")
        result["published_mb_per_s"] = round(sent_bytes / args.seconds / 1e6, 2)
        result["publisher_max_lateness_s"] = round(late, 4)
        recorded: dict[str, list[bytes]] = {}
        with BagReader(bag) as reader:
            for m in reader.messages():
                recorded.setdefault(m.topic, []).append(_digest(m.data))
            result["bag_mb"] = round(reader.info().size_bytes / 1e6, 1)
        result["record"] = _compare(sent, recorded)
        for pub in pubs.values():
            node.destroy_publisher(pub)

        # -- play --------------------------------------------------------------------------------
        played: dict[str, list[bytes]] = {s.topic: [] for s in streams}
        for s in streams:
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_ALL,
                depth=1000,
                reliability=s.qos.reliability,
                durability=s.qos.durability,
            )
            node.create_subscription(
                type(s.make(0)),
                s.topic,
                lambda data, t=s.topic: played[t].append(_digest(data)),
                qos,
                raw=True,
            )
        t_play = time.monotonic()
        player = subprocess.Popen(
            _command("play", str(bag), "--require-subscribers", "--wait", "30"),
            env=env,
            stdout=subprocess.PIPE,
            text=True,
        )
        while player.poll() is None:
            executor.spin_once(timeout_sec=0.01)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        result["play_wall_s"] = round(time.monotonic() - t_play - 1.0, 1)
        result["play_exit"] = player.returncode
        result["play"] = _compare(recorded, played)
    finally:
        node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        context.try_shutdown()
        tmp.cleanup()
    lost = sum(v["lost"] for phase in ("record", "play") for v in result[phase].values())
    exact = all(v["identical_in_order"] for ph in ("record", "play") for v in result[ph].values())
    result["zero_loss"] = lost == 0 and exact and result["play_exit"] == 0
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        for phase in ("record", "play"):
            print(f"{phase}:")
            for topic, v in result[phase].items():
                print(
                    f"  {topic:<24} sent {v['sent']:>5} received {v['received']:>5} "
                    f"lost {v['lost']:>3} identical in order: {v['identical_in_order']}"
                )
        print(f"zero loss: {result['zero_loss']}")
    return 0 if result["zero_loss"] else 1
