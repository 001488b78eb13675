"""``qcbrl system``: the four nodes playing and learning the humanoid case study (section 5.1.3).

Starts sim_bridge_node, perception_node (or, with ``--fidelity fast``, the ground-truth state
publisher: that fidelity has no camera), reasoner_node and referee_node, in one process (the
default, like a component container: each node on its own SingleThreadedExecutor thread,
:class:`InProcessNodes`) or as four OS processes (``--processes``), on an isolated ROS domain
with discovery and data on this host only by default (UDP on loopback, :func:`ros_environment`;
an exported ``ROS_AUTOMATIC_DISCOVERY_RANGE``, or ``--discovery-range``, widens it:
docs/design/system.md). It asks the referee
for the episodes, shows a progress bar and one line per episode, and ends with the paper-style
summary; ``summary.json``, ``episodes.csv`` and the case base are written under ``--out``.
``--record DIR`` records the system's topics into a rosbag2 (MCAP, zstd) bag while it plays.
Episodes ended by the referee's watchdog (``EpisodeStatus.end_reason`` END_WATCHDOG) are marked
and counted (``watchdog_endings``): OUT_OF_TIME by the rules and a stalled loop are told apart.

Example: ``qcbrl system --scenario 1v2 --episodes 10 --out results/run`` (``make run``).
"""

from __future__ import annotations

import argparse
import collections
import csv
import json
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable, Collection
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from qcbrl_bringup.learning_curve import learning_curve, save_png, text_plot
from qcbrl_bringup.nodes import NodeEntry, system_nodes
from qcbrl_core.config import data_file
from qcbrl_reasoner.reasoner_core import METHODS
from qcbrl_ros import names, qos
from qcbrl_ros.node import spin_quietly
from qcbrl_ros.params import ParamError, flatten, load_params_file

OUTCOMES = {1: "GOAL", 2: "CAPTURED_BY_DEFENSE", 3: "OUT_OF_BOUNDS", 4: "OUT_OF_TIME"}
#: summary.json keys (issue 7) and the outcome each one counts.
SUMMARY_KEYS = ("episodes", "goals", "out_of_bounds", "near_misses", "captured", "out_of_time")
#: How long a recording waits for its subscriptions to match the system's publishers [s].
RECORD_READY_TIMEOUT = 10.0
#: Values of ROS_AUTOMATIC_DISCOVERY_RANGE (rmw); LOCALHOST is the system's default.
DISCOVERY_RANGES = ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT")
#: qcbrl's Fast DDS profile for "this host only": UDP on the loopback interface, no shared memory.
#: rmw_fastrtps's own LOCALHOST range always adds the shared-memory transport, and over shared
#: memory a node that hung (SIGSTOP) and was killed and started again can stay deaf to every
#: request (eProsima/Fast-DDS#5053; docs/results/reliability.md, "Node restarts and shared memory").
LOCALHOST_UDP_PROFILE = data_file("qcbrl_bringup", "fastdds/localhost_udp.xml")
#: The environment variables a system sets for its nodes and its own monitor.
ROS_ENV_KEYS = (
    "ROS_DOMAIN_ID",
    "ROS_AUTOMATIC_DISCOVERY_RANGE",
    "FASTDDS_BUILTIN_TRANSPORTS",
    "FASTRTPS_DEFAULT_PROFILES_FILE",
    "ROS_LOG_DIR",
    "MUJOCO_GL",
)
#: ``--record DIR --scene``: the live view's scene, an MCAP file inside the bag folder.
SCENE_FILE = "scene.mcap"
#: The referee's state file (last episode id), next to the case base: a restarted referee
#: numbers on after it (qcbrl_referee.referee_state).
REFEREE_STATE = "referee_state.json"


@dataclass(frozen=True)
class NodeSpec:
    """One node of the system (an entry of :mod:`qcbrl_bringup.nodes` with the run's
    parameter overrides): how to build it in-process and how to run it as a process."""

    role: str
    module: str
    cls: str
    node_name: str
    params_file: str
    overrides: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def of(cls, entry: NodeEntry, overrides: dict[str, Any] | None = None) -> NodeSpec:
        """The spec of a node-table entry (its package's parameter file) with ``overrides``."""
        return cls(
            entry.role,
            entry.module,
            entry.cls,
            entry.node_name,
            entry.params_path,
            dict(overrides or {}),
        )


@dataclass
class EpisodeLine:
    """One finished episode as ``qcbrl system`` reports it."""

    trial: int
    episode_id: int
    outcome: str
    near_miss: bool
    decisions: int
    from_cases: int
    from_solver: int
    from_random: int
    cases: int
    duration: float
    from_fallback: int = 0
    watchdog: bool = False


def node_specs(args: argparse.Namespace, case_base: Path) -> list[NodeSpec]:
    """The four nodes with the run's parameter overrides."""
    sim = {
        "mode": "lockstep",
        "fidelity": args.fidelity,
        "scenario": args.scenario,
        "seed": args.seed,
    }
    if args.fidelity == "humanoid":
        sim["camera_rate_hz"] = args.camera_rate
    else:
        sim["camera_enabled"] = False
    reasoner = {"method": args.method, "seed": args.seed, "case_base_path": str(case_base)}
    referee = {
        "world_state_timeout": args.world_state_timeout,
        "state_file": str(case_base.with_name(REFEREE_STATE)),
    }
    if args.fidelity == "humanoid":
        referee.update(humanoid_referee_params(data_file("qcbrl_sim", "humanoid.yaml")))
    perception = (
        args.fidelity == "humanoid" and getattr(args, "state", "perception") == "perception"
    )
    overrides = {"sim": sim, "reasoner": reasoner, "referee": referee}
    return [NodeSpec.of(e, overrides.get(e.role, {})) for e in system_nodes(perception)]


#: The referee's parameters that the humanoid task sets (qcbrl_sim/data/humanoid.yaml ->
#: referee_node).
HUMANOID_REFEREE_KEYS = {
    "untouched_limit": ("hfo", "rules", "untouched_limit"),
    "episode_limit": ("hfo", "rules", "episode_limit"),
    "near_miss_margin": ("hfo", "rules", "near_miss_margin"),
    "shot_speed": ("soccer", "shot_speed"),
}


def humanoid_referee_params(path: Path) -> dict[str, float]:
    """The referee's rules for the humanoid task, from qcbrl_sim/data/humanoid.yaml: the time
    limits and
    near-miss margin of its ``hfo.rules`` (what the sim's own rules use) and the ball speed that
    tells a kick from a DRIBBLE push (``soccer.shot_speed``; qcbrl_referee/data/referee.yaml's 2
    m/s is the
    fast world's: an OP3 kick leaves at ~1 m/s, so the referee saw no shot, hence no near miss).
    Keys the file does not set are left to qcbrl_referee/data/referee.yaml; no file gives ``{}``.
    """
    import yaml

    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except FileNotFoundError:
        return {}
    out: dict[str, float] = {}
    for name, keys in HUMANOID_REFEREE_KEYS.items():
        node: Any = data
        for k in keys:
            node = node.get(k) if isinstance(node, dict) else None
        if node is not None:
            out[name] = float(node)
    return out


def spec_parameters(spec: NodeSpec, log: Callable[[str], None]) -> dict:
    """The node's parameters: its YAML file (a missing one is reported) plus the overrides."""
    values: dict[str, Any] = {}
    if spec.params_file:
        path = Path(spec.params_file)
        if path.is_file():
            values = load_params_file(path, spec.node_name)  # ParamsFileError names the file
        else:
            log(f"{spec.node_name}: parameter file {path} not found; using its defaults")
    values.update(spec.overrides)
    return values


def ros_environment(
    domain_id: int,
    log_dir: Path,
    discovery_range: str | None = None,
    shared_memory: bool = False,
) -> dict[str, str]:
    """This process's environment (passed through whole) on an isolated graph.

    Discovery stays on this host unless the user exported another
    ``ROS_AUTOMATIC_DISCOVERY_RANGE`` or passes ``discovery_range`` (one of
    :data:`DISCOVERY_RANGES`). "This host" is :data:`LOCALHOST_UDP_PROFILE` (UDP on the loopback
    interface, set as ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` plus
    ``FASTRTPS_DEFAULT_PROFILES_FILE``); with ``shared_memory``, or when the user exported a
    profiles file of their own, it is rmw's ``LOCALHOST`` (UDP and shared memory). ``SUBNET``
    gets ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` unless ``shared_memory`` or an exported value.

    Raises:
        ValueError: ``discovery_range`` is not one of :data:`DISCOVERY_RANGES`.
    """
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    if discovery_range is not None and discovery_range not in DISCOVERY_RANGES:
        raise ValueError(
            "ROS_AUTOMATIC_DISCOVERY_RANGE must be one of "
            f"{', '.join(DISCOVERY_RANGES)}, got {discovery_range!r}"
        )
    chosen = discovery_range or env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").strip() or "LOCALHOST"
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = chosen
    if (
        chosen == "LOCALHOST"
        and not shared_memory
        and not env.get("FASTRTPS_DEFAULT_PROFILES_FILE")
    ):
        if LOCALHOST_UDP_PROFILE.is_file():
            env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(LOCALHOST_UDP_PROFILE)
    elif chosen == "SUBNET" and not shared_memory:
        env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    env.setdefault("ROS_LOG_DIR", str(log_dir))
    env.setdefault("MUJOCO_GL", "egl")
    return env


def dds_description(env: dict[str, str]) -> str:
    """One line saying how the nodes of ``env`` discover each other and send data."""
    profile = env.get("FASTRTPS_DEFAULT_PROFILES_FILE", "")
    if env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT" and profile == str(
        LOCALHOST_UDP_PROFILE
    ):
        return f"DDS: this host only, UDP on the loopback interface (Fast DDS profile {profile})"
    transports = env.get("FASTDDS_BUILTIN_TRANSPORTS", "")
    return (
        f"DDS: ROS_AUTOMATIC_DISCOVERY_RANGE={env['ROS_AUTOMATIC_DISCOVERY_RANGE']}"
        + (f", FASTDDS_BUILTIN_TRANSPORTS={transports}" if transports else "")
        + (f", FASTRTPS_DEFAULT_PROFILES_FILE={profile}" if profile else "")
    )


#: The socket buffers qcbrl_bringup/data/fastdds/localhost_udp.xml asks for [bytes] (the kernel
#: caps them).
UDP_BUFFER_BYTES = 4 * 1024 * 1024


def udp_buffer_problem(env: dict[str, str], proc: Path = Path("/proc/sys/net/core")) -> str | None:
    """Why camera frames may be lost between processes over the loopback-UDP profile: the
    kernel's ``net.core.rmem_max``/``wmem_max`` below :data:`UDP_BUFFER_BYTES` (None if fine,
    not that profile, or not Linux)."""
    if env.get("FASTRTPS_DEFAULT_PROFILES_FILE") != str(LOCALHOST_UDP_PROFILE):
        return None
    small = []
    for name in ("rmem_max", "wmem_max"):
        try:
            value = int((proc / name).read_text().split()[0])
        except (OSError, ValueError, IndexError):
            continue
        if value < UDP_BUFFER_BYTES:
            small.append(f"net.core.{name} = {value}")
    if not small:
        return None
    return (
        f"{', '.join(small)} bytes, below the {UDP_BUFFER_BYTES} the loopback-UDP DDS profile "
        "asks for: camera frames between processes may be dropped. Raise them (sysctl -w "
        f"net.core.rmem_max={UDP_BUFFER_BYTES} net.core.wmem_max={UDP_BUFFER_BYTES}) or pass "
        "--dds-shared-memory"
    )


def case_base_problem(path: Path) -> str | None:
    """Why ``--case-base path`` cannot be started from (missing, not SQLite), or None."""
    if not path.is_file():
        return f"--case-base {path}: no such file"
    try:
        db = sqlite3.connect(f"file:{path.resolve()}?mode=ro", uri=True)
        try:
            db.execute("PRAGMA schema_version").fetchone()
        finally:
            db.close()
    except sqlite3.DatabaseError as exc:
        return f"--case-base {path}: not a readable SQLite file: {exc}"
    return None


def folder_problem(folder: Path) -> str | None:
    """Why files cannot be written under ``folder`` (made if missing), or None: checked before
    a run, so that a bad ``--record`` path is refused instead of failing after the episodes."""
    import tempfile

    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryDirectory(dir=folder).cleanup()
    except OSError as exc:
        return f"cannot write into {folder}: {exc.strerror or exc}"
    return None


def fresh_case_base(target: Path, start_from: Path | None) -> None:
    """Empty ``target`` (and its WAL/lock companions), or copy ``start_from`` to it.

    The referee's state file next to it (:data:`REFEREE_STATE`) goes too: a fresh trial numbers
    its episodes from 1.
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    for suffix in ("", "-wal", "-shm", ".lock"):
        Path(str(target) + suffix).unlink(missing_ok=True)
    target.with_name(REFEREE_STATE).unlink(missing_ok=True)
    if start_from is not None:
        if problem := case_base_problem(start_from):
            raise ValueError(problem)
        src = sqlite3.connect(f"file:{start_from.resolve()}?mode=ro", uri=True)
        try:
            dst = sqlite3.connect(str(target))
            try:
                src.backup(dst)
            finally:
                dst.close()
        except sqlite3.DatabaseError as exc:
            raise ValueError(
                f"--case-base {start_from}: not a readable SQLite file: {exc}"
            ) from exc
        finally:
            src.close()


# --- the monitor: the user's side of the system --------------------------------------------


class Monitor:
    """The user's side of the system, on its own executor thread: asks the referee for episodes
    (:meth:`run`) and follows them — episode status, actions, case-base statistics — for
    ``qcbrl system`` (:meth:`take_finished`: the episode lines) and ``qcbrl bench soak`` (the
    counts: ``episodes``, ``played``, ``outcomes``, ``decisions``).

    With ``answer_timeout`` it also follows ``sim/decision_point``: a decision point waits in a
    table until its action arrives (either order); those older than ``answer_timeout`` s are
    counted as ``dropped`` by :meth:`expire` and forgotten, so that table stays bounded.
    """

    #: Actions answered before their decision point, remembered to match it (the newest).
    EARLY_ANSWERS = 1000

    def __init__(
        self,
        context: Any,
        trial: int = 1,
        node_name: str = "qcbrl_system",
        answer_timeout: float | None = None,
    ) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from qcbrl_interfaces.msg import (
            CaseBaseStats,
            DecisionPoint,
            EpisodeStatus,
            HighLevelAction,
        )
        from qcbrl_interfaces.srv import RunEpisodes

        self.trial = trial
        self.answer_timeout = answer_timeout
        self.node = Node(node_name, context=context)
        self.lock = threading.Lock()
        self.sources: dict[int, dict[int, int]] = {}  # episode -> decision -> source
        self.watchdog_ended: set[int] = set()
        self.ended: dict[int, Any] = {}
        self.pending: list[int] = []
        self.ended_at: dict[int, float] = {}
        self.running = 0  # the episode last reported RUNNING
        self.last_ended: int | None = None
        self.episodes = 0  # ENDED with an outcome (a voided episode has none)
        self.played = 0  # of those, ended by the rules (not OUT_OF_TIME: no watchdog stall)
        self.outcomes: collections.Counter[int] = collections.Counter()
        self.decisions = 0  # actions received (a re-sent decision point is answered again)
        self.decision_points = 0
        self.dropped = 0
        self.reasons: list[str] = []  # the first dropped decision points
        self.cases = 0
        self.stats_episodes = -1
        self._waiting: dict[tuple[int, int], float] = {}
        self._answered: collections.OrderedDict[tuple[int, int], None] = collections.OrderedDict()
        self.last_event = time.monotonic()
        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(
            EpisodeStatus, names.EPISODE, self._on_status, qos.LATCHED_SUB
        )
        self.node.create_subscription(
            CaseBaseStats, names.CASE_BASE, self._on_stats, qos.LATCHED_SUB
        )
        self.node.create_subscription(HighLevelAction, names.ACTION, self._on_action, reliable)
        if answer_timeout is not None:
            self.node.create_subscription(
                DecisionPoint, names.DECISION_POINT, self._on_decision, reliable
            )
        self.run_client = self.node.create_client(RunEpisodes, names.RUN_EPISODES)
        self._srv = RunEpisodes
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        spin_quietly(self.executor)

    @property
    def stats(self) -> tuple[int, int] | None:
        """(cases, episodes) of the reasoner's last case-base report, if one came."""
        with self.lock:
            return None if self.stats_episodes < 0 else (self.cases, self.stats_episodes)

    def _on_status(self, msg: Any) -> None:
        with self.lock:
            self.last_event = time.monotonic()
            if msg.state == msg.STATE_RUNNING:
                self.running = int(msg.episode_id)
            if msg.state == msg.STATE_ENDED and msg.end_reason == msg.END_WATCHDOG:
                self.watchdog_ended.add(int(msg.episode_id))
            # An ENDED without an outcome is a voided episode (a fault interrupted it): not an
            # episode of the run, the referee plays its seed again.
            if (
                msg.state == msg.STATE_ENDED
                and msg.outcome != 0
                and msg.episode_id not in self.ended
            ):
                self.ended[msg.episode_id] = msg
                self.ended_at[msg.episode_id] = time.monotonic()
                self.pending.append(msg.episode_id)
                self.last_ended = int(msg.episode_id)
                self.episodes += 1
                self.played += int(msg.outcome) != msg.OUTCOME_OUT_OF_TIME
                self.outcomes[int(msg.outcome)] += 1

    def _on_stats(self, msg: Any) -> None:
        with self.lock:
            self.last_event = time.monotonic()
            self.cases = int(msg.cases)
            self.stats_episodes = int(msg.episodes)

    def _on_decision(self, msg: Any) -> None:
        key = (int(msg.episode_id), int(msg.decision_id))
        with self.lock:
            self.last_event = time.monotonic()
            self.decision_points += 1
            if key in self._answered:
                del self._answered[key]
            else:
                self._waiting[key] = time.monotonic()

    def _on_action(self, msg: Any) -> None:
        key = (int(msg.episode_id), int(msg.decision_id))
        with self.lock:
            self.last_event = time.monotonic()
            self.decisions += 1
            # A decision point sent again is answered again: count each decision once.
            self.sources.setdefault(key[0], {})[key[1]] = int(msg.source)
            if self.answer_timeout is not None and self._waiting.pop(key, None) is None:
                self._answered[key] = None
                while len(self._answered) > self.EARLY_ANSWERS:
                    self._answered.popitem(last=False)

    def expire(self, now: float | None = None) -> int:
        """Count decision points unanswered for ``answer_timeout`` s as dropped; returns them."""
        if self.answer_timeout is None:
            return 0
        now = time.monotonic() if now is None else now
        with self.lock:
            old = [k for k, t in self._waiting.items() if now - t > self.answer_timeout]
            for key in old:
                del self._waiting[key]
                if len(self.reasons) < 20:
                    self.reasons.append(f"episode {key[0]} decision {key[1]}: no action")
            self.dropped += len(old)
            return len(old)

    def wait_ready(
        self, roles: list[str], timeout: float, observers: Collection[str] = ()
    ) -> str | None:
        """Wait until the graph is wired (topics matched both ways); returns what is missing.

        ``roles``: ``"camera"`` when perception must be subscribed to the camera. The counts
        include this monitor's own subscriptions (reasoner/action, sim/decision_point), not
        those of the nodes named in ``observers`` (the report capture, the live view: their
        subscriptions must not stand in for a node of the system that is not up yet).
        """
        n = self.node

        def subscribers(topic: str) -> int:
            infos = n.get_subscriptions_info_by_topic(topic)
            return sum(1 for info in infos if info.node_name not in observers)

        own_points = int(self.answer_timeout is not None)
        checks = {
            "referee (referee/run_episodes)": lambda: self.run_client.service_is_ready(),
            "sim bridge (reasoner/action)": lambda: subscribers(names.ACTION) >= 2,
            "reasoner (perception/state)": lambda: subscribers(names.PERCEPTION_STATE) >= 1,
            "state publisher (perception/state)": lambda: (
                n.count_publishers(names.PERCEPTION_STATE) >= 1
            ),
            "decision points (sim/decision_point)": lambda: (
                n.count_publishers(names.DECISION_POINT) >= 1
                and subscribers(names.DECISION_POINT) >= 2 + own_points
            ),
            "episode listeners (referee/episode)": lambda: subscribers(names.EPISODE) >= 3,
        }
        if "camera" in roles:
            checks["perception (camera/image_raw)"] = lambda: subscribers(names.CAMERA_IMAGE) >= 1
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            missing = [name for name, ok in checks.items() if not ok()]
            if not missing:
                return None
            time.sleep(0.1)
        return ", ".join(missing)

    def run(self, scenario: str, episodes: int, seed: int, timeout: float) -> str:
        """Call referee/run_episodes; returns the referee's message (raises RuntimeError when
        the service is not there or refuses)."""
        if not self.run_client.wait_for_service(timeout_sec=timeout):
            raise RuntimeError(f"referee/run_episodes not available in {timeout:.0f} s")
        future = self.run_client.call_async(
            self._srv.Request(scenario=scenario, episodes=episodes, seed=seed)
        )
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        if not future.done():
            raise RuntimeError(f"referee/run_episodes did not answer in {timeout:.0f} s")
        result = future.result()
        if not result.accepted:
            raise RuntimeError(f"the referee refused the run: {result.message}")
        return result.message

    def take_finished(self, settle: float = 3.0) -> list[EpisodeLine]:
        """Episodes ended and accounted for by the reasoner (or waited ``settle`` s for)."""
        out = []
        with self.lock:
            while self.pending:
                eid = self.pending[0]
                status = self.ended[eid]
                done = len(self.ended) - len(self.pending) + 1
                waited = time.monotonic() - self.ended_at[eid]
                if self.stats_episodes < done and waited < settle:
                    break
                self.pending.pop(0)
                src = list(self.sources.get(eid, {}).values())
                out.append(
                    EpisodeLine(
                        self.trial,
                        int(eid),
                        OUTCOMES.get(int(status.outcome), "NONE"),
                        bool(status.near_miss),
                        int(status.decisions),
                        src.count(0),
                        src.count(1),
                        src.count(2),
                        self.cases,
                        float(status.duration),
                        src.count(3),
                        int(eid) in self.watchdog_ended,
                    )
                )
        return out

    def quiet_for(self) -> float:
        """Seconds since the last message the monitor saw."""
        with self.lock:
            return time.monotonic() - self.last_event

    def close(self) -> None:
        """Stop spinning, wait for the spin thread (one left inside rclpy at interpreter exit
        aborts with "terminate called without an active exception"), destroy the node."""
        self.executor.shutdown(timeout_sec=1.0)
        self._thread.join(timeout=5.0)
        self.node.destroy_node()


# --- running the nodes ---------------------------------------------------------------------


class InProcessNodes:
    """The nodes in this process, each on its own SingleThreadedExecutor and spin thread.

    Not one MultiThreadedExecutor for all of them: rclpy's (Jazzy, 7.1) hands a ready
    subscription to its thread pool and takes the message only when a pool thread runs the
    callback. Until then the subscription is left out of the wait set but its QoS-event waitables
    are not, and rmw_fastrtps counts their reader's status condition (data available) as
    triggered, so ``rcl_wait`` returns at once with nothing ready: the spin thread rebuilds the
    wait set in Python, holding the GIL, hundreds of times per decision while the pool thread
    (and the perception worker) wait for the GIL; with every pool thread busy it loops, and the
    message waits, until one is free (tests/nodes/test_in_process_nodes.py). On a 2-core host
    ``qcbrl bench loop`` measured 10-130 ms median in-process decision latency that way (p90 up
    to 1.2 s, a core busy), 3.6-5 ms like this.

    A SingleThreadedExecutor takes the message in the thread that waited, so its wait blocks
    until there is work. One executor per node keeps what the MultiThreadedExecutor gave: a
    node's callbacks run one at a time (they did there too: each node's default callback group
    is mutually exclusive) and no node waits for another's (the referee's
    ``wait_for_all_acked``, the reasoner's case-base commit); the sim bridge's ``sim/reset``,
    which blocks until its simulation thread has reset, holds only the sim bridge's own topics,
    and that thread needs none of them to reset.
    """

    def __init__(
        self,
        specs: list[NodeSpec],
        context: Any,
        log: Callable[[str], None],
        verbose: bool = True,
    ) -> None:
        import importlib

        from rclpy.executors import SingleThreadedExecutor
        from rclpy.logging import LoggingSeverity, get_logger
        from rclpy.parameter import Parameter

        self.nodes: list[Any] = []
        self.executors: list[Any] = []
        self._threads: list[threading.Thread] = []
        self.failure: str | None = None
        self.closing = False
        #: Loggers quietened (not ``verbose``) and their levels before: restored at close, since
        #: rclpy's logger levels belong to the process, not to the nodes.
        self._levels: list[tuple[Any, Any]] = []
        try:
            for spec in specs:
                params = flatten(spec_parameters(spec, log))
                cls = getattr(importlib.import_module(spec.module), spec.cls)
                overrides = [Parameter(k, value=v) for k, v in params.items()]
                if not verbose:  # before the node is made: its start-up INFO lines too
                    logger = get_logger(spec.node_name)
                    self._levels.append((logger, logger.get_effective_level()))
                    logger.set_level(LoggingSeverity.WARN)
                try:
                    node = cls(context=context, parameter_overrides=overrides)
                except ParamError as exc:  # one line naming the node, the file, the parameter
                    where = spec.params_file and f"{spec.params_file} or the overrides"
                    raise ParamError(
                        exc.name, f"{exc.problem} ({spec.node_name}, {where or 'overrides'})"
                    ) from None
                self.nodes.append(node)
                executor = SingleThreadedExecutor(context=context)
                executor.add_node(node)
                self.executors.append(executor)
        except BaseException:
            self.close()
            raise
        for spec, executor in zip(specs, self.executors, strict=True):
            thread = threading.Thread(
                target=self._spin, args=(executor, spec.node_name), name=f"spin {spec.role}"
            )
            thread.daemon = True
            thread.start()
            self._threads.append(thread)

    def _spin(self, executor: Any, node_name: str) -> None:
        try:
            executor.spin()
        except Exception as exc:  # noqa: BLE001  (shutdown ends the spin; anything else is told)
            if not self.closing and executor.context.ok():
                traceback.print_exception(exc)
                self.failure = f"{node_name} raised {type(exc).__name__}: {exc}"

    def alive(self) -> str | None:
        """Why an executor stopped (a callback raised), or None."""
        return self.failure

    def close(self) -> None:
        """Stop the executors, wait for their spin threads (one left inside rclpy at interpreter
        exit aborts the process), destroy the nodes (the reasoner closes its case base)."""
        self.closing = True
        for executor in self.executors:
            executor.shutdown(timeout_sec=2.0)
        for thread in self._threads:
            thread.join(timeout=5.0)
        for node in reversed(self.nodes):
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001  (best effort at shutdown)
                pass
        for logger, level in self._levels:
            logger.set_level(level)
        self._levels.clear()


def process_command(spec: NodeSpec, log: Callable[[str], None]) -> list[str]:
    """The command line running ``spec`` as its own process (``python -m``, ROS arguments)."""
    cmd = [sys.executable, "-m", spec.module, "--ros-args"]
    if spec.params_file:
        path = Path(spec.params_file)
        if path.is_file():
            cmd += ["--params-file", str(path)]
        else:
            log(f"{spec.node_name}: parameter file {path} not found; using its defaults")
    for k, v in flatten(spec.overrides).items():
        value = (
            json.dumps(v)
            if isinstance(v, str)
            else str(v).lower()
            if isinstance(v, bool)
            else repr(v)
        )
        cmd += ["-p", f"{k}:={value}"]
    return cmd


class ProcessNodes:
    """The four nodes as OS processes (environment passed through whole)."""

    def __init__(
        self, specs: list[NodeSpec], env: dict[str, str], log_dir: Path, log: Callable[[str], None]
    ) -> None:
        self.procs: list[tuple[str, subprocess.Popen]] = []
        log_dir.mkdir(parents=True, exist_ok=True)
        for spec in specs:
            out = (log_dir / f"{spec.role}.log").open("w")
            proc = subprocess.Popen(
                process_command(spec, log),
                env=env,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            out.close()
            self.procs.append((spec.role, proc))

    def alive(self) -> str | None:
        """The first node process that exited, with its exit code, or None."""
        for role, proc in self.procs:
            if proc.poll() is not None:
                return f"the {role} process exited with code {proc.returncode}"
        return None

    def close(self) -> None:
        """SIGINT every process (clean shutdown, the reasoner closes its file), then wait."""
        for _, proc in self.procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for _, proc in self.procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


# --- one trial and the summary ---------------------------------------------------------------


def summarise(lines: list[EpisodeLine], cases: int) -> dict[str, int]:
    """The paper-style counts of one trial (summary.json keys), the watchdog's endings
    (OUT_OF_TIME because the loop stalled, not by the rules; counted in ``out_of_time`` too),
    the decisions of all its episodes and how many of them reused a case."""
    outcomes = [x.outcome for x in lines]
    return {
        "episodes": len(lines),
        "goals": outcomes.count("GOAL"),
        "out_of_bounds": outcomes.count("OUT_OF_BOUNDS"),
        "near_misses": sum(x.near_miss for x in lines),
        "captured": outcomes.count("CAPTURED_BY_DEFENSE"),
        "out_of_time": outcomes.count("OUT_OF_TIME"),
        "cases": cases,
        "watchdog_endings": sum(x.watchdog for x in lines),
        "decisions": sum(x.decisions for x in lines),
        "from_cases": sum(x.from_cases for x in lines),
    }


def start_recording(context: Any, bag: Path, log: Callable[[str], None]) -> Any:
    """Start recording the system's topics into ``bag`` (MCAP, zstd) and wait until every topic
    published so far is subscribed and matched, so that the run is recorded from its start.

    Returns the :class:`~qcbrl_ros.bags.recorder.RecorderHandle`.

    Raises:
        RuntimeError: the bag cannot be created, or a topic cannot be recorded.
    """
    from qcbrl_ros.bags.recorder import start_recorder
    from qcbrl_ros.bags.writer import BagError

    try:
        handle = start_recorder(context, bag, storage="mcap", compress=True)
    except BagError as exc:
        raise RuntimeError(f"--record: {exc}") from exc
    recorder = handle.recorder
    deadline = time.monotonic() + RECORD_READY_TIMEOUT
    while time.monotonic() < deadline and handle.error is None:
        published = {t for t, _ in recorder.node.get_topic_names_and_types()}
        subs = recorder.subscriptions
        missing = [t for t in recorder.wanted if t in published and t not in subs]
        unmatched = [t for t, sub in subs.items() if sub.get_publisher_count() == 0]
        if not missing and not unmatched:
            break
        time.sleep(0.05)
    if handle.error is not None:
        handle.abort()
        raise RuntimeError(f"--record: {handle.error}")
    log(f"recording {len(recorder.subscribed)} topics into {bag}")
    return handle


def stop_recording(handle: Any, log: Callable[[str], None]) -> str | None:
    """Finish the bag; returns an error message, or None when the bag was written."""
    from qcbrl_ros.bags.writer import BagError

    status = handle.status_line()
    try:
        path = handle.stop()
    except (BagError, OSError) as exc:
        return f"--record: {exc}"
    log(f"recorded {path}: {status}")
    return None


def run_trial(
    args: argparse.Namespace,
    trial: int,
    out: Path,
    on_line: Callable[[EpisodeLine], None],
    log: Callable[[str], None],
) -> tuple[list[EpisodeLine], int, str | None]:
    """Play ``args.episodes`` episodes with fresh nodes; returns (lines, cases, error or None)."""
    import rclpy
    from rclpy.context import Context

    seed = args.seed + trial
    trial_dir = out if args.trials == 1 else out / f"trial_{trial + 1}"
    case_base = trial_dir / "case_base.sqlite"
    fresh_case_base(case_base, Path(args.case_base) if args.case_base else None)
    run_args = argparse.Namespace(**{**vars(args), "seed": seed})
    specs = node_specs(run_args, case_base.resolve())
    env = ros_environment(
        args.domain_id,
        (out / "ros_log").resolve(),
        getattr(args, "discovery_range", None),
        getattr(args, "dds_shared_memory", False),
    )
    os.environ.update({k: env[k] for k in ROS_ENV_KEYS if k in env})
    context = Context()
    rclpy.init(context=context, domain_id=args.domain_id)
    nodes: Any = None
    monitor: Monitor | None = None
    capture: Any = None
    view: Any = None
    scene: Any = None
    scene_part: Path | None = None
    recording: Any = None
    lines: list[EpisodeLine] = []
    error = None
    try:
        if args.processes:
            nodes = ProcessNodes(specs, env, trial_dir / "logs", log)
        else:
            nodes = InProcessNodes(specs, context, log, verbose=args.verbose)
        monitor = Monitor(context, trial + 1)
        roles = ["camera"] if args.fidelity == "humanoid" and args.state == "perception" else []
        if not getattr(args, "no_report", False):
            from qcbrl_bringup.run_capture import RunCapture

            frames = getattr(args, "report_frames", 4)
            capture = RunCapture(context, trial_dir, args.episodes, frames, camera=bool(roles))
        if getattr(args, "foxglove", None) is not None:
            from qcbrl_bringup.live_view import LiveView

            try:
                view = LiveView(context, args.foxglove)
            except RuntimeError as exc:
                raise RuntimeError(f"--foxglove {args.foxglove}: cannot serve: {exc}") from exc
            log(f"live view on ws://127.0.0.1:{view.port} (Foxglove: open a WebSocket connection)")
        observers = [x.node.get_name() for x in (capture, view) if x is not None]
        missing = monitor.wait_ready(roles, args.startup_timeout, observers)
        if missing:
            dead = nodes.alive()
            raise RuntimeError(
                f"the nodes did not come up in {args.startup_timeout:.0f} s (missing: {missing})"
                + (f"; {dead}" if dead else "")
            )
        if args.record:
            bag = Path(args.record)
            bag_dir = bag if args.trials == 1 else bag / f"trial_{trial + 1}"
            if getattr(args, "scene", False):
                from qcbrl_bringup.live_view import LiveView

                scene_part = bag_dir.with_name(bag_dir.name + ".scene.mcap.part")
                scene = LiveView(
                    context, port=None, mcap=str(scene_part), node_name="scene_recorder"
                )
            recording = start_recording(context, bag_dir, log)
        log(monitor.run(args.scenario, args.episodes, seed, args.startup_timeout))
        deadline = time.monotonic() + args.timeout
        while len(lines) < args.episodes:
            for line in monitor.take_finished():
                lines.append(line)
                on_line(line)
            dead = nodes.alive()
            if dead:
                raise RuntimeError(dead)
            if time.monotonic() > deadline:
                raise RuntimeError(f"trial {trial + 1} not finished after {args.timeout:.0f} s")
            if monitor.quiet_for() > args.stall_timeout:
                raise RuntimeError(
                    f"no progress for {args.stall_timeout:.0f} s (no episode status, action or "
                    "case-base update)"
                )
            time.sleep(0.05)
        cases = monitor.cases
    except (RuntimeError, ValueError, OSError) as exc:
        error = str(exc)
        cases = monitor.cases if monitor is not None else 0
    finally:
        if scene is not None:
            scene.close()
        if recording is not None:  # kept after a failed trial too: it shows what happened
            record_error = stop_recording(recording, log)
            error = error or record_error
            if scene_part is not None and scene_part.is_file() and not record_error:
                target = scene_part.parent / scene_part.name.removesuffix(".scene.mcap.part")
                scene_part.replace(target / SCENE_FILE)
                log(f"scene (foxglove.SceneUpdate on /qcbrl/scene) in {target / SCENE_FILE}")
        if capture is not None:
            capture.write_uses()
            capture.close()
        if view is not None:
            view.close()
        if monitor is not None:
            for line in lines:
                line.watchdog = line.watchdog or line.episode_id in monitor.watchdog_ended
            monitor.close()
        if nodes is not None:
            nodes.close()
        context.try_shutdown()
    return lines, cases, error


def _write_csv(path: Path, lines: list[EpisodeLine]) -> None:
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(EpisodeLine.__dataclass_fields__))
        w.writeheader()
        for line in lines:
            w.writerow(asdict(line))


def format_line(x: EpisodeLine, episodes: int, index: int) -> str:
    """One line per episode: outcome, decisions, sources, case-base size."""
    near = " (near miss)" if x.near_miss else " (watchdog)" if x.watchdog else ""
    return (
        f"trial {x.trial} episode {index:>3}/{episodes} (id {x.episode_id}): "
        f"{x.outcome:<19}{near} {x.decisions:>3} decisions: {x.from_cases} from cases, "
        f"{x.from_solver} problem solver, {x.from_random} random, "
        f"{x.from_fallback} goal out of view; {x.cases} cases; "
        f"{x.duration:.1f} s sim"
    )


def format_summary(per_trial: list[dict[str, int]]) -> tuple[str, dict[str, Any]]:
    """The paper-style summary text and the summary.json content."""
    keys = (*SUMMARY_KEYS, "cases", "watchdog_endings", "decisions", "from_cases")
    names = {
        "episodes": "episodes",
        "goals": "goals",
        "out_of_bounds": "out of bounds",
        "near_misses": "near misses",
        "captured": "captured",
        "out_of_time": "out of time",
        "cases": "cases stored",
        "watchdog_endings": "watchdog ends",
        "decisions": "decisions",
        "from_cases": "from cases",
    }
    if len(per_trial) == 1:
        s = per_trial[0]
        text = "\n".join(f"  {names[k]:<14} {s[k]}" for k in keys)
        return text, dict(s)
    arr = {k: np.array([t[k] for t in per_trial], dtype=float) for k in keys}
    mean = {k: float(v.mean()) for k, v in arr.items()}
    std = {k: float(v.std(ddof=1)) for k, v in arr.items()}
    text = "\n".join(f"  {names[k]:<14} {mean[k]:.1f} ± {std[k]:.1f}" for k in keys)
    data: dict[str, Any] = dict(mean)
    data.update(trials=len(per_trial), std=std, per_trial=per_trial)
    return text, data


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The command line of ``qcbrl system``."""
    p = argparse.ArgumentParser(
        prog="qcbrl system",
        description="Run the four nodes (sim bridge, perception, reasoner, referee) on episodes "
        "of an HFO scenario and summarise them like the paper's humanoid case study.",
    )
    p.add_argument("--scenario", default="1v2", help="1v0, 1v1 or 1v2 (default 1v2)")
    p.add_argument("--episodes", type=int, default=10, help="episodes per trial (default 10)")
    p.add_argument("--trials", type=int, default=1, help="trials, each from the start case base")
    p.add_argument("--method", default="qcbrl", choices=METHODS)
    p.add_argument("--seed", type=int, default=0, help="seed of the first trial (default 0)")
    p.add_argument("--processes", action="store_true", help="four OS processes, not one")
    p.add_argument("--case-base", default=None, help="SQLite case base to start from (copied)")
    p.add_argument("--out", default="results/run", help="output folder (default results/run)")
    p.add_argument("--fidelity", default="humanoid", choices=("humanoid", "fast"))
    p.add_argument(
        "--state",
        default="perception",
        choices=("perception", "ground-truth"),
        help="humanoid: SoccerState from perception_node (default) or from the world state "
        "(fast always uses ground truth: it has no camera)",
    )
    p.add_argument(
        "--camera-rate",
        type=float,
        default=1.0,
        help="humanoid camera frames per sim second besides decision points",
    )
    p.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID (default: a private one from the process id)",
    )
    p.add_argument(
        "--discovery-range",
        default=None,
        choices=DISCOVERY_RANGES,
        help="ROS_AUTOMATIC_DISCOVERY_RANGE of the nodes (default: the exported value, else "
        "LOCALHOST: this host only); SUBNET reaches other hosts",
    )
    p.add_argument(
        "--dds-shared-memory",
        action="store_true",
        help="let Fast DDS use shared memory too (rmw's LOCALHOST; faster for large images, "
        "but a hung node that is killed and restarted may stay deaf: docs/results/reliability.md); "
        "default: UDP only (qcbrl_bringup/data/fastdds/localhost_udp.xml for this host)",
    )
    p.add_argument("--timeout", type=float, default=1800.0, help="wall s per trial")
    p.add_argument(
        "--stall-timeout",
        type=float,
        default=60.0,
        help="wall s without any progress before the run is abandoned",
    )
    p.add_argument(
        "--startup-timeout", type=float, default=120.0, help="wall s for the nodes to come up"
    )
    p.add_argument(
        "--world-state-timeout",
        type=float,
        default=10.0,
        help="referee watchdog: wall s without world state",
    )
    p.add_argument(
        "--record",
        default=None,
        metavar="DIR",
        help="record the system's topics into a new rosbag2 bag DIR (MCAP, zstd) while it "
        "plays (with --trials > 1: DIR/trial_<k>); read it with `qcbrl bag info DIR`",
    )
    p.add_argument(
        "--scene",
        action="store_true",
        help="with --record: the live view's 3D scene (foxglove.SceneUpdate) into DIR/scene.mcap "
        "beside the bag's own file, for Foxglove",
    )
    p.add_argument(
        "--no-report", action="store_true", help="no report.html (and no frames kept for it)"
    )
    p.add_argument(
        "--report-frames",
        type=int,
        default=4,
        metavar="N",
        help="head-camera decision frames in the report (default 4)",
    )
    p.add_argument(
        "--foxglove",
        type=int,
        nargs="?",
        const=8765,
        default=None,
        metavar="PORT",
        help="serve the live view (Foxglove WebSocket) on 127.0.0.1:PORT (default 8765)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--verbose", action="store_true", help="the nodes' INFO logs too")
    args = p.parse_args(argv)
    if args.episodes < 1 or args.trials < 1:
        p.error("--episodes and --trials must be >= 1")
    if args.scene and args.record is None:
        p.error("--scene needs --record DIR")
    if args.foxglove is not None and not 0 <= args.foxglove <= 65535:
        p.error("--foxglove PORT must be in [0, 65535] (0: any free port)")
    if args.report_frames < 0:
        p.error("--report-frames must be >= 0")
    if args.domain_id is None:
        args.domain_id = 101 + os.getpid() % 100
    if not 0 <= args.domain_id <= 232:
        p.error("--domain-id must be in [0, 232]")
    if args.case_base is not None and (problem := case_base_problem(Path(args.case_base))):
        p.error(problem)
    if args.record is not None:
        record = Path(args.record)
        if problem := folder_problem(record if args.trials > 1 else record.parent):
            p.error(f"--record {record}: {problem}")
        if args.trials == 1 and record.exists():
            p.error(f"--record {record}: exists already (a bag is written into a new folder)")
        trial_bags = [record / f"trial_{k + 1}" for k in range(args.trials)]
        if args.trials > 1 and any(b.exists() for b in trial_bags):
            p.error(f"--record {record}: holds trial_<k> bags already")
    return args


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``qcbrl system``."""
    args = parse_args(list(sys.argv[1:] if argv is None else argv))
    from tqdm import tqdm

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    total = args.episodes * args.trials
    bar = tqdm(total=total, unit="episode", disable=args.quiet, file=sys.stderr)

    def log(message: str) -> None:
        tqdm.write(f"[qcbrl system] {message}", file=sys.stderr)

    mode = "4 processes" if args.processes else "one process (an executor thread per node)"
    env = ros_environment(args.domain_id, out, args.discovery_range, args.dds_shared_memory)
    log(
        f"{args.scenario}, {args.episodes} episodes x {args.trials} trials, method "
        f"{args.method}, {args.fidelity} fidelity, {mode}, ROS_DOMAIN_ID={args.domain_id}; "
        + dds_description(env)
    )
    if args.processes and (problem := udp_buffer_problem(env)):
        log(f"warning: {problem}")
    if args.record:  # the bag folder itself is made by the recorder, when it is finished
        record = Path(args.record)
        (record if args.trials > 1 else record.parent).mkdir(parents=True, exist_ok=True)
    all_lines: list[EpisodeLine] = []
    per_trial: list[dict[str, int]] = []
    errors: list[str] = []
    t0 = time.monotonic()
    for trial in range(args.trials):
        count = [0]

        def on_line(line: EpisodeLine, count: list[int] = count) -> None:
            count[0] += 1
            tqdm.write(format_line(line, args.episodes, count[0]))
            bar.update(1)

        lines, cases, error = run_trial(args, trial, out, on_line, log)
        all_lines += lines
        per_trial.append(summarise(lines, cases))
        if error:
            errors.append(f"trial {trial + 1}: {error}")
            log(f"trial {trial + 1} failed: {error}")
    bar.close()
    text, data = format_summary(per_trial)
    data["wall_s"] = round(time.monotonic() - t0, 1)
    data["scenario"], data["method"], data["fidelity"] = args.scenario, args.method, args.fidelity
    if errors:
        data["errors"] = errors
    (out / "summary.json").write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    _write_csv(out / "episodes.csv", all_lines)
    trials = f" (mean ± std over {args.trials} trials)" if args.trials > 1 else ""
    print(f"\nQCBRL {args.method}, {args.scenario}, {args.fidelity}: summary{trials}")
    print(text)
    learning = None
    if all_lines:
        curve = learning_curve(all_lines)
        print()
        print(text_plot(curve, encoding=sys.stdout.encoding))
        learning = save_png(
            curve,
            out / "learning.png",
            f"{args.method}, {args.scenario}, {args.fidelity}: learning curve",
            args.method,
        )
    written = f"{out / 'summary.json'}, {out / 'episodes.csv'}"
    written += f", {learning}" if learning is not None else ""
    if not args.no_report:
        from qcbrl_bringup.report import system_eopra, write_report

        t_report = time.perf_counter()
        report = write_report(out, system_eopra())
        log(f"report written in {time.perf_counter() - t_report:.2f} s")
        written += f", {report}"
    print(f"written: {written}, case base under {out}")
    if errors:
        print("errors:\n  " + "\n  ".join(errors), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
