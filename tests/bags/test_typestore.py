"""The bag type store: Jazzy + qcbrl_interfaces, with the build's RIHS01 type hashes."""

from __future__ import annotations

from pathlib import Path

import pytest

from qcbrl_ros.bags.typestore import (
    INTERFACES_PACKAGE,
    UnknownTypeError,
    custom_type_definitions,
    interfaces_share_dir,
    message_definition,
    qcbrl_typestore,
    reference_hashes,
    type_hash,
)

#: The interface package's source folder (the installed one must match it).
SOURCE_DIR = Path(__file__).resolve().parents[2] / "src" / "qcbrl_interfaces"


def test_every_interface_is_registered():
    store = qcbrl_typestore()
    msgs = {p.stem for p in (SOURCE_DIR / "msg").glob("*.msg")}
    assert msgs, "no .msg files in the source tree"
    for name in msgs:
        assert f"{INTERFACES_PACKAGE}/msg/{name}" in store.fielddefs
    for name in (p.stem for p in (SOURCE_DIR / "srv").glob("*.srv")):
        assert f"{INTERFACES_PACKAGE}/srv/{name}_Request" in store.fielddefs


def test_type_hashes_equal_the_generated_type_descriptions():
    """rosbags' RIHS01 hashes == rosidl_generator_type_description's, for all our types."""
    reference = reference_hashes()
    ours = {k: v for k, v in reference.items() if k.startswith(INTERFACES_PACKAGE + "/")}
    assert len(ours) >= len(list((SOURCE_DIR / "msg").glob("*.msg"))), "interfaces not built?"
    store = qcbrl_typestore()
    checked = 0
    for name, expected in ours.items():
        if name in store.fielddefs:  # the srv wrapper types themselves are not messages
            assert type_hash(name) == expected, name
            checked += 1
    assert checked >= len(list((SOURCE_DIR / "msg").glob("*.msg")))
    # the standard types our messages use agree too
    for name in ("std_msgs/msg/Header", "geometry_msgs/msg/Pose", "builtin_interfaces/msg/Time"):
        assert type_hash(name) == reference[name], name


def test_source_and_installed_definitions_agree():
    source, built = (
        custom_type_definitions(SOURCE_DIR),
        custom_type_definitions(interfaces_share_dir()),
    )
    assert source and all(built[name] == tree for name, tree in source.items())


def test_message_definition_names_dependencies():
    text = message_definition("qcbrl_interfaces/msg/Detections")
    assert "Ball[] balls" in text and "MSG: qcbrl_interfaces/Ball" in text


def test_unknown_type():
    with pytest.raises(UnknownTypeError, match="unknown message type 'nope/msg/Nope'"):
        type_hash("nope/msg/Nope")
