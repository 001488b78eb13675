"""``qcbrl bag replay perception`` pairs frames and detections by stamp *and* order.

Two frames may share a header stamp; a dict keyed by stamp paired both with the one recorded
detection of that stamp (a bag of 33 frames and 32 detections reported "compared: 33").
"""

from __future__ import annotations

from pathlib import Path

import pytest

from qcbrl_ros.bags.reader import BagReader
from qcbrl_ros.bags.writer import BagWriter
from qcbrl_tools.bags.cli import replay_main
from qcbrl_tools.bags.replay import replay_perception

SAMPLE = Path(__file__).resolve().parents[2] / "bags" / "humanoid_1v2_episode"
IMAGE = "/camera/image_raw"


def _copy(out: Path, frame: int, copies: int) -> Path:
    """The sample bag with its ``frame``-th camera frame written ``copies`` times (0: dropped)."""
    with BagReader(SAMPLE) as reader, BagWriter(out) as writer:
        for topic, conn in reader.connections.items():
            # The recorded definitions (the sample predates fields added since).
            writer.add_topic(topic, conn.msgtype, conn.ext.offered_qos_profiles, conn.digest)
        n = 0
        for m in reader.messages():
            repeat = 1
            if m.topic == IMAGE:
                repeat = copies if n == frame else 1
                n += 1
            for k in range(repeat):
                writer.write(m.topic, m.timestamp_ns + k, m.data)
    return out


@pytest.mark.slow
def test_a_repeated_stamp_is_paired_once(tmp_path, capsys):
    result = replay_perception(_copy(tmp_path / "twice", frame=10, copies=2))
    assert result.frames == 63 and result.analysed == 63
    assert result.recorded == 62
    assert result.compared == 62 and result.same == 62
    assert result.frames_without_detections == 1 and result.unmatched_detections == 0
    assert replay_main(["perception", str(tmp_path / "twice")]) == 0
    out = capsys.readouterr().out
    assert "recorded detections: 62, compared: 62, identical: 62" in out
    assert "unmatched: 1 analysed frame(s) without recorded detections" in out


@pytest.mark.slow
def test_a_detection_without_its_frame_is_reported(tmp_path):
    result = replay_perception(_copy(tmp_path / "dropped", frame=10, copies=0))
    assert result.frames == 61 and result.compared == 61 and result.same == 61
    assert result.unmatched_detections == 1 and result.frames_without_detections == 0
    assert "1 recorded detection(s) without an analysed frame" in result.summary()
