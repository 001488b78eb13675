"""``qcbrl bench loop``: decision latency through perception and the reasoner, and decision time.

* ``latency_ms_median_inprocess`` / ``latency_ms_median_processes``: wall time from publishing a
  camera frame (with its CameraInfo and ``sim/decision_point``) to receiving the reasoner's
  HighLevelAction for it, through perception_node and reasoner_node, in one process (as
  ``qcbrl system`` runs them: :class:`~qcbrl_bringup.system.InProcessNodes`, one
  SingleThreadedExecutor per node) and with each node in its own process. The frame is a synthetic
  head-camera view of the goal (``qcbrl_tools.perception.synthetic_scene``), so perception finds it.
* ``decision_ms_median_10k``: the agent's decision (Retrieve + Reuse, Algorithms 3 and 5) with
  10,000 cases. The HFO problem space has only 1,764 distinct problems (and a case base holds one
  case per problem), so this uses three full EOPRA slots (117,649 problems); the reasoner's own
  decision (validation, QWD, Retrieve, Reuse) with every HFO problem stored is
  ``decision_ms_median_hfo_full``.

* ``--foxglove``: the in-process latency also with the live view beside the nodes and a Foxglove
  client subscribed to all its channels, in interleaved pairs without/with
  (``--foxglove-rounds``): ``foxglove_latency_ratio`` (issue 17's target: <= 1.2). The probe
  publishes ``camera/preview`` after each frame as the sim bridge does
  (:class:`qcbrl_ros.preview.PreviewPublisher`: only while subscribed, at most 10 per second),
  which is what the live view shows. ``foxglove_view_cpu_us_per_decision``: the CPU time the
  live view's thread and the Foxglove server's threads ran per decision (Linux), a figure the
  load of a shared machine moves much less than the latency.

Targets (issue 7): <= 15 ms, <= 25 ms and <= 1 ms.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from qcbrl_ros import names
from qcbrl_ros.node import spin_quietly

ROLE_SCENE = {"defender": (2.6, -0.5, math.pi), "goalkeeper": (4.2, 0.3, math.pi)}


def decision_times(n_cases: int, queries: int, seed: int) -> dict[str, float]:
    """Median decision times (ms) of the agent with ``n_cases`` cases and of the reasoner."""
    from qcbrl_core.agents import AgentParams, Observation, make_agent
    from qcbrl_core.cbr.case_base import CaseBase
    from qcbrl_core.cbr.similarity import ProblemSpace
    from qcbrl_core.qualitative import full_cnd
    from qcbrl_reasoner.reasoner_core import Reasoner, ReasonerConfig, StateInput

    rng = np.random.default_rng(seed)
    cnd = full_cnd()
    space = ProblemSpace.uniform(cnd, 3)
    cb = CaseBase(space, capacity=n_cases)
    codes = rng.choice(cnd.size**3, size=n_cases, replace=False)
    for code in codes:
        problem = np.unravel_index(int(code), (cnd.size,) * 3)
        cb.insert([int(x) for x in problem], int(rng.integers(2)))
    agent = make_agent("qcbrl", space, 2, AgentParams(), rng, case_base=cb)
    agent.begin_episode()
    problems = rng.integers(0, cnd.size, size=(queries, 3))
    times = []
    for p in problems:
        obs = Observation(tuple(int(x) for x in p))
        t = time.perf_counter()
        agent.act(obs)
        times.append(time.perf_counter() - t)

    reasoner = Reasoner(ReasonerConfig(seed=seed))
    full = reasoner.case_base
    for problem in itertools.product(*(range(c.size) for c in reasoner.space.cnds)):
        full.insert(list(problem), int(rng.integers(2)))
    r_times = []
    for i in range(queries):
        if i % 50 == 0:
            reasoner.on_episode_running(i // 50 + 1)
        s = StateInput(
            i // 50 + 1,
            i % 50 + 1,
            True,
            float(rng.uniform(0.2, 6.0)),
            float(rng.uniform(-3.1, 3.1)),
            float(rng.uniform(0.0, 1.0)),
            float(rng.uniform(0.2, 6.0)),
            float(rng.uniform(-3.1, 3.1)),
            True,
            True,
        )
        t = time.perf_counter()
        reasoner.decide(s)
        r_times.append(time.perf_counter() - t)
    return {
        "decision_ms_median_10k": 1e3 * float(np.median(times)),
        "decision_cases_10k": len(cb),
        "decision_ms_median_hfo_full": 1e3 * float(np.median(r_times)),
        "decision_cases_hfo_full": len(full),
    }


def synthetic_frame() -> tuple[np.ndarray, Any]:
    """A head-camera frame of the goal with a keeper and a defender, and its camera."""
    from qcbrl_tools.perception.synthetic_scene import Layout, SyntheticScene

    with SyntheticScene(320, 240) as scene:
        frame = scene.render(
            Layout(
                camera_xy=(0.5, 0.0),
                camera_yaw=0.0,
                camera_height=0.45,
                camera_pitch=0.4363,
                ball=(0.8, 0.0),
                robots=dict(ROLE_SCENE),
            )
        )
    return frame.image, frame.camera


class LoopProbe:
    """Publishes frames and decision points and times the answers (lockstep: one at a time)."""

    def __init__(self, context: Any, image: np.ndarray, camera: Any) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from sensor_msgs.msg import CameraInfo, Image

        from qcbrl_interfaces.msg import DecisionPoint, EpisodeStatus, HighLevelAction
        from qcbrl_ros import qos
        from qcbrl_ros.preview import PreviewPublisher

        reliable, latched = qos.RELIABLE, qos.LATCHED
        self.node = Node("bench_loop", context=context)
        n = self.node
        self.image_pub = n.create_publisher(Image, names.CAMERA_IMAGE, qos.SENSOR)
        self.preview = PreviewPublisher(n)
        self.frame = image
        self.info_pub = n.create_publisher(CameraInfo, names.CAMERA_INFO, qos.SENSOR)
        self.dp_pub = n.create_publisher(DecisionPoint, names.DECISION_POINT, reliable)
        self.status_pub = n.create_publisher(EpisodeStatus, names.EPISODE, latched)
        n.create_subscription(HighLevelAction, names.ACTION, self._on_action, reliable)
        self._types = (Image, CameraInfo, DecisionPoint, EpisodeStatus)
        h, w, _ = image.shape
        self.image = Image(height=h, width=w, encoding="rgb8", is_bigendian=0, step=3 * w)
        self.image.data = image.tobytes()
        self.info = CameraInfo(height=h, width=w, distortion_model="plumb_bob")
        self.info.d = [0.0] * 5
        self.info.k = [camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0]
        self.info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        fx, fy, cx, cy = camera.fx, camera.fy, camera.cx, camera.cy
        self.info.p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
        self.got = threading.Event()
        self.waiting_for = 0
        self.received_at = 0.0
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(n)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        spin_quietly(self.executor)

    def _on_action(self, msg: Any) -> None:
        if msg.decision_id == self.waiting_for:
            self.received_at = time.perf_counter()
            self.got.set()

    def wait_wired(self, timeout: float) -> bool:
        """Wait until perception and the reasoner are matched with the probe."""
        n = self.node
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if (
                self.image_pub.get_subscription_count() >= 1
                and self.dp_pub.get_subscription_count() >= 1
                and n.count_publishers(names.ACTION) >= 1
                and self.status_pub.get_subscription_count() >= 1
                and n.count_subscribers(names.PERCEPTION_STATE) >= 1
            ):
                return True
            time.sleep(0.05)
        return False

    def measure(self, samples: int, warmup: int, timeout: float = 3.0) -> tuple[list[float], int]:
        """Latencies (ms) of ``samples`` decisions after ``warmup``; also the number lost."""
        _, _, DecisionPoint, EpisodeStatus = self._types  # noqa: N806
        self.status_pub.publish(EpisodeStatus(episode_id=1, state=EpisodeStatus.STATE_RUNNING))
        time.sleep(0.5)
        latencies, lost = [], 0
        for i in range(1, warmup + samples + 1):
            stamp = self.node.get_clock().now().to_msg()
            stamp.sec, stamp.nanosec = i, 0
            self.image.header.stamp = self.info.header.stamp = stamp
            dp = DecisionPoint(episode_id=1, decision_id=i)
            dp.header.stamp = stamp
            self.waiting_for = i
            self.got.clear()
            t = time.perf_counter()
            self.dp_pub.publish(dp)
            self.info_pub.publish(self.info)
            self.image_pub.publish(self.image)
            self.preview.publish(self.frame, self.image.header)
            if self.got.wait(timeout):
                if i > warmup:
                    latencies.append(1e3 * (self.received_at - t))
            else:
                lost += 1
        return latencies, lost

    def close(self) -> None:
        """Stop spinning, wait for the spin thread (one left inside rclpy at interpreter exit
        aborts the process), destroy the probe node."""
        self.executor.shutdown(timeout_sec=1.0)
        self._thread.join(timeout=5.0)
        self.node.destroy_node()


def view_thread_ids(view: Any) -> list[int]:
    """The threads of this process that do the live view's work: its own (taking the ROS
    messages, encoding them) and the Foxglove server's (foxglove-sdk's tokio runtime, sending)."""
    ids = [view.thread_id]
    task = Path("/proc/self/task")
    if task.is_dir():
        for tid in task.iterdir():
            try:
                if (tid / "comm").read_text().startswith("tokio"):
                    ids.append(int(tid.name))
            except OSError:
                continue
    return ids


def threads_cpu_ns(ids: list[int]) -> int:
    """The CPU time the threads ``ids`` of this process have run [ns] (Linux's schedstat; 0
    where it is missing)."""
    total = 0
    for tid in ids:
        try:
            total += int(Path(f"/proc/self/task/{tid}/schedstat").read_text().split()[0])
        except (OSError, ValueError, IndexError):
            continue
    return total


def loop_latency(
    processes: bool,
    samples: int,
    warmup: int,
    domain_id: int,
    foxglove: int | None = None,
) -> dict[str, Any]:
    """Median decision latency (ms) through perception and the reasoner.

    With ``foxglove`` (a port), in one process: the live view runs beside the nodes
    (:class:`~qcbrl_bringup.live_view.LiveView`) with a client subscribed to all its channels,
    so that every frame and decision is also encoded and sent over its WebSocket.
    """
    import rclpy
    from rclpy.context import Context

    from qcbrl_bringup.nodes import PERCEPTION, REASONER
    from qcbrl_bringup.system import InProcessNodes, NodeSpec, process_command

    image, camera = synthetic_frame()
    specs = [
        NodeSpec.of(PERCEPTION),
        NodeSpec.of(REASONER, {"case_base_path": "", "seed": 0}),
    ]
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    procs: list[subprocess.Popen] = []
    nodes = None
    probe = None
    view = None
    client = None
    try:
        if processes:
            for spec in specs:
                procs.append(
                    subprocess.Popen(
                        process_command(spec, print),
                        env=dict(os.environ),
                        stdout=subprocess.DEVNULL,
                        stderr=subprocess.DEVNULL,
                    )
                )
        else:
            nodes = InProcessNodes(specs, context, print)
        if foxglove is not None:
            from qcbrl_bringup.live_view import FoxgloveClient, LiveView

            view = LiveView(context, foxglove)
            client = FoxgloveClient(view.port)
            if not client.wait_subscribed(30.0):
                raise RuntimeError(f"no Foxglove client subscribed on port {view.port}")
        probe = LoopProbe(context, image, camera)
        if not probe.wait_wired(60.0):
            raise RuntimeError("perception and reasoner did not come up in 60 s")
        view_threads = view_thread_ids(view) if view is not None else []
        cpu0 = threads_cpu_ns(view_threads)
        latencies, lost = probe.measure(samples, warmup)
        view_cpu_ns = threads_cpu_ns(view_threads) - cpu0
    finally:
        if client is not None:
            client.close()
        if view is not None:
            view.close()
        if probe is not None:
            probe.close()
        if nodes is not None:
            nodes.close()
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        context.try_shutdown()
    if not latencies:
        raise RuntimeError(
            f"no action came back for any of {samples} frames (perception found no goal?)"
        )
    out = {
        "median": float(np.median(latencies)),
        "p90": float(np.percentile(latencies, 90)),
        "samples": len(latencies),
        "lost": lost,
        "latencies": latencies,
    }
    if client is not None:
        out["foxglove_messages"] = dict(sorted(client.counts.items()))
        out["view_cpu_ms"] = view_cpu_ns / 1e6
    return out


def foxglove_comparison(args: argparse.Namespace, domain: int) -> dict[str, Any]:
    """In-process latency without and with the live view, in ``args.foxglove_rounds``
    interleaved pairs (on a shared machine the load drifts between runs): the medians over all
    samples of each kind, their ratio, each pair's ratio of medians (how much the load drifts)
    and the messages the Foxglove client received."""
    base: list[float] = []
    fox: list[float] = []
    pairs: list[float] = []
    view_cpu_ms = 0.0
    messages: dict[str, int] = {}
    for _ in range(args.foxglove_rounds):
        without = loop_latency(False, args.samples, args.warmup, domain)
        run = loop_latency(False, args.samples, args.warmup, domain, args.foxglove)
        base += without["latencies"]
        fox += run["latencies"]
        pairs.append(round(run["median"] / without["median"], 3))
        view_cpu_ms += run["view_cpu_ms"]
        for topic, n in run["foxglove_messages"].items():
            messages[topic] = messages.get(topic, 0) + n
    return {
        "foxglove_rounds": args.foxglove_rounds,
        "latency_ms_median_inprocess_without_foxglove": float(np.median(base)),
        "latency_ms_median_inprocess_foxglove": float(np.median(fox)),
        "latency_ms_p90_inprocess_foxglove": float(np.percentile(fox, 90)),
        "foxglove_latency_ratio": float(np.median(fox) / np.median(base)),
        "foxglove_pair_ratios": pairs,
        "foxglove_view_cpu_us_per_decision": 1e3
        * view_cpu_ms
        / (args.foxglove_rounds * (args.samples + args.warmup)),
        "foxglove_messages": dict(sorted(messages.items())),
    }


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``qcbrl bench loop``."""
    p = argparse.ArgumentParser(prog="qcbrl bench loop", description=__doc__.split("\n")[0])
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--samples", type=int, default=100, help="timed decisions per set-up")
    p.add_argument("--warmup", type=int, default=10)
    p.add_argument("--queries", type=int, default=5000, help="timed decisions with 10k cases")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--domain-id", type=int, default=None)
    p.add_argument(
        "--dds-shared-memory",
        action="store_true",
        help="Fast DDS with shared memory (rmw's LOCALHOST) instead of the system's loopback UDP",
    )
    p.add_argument(
        "--foxglove",
        type=int,
        nargs="?",
        const=0,
        default=None,
        metavar="PORT",
        help="also measure in one process with the live view and a subscribed Foxglove client "
        "(PORT, default any free one): latency_ms_median_inprocess_foxglove and the ratio",
    )
    p.add_argument(
        "--foxglove-rounds",
        type=int,
        default=3,
        metavar="N",
        help="with --foxglove: interleaved without/with pairs (default 3)",
    )
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    if args.foxglove_rounds < 1:
        p.error("--foxglove-rounds must be >= 1")
    domain = args.domain_id if args.domain_id is not None else 101 + os.getpid() % 100
    from qcbrl_bringup.system import ROS_ENV_KEYS, dds_description, ros_environment

    # The DDS settings of `qcbrl system` on this host (UDP on loopback unless shared memory).
    env = ros_environment(
        domain, Path("ros2_ws/log/ros").resolve(), "LOCALHOST", args.dds_shared_memory
    )
    os.environ.update({k: env[k] for k in ROS_ENV_KEYS if k in env})
    result: dict[str, Any] = {"dds": dds_description(env)}
    result.update(decision_times(10_000, args.queries, args.seed))
    inproc = loop_latency(False, args.samples, args.warmup, domain)
    procs = loop_latency(True, args.samples, args.warmup, domain)
    if args.foxglove is not None:
        result.update(foxglove_comparison(args, domain))
    result.update(
        latency_ms_median_inprocess=inproc["median"],
        latency_ms_p90_inprocess=inproc["p90"],
        latency_ms_median_processes=procs["median"],
        latency_ms_p90_processes=procs["p90"],
        latency_samples=inproc["samples"] + procs["samples"],
        latency_lost=inproc["lost"] + procs["lost"],
    )
    targets = {
        "latency_ms_median_inprocess": 15.0,
        "latency_ms_median_processes": 25.0,
        "decision_ms_median_10k": 1.0,
    }
    result["targets_met"] = all(result[k] <= v for k, v in targets.items())
    if args.json:
        print(
            json.dumps(
                {k: round(v, 4) if isinstance(v, float) else v for k, v in result.items()}, indent=1
            )
        )
    else:
        for k, v in result.items():
            target = f" (target <= {targets[k]:g})" if k in targets else ""
            print(f"{k:32} {v:.3f}{target}" if isinstance(v, float) else f"{k:32} {v}")
    return 0 if result["targets_met"] else 1


if __name__ == "__main__":
    sys.exit(main())
