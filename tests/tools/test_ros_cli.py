"""``qcbrl topic | node | param`` against the system's real nodes (fast fidelity, in this
process on their own executor threads) and a 20 Hz talker: ros2's output formats, ``--once`` /
``--count``, timeouts, and one-line errors with exit status 2."""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import threading

import pytest
from ros_testing import ros_domain_id

from qcbrl_bringup import system
from qcbrl_tools import ros_cli

DOMAIN = ["--domain-id", str(ros_domain_id())]


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    """The four nodes of ``qcbrl system --fidelity fast`` plus a talker on ``cli_test/chatter``
    (std_msgs/String at 20 Hz), spinning until the module's tests are done."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String

    tmp = tmp_path_factory.mktemp("cli")
    context = Context()
    rclpy.init(context=context, domain_id=ros_domain_id())
    args = argparse.Namespace(
        fidelity="fast",
        scenario="1v1",
        seed=1,
        camera_rate=0.0,
        method="qcbrl",
        world_state_timeout=10.0,
    )
    nodes = system.InProcessNodes(
        system.node_specs(args, tmp / "cb.sqlite"), context, print, verbose=False
    )
    talker = Node("cli_talker", context=context)
    # A writable parameter (the qcbrl nodes' parameters are read-only: read at start-up only).
    talker.declare_parameter("greeting", "hello")
    talker.declare_parameter("period", 0.05)
    pub = talker.create_publisher(String, "cli_test/chatter", 10)
    count = [0]

    def tick() -> None:
        count[0] += 1
        pub.publish(String(data=f"hello {count[0]}"))

    talker.create_timer(0.05, tick)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(talker)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield
    finally:
        executor.shutdown(timeout_sec=2.0)
        thread.join(timeout=5.0)
        talker.destroy_node()
        nodes.close()
        context.try_shutdown()


def run(main, argv, capsys):
    rc = main([*argv, *DOMAIN])
    out, err = capsys.readouterr()
    return rc, out, err


def test_node_list_shows_the_four_nodes_and_hides_its_own(graph, capsys):
    rc, out, _ = run(ros_cli.node_list_main, [], capsys)
    assert rc == 0
    names = out.split()
    for name in ("/sim_bridge_node", "/ground_truth_state", "/reasoner_node", "/referee_node"):
        assert name in names
    assert names == sorted(names)
    assert not any("_qcbrl_cli" in n for n in names)


def test_topic_list_with_types(graph, capsys):
    rc, out, _ = run(ros_cli.topic_list_main, ["-t"], capsys)
    assert rc == 0
    lines = out.splitlines()
    assert "/referee/episode [qcbrl_interfaces/msg/EpisodeStatus]" in lines
    assert "/cli_test/chatter [std_msgs/msg/String]" in lines
    assert "/rosout [rcl_interfaces/msg/Log]" in lines


def test_echo_prints_yaml_fields_and_separators(graph, capsys):
    # referee/episode is latched (transient local): --once gets the referee's IDLE status.
    rc, out, _ = run(ros_cli.topic_echo_main, ["referee/episode", "--once"], capsys)
    assert rc == 0
    assert out.endswith("---\n") and out.count("---\n") == 1
    assert re.search(r"^header:\n  stamp:\n    sec: \d+\n    nanosec: \d+\n", out, re.M)
    assert "\nstate: 0\noutcome: 0\n" in out  # IDLE, NONE
    rc, out, _ = run(ros_cli.topic_echo_main, ["/cli_test/chatter", "--count", "3"], capsys)
    assert rc == 0
    blocks = out.split("---\n")
    assert len(blocks) == 4 and blocks[-1] == ""
    assert all(re.fullmatch(r"data: hello \d+\n", b) for b in blocks[:3])


def test_hz_reports_the_talkers_rate(graph, capsys):
    rc, out, _ = run(ros_cli.topic_hz_main, ["cli_test/chatter", "--count", "2"], capsys)
    assert rc == 0
    reports = re.findall(
        r"average rate: ([\d.]+)\n\tmin: [\d.]+s max: [\d.]+s std dev: [\d.]+s window: (\d+)", out
    )
    assert len(reports) == 2, out
    rate = float(reports[-1][0])
    assert 12.0 < rate < 28.0  # a 20 Hz timer on a loaded 2-core machine
    assert int(reports[-1][1]) > int(reports[0][1])  # the window grows


def test_param_get_on_the_referee_and_set_on_a_writable_node(graph, capsys):
    rc, out, _ = run(ros_cli.param_get_main, ["/referee_node", "near_miss_margin"], capsys)
    assert (rc, out) == (0, "Double value is: 0.5\n")
    rc, out, _ = run(ros_cli.param_get_main, ["referee_node", "state_file"], capsys)
    assert rc == 0 and out.startswith("String value is: ") and "referee_state.json" in out
    rc, out, _ = run(
        ros_cli.param_get_main, ["referee_node", "first_episode_id", "--hide-type"], capsys
    )
    assert (rc, out) == (0, "1\n")
    rc, out, _ = run(ros_cli.param_set_main, ["cli_talker", "period", "0.25"], capsys)
    assert (rc, out) == (0, "Set parameter successful\n")
    rc, out, _ = run(ros_cli.param_get_main, ["cli_talker", "period"], capsys)
    assert out == "Double value is: 0.25\n"


def test_param_set_on_a_read_only_parameter_is_refused(graph, capsys):
    """The qcbrl nodes read their parameters at start-up only, so they are read-only."""
    rc, out, err = run(ros_cli.param_set_main, ["referee_node", "near_miss_margin", "0.25"], capsys)
    assert (rc, out) == (2, "") and "read-only" in err.lower() and err.count("\n") == 1
    rc, out, _ = run(ros_cli.param_get_main, ["referee_node", "near_miss_margin"], capsys)
    assert out == "Double value is: 0.5\n"


@pytest.mark.parametrize(
    ("main", "argv", "message"),
    [
        (
            ros_cli.topic_echo_main,
            ["/no_such_topic", "--wait", "1"],
            "unknown topic /no_such_topic",
        ),
        (ros_cli.topic_hz_main, ["/no_such_topic", "--wait", "1"], "unknown topic /no_such_topic"),
        (ros_cli.param_get_main, ["/no_such_node", "x", "--wait", "1"], "unknown node"),
        (ros_cli.param_get_main, ["referee_node", "no_such"], "has no parameter 'no_such'"),
        (ros_cli.param_set_main, ["referee_node", "no_such", "1"], "has no parameter 'no_such'"),
        # The referee's range for the margin is [0, 5]; a string for a double is refused too.
        (ros_cli.param_set_main, ["referee_node", "near_miss_margin", "9.0"], "failed"),
        (ros_cli.param_set_main, ["referee_node", "near_miss_margin", "wide"], "failed"),
    ],
)
def test_bad_input_is_one_line_and_exit_status_2(graph, capsys, main, argv, message):
    rc, out, err = run(main, argv, capsys)
    assert rc == 2 and out == ""
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_echo_timeout_is_exit_status_1(graph, capsys):
    # reasoner/action has its publisher (the reasoner) but no message while no episode runs.
    rc, out, err = run(ros_cli.topic_echo_main, ["reasoner/action", "--timeout", "1"], capsys)
    assert rc == 1 and out == ""
    assert "no message on /reasoner/action in 1 s" in err


def test_the_installed_command_in_its_own_process(graph):
    """``.venv/bin/qcbrl`` as a user runs it (ROS_DOMAIN_ID from the environment)."""
    qcbrl = os.path.join(os.path.dirname(sys.executable), "qcbrl")
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain_id()))
    done = subprocess.run(
        [qcbrl, "topic", "echo", "/cli_test/chatter", "--once"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert re.fullmatch(r"data: hello \d+\n---\n", done.stdout)
    # The default --wait (5 s): a new process needs ~3 s to see the graph, so 2 s raced it.
    done = subprocess.run(
        [qcbrl, "param", "get", "referee_node", "nothing"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert done.stderr == "qcbrl param get: node /referee_node has no parameter 'nothing'\n"
