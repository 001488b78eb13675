"""Which tests/ folders belong to which ament_python package, for ``colcon test``.

colcon tests an ament_python package by running ``python -m pytest`` in the package's own folder
(src/<package>), when its setup.py declares pytest as a test dependency
(``extras_require={"test": ["pytest"]}``). Our tests live in the top-level tests/ folder (one
sub-folder per package or concern), so each package folder holds a two-line ``conftest.py``
that calls :func:`redirect`: when pytest was started there without test paths, it collects that
package's folders of tests/ instead, and, without a ``-m`` of the caller's, only the fast ones
(``not slow and not fault``, as ``make test-fast``). The repository's pytest configuration
(pyproject.toml: markers, import mode, timeout) applies as in any other run, because pytest
finds it above the package folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

TESTS = Path(__file__).resolve().parent
FAST = "not slow and not fault"

#: Package -> its folders under tests/. Every folder of tests/ belongs to exactly one package
#: (tests/tools/test_layout.py checks it).
PACKAGE_TESTS: dict[str, tuple[str, ...]] = {
    "qcbrl_core": ("core", "gridworld", "docs"),
    "qcbrl_sim": ("sim", "hfo", "gym"),
    "qcbrl_ros": ("bags", "interfaces", "ros"),
    "qcbrl_perception": ("perception",),
    "qcbrl_reasoner": ("reasoner",),
    "qcbrl_referee": ("referee",),
    "qcbrl_sim_bridge": ("sim_bridge",),
    "qcbrl_bringup": ("nodes", "faults", "bringup"),
    "qcbrl_tools": ("tools", "fuzz", "experiments"),
}


def redirect(conftest: str) -> Any:
    """A ``pytest_configure`` hook for src/<package>/conftest.py (see the module docstring)."""
    package_dir = Path(conftest).resolve().parent
    folders = PACKAGE_TESTS[package_dir.name]

    def pytest_configure(config: Any) -> None:
        if [Path(a).resolve() for a in config.args] != [package_dir]:
            return  # test paths were given: run those
        config.args[:] = [str(TESTS / folder) for folder in folders]
        if not config.option.markexpr:
            config.option.markexpr = FAST

    return pytest_configure
