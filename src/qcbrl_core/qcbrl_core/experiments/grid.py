"""``qcbrl experiment gridworld`` and ``qcbrl experiment lava``: the paper's Figs. 16 and 17.

Protocol (section 5.2): per trial, a fresh agent learns for ``episodes`` learning episodes; after
every one a greedy evaluation episode (no exploration, no learning, no case-base change) records
the steps to the goal; an evaluation that enters an obstacle/lava or reaches the step cap counts
as the cap (500). Learning episodes are capped at ``learn_cap`` steps too (a capped episode is
unsuccessful and gets no extra reward). Lava world: the first ``train_episodes`` episodes on the
training layout, the rest on test layouts, one drawn uniformly per episode from the trial's seeded
generator and used by that episode's learning and evaluation runs.

Methods: ``qlearning`` (one-step Q-learning on the cell index) and ``qcbrl`` (QCBRL with a partial
Q-learning Problem Solver on the qualitative state, section 5.2.2), and beside them our
``qcbrl+`` (:class:`qcbrl_core.agents.qcbrl.Improvements`); parameters from the ``gridworld``
section of qcbrl_core/data/qcbrl.yaml.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

from qcbrl_core.agents import AgentParams, make_agent
from qcbrl_core.cbr.similarity import ProblemSpace
from qcbrl_core.config import ConfigError, load_config
from qcbrl_core.domains.grid_features import HAZARD_MODES, GridFeatureConfig, problem_cnds
from qcbrl_core.domains.gridworld import (
    DEFAULT_MAX_STEPS,
    N_ACTIONS,
    SIZES,
    GridLayout,
    GridWorld,
    standard_layout,
)
from qcbrl_core.domains.lava import TEST_LAYOUTS, TRAIN_LAYOUT
from qcbrl_core.experiments import plots, statistics
from qcbrl_core.experiments.runner import (
    TrialSpec,
    add_backend_arguments,
    check_backend_arguments,
    default_jobs,
    make_specs,
    run_trials,
    write_curves_csv,
    write_summary_json,
)

METHODS = ("qlearning", "qcbrl", "qcbrl+")
#: The paper's methods: their ANOVA stays the paper's pairwise comparison; ``qcbrl+`` (ours) is
#: compared with both in a test of its own.
PAPER_METHODS = ("qlearning", "qcbrl")
OUTCOMES = ("goal", "hazard", "out_of_time")  # codes 0, 1, 2 in outcomes.csv
LAVA_LAYOUTS: tuple[GridLayout, ...] = (TRAIN_LAYOUT, *TEST_LAYOUTS.values())
EVAL_CAP = DEFAULT_MAX_STEPS
ZOOM_EPISODES = 150


class ConvergenceRule(TypedDict):
    """Parameters of :func:`statistics.convergence_episode`."""

    window: int
    band: float
    tail: int


CONVERGENCE: ConvergenceRule = {"window": 10, "band": 0.05, "tail": 100}


@dataclasses.dataclass(frozen=True)
class GridProtocol:
    """The evaluation protocol of section 5.2.

    Attributes:
        episodes: Learning episodes per trial (each followed by a greedy evaluation).
        eval_cap: Step cap of an evaluation; a failed evaluation counts as this many steps.
        learn_cap: Step cap of a learning episode.
        train_episodes: Lava world: episodes on the training layout before the test phase.
    """

    episodes: int = 1000
    eval_cap: int = EVAL_CAP
    learn_cap: int = DEFAULT_MAX_STEPS
    train_episodes: int = 500

    def __post_init__(self) -> None:
        for name in ("episodes", "eval_cap", "learn_cap"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        if not isinstance(self.train_episodes, int) or self.train_episodes < 0:
            raise ValueError(f"train_episodes must be an integer >= 0, got {self.train_episodes!r}")


# --- one trial (runs in a worker process) ------------------------------------------------------


def _episode(env: GridWorld, agent: Any, learn: bool) -> tuple[int, int, bool]:
    """Run one episode; returns (steps, outcome code, success)."""
    obs, _ = env.reset()
    agent.begin_episode()
    act, observe = agent.act, agent.observe
    step = env.step
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = step(act(obs).action)
        steps += 1
        if learn:
            observe(reward, None if terminated else obs, terminated)
        if terminated or truncated:
            break
    success = bool(info["success"])
    agent.end_episode(success)
    code = 0 if success else (2 if info["outcome"] == "out_of_time" else 1)
    return steps, code, success


def grid_trial(spec: TrialSpec) -> dict[str, Any]:
    """One trial of the gridworld or lava protocol (see the module docstring).

    ``spec.params``: ``method``, ``world`` (``"gridworld"`` or ``"lava"``), ``size`` (gridworld),
    ``protocol`` and ``features`` (dicts of :class:`GridProtocol` / :class:`GridFeatureConfig`),
    ``agent`` (dict of :class:`AgentParams`) and ``rewards`` (``success``, ``failure``, ``step``).

    Returns:
        ``steps`` (int16 per episode, failures = eval cap), ``outcome`` (int8 codes of
        :data:`OUTCOMES`), ``layout`` (int8 index into the world's layouts), ``learn_steps``,
        ``learn_success`` and ``cases`` (case-base size after each episode; 0 for Q-learning).
    """
    p = spec.params
    protocol = GridProtocol(**p["protocol"])
    features = GridFeatureConfig(**p["features"])
    params = AgentParams(**p["agent"])
    rewards = p["rewards"]
    root = np.random.SeedSequence(spec.seed)
    agent_seed, layout_seed = root.spawn(2)
    layout_rng = np.random.default_rng(layout_seed)
    if p["world"] == "lava":
        layouts = LAVA_LAYOUTS
    else:
        layouts = (standard_layout(int(p["size"])),)
    env = GridWorld(
        layouts[0],
        max_steps=protocol.learn_cap,
        features=features,
        goal_reward=rewards["success"],
        hazard_reward=rewards["failure"],
        step_reward=rewards["step"],
    )
    space = ProblemSpace(tuple(problem_cnds(features)), features.slot_names)
    agent = make_agent(
        p["method"], space, N_ACTIONS, params, np.random.default_rng(agent_seed), numeric_dim=1
    )
    greedy = agent.greedy()
    case_base = getattr(agent, "case_base", None)
    n = protocol.episodes
    out: dict[str, np.ndarray] = {
        "steps": np.zeros(n, dtype=np.int16),
        "outcome": np.zeros(n, dtype=np.int8),
        "layout": np.zeros(n, dtype=np.int8),
        "learn_steps": np.zeros(n, dtype=np.int16),
        "learn_success": np.zeros(n, dtype=bool),
        "cases": np.zeros(n, dtype=np.int32),
    }
    n_test = len(layouts) - 1
    for ep in range(n):
        li = 0
        if p["world"] == "lava" and ep >= protocol.train_episodes:
            li = 1 + int(layout_rng.integers(n_test))
        env.set_layout(layouts[li])
        env.max_steps = protocol.learn_cap
        ls, _, lsucc = _episode(env, agent, learn=True)
        env.max_steps = protocol.eval_cap
        es, code, esucc = _episode(env, greedy, learn=False)
        out["steps"][ep] = es if esucc else protocol.eval_cap
        out["outcome"][ep] = code
        out["layout"][ep] = li
        out["learn_steps"][ep] = ls
        out["learn_success"][ep] = lsucc
        out["cases"][ep] = len(case_base) if case_base is not None else 0
    return {"group": spec.group, "index": spec.index, "seed": spec.seed, **out}


# --- summaries -----------------------------------------------------------------------------------


def _paper(by_method: dict[str, Any]) -> dict[str, Any]:
    """The entries of the paper's methods (their statistics stay as the paper compares them)."""
    return {m: v for m, v in by_method.items() if m in PAPER_METHODS}


def _stack(results: Sequence[dict[str, Any]], key: str) -> np.ndarray:
    return np.stack([np.asarray(r[key]) for r in results])


def method_figures(results: Sequence[dict[str, Any]], eval_cap: int) -> dict[str, Any]:
    """Figures of one method over its trials (mean/std of steps, convergence, failures)."""
    steps = _stack(results, "steps").astype(np.float64)
    success = _stack(results, "outcome") == 0
    mean, std = statistics.mean_std(steps)
    per_trial = steps.mean(axis=1)
    tail = min(CONVERGENCE["tail"], steps.shape[1])
    conv_trials = statistics.trial_convergence(success)
    converged = [c for c in conv_trials if c is not None]
    return {
        "trials": int(steps.shape[0]),
        "mean_steps": float(steps.mean()),
        "std_steps": float(per_trial.std()),
        "mean_episode_std": float(std.mean()),
        "final_mean_steps": float(mean[-tail:].mean()),
        "final_std_steps": float(std[-tail:].mean()),
        "convergence_episode": statistics.convergence_episode(mean, **CONVERGENCE),
        "trial_convergence_median": float(np.median(converged)) if converged else None,
        "trials_converged": len(converged),
        "eval_failures": int((~success).sum()),
        "eval_failure_rate": float((~success).mean()),
        "hazard_failures": int((_stack(results, "outcome") == 1).sum()),
        "learn_success_rate": float(_stack(results, "learn_success").mean()),
        "final_cases_mean": float(_stack(results, "cases")[:, -1].mean()),
        "eval_cap": eval_cap,
    }


def lava_phase_figures(results: Sequence[dict[str, Any]], train_episodes: int) -> dict[str, Any]:
    """Training- and test-phase figures of one method in the lava world."""
    steps = _stack(results, "steps").astype(np.float64)
    outcome = _stack(results, "outcome")
    layout = _stack(results, "layout")
    train, test = slice(0, train_episodes), slice(train_episodes, None)
    figs: dict[str, Any] = {
        "train_mean_steps": float(steps[:, train].mean()) if train_episodes else None,
        "train_final_mean_steps": float(
            steps[:, max(0, train_episodes - 100) : train_episodes].mean()
        )
        if train_episodes
        else None,
    }
    if steps.shape[1] > train_episodes:
        t_out = outcome[:, test]
        t_lay = layout[:, test]
        figs.update(
            {
                "test_mean_steps": float(steps[:, test].mean()),
                "test_std_steps": float(steps[:, test].mean(axis=1).std()),
                "test_failures": int((t_out != 0).sum()),
                "test_failure_rate": float((t_out != 0).mean()),
                "test_lava_rate": float((t_out == 1).mean()),
                "test_first_failure_rate": float((t_out[:, :10] != 0).mean()),
                "test_final_failure_rate": float((t_out[:, -100:] != 0).mean()),
                "test_convergence_episode": statistics.convergence_episode(
                    steps[:, test].mean(axis=0), **CONVERGENCE
                ),
                "test_failure_rate_by_layout": {
                    LAVA_LAYOUTS[i].name: float((t_out[t_lay == i] != 0).mean())
                    for i in range(1, len(LAVA_LAYOUTS))
                    if (t_lay == i).any()
                },
            }
        )
    return figs


def _config_blocks(cfg_path: str | None, features: GridFeatureConfig) -> dict[str, Any]:
    cfg = load_config(cfg_path).gridworld
    return {
        "agent": dataclasses.asdict(cfg.agent),
        "rewards": dataclasses.asdict(cfg.rewards),
        "features": dataclasses.asdict(features),
    }


def _protocol_text(protocol: GridProtocol, lava: bool) -> dict[str, Any]:
    text = {
        **dataclasses.asdict(protocol),
        "step_cap_note": "eval_cap and learn_cap are the per-episode step caps",
        "evaluation": "after every learning episode one greedy episode (no exploration, no "
        "learning, no case-base change; ties between equal Q-values broken uniformly by a "
        "seeded generator); a failed evaluation (hazard or cap) counts as eval_cap steps",
        "learning_cap": "a learning episode that reaches learn_cap steps is truncated: "
        "unsuccessful for QCBRL's Revise/Retain, no reward, Q-learning bootstraps through it",
        "seeds": "trial i of every method and size uses the i-th numpy SeedSequence child of "
        "--seed (common random numbers)",
    }
    if not lava:
        del text["train_episodes"]
    if lava:
        text["test_layouts"] = (
            "from episode train_episodes + 1 on, one of the test layouts drawn uniformly per "
            "episode (trial-seeded generator); that episode's learning and evaluation runs use it"
        )
    return text


def _run(
    world: str,
    sizes: Sequence[int],
    trials: int,
    protocol: GridProtocol,
    seed: int,
    jobs: int,
    config_path: str | None,
    features: GridFeatureConfig,
    progress: bool = True,
    backend: str = "processes",
    address: str | None = None,
) -> tuple[dict[tuple[str, str], list[dict[str, Any]]], dict[str, Any], float]:
    blocks = _config_blocks(config_path, features)
    specs: list[TrialSpec] = []
    keys = (
        [("lava", m) for m in METHODS]
        if world == "lava"
        else [(f"{s}x{s}", m) for s in sizes for m in METHODS]
    )
    for label, method in keys:
        params = {
            "method": method,
            "world": world,
            "size": int(label.split("x")[0]) if world == "gridworld" else None,
            "protocol": dataclasses.asdict(protocol),
            **blocks,
        }
        specs += make_specs(f"{label}/{method}", seed, trials, params)
    # longest groups first keeps both cores busy to the end
    order = sorted(range(len(specs)), key=lambda i: -(specs[i].params["size"] or 0))
    t0 = time.perf_counter()
    results = run_trials(
        grid_trial,
        [specs[i] for i in order],
        jobs,
        desc=f"{world} trials",
        progress=progress,
        backend=backend,
        address=address,
    )
    wall = time.perf_counter() - t0
    grouped: dict[tuple[str, str], list[dict[str, Any]]] = {k: [] for k in keys}
    for r in results:
        label, method = r["group"].split("/")
        grouped[(label, method)].append(r)
    for v in grouped.values():
        v.sort(key=lambda r: r["index"])
    return grouped, blocks, wall


def _write_csvs(out: Path, grouped: dict[tuple[str, str], list[dict[str, Any]]]) -> None:
    keys = ("config", "method", "trial", "seed")
    recs = [
        ((lab, m, r["index"], r["seed"]), r["steps"])
        for (lab, m), rs in grouped.items()
        for r in rs
    ]
    write_curves_csv(out / "curves.csv", keys, recs)
    recs = [
        ((lab, m, r["index"], r["seed"]), r["outcome"])
        for (lab, m), rs in grouped.items()
        for r in rs
    ]
    write_curves_csv(out / "outcomes.csv", keys, recs)


def run_gridworld(
    sizes: Sequence[int],
    trials: int,
    protocol: GridProtocol,
    out: Path,
    seed: int = 0,
    jobs: int | None = None,
    config_path: str | None = None,
    features: GridFeatureConfig | None = None,
    progress: bool = True,
    backend: str = "processes",
    address: str | None = None,
) -> dict[str, Any]:
    """Run Fig. 16 and write summary.json, curves.csv, outcomes.csv and gridworld.png to ``out``."""
    features = features or GridFeatureConfig()
    jobs = default_jobs() if jobs is None else jobs
    grouped, blocks, wall = _run(
        "gridworld",
        sizes,
        trials,
        protocol,
        seed,
        jobs,
        config_path,
        features,
        progress,
        backend,
        address,
    )
    summary: dict[str, Any] = {
        "experiment": "gridworld",
        "paper": "Homem et al., section 5.2.2, Fig. 16",
        "trials": trials,
        "seed": seed,
        "jobs": jobs,
        "backend": backend,
        "cpu_count": os.cpu_count(),
        "wall_time_s": round(wall, 1),
        "protocol": _protocol_text(protocol, lava=False),
        **blocks,
        "convergence_rule": statistics.convergence_rule(**CONVERGENCE),
        "trial_convergence_rule": statistics.TRIAL_CONVERGENCE_RULE,
        "methods": {m: {} for m in METHODS},
        "anova": {},
        "anova_ours": {},
        "anova_first_episodes": {},
        "layouts": {},
    }
    panels_full, panels_zoom = [], []
    for size in sizes:
        label = f"{size}x{size}"
        layout = standard_layout(size)
        summary["layouts"][label] = {
            "ascii": list(layout.rows),
            "shortest_path": GridWorld(layout, features=features).shortest_path_length(),
        }
        for m in METHODS:
            summary["methods"][m][label] = method_figures(grouped[(label, m)], protocol.eval_cap)
        per_trial = {m: _stack(grouped[(label, m)], "steps").mean(axis=1) for m in METHODS}
        what = "per-trial mean steps to goal"
        summary["anova"][label] = statistics.compare(_paper(per_trial), what)
        summary["anova_ours"][label] = statistics.compare(per_trial, what)
        first = min(ZOOM_EPISODES, protocol.episodes)
        early = {m: _stack(grouped[(label, m)], "steps")[:, :first].mean(axis=1) for m in METHODS}
        summary["anova_first_episodes"][label] = statistics.compare(
            _paper(early),
            f"per-trial mean steps to goal over episodes 1-{first} (the zoomed panels)",
        )
        curves = {m: _stack(grouped[(label, m)], "steps") for m in METHODS}
        panels_full.append(plots.Panel(f"gridworld {label}", curves, ymax=protocol.eval_cap))
        panels_zoom.append(
            plots.Panel(
                f"gridworld {label}, first episodes",
                curves,
                xlim=(1, ZOOM_EPISODES),
                ymax=protocol.eval_cap,
            )
        )
    out.mkdir(parents=True, exist_ok=True)
    _write_csvs(out, grouped)
    ncols = len(sizes)
    plots.plot_panels(
        out / "gridworld.png",
        panels_full + panels_zoom,
        ncols,
        title=f"Q-learning vs QCBRL (and QCBRL+, ours), mean +- std over {trials} trials",
    )
    write_summary_json(out / "summary.json", summary)
    return summary


def run_lava(
    trials: int,
    protocol: GridProtocol,
    out: Path,
    seed: int = 0,
    jobs: int | None = None,
    config_path: str | None = None,
    features: GridFeatureConfig | None = None,
    progress: bool = True,
    backend: str = "processes",
    address: str | None = None,
) -> dict[str, Any]:
    """Run Fig. 17 and write summary.json, curves.csv, outcomes.csv and lava.png to ``out``."""
    features = features or GridFeatureConfig()
    jobs = default_jobs() if jobs is None else jobs
    grouped, blocks, wall = _run(
        "lava", (), trials, protocol, seed, jobs, config_path, features, progress, backend, address
    )
    methods = {}
    for m in METHODS:
        rs = grouped[("lava", m)]
        methods[m] = {
            **method_figures(rs, protocol.eval_cap),
            **lava_phase_figures(rs, protocol.train_episodes),
        }
    steps = {m: _stack(grouped[("lava", m)], "steps") for m in METHODS}
    test = slice(protocol.train_episodes, None)
    whole = {m: s.mean(axis=1) for m, s in steps.items()}
    anova: dict[str, Any] = {
        "whole_run": statistics.compare(_paper(whole), "per-trial mean steps, all episodes"),
        "whole_run_ours": statistics.compare(whole, "per-trial mean steps, all episodes"),
    }
    if protocol.episodes > protocol.train_episodes:
        phase = {m: s[:, test].mean(axis=1) for m, s in steps.items()}
        what = "per-trial mean steps, test-phase episodes"
        anova["test_phase"] = statistics.compare(_paper(phase), what)
        anova["test_phase_ours"] = statistics.compare(phase, what)
    summary = {
        "experiment": "lava",
        "paper": "Homem et al., section 5.2.3, Fig. 17 (lava world after Leike et al. 2017)",
        "trials": trials,
        "seed": seed,
        "jobs": jobs,
        "backend": backend,
        "cpu_count": os.cpu_count(),
        "wall_time_s": round(wall, 1),
        "protocol": _protocol_text(protocol, lava=True),
        **blocks,
        "convergence_rule": statistics.convergence_rule(**CONVERGENCE),
        "trial_convergence_rule": statistics.TRIAL_CONVERGENCE_RULE,
        "layouts": {
            lay.name: {
                "ascii": list(lay.rows),
                "shortest_path": GridWorld(lay, features=features).shortest_path_length(),
            }
            for lay in LAVA_LAYOUTS
        },
        "methods": methods,
        "anova": anova,
    }
    out.mkdir(parents=True, exist_ok=True)
    _write_csvs(out, grouped)
    marks = [protocol.train_episodes + 0.5] if protocol.episodes > protocol.train_episodes else []
    lo = max(1, protocol.train_episodes - 50)
    hi = min(protocol.episodes, protocol.train_episodes + 150)
    plots.plot_panels(
        out / "lava.png",
        [
            plots.Panel(
                "lava world: training, then test layouts",
                steps,
                vlines=marks,
                ymax=protocol.eval_cap,
            ),
            plots.Panel(
                "lava world: around the switch",
                steps,
                xlim=(lo, hi),
                vlines=marks,
                ymax=protocol.eval_cap,
            ),
        ],
        2,
        title=f"Q-learning vs QCBRL (and QCBRL+, ours), mean +- std over {trials} trials",
    )
    write_summary_json(out / "summary.json", summary)
    return summary


# --- command line ------------------------------------------------------------------------------


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--trials", type=int, default=30, help="trials per method (paper: 30)")
    parser.add_argument("--episodes", type=int, default=1000, help="learning episodes per trial")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--seed", type=int, default=0, help="root seed of the trials")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    parser.add_argument(
        "--config",
        default=None,
        help="QCBRL config (default qcbrl_core/data/qcbrl.yaml)",
    )
    parser.add_argument("--eval-cap", type=int, default=EVAL_CAP, help="evaluation step cap")
    parser.add_argument("--learn-cap", type=int, default=DEFAULT_MAX_STEPS, help="learning cap")
    parser.add_argument(
        "--hazards",
        choices=HAZARD_MODES,
        default=GridFeatureConfig().hazards,
        help="hazard objects of the qualitative state (rays: one per move direction)",
    )
    parser.add_argument(
        "--hazard-slots",
        type=int,
        default=GridFeatureConfig().hazard_slots,
        help="number of hazard objects with --hazards nearest",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_backend_arguments(parser)


def _parse(parser: argparse.ArgumentParser, argv: Sequence[str]) -> argparse.Namespace:
    args = parser.parse_args(list(argv))
    if args.trials < 2:
        parser.error("--trials must be >= 2 (the statistics need two samples per method)")
    if args.jobs is not None and args.jobs < 1:
        parser.error("--jobs must be >= 1")
    check_backend_arguments(parser, args)
    return args


def _report(summary: dict[str, Any], out: Path) -> None:
    print(
        f"wrote {out}/summary.json, curves.csv, outcomes.csv and the PNG "
        f"({summary['wall_time_s']} s)"
    )


def main_gridworld(argv: Sequence[str] | None = None) -> int:
    """``qcbrl experiment gridworld --size 5 [--size 10] --trials 30 --episodes N --out DIR``."""
    parser = argparse.ArgumentParser(prog="qcbrl experiment gridworld", description=__doc__)
    parser.add_argument(
        "--size", type=int, action="append", choices=SIZES, help="grid size (repeatable)"
    )
    _common(parser)
    args = _parse(parser, sys.argv[1:] if argv is None else argv)
    sizes = sorted(set(args.size or SIZES))
    try:
        protocol = GridProtocol(args.episodes, args.eval_cap, args.learn_cap)
        features = GridFeatureConfig(hazards=args.hazards, hazard_slots=args.hazard_slots)
        summary = run_gridworld(
            sizes,
            args.trials,
            protocol,
            args.out,
            args.seed,
            args.jobs,
            args.config,
            features,
            progress=not args.no_progress,
            backend=args.backend,
            address=args.address,
        )
    except (ConfigError, ValueError, ConnectionError) as exc:
        print(f"qcbrl experiment gridworld: {exc}", file=sys.stderr)
        return 2
    _report(summary, args.out)
    for label in summary["anova"]:
        figs = {m: summary["methods"][m][label] for m in METHODS}
        print(
            f"{label}: "
            + ", ".join(
                f"{m} mean {f['mean_steps']:.1f} conv {f['convergence_episode']}"
                for m, f in figs.items()
            )
            + f"; ANOVA p = {summary['anova'][label]['p']}"
        )
    return 0


def main_lava(argv: Sequence[str] | None = None) -> int:
    """``qcbrl experiment lava --trials 30 --episodes N --out DIR``."""
    parser = argparse.ArgumentParser(prog="qcbrl experiment lava", description=__doc__)
    _common(parser)
    parser.add_argument(
        "--train-episodes", type=int, default=500, help="episodes on the training layout"
    )
    args = _parse(parser, sys.argv[1:] if argv is None else argv)
    try:
        protocol = GridProtocol(args.episodes, args.eval_cap, args.learn_cap, args.train_episodes)
        features = GridFeatureConfig(hazards=args.hazards, hazard_slots=args.hazard_slots)
        summary = run_lava(
            args.trials,
            protocol,
            args.out,
            args.seed,
            args.jobs,
            args.config,
            features,
            progress=not args.no_progress,
            backend=args.backend,
            address=args.address,
        )
    except (ConfigError, ValueError, ConnectionError) as exc:
        print(f"qcbrl experiment lava: {exc}", file=sys.stderr)
        return 2
    _report(summary, args.out)
    for m, f in summary["methods"].items():
        print(
            f"{m}: train mean {f['train_mean_steps']}, test mean {f.get('test_mean_steps')}, "
            f"test failure rate {f.get('test_failure_rate')}"
        )
    return 0
