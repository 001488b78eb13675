"""``qcbrl bench sim``: decisions and physics steps per second of the HFO environment.

A decision includes everything between two agent decisions: the kick, every physics step
(``mj_step``), the behaviours and rules at the control period, the features and the qualitative
discretisation, and the episode resets. Actions are uniformly random (seeded). Rates are per CPU
second of this process (one core) and per wall-clock second.

``physics_fraction`` = ``physics_steps_per_s`` / ``raw_mj_step_per_s``: how close the whole loop
comes to bare MuJoCo. The raw rate is measured in the same run on the states the loop simulates:
a second, untimed pass of the same seeded play records the physics state at the start of every
``sample_every``-th control period, and bare ``mj_step(model, data, nstep)`` is then timed from
each recorded state (contacts, kicks and moving players included), nothing else in between.

``--fidelity humanoid`` runs the OP3 benchmark instead
(:func:`qcbrl_tools.benches.humanoid.run_humanoid_bench`: ``real_time_factor``,
``camera_fps``, ``upright_fraction``, ``walk_speed_mps``, ``kick_distance_m``).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco's import: the humanoid bench renders

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Sequence  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from qcbrl_sim.hfo_env import HfoEnv  # noqa: E402
from qcbrl_sim.scenarios import SCENARIOS  # noqa: E402


def _play(env: HfoEnv, decisions: int, seed: int) -> int:
    """Play ``decisions`` seeded random decisions from ``env.reset()``; returns the episodes."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    n = episodes = 0
    while n < decisions:
        _, _, terminated, truncated, _ = env.step(int(rng.integers(env.n_actions)))
        n += 1
        if terminated or truncated:
            episodes += 1
            env.reset()
    return episodes


def raw_mj_step_rate(env: HfoEnv, decisions: int, seed: int, sample_every: int = 4) -> float:
    """Bare ``mj_step`` steps per CPU second on the states of the same seeded play (see the
    module docstring)."""
    world = env.world
    m, d = world.model, world.data
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    size = mujoco.mj_stateSize(m, spec)
    states: list[np.ndarray] = []
    count = [0]

    class Record:
        """A PeriodObserver keeping the state before every ``sample_every``-th period."""

        def advance(self, nstep: int) -> None:
            if count[0] % sample_every == 0:
                state = np.empty(size)
                mujoco.mj_getState(m, d, state, spec)
                states.append(state)
            count[0] += 1
            world.step(nstep)

        def period_end(self, facts: object) -> bool:
            return False

    env.observer = Record()
    try:
        _play(env, decisions, seed)
    finally:
        env.observer = None
    nstep, set_state, step = env.nstep, mujoco.mj_setState, mujoco.mj_step
    # Restoring a state is not physics: time the restores alone and subtract them.
    c0 = time.process_time()
    for state in states:
        set_state(m, d, state, spec)
        step(m, d, nstep)
    c1 = time.process_time()
    for state in states:
        set_state(m, d, state, spec)
    c2 = time.process_time()
    return len(states) * nstep / max((c1 - c0) - (c2 - c1), 1e-9)


def bench(scenario: str, fidelity: str, decisions: int, seed: int) -> dict[str, float | int | str]:
    """Run ``decisions`` random decisions and report the rates."""
    env = HfoEnv(scenario, fidelity=fidelity, seed=seed)
    steps0 = env.physics_steps
    c0, w0 = time.process_time(), time.perf_counter()
    episodes = _play(env, decisions, seed)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    steps = env.physics_steps - steps0
    n = decisions
    raw = raw_mj_step_rate(env, decisions, seed)
    m = env.world.model
    return {
        "scenario": scenario,
        "fidelity": fidelity,
        "decisions": n,
        "episodes": episodes,
        "decisions_per_s": n / cpu,
        "physics_steps_per_s": steps / cpu,
        "decisions_per_wall_s": n / wall,
        "physics_steps_per_decision": steps / n,
        "raw_mj_step_per_s": raw,
        "physics_fraction": (steps / cpu) / raw,
        "timestep": float(m.opt.timestep),
        "cpu_s": cpu,
        "wall_s": wall,
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``qcbrl bench sim``."""
    ap = argparse.ArgumentParser(prog="qcbrl bench sim", description=__doc__.split("\n")[0])
    ap.add_argument(
        "--fidelity",
        default="fast",
        choices=["fast", "humanoid"],
        help="fast: HFO decision rates; humanoid: OP3 speed, camera, gait and kick "
        "(qcbrl_tools.benches.humanoid)",
    )
    ap.add_argument("--scenario", default="1v2", choices=sorted(SCENARIOS))
    ap.add_argument("--decisions", type=int, default=20000, help="fast fidelity only")
    ap.add_argument("--seconds", type=float, default=60.0, help="humanoid: simulated walk, s")
    ap.add_argument("--frames", type=int, default=200, help="humanoid: camera frames to render")
    ap.add_argument("--walk-vx", type=float, default=0.15, help="humanoid: forward command, m/s")
    ap.add_argument("--falls", type=int, default=20, help="humanoid: forced falls (get-up)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(list(sys.argv[1:] if argv is None else argv))
    if args.fidelity == "humanoid":
        from qcbrl_tools.benches.humanoid import run_humanoid_bench

        try:
            res = run_humanoid_bench(args)
        except ValueError as err:
            print(f"qcbrl bench sim: {err}", file=sys.stderr)
            return 2
    elif args.decisions < 1:
        print("qcbrl bench sim: --decisions must be >= 1", file=sys.stderr)
        return 2
    else:
        res = bench(args.scenario, args.fidelity, args.decisions, args.seed)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:28s} {v:.1f}" if isinstance(v, float) else f"{k:28s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
