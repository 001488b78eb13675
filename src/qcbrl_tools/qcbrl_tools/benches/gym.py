"""``qcbrl bench gym``: the Gymnasium wrapper's overhead on HFO.

Steps ``gymnasium.make("qcbrl/HFO-<scenario>-v0")`` (with the wrappers ``make`` adds: the
passive checker and order enforcing) through ``--steps`` seeded random actions, resetting at every
episode end, and the bare :class:`~qcbrl_sim.hfo_env.HfoEnv` (what ``qcbrl bench sim`` times)
through the same actions from the same seed. Both play the same episodes; rates are per CPU
second of this process, the best of ``--repeats`` alternating runs of each.
``overhead`` = bare rate / Gymnasium rate - 1 (the target is <= 0.20).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import numpy as np

import qcbrl_core.gym_envs  # noqa: F401  (registers the qcbrl/ environments)
from qcbrl_sim.hfo_env import HfoEnv
from qcbrl_sim.scenarios import SCENARIOS


def _play(
    reset: Callable[[], Any], step: Callable[[int], tuple[Any, ...]], actions: np.ndarray
) -> tuple[float, int]:
    """CPU seconds for stepping ``actions``, and the episodes they ended."""
    c0 = time.process_time()
    reset()
    episodes = 0
    for a in actions.tolist():
        out = step(a)
        if out[2] or out[3]:
            episodes += 1
            reset()
    return time.process_time() - c0, episodes


def bench(scenario: str, steps: int, seed: int, repeats: int) -> dict[str, Any]:
    """Rates of the Gymnasium environment and of the bare HfoEnv on the same actions."""
    actions = np.random.default_rng(seed).integers(2, size=steps)
    gym_env = gymnasium.make(f"qcbrl/HFO-{scenario}-v0")
    bare = HfoEnv(scenario)
    gym_cpu, bare_cpu = [], []
    for _ in range(repeats):
        t, gym_episodes = _play(lambda: gym_env.reset(seed=seed), gym_env.step, actions)
        gym_cpu.append(t)
        t, bare_episodes = _play(lambda: bare.reset(seed=seed), bare.step, actions)
        bare_cpu.append(t)
    gym_env.close()
    if gym_episodes != bare_episodes:
        raise RuntimeError(
            f"the Gymnasium environment played {gym_episodes} episodes, HfoEnv {bare_episodes}"
        )
    gym_rate, bare_rate = steps / min(gym_cpu), steps / min(bare_cpu)
    return {
        "scenario": scenario,
        "steps": steps,
        "episodes": gym_episodes,
        "repeats": repeats,
        "gym_steps_per_s": gym_rate,
        "hfo_env_steps_per_s": bare_rate,
        "overhead": bare_rate / gym_rate - 1.0,
        "gymnasium": gymnasium.__version__,
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``qcbrl bench gym``."""
    ap = argparse.ArgumentParser(prog="qcbrl bench gym", description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="1v1", choices=sorted(SCENARIOS))
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(list(sys.argv[1:] if argv is None else argv))
    if args.steps < 1 or args.repeats < 1:
        print("qcbrl bench gym: --steps and --repeats must be >= 1", file=sys.stderr)
        return 2
    res = bench(args.scenario, args.steps, args.seed, args.repeats)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:22s} {v:.3f}" if isinstance(v, float) else f"{k:22s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
