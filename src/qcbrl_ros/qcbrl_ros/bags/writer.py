"""Write rosbag2 bags (MCAP or sqlite3) of raw CDR messages, all or nothing (no rclpy).

:class:`BagWriter` writes into a hidden folder next to the target (``.NAME.partial-PID/NAME``) and
renames it to the target only when :meth:`BagWriter.close` finishes; :meth:`BagWriter.abort` (or
an exception inside ``with``) removes it, so no half-written bag is ever left under the target's
name. The message bytes are stored as given: no re-serialisation.
"""

from __future__ import annotations

import os
import queue
import shutil
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer, WriterError
from rosbags.typesys.store import Typestore

from qcbrl_ros.bags.typestore import qcbrl_typestore, require_type, store_for

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


class BagError(RuntimeError):
    """A bag that cannot be written or read (the message names the bag and what was wrong)."""


@dataclass
class TopicCounter:
    """Messages and bytes written on one topic."""

    topic: str
    msgtype: str
    messages: int = 0
    bytes: int = 0


class BagWriter:
    """A rosbag2 bag being written; use as a context manager or call :meth:`close`.

    All storage work happens on one writer thread fed by a queue (the sqlite3 storage may only
    be used from the thread that opened it, and a subscription callback never waits for the
    disk); :meth:`add_topic` and :meth:`write` only check and enqueue.

    Args:
        out: the bag folder to create (must not exist).
        storage: ``"mcap"`` (default) or ``"sqlite3"``.
        typestore: the type store giving definitions and type hashes (default: Jazzy + qcbrl).
        compress: zstd-compress the storage's chunks (MCAP) or rows (sqlite3); readers
            decompress transparently (``ros2 bag``, ``mcap``, rosbags).

    Raises:
        BagError: ``out`` exists, its parent folder is missing, or the storage is unknown.
    """

    def __init__(
        self,
        out: str | Path,
        storage: str = "mcap",
        typestore: Typestore | None = None,
        compress: bool = False,
    ) -> None:
        self.out = Path(out)
        if storage not in STORAGES:
            raise BagError(f"unknown storage {storage!r}: expected one of {sorted(STORAGES)}")
        if self.out.exists():
            raise BagError(f"{self.out} exists already: choose a new bag folder")
        if not self.out.parent.is_dir():
            raise BagError(f"cannot write {self.out}: folder {self.out.parent} does not exist")
        self.storage = storage
        self.compress = compress
        self.typestore = typestore or qcbrl_typestore()
        self._partial = self.out.parent / f".{self.out.name}.partial-{os.getpid()}"
        if self._partial.exists():
            shutil.rmtree(self._partial)
        self._partial.mkdir()
        self._lock = threading.Lock()
        self._types: dict[str, str] = {}
        self.counters: dict[str, TopicCounter] = {}
        self._done = False
        self._error: BaseException | None = None
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        opened = threading.Event()
        self._thread = threading.Thread(
            target=self._run, args=(opened,), name=f"bag-writer-{self.out.name}", daemon=True
        )
        self._thread.start()
        opened.wait()
        if self._error is not None:
            self._thread.join()
            self._remove_partial()
            raise BagError(f"cannot create bag {self.out}: {self._error}")

    @property
    def partial_path(self) -> Path:
        """Where the bag is written until :meth:`close` renames it."""
        return self._partial / self.out.name

    # -- the writer thread ---------------------------------------------------------------------
    def _run(self, opened: threading.Event) -> None:
        try:
            writer = Writer(
                self.partial_path,
                version=Writer.VERSION_LATEST,
                storage_plugin=STORAGES[self.storage],
            )
            if self.compress:
                writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            writer.open()
        except (WriterError, OSError) as err:
            self._error = err
            opened.set()
            return
        opened.set()
        connections: dict[str, Connection] = {}
        while True:
            item = self._queue.get()
            kind = item[0]
            if kind == "close" or kind == "abort":
                break
            if self._error is not None:
                continue  # drain after a failure; close() reports it
            try:
                if kind == "add":
                    _, topic, msgtype, qos, store = item
                    connections[topic] = writer.add_connection(
                        topic, msgtype, typestore=store, offered_qos_profiles=qos
                    )
                else:
                    _, topic, timestamp, data = item
                    writer.write(connections[topic], timestamp, data)
            except Exception as err:  # disk full, storage error: the bag is lost
                self._error = err
        try:
            if kind == "close" and self._error is None:
                writer.close()
            else:
                writer.abort()
        except Exception as err:
            self._error = self._error or err

    # -- the public side -----------------------------------------------------------------------
    def add_topic(
        self, topic: str, msgtype: str, qos: Sequence[Qos] = (), type_hash: str = ""
    ) -> None:
        """Declare a topic (once) with its type and the QoS profiles its publishers offered.

        ``type_hash``: the RIHS01 hash the messages were serialised with, when they are copied
        from another bag: an earlier definition of ours (``LEGACY_DEFINITIONS``) is then
        declared, so the copied bytes still read (default: the current definition).

        Raises:
            UnknownTypeError: ``msgtype`` is not in the type store.
            BagError: the topic was declared already with another type, or the bag is closed.
        """
        with self._lock:
            self._check_open()
            have = self._types.get(topic)
            if have is not None:
                if have != msgtype:
                    raise BagError(f"topic {topic} has type {have}, cannot also record {msgtype}")
                return
            require_type(msgtype, self.typestore)
            store = self.typestore
            if type_hash and self.typestore is qcbrl_typestore():
                store = store_for(msgtype, type_hash)
            self._types[topic] = msgtype
            self.counters[topic] = TopicCounter(topic, msgtype)
            self._queue.put(("add", topic, msgtype, list(qos), store))

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Append one CDR-serialised message received at ``timestamp_ns``.

        Raises:
            BagError: the topic was not declared, the bag is closed or writing failed.
        """
        with self._lock:
            self._check_open()
            counter = self.counters.get(topic)
            if counter is None:
                raise BagError(f"topic {topic} was not added to bag {self.out}")
            self._queue.put(("write", topic, int(timestamp_ns), data))
            counter.messages += 1
            counter.bytes += len(data)

    def _check_open(self) -> None:
        if self._done:
            raise BagError(f"bag {self.out} is closed")
        if self._error is not None:
            raise BagError(f"writing bag {self.out} failed: {self._error}")

    def _finish(self, kind: str) -> None:
        with self._lock:
            if self._done:
                return
            self._done = True
        self._queue.put((kind,))
        self._thread.join()

    def close(self) -> Path:
        """Write what is queued, finish the bag (index, metadata.yaml), move it into place.

        Returns:
            The bag folder.

        Raises:
            BagError: writing failed (nothing is left on disk then).
        """
        if self._done and self.out.exists():
            return self.out
        self._finish("close")
        if self._error is not None:
            self._remove_partial()
            raise BagError(f"could not write bag {self.out}: {self._error}")
        if self.out.exists():
            self._remove_partial()
            raise BagError(f"{self.out} appeared while recording: bag discarded")
        self.partial_path.rename(self.out)
        self._partial.rmdir()
        return self.out

    def abort(self) -> None:
        """Drop the bag: nothing is left on disk."""
        try:
            self._finish("abort")
        finally:
            self._remove_partial()

    def _remove_partial(self) -> None:
        shutil.rmtree(self._partial, ignore_errors=True)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
