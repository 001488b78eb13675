"""Node parameters as one schema: each declared once, validated the same way everywhere.

A :class:`Param` holds a parameter's name, default (its type is the parameter's type),
description and range or choices; a :class:`Schema` is a node's parameters. The schema

- gives the rclpy ``ParameterDescriptor`` s (type, description, range, choices, read-only), so
  ``ros2 param describe`` shows them (:meth:`Param.descriptor`);
- validates at start-up (:meth:`Schema.declare`: every override from a ``--params-file``, ``-p``
  or ``parameter_overrides``, and unknown names, with the close known names suggested) and on
  ``set_parameters`` (a callback that rejects a bad value with the reason);
- validates plain mappings the same way for code that reads parameter files without ROS
  (:meth:`Schema.check_all`).

Types: a ``double`` parameter accepts an integer and converts it (``episode_limit: 40`` is
40.0, as a YAML or ``-p`` user means it); an ``integer`` parameter accepts only integers (2.5
is an error, not silently 2); ``bool`` and ``string`` parameters accept only their type.
Doubles must be finite.

This module imports no rclpy at module level (node packages' cores use :class:`Param`); the
ROS parts are imported inside :meth:`Param.descriptor` and :meth:`Schema.declare`.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from qcbrl_core.config import ConfigError, read_yaml

ParamValue = bool | int | float | str

#: Parameters every rclpy node may be given without declaring them itself.
ROS_OWN_PREFIXES = ("qos_overrides.",)


class ParamError(ValueError):
    """A parameter value (or name) that cannot be used; the message names the parameter.

    ``name`` is the parameter (None for a problem of several together), ``problem`` what is
    wrong; ``str()`` is ``"parameter 'name': problem"``.
    """

    def __init__(self, name: str | None, problem: str) -> None:
        self.name = name
        self.problem = problem
        super().__init__(f"parameter {name!r}: {problem}" if name else problem)


class ParamsFileError(ValueError):
    """A ``--params-file`` that is missing, unreadable or not a ROS 2 parameter file."""


@dataclass(frozen=True)
class Param:
    """One node parameter: name, default (whose type is the parameter's), meaning, allowed values.

    >>> Param("epsilon", 0.1, "exploration rate", 0.0, 1.0).check(1)
    1.0
    >>> Param("epsilon", 0.1, "exploration rate", 0.0, 1.0).check("high")
    Traceback (most recent call last):
    ...
    qcbrl_ros.params.ParamError: parameter 'epsilon': must be a double, got 'high' (a string)
    """

    name: str
    default: ParamValue
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.default, bool | int | float | str):
            raise TypeError(f"parameter {self.name}: unsupported default {self.default!r}")
        if (self.low is not None or self.high is not None) and self.kind not in (int, float):
            raise TypeError(f"parameter {self.name}: a range needs a numeric default")
        if self.choices and self.kind is not str:
            raise TypeError(f"parameter {self.name}: choices need a string default")
        self.check(self.default)

    @property
    def kind(self) -> type:
        """The parameter's Python type: bool, int, float or str."""
        return type(self.default)

    @property
    def type_name(self) -> str:
        """The ROS name of the type (bool, integer, double, string)."""
        return {bool: "bool", int: "integer", float: "double", str: "string"}[self.kind]

    def check(self, value: Any) -> ParamValue:
        """``value`` in the parameter's type (an int for a double converted), or ParamError."""
        kind = self.kind
        got = f"got {value!r} ({_a(_type_name(value))})"
        if kind is bool:
            if not isinstance(value, bool):
                raise ParamError(self.name, f"must be a bool (true or false), {got}")
            return value
        if kind is str:
            if not isinstance(value, str):
                raise ParamError(self.name, f"must be a string, {got}")
            if self.choices and value not in self.choices:
                raise ParamError(
                    self.name, f"must be one of {', '.join(self.choices)}, got {value!r}"
                )
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParamError(self.name, f"must be {_a(self.type_name)}, {got}")
        if kind is int and not isinstance(value, int):
            raise ParamError(self.name, f"must be an integer, {got}")
        number: int | float = kind(value)
        if kind is float and not math.isfinite(number):
            raise ParamError(self.name, f"must be finite, got {value!r}")
        if (self.low is not None and number < self.low) or (
            self.high is not None and number > self.high
        ):
            raise ParamError(self.name, f"{value!r} is outside [{self.low:g}, {self.high:g}]")
        return number

    def descriptor(self) -> Any:
        """The rclpy ``ParameterDescriptor``: type, description, range or choices, read-only."""
        from rcl_interfaces.msg import (
            FloatingPointRange,
            IntegerRange,
            ParameterDescriptor,
            ParameterType,
        )

        ros_type = {
            bool: ParameterType.PARAMETER_BOOL,
            int: ParameterType.PARAMETER_INTEGER,
            float: ParameterType.PARAMETER_DOUBLE,
            str: ParameterType.PARAMETER_STRING,
        }[self.kind]
        d = ParameterDescriptor(
            name=self.name, type=ros_type, description=self.description, read_only=self.read_only
        )
        if self.choices:
            d.additional_constraints = "one of: " + ", ".join(self.choices)
        if self.low is not None and self.high is not None:
            if self.kind is int:
                d.integer_range = [
                    IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)
                ]
            else:
                d.floating_point_range = [
                    FloatingPointRange(
                        from_value=float(self.low), to_value=float(self.high), step=0.0
                    )
                ]
        return d


def _a(noun: str) -> str:
    return ("an " if noun[:1] in "aeiou" else "a ") + noun


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "double"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list | tuple):
        return "list"
    if value is None:
        return "null"
    return type(value).__name__


class Schema:
    """The parameters of one node, each declared once (see the module docstring)."""

    def __init__(self, node_name: str, params: Iterable[Param]) -> None:
        self.node_name = node_name
        self.params: tuple[Param, ...] = tuple(params)
        self._by_name = {p.name: p for p in self.params}
        if len(self._by_name) != len(self.params):
            raise ValueError(f"{node_name}: a parameter is declared twice")

    def __iter__(self):
        return iter(self.params)

    def __getitem__(self, name: str) -> Param:
        return self._by_name[name]

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    @property
    def names(self) -> tuple[str, ...]:
        """The parameter names in declaration order."""
        return tuple(self._by_name)

    def defaults(self) -> dict[str, ParamValue]:
        """The default of every parameter, by name."""
        return {p.name: p.default for p in self.params}

    def with_defaults(self, values: Mapping[str, Any]) -> Schema:
        """This schema with other defaults (each checked: unknown names are errors)."""
        new = {name: self.check(name, v) for name, v in values.items()}
        return Schema(
            self.node_name,
            (replace(p, default=new[p.name]) if p.name in new else p for p in self.params),
        )

    def unknown(self, name: str) -> ParamError:
        """The error for a name this node does not have, with the close known names."""
        close = difflib.get_close_matches(name, self.names, n=3, cutoff=0.6)
        if close:
            hint = "did you mean " + " or ".join(repr(c) for c in close) + "?"
        else:
            hint = "known: " + ", ".join(self.names)
        return ParamError(name, f"unknown parameter of {self.node_name} ({hint})")

    def check(self, name: str, value: Any) -> ParamValue:
        """``value`` checked against the parameter ``name`` (unknown names are errors)."""
        param = self._by_name.get(name)
        if param is None:
            raise self.unknown(name)
        return param.check(value)

    def check_all(self, values: Mapping[str, Any]) -> dict[str, ParamValue]:
        """Every parameter's value: the defaults, replaced by the checked ``values``."""
        merged = self.defaults()
        for name, value in values.items():
            merged[name] = self.check(name, value)
        return merged

    def declare(self, node: Any) -> dict[str, ParamValue]:
        """Declare every parameter on an rclpy ``node``; return the checked values.

        The node's overrides (``--params-file``, ``-p``, ``parameter_overrides``) are checked
        first: an unknown name, a wrong type or an out-of-range value raises ParamError before
        rclpy sees it (an int for a double is converted). A callback then checks every
        ``set_parameters`` the same way and rejects a bad value with the reason.
        """
        from rclpy.parameter import Parameter

        overrides: dict[str, Any] = getattr(node, "_parameter_overrides", {})
        for name in list(overrides):
            if name in self._by_name or name.startswith(ROS_OWN_PREFIXES):
                continue
            if not node.has_parameter(name):  # use_sim_time and the like are declared already
                raise self.unknown(name)
        values: dict[str, ParamValue] = {}
        for p in self.params:
            if p.name in overrides:
                given = overrides[p.name].value
                value = p.check(given)
                if type(given) is not type(value):
                    overrides[p.name] = Parameter(p.name, value=value)
            values[p.name] = node.declare_parameter(p.name, p.default, p.descriptor()).value
        node.add_on_set_parameters_callback(self._on_set)
        return values

    def _on_set(self, parameters: Sequence[Any]) -> Any:
        from rcl_interfaces.msg import SetParametersResult

        for prm in parameters:
            if prm.name not in self._by_name:
                continue  # rclpy's own (use_sim_time) or undeclared (rclpy rejects those)
            try:
                self.check(prm.name, prm.value)
            except ParamError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)


# -- parameter files ------------------------------------------------------------------------------
def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested parameter mappings as dotted names, the way rcl reads them.

    >>> flatten({"ball": {"radius": 0.1}, "seed": 3})
    {'ball.radius': 0.1, 'seed': 3}
    """
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def read_params_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """The ``ros__parameters`` of every node section of a ROS 2 parameter file.

    Raises:
        ParamsFileError: missing or unreadable file, invalid YAML, or not the layout
            ``<node or /**>: {ros__parameters: {...}}`` (the message names the file).
    """
    p = Path(path)
    if not p.is_file():
        raise ParamsFileError(f"parameter file {p} not found")
    try:
        data = read_yaml(p)
    except ConfigError as exc:
        raise ParamsFileError(_one_line(p, exc)) from None
    except RecursionError:
        raise ParamsFileError(f"{p}: nested too deeply to be a parameter file") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ParamsFileError(f"{p}: expected a mapping of node names at the top level")
    sections: dict[str, dict[str, Any]] = {}
    for key, section in data.items():
        if (
            not isinstance(key, str)
            or not isinstance(section, dict)
            or "ros__parameters" not in section
            or not isinstance(section["ros__parameters"], dict | type(None))
        ):
            raise ParamsFileError(f"{p}: {key}: expected 'ros__parameters: {{...}}'")
        params = section["ros__parameters"] or {}
        for name, value in flatten(params).items():
            problem = _rcl_value_problem(value)
            if problem:
                raise ParamsFileError(f"{p}: {key}: parameter {name!r}: {problem}")
        sections[key] = params
    return sections


def _rcl_value_problem(value: Any) -> str | None:
    """Why rcl's parameter-file parser would refuse ``value`` (None if it takes it)."""
    scalars = (bool, int, float, str)
    if isinstance(value, list):
        kinds = {type(v) for v in value}
        if not kinds <= set(scalars):
            return "a list may hold only bools, integers, doubles or strings"
        if len(kinds) > 1:
            return f"a list must hold values of one type, got {value!r}"
        return None
    if not isinstance(value, scalars):
        return f"no value (or an unsupported one: {value!r})"
    return None


def _one_line(path: Path, exc: ConfigError) -> str:
    """A YAML error in one line: where (line, column) and what."""
    cause = exc.__cause__
    mark = getattr(cause, "problem_mark", None)
    if mark is not None:
        problem = getattr(cause, "problem", None) or "syntax error"
        return f"{path}: invalid YAML at line {mark.line + 1}, column {mark.column + 1}: {problem}"
    return " ".join(str(exc).split())


def load_params_file(path: str | Path, node_name: str) -> dict[str, Any]:
    """The ``ros__parameters`` of ``node_name`` (``/**``, ``node``, ``/node``, merged) in a file.

    Raises:
        ParamsFileError: see :func:`read_params_file`.
    """
    sections = read_params_file(path)
    values: dict[str, Any] = {}
    for key in ("/**", node_name, "/" + node_name):
        values.update(sections.get(key, {}))
    return values


def params_files(args: Sequence[str]) -> list[str]:
    """The paths given with ``--params-file`` in ROS arguments."""
    return [args[i + 1] for i in range(len(args) - 1) if args[i] == "--params-file"]
