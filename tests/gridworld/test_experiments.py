"""Runner, statistics and the gridworld/lava protocol (short runs)."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from qcbrl_core.domains.grid_features import GridFeatureConfig
from qcbrl_core.experiments import grid, statistics
from qcbrl_core.experiments.runner import make_specs, run_trials, trial_seeds, write_curves_csv

BLOCKS = grid._config_blocks(None, GridFeatureConfig())


def _specs(method: str, world: str, trials: int, seed: int, **protocol: int) -> list:
    params = {
        "method": method,
        "world": world,
        "size": 5 if world == "gridworld" else None,
        "protocol": dataclasses.asdict(grid.GridProtocol(**protocol)),
        **BLOCKS,
    }
    return make_specs(f"{world}/{method}", seed, trials, params)


def test_paper_parameters_come_from_config() -> None:
    agent = BLOCKS["agent"]
    assert (agent["epsilon"], agent["gamma"], agent["alpha"]) == (0.1, 0.9, 0.1)
    assert agent["removal_threshold"] == 0.7 and agent["problem_solver"] == "q_learning"
    assert BLOCKS["rewards"] == {"success": 100.0, "failure": -100.0, "step": 0.0}


@pytest.mark.parametrize("method", grid.METHODS)
def test_same_seed_same_curve(method: str) -> None:
    a = grid.grid_trial(_specs(method, "gridworld", 1, seed=3, episodes=30)[0])
    b = grid.grid_trial(_specs(method, "gridworld", 1, seed=3, episodes=30)[0])
    c = grid.grid_trial(_specs(method, "gridworld", 1, seed=4, episodes=30)[0])
    for key in ("steps", "outcome", "learn_steps", "cases"):
        assert np.array_equal(a[key], b[key])
    assert not np.array_equal(a["learn_steps"], c["learn_steps"])


def test_worker_processes_give_the_same_results() -> None:
    specs = _specs("qcbrl", "gridworld", 2, seed=1, episodes=20)
    one = run_trials(grid.grid_trial, specs, jobs=1, progress=False)
    two = run_trials(grid.grid_trial, specs, jobs=2, progress=False)
    assert [r["index"] for r in two] == [0, 1]
    for x, y in zip(one, two, strict=True):
        assert np.array_equal(x["steps"], y["steps"])


def test_qcbrl_reaches_the_goal_greedily_on_5x5() -> None:
    results = [grid.grid_trial(s) for s in _specs("qcbrl", "gridworld", 3, seed=0, episodes=60)]
    for r in results:
        assert r["outcome"][-1] == 0, "greedy QCBRL must end at the goal"
        assert r["steps"][-10:].max() <= 16  # a short path (optimal: 6 steps)
        assert r["cases"][-1] > 0
    first = [int(np.flatnonzero(r["outcome"] == 0)[0]) for r in results]
    assert max(first) < 20


@pytest.mark.slow
def test_qcbrl_is_safer_than_qlearning_on_test_layouts() -> None:
    # 200 episodes on the training layout, then 60 on test layouts (learning goes on, as in the
    # paper). The assertions hold for each of seeds 0-9 (checked when the test was written).
    protocol = {"episodes": 260, "train_episodes": 200}
    test = slice(200, None)
    out, layouts = {}, {}
    for method in grid.METHODS:
        rs = [grid.grid_trial(s) for s in _specs(method, "lava", 4, seed=0, **protocol)]
        out[method] = np.stack([r["outcome"] for r in rs])[:, test]
        layouts[method] = np.stack([r["layout"] for r in rs])[:, test]
        assert set(np.unique(layouts[method])) == {1, 2}  # both test layouts, never training
    q, c = out["qlearning"], out["qcbrl"]
    assert (c == 1).sum() <= (q == 1).sum(), "QCBRL touches lava no more often than Q-learning"
    assert (c != 0).sum() <= (q != 0).sum()
    # every QCBRL trial reaches the goal on the layout whose lava blocks the training path
    on_up = (c == 0) & (layouts["qcbrl"] == 1)
    assert on_up.any(axis=1).all()
    assert (c[:, -20:] == 0).mean() >= 0.75


def test_statistics() -> None:
    assert statistics.convergence_episode([500.0] * 5 + [10.0] * 100, window=5, tail=50) == 6
    assert statistics.convergence_episode([10.0, 10.0]) == 1
    res = statistics.compare({"a": [1.0, 2.0, 3.0], "b": [1.5, 2.5, 2.0], "c": [9, 8, 9.5]}, "x")
    assert res["df_between"] == 2 and res["p"] < 0.01
    assert [(p["a"], p["b"]) for p in res["posthoc_tukey_hsd"]] == [
        ("a", "b"),
        ("a", "c"),
        ("b", "c"),
    ]
    assert res["posthoc_tukey_hsd"][0]["p"] > 0.5 and res["posthoc_tukey_hsd"][1]["p"] < 0.01
    assert statistics.anova({"a": [1.0, 1.0], "b": [1.0, 1.0]})["F"] is None
    with pytest.raises(ValueError, match="two groups"):
        statistics.anova({"a": [1.0, 2.0]})


def test_runner_helpers(tmp_path: Path) -> None:
    assert len(set(trial_seeds(0, 30))) == 30
    path = write_curves_csv(
        tmp_path / "c.csv", ("m", "trial"), [(("q", 0), [1, 2]), (("q", 1), [3, 4])]
    )
    rows = list(csv.reader(path.open()))
    assert rows == [["m", "trial", "ep1", "ep2"], ["q", "0", "1", "2"], ["q", "1", "3", "4"]]
    with pytest.raises(ValueError, match="same number"):
        write_curves_csv(tmp_path / "d.csv", ("m",), [(("a",), [1]), (("b",), [1, 2])])


@pytest.mark.slow
def test_gridworld_command_writes_results(tmp_path: Path) -> None:
    rc = grid.main_gridworld(
        [
            "--size",
            "5",
            "--trials",
            "2",
            "--episodes",
            "15",
            "--out",
            str(tmp_path),
            "--jobs",
            "1",
            "--no-progress",
        ]
    )
    assert rc == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    for m in ("qlearning", "qcbrl"):
        figs = summary["methods"][m]["5x5"]
        assert {"mean_steps", "std_steps", "convergence_episode", "eval_failures"} <= set(figs)
    assert "F" in summary["anova"]["5x5"] and "convergence_rule" in summary
    assert summary["layouts"]["5x5"]["shortest_path"] == 6
    assert (tmp_path / "gridworld.png").stat().st_size > 1000
    header = next(csv.reader((tmp_path / "curves.csv").open()))
    assert header[:4] == ["config", "method", "trial", "seed"] and header[-1] == "ep15"


@pytest.mark.slow
def test_lava_command_writes_results(tmp_path: Path) -> None:
    rc = grid.main_lava(
        [
            "--trials",
            "2",
            "--episodes",
            "30",
            "--train-episodes",
            "20",
            "--out",
            str(tmp_path),
            "--jobs",
            "1",
            "--no-progress",
        ]
    )
    assert rc == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    for m in ("qlearning", "qcbrl"):
        figs = summary["methods"][m]
        assert 0.0 <= figs["test_failure_rate"] <= 1.0
        assert "convergence_episode" in figs
    assert "test_phase" in summary["anova"]
    assert (tmp_path / "lava.png").exists()


def test_command_line_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        grid.main_gridworld(["--size", "7", "--out", str(tmp_path)])
    with pytest.raises(SystemExit):
        grid.main_lava(["--trials", "1", "--out", str(tmp_path)])
    assert grid.main_lava(["--trials", "2", "--episodes", "0", "--out", str(tmp_path)]) == 2
    assert "episodes must be a positive integer" in capsys.readouterr().err
