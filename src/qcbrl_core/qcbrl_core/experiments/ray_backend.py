"""Trials as Ray tasks: ``--backend ray [--address ADDR]`` of the ``qcbrl experiment`` commands.

Each :class:`~qcbrl_core.experiments.runner.TrialSpec` becomes one Ray task (one CPU) running the
same module-level trial function on the same seed as a ``--jobs`` worker process would, so the
results, put back in spec order, are the same. Without an address a local Ray instance of
``jobs`` CPUs is started for the run and shut down after it; with one (``auto``, ``HOST:6379``
of a ``ray start --head`` cluster, or a ``ray://HOST:10001`` client address) the run joins that
cluster, every machine of which must have the same qcbrl checkout installed (``make build``).
Ray 2.60's clusters authenticate with a token (``~/.ray/auth_token``, written by ``ray start
--head``); a driver joining one sends it only when started with ``RAY_AUTH_MODE=token``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import ray

from .runner import TrialFn, TrialSpec, call_trial


def run_on_ray(
    trial_fn: TrialFn,
    specs: Sequence[TrialSpec],
    jobs: int,
    address: str | None,
    on_result: Callable[[], None],
) -> list[dict[str, Any]]:
    """Run ``trial_fn`` on every spec as Ray tasks; results in spec order.

    Args:
        trial_fn: A module-level function (serialised by reference).
        specs: The trials.
        jobs: CPUs of the local instance started when ``address`` is ``None``.
        address: A running cluster to join, or ``None`` for a local instance.
        on_result: Called once per finished trial (the progress bar).
    """
    started = not ray.is_initialized()
    if started:
        if address is None:
            ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1)(call_trial)
        pending = {task.remote((trial_fn, i, s)): i for i, s in enumerate(specs)}
        results: list[dict[str, Any] | None] = [None] * len(specs)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                del pending[ref]
                position, result = ray.get(ref)
                results[position] = result
                on_result()
        return [r for r in results if r is not None]
    finally:
        if started:
            ray.shutdown()
