"""Run independent trials over the CPU cores with a progress bar, and write result files.

A trial is a module-level function ``trial_fn(spec: TrialSpec) -> dict`` (picklable by
reference, so it runs in a worker process); its result is a plain dict of numbers, strings and
numpy arrays. :func:`run_trials` returns the results in the order of the specs, whatever order
the workers finish in, so a run with ``jobs=1`` and one with ``jobs=8`` give the same results.

Example:
    >>> specs = make_specs("demo", seed=1, trials=3, params={"n": 2})
    >>> [r["index"] for r in run_trials(_demo_trial, specs, jobs=1, progress=False)]
    [0, 1, 2]
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import math
import multiprocessing
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm


@dataclass(frozen=True)
class TrialSpec:
    """One trial to run.

    Attributes:
        group: Label of the configuration, e.g. ``"5x5/qcbrl"``.
        index: Trial number within the group (0-based).
        seed: The trial's seed (every random draw of the trial derives from it).
        params: Plain keyword parameters of the trial function (numbers, strings, lists).
    """

    group: str
    index: int
    seed: int
    params: Mapping[str, Any] = field(default_factory=dict)


TrialFn = Callable[[TrialSpec], dict[str, Any]]


def trial_seeds(seed: int, trials: int) -> list[int]:
    """Independent 32-bit seeds for ``trials`` trials, derived with ``numpy.random.SeedSequence``.

    Trial ``i`` of every group gets the same seed (common random numbers across methods).

    Example:
        >>> trial_seeds(7, 2) == trial_seeds(7, 3)[:2]
        True
    """
    if trials < 0:
        raise ValueError(f"number of trials must be >= 0, got {trials}")
    children = np.random.SeedSequence(seed).spawn(trials)
    return [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]


def make_specs(
    group: str, seed: int, trials: int, params: Mapping[str, Any] | None = None
) -> list[TrialSpec]:
    """``trials`` specs of one group with seeds from :func:`trial_seeds`."""
    return [
        TrialSpec(group, i, s, dict(params or {})) for i, s in enumerate(trial_seeds(seed, trials))
    ]


def default_jobs() -> int:
    """Worker processes by default: one per core (``os.cpu_count()``)."""
    return max(1, os.cpu_count() or 1)


#: Where the trials run: worker processes of this machine, or Ray tasks (local or a cluster).
BACKENDS = ("processes", "ray")


def call_trial(args: tuple[TrialFn, int, TrialSpec]) -> tuple[int, dict[str, Any]]:
    """``(position, trial_fn(spec))`` of ``(trial_fn, position, spec)`` (what a worker runs)."""
    fn, position, spec = args
    return position, fn(spec)


def run_trials(
    trial_fn: TrialFn,
    specs: Sequence[TrialSpec],
    jobs: int | None = None,
    *,
    desc: str = "trials",
    progress: bool = True,
    backend: str = "processes",
    address: str | None = None,
) -> list[dict[str, Any]]:
    """Run ``trial_fn`` on every spec, ``jobs`` at a time, in spec order.

    Args:
        trial_fn: A module-level function (pickled by reference for the workers).
        specs: The trials.
        jobs: Worker processes (or the CPUs of a local Ray instance); ``None`` =
            :func:`default_jobs`; 1 runs in this process (``"processes"``).
        desc: Label of the progress bar.
        progress: Show a tqdm progress bar (on stderr).
        backend: ``"processes"`` or ``"ray"`` (:mod:`qcbrl_core.experiments.ray_backend`).
        address: ``"ray"`` only: the cluster to join (``None``: a local instance).

    Raises:
        ValueError: ``jobs`` < 1, an unknown backend, or an address without Ray.
    """
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if address is not None and backend != "ray":
        raise ValueError("an address is for --backend ray only")
    results: list[dict[str, Any] | None] = [None] * len(specs)
    bar = tqdm(total=len(specs), desc=desc, unit="trial", disable=not progress, smoothing=0.1)
    try:
        work = [(trial_fn, i, s) for i, s in enumerate(specs)]
        if backend == "ray":
            # Ray is an optional dependency (qcbrl_core[ray]): imported only when asked for.
            from .ray_backend import run_on_ray

            return run_on_ray(trial_fn, specs, jobs, address, bar.update)
        if jobs == 1 or len(specs) <= 1:
            for item in work:
                pos, res = call_trial(item)
                results[pos] = res
                bar.update()
        else:
            ctx = multiprocessing.get_context()
            with ctx.Pool(min(jobs, len(specs))) as pool:
                for pos, res in pool.imap_unordered(call_trial, work, chunksize=1):
                    results[pos] = res
                    bar.update()
    finally:
        bar.close()
    return [r for r in results if r is not None]


def add_backend_arguments(parser: argparse.ArgumentParser) -> None:
    """``--backend {processes,ray}`` and ``--address ADDR`` of the experiment commands."""
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="processes",
        help="run the trials in --jobs worker processes or as Ray tasks (same seeds, same results)",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="--backend ray: the Ray cluster to join (e.g. auto, HEAD:6379 of `ray start "
        "--head`); default: a local Ray instance of --jobs CPUs",
    )


def check_backend_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Exit with a usage error (code 2) for ``--address`` without ``--backend ray`` or a
    missing Ray installation."""
    if args.address is not None and args.backend != "ray":
        parser.error("--address needs --backend ray")
    if args.backend == "ray" and importlib.util.find_spec("ray") is None:
        parser.error("--backend ray needs Ray: pip install ray==2.60.0")


def _demo_trial(spec: TrialSpec) -> dict[str, Any]:
    rng = np.random.default_rng(spec.seed)
    return {"index": spec.index, "draws": rng.random(int(spec.params.get("n", 1)))}


# --- result files ---------------------------------------------------------------------------


def to_jsonable(value: Any) -> Any:
    """Numpy scalars/arrays to Python, non-finite floats to ``None``, recursively."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_summary_json(path: str | Path, summary: Mapping[str, Any]) -> Path:
    """Write ``summary`` as indented JSON (numpy values converted, NaN as null)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(to_jsonable(summary), indent=2, allow_nan=False) + "\n")
    return path


def write_csv(path: str | Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    """Write a CSV file with a header row (floats with repr precision)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in rows:
            writer.writerow([to_jsonable(v) for v in row])
    return path


def write_curves_csv(
    path: str | Path,
    keys: Sequence[str],
    records: Iterable[tuple[Sequence[Any], Sequence[float]]],
    value_prefix: str = "ep",
) -> Path:
    """Wide CSV of per-trial curves: the key columns, then one column per episode (1-based).

    Args:
        path: Output file.
        keys: Names of the key columns (e.g. ``("size", "method", "trial", "seed")``).
        records: ``(key values, curve)`` pairs; every curve must have the same length.
        value_prefix: Prefix of the episode columns (``ep1, ep2, ...``).

    Raises:
        ValueError: Curves of different lengths.
    """
    records = list(records)
    length = len(records[0][1]) if records else 0
    if any(len(c) != length for _, c in records):
        raise ValueError("every curve in one CSV must have the same number of episodes")
    header = [*keys, *(f"{value_prefix}{i + 1}" for i in range(length))]
    rows = ([*k, *np.asarray(c).tolist()] for k, c in records)
    return write_csv(path, header, rows)
