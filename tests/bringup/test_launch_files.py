"""The launch files of qcbrl_bringup name the same nodes as ``qcbrl system``.

``launch`` and ``launch_ros`` are not on PyPI, so each file is read as Python source (ast): its
``Node(...)`` calls must give the package, executable, node name and parameters file of
:data:`qcbrl_bringup.nodes.LAUNCH_FILES`, the table ``qcbrl system`` builds its nodes from, the
files must come from ``share/qcbrl_bringup/config``, and every node but the sim bridge must get
``use_sim_time``.
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

import pytest

from qcbrl_bringup import nodes, system

LAUNCH_DIR = Path(nodes.__file__).resolve().parents[1] / "launch"


def _keyword(call: ast.Call, name: str) -> ast.expr | None:
    return next((k.value for k in call.keywords if k.arg == name), None)


def included_files(path: Path) -> list[str]:
    """The ``*.launch.py`` names a launch file includes, in order."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    return [
        n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant)
        and isinstance(n.value, str)
        and n.value.endswith(".launch.py")
    ]


def launched_nodes(path: Path) -> list[dict]:
    """Each ``Node(...)`` of a launch file and of the files it includes: its literal package,
    executable, name, the ``.yaml`` names in its parameters and the keys of its parameter
    dicts."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = [n for name in included_files(path) for n in launched_nodes(path.parent / name)]
    for call in ast.walk(tree):
        if not (isinstance(call, ast.Call) and getattr(call.func, "id", None) == "Node"):
            continue
        entry = {k: getattr(_keyword(call, k), "value", None) for k in ("package", "executable")}
        entry["name"] = getattr(_keyword(call, "name"), "value", None)
        params = _keyword(call, "parameters")
        strings = (
            [n.value for n in ast.walk(params) if isinstance(n, ast.Constant)] if params else []
        )
        entry["yaml"] = [s for s in strings if isinstance(s, str) and s.endswith(".yaml")]
        entry["keys"] = {
            k.value
            for d in (ast.walk(params) if params else [])
            if isinstance(d, ast.Dict)
            for k in d.keys
            if isinstance(k, ast.Constant)
        }
        found.append(entry)
    return found


def share_joined(path: Path, folder: str, package: str) -> bool:
    """The file finds its parameters files (or included files) under
    get_package_share_directory(package) and ``folder``."""
    source = path.read_text(encoding="utf-8")
    tree = ast.parse(source)
    calls = [
        c
        for c in ast.walk(tree)
        if isinstance(c, ast.Call) and getattr(c.func, "id", None) == "get_package_share_directory"
    ]
    return (
        bool(calls)
        and all(isinstance(c.args[0], ast.Constant) and c.args[0].value == package for c in calls)
        and f'"{folder}"' in source
    )


def test_every_launch_file_is_in_the_table_and_back():
    assert sorted(p.name for p in LAUNCH_DIR.glob("*.launch.py")) == sorted(nodes.LAUNCH_FILES)


@pytest.mark.parametrize("name", sorted(nodes.LAUNCH_FILES))
def test_launch_file_names_the_tables_nodes(name):
    path = LAUNCH_DIR / name
    compile(path.read_text(encoding="utf-8"), str(path), "exec")  # it parses
    got = launched_nodes(path)
    want = nodes.LAUNCH_FILES[name]
    assert [(g["package"], g["executable"], g["name"]) for g in got] == [
        (e.package, e.executable, e.node_name) for e in want
    ]
    for g, e in zip(got, want, strict=True):
        assert g["yaml"] == ([e.params_file] if e.params_file else []), e.node_name
        assert ("use_sim_time" in g["keys"]) == e.sim_time, e.node_name
    includes = included_files(path)
    if includes:
        assert "IncludeLaunchDescription" in path.read_text(encoding="utf-8")
        assert share_joined(path, "launch", nodes.SHARE_PACKAGE)
        assert all((LAUNCH_DIR / n).is_file() for n in includes)
    elif any(e.params_file for e in want):
        (entry,) = want
        assert share_joined(path, "config", entry.package)
    assert "def generate_launch_description" in path.read_text(encoding="utf-8")


@pytest.mark.parametrize(("fidelity", "state"), [("humanoid", "perception"), ("fast", "")])
def test_qcbrl_system_runs_the_same_nodes(tmp_path, fidelity, state):
    args = argparse.Namespace(
        fidelity=fidelity,
        state=state or "ground-truth",
        scenario="1v2",
        seed=0,
        camera_rate=1.0,
        method="qcbrl",
        world_state_timeout=10.0,
    )
    specs = system.node_specs(args, tmp_path / "cb.sqlite")
    launch = "system.launch.py" if fidelity == "humanoid" else None
    table = nodes.system_nodes(perception=fidelity == "humanoid")
    assert [(s.module, s.node_name, s.params_file) for s in specs] == [
        (e.module, e.node_name, e.params_path) for e in table
    ]
    if launch:
        assert [g["executable"] for g in launched_nodes(LAUNCH_DIR / launch)] == [
            e.executable for e in table
        ]


def test_params_files_exist_and_are_installed():
    """Each parameters file is its node package's data, installed to share/<pkg>/config."""
    assert 'glob("launch/*.launch.py")' in (LAUNCH_DIR.parent / "setup.py").read_text("utf-8")
    assert nodes.params_files()
    for entry in {e for es in nodes.LAUNCH_FILES.values() for e in es if e.params_file}:
        path = Path(entry.params_path)
        assert path.is_file() and path.parent.name == "data", path
        setup = (LAUNCH_DIR.parents[1] / entry.package / "setup.py").read_text(encoding="utf-8")
        data = f"{entry.package}/data/{entry.params_file}"
        installed = f'("share/" + PACKAGE + "/config", ["{data}"])'
        assert installed in setup, entry.package


def test_executables_are_the_packages_console_scripts():
    for entry in {e for es in nodes.LAUNCH_FILES.values() for e in es}:
        setup = (LAUNCH_DIR.parents[1] / entry.package / "setup.py").read_text(encoding="utf-8")
        assert f'"{entry.executable} = {entry.module}:main"' in setup
