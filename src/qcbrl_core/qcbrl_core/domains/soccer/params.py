"""Typed HFO parameters (physics, skills, rules, starts) loaded from ``qcbrl_sim/data/hfo.yaml``.

Every section and key is optional: missing values keep the defaults below, unknown keys and
values of the wrong type are rejected with an error naming the offending key.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml


@dataclass(frozen=True)
class PhysicsParams:
    """Simulation timing: physics step and behaviour/rule control period (s)."""

    timestep: float = 0.04
    control_period: float = 0.2


@dataclass(frozen=True)
class BallParams:
    """Ball size (m), mass (kg), rolling friction (m; free ball: deceleration ~ 5/7 g mu / r)
    and linear drag (1/s; planar ball of the fast fidelity: speed decays as exp(-drag t))."""

    radius: float = 0.07
    mass: float = 0.15
    rolling_friction: float = 0.01
    drag: float = 0.6


@dataclass(frozen=True)
class PlayerParams:
    """Fast-fidelity player body and attacker mobility."""

    radius: float = 0.12
    height: float = 0.5
    speed: float = 0.8
    turn_rate: float = 4.0
    kickable_distance: float = 0.32


@dataclass(frozen=True)
class OffenseParams:
    """DRIBBLE and SHOOT skills of the offense agent, and how MOVE comes up to the ball
    (``approach_distance``: it stops this far from the ball's centre; 0 runs into it)."""

    dribble_power: float = 1.0
    dribble_time: float = 0.5
    dribble_dodge: float = 0.6
    dodge_distance: float = 1.5
    shot_power: float = 4.5
    shot_noise_angle: float = 0.35
    shot_noise_power: float = 0.10
    approach_distance: float = 0.0


@dataclass(frozen=True)
class GoalkeeperParams:
    """Scripted goalkeeper: speed, catch radius and positioning."""

    speed: float = 0.55
    catch_distance: float = 0.30
    guard_distance: float = 0.6
    rush_distance: float = 1.2


@dataclass(frozen=True)
class DefenderParams:
    """Scripted defender: speed and tackle radius; with ``mark_distance`` > 0 it marks the goal
    (stands that far in front of the ball on the ball-goal line, at least ``mark_goal_distance``
    from the goal centre) and goes for the ball within ``engage_distance``; 0 chases the ball."""

    speed: float = 0.45
    tackle_distance: float = 0.30
    mark_distance: float = 0.0
    mark_goal_distance: float = 1.0
    engage_distance: float = 0.8


@dataclass(frozen=True)
class RuleParams:
    """Episode limits (s) and the near-miss margin (m)."""

    untouched_limit: float = 8.0
    episode_limit: float = 40.0
    near_miss_margin: float = 0.5


@dataclass(frozen=True)
class StartParams:
    """Random starts like HFO's: ranges (m) for the ball and the defenders."""

    ball_x: tuple[float, float] = (0.3, 1.2)
    ball_y: tuple[float, float] = (-2.0, 2.0)
    offense_behind: float = 0.4
    keeper_jitter: float = 0.3
    defender_x: tuple[float, float] = (2.0, 3.6)
    defender_y: tuple[float, float] = (-1.5, 1.5)


@dataclass(frozen=True)
class HfoParams:
    """All HFO parameters, one section per YAML mapping."""

    physics: PhysicsParams = field(default_factory=PhysicsParams)
    ball: BallParams = field(default_factory=BallParams)
    player: PlayerParams = field(default_factory=PlayerParams)
    offense: OffenseParams = field(default_factory=OffenseParams)
    goalkeeper: GoalkeeperParams = field(default_factory=GoalkeeperParams)
    defender: DefenderParams = field(default_factory=DefenderParams)
    rules: RuleParams = field(default_factory=RuleParams)
    start: StartParams = field(default_factory=StartParams)


def _section(cls: type, values: Any, where: str) -> Any:
    if values is None:
        return cls()
    if not isinstance(values, dict):
        raise ValueError(f"{where}: expected a mapping, got {type(values).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    for key, value in values.items():
        if key not in fields:
            raise ValueError(f"{where}.{key}: unknown key (known: {', '.join(sorted(fields))})")
        default = getattr(cls(), key)
        if isinstance(default, tuple):
            if not (isinstance(value, list | tuple) and len(value) == 2):
                raise ValueError(f"{where}.{key}: expected a [low, high] pair, got {value!r}")
            low, high = (float(v) for v in value)
            if low > high:
                raise ValueError(f"{where}.{key}: low {low} > high {high}")
            kwargs[key] = (low, high)
        else:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{where}.{key}: expected a number, got {value!r}")
            if value < 0:
                raise ValueError(f"{where}.{key}: must be >= 0, got {value}")
            kwargs[key] = float(value)
    return cls(**kwargs)


def hfo_params_from_dict(data: dict[str, Any] | None) -> HfoParams:
    """Build :class:`HfoParams` from a mapping shaped like ``qcbrl_sim/data/hfo.yaml``.

    >>> hfo_params_from_dict({"ball": {"radius": 0.08}}).ball.radius
    0.08
    """
    data = data or {}
    if not isinstance(data, dict):
        raise ValueError("hfo parameters: expected a mapping at the top level")
    sections = typing.get_type_hints(HfoParams)  # section name -> its dataclass
    unknown = set(data) - set(sections)
    if unknown:
        raise ValueError(f"hfo parameters: unknown section(s) {sorted(unknown)}")
    params = HfoParams(**{k: _section(cls, data.get(k), k) for k, cls in sections.items()})
    if params.physics.timestep <= 0 or params.physics.control_period < params.physics.timestep:
        raise ValueError("physics: need 0 < timestep <= control_period")
    return params


def hfo_params_with(base: HfoParams, data: dict[str, Any] | None) -> HfoParams:
    """``base`` with the keys named in ``data`` (shaped like ``qcbrl_sim/data/hfo.yaml``) replaced.

    Keys and values are checked as in :func:`hfo_params_from_dict`; keys ``data`` does not name
    keep ``base``'s values (a fidelity's own values over the fast world's, e.g. the humanoid
    task's ``hfo`` section of qcbrl_sim/data/humanoid.yaml).

    >>> p = hfo_params_with(HfoParams(), {"rules": {"episode_limit": 60}})
    >>> p.rules.episode_limit, p.rules.untouched_limit
    (60.0, 8.0)
    """
    parsed = hfo_params_from_dict(data)
    out = base
    for name, values in (data or {}).items():
        section = getattr(parsed, name)
        keys = {k: getattr(section, k) for k in (values or {})}
        out = dataclasses.replace(out, **{name: dataclasses.replace(getattr(out, name), **keys)})
    if out.physics.timestep <= 0 or out.physics.control_period < out.physics.timestep:
        raise ValueError("physics: need 0 < timestep <= control_period")
    return out


def load_hfo_params(path: str | Path | None = None) -> HfoParams:
    """Load HFO parameters from ``path`` (YAML); ``None`` gives the defaults."""
    if path is None:
        return HfoParams()
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"hfo parameters file not found: {path}")
    with path.open(encoding="utf-8") as fh:
        return hfo_params_from_dict(yaml.safe_load(fh))
