"""The four nodes together (fast fidelity): in one process, across processes, and a reasoner
killed mid-run and restarted."""

from __future__ import annotations

import argparse
import csv
import json
import signal
import sqlite3
import subprocess
import time

import pytest
from ros_testing import ros_domain_id

from qcbrl_bringup import system

# Every test here runs the humanoid/system simulation (or shares a module fixture that does).
pytestmark = pytest.mark.slow


def stored(path):
    """(cases, episode rows) of a case-base file, read-only."""
    conn = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        cases = sorted(conn.execute("SELECT problem, action, trust_tenths FROM cases"))
        episodes = conn.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
        return cases, episodes
    finally:
        conn.close()


@pytest.mark.parametrize("processes", [False, True], ids=["one_process", "four_processes"])
def test_three_episodes_are_judged_and_learned(tmp_path, processes, capsys):
    out = tmp_path / "run"
    argv = ["--scenario", "1v2", "--episodes", "3", "--fidelity", "fast", "--seed", "2"]
    argv += ["--out", str(out), "--domain-id", str(ros_domain_id()), "--quiet"]
    argv += ["--processes"] if processes else []
    assert system.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 3
    outcomes = sum(summary[k] for k in ("goals", "out_of_bounds", "captured", "out_of_time"))
    assert outcomes == 3
    cases, episodes = stored(out / "case_base.sqlite")
    assert episodes == 3  # the reasoner committed every episode the referee judged
    assert summary["cases"] == len(cases)
    if summary["goals"]:
        assert cases  # a goal retains its cases
    text = capsys.readouterr().out
    assert "episode   3/3" in text and "cases stored" in text


def test_a_killed_reasoner_restarts_with_its_case_base_and_keeps_learning(ros_context, tmp_path):
    case_base = tmp_path / "cb.sqlite"
    args = argparse.Namespace(
        fidelity="fast",
        scenario="1v1",
        seed=5,
        camera_rate=0.0,
        method="qcbrl",
        world_state_timeout=1.5,
    )
    specs = {s.role: s for s in system.node_specs(args, case_base)}
    # The restarted process on the system's DDS settings (no shared memory, as qcbrl system).
    env = system.ros_environment(ros_domain_id(), tmp_path / "log")
    env["ROS_LOG_DIR"] = str(tmp_path / "log")
    reasoner_cmd = system.process_command(specs["reasoner"], print)

    def start_reasoner():
        out = (tmp_path / f"reasoner{len(list(tmp_path.glob('reasoner*')))}.log").open("w")
        return subprocess.Popen(reasoner_cmd, env=env, stdout=out, stderr=subprocess.STDOUT)

    proc = start_reasoner()
    nodes = system.InProcessNodes(
        [specs["sim"], specs["perception"], specs["referee"]], ros_context, print
    )
    monitor = system.Monitor(ros_context, 1)
    try:
        assert monitor.wait_ready([], 60) is None
        monitor.run("1v1", 8, 5, 30)
        deadline = time.monotonic() + 60
        while monitor.stats_episodes < 2 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert monitor.stats_episodes >= 2
        proc.send_signal(signal.SIGKILL)  # mid-run: no clean shutdown
        proc.wait(timeout=10)
        before_cases, before_episodes = stored(case_base)
        assert before_episodes >= 2
        # The file is intact: a restarted reasoner loads exactly what was committed. (Wait for
        # its own log line: a CaseBaseStats of the killed reasoner may still be in flight.)
        proc = start_reasoner()
        loaded = f"with {len(before_cases)} cases after {before_episodes} stored episodes"
        log = tmp_path / "reasoner1.log"
        started = time.monotonic()
        while loaded not in log.read_text() and time.monotonic() < started + 60:
            assert proc.poll() is None, f"the restarted reasoner exited: {log.read_text()}"
            time.sleep(0.05)
        assert loaded in log.read_text(), log.read_text()
        while len(monitor.ended) < 8 and time.monotonic() < started + 90:
            time.sleep(0.05)
        assert len(monitor.ended) == 8
        time.sleep(0.5)
        _, after_episodes = stored(case_base)
        assert after_episodes > before_episodes  # learning went on after the restart
    finally:
        monitor.close()
        nodes.close()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=10)


def test_case_base_continues_a_saved_run_and_leaves_it_unchanged(tmp_path, capsys):
    """``--case-base FILE`` starts from a copy of a saved case base: its cases are there from the
    first decision (reused), the episodes are stored after the saved ones, FILE stays as it was;
    the run ends with its learning curve (text and learning.png)."""
    first, second = tmp_path / "first", tmp_path / "second"
    base = ["--scenario", "1v0", "--fidelity", "fast", "--domain-id", str(ros_domain_id())]
    assert (
        system.main([*base, "--episodes", "4", "--seed", "3", "--out", str(first), "--quiet"]) == 0
    )
    saved = first / "case_base.sqlite"
    cases, episodes = stored(saved)
    assert cases and episodes == 4  # 1v0: QCBRL scores and retains within four episodes
    before = saved.read_bytes()
    capsys.readouterr()
    argv = [*base, "--episodes", "2", "--seed", "11", "--out", str(second), "--quiet"]
    assert system.main([*argv, "--case-base", str(saved)]) == 0
    after_cases, after_episodes = stored(second / "case_base.sqlite")
    assert after_episodes == episodes + 2  # continued, not restarted
    assert saved.read_bytes() == before  # the saved file is only read
    rows = list(csv.DictReader((second / "episodes.csv").open()))
    assert sum(int(r["from_cases"]) for r in rows) > 0  # the saved cases were reused
    text = capsys.readouterr().out
    assert "learning curve (2 episodes, 1 trial)" in text and "cases (case base)" in text
    assert (second / "learning.png").stat().st_size > 1000
