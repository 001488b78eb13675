"""The test layout: markers are given automatically, every test folder belongs to a package
(for ``colcon test``), and every ament_python package runs its tests under ``colcon test``."""

from __future__ import annotations

import ast
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest
from colcon_packages import PACKAGE_TESTS
from kinds import kinds

ROOT = Path(__file__).resolve().parents[2]
TESTS = ROOT / "tests"
AMENT_PYTHON = sorted(p.parent.name for p in (ROOT / "src").glob("*/setup.py"))


def test_every_test_folder_belongs_to_exactly_one_package():
    folders = sorted(p.parent.name for p in TESTS.glob("*/test_*.py"))
    claimed = [f for fs in PACKAGE_TESTS.values() for f in fs]
    assert sorted(set(claimed)) == sorted(claimed), "a folder claimed twice"
    assert sorted(set(folders) - set(claimed)) == [], "test folders no package claims"
    assert sorted(set(claimed) - set(folders)) == [], "claimed folders without tests"
    assert sorted(PACKAGE_TESTS) == AMENT_PYTHON


@pytest.mark.parametrize("package", AMENT_PYTHON)
def test_colcon_finds_the_tests_of_every_package(package):
    """colcon runs pytest for a test dependency on pytest; the conftest redirects it to tests/."""
    setup = ast.parse((ROOT / "src" / package / "setup.py").read_text("utf-8"))
    extras = next(
        ast.literal_eval(k.value)
        for k in ast.walk(setup)
        if isinstance(k, ast.keyword) and k.arg == "extras_require"
    )
    assert "pytest" in extras["test"]
    conftest = (ROOT / "src" / package / "conftest.py").read_text("utf-8")
    assert "pytest_configure = redirect(__file__)" in conftest


@pytest.mark.slow
def test_pytest_in_a_package_folder_collects_its_fast_tests():
    """What colcon runs (``python -m pytest`` in src/<package>) collects tests/referee/."""
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "--co", "-q", "-p", "no:cacheprovider"],
        cwd=ROOT / "src" / "qcbrl_referee",
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ),
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    ids = [line for line in proc.stdout.splitlines() if "::" in line]
    assert ids and all(i.startswith("tests/referee/") for i in ids), ids[:3]


def _fixture(conftest: Path, name: str) -> object:
    """The function of fixture ``name`` defined in ``conftest``."""
    spec = importlib.util.spec_from_file_location(f"_conftest_{conftest.parent.name}", conftest)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, name).__wrapped__


@pytest.mark.parametrize(
    ("test_file", "function", "fixture_names", "expected"),
    [
        ("core/test_cnd.py", None, [], set()),  # pure: unit
        # by folder (and the soak bench it imports uses qcbrl_ros.qos, so rclpy)
        ("faults/test_disk_full.py", None, [], {"fault", "ros"}),
        ("nodes/test_referee_node.py", None, [], {"ros"}),  # by folder (and imports)
        ("sim/test_humanoid.py", None, [], {"mujoco"}),  # imports qcbrl_sim (-> mujoco)
        ("bags/test_bad_input.py", None, ["ros_context"], {"ros"}),  # by fixture
        ("perception/test_detector.py", None, [], {"mujoco"}),  # by the scene fixture's import
    ],
)
def test_kinds_come_from_folders_imports_and_fixtures(test_file, function, fixture_names, expected):
    fixtures = [_fixture(TESTS / "conftest.py", n) for n in fixture_names]
    if test_file.startswith("perception/"):
        fixtures.append(_fixture(TESTS / "perception" / "conftest.py", "scene"))
    assert kinds(TESTS / test_file, function, fixtures) == expected


def test_markers_are_on_the_collected_tests(request):
    """This very test: a unit test (it imports nothing of ROS or MuJoCo at module level)."""
    names = {m.name for m in request.node.iter_markers()}
    assert "unit" in names and not names & {"ros", "mujoco", "fault"}
