"""What ``qcbrl system`` hands its nodes (pure: no ROS graph): the humanoid task's referee rules,
the agent methods it accepts."""

from __future__ import annotations

import argparse

import pytest
import yaml

from qcbrl_bringup import system
from qcbrl_core.config import data_file
from qcbrl_reasoner.reasoner_core import METHODS


def _args(fidelity: str) -> argparse.Namespace:
    return argparse.Namespace(
        fidelity=fidelity,
        scenario="1v2",
        seed=0,
        camera_rate=1.0,
        method="qcbrl",
        world_state_timeout=10.0,
        state="ground-truth",
    )


def test_the_humanoid_referee_judges_with_the_humanoid_tasks_rules(tmp_path) -> None:
    """The referee gets qcbrl_sim/data/humanoid.yaml's time limits, near-miss margin and shot speed
    in a
    humanoid run (the sim's own rules use the same), qcbrl_referee/data/referee.yaml's in a fast
    one."""
    own = yaml.safe_load((data_file("qcbrl_sim", "humanoid.yaml")).read_text())
    specs = {s.role: s for s in system.node_specs(_args("humanoid"), tmp_path / "cb.sqlite")}
    referee = specs["referee"].overrides
    rules = own["hfo"]["rules"]
    assert referee["untouched_limit"] == rules["untouched_limit"]
    assert referee["episode_limit"] == rules["episode_limit"]
    assert referee["near_miss_margin"] == rules["near_miss_margin"]
    # An OP3 kick leaves at ~1 m/s: the fast world's 2 m/s would see no shot, so no near miss.
    assert referee["shot_speed"] == own["soccer"]["shot_speed"] < 1.0
    fast = {s.role: s for s in system.node_specs(_args("fast"), tmp_path / "cb.sqlite")}
    assert "shot_speed" not in fast["referee"].overrides


def test_humanoid_referee_params_reads_only_what_the_file_sets(tmp_path) -> None:
    path = tmp_path / "humanoid.yaml"
    path.write_text("soccer:\n  shot_speed: 0.7\nhfo:\n  rules:\n    episode_limit: 60\n")
    assert system.humanoid_referee_params(path) == {"shot_speed": 0.7, "episode_limit": 60.0}
    assert system.humanoid_referee_params(tmp_path / "missing.yaml") == {}


@pytest.mark.parametrize("method", METHODS)
def test_every_reasoner_method_is_accepted_by_qcbrl_system(method: str) -> None:
    assert system.parse_args(["--method", method]).method == method


def test_qcbrl_plus_is_a_method_of_the_system() -> None:
    assert "qcbrl+" in METHODS


def test_a_bad_case_base_or_record_folder_is_refused_before_the_run(tmp_path, capsys) -> None:
    """One argparse line, exit 2, before any node starts (it used to be a traceback after the
    nodes had started, or an error after all the episodes had been played)."""
    not_sqlite = tmp_path / "cases.sqlite"
    not_sqlite.write_text("not a database\n")
    blocked = tmp_path / "a_file"
    blocked.write_text("")
    for argv, needle in [
        (["--case-base", str(not_sqlite)], "not a readable SQLite file"),
        (["--case-base", str(tmp_path / "missing.sqlite")], "no such file"),
        (["--record", str(blocked / "bag")], f"--record {blocked / 'bag'}: cannot write into"),
        (["--record", str(blocked / "bags"), "--trials", "2"], "cannot write into"),
    ]:
        with pytest.raises(SystemExit) as exc:
            system.parse_args(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert needle in err and "Traceback" not in err, err
    assert not_sqlite.read_text() == "not a database\n"  # the user's file is left as it was
