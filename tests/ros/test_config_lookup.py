"""Configuration is found as package data (qcbrl_core.config.data_file) or an explicit path;
no module walks up from ``__file__`` to a repository folder."""

from __future__ import annotations

import importlib.resources
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"


def test_no_module_looks_for_files_by_walking_up_from_its_own_path() -> None:
    offenders = [
        f"{path.relative_to(SRC)}:{n}"
        for path in SRC.rglob("*.py")
        if "build" not in path.parts
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if re.search(r"Path\(__file__\)\S*\.(parents\[|parent\.parent)", line)
    ]
    assert not offenders, offenders


def _defaults() -> list[tuple[str, Path]]:
    from qcbrl_bringup import system
    from qcbrl_core import config
    from qcbrl_perception.config import default_config_path
    from qcbrl_sim import hfo_env, humanoid_players
    from qcbrl_sim_bridge import bridge

    return [
        ("qcbrl_core", config.DEFAULT_PATH),
        ("qcbrl_sim", hfo_env.DEFAULT_PARAMS_FILE),
        ("qcbrl_sim", humanoid_players.DEFAULT_CONFIG),
        ("qcbrl_sim_bridge", bridge.DEFAULT_CONFIG_FILE),
        ("qcbrl_perception", default_config_path()),
        ("qcbrl_bringup", system.LOCALHOST_UDP_PROFILE),
    ]


@pytest.mark.parametrize("index", range(6))
def test_every_default_file_is_its_packages_data(index: int) -> None:
    package, path = _defaults()[index]
    assert path is not None and path.is_file(), path
    root = Path(str(importlib.resources.files(package)))
    assert root in path.parents, (package, path)
    setup = (SRC / package / "setup.py").read_text(encoding="utf-8")
    assert "package_data={PACKAGE: [" in setup and '"data/' in setup, package


def test_qcbrl_system_gives_each_node_its_packages_parameter_file(tmp_path) -> None:
    import argparse

    from qcbrl_bringup import system

    args = argparse.Namespace(
        fidelity="humanoid",
        scenario="1v2",
        seed=0,
        camera_rate=10.0,
        method="qcbrl",
        world_state_timeout=10.0,
        state="perception",
    )
    specs = system.node_specs(args, tmp_path / "cb.sqlite")
    for spec in specs:
        package = spec.module.split(".")[0]
        assert Path(spec.params_file).is_file(), spec
        assert (
            Path(spec.params_file).parent == Path(str(importlib.resources.files(package))) / "data"
        )
