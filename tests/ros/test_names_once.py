"""Topic and service names are declared once (qcbrl_ros.names): no other module spells them."""

from __future__ import annotations

import ast
from pathlib import Path

from qcbrl_ros import names

SRC = Path(__file__).resolve().parents[2] / "src"
NAMES = {v for k, v in vars(names).items() if k.isupper() and "/" in v}
#: Left to the bag tools' own constants (another change reorganises them).
EXEMPT = {"qcbrl_ros/qcbrl_ros/names.py", "qcbrl_tools/qcbrl_tools/bags/replay.py"}


def _literals(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
        and node.body
        and isinstance(node.body[0], ast.Expr)
        and isinstance(node.body[0].value, ast.Constant)
    }
    return [
        (node.lineno, node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant)
        and isinstance(node.value, str)
        and node.value.lstrip("/") in {n.lstrip("/") for n in NAMES}
        and id(node) not in docstrings
    ]


def test_no_module_spells_a_topic_or_service_name() -> None:
    found = [
        f"{path.relative_to(SRC)}:{line}: {value!r}"
        for path in sorted(SRC.rglob("*.py"))
        if "build" not in path.parts and str(path.relative_to(SRC)) not in EXEMPT
        for line, value in _literals(path)
    ]
    assert not found, "\n".join(found)
