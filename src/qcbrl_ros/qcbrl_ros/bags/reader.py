"""Read rosbag2 bags (MCAP or sqlite3; a bag folder or a single storage file) (no rclpy).

Every failure of the underlying reader (a missing folder, no ``metadata.yaml``, a truncated or
corrupt storage file, a message that does not deserialise) becomes a :class:`BagError` naming the
bag and what was wrong; a topic filter that matches nothing is an error too.
"""

from __future__ import annotations

import datetime as dt
import fnmatch
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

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
        topics = tuple(
            TopicSummary(
                name=c.topic,
                msgtype=c.msgtype,
                count=int(c.msgcount),
                type_hash=c.digest,
                qos=tuple(getattr(c.ext, "offered_qos_profiles", ()) or ()),
            )
            for c in sorted(self.connections.values(), key=lambda c: c.topic)
        )
        return BagInfo(
            path=self.path,
            storage=",".join(sorted(storage)) or "unknown",
            files=tuple(f.name for f in files),
            size_bytes=sum(f.stat().st_size for f in files),
            start_ns=self.start_ns,
            end_ns=self.end_ns,
            message_count=int(self._reader.message_count),
            topics=topics,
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
