"""Shared pytest fixtures: a private ROS 2 graph per test, without launch; the test markers.

Markers (registered in pyproject.toml) are given automatically at collection by
:func:`pytest_collection_modifyitems`, from the test's folder and from what its imports and
fixtures reach (tests/kinds.py): ``ros`` (rclpy or the messages), ``mujoco``, ``fault``
(tests/faults/), ``unit`` (none of these). ``slow`` is explicit (``@pytest.mark.slow``). So
``pytest -m unit`` runs the pure tests and ``make test-fast`` (``-m "not slow and not fault"``)
the edit loop; a new test gets its markers without any edit.

Pure-logic tests need none of this (and never call ``rclpy.init``). Tests that need rclpy take
the ``ros_context`` fixture (their own :class:`rclpy.context.Context` on this run's private domain
id), build nodes on it with ``ros_node``, drive them with ``ros_executor`` and wait with
``ros_testing.spin_until`` / ``spin_until_future``; everything is destroyed when the test ends.

Example::

    from ros_testing import spin_until

    def test_echo(ros_node, ros_executor):
        pub_node, sub_node = ros_node("talker"), ros_node("listener")
        got = []
        sub_node.create_subscription(String, "chatter", got.append, 10)
        pub = pub_node.create_publisher(String, "chatter", 10)
        assert spin_until(ros_executor, lambda: pub.get_subscription_count() > 0)
        pub.publish(String(data="hi"))
        assert spin_until(ros_executor, lambda: got)
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Defaults for a plain `pytest` run (make test sets these too): logs inside the workspace, a
# private domain id (1..100, from the pid) and discovery on this host only. Set in os.environ so
# that node processes spawned by tests join the same graph.
os.environ.setdefault("ROS_LOG_DIR", str(ROOT / "ros2_ws" / "log" / "ros"))
os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 100 + 1))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from kinds import ENVIRONMENT_KINDS, kinds  # noqa: E402
from ros_testing import ros_domain_id  # noqa: E402  (after the environment defaults)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark every test ``unit`` / ``ros`` / ``mujoco`` / ``fault`` (see tests/kinds.py)."""
    for item in items:
        func = getattr(item, "function", None)
        info = getattr(item, "_fixtureinfo", None)
        fixtures = [
            d.func for defs in (info.name2fixturedefs.values() if info else ()) for d in defs
        ]
        found = kinds(item.path, func, fixtures)
        have = {m.name for m in item.iter_markers()}
        for kind in sorted(found & set(ENVIRONMENT_KINDS)) or ["unit"]:
            if kind not in have:
                item.add_marker(kind)


@pytest.fixture
def ros_context() -> Iterator[Any]:
    """A fresh rclpy Context on this run's private domain id, shut down after the test."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=ros_domain_id())
    try:
        yield context
    finally:
        context.try_shutdown()


@pytest.fixture
def ros_executor(ros_context: Any) -> Iterator[Any]:
    """A SingleThreadedExecutor on ``ros_context``; nodes made by ``ros_node`` are added to it."""
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=ros_context)
    try:
        yield executor
    finally:
        executor.shutdown(timeout_sec=1.0)


@pytest.fixture
def ros_node(ros_context: Any, ros_executor: Any) -> Iterator[Callable[..., Any]]:
    """Factory ``ros_node(name, **node_kwargs)``: a Node on ``ros_context``, added to
    ``ros_executor`` and destroyed after the test."""
    from rclpy.node import Node

    nodes: list[Node] = []

    def make(name: str, **kwargs: Any) -> Node:
        node = Node(name, context=ros_context, **kwargs)
        nodes.append(node)
        ros_executor.add_node(node)
        return node

    try:
        yield make
    finally:
        for node in reversed(nodes):
            ros_executor.remove_node(node)
            node.destroy_node()
