"""The one stamp synchronizer: messages of several streams joined into frames by header stamp.

A decision frame is several messages with one ``header.stamp``: the camera image, its
``camera/pose``, the ``sim/decision_point`` (and downstream the ``perception/detections`` or the
``sim/world_state`` of that stamp). They arrive on separate topics in any order, and stamps
repeat (two frames taken in one simulation period, a decision point sent again with its frame),
so :class:`StampSync` keeps one FIFO queue per stream and stamp and joins the k-th item of a
stamp on one stream with the k-th on the others (stamp *and* order). Per stream:

- ``required``: a frame needs an item of this stream (others join it when they are waiting);
- ``replace``: a newer item of a stamp replaces the one waiting (latest wins, e.g. a decision
  point sent again) instead of queueing behind it;
- ``reuse``: an item stays after joining a frame, so a later partner of its stamp joins it again
  (the camera frame that a re-sent decision point pairs with once more);
- ``capacity``: items kept waiting; past it the oldest is evicted and counted
  (:attr:`StreamStats.evicted`); ``None``: unbounded (an offline pass over a whole bag, or a
  stream bounded by :meth:`StampSync.expire`).

No rclpy: perception_node, the bag replay, ``qcbrl system``'s run capture and the ground-truth
node use it, and it is tested with plain pytest (tests/ros/test_sync.py).

>>> sync = StampSync(["image", Stream("decision", replace=True)], capacity=8)
>>> sync.add("decision", 5, "d1"), sync.add("decision", 5, "d1 again")
([], [])
>>> (frame,) = sync.add("image", 5, "img")
>>> frame.stamp, frame["image"], frame["decision"], sync.stats("decision").replaced
(5, 'img', 'd1 again', 1)
"""

from __future__ import annotations

import time
from collections import OrderedDict, deque
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, Literal, TypeVar

T = TypeVar("T")


def stamp_ns(stamp: Any) -> int:
    """Nanoseconds of a ``builtin_interfaces/Time`` (duck-typed: ``sec``, ``nanosec``).

    >>> from types import SimpleNamespace
    >>> stamp_ns(SimpleNamespace(sec=2, nanosec=5))
    2000000005
    """
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


@dataclass(frozen=True)
class Stream:
    """How one stream joins (see the module docstring); ``capacity`` other than ``"sync"``
    overrides the sync's."""

    name: str
    required: bool = True
    replace: bool = False
    reuse: bool = False
    capacity: int | None | Literal["sync"] = "sync"


@dataclass
class StreamStats:
    """What became of a stream's items: added, joined a frame, taken, evicted, expired,
    replaced by a newer item of their stamp, and still waiting."""

    added: int = 0
    joined: int = 0
    taken: int = 0
    evicted: int = 0
    expired: int = 0
    replaced: int = 0
    waiting: int = 0


@dataclass(frozen=True)
class Entry(Generic[T]):
    """An item waiting in a stream: its stamp [ns], the item, when it arrived (the sync's
    clock) and its arrival number."""

    stamp: int
    item: T
    received: float
    seq: int


@dataclass(frozen=True)
class Frame(Generic[T]):
    """The items of one stamp joined: ``frame["image"]``; an optional stream that had nothing
    waiting is absent (``frame.get("pose")`` is ``None``)."""

    stamp: int
    items: Mapping[str, T]

    def __getitem__(self, stream: str) -> T:
        return self.items[stream]

    def get(self, stream: str) -> T | None:
        """The item of ``stream``, or ``None`` when it had none waiting."""
        return self.items.get(stream)


@dataclass
class _Queue(Generic[T]):
    spec: Stream
    capacity: int | None
    by_stamp: dict[int, deque[Entry[T]]] = field(default_factory=dict)
    order: OrderedDict[int, int] = field(default_factory=OrderedDict)  # seq -> stamp, oldest first
    stats: StreamStats = field(default_factory=StreamStats)

    def head(self, stamp: int) -> Entry[T] | None:
        q = self.by_stamp.get(stamp)
        return q[0] if q else None

    def push(self, entry: Entry[T]) -> None:
        if self.spec.replace and self.head(entry.stamp) is not None:
            self.stats.replaced += 1
            self.pop(entry.stamp)
        self.by_stamp.setdefault(entry.stamp, deque()).append(entry)
        self.order[entry.seq] = entry.stamp
        self.stats.added += 1
        while self.capacity is not None and len(self.order) > self.capacity:
            seq, stamp = next(iter(self.order.items()))
            oldest = self.by_stamp[stamp]
            assert oldest[0].seq == seq  # within a stamp, arrival order is queue order
            self._drop(oldest.popleft())
            self.stats.evicted += 1
        self.stats.waiting = len(self.order)

    def pop(self, stamp: int) -> Entry[T]:
        """Remove and return the head of ``stamp`` (which exists)."""
        entry = self.by_stamp[stamp].popleft()
        self._drop(entry)
        return entry

    def _drop(self, entry: Entry[T]) -> None:
        del self.order[entry.seq]
        if not self.by_stamp.get(entry.stamp):
            self.by_stamp.pop(entry.stamp, None)
        self.stats.waiting = len(self.order)


class StampSync(Generic[T]):
    """Joins the streams' items into :class:`Frame` s by stamp and order (module docstring).

    Args:
        streams: the streams, by name (required, FIFO, not reused) or as :class:`Stream`.
        capacity: items kept waiting per stream (``None``: unbounded) unless a stream says.
        clock: the arrival clock of :meth:`expire` (monotonic seconds by default).

    Raises:
        ValueError: no stream, a repeated name, no required stream, or every required stream
            reused (a frame would never use anything up).
    """

    def __init__(
        self,
        streams: Iterable[str | Stream],
        capacity: int | None = 32,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        specs = [s if isinstance(s, Stream) else Stream(s) for s in streams]
        names = [s.name for s in specs]
        if not specs or len(set(names)) != len(names):
            raise ValueError(f"stamp sync: streams must be distinct and at least one: {names}")
        required = [s for s in specs if s.required]
        if not required or all(s.reuse for s in required):
            raise ValueError("stamp sync: needs a required stream whose items are used up")
        self._queues: dict[str, _Queue[T]] = {}
        for s in specs:
            cap = capacity if s.capacity == "sync" else s.capacity
            if cap is not None and (not isinstance(cap, int) or cap < 1):
                raise ValueError(f"stamp sync: capacity of {s.name} must be >= 1 or None: {cap}")
            self._queues[s.name] = _Queue(s, cap)
        self._clock = clock
        self._seq = 0

    def _queue(self, stream: str) -> _Queue[T]:
        try:
            return self._queues[stream]
        except KeyError:
            raise KeyError(
                f"stamp sync: no stream {stream!r} (have {list(self._queues)})"
            ) from None

    def add(self, stream: str, stamp: int, item: T) -> list[Frame[T]]:
        """Queue ``item`` of ``stream`` at ``stamp`` [ns]; returns the frames it completes."""
        queue = self._queue(stream)
        self._seq += 1
        queue.push(Entry(int(stamp), item, self._clock(), self._seq))
        frames: list[Frame[T]] = []
        while (frame := self._join(int(stamp))) is not None:
            frames.append(frame)
        return frames

    def _join(self, stamp: int) -> Frame[T] | None:
        queues = self._queues.values()
        if any(q.spec.required and q.head(stamp) is None for q in queues):
            return None
        items: dict[str, T] = {}
        for q in queues:
            head = q.head(stamp)
            if head is None:
                continue
            items[q.spec.name] = head.item
            q.stats.joined += 1
            if not q.spec.reuse:
                q.pop(stamp)
        return Frame(stamp, items)

    def take(self, stream: str, stamp: int) -> T | None:
        """The oldest item of ``stream`` at ``stamp`` (removed unless the stream is reused)."""
        queue = self._queue(stream)
        head = queue.head(int(stamp))
        if head is None:
            return None
        queue.stats.taken += 1
        if not queue.spec.reuse:
            queue.pop(int(stamp))
        return head.item

    def peek(self, stream: str, stamp: int) -> T | None:
        """The oldest item of ``stream`` at ``stamp``, left in place."""
        head = self._queue(stream).head(int(stamp))
        return None if head is None else head.item

    def expire(self, stream: str, max_age: float) -> list[Entry[T]]:
        """Remove and return ``stream``'s items waiting longer than ``max_age`` (the clock's
        seconds): partners that never came."""
        queue = self._queue(stream)
        cutoff = self._clock() - max_age
        late = sorted(
            (e for q in queue.by_stamp.values() for e in q if e.received < cutoff),
            key=lambda e: e.seq,
        )
        for e in late:
            q = queue.by_stamp[e.stamp]
            q.remove(e)
            queue._drop(e)
            queue.stats.expired += 1
        return late

    def waiting(self, stream: str) -> int:
        """Items of ``stream`` waiting (for a partner, or to be joined again when reused)."""
        return len(self._queue(stream).order)

    def stats(self, stream: str) -> StreamStats:
        """The counts of ``stream`` (a live object: it changes as items come)."""
        return self._queue(stream).stats
