"""Fuzz the YAML configuration loaders with garbage text, wrong types and odd structures.

``qcbrl_core.config`` must raise :class:`ConfigError` naming the key (or load); each node's
parameter-file reader must raise its documented error (ValueError or a subclass, or
FileNotFoundError) with a message. YAML is always read with ``yaml.safe_load`` (no tags run).
"""

from __future__ import annotations

import math

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from qcbrl_core.config import ConfigError, QcbrlConfig, load_config, load_config_text
from qcbrl_perception.config import ConfigError as PerceptionConfigError
from qcbrl_perception.config import config_from_values, read_parameter_file
from qcbrl_ros.params import load_params_file
from qcbrl_sim_bridge.bridge import BridgeConfig

FUZZ = settings.get_profile("qcbrl-fuzz")

SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8)
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=10,
)
CORE_KEYS = {
    "eopra": ["m", "n", "elevation", "distance_boundaries", "orientation_edges_deg", "bogus"],
    "hfo": ["agent", "rewards", "bogus"],
    "gridworld": ["agent", "rewards"],
}
AGENT_KEYS = [
    "epsilon",
    "gamma",
    "alpha",
    "lam",
    "similarity_threshold",
    "removal_threshold",
    "problem_solver",
    "traces",
    "zzz",
]
GARBAGE_TEXT = st.text(max_size=200) | st.sampled_from(
    [
        "!!python/object/apply:os.system ['echo pwned']",
        "hfo: !!python/name:os.system",
        "[" * 3000,
        "a: &x [1, 2]\nb: *x\n",
        "eopra: {m: 6, m: 7}",
        "\x00\x01\x02",
        "hfo:\n  agent:\n    gamma: .nan",
        "hfo: {agent: {gamma: .inf}}",
    ]
)


@st.composite
def core_documents(draw):
    doc = {}
    for section in draw(st.lists(st.sampled_from([*CORE_KEYS, "extra"]), max_size=3)):
        keys = CORE_KEYS.get(section, ["x"])
        body = {}
        for key in draw(st.lists(st.sampled_from(keys), max_size=3)):
            if key == "agent":
                body[key] = {
                    k: draw(VALUES) for k in draw(st.lists(st.sampled_from(AGENT_KEYS), max_size=3))
                }
            else:
                body[key] = draw(VALUES)
        doc[section] = body if draw(st.booleans()) else draw(VALUES)
    return doc


def _core_ok_or_named(text: str) -> None:
    try:
        cfg = load_config_text(text, "fuzz.yaml")
    except ConfigError as exc:
        assert str(exc)
        return
    assert isinstance(cfg, QcbrlConfig)
    a = cfg.hfo.agent
    for v in (a.epsilon, a.gamma, a.alpha, a.lam, a.similarity_threshold, a.removal_threshold):
        assert math.isfinite(v) and 0.0 <= v <= 1.0, f"an agent parameter out of range: {v}"


@pytest.mark.slow
@FUZZ
@given(GARBAGE_TEXT)
def test_core_config_garbage_text(text):
    _core_ok_or_named(text)


@FUZZ
@given(core_documents())
def test_core_config_wrong_types(doc):
    _core_ok_or_named(yaml.safe_dump(doc, allow_unicode=True))


def test_core_config_unreadable_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ConfigError, match="bad.yaml"):
        load_config(path)
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.yaml")


def _param_documents():
    node = st.sampled_from(["/**", "reasoner_node", "perception_node", "sim_bridge", "other"])
    section = st.fixed_dictionaries({"ros__parameters": VALUES}) | VALUES
    return st.dictionaries(node, section, max_size=3) | VALUES


@pytest.mark.slow
@FUZZ
@given(_param_documents() | GARBAGE_TEXT.map(lambda t: ("text", t)))
def test_node_parameter_files(tmp_path_factory, doc):
    path = tmp_path_factory.mktemp("params") / "node.yaml"
    if isinstance(doc, tuple) and doc[:1] == ("text",):
        path.write_text(doc[1], encoding="utf-8")
    else:
        path.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    try:
        yaml.safe_load(path.read_text(encoding="utf-8"))
        valid_yaml = True
    except yaml.YAMLError:
        valid_yaml = False
    except RecursionError:
        valid_yaml = False
    try:
        load_params_file(path, "reasoner_node")
    except ValueError as exc:
        assert str(path) in str(exc)
    try:
        config_from_values(read_parameter_file(path, "perception_node"))
    except PerceptionConfigError as exc:
        assert str(exc)
    try:
        BridgeConfig.from_yaml(path)
    except ValueError as exc:
        assert str(exc)
    else:
        assert valid_yaml, "invalid YAML accepted by BridgeConfig.from_yaml"


def test_sim_bridge_invalid_yaml_is_a_value_error(tmp_path):
    path = tmp_path / "sim_bridge.yaml"
    path.write_text("sim_bridge: {ros__parameters: [unclosed\n", encoding="utf-8")
    with pytest.raises(ValueError, match="sim_bridge.yaml"):
        BridgeConfig.from_yaml(path)


@pytest.mark.slow
def test_deeply_nested_parameter_file_is_a_clear_error(tmp_path):
    path = tmp_path / "deep.yaml"
    path.write_text("[" * 5000, encoding="utf-8")
    with pytest.raises(ValueError, match="deep.yaml"):
        load_params_file(path, "reasoner_node")
    with pytest.raises(PerceptionConfigError, match="deep.yaml"):
        read_parameter_file(path, "perception_node")
    with pytest.raises(ValueError, match="deep.yaml"):
        BridgeConfig.from_yaml(path)
