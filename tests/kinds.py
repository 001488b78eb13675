"""Which kind of test an item is, for the automatic pytest markers (see tests/conftest.py).

A test is ``ros`` when what it runs imports rclpy, the generated messages (qcbrl_interfaces) or
the ROS test helpers (tests/ros_testing.py), ``mujoco`` when it imports MuJoCo, ``fault`` when
it lives in tests/faults/ (fault injection), and ``unit`` when it is none of these.

"What it runs" is found statically, with :mod:`ast`: the test module's top-level imports, the
imports inside the test function (or method) and inside every fixture it uses (defined under
tests/), followed transitively through the top-level imports of the test helpers (tests/...)
and of qcbrl's own modules (src/*/<package>/...). Imports inside a library function are lazy
and not followed: a test reaching rclpy only through one takes a fixture (``ros_context``) or
lives in a ``ros`` folder (:data:`DIR_KINDS`).

``slow`` is never inferred: slow tests carry an explicit ``@pytest.mark.slow``.
"""

from __future__ import annotations

import ast
import inspect
from collections.abc import Iterable
from functools import cache
from pathlib import Path

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
SRC = ROOT / "src"

#: Imported module (or package prefix) -> the kind of test it makes (tests/ros_testing.py: the
#: spin helpers and the private domain id of tests that start nodes or processes on a graph).
TARGETS = {"rclpy": "ros", "qcbrl_interfaces": "ros", "ros_testing": "ros", "mujoco": "mujoco"}
#: Kinds given by the folder under tests/ (whatever the imports say).
DIR_KINDS = {"faults": {"fault"}, "nodes": {"ros"}, "interfaces": {"ros"}}
#: The inferred kinds; ``unit`` is given when none of these applies.
ENVIRONMENT_KINDS = ("ros", "mujoco", "fault")


def _imports(nodes: Iterable[ast.stmt], package: str, top_level_only: bool) -> set[str]:
    """Module names imported by ``nodes`` (``from a import b`` gives ``a`` and ``a.b``).

    ``package`` resolves relative imports. With ``top_level_only`` the bodies of functions and
    classes are skipped (their imports run only when called), and so are ``if TYPE_CHECKING:``
    blocks.
    """
    out: set[str] = set()
    stack: list[ast.AST] = list(nodes)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names if a.name != "*")
        elif top_level_only and isinstance(
            node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef | ast.Lambda
        ):
            continue
        elif (
            top_level_only
            and isinstance(node, ast.If)
            and "TYPE_CHECKING" in ast.unparse(node.test)
        ):
            stack.extend(node.orelse)
        else:
            stack.extend(c for c in ast.iter_child_nodes(node) if isinstance(c, _BLOCKS))
    return out


_BLOCKS = (ast.stmt, ast.excepthandler, ast.match_case)


@cache
def _parse(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


@cache
def _module_file(name: str) -> Path | None:
    """The source file of a qcbrl module or a test helper, or None (third-party, missing)."""
    parts = name.split(".")
    roots = [TESTS]
    if parts[0].startswith("qcbrl_"):
        roots.insert(0, SRC / parts[0])
    for root in roots:
        base = root.joinpath(*parts)
        for candidate in (base.with_suffix(".py"), base / "__init__.py"):
            if candidate.is_file():
                return candidate
    return None


def _package_of(name: str, path: Path) -> str:
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


@cache
def _direct(name: str) -> tuple[frozenset[str], frozenset[str]]:
    """The kinds module ``name`` is itself, and the modules it (and its packages) import."""
    kinds = frozenset(kind for target, kind in TARGETS.items() if name.split(".")[0] == target)
    path = _module_file(name)
    if path is None:
        return kinds, frozenset()
    parents = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 1)}
    imported = parents | _imports(_parse(path).body, _package_of(name, path), True)
    return kinds, frozenset(imported - {name, ""})


@cache
def reached(name: str) -> frozenset[str]:
    """The kinds (``ros``, ``mujoco``) that importing module ``name`` leads to."""
    kinds: set[str] = set()
    seen, todo = {name}, [name]
    while todo:
        own, imported = _direct(todo.pop())
        kinds |= own
        todo += [m for m in imported if m not in seen]
        seen.update(imported)
    return frozenset(kinds)


def _kinds_of_imports(names: Iterable[str]) -> set[str]:
    kinds: set[str] = set()
    for name in names:
        kinds |= reached(name)
    return kinds


def _function_node(tree: ast.Module, qualname: str) -> ast.AST | None:
    """The ``def`` (or class) named ``qualname`` (``Class.method``) in ``tree``."""
    scope: ast.AST = tree
    for part in qualname.split("."):
        found = next(
            (
                n
                for n in ast.iter_child_nodes(scope)
                if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef)
                and n.name == part
            ),
            None,
        )
        if found is None:
            return None
        scope = found
    return scope


@cache
def _body_kinds(func: object) -> frozenset[str]:
    """Kinds reached by the imports inside a test or fixture function defined under tests/
    (cached: a fixture serves many tests, a parametrised test function many items)."""
    try:
        path = Path(inspect.getsourcefile(func) or "").resolve()  # type: ignore[arg-type]
    except TypeError:
        return frozenset()
    if TESTS not in path.parents:
        return frozenset()
    node = _function_node(_parse(path), getattr(func, "__qualname__", ""))
    if node is None:
        return frozenset()
    return frozenset(_kinds_of_imports(_imports([node], _test_package(path), False)))


@cache
def _module_kinds(path: Path) -> frozenset[str]:
    """Kinds reached by the top-level imports of the test module at ``path``."""
    return frozenset(_kinds_of_imports(_imports(_parse(path).body, _test_package(path), True)))


def _test_package(path: Path) -> str:
    return ".".join(path.relative_to(TESTS).parent.parts)


def kinds(path: Path, func: object, fixtures: Iterable[object]) -> set[str]:
    """The kinds of one test: its folder's, and those its imports and fixtures reach."""
    path = path.resolve()
    out: set[str] = set()
    rel = path.relative_to(TESTS).parts if TESTS in path.parents else ()
    if len(rel) > 1:
        out |= DIR_KINDS.get(rel[0], set())
    out |= _module_kinds(path)
    for f in (func, *fixtures):
        if f is not None:
            out |= _body_kinds(f)
    return out
