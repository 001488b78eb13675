"""The parameter schema, qcbrl_perception/data/perception.yaml and bad values."""

from __future__ import annotations

from pathlib import Path

import pytest

from qcbrl_core.config import data_file
from qcbrl_perception.config import (
    PARAMETERS,
    ConfigError,
    config_from_values,
    defaults,
    load_config,
    read_parameter_file,
)

REPO_YAML = data_file("qcbrl_perception", "perception.yaml")


def test_repository_file_lists_every_parameter_once() -> None:
    values = read_parameter_file(REPO_YAML)
    assert set(values) == {p.name for p in PARAMETERS}
    config = load_config(REPO_YAML)
    assert config.goalpost.goal_width == values["goalpost.goal_width"]
    assert config.colours["goalkeeper"].hsv.wraps


def test_defaults_are_in_range() -> None:
    config_from_values(defaults())


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"ball.radius": -1.0}, "outside"),
        ({"ball.min_area": 2.5}, "must be an integer"),
        ({"ball.enabled": "yes"}, "true or false"),
        ({"ball.colour": 3}, "'ball.colour': unknown parameter of perception_node"),
        ({"camera.height": float("nan")}, "finite"),
        ({"ball.s_min": 200, "ball.s_max": 100}, "must not exceed"),
    ],
)
def test_bad_values(values: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        config_from_values(values)


def test_bad_files(tmp_path: Path) -> None:
    bad = tmp_path / "p.yaml"
    bad.write_text("other_node:\n  ros__parameters: {a: 1}\n")
    with pytest.raises(ConfigError, match="no 'perception_node:'"):
        read_parameter_file(bad)
    bad.write_text("/**:\n  ros__parameters:\n    camera: {height: 0.5}\n")
    assert load_config(bad).mount.height == 0.5
    bad.write_text("perception_node: [1, 2")
    with pytest.raises(ConfigError, match="invalid YAML"):
        read_parameter_file(bad)


def test_repository_file_holds_the_defaults_but_the_measured_camera_mount() -> None:
    """perception_node without a parameter file must run the pipeline the file configures."""
    from qcbrl_perception.config import defaults, read_parameter_file

    values = read_parameter_file(REPO_YAML)
    differ = {k for k, v in values.items() if defaults()[k] != v}
    assert differ <= {"camera.height", "camera.pitch", "camera.offset_x"}, differ
