"""The sample bags in bags/: readable by rosbags and by the mcap library, and replayable."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader

from qcbrl_ros.bags.reader import BagReader, bag_info, deserialize, embedded_metadata
from qcbrl_ros.bags.typestore import legacy_typestore, type_hash
from qcbrl_tools.bags.cli import info_main, replay_main
from qcbrl_tools.bags.replay import replay_perception

BAGS = Path(__file__).resolve().parents[2] / "bags"
SAMPLES = sorted(p.parent for p in BAGS.glob("*/metadata.yaml"))
SYSTEM_TOPICS = {
    "/clock",
    "/camera/image_raw",
    "/camera/camera_info",
    "/camera/pose",
    "/sim/world_state",
    "/sim/decision_point",
    "/perception/detections",
    "/perception/state",
    "/reasoner/action",
    "/referee/episode",
}
#: The repository's limit for all sample bags together.
LIMIT_BYTES = 25 * 2**20


def test_there_are_sample_bags_and_they_are_small():
    assert SAMPLES, f"no sample bags under {BAGS}"
    total = sum(f.stat().st_size for bag in SAMPLES for f in bag.iterdir())
    assert total <= LIMIT_BYTES


@pytest.mark.parametrize("bag", SAMPLES, ids=lambda p: p.name)
def test_bag_info(bag, capsys):
    assert info_main([str(bag)]) == 0
    out = capsys.readouterr().out
    info = bag_info(bag)
    assert info.storage == "mcap" and info.message_count > 0 and info.duration_ns > 0
    for topic in info.topics:
        assert topic.name in out and topic.msgtype in out
        # Recorded with the current definition, or an earlier one the reader still knows.
        assert topic.type_hash == type_hash(topic.msgtype) or (
            legacy_typestore(topic.msgtype, topic.type_hash) is not None
        ), topic.name


@pytest.mark.parametrize("bag", SAMPLES, ids=lambda p: p.name)
def test_episode_status_recorded_before_end_reason_still_reads(bag):
    """EpisodeStatus gained end_reason and reason after the sample was recorded: its messages
    read with the earlier definition (they lack the new fields), the type check passes."""
    with BagReader(bag) as reader:
        reader.check_types(["/referee/episode"])
        statuses = [deserialize(m) for m in reader.messages(["/referee/episode"])]
    assert [s.state for s in statuses] == [0, 1, 2]
    assert statuses[-1].outcome == 2  # CAPTURED_BY_DEFENSE
    assert not hasattr(statuses[-1], "end_reason")


@pytest.mark.parametrize("bag", SAMPLES, ids=lambda p: p.name)
def test_world_state_recorded_before_the_rules_facts_still_reads(bag):
    """WorldState gained the rules' facts (period_end ... ball_before) after the sample was
    recorded: its messages read with the earlier definition, the type check passes."""
    with BagReader(bag) as reader:
        reader.check_types(["/sim/world_state"])
        states = [deserialize(m) for m in reader.messages(["/sim/world_state"])]
    assert len(states) == 180
    assert all(len(s.robots) == 3 for s in states)
    assert not hasattr(states[-1], "period_end")


@pytest.mark.parametrize("bag", SAMPLES, ids=lambda p: p.name)
def test_metadata_agrees_with_the_files_and_names_them(bag):
    """metadata.yaml and each file's embedded metadata name the file as it is called now."""
    assert bag_info(bag).warnings == ()
    (storage,) = [p for p in bag.iterdir() if p.suffix == ".mcap"]
    assert storage.name == f"{bag.name}.mcap"
    meta = embedded_metadata(storage)
    assert meta is not None
    assert meta["relative_file_paths"] == [storage.name]
    assert [f["path"] for f in meta["files"]] == [storage.name]


@pytest.mark.parametrize("bag", SAMPLES, ids=lambda p: p.name)
def test_mcap_library_reads_the_same_messages(bag):
    (mcap_file,) = bag.glob("*.mcap")
    with BagReader(bag) as reader:
        ours = [(m.topic, m.timestamp_ns, m.data) for m in reader.messages()]
        counts = {t.name: t.count for t in reader.info().topics}
    with mcap_file.open("rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        assert summary.statistics.message_count == len(ours)
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        theirs = [(c.topic, m.log_time, m.data) for _, c, m in r.iter_messages(log_time_order=True)]
    assert sorted(theirs) == sorted(ours)
    assert {c.topic: counts[c.topic] for c in summary.channels.values()} == counts


def _episode_bags() -> list[Path]:
    return [b for b in SAMPLES if b.name.startswith("humanoid_1v2")]


def test_a_humanoid_1v2_episode_from_the_full_system():
    (bag,) = _episode_bags()[:1] or [None]
    assert bag is not None, "no humanoid_1v2_* sample bag"
    info = bag_info(bag)
    have = {t.name for t in info.topics if t.count > 0}
    assert SYSTEM_TOPICS <= have


@pytest.mark.slow
@pytest.mark.parametrize("bag", _episode_bags(), ids=lambda p: p.name)
def test_replayed_images_give_the_recorded_detections(bag, capsys):
    result = replay_perception(bag)
    assert result.frames > 0 and result.compared > 0
    assert result.mismatched == 0, result.summary()
    assert replay_main(["perception", str(bag), "--strict"]) == 0
    assert "identical" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("bag", _episode_bags(), ids=lambda p: p.name)
def test_playing_into_perception_node_reproduces_the_detections(bag, ros_context):
    """Playing the camera topics into a live perception_node gives the recorded detections."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from bags.helpers import spinning, wait_for
    from qcbrl_interfaces.msg import Detections
    from qcbrl_perception.perception_node import PerceptionNode
    from qcbrl_ros.bags.player import Player, PlayOptions
    from qcbrl_ros.bags.reader import RecordedMessage, deserialize
    from qcbrl_ros.sync import stamp_ns
    from qcbrl_tools.bags.replay import compare_seen, seen_from_msg

    with BagReader(bag) as reader:
        # Only frames the bag holds can be replayed (the camera is best effort: the recorder
        # may have missed a frame that perception saw).
        frames = {
            stamp_ns(i.header.stamp)
            for i in map(deserialize, reader.messages(["/camera/image_raw"]))
        }
        recorded = {
            stamp_ns(d.header.stamp): seen_from_msg(d)
            for d in map(deserialize, reader.messages(["/perception/detections"]))
            if stamp_ns(d.header.stamp) in frames
        }
    assert recorded
    # Not a MultiThreadedExecutor: it busy-loops with rmw_fastrtps and can starve the camera/pose
    # callback past perception's pose wait (system.InProcessNodes); every callback here is short.
    executor = SingleThreadedExecutor(context=ros_context)
    nodes = [
        PerceptionNode(context=ros_context),
        Node("bag_test_detections", context=ros_context),
        Node("bag_test_play", context=ros_context),
    ]
    got: list[bytes] = []
    nodes[1].create_subscription(Detections, "perception/detections", got.append, 100, raw=True)
    for node in nodes:
        executor.add_node(node)
    options = PlayOptions(
        rate=0.5,
        topics=["/camera/image_raw", "/camera/camera_info", "/camera/pose", "/sim/decision_point"],
        wait_s=10.0,
        require_subscribers=True,
    )
    try:
        with spinning(executor):
            player = Player(nodes[2], bag, options)
            report = player.play()
            player.close()
            assert report.acked
            # perception_node keeps only the latest frame while it is busy (by design), and in
            # this replay it waits for each frame's camera/pose: it skips frames (known, see
            # docs/results/bags.md). Every frame it does analyse must match the recording.
            wait_for(lambda: len(got) >= len(recorded), 10.0)
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
    detections = "qcbrl_interfaces/msg/Detections"
    msgs = [deserialize(RecordedMessage("/perception/detections", detections, 0, b)) for b in got]
    stamps = {stamp_ns(m.header.stamp) for m in msgs}
    assert stamps <= set(recorded)
    assert len(stamps) >= 0.25 * len(recorded), (len(stamps), len(recorded))
    for m in msgs:
        same, diff, why = compare_seen(seen_from_msg(m), recorded[stamp_ns(m.header.stamp)])
        # The same detections up to floating-point reassociation (the pipeline's arithmetic was
        # regrouped for speed after the sample was recorded: a last-digit difference).
        assert same and diff <= 1e-9, why
