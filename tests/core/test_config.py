"""qcbrl_core/data/qcbrl.yaml loads into typed dataclasses; wrong keys and types are named."""

import pytest

from qcbrl_core.config import ConfigError, data_file, load_config, load_config_text

REPO_CONFIG = data_file("qcbrl_core", "qcbrl.yaml")


def test_repository_config_has_the_papers_values():
    cfg = load_config(REPO_CONFIG)
    a = cfg.hfo.agent
    assert (a.epsilon, a.gamma, a.alpha, a.lam) == (0.10, 0.95, 0.10, 0.9375)
    assert (a.similarity_threshold, a.removal_threshold) == (0.9, 0.7)
    assert (cfg.hfo.rewards.success, cfg.hfo.rewards.failure, cfg.hfo.rewards.step) == (
        100.0,
        -500.0,
        -0.1,
    )
    g = cfg.gridworld
    assert g.agent.gamma == 0.9 and g.agent.problem_solver == "q_learning"
    assert (g.rewards.success, g.rewards.failure, g.rewards.step) == (100.0, -100.0, 0.0)
    assert cfg.eopra.distance_boundaries == (0.33, 0.66, 1.0, 1.5, 3.0)
    assert cfg.eopra.orientation_edges_deg[0] == -30.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("hfo: {agent: {gama: 0.5}}", r"hfo\.agent\.gama: unknown key"),
        ("hfo: {agent: {gamma: high}}", r"hfo\.agent\.gamma: expected a number"),
        ("eopra: {m: 6.5}", r"eopra\.m: expected an integer"),
        ("eopra: {distance_boundaries: [0.3, x, 1, 2, 3]}", r"eopra\.distance_boundaries\[1\]"),
        ("eopra: {distance_boundaries: [0.3]}", r"eopra: .*m - 1"),
        ("gridworld: {rewards: {success: true}}", r"gridworld\.rewards\.success"),
        ("hfo: {agent: {similarity_threshold: 1.5}}", r"hfo\.agent: .*similarity_threshold"),
        ("hfo: [1, 2]", r"hfo: expected a mapping"),
        ("lava: {}", r"lava: unknown key"),
        ("hfo: {agent: {gamma: 0.5", "invalid YAML"),
    ],
)
def test_errors_name_the_key(text, match):
    with pytest.raises(ConfigError, match=match):
        load_config_text(text)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "nope.yaml")


def test_empty_file_gives_defaults():
    assert load_config_text("").hfo.agent.lam == 0.9375
