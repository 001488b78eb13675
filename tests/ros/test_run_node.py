"""qcbrl_ros.node.run_node in the four node executables: bad parameters are ONE line naming the
node, the file and the parameter, exit code 2, no traceback; Ctrl-C is a clean exit 0."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

MODULES = {
    "sim_bridge_node": "qcbrl_sim_bridge.sim_bridge_node",
    "perception_node": "qcbrl_perception.perception_node",
    "reasoner_node": "qcbrl_reasoner.reasoner_node",
    "referee_node": "qcbrl_referee.referee_node",
}
#: The node each check starts in ``make test-fast``; the other three run in ``make test`` (a node
#: process takes 1-3 s to start and fail here).
FAST_NODE = "referee_node"
NODES = [n if n == FAST_NODE else pytest.param(n, marks=pytest.mark.slow) for n in MODULES]
#: A real parameter of each node, misspelt.
TYPOS = {
    "sim_bridge_node": ("camera_rate_hzz", "camera_rate_hz"),
    "perception_node": ("ball.radiuss", "ball.radius"),
    "reasoner_node": ("epsilonn", "epsilon"),
    "referee_node": ("episode_limitt", "episode_limit"),
}


def _run(node: str, args: list[str], tmp_path, timeout: float = 60.0) -> tuple[int, str]:
    env = dict(os.environ, ROS_LOG_DIR=str(tmp_path / "log"))
    proc = subprocess.run(
        [sys.executable, "-m", MODULES[node], "--ros-args", *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return proc.returncode, proc.stdout + proc.stderr


def _one_line(out: str) -> str:
    lines = [line for line in out.splitlines() if line.strip()]
    assert len(lines) == 1, out
    assert "Traceback" not in out
    return lines[0]


@pytest.mark.parametrize("node", NODES)
def test_an_unknown_parameter_names_the_file_and_the_close_names(node, tmp_path) -> None:
    typo, real = TYPOS[node]
    head, _, leaf = typo.rpartition(".")
    body = f"{head}: {{{leaf}: 1.0}}" if head else f"{leaf}: 1.0"
    path = tmp_path / "params.yaml"
    path.write_text(f"{node}:\n  ros__parameters:\n    {body}\n")
    rc, out = _run(node, ["--params-file", str(path)], tmp_path)
    line = _one_line(out)
    assert rc == 2, out
    assert line.startswith(f"{node}: params file {path}: parameter '{typo}': unknown"), line
    assert f"'{real}'" in line, line


@pytest.mark.parametrize("node", NODES)
def test_a_missing_parameter_file_is_one_line_and_exit_2(node, tmp_path) -> None:
    missing = tmp_path / "nope.yaml"
    rc, out = _run(node, ["--params-file", str(missing)], tmp_path)
    assert rc == 2, out
    assert _one_line(out) == f"{node}: parameter file {missing} not found"


@pytest.mark.parametrize(
    ("node", "text", "needle"),
    [
        pytest.param(
            "reasoner_node",
            "epsilon: high",
            "parameter 'epsilon': must be a double, got 'high'",
            marks=pytest.mark.slow,
        ),
        ("referee_node", "episode_limit: -4", "parameter 'episode_limit': -4 is outside"),
        pytest.param(
            "sim_bridge_node",
            "camera_width: 640.5",
            "'camera_width': must be an integer",
            marks=pytest.mark.slow,
        ),
        ("perception_node", "ball: [1", "invalid YAML at line"),
        pytest.param(
            "sim_bridge_node",
            "mode: [1, a]",
            "a list must hold values of one type",
            marks=pytest.mark.slow,
        ),
    ],
)
def test_a_bad_value_or_file_is_one_line_and_exit_2(node, text, needle, tmp_path) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(f"{node}:\n  ros__parameters:\n    {text}\n")
    rc, out = _run(node, ["--params-file", str(path)], tmp_path)
    assert rc == 2, out
    line = _one_line(out)
    assert line.startswith(f"{node}: ") and str(path) in line and needle in line, line


def test_ctrl_c_is_a_clean_exit(tmp_path) -> None:
    env = dict(os.environ, ROS_LOG_DIR=str(tmp_path / "log"))
    proc = subprocess.Popen(
        [sys.executable, "-m", MODULES["referee_node"], "--ros-args", "-p", "episode_limit:=40"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + 30
        lines = []
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            lines.append(line)
            if "referee ready" in line or not line:
                break
        assert "referee ready" in "".join(lines), "".join(lines)
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, rest
    assert "Traceback" not in rest
