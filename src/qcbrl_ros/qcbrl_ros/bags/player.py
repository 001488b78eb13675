"""Play a bag: publish the recorded CDR bytes with the recorded timing, losslessly.

Publishers offer the recorded QoS with KEEP_ALL history (latched topics keep their depth);
before the first message the player waits until every subscriber the graph shows has matched,
and before it returns it waits until every subscriber has acknowledged every message
(``Publisher.wait_for_all_acked``). With ``clock`` it publishes ``/clock`` from the bag time
(like ``ros2 bag play --clock``) and leaves the recorded ``/clock`` out. Latched topics keep their
recorded depth (late joiners get the latest only), so after each of their messages the player
waits briefly for the acknowledgements, lest the next one overwrite it unread.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile

from qcbrl_ros import names
from qcbrl_ros.bags.reader import BagReader, select_topics
from qcbrl_ros.bags.recorder import message_class
from qcbrl_ros.bags.topics import playback_qos, role_of
from qcbrl_ros.bags.writer import BagError

CLOCK_TOPIC = names.CLOCK
#: Least time for a new node to discover the subscribers already running [s].
SETTLE_S = 0.5
#: Longest wait for the acknowledgement of a latched (keep-last) message before the next [s].
LATCHED_ACK_S = 1.0


@dataclass(frozen=True)
class PlayOptions:
    """How to play a bag.

    Attributes:
        rate: playback speed factor (2 = twice as fast).
        loop: start again at the end, until stopped.
        topics: topic filter (names or globs; None: all).
        clock: publish /clock from the bag time at ``clock_rate`` Hz.
        wait_s: longest wait for subscribers to match before the first message [s].
        require_subscribers: also wait (up to ``wait_s``) until every topic has a subscriber.
        ack_timeout_s: longest wait for the subscribers' acknowledgements at the end [s].
    """

    rate: float = 1.0
    loop: bool = False
    topics: Sequence[str] | None = None
    clock: bool = False
    clock_rate: float = 100.0
    wait_s: float = 1.0
    require_subscribers: bool = False
    ack_timeout_s: float = 10.0

    def __post_init__(self) -> None:
        if not self.rate > 0:
            raise ValueError(f"rate must be > 0, got {self.rate}")
        if not self.clock_rate > 0:
            raise ValueError(f"clock rate must be > 0, got {self.clock_rate}")


@dataclass
class PlayReport:
    """What was published."""

    messages: dict[str, int] = field(default_factory=dict)
    loops: int = 0
    acked: bool = True
    unmatched: list[str] = field(default_factory=list)

    @property
    def total(self) -> int:
        """Messages published on all topics."""
        return sum(self.messages.values())


class Player:
    """Publishes a bag's messages on ``node`` (no executor needed: it only publishes).

    Raises:
        BagError: the bag is missing or damaged, or the topic filter matches nothing.
        UnknownTypeError: a selected topic's type is unknown or has no Python class.
    """

    def __init__(self, node: Node, bag: str | Path, options: PlayOptions | None = None) -> None:
        self.node = node
        self.options = options or PlayOptions()
        self.reader = BagReader(bag)
        try:
            topics = select_topics(self.reader.topics, self.options.topics)
            if self.options.clock and CLOCK_TOPIC in topics:
                topics.remove(CLOCK_TOPIC)
                node.get_logger().info("--clock: publishing /clock from bag time, not the recorded")
            if not topics:
                raise BagError(f"nothing to play in {self.reader.path}")
            self.reader.check_types(topics)
            self.topics = topics
            self._publishers = {}
            self._latched: set[str] = set()
            for topic in topics:
                conn = self.reader.connections[topic]
                qos = playback_qos(
                    getattr(conn.ext, "offered_qos_profiles", ()) or (), role_of(topic)
                )
                self._publishers[topic] = node.create_publisher(
                    message_class(conn.msgtype), topic, qos
                )
                if qos.history == HistoryPolicy.KEEP_LAST:
                    self._latched.add(topic)
            self._clock_pub = None
            if self.options.clock:
                clock_cls = message_class("rosgraph_msgs/msg/Clock")
                self._clock_msg = clock_cls()
                self._clock_pub = node.create_publisher(
                    clock_cls, CLOCK_TOPIC, QoSProfile(depth=10)
                )
        except BaseException:
            self.reader.close()
            raise
        self.stop_event = threading.Event()

    def wait_for_subscribers(self) -> list[str]:
        """Wait until each publisher matches the subscribers the graph shows for its topic.

        The graph of a new node fills in over a few hundred milliseconds, so the player waits
        at least :data:`SETTLE_S` (or ``wait_s`` if shorter) unless ``require_subscribers`` is
        set and every topic has matched one.

        Returns:
            The topics still unmatched after ``wait_s`` (empty when all matched).
        """
        start = time.monotonic()
        settle = 0.0 if self.options.require_subscribers else min(SETTLE_S, self.options.wait_s)
        while True:
            unmatched = []
            for topic, pub in self._publishers.items():
                need = self.node.count_subscribers(topic)
                if self.options.require_subscribers:
                    need = max(need, 1)
                if pub.get_subscription_count() < need:
                    unmatched.append(topic)
            elapsed = time.monotonic() - start
            if self.stop_event.is_set() or elapsed >= self.options.wait_s:
                return unmatched
            if not unmatched and elapsed >= settle:
                return []
            time.sleep(0.02)

    def _publish_clock(self, bag_ns: int) -> None:
        if self._clock_pub is None:
            return
        self._clock_msg.clock.sec = bag_ns // 10**9
        self._clock_msg.clock.nanosec = bag_ns % 10**9
        self._clock_pub.publish(self._clock_msg)

    def _sleep_until(self, due: float, bag_at: Callable[[float], int]) -> None:
        period = 1.0 / self.options.clock_rate
        while not self.stop_event.is_set():
            now = time.monotonic()
            if now >= due:
                return
            if self._clock_pub is not None:
                self._publish_clock(bag_at(now))
                time.sleep(min(period, due - now))
            else:
                time.sleep(min(0.1, due - now))

    def play(self) -> PlayReport:
        """Publish the bag (once, or until stopped with ``loop``); wait for acknowledgements."""
        opts = self.options
        report = PlayReport(messages={t: 0 for t in self.topics})
        report.unmatched = self.wait_for_subscribers()
        start = self.reader.start_ns
        try:
            while not self.stop_event.is_set():
                t0 = time.monotonic()

                def bag_at(now: float, t0: float = t0) -> int:
                    return start + int((now - t0) * opts.rate * 1e9)

                for msg in self.reader.messages(self.topics):
                    due = t0 + (msg.timestamp_ns - start) / 1e9 / opts.rate
                    self._sleep_until(due, bag_at)
                    if self.stop_event.is_set():
                        break
                    self._publish_clock(max(msg.timestamp_ns, bag_at(time.monotonic())))
                    pub = self._publishers[msg.topic]
                    pub.publish(msg.data)
                    if msg.topic in self._latched:
                        # keep-last history: let the subscribers take it before the next one
                        pub.wait_for_all_acked(Duration(seconds=LATCHED_ACK_S))
                    report.messages[msg.topic] += 1
                report.loops += 1
                if not opts.loop:
                    break
        finally:
            report.acked = self.wait_for_acks()
        return report

    def wait_for_acks(self) -> bool:
        """Wait until every subscriber acknowledged every message (reliable topics)."""
        timeout = Duration(nanoseconds=int(self.options.ack_timeout_s * 1e9))
        pubs = list(self._publishers.values())
        if self._clock_pub is not None:
            pubs.append(self._clock_pub)
        return all([pub.wait_for_all_acked(timeout) for pub in pubs])

    def close(self) -> None:
        """Destroy the publishers and close the bag."""
        for pub in self._publishers.values():
            self.node.destroy_publisher(pub)
        if self._clock_pub is not None:
            self.node.destroy_publisher(self._clock_pub)
        self.reader.close()
