"""Load qcbrl.yaml (``yaml.safe_load``) into typed, validated dataclasses.

The default file is this package's data (``qcbrl_core/data/qcbrl.yaml``, found with
:func:`data_file`, so it is found in an installed package too); any other path can be given.

Every key is optional (the defaults are the paper's values); an unknown key or a value of the
wrong type raises :class:`ConfigError` naming the key, e.g. ``hfo.agent.gamma``.

Example:
    >>> cfg = load_config_text("hfo: {agent: {gamma: 0.5}}")
    >>> cfg.hfo.agent.gamma, cfg.hfo.rewards.failure, cfg.gridworld.agent.gamma
    (0.5, -500.0, 0.9)
    >>> load_config_text("hfo: {rewards: {step: fast}}")
    Traceback (most recent call last):
    ...
    qcbrl_core.config.ConfigError: hfo.rewards.step: expected a number, got str 'fast'
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .agents.base import PRESETS, AgentParams
from .qualitative.eopra import EopraConfig


def data_file(package: str, name: str) -> Path:
    """The path of ``data/<name>`` shipped inside the Python package ``package``.

    Packages keep their default configuration as package data (``setup.py`` ``package_data``),
    so it is found the same way in a source checkout, an editable and a normal install; nothing
    walks up from ``__file__``. The file may not exist (the caller says what then).

    >>> data_file("qcbrl_core", "qcbrl.yaml").name
    'qcbrl.yaml'
    """
    return Path(str(importlib.resources.files(package).joinpath("data", name)))


DEFAULT_PATH = data_file("qcbrl_core", "qcbrl.yaml")


class ConfigError(ValueError):
    """A configuration file or value is invalid; the message names the key."""


@dataclass(frozen=True)
class Rewards:
    """Reward function of a domain: end of a successful / unsuccessful episode, each action."""

    success: float = 100.0
    failure: float = -500.0
    step: float = -0.1


@dataclass(frozen=True)
class DomainConfig:
    """Agent parameters and rewards of one domain."""

    agent: AgentParams = field(default_factory=lambda: PRESETS["hfo"])
    rewards: Rewards = field(default_factory=Rewards)


def _gridworld() -> DomainConfig:
    return DomainConfig(PRESETS["gridworld"], Rewards(100.0, -100.0, 0.0))


@dataclass(frozen=True)
class QcbrlConfig:
    """The whole file: ``eopra``, ``hfo`` and ``gridworld`` sections."""

    eopra: EopraConfig = field(default_factory=EopraConfig)
    hfo: DomainConfig = field(default_factory=DomainConfig)
    gridworld: DomainConfig = field(default_factory=_gridworld)


_EOPRA_KEYS = {
    "m": int,
    "n": int,
    "elevation": float,
    "distance_boundaries": tuple[float, ...],
    "orientation_edges_deg": tuple[float, ...],
    "distance_names": tuple[str, ...],
    "orientation_names": tuple[str, ...],
}


def _coerce(value: Any, tp: Any, key: str) -> Any:
    origin = typing.get_origin(tp)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number, got {type(value).__name__} {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer, got {type(value).__name__} {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {type(value).__name__} {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, list):
            raise ConfigError(f"{key}: expected a list, got {type(value).__name__} {value!r}")
        item = typing.get_args(tp)[0]
        return tuple(_coerce(v, item, f"{key}[{i}]") for i, v in enumerate(value))
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return _build(tp, value, key)
    raise ConfigError(f"{key}: unsupported type {tp!r}")


def _build(cls: type, data: Any, key: str, base: Any = None) -> Any:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{key or 'file'}: expected a mapping, got {type(data).__name__}")
    if cls is EopraConfig:
        hints = _EOPRA_KEYS
    else:
        hints = typing.get_type_hints(cls)
        hints = {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}
    prefix = f"{key}." if key else ""
    for k in data:
        if k not in hints:
            raise ConfigError(f"{prefix}{k}: unknown key (known: {', '.join(sorted(hints))})")
    base = base if base is not None else cls()
    kwargs = {}
    for k, v in data.items():
        sub_base = getattr(base, k)
        tp = hints[k]
        if isinstance(tp, type) and dataclasses.is_dataclass(tp):
            kwargs[k] = _build(tp, v, f"{prefix}{k}", sub_base)
        else:
            kwargs[k] = _coerce(v, tp, f"{prefix}{k}")
    try:
        return dataclasses.replace(base, **kwargs)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"{key or 'file'}: {exc}") from exc


def parse_yaml(text: str, source: str = "<text>") -> Any:
    """``yaml.safe_load`` of ``text``, every failure a :class:`ConfigError` naming ``source``.

    >>> parse_yaml("a: [1, 2]")
    {'a': [1, 2]}
    >>> parse_yaml("a: [1", "x.yaml")
    Traceback (most recent call last):
    ...
    qcbrl_core.config.ConfigError: x.yaml: invalid YAML: ...
    """
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: invalid YAML: {exc}") from exc
    except RecursionError:
        raise ConfigError(f"{source}: invalid YAML: nested too deeply") from None


def read_yaml(path: str | Path) -> Any:
    """Read and parse a YAML file safely; a missing, unreadable or invalid file is a ConfigError."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read {p}: {exc}") from exc
    return parse_yaml(text, str(p))


def load_config_text(text: str, source: str = "<text>") -> QcbrlConfig:
    """Parse YAML text into a :class:`QcbrlConfig`.

    Raises:
        ConfigError: Invalid YAML, unknown key or wrong type (the message names the key).
    """
    return _build(QcbrlConfig, parse_yaml(text, source), "")


def load_config(path: str | Path | None = None) -> QcbrlConfig:
    """Load a QCBRL config file (default: the repository's qcbrl_core/data/qcbrl.yaml).

    Raises:
        ConfigError: The file is missing or invalid.
    """
    p = Path(path) if path is not None else DEFAULT_PATH
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read config file {p}: {exc}") from exc
    return load_config_text(text, str(p))
