"""``qcbrl bag info`` compares metadata.yaml with the storage files' own content and says so."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from qcbrl_ros.bags.reader import bag_info, embedded_metadata
from qcbrl_ros.bags.writer import BagWriter
from qcbrl_tools.bags.cli import info_main

STRING = "std_msgs/msg/String"
INT = "std_msgs/msg/Int32"
STORAGES = ["mcap", "sqlite3"]


def _bag(path: Path, storage: str = "mcap") -> Path:
    """A bag of 5 messages on /a and 3 on /b."""
    from qcbrl_ros.bags.typestore import qcbrl_typestore

    store = qcbrl_typestore()
    state = bytes(store.serialize_cdr(store.types[STRING](data="a"), STRING))
    action = bytes(store.serialize_cdr(store.types[INT](data=1), INT))
    with BagWriter(path, storage) as w:
        w.add_topic("/a", STRING)
        w.add_topic("/b", INT)
        for i in range(5):
            w.write("/a", 10**9 + i * 10**6, state)
        for i in range(3):
            w.write("/b", 2 * 10**9 + i * 10**6, action)
    return path


def _edit_metadata(bag: Path, edit) -> None:
    path = bag / "metadata.yaml"
    meta = yaml.safe_load(path.read_text())
    edit(meta["rosbag2_bagfile_information"])
    path.write_text(yaml.safe_dump(meta))


@pytest.mark.parametrize("storage", STORAGES)
def test_a_consistent_bag_has_no_warnings(tmp_path, storage):
    bag = _bag(tmp_path / "bag", storage)
    info = bag_info(bag)
    assert info.warnings == ()
    assert info.message_count == 8 and {t.name: t.count for t in info.topics} == {"/a": 5, "/b": 3}
    (storage_file,) = [p for p in bag.iterdir() if p.name != "metadata.yaml"]
    assert storage_file.stem == "bag"  # the writer names the file after the bag folder ...
    meta = embedded_metadata(storage_file)
    assert meta is not None and meta["message_count"] == 8
    assert meta["relative_file_paths"] == [storage_file.name]  # ... and so does its metadata


@pytest.mark.parametrize("storage", STORAGES)
def test_edited_counts_are_reported_and_the_files_figures_shown(tmp_path, storage, capsys):
    bag = _bag(tmp_path / "bag", storage)

    def edit(meta):
        meta["message_count"] = 80
        meta["topics_with_message_count"][0]["message_count"] = 50
        meta["duration"]["nanoseconds"] += 10**9

    _edit_metadata(bag, edit)
    info = bag_info(bag)
    assert info.message_count == 8 and {t.name: t.count for t in info.topics} == {"/a": 5, "/b": 3}
    assert info.duration_ns == 10**9 + 2 * 10**6
    text = "\n".join(info.warnings)
    assert "80 messages in metadata.yaml, 8 in the files" in text
    assert "topic /a has 50 messages in metadata.yaml, 5 in the files" in text
    assert "in metadata.yaml, from" in text  # the times
    assert info_main([str(bag)]) == 0
    out, err = capsys.readouterr()
    assert "Messages:          8" in out
    assert err.count("qcbrl bag info: warning: ") == 3


def test_a_topic_left_out_of_metadata_is_reported(tmp_path):
    bag = _bag(tmp_path / "bag")

    def edit(meta):
        meta["topics_with_message_count"] = meta["topics_with_message_count"][:1]
        meta["message_count"] = 5

    _edit_metadata(bag, edit)
    info = bag_info(bag)
    assert "topic /b (3 messages) is not in metadata.yaml" in "\n".join(info.warnings)
    assert {t.name: t.count for t in info.topics} == {"/a": 5, "/b": 3}


def test_an_unlisted_storage_file_is_reported(tmp_path):
    bag = _bag(tmp_path / "bag")
    shutil.copyfile(bag / "bag.mcap", bag / "bag_1.mcap")
    warnings = bag_info(bag).warnings
    assert any("storage file bag_1.mcap is not listed in metadata.yaml" in w for w in warnings)


@pytest.mark.parametrize("storage", STORAGES)
def test_a_renamed_bag_is_reported(tmp_path, storage):
    """Renaming folder, file and metadata.yaml by hand leaves the embedded metadata's old name."""
    suffix = {"mcap": ".mcap", "sqlite3": ".db3"}[storage]
    old = _bag(tmp_path / "newbag", storage)
    bag = old.rename(tmp_path / "episode")
    (bag / f"newbag{suffix}").rename(bag / f"episode{suffix}")

    def edit(meta):
        meta["relative_file_paths"] = [f"episode{suffix}"]
        for f in meta["files"]:
            f["path"] = f"episode{suffix}"

    _edit_metadata(bag, edit)
    (warning,) = bag_info(bag).warnings
    assert f"names newbag{suffix}, not episode{suffix}" in warning
