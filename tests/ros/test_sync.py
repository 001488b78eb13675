"""The one stamp synchronizer (qcbrl_ros.sync): order, repeated stamps, eviction, expiry."""

from __future__ import annotations

import pytest

from qcbrl_ros.sync import StampSync, Stream, stamp_ns


def test_out_of_order_arrival_joins_whatever_comes_last() -> None:
    sync: StampSync[str] = StampSync(["image", "pose", "decision"])
    assert sync.add("decision", 20, "d20") == []
    assert sync.add("image", 10, "i10") == []
    assert sync.add("pose", 20, "p20") == []
    assert sync.add("decision", 10, "d10") == []
    (frame,) = sync.add("image", 20, "i20")  # 20 complete before 10
    assert frame.stamp == 20 and dict(frame.items) == {
        "image": "i20",
        "pose": "p20",
        "decision": "d20",
    }
    (frame,) = sync.add("pose", 10, "p10")
    assert (frame["image"], frame["pose"], frame["decision"]) == ("i10", "p10", "d10")
    assert all(sync.waiting(s) == 0 for s in ("image", "pose", "decision"))
    assert sync.stats("image").joined == 2


def test_repeated_stamps_pair_by_stamp_and_order() -> None:
    """Two frames of one stamp never both take the one detection of that stamp: the k-th item
    of a stamp joins the k-th of the other stream."""
    sync: StampSync[str] = StampSync(["frame", "detections"])
    sync.add("frame", 5, "f1")
    sync.add("frame", 5, "f2")
    (first,) = sync.add("detections", 5, "d1")
    assert (first["frame"], first["detections"]) == ("f1", "d1")
    assert sync.waiting("frame") == 1 and sync.waiting("detections") == 0
    (second,) = sync.add("detections", 5, "d2")
    assert (second["frame"], second["detections"]) == ("f2", "d2")
    # take(): the same order, one stream at a time
    sync.add("detections", 7, "a")
    sync.add("detections", 7, "b")
    assert [sync.take("detections", 7) for _ in range(3)] == ["a", "b", None]
    assert sync.stats("detections").taken == 2 and sync.stats("detections").added == 4


def test_replace_keeps_the_newest_and_reuse_joins_again() -> None:
    sync: StampSync[str] = StampSync(
        [Stream("image", reuse=True, replace=True), Stream("decision", replace=True)]
    )
    sync.add("image", 1, "old")
    sync.add("image", 1, "new")
    assert sync.waiting("image") == 1 and sync.stats("image").replaced == 1
    assert [f["image"] for f in sync.add("decision", 1, "d")] == ["new"]
    assert [f["image"] for f in sync.add("decision", 1, "d again")] == ["new"]  # kept
    assert sync.peek("image", 1) == "new" and sync.take("image", 1) == "new"
    assert sync.waiting("image") == 1  # a reused item stays until evicted


def test_optional_streams_join_when_waiting_and_never_complete_a_frame() -> None:
    sync: StampSync[str] = StampSync(["image", Stream("pose", required=False)])
    assert sync.add("pose", 3, "p3") == []  # alone it completes nothing
    (with_pose,) = sync.add("image", 3, "i3")
    (without,) = sync.add("image", 4, "i4")
    assert with_pose.get("pose") == "p3" and without.get("pose") is None
    assert "pose" not in without.items


def test_eviction_bounds_memory_oldest_first_and_counts() -> None:
    sync: StampSync[int] = StampSync(["frame", "decision"], capacity=3)
    for stamp in range(10):
        sync.add("frame", stamp, stamp)
    assert sync.waiting("frame") == 3 and sync.stats("frame").evicted == 7
    assert sync.add("decision", 6, -1) == []  # its frame was evicted: it waits
    assert [f["frame"] for f in sync.add("decision", 8, -1)] == [8]
    # across repeated stamps the oldest arrival goes first
    sync2: StampSync[str] = StampSync(["a", "b"], capacity=2)
    sync2.add("a", 1, "x")
    sync2.add("a", 2, "y")
    sync2.add("a", 1, "z")  # evicts "x" (oldest), leaves "z" at stamp 1
    assert sync2.peek("a", 1) == "z" and sync2.stats("a").evicted == 1
    assert sync2.stats("a").waiting == 2


def test_a_frame_that_never_comes_expires_its_partner() -> None:
    now = [0.0]
    sync: StampSync[str] = StampSync(
        ["image", Stream("decision", capacity=None)], clock=lambda: now[0]
    )
    sync.add("decision", 100, "d100")
    now[0] = 0.6
    sync.add("decision", 200, "d200")
    assert sync.expire("decision", 1.0) == []
    now[0] = 1.5
    (late,) = sync.expire("decision", 1.0)  # 100 waited 1.5 s, 200 only 0.9 s
    assert (late.stamp, late.item, late.received) == (100, "d100", 0.0)
    assert sync.stats("decision").expired == 1 and sync.waiting("decision") == 1
    assert sync.add("image", 100, "late frame") == []  # its decision is gone
    assert [f["decision"] for f in sync.add("image", 200, "i200")] == ["d200"]


def test_bad_setups_and_unknown_streams_are_one_clear_error() -> None:
    with pytest.raises(ValueError, match="distinct"):
        StampSync(["a", "a"])
    with pytest.raises(ValueError, match="used up"):
        StampSync([Stream("a", reuse=True), Stream("b", required=False)])
    with pytest.raises(ValueError, match="capacity of b"):
        StampSync(["a", Stream("b", capacity=0)])
    sync: StampSync[str] = StampSync(["a"])
    with pytest.raises(KeyError, match="no stream 'x'"):
        sync.add("x", 1, "?")


def test_stamp_ns_of_a_time_message() -> None:
    from types import SimpleNamespace

    assert stamp_ns(SimpleNamespace(sec=3, nanosec=250_000_000)) == 3_250_000_000
