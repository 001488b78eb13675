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
