"""qcbrl_core as a library: its wheel declares every third-party package its code imports."""

import ast
import shutil
import subprocess
import sys
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "src" / "qcbrl_core"
#: Import name -> distribution name where they differ.
DISTRIBUTIONS = {"yaml": "pyyaml"}


def imported_top_level(package: Path) -> set[str]:
    """Top-level names of every module imported anywhere in ``package`` (not relative ones)."""
    names: set[str] = set()
    for path in package.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names


@pytest.mark.slow  # pip builds a wheel
def test_wheel_declares_what_the_code_imports(tmp_path):
    source = tmp_path / "qcbrl_core"  # a copy: the build leaves build/ beside setup.py
    shutil.copytree(PACKAGE, source, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
        + ["--disable-pip-version-check", "-w", str(tmp_path), str(source)],
        check=True,
    )
    (wheel,) = tmp_path.glob("qcbrl_core-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        meta_name = next(n for n in zf.namelist() if n.endswith(".dist-info/METADATA"))
        meta = Parser().parsestr(zf.read(meta_name).decode())
    required, extras = set(), set()
    for req in meta.get_all("Requires-Dist") or []:
        name = req.split(";")[0].split("[")[0].split(">")[0].split("=")[0].strip().lower()
        (extras if "extra ==" in req else required).add(name)
    assert {"numpy", "scipy", "pyyaml", "tqdm"} <= required
    third_party = {
        DISTRIBUTIONS.get(n, n).lower()
        for n in imported_top_level(PACKAGE / "qcbrl_core")
        if n not in sys.stdlib_module_names and n != "qcbrl_core"
    }
    assert third_party, "the scan found no imports"
    missing = third_party - required - extras
    assert not missing, f"imported but not declared in setup.py: {sorted(missing)}"
    # The optional ones are the extras: gymnasium (qcbrl_core.gym_envs) and ray (--backend ray).
    assert {"gymnasium", "ray"} <= extras and not {"gymnasium", "ray"} & required
    assert "qcbrl = qcbrl_core.cli:main" in zf_entry_points(wheel)


def zf_entry_points(wheel: Path) -> str:
    """The wheel's entry_points.txt."""
    with zipfile.ZipFile(wheel) as zf:
        name = next(n for n in zf.namelist() if n.endswith(".dist-info/entry_points.txt"))
        return zf.read(name).decode()
