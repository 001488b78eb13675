"""qcbrl_ros.params: one parameter schema, its descriptors and its checks (real rclpy nodes)."""

from __future__ import annotations

import pytest

from qcbrl_ros.params import (
    Param,
    ParamError,
    ParamsFileError,
    Schema,
    load_params_file,
    read_params_file,
)

SCHEMA = Schema(
    "demo_node",
    (
        Param("epsilon", 0.1, "exploration rate", 0.0, 1.0),
        Param("episode_limit", 30.0, "sim s of an episode", 0.1, 1e5),
        Param("seed", 0, "seed", 0, 2**31 - 1),
        Param("method", "qcbrl", "agent", choices=("qcbrl", "sarsa")),
        Param("enabled", True, "on or off"),
        Param("gain", 1.0, "a parameter that may change while running", 0.0, 10.0, read_only=False),
        Param("style", "calm", "changeable", choices=("calm", "bold"), read_only=False),
    ),
)


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("epsilon", "high", "parameter 'epsilon': must be a double, got 'high' (a string)"),
        ("epsilon", 1.5, "parameter 'epsilon': 1.5 is outside [0, 1]"),
        ("epsilon", float("nan"), "must be finite"),
        ("seed", 2.5, "parameter 'seed': must be an integer, got 2.5 (a double)"),
        ("seed", True, "must be an integer, got True (a bool)"),
        ("method", "dqn", "parameter 'method': must be one of qcbrl, sarsa, got 'dqn'"),
        ("enabled", 1, "must be a bool (true or false), got 1 (an integer)"),
        ("epsilonn", 0.2, "'epsilonn': unknown parameter of demo_node (did you mean 'epsilon'?)"),
        ("zzz", 0, "unknown parameter of demo_node (known: epsilon, episode_limit, seed"),
    ],
)
def test_bad_values_are_named(name, value, message) -> None:
    with pytest.raises(ParamError) as err:
        SCHEMA.check(name, value)
    assert message in str(err.value)
    assert err.value.name == name


def test_an_integer_for_a_double_is_accepted_as_a_double() -> None:
    value = SCHEMA.check("episode_limit", 40)
    assert value == 40.0 and isinstance(value, float)


def test_a_schema_refuses_a_bad_default_and_duplicate_names() -> None:
    with pytest.raises(ParamError, match="outside"):
        Param("x", 2.0, "x", 0.0, 1.0)
    with pytest.raises(ValueError, match="twice"):
        Schema("n", (Param("x", 1, "x"), Param("x", 2, "x")))


def test_descriptors_carry_type_range_choices_and_read_only(ros_node) -> None:
    from rcl_interfaces.msg import ParameterType

    node = ros_node("demo_node")
    SCHEMA.declare(node)
    eps, seed, method, gain = node.describe_parameters(["epsilon", "seed", "method", "gain"])
    assert eps.type == ParameterType.PARAMETER_DOUBLE and eps.read_only
    assert eps.description == "exploration rate"
    assert (eps.floating_point_range[0].from_value, eps.floating_point_range[0].to_value) == (
        0.0,
        1.0,
    )
    assert seed.type == ParameterType.PARAMETER_INTEGER
    assert seed.integer_range[0].to_value == 2**31 - 1
    assert method.additional_constraints == "one of: qcbrl, sarsa"
    assert not gain.read_only


def test_overrides_are_checked_and_an_int_for_a_double_is_converted(ros_node) -> None:
    from rclpy.parameter import Parameter

    node = ros_node(
        "demo_node",
        parameter_overrides=[Parameter("episode_limit", value=40), Parameter("seed", value=7)],
    )
    values = SCHEMA.declare(node)
    assert values["episode_limit"] == 40.0 and isinstance(values["episode_limit"], float)
    assert node.get_parameter("episode_limit").type_ == Parameter.Type.DOUBLE
    assert values["seed"] == 7


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (("epsilon", "high"), "parameter 'epsilon': must be a double, got 'high'"),
        (("epsilon", 3.0), "parameter 'epsilon': 3.0 is outside [0, 1]"),
        (("epsilonn", 0.3), "did you mean 'epsilon'?"),
    ],
)
def test_a_bad_override_fails_at_start_up_with_its_name(ros_node, override, message) -> None:
    from rclpy.parameter import Parameter

    node = ros_node("demo_node", parameter_overrides=[Parameter(override[0], value=override[1])])
    with pytest.raises(ParamError) as err:
        SCHEMA.declare(node)
    assert message in str(err.value)


def test_set_parameters_is_checked_and_rejected_with_the_reason(ros_node) -> None:
    from rclpy.parameter import Parameter

    node = ros_node("demo_node")
    SCHEMA.declare(node)
    (bad,) = node.set_parameters([Parameter("gain", value=20.0)])  # the descriptor's range
    assert not bad.successful and "out of range" in bad.reason
    (bad,) = node.set_parameters([Parameter("style", value="wild")])  # the schema's choices
    assert not bad.successful
    assert bad.reason == "parameter 'style': must be one of calm, bold, got 'wild'"
    assert node.get_parameter("style").value == "calm"
    (ok,) = node.set_parameters([Parameter("gain", value=2.5)])
    assert ok.successful and node.get_parameter("gain").value == 2.5
    (ro,) = node.set_parameters([Parameter("epsilon", value=0.2)])
    assert not ro.successful and "read-only" in ro.reason


def test_parameter_files(tmp_path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(
        "/**:\n  ros__parameters: {seed: 1}\ndemo_node:\n  ros__parameters:\n"
        "    epsilon: 0.2\n    ball: {radius: 0.1}\nother:\n  ros__parameters: {seed: 9}\n"
    )
    assert load_params_file(path, "demo_node") == {
        "seed": 1,
        "epsilon": 0.2,
        "ball": {"radius": 0.1},
    }
    for text, message in [
        ("demo_node: [1, 2", "invalid YAML"),
        ("- 1\n- 2\n", "expected a mapping of node names"),
        ("demo_node: {epsilon: 0.2}\n", "demo_node: expected 'ros__parameters: {...}'"),
        ("demo_node: {ros__parameters: [1]}\n", "expected 'ros__parameters"),
    ]:
        path.write_text(text)
        with pytest.raises(ParamsFileError) as err:
            read_params_file(path)
        assert str(path) in str(err.value) and message in str(err.value), err.value
    with pytest.raises(ParamsFileError, match="not found"):
        read_params_file(tmp_path / "missing.yaml")
