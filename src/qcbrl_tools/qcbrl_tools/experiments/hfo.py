"""``qcbrl experiment hfo``: the paper's HFO evaluation (section 5.1.2, Tables 1-3, Figs. 6-11).

Protocol: per method and trial, a fresh agent plays ``episodes`` learning episodes of the
scenario from seeded random starts (trial ``i`` of every method gets the same seed).
``qrl+qcbrl`` first trains a QRL agent for ``pretrain`` episodes (default 1,000) and then runs the
counted episodes with QCBRL whose Problem Solver is the learned Q-table.

Attribution of goals: a goal counts for CBR when the decision that ended the episode (the
scoring kick) reused a retrieved case (``Decision.source == "case"``), otherwise for RL (the
Problem Solver's, a random or the baseline's decision).

All shares in summary.json are per episode, in [0, 1]; ``duration`` is the mean number of
decisions per episode, ``seconds`` the mean simulated length of an episode (s; one HFO server
cycle is 0.1 s), ``cases`` the case-base size at the end of the trial and ``problems_visited``
the number of distinct qualitative problems (``Observation.qualitative``) the agent decided in
during the trial's counted episodes.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from qcbrl_core.agents import make_agent
from qcbrl_core.config import ConfigError, load_config
from qcbrl_core.domains.soccer.features import hfo_problem_space
from qcbrl_core.domains.soccer.params import hfo_params_with, load_hfo_params
from qcbrl_core.experiments import statistics
from qcbrl_core.experiments.runner import (
    TrialSpec,
    add_backend_arguments,
    check_backend_arguments,
    default_jobs,
    make_specs,
    run_trials,
    write_csv,
    write_summary_json,
)
from qcbrl_sim.hfo_env import DEFAULT_PARAMS_FILE, HfoEnv
from qcbrl_sim.scenarios import SCENARIOS
from qcbrl_tools.experiments import hfo_tables

METHODS = ("qcbrl", "qcbrwm", "qrl", "rl", "random-qcbrl", "random", "qrl+qcbrl", "qcbrl+")
LEARNERS = ("qcbrl", "qcbrwm", "qrl", "rl")  # Figs. 6, 8, 10 (the paper's ANOVA groups)
SOLVERS = ("qcbrl", "qrl+qcbrl", "random-qcbrl", "random")  # Figs. 7, 9, 11
#: Ours (not the paper's), drawn beside each figure's methods and compared in a test of its own,
#: so that the paper's ANOVA groups stay as the paper has them.
OURS = ("qcbrl+",)
OUTCOMES = ("GOAL", "CAPTURED_BY_DEFENSE", "OUT_OF_BOUNDS", "OUT_OF_TIME")
COLUMNS = (
    "goals",
    "captured",
    "out_of_bounds",
    "out_of_time",
    "goals_cbr",
    "goals_rl",
    "duration",
    "seconds",
    "cases",
    "problems_visited",
)
#: The methods' names in plots: the tables' (hfo_tables.LABELS), without their Markdown bold.
LABELS = {m: label.strip("*") for m, label in hfo_tables.LABELS.items()}
CBR_METHODS = ("qcbrl", "qcbrwm", "random-qcbrl", "qrl+qcbrl", "qcbrl+")


def play_episode(env: HfoEnv, agent: Any, visited: set[Any] | None = None) -> dict[str, Any]:
    """One learning episode; returns outcome, decisions, duration and the last decision's source.

    ``visited`` (optional) collects the qualitative problem of every decision.
    """
    agent.begin_episode()
    obs, _ = env.reset()
    source = "none"
    while True:
        if visited is not None:
            visited.add(obs.qualitative)
        decision = agent.act(obs)
        source = decision.source
        obs, reward, terminated, truncated, info = env.step(decision.action)
        done = terminated or truncated
        agent.observe(reward, None if done else obs, done)
        if done:
            report = agent.end_episode(bool(info.get("success", False)))
            return {
                "outcome": info["outcome"],
                "decisions": info["decisions"],
                "duration": info["duration"],
                "source": source,
                "cases": report.cases,
            }


def hfo_trial(spec: TrialSpec) -> dict[str, Any]:
    """Run one trial of one method (a worker-process entry point)."""
    p = spec.params
    cfg = load_config(p.get("config"))
    params = load_hfo_params(p.get("hfo_params"))
    if p.get("hfo_overrides"):
        params = hfo_params_with(params, p["hfo_overrides"])
    rewards = cfg.hfo.rewards
    env = HfoEnv(
        p["scenario"],
        params,
        fidelity=p.get("fidelity", "fast"),
        goal_reward=rewards.success,
        fail_reward=rewards.failure,
        step_reward=rewards.step,
        seed=spec.seed,
        eopra=cfg.eopra,
    )
    space = hfo_problem_space(cfg.eopra)
    rng = np.random.default_rng([spec.seed, 1])
    method = p["method"]
    agent_params = cfg.hfo.agent
    t0 = time.process_time()
    kw: dict[str, Any] = {}
    if method == "qrl+qcbrl":
        qrl = make_agent("qrl", space, env.n_actions, agent_params, rng, 4)
        for _ in range(int(p.get("pretrain", 1000))):
            play_episode(env, qrl)
        kw["qrl_agent"] = qrl
    agent = make_agent(method, space, env.n_actions, agent_params, rng, 4, **kw)
    visited: set[tuple[int, ...]] = set()
    episodes = [play_episode(env, agent, visited) for _ in range(int(p["episodes"]))]
    cpu = time.process_time() - t0
    n = len(episodes)
    outcome = [e["outcome"] for e in episodes]
    goals_cbr = sum(1 for e in episodes if e["outcome"] == "GOAL" and e["source"] == "case")
    goals = outcome.count("GOAL")
    return {
        "group": spec.group,
        "index": spec.index,
        "seed": spec.seed,
        "method": method,
        "goals": goals / n,
        "captured": outcome.count("CAPTURED_BY_DEFENSE") / n,
        "out_of_bounds": outcome.count("OUT_OF_BOUNDS") / n,
        "out_of_time": outcome.count("OUT_OF_TIME") / n,
        "goals_cbr": goals_cbr / n,
        "goals_rl": (goals - goals_cbr) / n,
        "duration": float(np.mean([e["decisions"] for e in episodes])),
        "seconds": float(np.mean([e["duration"] for e in episodes])),
        "cases": float(episodes[-1]["cases"]) if method in CBR_METHODS else None,
        "problems_visited": float(len(visited)),
        "episodes": episodes,
        "decisions": int(sum(e["decisions"] for e in episodes)),
        "physics_steps": env.physics_steps,
        "cpu_s": cpu,
    }


def summarise(results: Sequence[dict[str, Any]], methods: Sequence[str]) -> dict[str, Any]:
    """Per-method mean/std of every column, and ANOVA + Tukey HSD on the goal shares."""
    by_method: dict[str, list[dict[str, Any]]] = {m: [] for m in methods}
    for r in results:
        by_method[r["method"]].append(r)
    out: dict[str, Any] = {}
    for m, rs in by_method.items():
        cols: dict[str, Any] = {}
        for c in COLUMNS:
            vals = [r[c] for r in rs if r[c] is not None]
            cols[c] = (
                {
                    "mean": float(np.mean(vals)),
                    "std": float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0,
                }
                if vals
                else None
            )
        cols["trials"] = len(rs)
        out[m] = cols
    tests: dict[str, Any] = {}
    for name, group in (
        ("all", methods),
        ("learners", LEARNERS),
        ("problem_solvers", SOLVERS),
        ("ours", ("qcbrl+", "qcbrl", "rl")),
    ):
        g = {m: [r["goals"] for r in by_method[m]] for m in group if m in by_method}
        if len(g) >= 2 and all(len(v) >= 2 for v in g.values()):
            tests[name] = statistics.compare(g, "goal share per trial")
    return {"methods": out, "tests": tests}


def box_plots(out: Path, scenario: str, results: Sequence[dict[str, Any]]) -> list[Path]:
    """Box plots of the per-trial goal shares in the style of Figs. 6-11."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for name, group, fig in (
        ("methods", LEARNERS + OURS, "6/8/10"),
        ("problem_solvers", SOLVERS + OURS, "7/9/11"),
    ):
        data = {m: [r["goals"] for r in results if r["method"] == m] for m in group}
        data = {m: v for m, v in data.items() if v}
        if not data:
            continue
        f, ax = plt.subplots(figsize=(5.0, 3.6))
        ax.boxplot(list(data.values()), whis=1.5, flierprops={"marker": "o", "fillstyle": "none"})
        ax.set_xticks(range(1, len(data) + 1), [LABELS[m] for m in data], rotation=15)
        ax.set_ylabel("goals (share of episodes)")
        what = (
            "average percentage of scored goals" if name == "methods" else "Problem Solver methods"
        )
        ax.set_title(f"HFO {scenario}: {what} (cf. Fig. {fig})", fontsize=9)
        ax.grid(axis="y", alpha=0.3)
        f.tight_layout()
        path = out / f"hfo_{scenario}_{name}.png"
        f.savefig(path, dpi=90)
        plt.close(f)
        paths.append(path)
    return paths


def write_trial_csvs(out: Path, results: Sequence[dict[str, Any]]) -> None:
    """One CSV per trial: the outcome, decisions, duration and last decision source per episode."""
    for r in results:
        rows = (
            (i + 1, e["outcome"], e["decisions"], round(e["duration"], 3), e["source"], e["cases"])
            for i, e in enumerate(r["episodes"])
        )
        name = r["method"].replace("+", "_plus_").strip("_")
        write_csv(
            out / "trials" / f"{name}_trial{r['index']:02d}.csv",
            ("episode", "outcome", "decisions", "duration_s", "source", "cases"),
            rows,
        )


def trial_params(
    scenario: str,
    episodes: int,
    fidelity: str = "fast",
    config: str | None = None,
    hfo_params: str | None = None,
    pretrain: int = 1000,
) -> dict[str, Any]:
    """The ``spec.params`` of :func:`hfo_trial` shared by every method (add ``method`` and,
    optionally, ``hfo_overrides``: an hfo.yaml-shaped mapping of values to replace)."""
    return {
        "scenario": scenario,
        "episodes": episodes,
        "fidelity": fidelity,
        "config": config,
        "hfo_params": hfo_params
        or (str(DEFAULT_PARAMS_FILE) if DEFAULT_PARAMS_FILE.is_file() else None),
        "pretrain": pretrain,
    }


def run_hfo_trials(
    specs: Sequence[TrialSpec],
    jobs: int | None,
    desc: str,
    progress: bool,
    backend: str,
    address: str | None,
) -> tuple[list[dict[str, Any]], float]:
    """:func:`hfo_trial` on every spec (``run_trials``); the results and the wall time (s)."""
    t0 = time.perf_counter()
    results = run_trials(
        hfo_trial, specs, jobs, desc=desc, progress=progress, backend=backend, address=address
    )
    return results, time.perf_counter() - t0


def run(
    scenario: str,
    methods: Sequence[str],
    trials: int,
    episodes: int,
    out: Path,
    seed: int = 0,
    jobs: int | None = None,
    fidelity: str = "fast",
    config: str | None = None,
    hfo_params: str | None = None,
    pretrain: int = 1000,
    progress: bool = True,
    backend: str = "processes",
    address: str | None = None,
) -> dict[str, Any]:
    """Run the experiment and write summary.json, tables.md (beside the paper's), the trial CSVs
    and the box plots to ``out``."""
    base = trial_params(scenario, episodes, fidelity, config, hfo_params, pretrain)
    specs: list[TrialSpec] = []
    for m in methods:
        specs += make_specs(f"{scenario}/{m}", seed, trials, {**base, "method": m})
    # The pre-training method is the longest: start it first to keep every core busy.
    specs.sort(key=lambda s: s.params["method"] != "qrl+qcbrl")
    results, wall = run_hfo_trials(specs, jobs, f"HFO {scenario}", progress, backend, address)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarise(results, methods)
    cpu = sum(r["cpu_s"] for r in results)
    decisions = sum(r["decisions"] for r in results)
    summary.update(
        scenario=scenario,
        trials=trials,
        episodes=episodes,
        seed=seed,
        fidelity=fidelity,
        pretrain_episodes=pretrain,
        jobs=jobs or default_jobs(),
        backend=backend,
        wall_s=wall,
        cpu_s=cpu,
        decisions=decisions,
        physics_steps=sum(r["physics_steps"] for r in results),
        problem_space_size=int(np.prod(hfo_problem_space(load_config(config).eopra).sizes)),
        attribution=(
            "a goal counts for CBR when the decision that ended the episode reused a retrieved "
            "case, otherwise for RL"
        ),
        shares="goals, captured, out_of_bounds, out_of_time, goals_cbr, goals_rl: share of "
        "episodes in [0, 1]; duration: decisions per episode; cases: case-base size at the end",
    )
    write_summary_json(out / "summary.json", summary)
    (out / "tables.md").write_text(hfo_tables.markdown(summary) + "\n", encoding="utf-8")
    write_trial_csvs(out, results)
    box_plots(out, scenario, results)
    return summary


def _parse(argv: Sequence[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="qcbrl experiment hfo", description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", required=True, choices=sorted(SCENARIOS))
    ap.add_argument(
        "--methods", default="all", help=f"comma-separated list or 'all' ({','.join(METHODS)})"
    )
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--jobs", type=int, default=None, help="worker processes (default: one per core)"
    )
    ap.add_argument("--fidelity", default="fast", choices=["fast", "humanoid"])
    ap.add_argument("--config", default=None, help="qcbrl.yaml (default: the repository's)")
    ap.add_argument("--hfo-params", default=None, help="hfo.yaml (default: the repository's)")
    ap.add_argument("--pretrain", type=int, default=1000, help="QRL episodes before qrl+qcbrl")
    ap.add_argument("--no-progress", action="store_true")
    add_backend_arguments(ap)
    args = ap.parse_args(list(argv))
    check_backend_arguments(ap, args)
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``qcbrl experiment hfo``."""
    args = _parse(sys.argv[1:] if argv is None else argv)
    methods = (
        list(METHODS) if args.methods == "all" else [m.strip() for m in args.methods.split(",")]
    )
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        print(
            f"qcbrl experiment hfo: unknown method(s) {unknown}; known: {', '.join(METHODS)}",
            file=sys.stderr,
        )
        return 2
    if args.trials < 2 or args.episodes < 1:
        print("qcbrl experiment hfo: need --trials >= 2 and --episodes >= 1", file=sys.stderr)
        return 2
    try:
        summary = run(
            args.scenario,
            methods,
            args.trials,
            args.episodes,
            args.out,
            args.seed,
            args.jobs,
            args.fidelity,
            args.config,
            args.hfo_params,
            args.pretrain,
            not args.no_progress,
            args.backend,
            args.address,
        )
    except (ConfigError, ValueError, FileNotFoundError, ConnectionError) as exc:
        print(f"qcbrl experiment hfo: {exc}", file=sys.stderr)
        return 2
    for m, cols in summary["methods"].items():
        g = cols["goals"]
        print(f"{args.scenario} {m:13s} goals {g['mean']:.3f} +- {g['std']:.3f}")
    print(f"wall {summary['wall_s']:.1f} s, cpu {summary['cpu_s']:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
