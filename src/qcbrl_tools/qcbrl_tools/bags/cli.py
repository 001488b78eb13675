"""``qcbrl bag record | play | info | replay``: the bag commands (entry points of qcbrl.commands).

Every command prints a clear message and returns a non-zero exit status on bad input (a missing,
truncated or corrupt bag, an unknown message type, a topic filter that matches nothing).
Ctrl-C and SIGTERM end ``record`` and ``play`` cleanly: the bag being recorded is finished and
renamed into place; the player waits for its subscribers' acknowledgements.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from qcbrl_ros.bags.reader import bag_info, format_info
from qcbrl_ros.bags.typestore import UnknownTypeError
from qcbrl_ros.bags.writer import STORAGES, BagError

#: Errors reported as one line and exit status 1.
USER_ERRORS = (BagError, UnknownTypeError, FileNotFoundError, ValueError)


def _fail(prog: str, err: BaseException) -> int:
    print(f"qcbrl {prog}: error: {err}", file=sys.stderr)
    return 1


@contextmanager
def _stop_signals(stop: Callable[[], None]) -> Iterator[None]:
    """Call ``stop`` on SIGINT / SIGTERM (instead of raising) while inside the block."""
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in previous:
        signal.signal(s, lambda *_: stop())
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextmanager
def _ros() -> Iterator[object]:
    """An rclpy context without rclpy's own signal handlers (ours finish the bag first)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield context
    finally:
        context.try_shutdown()


# -- record ---------------------------------------------------------------------------------------
def record_main(argv: list[str]) -> int:
    """``qcbrl bag record --out DIR [--topics ...] [--storage mcap|sqlite3] [--duration S]``."""
    p = argparse.ArgumentParser(
        prog="qcbrl bag record", description="Record topics (default: the system's) to a bag."
    )
    p.add_argument("--out", required=True, help="bag folder to create (must not exist)")
    p.add_argument("--topics", nargs="+", help="topics to record (default: the system's topics)")
    p.add_argument("--storage", choices=sorted(STORAGES), default="mcap")
    p.add_argument("--duration", type=float, help="stop after this many seconds")
    p.add_argument("--compress", action="store_true", help="zstd-compress the storage")
    p.add_argument("--status-period", type=float, default=1.0, help="seconds between status lines")
    args = p.parse_args(argv)
    if args.duration is not None and not args.duration > 0:
        return _fail("bag record", ValueError(f"--duration must be > 0, got {args.duration}"))

    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from qcbrl_ros.bags.recorder import Recorder
    from qcbrl_ros.bags.writer import BagWriter

    stop = threading.Event()
    try:
        writer = BagWriter(args.out, args.storage, compress=args.compress)
    except USER_ERRORS as err:
        return _fail("bag record", err)
    with _ros() as context, _stop_signals(stop.set):
        node = Node("qcbrl_bag_record", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        recorder = None
        try:
            recorder = Recorder(node, writer, args.topics)
            print(f"recording {', '.join(recorder.wanted)} to {args.out}", file=sys.stderr)
            start = last = time.monotonic()
            while not stop.is_set() and recorder.error is None:
                executor.spin_once(timeout_sec=0.05)
                now = time.monotonic()
                if now - last >= args.status_period:
                    print(f"[{now - start:6.1f} s] {recorder.status_line()}", file=sys.stderr)
                    last = now
                if args.duration is not None and now - start >= args.duration:
                    break
            if recorder.error is not None:
                recorder.abort()
                return _fail("bag record", recorder.error)
            missing = sorted(set(recorder.wanted) - set(recorder.subscribed))
            path = recorder.finish()
        except BaseException as err:
            (recorder.abort() if recorder else writer.abort())
            if isinstance(err, USER_ERRORS):
                return _fail("bag record", err)
            raise
        finally:
            executor.remove_node(node)
            node.destroy_node()
            executor.shutdown(timeout_sec=1.0)
    if missing:
        print(f"no publisher appeared on: {', '.join(missing)}", file=sys.stderr)
    print(format_info(bag_info(path)))
    return 0


# -- play -----------------------------------------------------------------------------------------
def play_main(argv: list[str]) -> int:
    """``qcbrl bag play DIR [--rate R] [--loop] [--topics ...] [--clock]``."""
    p = argparse.ArgumentParser(
        prog="qcbrl bag play", description="Publish a bag's messages with the recorded timing."
    )
    p.add_argument("bag", help="bag folder (or .mcap / .db3 file)")
    p.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    p.add_argument("--loop", action="store_true", help="play again at the end, until stopped")
    p.add_argument("--topics", nargs="+", help="topics to play (names or globs; default: all)")
    p.add_argument("--clock", action="store_true", help="publish /clock from the bag time")
    p.add_argument("--clock-rate", type=float, default=100.0, help="/clock rate [Hz]")
    p.add_argument(
        "--wait", type=float, default=3.0, help="longest wait for subscribers to match [s]"
    )
    p.add_argument(
        "--require-subscribers",
        action="store_true",
        help="wait (up to --wait) until every topic has a subscriber",
    )
    p.add_argument(
        "--ack-timeout", type=float, default=10.0, help="longest wait for acknowledgements [s]"
    )
    args = p.parse_args(argv)

    from rclpy.node import Node

    from qcbrl_ros.bags.player import Player, PlayOptions

    try:
        options = PlayOptions(
            rate=args.rate,
            loop=args.loop,
            topics=args.topics,
            clock=args.clock,
            clock_rate=args.clock_rate,
            wait_s=args.wait,
            require_subscribers=args.require_subscribers,
            ack_timeout_s=args.ack_timeout,
        )
    except ValueError as err:
        return _fail("bag play", err)
    with _ros() as context:
        node = Node("qcbrl_bag_play", context=context)
        try:
            player = Player(node, args.bag, options)
        except USER_ERRORS as err:
            node.destroy_node()
            return _fail("bag play", err)
        try:
            with _stop_signals(player.stop_event.set):
                report = player.play()
        except USER_ERRORS as err:
            return _fail("bag play", err)
        finally:
            player.close()
            node.destroy_node()
    if report.unmatched:
        print(
            f"not every subscriber matched in time on: {', '.join(report.unmatched)}",
            file=sys.stderr,
        )
    counts = ", ".join(f"{t} {n}" for t, n in report.messages.items())
    print(f"published {report.total} messages ({counts}) in {report.loops} pass(es)")
    if not report.acked:
        return _fail("bag play", BagError("not every subscriber acknowledged every message"))
    return 0


# -- info -----------------------------------------------------------------------------------------
def info_main(argv: list[str]) -> int:
    """``qcbrl bag info DIR``: topics, types, counts, duration, storage, size.

    The figures are the storage files' own; where metadata.yaml disagrees, a warning says so.
    """
    p = argparse.ArgumentParser(prog="qcbrl bag info", description="Summarise a bag.")
    p.add_argument("bag", help="bag folder (or .mcap / .db3 file)")
    args = p.parse_args(argv)
    try:
        info = bag_info(args.bag)
    except USER_ERRORS as err:
        return _fail("bag info", err)
    print(format_info(info))
    for warning in info.warnings:
        print(f"qcbrl bag info: warning: {warning}", file=sys.stderr)
    return 0


# -- replay ---------------------------------------------------------------------------------------
def replay_main(argv: list[str]) -> int:
    """``qcbrl bag replay perception DIR`` / ``qcbrl bag replay reasoner DIR --case-base PATH``."""
    p = argparse.ArgumentParser(
        prog="qcbrl bag replay", description="Re-run perception or a reasoner over a bag offline."
    )
    sub = p.add_subparsers(dest="what", required=True)
    per = sub.add_parser("perception", help="perception over the bag's camera frames")
    per.add_argument("bag")
    per.add_argument(
        "--config",
        help="perception parameters (default: qcbrl_perception/data/perception.yaml)",
    )
    per.add_argument(
        "--tolerance", type=float, default=1e-4, help="largest value difference counted identical"
    )
    rea = sub.add_parser("reasoner", help="a reasoner over the bag's perception/state")
    rea.add_argument("bag")
    rea.add_argument("--case-base", required=True, help="saved SQLite case base (not modified)")
    rea.add_argument("--params", help="reasoner parameters file (default: the node's defaults)")
    rea.add_argument("--seed", type=int, help="the reasoner's seed (default: the parameters')")
    for q in (per, rea):
        q.add_argument(
            "--strict", action="store_true", help="exit 1 when a result differs from the recorded"
        )
    args = p.parse_args(argv)

    from qcbrl_tools.bags.replay import replay_perception, replay_reasoner

    try:
        if args.what == "perception":
            result = replay_perception(args.bag, args.config, args.tolerance)
            differs = result.mismatched > 0
        else:
            result = replay_reasoner(args.bag, args.case_base, args.params, args.seed)
            differs = result.disagreed > 0
    except USER_ERRORS as err:
        return _fail("bag replay", err)
    except Exception as err:  # a reasoner/perception that refuses to start (e.g. bad case base)
        return _fail("bag replay", err)
    print(result.summary())
    return 1 if (args.strict and differs) else 0
