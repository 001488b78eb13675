"""Fuzz the bag reader with truncated, bit-flipped and rewritten bags (MCAP and sqlite3).

Reading a damaged bag (open, info, every message, deserialise) either works or raises
:class:`BagError` (``UnknownTypeError`` for a type the store lacks) with a message, within a
time limit; the bag's files are never modified by reading.
"""

from __future__ import annotations

import hashlib
import shutil
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from qcbrl_ros.bags.reader import BagReader, deserialize
from qcbrl_ros.bags.typestore import UnknownTypeError, qcbrl_typestore
from qcbrl_ros.bags.writer import BagError, BagWriter

FUZZ = settings.get_profile("qcbrl-fuzz")
STATE = "qcbrl_interfaces/msg/SoccerState"
READ_LIMIT_S = 20


def _state_bytes(i: int) -> bytes:
    store = qcbrl_typestore()
    t = store.types
    msg = t[STATE](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](i, 0), frame_id="f"),
        episode_id=1,
        decision_id=i,
        has_ball=True,
        goal_distance=2.0,
        goal_angle=0.5,
        open_goal_angle=0.25,
        opponent_distance=1.0,
        opponent_angle=-0.5,
        goal_visible=True,
        opponent_visible=bool(i % 2),
    )
    return bytes(store.serialize_cdr(msg, STATE))


@pytest.fixture(scope="module", params=["mcap", "sqlite3"])
def good_bag(request, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("bags") / f"bag_{request.param}"
    with BagWriter(path, request.param) as w:
        w.add_topic("/perception/state", STATE)
        for i in range(30):
            w.write("/perception/state", 10**9 + i * 10**7, _state_bytes(i + 1))
    return path


@contextmanager
def _time_limit(seconds: int) -> Iterator[None]:
    def fail(*_: object) -> None:
        raise TimeoutError(f"reading the bag took more than {seconds} s (a hang)")

    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _digests(bag: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(bag.iterdir())}


def _read_all(bag: Path) -> None:
    before = _digests(bag)
    with _time_limit(READ_LIMIT_S):
        try:
            with BagReader(bag) as reader:
                reader.info()
                for message in reader.messages():
                    try:
                        deserialize(message)
                    except BagError as exc:
                        assert message.topic in str(exc)
        except (BagError, UnknownTypeError) as exc:
            assert str(exc)
    assert _digests(bag) == before, "reading a bag modified it"


def _storage_file(bag: Path) -> Path:
    return next(p for p in bag.iterdir() if p.suffix in (".mcap", ".db3"))


@pytest.mark.slow
@FUZZ
@given(st.data())
def test_truncated_and_bit_flipped_storage(tmp_path_factory, good_bag, data):
    bag = tmp_path_factory.mktemp("damaged") / "bag"
    shutil.copytree(good_bag, bag)
    storage = _storage_file(bag)
    raw = bytearray(storage.read_bytes())
    raw = raw[: data.draw(st.integers(0, len(raw)), label="cut")]
    for _ in range(data.draw(st.integers(0, 8), label="flips")):
        if raw:
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] = data.draw(st.integers(0, 255))
    storage.write_bytes(bytes(raw))
    _read_all(bag)


#: Metadata keys to rewrite (``message_count`` and ``files`` are tested on their own below).
METADATA_EDITS = st.sampled_from(
    [
        "version",
        "storage_identifier",
        "topics_with_message_count",
        "relative_file_paths",
        "duration",
        "starting_time",
    ]
)


@pytest.mark.slow
@FUZZ
@given(
    METADATA_EDITS,
    st.one_of(
        st.none(),
        st.integers(-(2**64), 2**64),
        st.text(max_size=10),
        st.lists(st.integers(), max_size=3),
        st.just({}),
        st.just(["../../etc/passwd"]),
    ),
)
def test_rewritten_metadata(tmp_path_factory, good_bag, key, value):
    bag = tmp_path_factory.mktemp("meta") / "bag"
    shutil.copytree(good_bag, bag)
    meta_path = bag / "metadata.yaml"
    meta = yaml.safe_load(meta_path.read_text())
    meta["rosbag2_bagfile_information"][key] = value
    meta_path.write_text(yaml.safe_dump(meta))
    _read_all(bag)


@pytest.mark.slow
@FUZZ
@given(st.binary(max_size=200))
def test_undeserialisable_payloads(tmp_path_factory, payload):
    bag = tmp_path_factory.mktemp("payload") / "bag"
    with BagWriter(bag) as w:
        w.add_topic("/perception/state", STATE)
        w.write("/perception/state", 1, payload)
    _read_all(bag)


@pytest.mark.parametrize("key,value", [("message_count", None), ("files", "x")])
def test_non_integer_message_count_is_a_bag_error(tmp_path, good_bag, key, value):
    bag = tmp_path / "bag"
    shutil.copytree(good_bag, bag)
    meta_path = bag / "metadata.yaml"
    meta = yaml.safe_load(meta_path.read_text())
    meta["rosbag2_bagfile_information"][key] = value
    meta_path.write_text(yaml.safe_dump(meta))
    with pytest.raises(BagError):
        with BagReader(bag) as reader:
            reader.info()
