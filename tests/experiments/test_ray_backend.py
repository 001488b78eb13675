"""``--backend ray`` gives the summaries of ``--jobs`` (a real local Ray instance), and the
calibration sweep of ``qcbrl calibrate hfo``."""

import json

import pytest

from qcbrl_core.experiments import grid
from qcbrl_core.experiments.grid import GridProtocol, run_gridworld, run_lava
from qcbrl_tools.experiments import calibrate, hfo

#: What differs between two runs of the same trials: how and how fast they ran.
VOLATILE = {"jobs", "backend", "wall_time_s", "wall_s", "cpu_s", "cpu_count"}


def _stable(summary: dict) -> dict:
    return json.loads(json.dumps({k: v for k, v in summary.items() if k not in VOLATILE}))


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray instance for the module (the backend joins an initialised Ray)."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()


@pytest.mark.slow  # a real local Ray instance takes seconds to start
def test_gridworld_and_lava_same_summary(tmp_path, local_ray):
    protocol = GridProtocol(episodes=6, train_episodes=3)
    a = run_gridworld([5], 2, protocol, tmp_path / "jobs", seed=3, jobs=2, progress=False)
    b = run_gridworld(
        [5], 2, protocol, tmp_path / "ray", seed=3, jobs=2, progress=False, backend="ray"
    )
    assert b["backend"] == "ray" and a["backend"] == "processes"
    assert _stable(a) == _stable(b)
    for name in ("curves.csv", "outcomes.csv"):
        assert (tmp_path / "jobs" / name).read_bytes() == (tmp_path / "ray" / name).read_bytes()
    a = run_lava(2, protocol, tmp_path / "lj", seed=4, jobs=2, progress=False)
    b = run_lava(2, protocol, tmp_path / "lr", seed=4, jobs=2, progress=False, backend="ray")
    assert _stable(a) == _stable(b)


@pytest.mark.slow  # a real local Ray instance takes seconds to start
def test_hfo_same_summary(tmp_path, local_ray):
    kw = {"trials": 2, "episodes": 4, "seed": 5, "jobs": 2, "progress": False}
    a = hfo.run("1v1", ["rl", "random"], out=tmp_path / "jobs", **kw)
    b = hfo.run("1v1", ["rl", "random"], out=tmp_path / "ray", backend="ray", **kw)
    assert _stable(a) == _stable(b)
    assert a["methods"]["rl"]["trials"] == 2
    trials = sorted(p.name for p in (tmp_path / "ray" / "trials").iterdir())
    for name in trials:
        assert (tmp_path / "jobs" / "trials" / name).read_bytes() == (
            tmp_path / "ray" / "trials" / name
        ).read_bytes()


@pytest.mark.slow  # a real local Ray instance takes seconds to start
def test_cli_backend_ray(tmp_path, local_ray, capsys):
    out = tmp_path / "cli"
    argv = ["--size", "5", "--trials", "2", "--episodes", "3", "--out", str(out), "--no-progress"]
    assert grid.main_gridworld([*argv, "--backend", "ray", "--jobs", "2"]) == 0
    assert json.loads((out / "summary.json").read_text())["backend"] == "ray"
    with pytest.raises(SystemExit) as exc:
        grid.main_gridworld([*argv, "--address", "auto"])
    assert exc.value.code == 2
    assert "--address needs --backend ray" in capsys.readouterr().err


@pytest.mark.slow  # a real local Ray instance takes seconds to start
def test_calibration_grid_same_on_ray(tmp_path, local_ray):
    axes = calibrate.parse_axes(
        ["offense.shot_noise_angle", "goalkeeper.speed"], ["0.1,0.5", "0.07"]
    )
    kw = {"trials": 2, "episodes": 3, "seed": 7, "jobs": 2, "progress": False}
    a = calibrate.run_calibration("1v1", axes, ["rl", "random"], **kw)
    b = calibrate.run_calibration("1v1", axes, ["rl", "random"], backend="ray", **kw)
    assert _stable(a) == _stable(b)
    assert [p["label"] for p in a["points"]] == [
        "offense.shot_noise_angle=0.1,goalkeeper.speed=0.07",
        "offense.shot_noise_angle=0.5,goalkeeper.speed=0.07",
    ]
    table = calibrate.markdown(a).splitlines()
    assert table[2].startswith("| `offense.shot_noise_angle` | `goalkeeper.speed` | rl goals")
    assert len(table) == 4 + 2  # caption, blank, header, rule, one row per point


def test_calibration_points_change_the_world(tmp_path):
    axes = calibrate.parse_axes(["offense.shot_noise_angle"], ["0.0,1.5"])
    res = calibrate.run_calibration(
        "1v0", axes, ["random"], trials=2, episodes=30, seed=1, jobs=1, progress=False
    )
    accurate, wild = (p["methods"]["random"]["goals"]["mean"] for p in res["points"])
    assert accurate > wild  # a shot noise of 1.5 rad misses the open goal far more often


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--param", "offense.shot_noise_angle", "--values", "x"], "expected comma-separated"),
        (["--param", "offense.nope", "--values", "1"], "nope: unknown key"),
        (["--param", "start.ball_x", "--values", "1"], "only single numbers"),
        (["--param", "offense.shot_power", "--values", "-1"], "must be >= 0"),
        (["--param", "offense.shot_power", "--values", "1", "--methods", "qcbrl"], "non-CBR"),
    ],
)
def test_calibrate_bad_input(tmp_path, capsys, argv, message):
    code = calibrate.main([*argv, "--trials", "2", "--episodes", "1", "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("qcbrl calibrate hfo: ") and message in err
    assert "Traceback" not in err
