"""Security basics, checked over the source tree (issue 9, part 4).

* No deserialiser that runs code on data (pickle, marshal, shelve, dill, ``yaml.load`` without a
  safe loader, ``numpy.load(allow_pickle=True)``), no ``eval``/``exec``/``compile``, no shell.
* ``qcbrl system`` keeps DDS discovery and data on this host: UDP on the loopback interface
  (qcbrl_bringup/data/fastdds/localhost_udp.xml), checked on a real participant.
* The reasoner writes only the case-base file it is given and its companions, wherever the path
  points (``..`` components included).

The checks use the Python AST, so docstrings and comments that mention these names do not count.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest
from ros_testing import ros_domain_id

from qcbrl_bringup.system import (
    LOCALHOST_UDP_PROFILE,
    UDP_BUFFER_BYTES,
    dds_description,
    parse_args,
    ros_environment,
    udp_buffer_problem,
)
from qcbrl_core.domains.soccer.rules import Outcome
from qcbrl_reasoner.reasoner_core import Reasoner, ReasonerConfig, StateInput

SRC = Path(__file__).resolve().parents[2] / "src"
UNSAFE_MODULES = {"pickle", "cPickle", "dill", "cloudpickle", "marshal", "shelve", "jsonpickle"}
UNSAFE_CALLS = {"eval", "exec", "compile", "__import__"}
SAFE_YAML_LOADERS = {"SafeLoader", "CSafeLoader"}


def _python_files() -> list[Path]:
    return sorted(
        p for p in SRC.rglob("*.py") if "egg-info" not in str(p) and "/build/" not in str(p)
    )


def _dotted(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value)}.{node.attr}"
    return ""


def _keyword(call: ast.Call, name: str) -> ast.AST | None:
    return next((k.value for k in call.keywords if k.arg == name), None)


def unsafe_uses(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, what) of every unsafe import or call in a module's AST.

    >>> unsafe_uses(ast.parse("import yaml\\nyaml.load(open('f'))\\nyaml.safe_load('a')"))
    [(2, 'yaml.load without SafeLoader')]
    """
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names] + [getattr(node, "module", None) or ""]
            for name in names:
                if name.split(".")[0] in UNSAFE_MODULES:
                    found.append((node.lineno, f"import {name}"))
        if not isinstance(node, ast.Call):
            continue
        fn = _dotted(node.func)
        leaf = fn.rsplit(".", 1)[-1]
        if fn in UNSAFE_CALLS:
            found.append((node.lineno, f"{fn}()"))
        elif fn.endswith("yaml.load") or fn.endswith("yaml.load_all") or fn == "load_all":
            loader = _keyword(node, "Loader")
            if loader is None and len(node.args) > 1:
                loader = node.args[1]
            if loader is None or _dotted(loader).rsplit(".", 1)[-1] not in SAFE_YAML_LOADERS:
                found.append((node.lineno, f"{fn} without SafeLoader"))
        elif leaf in ("unsafe_load", "full_load", "unsafe_load_all", "full_load_all"):
            found.append((node.lineno, f"{fn}()"))
        elif leaf == "load" and fn.split(".")[0] in ("np", "numpy"):
            flag = _keyword(node, "allow_pickle")
            if isinstance(flag, ast.Constant) and flag.value is True:
                found.append((node.lineno, "numpy.load(allow_pickle=True)"))
        elif fn in ("os.system", "os.popen") or (
            isinstance(_keyword(node, "shell"), ast.Constant) and _keyword(node, "shell").value
        ):
            found.append((node.lineno, f"{fn}() through a shell"))
    return found


def test_the_audit_finds_what_it_looks_for():
    code = (
        "import pickle\nimport yaml, subprocess, numpy as np\neval('1')\n"
        "yaml.load(s, Loader=yaml.Loader)\nyaml.load(s, Loader=yaml.SafeLoader)\n"
        "yaml.unsafe_load(s)\nnp.load('f', allow_pickle=True)\nsubprocess.run('x', shell=True)\n"
    )
    assert [line for line, _ in unsafe_uses(ast.parse(code))] == [1, 3, 4, 6, 7, 8]


def test_no_unsafe_deserialisation_eval_or_shell_in_src():
    files = _python_files()
    assert len(files) > 50, f"expected the whole source tree under {SRC}"
    problems = [
        f"{path.relative_to(SRC)}:{line}: {what}"
        for path in files
        for line, what in unsafe_uses(ast.parse(path.read_text(encoding="utf-8"), str(path)))
    ]
    assert not problems, "unsafe uses in src/:\n" + "\n".join(problems)


def _clear_dds_env(monkeypatch) -> None:
    for key in (
        "ROS_AUTOMATIC_DISCOVERY_RANGE",
        "FASTDDS_BUILTIN_TRANSPORTS",
        "FASTRTPS_DEFAULT_PROFILES_FILE",
    ):
        monkeypatch.delenv(key, raising=False)


def test_system_discovery_is_localhost_udp_by_default(tmp_path, monkeypatch):
    _clear_dds_env(monkeypatch)
    env = ros_environment(42, tmp_path)
    assert env["ROS_DOMAIN_ID"] == "42"
    # This host only, without shared memory: rmw applies qcbrl's Fast DDS profile unchanged.
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(LOCALHOST_UDP_PROFILE)
    assert "loopback" in dds_description(env)
    # With shared memory it is rmw's own LOCALHOST.
    env = ros_environment(42, tmp_path, shared_memory=True)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in env
    assert parse_args(["--dds-shared-memory"]).dds_shared_memory
    assert not parse_args([]).dds_shared_memory


def test_localhost_udp_profile_keeps_a_node_on_the_loopback_interface(tmp_path, monkeypatch):
    """A real participant with the system's environment: every UDP socket on 127.0.0.1, and no
    shared-memory transport (its threads are named dds.shm.*)."""
    _clear_dds_env(monkeypatch)
    env = ros_environment(ros_domain_id(), tmp_path)
    probe = (
        "import os, psutil, rclpy\n"
        "rclpy.init(); node = rclpy.create_node('probe')\n"
        "threads = {open(f'/proc/self/task/{t}/comm').read().strip()"
        " for t in os.listdir('/proc/self/task')}\n"
        "print(sorted({c.laddr.ip for c in psutil.Process().net_connections('udp')}))\n"
        "print(sorted(t for t in threads if t.startswith('dds.')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    addresses, threads = (ast.literal_eval(line) for line in out.stdout.splitlines()[-2:])
    assert addresses == ["127.0.0.1"], addresses
    assert any(t.startswith("dds.udp") for t in threads), threads
    assert not any(t.startswith("dds.shm") for t in threads), threads


def test_small_kernel_udp_buffers_are_reported(tmp_path, monkeypatch):
    _clear_dds_env(monkeypatch)
    env = ros_environment(42, tmp_path)
    (tmp_path / "rmem_max").write_text("212992\n")
    (tmp_path / "wmem_max").write_text(f"{UDP_BUFFER_BYTES}\n")
    problem = udp_buffer_problem(env, tmp_path)
    assert problem is not None and "net.core.rmem_max = 212992" in problem
    assert "wmem_max" not in problem.split("bytes")[0]
    (tmp_path / "rmem_max").write_text(f"{UDP_BUFFER_BYTES}\n")
    assert udp_buffer_problem(env, tmp_path) is None
    assert udp_buffer_problem(ros_environment(42, tmp_path, shared_memory=True), tmp_path) is None


def test_system_discovery_range_can_be_widened_by_the_user(tmp_path, monkeypatch):
    _clear_dds_env(monkeypatch)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    env = ros_environment(42, tmp_path)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert env["FASTDDS_BUILTIN_TRANSPORTS"] == "UDPv4"  # no shared memory there either
    monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", "DEFAULT")  # the user's export is kept
    assert ros_environment(42, tmp_path)["FASTDDS_BUILTIN_TRANSPORTS"] == "DEFAULT"


def test_system_discovery_range_option_overrides_and_is_checked(tmp_path, monkeypatch):
    _clear_dds_env(monkeypatch)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    env = ros_environment(42, tmp_path, "LOCALHOST")
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(LOCALHOST_UDP_PROFILE)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", " ")  # blank: not a choice, the default
    assert ros_environment(42, tmp_path)["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    monkeypatch.setenv("FASTRTPS_DEFAULT_PROFILES_FILE", str(tmp_path / "mine.xml"))
    env = ros_environment(42, tmp_path)  # the user's own profile: rmw's LOCALHOST, theirs kept
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(tmp_path / "mine.xml")
    with pytest.raises(ValueError, match="ROS_AUTOMATIC_DISCOVERY_RANGE must be one of LOCALHOST"):
        ros_environment(42, tmp_path, "EVERYWHERE")
    assert parse_args(["--discovery-range", "SUBNET"]).discovery_range == "SUBNET"


def test_reasoner_writes_only_next_to_its_case_base(tmp_path):
    (tmp_path / "a" / "b").mkdir(parents=True)
    path = tmp_path / "a" / "b" / ".." / ".." / "cb.sqlite"
    core = Reasoner(ReasonerConfig(case_base_path=str(path), seed=1))
    try:
        core.on_episode_running(1)
        core.decide(StateInput(1, 1, True, 2.0, 0.1, 0.5, 1.2, -0.3, True, True))
        core.on_episode_ended(1, Outcome.GOAL)
        core.save()
    finally:
        core.close()
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    allowed = {"cb.json", "cb.sqlite", "cb.sqlite.lock", "cb.sqlite-wal", "cb.sqlite-shm"}
    assert "cb.sqlite" in written and set(written) <= allowed, written
