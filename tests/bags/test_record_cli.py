"""``qcbrl bag record`` as a process: SIGTERM finishes the bag; nothing half-written is left."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from rclpy.qos import QoSProfile

from bags.helpers import wait_for
from qcbrl_interfaces.msg import SoccerState
from qcbrl_ros.bags.reader import BagReader


def _record(tmp_path, *args: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "qcbrl_core.cli", "bag", "record", "--out", str(tmp_path / "bag")]
    return subprocess.Popen(
        [*cmd, *args],
        env=dict(os.environ),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.mark.slow
def test_sigterm_finishes_the_bag(ros_node, tmp_path):
    pub = ros_node("bag_cli_talker").create_publisher(
        SoccerState, "perception/state", QoSProfile(depth=10)
    )
    proc = _record(tmp_path, "--topics", "perception/state", "--status-period", "0.2")
    try:
        assert wait_for(lambda: pub.get_subscription_count() > 0, 20.0)
        for i in range(1, 11):
            pub.publish(SoccerState(episode_id=1, decision_id=i))
        assert pub.wait_for_all_acked()
        time.sleep(0.3)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "/perception/state" in err  # the status line
    assert [p.name for p in tmp_path.iterdir()] == ["bag"]
    with BagReader(tmp_path / "bag") as reader:
        assert [m.topic for m in reader.messages()] == ["/perception/state"] * 10
    assert "Count:     10" in out


def test_existing_target_is_refused(tmp_path):
    (tmp_path / "bag").mkdir()
    proc = _record(tmp_path, "--duration", "1")
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 1 and "exists already" in err
