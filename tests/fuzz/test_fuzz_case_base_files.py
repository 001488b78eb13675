"""Fuzz the case-base loader (SQLite) and the JSON import: arbitrary, truncated, edited files.

Every file gives either a loaded case base whose cases fit the problem space or a
:class:`CaseBaseFileError` with a message, and a refused file is never modified (its bytes are
compared before and after).
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sqlite3
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qcbrl_core.agents import EpisodeReport
from qcbrl_core.cbr.case_base import CaseBase
from qcbrl_core.cbr.persistence import (
    CaseBaseFileError,
    SqliteCaseStore,
    export_json,
    import_json,
)
from qcbrl_core.cbr.similarity import ProblemSpace
from qcbrl_core.qualitative import full_cnd

FUZZ = settings.get_profile("qcbrl-fuzz")
SPACE = ProblemSpace.uniform(full_cnd(), 4)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _companions(path: Path) -> list[Path]:
    return [Path(str(path) + s) for s in ("-wal", "-shm")]


@pytest.fixture(scope="module")
def good_files(tmp_path_factory) -> tuple[Path, Path]:
    """A valid SQLite case base (checkpointed: one file) and its JSON export."""
    root = tmp_path_factory.mktemp("good")
    cb = CaseBase(SPACE)
    for i in range(12):
        cb.insert((i, i + 1, (3 * i) % 49, 48), i % 2)
    db = root / "cb.sqlite"
    with SqliteCaseStore.open(db, SPACE) as store:
        store.commit_episode(EpisodeReport(0, True, created=12, cases=12), cb)
    conn = sqlite3.connect(db)
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    conn.execute("PRAGMA journal_mode=DELETE")
    conn.close()
    for p in _companions(db):
        p.unlink(missing_ok=True)
    js = root / "cb.json"
    export_json(cb, js)
    return db, js


def _check_loaded(cb: CaseBase) -> None:
    problems = [c.problem for c in cb]
    assert len(set(problems)) == len(problems)
    for c in cb:
        SPACE.validate(c.problem)
        assert 0 <= c.trust.tenths <= 10


def _open_and_check(path: Path) -> None:
    before = _digest(path)
    try:
        with SqliteCaseStore.open(path, SPACE, create=False) as store:
            _check_loaded(store.load())
            store.episodes()
    except CaseBaseFileError as exc:
        assert str(path) in str(exc)
        assert _digest(path) == before, "a refused case-base file was modified"
        assert not any(p.exists() for p in _companions(path)), "a refused file got a WAL"


@FUZZ
@given(st.binary(max_size=4096) | st.just(b"SQLite format 3\x00") | st.just(b""))
def test_arbitrary_bytes(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("bytes") / "cb.sqlite"
    path.write_bytes(data)
    _open_and_check(path)


@FUZZ
@given(st.data())
def test_truncated_or_bit_flipped_sqlite(tmp_path_factory, good_files, data):
    raw = good_files[0].read_bytes()
    cut = data.draw(st.integers(0, len(raw)), label="cut")
    blob = bytearray(raw[:cut])
    for _ in range(data.draw(st.integers(0, 6), label="flips")):
        if blob:
            i = data.draw(st.integers(0, len(blob) - 1))
            blob[i] ^= 1 << data.draw(st.integers(0, 7))
    path = tmp_path_factory.mktemp("cut") / "cb.sqlite"
    path.write_bytes(bytes(blob))
    _open_and_check(path)


ODD_VALUES = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=True),
    st.text(max_size=20),
    st.binary(max_size=8),
    st.none(),
    st.sampled_from(["[1,2,3,4]", "[1,2,3]", "[0,0,0,99]", "null", "{}", "[[1],2,3,4]", "[1e400]"]),
)


@FUZZ
@given(
    st.sampled_from(
        ["problem", "action", "trust_tenths", "created_episode", "last_used_episode", "id"]
    ),
    ODD_VALUES,
    st.sampled_from(["next_case_id", "schema_version", "problem_space", "format"]),
    ODD_VALUES | st.just("12"),
)
@pytest.mark.slow
def test_edited_rows_and_meta(tmp_path_factory, good_files, column, value, key, meta_value):
    path = tmp_path_factory.mktemp("edit") / "cb.sqlite"
    shutil.copy(good_files[0], path)
    conn = sqlite3.connect(path)
    try:
        with conn:
            conn.execute(f"UPDATE cases SET {column} = ? WHERE id = 3", (value,))
    except sqlite3.IntegrityError:
        pass  # the schema's constraints refused it: nothing to load
    try:
        with conn:
            conn.execute("UPDATE meta SET value = ? WHERE key = ?", (meta_value, key))
    except sqlite3.IntegrityError:
        pass
    conn.close()
    _open_and_check(path)


def _json_values(depth: int = 3):
    return st.recursive(
        st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner),
        max_leaves=12,
    )


@FUZZ
@given(st.data())
def test_json_import_arbitrary_truncated_or_edited(tmp_path_factory, good_files, data):
    original = json.loads(good_files[1].read_text())
    kind = data.draw(st.sampled_from(["truncated", "edited", "arbitrary", "bytes"]), label="kind")
    if kind == "truncated":
        text = good_files[1].read_bytes()
        blob = text[: data.draw(st.integers(0, len(text) - 1))]
    elif kind == "edited":
        doc = json.loads(json.dumps(original))
        target = data.draw(st.sampled_from(["top", "case"]))
        where = doc if target == "top" else doc["cases"][data.draw(st.integers(0, 11))]
        key = data.draw(st.sampled_from([*where.keys(), "extra"]))
        where[key] = data.draw(_json_values())
        blob = json.dumps(doc).encode()
    elif kind == "arbitrary":
        blob = json.dumps(data.draw(_json_values())).encode()
    else:
        blob = data.draw(st.binary(max_size=300))
    path = tmp_path_factory.mktemp("json") / "cb.json"
    path.write_bytes(blob)
    before = _digest(path)
    try:
        _check_loaded(import_json(path, SPACE))
    except CaseBaseFileError as exc:
        assert str(path) in str(exc)
    assert _digest(path) == before


@pytest.mark.parametrize("depth", [10_000, 200_000])
def test_deeply_nested_json_is_a_clear_error(tmp_path, depth):
    path = tmp_path / "deep.json"
    path.write_text("[" * depth + "]" * depth)
    with pytest.raises(CaseBaseFileError, match="deep.json"):
        import_json(path, SPACE)
