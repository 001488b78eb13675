"""Read rosbag2 bags (MCAP or sqlite3; a bag folder or a single storage file) (no rclpy).

Every failure of the underlying reader (a missing folder, no ``metadata.yaml``, a truncated or
corrupt storage file, a message that does not deserialise) becomes a :class:`BagError` naming the
bag and what was wrong; a topic filter that matches nothing is an error too.

``metadata.yaml`` is a summary written next to the storage files; an edited or stale one is
caught by :meth:`BagReader.info`, which compares it with the storage files' own content (their
message counts and times, the storage files in the folder, the copy of the metadata that rosbag2
embeds in each file) and reports every disagreement in :attr:`BagInfo.warnings`, showing the
files' own figures.
"""

from __future__ import annotations

import datetime as dt
import fnmatch
import sqlite3
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import yaml
from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import Reader
from rosbags.typesys.store import Typestore

from qcbrl_ros.bags.typestore import (
    UnknownTypeError,
    legacy_typestore,
    qcbrl_typestore,
    require_type,
    store_for,
)
from qcbrl_ros.bags.writer import BagError

STORAGE_SUFFIXES = {".mcap": "mcap", ".db3": "sqlite3"}


@dataclass(frozen=True)
class TopicSummary:
    """One topic of a bag."""

    name: str
    msgtype: str
    count: int
    type_hash: str
    qos: tuple[Qos, ...] = ()


@dataclass(frozen=True)
class BagInfo:
    """What ``qcbrl bag info`` prints."""

    path: Path
    storage: str
    files: tuple[str, ...]
    size_bytes: int
    start_ns: int
    end_ns: int
    message_count: int
    topics: tuple[TopicSummary, ...]
    #: Where metadata.yaml disagrees with the storage files (the figures above are the files').
    warnings: tuple[str, ...] = ()

    @property
    def duration_ns(self) -> int:
        """Time from the first to the last message [ns] (0 for an empty bag)."""
        return max(0, self.end_ns - self.start_ns) if self.message_count else 0


@dataclass(frozen=True)
class RecordedMessage:
    """One message as stored: topic, type, receive time [ns], CDR bytes and the type hash it was
    recorded with (empty if the bag does not say)."""

    topic: str
    msgtype: str
    timestamp_ns: int
    data: bytes
    type_hash: str = ""


def normalise_topic(name: str) -> str:
    """A topic name as recorded: absolute (``camera/image_raw`` -> ``/camera/image_raw``)."""
    return name if name.startswith("/") else "/" + name


def select_topics(available: Iterable[str], patterns: Sequence[str] | None) -> list[str]:
    """The topics matching any of ``patterns`` (names or ``fnmatch`` globs; all when None).

    Raises:
        BagError: a pattern matches no topic.

    >>> select_topics(["/a/b", "/c"], ["a/*"])
    ['/a/b']
    """
    topics = sorted(available)
    if not patterns:
        return topics
    chosen: set[str] = set()
    for pattern in patterns:
        hits = [t for t in topics if fnmatch.fnmatchcase(t, normalise_topic(pattern))]
        if not hits:
            raise BagError(
                f"topic filter {pattern!r} matches no topic; the bag has: {', '.join(topics)}"
            )
        chosen.update(hits)
    return [t for t in topics if t in chosen]


class BagReader:
    """An open bag; use as a context manager.

    Args:
        path: a bag folder (with ``metadata.yaml``) or a single ``.mcap`` / ``.db3`` file.

    Raises:
        BagError: the bag is missing, unreadable, truncated or corrupt.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f"no bag at {self.path}")
        if self.path.is_dir() and not (self.path / "metadata.yaml").is_file():
            raise BagError(f"{self.path} is not a rosbag2 bag: it has no metadata.yaml")
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except Exception as err:  # rosbags raises many kinds for a damaged file
            raise BagError(f"cannot read bag {self.path}: {_reason(err)}") from err
        self.connections: dict[str, Connection] = {}
        for conn in self._reader.connections:
            if conn.topic in self.connections:
                raise BagError(f"bag {self.path}: topic {conn.topic} is recorded with two types")
            self.connections[conn.topic] = conn

    @property
    def topics(self) -> list[str]:
        """The bag's topic names, sorted."""
        return sorted(self.connections)

    @property
    def start_ns(self) -> int:
        """Receive time of the first message [ns]."""
        return int(self._reader.start_time) if self._reader.message_count else 0

    @property
    def end_ns(self) -> int:
        """Receive time of the last message [ns] (rosbags reports the time just after it)."""
        return int(self._reader.end_time) - 1 if self._reader.message_count else 0

    def info(self) -> BagInfo:
        """The bag's summary (topics, types, counts, times, storage, size).

        Raises:
            BagError: metadata.yaml holds values of the wrong type (e.g. a non-integer count).
        """
        try:
            return self._info()
        except (TypeError, ValueError, AttributeError) as err:
            raise BagError(f"{self.path}: metadata.yaml is malformed: {err}") from err

    def _info(self) -> BagInfo:
        files = _storage_files(self.path)
        storage = {STORAGE_SUFFIXES.get(f.suffix, f.suffix) for f in files}
        counts = {c.topic: int(c.msgcount) for c in self.connections.values()}
        types = {c.topic: c for c in self.connections.values()}
        message_count = int(self._reader.message_count)
        start_ns, end_ns = self.start_ns, self.end_ns
        warnings: list[str] = []
        storages = getattr(self._reader.storage, "storages", None)
        if storages is not None:  # a bag folder: metadata.yaml against the storage files
            own = _StorageContent.of(storages)
            warnings = own.disagreements(self.path, counts, message_count, start_ns, end_ns)
            warnings += _unlisted_files(self.path, files, [Path(st.path) for st in storages])
            warnings += [w for st in storages for w in _embedded_names(Path(st.path))]
            for topic, conn in own.connections.items():
                types.setdefault(topic, conn)
            counts = {t: own.counts.get(t, 0) for t in types}
            message_count, start_ns, end_ns = own.message_count, own.start_ns, own.end_ns
        topics = tuple(
            TopicSummary(
                name=c.topic,
                msgtype=c.msgtype,
                count=counts[c.topic],
                type_hash=c.digest,
                qos=tuple(getattr(c.ext, "offered_qos_profiles", ()) or ()),
            )
            for c in sorted(types.values(), key=lambda c: c.topic)
        )
        return BagInfo(
            path=self.path,
            storage=",".join(sorted(storage)) or "unknown",
            files=tuple(f.name for f in files),
            size_bytes=sum(f.stat().st_size for f in files),
            start_ns=start_ns,
            end_ns=end_ns,
            message_count=message_count,
            topics=topics,
            warnings=tuple(warnings),
        )

    def check_types(self, topics: Iterable[str], store: Typestore | None = None) -> None:
        """Check that every topic's type is known and was recorded with our definition.

        Raises:
            UnknownTypeError: a topic's type is not in the type store.
            BagError: a type's recorded RIHS01 hash differs from the current definition's.
        """
        store = store or qcbrl_typestore()
        for topic in topics:
            conn = self.connections[topic]
            try:
                require_type(conn.msgtype, store)
            except UnknownTypeError as err:
                raise UnknownTypeError(
                    f"bag {self.path}, topic {topic}: {err} (leave the topic out with --topics)"
                ) from None
            digest = conn.digest or ""
            if (
                digest.startswith("RIHS01_")
                and digest != store.hash_rihs01(conn.msgtype)
                and legacy_typestore(conn.msgtype, digest) is None
            ):
                raise BagError(
                    f"bag {self.path}, topic {topic}: recorded with another definition of "
                    f"{conn.msgtype} (type hash {digest} differs from "
                    f"{store.hash_rihs01(conn.msgtype)})"
                )

    def messages(self, topics: Sequence[str] | None = None) -> Iterator[RecordedMessage]:
        """The messages of ``topics`` (all when None) in receive-time order.

        Raises:
            BagError: the storage is damaged part way.
        """
        chosen = [self.connections[t] for t in (topics if topics is not None else self.topics)]
        if not chosen:
            return
        try:
            for conn, timestamp, data in self._reader.messages(connections=chosen):
                yield RecordedMessage(
                    conn.topic, conn.msgtype, int(timestamp), bytes(data), conn.digest or ""
                )
        except BagError:
            raise
        except Exception as err:
            raise BagError(f"bag {self.path} is damaged: {_reason(err)}") from err

    def close(self) -> None:
        """Close the storage (a reader of a damaged bag may fail to close: the bag was only read).

        Raises:
            BagError: closing failed (e.g. metadata.yaml lists its files wrongly).
        """
        if self._reader.is_open:
            try:
                self._reader.close()
            except Exception as err:  # rosbags' close trusts the parsed metadata's types
                raise BagError(f"bag {self.path}: cannot close cleanly: {_reason(err)}") from err

    def __enter__(self) -> BagReader:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def deserialize(message: RecordedMessage, store: Typestore | None = None) -> Any:
    """The message object (``rosbags`` dataclass) of a recorded message.

    Raises:
        BagError: the bytes do not deserialise as the recorded type.
    """
    store = store or store_for(message.msgtype, message.type_hash)
    try:
        return store.deserialize_cdr(message.data, message.msgtype)
    except Exception as err:
        raise BagError(
            f"message on {message.topic} at {message.timestamp_ns} ns is not a valid "
            f"{message.msgtype}: {_reason(err)}"
        ) from err


def bag_info(path: str | Path) -> BagInfo:
    """Read a bag's summary (see :meth:`BagReader.info`)."""
    with BagReader(path) as reader:
        return reader.info()


def format_info(info: BagInfo) -> str:
    """The summary in the layout of ``ros2 bag info``."""
    width = max([len(t.name) for t in info.topics] + [5])
    type_width = max([len(t.msgtype) for t in info.topics] + [4])
    lines = [
        f"Files:             {', '.join(info.files)}",
        f"Bag size:          {_size(info.size_bytes)}",
        f"Storage id:        {info.storage}",
        f"Duration:          {info.duration_ns / 1e9:.3f}s",
        f"Start:             {_stamp(info.start_ns)}",
        f"End:               {_stamp(info.end_ns)}",
        f"Messages:          {info.message_count}",
        f"Topic information: {'' if info.topics else '(none)'}",
    ]
    for t in info.topics:
        lines.append(
            f"  Topic: {t.name:<{width}} | Type: {t.msgtype:<{type_width}} | "
            f"Count: {t.count:>6} | Serialization Format: cdr"
        )
    return "\n".join(lines)


@dataclass(frozen=True)
class _StorageContent:
    """What the storage files of a bag folder themselves hold (their own indexes)."""

    counts: dict[str, int]
    connections: dict[str, Connection]
    message_count: int
    start_ns: int
    end_ns: int

    @classmethod
    def of(cls, storages: Sequence[Any]) -> _StorageContent:
        counts: dict[str, int] = {}
        connections: dict[str, Connection] = {}
        for st in storages:
            for conn in st.connections:
                counts[conn.topic] = counts.get(conn.topic, 0) + int(conn.msgcount)
                connections.setdefault(conn.topic, conn)
        filled = [st.metadata for st in storages if st.metadata.message_count]
        return cls(
            counts=counts,
            connections=connections,
            message_count=sum(int(m.message_count) for m in filled),
            start_ns=min((int(m.start_time) for m in filled), default=0),
            end_ns=max((int(m.end_time) - 1 for m in filled), default=0),
        )

    def disagreements(
        self, bag: Path, counts: dict[str, int], message_count: int, start_ns: int, end_ns: int
    ) -> list[str]:
        """One line per figure of metadata.yaml that the storage files contradict."""
        where = f"{bag / 'metadata.yaml'} disagrees with the storage file(s)"
        out = []
        if message_count != self.message_count:
            out.append(
                f"{where}: {message_count} messages in metadata.yaml, "
                f"{self.message_count} in the files"
            )
        for topic in sorted(set(counts) | set(self.counts)):
            if topic not in counts:
                out.append(
                    f"{where}: topic {topic} ({self.counts[topic]} messages) is not in "
                    "metadata.yaml, so no rosbag2 reader returns its messages"
                )
            elif counts[topic] != self.counts.get(topic, 0):
                out.append(
                    f"{where}: topic {topic} has {counts[topic]} messages in metadata.yaml, "
                    f"{self.counts.get(topic, 0)} in the files"
                )
        if self.message_count and (start_ns, end_ns) != (self.start_ns, self.end_ns):
            out.append(
                f"{where}: messages from {start_ns} to {end_ns} ns in metadata.yaml, from "
                f"{self.start_ns} to {self.end_ns} ns in the files"
            )
        return out


def _unlisted_files(bag: Path, present: Sequence[Path], listed: Sequence[Path]) -> list[str]:
    """Storage files in the folder that metadata.yaml does not list (no reader opens them)."""
    names = {p.name for p in listed}
    return [
        f"{bag}: storage file {p.name} is not listed in metadata.yaml: its messages are not read"
        for p in present
        if p.name not in names
    ]


def embedded_metadata(file: Path) -> dict[str, Any] | None:
    """The copy of metadata.yaml that rosbag2 writes into an MCAP or sqlite3 storage file.

    None when the file holds none (or it cannot be read: a damaged file is reported elsewhere).
    """
    try:
        if file.suffix == ".mcap":
            from mcap.reader import make_reader

            with file.open("rb") as stream:
                text = next(
                    (
                        m.metadata.get("serialized_metadata")
                        for m in make_reader(stream).iter_metadata()
                        if m.name == "rosbag2"
                    ),
                    None,
                )
        else:
            db = sqlite3.connect(f"file:{file.resolve()}?mode=ro&immutable=1", uri=True)
            try:
                row = db.execute("SELECT metadata FROM metadata ORDER BY rowid DESC").fetchone()
            finally:
                db.close()
            text = row[0] if row else None
        data = yaml.safe_load(text) if text else None
    except Exception:  # a damaged file: the reader reports it
        return None
    if isinstance(data, dict) and isinstance(data.get("rosbag2_bagfile_information"), dict):
        data = data["rosbag2_bagfile_information"]
    return data if isinstance(data, dict) else None


def _embedded_names(file: Path) -> list[str]:
    """A warning when a storage file's embedded metadata names other files (it was renamed)."""
    meta = embedded_metadata(file)
    if meta is None:
        return []
    named = [str(p) for p in meta.get("relative_file_paths") or () if isinstance(p, str)]
    named += [
        str(f["path"]) for f in meta.get("files") or () if isinstance(f, dict) and "path" in f
    ]
    others = sorted({n for n in named if Path(n).name not in (file.name, file.stem)})
    if not others:
        return []
    return [
        f"{file}: the metadata embedded in the file names {', '.join(others)}, not {file.name} "
        "(renamed after recording?)"
    ]


def _storage_files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    return sorted(p for p in path.iterdir() if p.suffix in STORAGE_SUFFIXES)


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return f"{n} B"


def _stamp(ns: int) -> str:
    when = dt.datetime.fromtimestamp(ns / 1e9, tz=dt.UTC)
    return f"{when:%b %d %Y %H:%M:%S}.{ns % 10**9 // 10**6:03d} UTC ({ns / 1e9:.9f})"


def _reason(err: BaseException) -> str:
    text = str(err) or type(err).__name__
    return text if len(text) < 300 else text[:300] + "..."
