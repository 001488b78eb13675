"""The humanoid closed loop: the four real nodes (perception, not ground truth) play episodes to
the referee's verdicts without the watchdog, and ``qcbrl system --record`` writes a bag of it.

One ``qcbrl system`` run (a subprocess, as a user runs it: its nodes' log lines are captured) is
shared by the tests of this module; it takes ~15 s wall on the 2-core machine.
"""

from __future__ import annotations

import csv
import json
import os
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from ros_testing import ros_domain_id

from qcbrl_bringup import system
from qcbrl_ros.bags.reader import BagReader, deserialize
from qcbrl_ros.bags.topics import SYSTEM_TOPICS

# Every test here runs the humanoid/system simulation (or shares a module fixture that does).
pytestmark = pytest.mark.slow

EPISODES = 2
SEED = 7  # a seed whose first episodes are short in sim time


def _qcbrl(*args: str, timeout: float) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "qcbrl_core.cli", *args]
    env = dict(os.environ, MUJOCO_GL="egl")
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def humanoid_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, str]:
    """(output folder, bag, the run's stderr) of a 2-episode humanoid run with --record."""
    root = tmp_path_factory.mktemp("humanoid")
    out, bag = root / "run", root / "bag"
    done = _qcbrl(
        "system",
        *("--scenario", "1v2", "--episodes", str(EPISODES), "--seed", str(SEED)),
        *("--fidelity", "humanoid", "--state", "perception"),
        *("--out", str(out), "--record", str(bag), "--domain-id", str(ros_domain_id())),
        "--quiet",
        timeout=110,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return out, bag, done.stderr


@pytest.mark.timeout(150)
def test_humanoid_episodes_end_with_verdicts_and_no_watchdog(humanoid_run) -> None:
    out, _, stderr = humanoid_run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == EPISODES
    judged = sum(summary[k] for k in ("goals", "out_of_bounds", "captured", "out_of_time"))
    assert judged == EPISODES
    assert summary["watchdog_endings"] == 0
    assert "watchdog:" not in stderr and "[ERROR]" not in stderr, stderr[-3000:]
    with (out / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["watchdog"] for r in rows] == ["False"] * EPISODES
    assert all(int(r["decisions"]) >= 1 for r in rows)  # perception answered decisions
    conn = sqlite3.connect(f"file:{out / 'case_base.sqlite'}?mode=ro", uri=True)
    try:
        assert conn.execute("SELECT COUNT(*) FROM episodes").fetchone()[0] == EPISODES
    finally:
        conn.close()


@pytest.mark.timeout(150)
def test_record_writes_a_bag_of_the_systems_topics(humanoid_run) -> None:
    _, bag, stderr = humanoid_run
    assert f"recorded {bag}" in stderr
    info = _qcbrl("bag", "info", str(bag), timeout=60)
    assert info.returncode == 0, info.stderr
    for topic in SYSTEM_TOPICS:  # every topic of the system, camera and perception included
        name = "/" + topic.lstrip("/")
        line = next((x for x in info.stdout.splitlines() if f"Topic: {name} " in x), None)
        assert line is not None, f"{name} missing from bag info:\n{info.stdout}"
        assert int(line.split("Count:")[1].split("|")[0]) > 0, line
    with BagReader(bag) as reader:
        ended = [
            deserialize(m)
            for m in reader.messages(["/referee/episode"])
            if deserialize(m).state == 2
        ]
        actions = [deserialize(m) for m in reader.messages(["/reasoner/action"])]
    assert len({e.episode_id for e in ended}) == EPISODES  # recorded from start to end
    assert {a.episode_id for a in actions} <= {e.episode_id for e in ended}


def test_the_monitor_counts_the_referees_watchdog_endings(ros_context) -> None:
    """The watchdog's ending is a field of EpisodeStatus (end_reason), not a log line."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from qcbrl_interfaces.msg import EpisodeStatus
    from qcbrl_ros import names, qos

    monitor = system.Monitor(ros_context, 1)
    referee = Node("referee_node", context=ros_context)
    pub = referee.create_publisher(EpisodeStatus, names.EPISODE, qos.LATCHED)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(referee)
    try:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and len(monitor.ended) < 2:
            for episode, why in ((7, EpisodeStatus.END_WATCHDOG), (8, EpisodeStatus.END_RULES)):
                pub.publish(
                    EpisodeStatus(
                        episode_id=episode,
                        state=EpisodeStatus.STATE_ENDED,
                        outcome=EpisodeStatus.OUTCOME_OUT_OF_TIME,
                        end_reason=why,
                        reason="watchdog: no world state" if episode == 7 else "",
                    )
                )
            executor.spin_once(timeout_sec=0.1)
        assert set(monitor.ended) == {7, 8}
        assert monitor.watchdog_ended == {7}
    finally:
        executor.shutdown(timeout_sec=1.0)
        referee.destroy_node()
        monitor.close()


def test_record_into_an_existing_folder_is_refused_before_anything_runs(tmp_path, capsys) -> None:
    (tmp_path / "bag").mkdir()
    with pytest.raises(SystemExit):
        system.parse_args(["--record", str(tmp_path / "bag")])
    assert "exists already" in capsys.readouterr().err
