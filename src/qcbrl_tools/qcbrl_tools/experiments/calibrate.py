"""``qcbrl calibrate hfo``: a grid over HFO world parameters, run with the non-CBR methods only.

The calibration rule of docs/results/hfo.md: the world is fitted to the paper's non-CBR
references (the RL baseline's goal shares, random actions clearly below it) with only ``rl`` and
``random`` run, so that no QCBRL result can steer the world. Every ``--param SECTION.KEY
--values V1,V2,...`` pair adds one axis to the grid (their product is run); every grid point
runs ``--trials`` trials of each method with the seeds of ``qcbrl experiment hfo`` (trial ``i``
of every point and method gets the same seed), all points in one batch of trials, in worker
processes or as Ray tasks (``--backend ray [--address ADDR]``).

Writes ``calibration.md`` (one row per grid point: RL's goals, captured / out of bounds / out of
time, random's goals, RL's decisions per episode, the table docs/results/hfo.md shows) and
``calibration.json`` (every point's per-method summary) to ``--out``.

Example::

    qcbrl calibrate hfo --scenario 1v0 --param offense.shot_noise_angle \\
        --values 0.15,0.18,0.21 --trials 8 --episodes 1000 --seed 7 --out /tmp/cal
"""

from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from qcbrl_core.domains.soccer.params import HfoParams, hfo_params_with
from qcbrl_core.experiments.runner import (
    TrialSpec,
    add_backend_arguments,
    check_backend_arguments,
    default_jobs,
    make_specs,
    write_summary_json,
)
from qcbrl_sim.scenarios import SCENARIOS
from qcbrl_tools.experiments.hfo import run_hfo_trials, summarise, trial_params

#: The methods a calibration may run: the paper's non-CBR references.
CALIBRATION_METHODS = ("rl", "random")

Point = tuple[tuple[str, float], ...]


def parse_axes(params: Sequence[str], values: Sequence[str]) -> list[tuple[str, list[float]]]:
    """``--param``/``--values`` pairs as ``(name, values)`` axes, each checked on HfoParams.

    >>> parse_axes(["offense.shot_power"], ["4,4.5"])
    [('offense.shot_power', [4.0, 4.5])]

    Raises:
        ValueError: Unpaired options, a name that is not ``SECTION.KEY`` of
            qcbrl_sim/data/hfo.yaml, a value that is not a number or that the parameter rejects.
    """
    if len(params) != len(values):
        raise ValueError(
            f"every --param needs one --values (got {len(params)} --param, {len(values)} --values)"
        )
    axes: list[tuple[str, list[float]]] = []
    for name, text in zip(params, values, strict=True):
        section, _, key = name.partition(".")
        if not key:
            raise ValueError(f"--param {name!r}: expected SECTION.KEY, e.g. offense.shot_power")
        try:
            nums = [float(v) for v in text.split(",") if v.strip()]
        except ValueError:
            raise ValueError(f"--values {text!r}: expected comma-separated numbers") from None
        if not nums:
            raise ValueError(f"--values {text!r}: no value")
        if name in (a for a, _ in axes):
            raise ValueError(f"--param {name!r} given twice")
        default = getattr(getattr(HfoParams(), section, None), key, None)
        if isinstance(default, tuple):
            raise ValueError(f"--param {name!r}: only single numbers can be swept, not ranges")
        for v in nums:
            hfo_params_with(HfoParams(), {section: {key: v}})  # raises on a bad name or value
        axes.append((name, nums))
    return axes


def grid_points(axes: Sequence[tuple[str, Sequence[float]]]) -> list[Point]:
    """The product of the axes, the first axis slowest.

    >>> grid_points([("a.x", [1.0, 2.0]), ("b.y", [3.0])])
    [(('a.x', 1.0), ('b.y', 3.0)), (('a.x', 2.0), ('b.y', 3.0))]
    """
    names = [n for n, _ in axes]
    return [
        tuple(zip(names, combo, strict=True)) for combo in itertools.product(*(v for _, v in axes))
    ]


def overrides(point: Point) -> dict[str, dict[str, float]]:
    """A grid point as an hfo.yaml-shaped mapping of the values it replaces."""
    out: dict[str, dict[str, float]] = {}
    for name, value in point:
        section, _, key = name.partition(".")
        out.setdefault(section, {})[key] = value
    return out


def label(point: Point) -> str:
    """``name=value,...`` of a grid point."""
    return ",".join(f"{n}={v:g}" for n, v in point)


def run_calibration(
    scenario: str,
    axes: Sequence[tuple[str, Sequence[float]]],
    methods: Sequence[str],
    trials: int,
    episodes: int,
    seed: int,
    jobs: int | None = None,
    hfo_params: str | None = None,
    config: str | None = None,
    progress: bool = True,
    backend: str = "processes",
    address: str | None = None,
) -> dict[str, Any]:
    """Run every grid point's trials in one batch; per point, :func:`summarise` of its trials."""
    bad = [m for m in methods if m not in CALIBRATION_METHODS]
    if bad:
        raise ValueError(
            f"calibration runs the non-CBR methods only {CALIBRATION_METHODS}, got {bad}"
        )
    points = grid_points(axes)
    base = trial_params(scenario, episodes, "fast", config, hfo_params)
    specs: list[TrialSpec] = []
    for i, point in enumerate(points):
        for m in methods:
            params = {**base, "method": m, "hfo_overrides": overrides(point)}
            specs += make_specs(f"{i}/{m}", seed, trials, params)
    desc = f"calibrate HFO {scenario}"
    results, wall = run_hfo_trials(specs, jobs, desc, progress, backend, address)
    rows = []
    for i, point in enumerate(points):
        mine = [r for r in results if r["group"].split("/")[0] == str(i)]
        rows.append({"point": dict(point), "label": label(point), **summarise(mine, methods)})
    return {
        "scenario": scenario,
        "axes": [{"param": n, "values": list(v)} for n, v in axes],
        "methods": list(methods),
        "trials": trials,
        "episodes": episodes,
        "seed": seed,
        "jobs": jobs or default_jobs(),
        "backend": backend,
        "wall_s": wall,
        "points": rows,
    }


def _share(col: dict[str, float] | None, std: bool = False) -> str:
    if col is None:
        return "–"
    return f"{col['mean']:.3f} ± {col['std']:.3f}" if std else f"{col['mean']:.3f}"


def markdown(result: dict[str, Any]) -> str:
    """The calibration table: one row per grid point (as in docs/results/hfo.md)."""
    names = [a["param"] for a in result["axes"]]
    methods = result["methods"]
    first = methods[0]
    head = [f"`{n}`" for n in names]
    head += [f"{first} goals", f"{first} captured / out / time"]
    head += [f"{m} goals" for m in methods[1:]]
    head += [f"{first} dur"]
    lines = [
        f"HFO {result['scenario']}, {result['trials']} trials x {result['episodes']} episodes "
        f"per point and method, seed {result['seed']} (dur = decisions per episode)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for row in result["points"]:
        ms = row["methods"]
        f = ms[first]
        cells = [f"{row['point'][n]:g}" for n in names]
        cells.append(_share(f["goals"], std=True))
        cells.append(" / ".join(_share(f[c]) for c in ("captured", "out_of_bounds", "out_of_time")))
        cells += [_share(ms[m]["goals"], std=True) for m in methods[1:]]
        cells.append(f"{f['duration']['mean']:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _parse(argv: Sequence[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="qcbrl calibrate hfo", description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="1v1", choices=sorted(SCENARIOS))
    ap.add_argument("--param", action="append", default=[], help="SECTION.KEY of hfo.yaml")
    ap.add_argument("--values", action="append", default=[], help="comma-separated values")
    ap.add_argument("--methods", default="rl,random", help="rl and/or random")
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    ap.add_argument("--hfo-params", default=None, help="hfo.yaml (default: the repository's)")
    ap.add_argument("--config", default=None, help="qcbrl.yaml (default: the repository's)")
    ap.add_argument("--no-progress", action="store_true")
    add_backend_arguments(ap)
    args = ap.parse_args(list(argv))
    check_backend_arguments(ap, args)
    if not args.param:
        ap.error("give at least one --param SECTION.KEY --values V1,V2,...")
    if args.trials < 2 or args.episodes < 1:
        ap.error("need --trials >= 2 and --episodes >= 1")
    if args.jobs is not None and args.jobs < 1:
        ap.error("--jobs must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``qcbrl calibrate hfo``."""
    args = _parse(sys.argv[1:] if argv is None else argv)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    try:
        axes = parse_axes(args.param, args.values)
        result = run_calibration(
            args.scenario,
            axes,
            methods,
            args.trials,
            args.episodes,
            args.seed,
            args.jobs,
            args.hfo_params,
            args.config,
            not args.no_progress,
            args.backend,
            args.address,
        )
    except (ValueError, FileNotFoundError, ConnectionError) as exc:
        print(f"qcbrl calibrate hfo: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    write_summary_json(args.out / "calibration.json", result)
    table = markdown(result)
    (args.out / "calibration.md").write_text(table, encoding="utf-8")
    print(table, end="")
    print(f"wall {result['wall_s']:.1f} s -> {args.out}/calibration.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
