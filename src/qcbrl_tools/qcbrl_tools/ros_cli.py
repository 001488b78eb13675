"""``qcbrl topic | node | param``: the everyday ROS 2 graph tools over rclpy.

For machines without the ROS 2 CLI (ros2cli is not on PyPI). Each command matches the output
of its ``ros2`` counterpart closely, so that a ROS user's habits carry over:

- ``qcbrl topic list [-t]``: one topic per line (``/name [pkg/msg/Type]`` with ``-t``);
- ``qcbrl topic echo TOPIC [--once | --count N]``: each message as YAML fields, then ``---``
  (``ros2 topic echo``'s format, arrays cut at 128 items like its ``--truncate-length``);
- ``qcbrl topic hz TOPIC``: every second ``average rate: X`` and
  ``\\tmin: ...s max: ...s std dev: ...s window: N`` (``ros2 topic hz``'s statistics);
- ``qcbrl node list``: the full node names, one per line;
- ``qcbrl param get NODE NAME`` (``Double value is: 0.5``) and ``qcbrl param set NODE NAME VALUE``
  (``Set parameter successful``) over the node's parameter services.

They join the graph of ``ROS_DOMAIN_ID`` (or ``--domain-id``), like ``ros2``. An unknown topic,
node or parameter, or a value the node refuses, is one line on stderr and exit status 2; a
``--timeout`` that passes without a message is exit status 1.
"""

from __future__ import annotations

import argparse
import array
import importlib
import math
import os
import sys
import time
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import yaml

#: ``ros2 topic echo``'s default ``--truncate-length``: longer arrays end with ``'...'``.
TRUNCATE_LENGTH = 128
#: How long a command waits for the graph to show a topic or node before calling it unknown [s].
DISCOVERY_WAIT_S = 5.0
#: ``ros2 topic hz``'s default window (number of intervals kept).
HZ_WINDOW = 10000


class UserError(Exception):
    """Bad input (an unknown topic, node or parameter; a refused value): exit status 2."""


class NoMessageError(Exception):
    """``--timeout`` passed without a message: exit status 1."""


# --- the graph node ---------------------------------------------------------------------------


@contextmanager
def graph_node(domain_id: int | None = None) -> Iterator[tuple[Any, Any]]:
    """A hidden node (``_qcbrl_cli_<pid>``, left out of ``node list`` like ros2cli's own) on its
    own context and executor; yields ``(node, executor)`` and destroys both afterwards."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    context = Context()
    kwargs: dict[str, Any] = {"context": context}
    if domain_id is not None:
        kwargs["domain_id"] = domain_id
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO, **kwargs)
    node = None
    executor = None
    try:
        node = Node(f"_qcbrl_cli_{os.getpid()}", context=context, start_parameter_services=False)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        yield node, executor
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        context.try_shutdown()


def is_hidden(name: str) -> bool:
    """A hidden topic or node: one of its tokens starts with ``_`` (rcl's rule)."""
    return any(token.startswith("_") for token in name.split("/") if token)


def spin_for(executor: Any, seconds: float, done: Callable[[], bool] = lambda: False) -> bool:
    """Spin ``executor`` for ``seconds`` or until ``done()``; returns ``done()``."""
    deadline = time.monotonic() + seconds
    while not done():
        left = deadline - time.monotonic()
        if left <= 0:
            return False
        executor.spin_once(timeout_sec=min(0.05, left))
    return True


def settle_graph(node: Any, executor: Any, max_s: float, quiet_s: float = 0.5) -> None:
    """Listen to discovery until the graph shows other nodes and has not changed for
    ``quiet_s``, at most ``max_s`` seconds (ros2cli asks its daemon instead; a new participant
    here sees the others after ~3 s)."""
    start = time.monotonic()
    last: tuple[Any, ...] = ()
    changed = start

    def settled() -> bool:
        nonlocal last, changed
        now = time.monotonic()
        snapshot = (
            tuple(sorted(node.get_node_names_and_namespaces())),
            tuple(sorted(name for name, _ in node.get_topic_names_and_types())),
        )
        if snapshot != last:
            last, changed = snapshot, now
        others = len(snapshot[0]) > 1
        return others and now - changed >= quiet_s

    spin_for(executor, max_s, settled)


def topic_names_and_types(node: Any, hidden: bool = False) -> dict[str, list[str]]:
    """The graph's topics and their types, sorted by name."""
    return {
        name: types
        for name, types in sorted(node.get_topic_names_and_types())
        if hidden or not is_hidden(name)
    }


def node_names(node: Any, hidden: bool = False) -> list[str]:
    """The graph's full node names (``/namespace/name``), sorted."""
    names = []
    for name, ns in node.get_node_names_and_namespaces():
        full = f"{ns.rstrip('/')}/{name}"
        if hidden or not is_hidden(full):
            names.append(full)
    return sorted(names)


def resolve(node: Any, name: str) -> str:
    """``name`` as an absolute graph name (relative names are in the root namespace)."""
    return node.resolve_topic_name(name) if not name.startswith("/") else name


def wait_for_topic(node: Any, executor: Any, topic: str, wait_s: float) -> str:
    """The type of ``topic`` once the graph shows it (publishers or subscribers).

    Raises:
        UserError: not in the graph after ``wait_s`` seconds.
    """
    found: dict[str, list[str]] = {}

    def seen() -> bool:
        found.update(dict(node.get_topic_names_and_types()))
        return topic in found

    if not spin_for(executor, wait_s, seen):
        raise UserError(
            f"unknown topic {topic} (not in the ROS graph of ROS_DOMAIN_ID="
            f"{node.context.get_domain_id()} after {wait_s:g} s; see `qcbrl topic list`)"
        )
    types = found[topic]
    if len(types) > 1:
        raise UserError(f"topic {topic} has more than one type: {', '.join(types)}")
    return types[0]


def message_class(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Type``.

    Raises:
        UserError: the package or type is not installed here.
    """
    try:
        package, kind, cls = type_name.split("/")
        return getattr(importlib.import_module(f"{package}.{kind}"), cls)
    except (ValueError, ImportError, AttributeError):
        raise UserError(f"message type {type_name} is not installed here") from None


def subscription_qos(node: Any, topic: str) -> Any:
    """``ros2 topic echo``'s adaptive QoS: reliable when every publisher is, transient local
    when every publisher is (so latched topics give their last message), depth 10."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    infos = node.get_publishers_info_by_topic(topic)
    reliable = bool(infos) and all(
        i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos
    )
    latched = bool(infos) and all(
        i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos
    )
    return QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


# --- echo's YAML ------------------------------------------------------------------------------


def to_plain(value: Any, truncate: int | None = TRUNCATE_LENGTH, arrays: bool = True) -> Any:
    """A message as nested dicts and lists in field order (rosidl_runtime_py's
    ``message_to_ordereddict``): sequences longer than ``truncate`` end with ``'...'``; with
    ``arrays=False`` a sequence is ``'<sequence type: T, length: N>'`` (``--no-arr``)."""
    if hasattr(value, "get_fields_and_field_types"):
        return {
            name: _field(getattr(value, name), kind, truncate, arrays)
            for name, kind in value.get_fields_and_field_types().items()
        }
    if isinstance(value, (list, tuple, array.array, bytes)) or type(value).__name__ == "ndarray":
        items = list(value)
        if truncate is not None and len(items) > truncate:
            return [to_plain(v, truncate, arrays) for v in items[:truncate]] + ["..."]
        return [to_plain(v, truncate, arrays) for v in items]
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return value.item()
    return value


def _field(value: Any, kind: str, truncate: int | None, arrays: bool) -> Any:
    if not arrays and ("sequence<" in kind or kind.endswith("]")):
        inner = kind.split("<", 1)[-1].split(">", 1)[0].split("[", 1)[0]
        return f"<sequence type: {inner}, length: {len(value)}>"
    return to_plain(value, truncate, arrays)


class _Dumper(yaml.SafeDumper):
    """YAML in field order, block style, one line per value."""


_Dumper.add_representer(
    dict, lambda d, data: d.represent_mapping("tag:yaml.org,2002:map", data.items())
)


def message_to_yaml(msg: Any, truncate: int | None = TRUNCATE_LENGTH, arrays: bool = True) -> str:
    """``msg`` as ``ros2 topic echo`` prints it (without the ``---`` line)."""
    return yaml.dump(
        to_plain(msg, truncate, arrays),
        Dumper=_Dumper,
        default_flow_style=False,
        width=float("inf"),
        allow_unicode=True,
    )


# --- hz -----------------------------------------------------------------------------------------


class RateMeter:
    """``ros2 topic hz``'s statistics over the intervals between message arrivals."""

    def __init__(self, window: int = HZ_WINDOW) -> None:
        self.last: float | None = None
        self.deltas: deque[float] = deque(maxlen=window)
        self.new = 0

    def tick(self, now: float) -> None:
        """A message arrived at ``now`` [s]."""
        if self.last is not None:
            self.deltas.append(now - self.last)
        self.last = now
        self.new += 1

    def report(self) -> str | None:
        """The two lines ``ros2 topic hz`` prints, or None without new intervals.

        >>> m = RateMeter()
        >>> for t in (0.0, 0.1, 0.2, 0.3): m.tick(t)
        >>> print(m.report().expandtabs(1))
        average rate: 10.000
         min: 0.100s max: 0.100s std dev: 0.00000s window: 4
        """
        if not self.deltas or self.new == 0:
            return None
        self.new = 0
        n = len(self.deltas)
        mean = sum(self.deltas) / n
        rate = 1.0 / mean if mean > 0 else 0.0
        std = math.sqrt(sum((d - mean) ** 2 for d in self.deltas) / n)
        return (
            f"average rate: {rate:.3f}\n\tmin: {min(self.deltas):.3f}s "
            f"max: {max(self.deltas):.3f}s std dev: {std:.5f}s window: {n + 1}"
        )


# --- parameters ---------------------------------------------------------------------------------

#: ``ros2 param get``'s label and field for each ParameterType.
PARAM_LABELS = {
    1: ("Boolean value is:", "bool_value"),
    2: ("Integer value is:", "integer_value"),
    3: ("Double value is:", "double_value"),
    4: ("String value is:", "string_value"),
    5: ("Byte values are:", "byte_array_value"),
    6: ("Boolean values are:", "bool_array_value"),
    7: ("Integer values are:", "integer_array_value"),
    8: ("Double values are:", "double_array_value"),
    9: ("String values are:", "string_array_value"),
}


def parameter_value(text: str) -> Any:
    """A command-line value as ``ros2 param set`` reads it (YAML: ``true``, ``3``, ``0.5``,
    ``[1, 2]``; anything else is a string), as a ParameterValue message.

    >>> parameter_value("0.5").double_value, parameter_value("[1, 2]").integer_array_value.tolist()
    (0.5, [1, 2])
    """
    from rcl_interfaces.msg import ParameterType, ParameterValue

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    out = ParameterValue()
    kinds = (
        (bool, ParameterType.PARAMETER_BOOL, "bool"),
        (int, ParameterType.PARAMETER_INTEGER, "integer"),
        (float, ParameterType.PARAMETER_DOUBLE, "double"),
        (str, ParameterType.PARAMETER_STRING, "string"),
    )
    for py, kind, name in kinds:
        if type(value) is py:
            out.type = kind
            setattr(out, f"{name}_value", value)
            return out
    if isinstance(value, list) and value:
        for py, kind, name in kinds:
            if all(type(v) is py for v in value):
                out.type = kind + 5  # BOOL_ARRAY = BOOL + 5, ...
                setattr(out, f"{name}_array_value", value)
                return out
    out.type = ParameterType.PARAMETER_STRING
    out.string_value = text
    return out


def format_parameter(value: Any) -> str:
    """One parameter value as ``ros2 param get`` prints it (``Double value is: 0.5``)."""
    label, attr = PARAM_LABELS.get(value.type, ("Parameter not set.", ""))
    return f"{label} {getattr(value, attr)}" if attr else label


def call_service(node: Any, executor: Any, srv: Any, name: str, request: Any, wait_s: float) -> Any:
    """Call ``name`` and return its response.

    Raises:
        UserError: the service is not there after ``wait_s`` or does not answer.
    """
    client = node.create_client(srv, name)
    try:
        if not spin_for(executor, wait_s, client.service_is_ready):
            raise UserError(f"service {name} is not available after {wait_s:g} s")
        future = client.call_async(request)
        if not spin_for(executor, wait_s, future.done):
            raise UserError(f"service {name} did not answer in {wait_s:g} s")
        return future.result()
    finally:
        node.destroy_client(client)


def find_node(node: Any, executor: Any, name: str, wait_s: float) -> str:
    """The full name of node ``name`` (``/reasoner_node`` or ``reasoner_node``).

    Raises:
        UserError: no such node after ``wait_s``.
    """
    full = name if name.startswith("/") else f"/{name}"
    if not spin_for(executor, wait_s, lambda: full in node_names(node, hidden=True)):
        raise UserError(
            f"unknown node {full} (not in the ROS graph of ROS_DOMAIN_ID="
            f"{node.context.get_domain_id()} after {wait_s:g} s; see `qcbrl node list`)"
        )
    return full


def get_parameter(node: Any, executor: Any, target: str, name: str, wait_s: float) -> Any:
    """The ParameterValue of ``name`` on node ``target`` (full name).

    Raises:
        UserError: the node does not declare ``name``.
    """
    from rcl_interfaces.srv import GetParameters

    response = call_service(
        node,
        executor,
        GetParameters,
        f"{target}/get_parameters",
        GetParameters.Request(names=[name]),
        wait_s,
    )
    if not response.values:
        raise UserError(f"node {target} has no parameter {name!r}")
    if response.values[0].type == 0:
        raise UserError(f"parameter {name!r} of node {target} is not set")
    return response.values[0]


def set_parameter(
    node: Any, executor: Any, target: str, name: str, text: str, wait_s: float
) -> str:
    """Set ``name`` on ``target`` to the value ``text``; returns ros2's success line.

    Raises:
        UserError: the node does not declare ``name``, or refuses the value (its reason).
    """
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    get_parameter(node, executor, target, name, wait_s)
    request = SetParameters.Request(parameters=[Parameter(name=name, value=parameter_value(text))])
    response = call_service(
        node, executor, SetParameters, f"{target}/set_parameters", request, wait_s
    )
    result = response.results[0]
    if not result.successful:
        raise UserError(
            f"Setting parameter failed: {name} = {text!r} on {target}"
            + (f": {result.reason}" if result.reason else "")
        )
    return "Set parameter successful" + (f": {result.reason}" if result.reason else "")


# --- the commands -------------------------------------------------------------------------------


def _parser(prog: str, description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=f"qcbrl {prog}", description=description)
    p.add_argument(
        "--domain-id", type=int, default=None, help="ROS domain (default: ROS_DOMAIN_ID, else 0)"
    )
    return p


def _waiting(
    p: argparse.ArgumentParser, default: float = DISCOVERY_WAIT_S, timeout: bool = False
) -> None:
    """``--wait S`` for the topic or node to show up; with ``timeout``, ``--timeout S`` too."""
    if timeout:
        p.add_argument(
            "--timeout",
            type=float,
            default=None,
            metavar="S",
            help="exit 1 when no message came for S seconds (default: wait)",
        )
    p.add_argument(
        "--wait",
        type=float,
        default=default,
        metavar="S",
        help=f"seconds to wait for the graph to show it (default {default:g})",
    )


def _spin_time(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--spin-time",
        type=float,
        default=DISCOVERY_WAIT_S,
        metavar="S",
        help="at most S seconds to listen to discovery until the graph is still "
        f"(default {DISCOVERY_WAIT_S:g})",
    )


def _run(prog: str, body: Callable[[Any, Any], int], domain_id: int | None) -> int:
    """Run ``body(node, executor)``; user errors are one line and exit status 2, a timeout 1,
    Ctrl-C a quiet 0."""
    try:
        with graph_node(domain_id) as (node, executor):
            return body(node, executor)
    except UserError as exc:
        print(f"qcbrl {prog}: {exc}", file=sys.stderr)
        return 2
    except NoMessageError as exc:
        print(f"qcbrl {prog}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    except BrokenPipeError:  # `qcbrl topic echo X | head`
        sys.stderr.close()
        return 0


def topic_list_main(argv: list[str]) -> int:
    """``qcbrl topic list``."""
    p = _parser("topic list", "List the topics of the ROS graph (like `ros2 topic list`).")
    p.add_argument("-t", "--show-types", action="store_true", help="with their types")
    p.add_argument("-a", "--include-hidden-topics", action="store_true", help="hidden ones too")
    _spin_time(p)
    args = p.parse_args(argv)

    def body(node: Any, executor: Any) -> int:
        settle_graph(node, executor, args.spin_time)
        for name, types in topic_names_and_types(node, args.include_hidden_topics).items():
            print(f"{name} [{', '.join(types)}]" if args.show_types else name)
        return 0

    return _run("topic list", body, args.domain_id)


def node_list_main(argv: list[str]) -> int:
    """``qcbrl node list``."""
    p = _parser("node list", "List the nodes of the ROS graph (like `ros2 node list`).")
    p.add_argument("-a", "--all", action="store_true", help="hidden nodes too")
    p.add_argument("-c", "--count-nodes", action="store_true", help="only their number")
    _spin_time(p)
    args = p.parse_args(argv)

    def body(node: Any, executor: Any) -> int:
        settle_graph(node, executor, args.spin_time)
        names = node_names(node, args.all)
        if args.count_nodes:
            print(len(names))
        elif names:
            print("\n".join(names))
        return 0

    return _run("node list", body, args.domain_id)


def topic_echo_main(argv: list[str]) -> int:
    """``qcbrl topic echo TOPIC``."""
    p = _parser("topic echo", "Print the messages of a topic (like `ros2 topic echo`).")
    p.add_argument("topic")
    p.add_argument("--once", action="store_true", help="one message, then exit")
    p.add_argument("--count", type=int, default=None, metavar="N", help="N messages, then exit")
    p.add_argument(
        "--truncate-length",
        type=int,
        default=TRUNCATE_LENGTH,
        metavar="N",
        help=f"arrays cut after N items (default {TRUNCATE_LENGTH}; 0: never)",
    )
    p.add_argument("--no-arr", action="store_true", help="print sequences by type and length")
    _waiting(p, timeout=True)
    args = p.parse_args(argv)
    count = 1 if args.once else args.count
    if count is not None and count < 1:
        p.error("--count must be >= 1")
    truncate = args.truncate_length or None

    def body(node: Any, executor: Any) -> int:
        topic = resolve(node, args.topic)
        cls = message_class(wait_for_topic(node, executor, topic, args.wait))
        got: deque[Any] = deque()
        node.create_subscription(
            cls, topic, lambda msg: got.append(msg), subscription_qos(node, topic)
        )
        printed = 0
        while count is None or printed < count:
            if not spin_for(executor, args.timeout or math.inf, lambda: bool(got)):
                raise NoMessageError(f"no message on {topic} in {args.timeout:g} s")
            while got and (count is None or printed < count):
                sys.stdout.write(message_to_yaml(got.popleft(), truncate, not args.no_arr))
                sys.stdout.write("---\n")
                sys.stdout.flush()
                printed += 1
        return 0

    return _run("topic echo", body, args.domain_id)


def topic_hz_main(argv: list[str]) -> int:
    """``qcbrl topic hz TOPIC``."""
    p = _parser("topic hz", "Print the publishing rate of a topic (like `ros2 topic hz`).")
    p.add_argument("topic")
    p.add_argument(
        "-w", "--window", type=int, default=HZ_WINDOW, help="intervals kept (default 10000)"
    )
    p.add_argument("--count", type=int, default=None, metavar="N", help="N reports, then exit")
    _waiting(p, timeout=True)
    args = p.parse_args(argv)
    if args.count is not None and args.count < 1:
        p.error("--count must be >= 1")
    if args.window < 1:
        p.error("--window must be >= 1")

    def body(node: Any, executor: Any) -> int:
        from rclpy.qos import qos_profile_sensor_data

        topic = resolve(node, args.topic)
        cls = message_class(wait_for_topic(node, executor, topic, args.wait))
        meter = RateMeter(args.window)
        node.create_subscription(
            cls, topic, lambda _: meter.tick(time.monotonic()), qos_profile_sensor_data, raw=True
        )
        reports = 0
        start = time.monotonic()
        while args.count is None or reports < args.count:
            spin_for(executor, 1.0)
            quiet = time.monotonic() - (meter.last if meter.last is not None else start)
            if args.timeout is not None and quiet > args.timeout:
                raise NoMessageError(f"no message on {topic} in {args.timeout:g} s")
            line = meter.report()
            if line is not None:
                print(line, flush=True)
                reports += 1
        return 0

    return _run("topic hz", body, args.domain_id)


def param_get_main(argv: list[str]) -> int:
    """``qcbrl param get NODE NAME``."""
    p = _parser("param get", "Print a node's parameter (like `ros2 param get`).")
    p.add_argument("node")
    p.add_argument("name")
    p.add_argument("--hide-type", action="store_true", help="the value only")
    _waiting(p)
    args = p.parse_args(argv)

    def body(node: Any, executor: Any) -> int:
        target = find_node(node, executor, args.node, args.wait)
        value = get_parameter(node, executor, target, args.name, args.wait)
        text = format_parameter(value)
        print(text.split(" ", 3)[-1] if args.hide_type else text)
        return 0

    return _run("param get", body, args.domain_id)


def param_set_main(argv: list[str]) -> int:
    """``qcbrl param set NODE NAME VALUE``."""
    p = _parser("param set", "Set a node's parameter (like `ros2 param set`).")
    p.add_argument("node")
    p.add_argument("name")
    p.add_argument("value", help="YAML: true, 3, 0.5, [1, 2], text")
    _waiting(p)
    args = p.parse_args(argv)

    def body(node: Any, executor: Any) -> int:
        target = find_node(node, executor, args.node, args.wait)
        print(set_parameter(node, executor, target, args.name, args.value, args.wait))
        return 0

    return _run("param set", body, args.domain_id)
