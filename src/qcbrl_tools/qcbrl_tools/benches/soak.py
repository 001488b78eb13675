"""``qcbrl bench soak``: the four nodes as processes for M minutes; memory, drops and losses.

The system runs as ``qcbrl system --processes`` does (lockstep, an isolated ROS domain on this
host, ``fast`` fidelity by default: ground-truth state, no camera), on one long run of episodes.
A monitor node (``qcbrl system``'s :class:`~qcbrl_bringup.system.Monitor`, following decision
points too) counts what goes through the graph and the process table gives each node's memory.

Reported (``--json`` prints them as one JSON object):

* ``minutes``, ``episodes`` (ENDED statuses), ``decisions`` (actions published);
* ``memory_growth_fraction``: per node, ``(final RSS - RSS after the first minute) / RSS after the
  first minute`` (final = mean of the last three samples), the maximum over the nodes; for runs
  under three minutes the baseline is taken at a third of the run instead of at one minute;
* ``memory_mb``: peak and final RSS of every node (MiB);
* ``dropped_messages``: decision points (``sim/decision_point``) that got no ``reasoner/action``
  with the same episode and decision id within ``--answer-timeout`` s (a frame or state lost on
  the way, or a state the reasoner refused) -- in lockstep each one stalls an episode until the
  referee's watchdog ends it;
* ``cases_lost``: |cases the reasoner last reported committed - cases in the file at the end|, and
  ``episodes_lost`` likewise for the episodes table; ``case_base_problems``: the file's integrity
  check (:func:`case_base_problems`).

Example: ``qcbrl bench soak --minutes 30 --json --out results/soak``.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any
from urllib.parse import quote

from qcbrl_bringup.system import (
    ROS_ENV_KEYS,
    Monitor,
    fresh_case_base,
    node_specs,
    process_command,
    ros_environment,
)

ROLES = ("sim", "perception", "reasoner", "referee")


# --- the case-base file ------------------------------------------------------------------------


def _connect_ro(path: Path) -> sqlite3.Connection:
    return sqlite3.connect(f"file:{quote(str(Path(path).resolve()))}?mode=ro", uri=True)


def case_base_problems(path: Path, *, allow_gaps: bool = False) -> list[str]:
    """What is wrong with the case-base file at ``path`` (an empty list: it is sound).

    Checks ``PRAGMA integrity_check``; problems unique and JSON lists of integers; trust in
    tenths 0..10; ``next_case_id`` above every case id; the episodes table's per-agent episode
    indices 0..n-1 (no gap: no lost commit; no repeat: no duplicated one; with ``allow_gaps``
    only increasing, for a file whose commit failed on purpose); the last episode's case count
    equal to the cases in the file.
    """
    conn = _connect_ro(path)
    try:
        problems = []
        check = [r[0] for r in conn.execute("PRAGMA integrity_check")]
        if check != ["ok"]:
            problems.append(f"integrity_check: {check[:3]}")
        rows = conn.execute("SELECT id, problem, trust_tenths FROM cases").fetchall()
        seen: set[str] = set()
        for cid, problem, trust in rows:
            try:
                cells = json.loads(problem)
            except (TypeError, ValueError):
                cells = None
            if not isinstance(cells, list) or not all(isinstance(x, int) for x in cells):
                problems.append(f"case {cid}: problem {problem!r} is not a list of integers")
            if problem in seen:
                problems.append(f"case {cid}: duplicate problem {problem}")
            seen.add(problem)
            if not (isinstance(trust, int) and 0 <= trust <= 10):
                problems.append(f"case {cid}: trust {trust!r} outside 0..10 tenths")
        nxt = conn.execute("SELECT value FROM meta WHERE key='next_case_id'").fetchone()
        largest = max((r[0] for r in rows), default=-1)
        if nxt is None or int(nxt[0]) <= largest:
            problems.append(f"next_case_id {nxt} is not above the largest case id {largest}")
        episodes = [r[0] for r in conn.execute("SELECT episode FROM episodes ORDER BY seq")]
        increasing = all(a < b for a, b in zip(episodes, episodes[1:], strict=False))
        if allow_gaps and increasing:
            pass
        elif episodes != list(range(len(episodes))):
            bad = next(i for i, e in enumerate(episodes) if e != i)
            problems.append(
                f"episode indices are not 0..{len(episodes) - 1} (row {bad}: {episodes[bad]})"
            )
        last = conn.execute("SELECT cases FROM episodes ORDER BY seq DESC LIMIT 1").fetchone()
        if last is not None and last[0] != len(rows):
            problems.append(f"the last episode reports {last[0]} cases, the file has {len(rows)}")
        return problems
    finally:
        conn.close()


def episode_count(path: Path) -> int:
    """Rows of the episodes table (committed episodes) of a case-base file."""
    conn = _connect_ro(path)
    try:
        return int(conn.execute("SELECT COUNT(*) FROM episodes").fetchone()[0])
    finally:
        conn.close()


def case_count(path: Path) -> int:
    """Rows of the cases table of a case-base file."""
    conn = _connect_ro(path)
    try:
        return int(conn.execute("SELECT COUNT(*) FROM cases").fetchone()[0])
    finally:
        conn.close()


# --- the node processes ----------------------------------------------------------------------


class NodeProcesses:
    """The four nodes as OS processes that can be killed and started again one by one.

    Args:
        specs: The nodes (:func:`qcbrl_bringup.system.node_specs`).
        env: Their environment (passed through whole).
        log_dir: ``<role>.log`` files, appended to across restarts.
        extra: Extra ``-p name:=value`` arguments per role.
    """

    def __init__(
        self,
        specs: list[Any],
        env: dict[str, str],
        log_dir: Path,
        extra: dict[str, list[str]] | None = None,
    ) -> None:
        self.env = env
        self.log_dir = log_dir
        self.commands = {
            s.role: process_command(s, lambda m: None) + (extra or {}).get(s.role, [])
            for s in specs
        }
        self.procs: dict[str, subprocess.Popen] = {}
        log_dir.mkdir(parents=True, exist_ok=True)
        for role in self.commands:
            self.start(role)

    def start(self, role: str, extra: list[str] = ()) -> subprocess.Popen:
        """Start (or start again) the node ``role``."""
        with (self.log_dir / f"{role}.log").open("a") as out:
            proc = subprocess.Popen(
                self.commands[role] + list(extra),
                env=self.env,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        self.procs[role] = proc
        return proc

    def kill(self, role: str) -> None:
        """SIGKILL the node ``role`` and reap it."""
        proc = self.procs[role]
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)

    def pause(self, role: str, paused: bool = True) -> None:
        """Freeze (SIGSTOP) or thaw (SIGCONT) the node ``role``."""
        self.procs[role].send_signal(signal.SIGSTOP if paused else signal.SIGCONT)

    def pid(self, role: str) -> int:
        """Process id of the running node ``role``."""
        return self.procs[role].pid

    def dead(self) -> str | None:
        """The first node process that exited, with its exit code, or None."""
        for role, proc in self.procs.items():
            if proc.poll() is not None:
                return f"the {role} process exited with code {proc.returncode}"
        return None

    def close(self) -> None:
        """SIGINT every node (clean shutdown: the reasoner closes its file), then wait."""
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in self.procs.values():
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


# --- memory -------------------------------------------------------------------------------------


def rss_bytes(pid: int) -> int | None:
    """Resident set size of a process (None when it is gone)."""
    import psutil

    try:
        return int(psutil.Process(pid).memory_info().rss)
    except psutil.Error:
        return None


def memory_summary(
    samples: dict[str, list[tuple[float, int]]], baseline_at: float
) -> tuple[float, dict[str, dict[str, float]]]:
    """``(max growth fraction, per node {baseline, peak, final} MiB)`` of RSS samples.

    Per node: baseline = first sample at or after ``baseline_at`` s, final = mean of the last
    three samples, growth = (final - baseline) / baseline.

    >>> memory_summary({"a": [(0, 100), (60, 200), (120, 210), (130, 210), (140, 210)]}, 60)[0]
    0.05
    """
    worst = 0.0
    per_node = {}
    mib = 1024.0 * 1024.0
    for role, series in samples.items():
        if not series:
            continue
        base = next((v for t, v in series if t >= baseline_at), series[-1][1])
        tail = [v for _, v in series[-3:]]
        final = sum(tail) / len(tail)
        growth = (final - base) / base if base else 0.0
        worst = max(worst, growth)
        per_node[role] = {
            "baseline_mb": round(base / mib, 1),
            "peak_mb": round(max(v for _, v in series) / mib, 1),
            "final_mb": round(final / mib, 1),
            "growth_fraction": round(growth, 4),
        }
    return round(worst, 4), per_node


# --- the soak -----------------------------------------------------------------------------------


def run_soak(args: argparse.Namespace, log: Any = print) -> dict[str, Any]:
    """Run the system for ``args.minutes`` and return the figures (see the module docstring)."""
    import rclpy
    from rclpy.context import Context

    out = Path(args.out).resolve()
    case_base = out / "case_base.sqlite"
    fresh_case_base(case_base, None)
    sys_args = argparse.Namespace(
        fidelity=args.fidelity,
        scenario=args.scenario,
        seed=args.seed,
        camera_rate=args.camera_rate,
        method=args.method,
        world_state_timeout=args.world_state_timeout,
    )
    env = ros_environment(args.domain_id, out / "ros_log")
    os.environ.update({k: env[k] for k in ROS_ENV_KEYS if k in env})
    context = Context()
    rclpy.init(context=context, domain_id=args.domain_id)
    nodes = monitor = None
    samples: dict[str, list[tuple[float, int]]] = {r: [] for r in ROLES}
    error = None
    t0 = time.monotonic()
    duration = args.minutes * 60.0
    try:
        nodes = NodeProcesses(node_specs(sys_args, case_base), env, out / "logs")
        monitor = Monitor(
            context, node_name="qcbrl_soak_monitor", answer_timeout=args.answer_timeout
        )
        camera = args.fidelity == "humanoid"  # (node_specs: perception, not ground truth)
        missing = monitor.wait_ready(["camera"] if camera else [], args.startup_timeout)
        if missing:
            raise RuntimeError(f"the nodes did not come up (missing: {missing}); {nodes.dead()}")
        log(monitor.run(args.scenario, args.episodes, args.seed, 30.0))
        t0 = time.monotonic()
        next_sample = t0
        while time.monotonic() - t0 < duration:
            now = time.monotonic()
            if now >= next_sample:
                for role in ROLES:
                    rss = rss_bytes(nodes.pid(role))
                    if rss is not None:
                        samples[role].append((now - t0, rss))
                next_sample += args.sample_period
                monitor.expire(now)
            dead = nodes.dead()
            if dead:
                raise RuntimeError(dead)
            if monitor.quiet_for() > args.stall_timeout:
                raise RuntimeError(f"no message for {args.stall_timeout:.0f} s: the system stalled")
            time.sleep(0.2)
    except (RuntimeError, OSError) as exc:
        error = str(exc)
    finally:
        elapsed = time.monotonic() - t0
        if nodes is not None:
            nodes.close()
    if monitor is not None:
        monitor.expire()  # decision points still waiting at the stop were in flight, not dropped
    growth, memory = memory_summary(samples, min(60.0, elapsed / 3.0))
    stats = monitor.stats if monitor else None
    file_cases, file_episodes = case_count(case_base), episode_count(case_base)
    result: dict[str, Any] = {
        "minutes": round(elapsed / 60.0, 2),
        "episodes": monitor.episodes if monitor else 0,
        "decisions": monitor.decisions if monitor else 0,
        "decision_points": monitor.decision_points if monitor else 0,
        "memory_growth_fraction": growth,
        "memory_mb": memory,
        "dropped_messages": monitor.dropped if monitor else 0,
        "dropped_examples": monitor.reasons[:5] if monitor else [],
        "cases_lost": abs(stats[0] - file_cases) if stats else None,
        "episodes_lost": abs(stats[1] - file_episodes) if stats else None,
        "cases_in_file": file_cases,
        "episodes_in_file": file_episodes,
        "case_base_problems": case_base_problems(case_base),
        "outcomes": {str(k): v for k, v in sorted(monitor.outcomes.items())} if monitor else {},
        "scenario": args.scenario,
        "fidelity": args.fidelity,
        "sample_period_s": args.sample_period,
    }
    if error:
        result["error"] = error
    if monitor is not None:
        monitor.close()
    context.try_shutdown()
    return result


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The command line of ``qcbrl bench soak``."""
    p = argparse.ArgumentParser(prog="qcbrl bench soak", description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=5.0, help="soak time (default 5)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.add_argument("--scenario", default="1v1", help="HFO scenario (default 1v1)")
    p.add_argument("--fidelity", default="fast", choices=("fast", "humanoid"))
    p.add_argument("--camera-rate", type=float, default=1.0, help="humanoid camera rate (Hz sim)")
    p.add_argument("--method", default="qcbrl")
    p.add_argument(
        "--episodes",
        type=int,
        default=1_000_000,
        help="episodes requested (more than the minutes allow; the referee draws their seeds)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results/soak", help="case base, logs and soak.json here")
    p.add_argument("--sample-period", type=float, default=5.0, help="s between RSS samples")
    p.add_argument(
        "--answer-timeout", type=float, default=10.0, help="s before a decision counts as dropped"
    )
    p.add_argument(
        "--world-state-timeout",
        type=float,
        default=3.0,
        help="referee watchdog (s): how soon a stalled episode is ended",
    )
    p.add_argument("--stall-timeout", type=float, default=60.0, help="s without any message")
    p.add_argument("--startup-timeout", type=float, default=120.0)
    p.add_argument("--domain-id", type=int, default=None, help="default: from the process id")
    args = p.parse_args(argv)
    if not args.minutes > 0 or not args.sample_period > 0:
        p.error("--minutes and --sample-period must be > 0")
    if args.domain_id is None:
        args.domain_id = 101 + os.getpid() % 100
    return args


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``qcbrl bench soak``; exit code 1 when a target is missed or it failed."""
    args = parse_args(list(sys.argv[1:] if argv is None else argv))
    Path(args.out).mkdir(parents=True, exist_ok=True)

    def log(message: str) -> None:
        print(f"[qcbrl bench soak] {message}", file=sys.stderr, flush=True)

    log(f"{args.minutes:g} min of {args.scenario}, {args.fidelity} fidelity, 4 processes")
    result = run_soak(args, log)
    (Path(args.out) / "soak.json").write_text(json.dumps(result, indent=1) + "\n", "utf-8")
    if args.json:
        print(json.dumps(result))
    else:
        for key in ("minutes", "episodes", "decisions", "memory_growth_fraction"):
            print(f"{key:<24} {result[key]}")
        for key in ("dropped_messages", "cases_lost", "episodes_lost", "case_base_problems"):
            print(f"{key:<24} {result[key]}")
    ok = (
        "error" not in result
        and result["memory_growth_fraction"] <= 0.05
        and result["dropped_messages"] == 0
        and result["cases_lost"] == 0
        and not result["case_base_problems"]
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
