"""The public qualitative-state builder, and that the grid and soccer features are built by it."""

import dataclasses
import doctest
import math

import numpy as np
import pytest

from qcbrl_core.cbr import builder as builder_module
from qcbrl_core.cbr.builder import ObjectSlot, Observer, QualitativeStateBuilder
from qcbrl_core.domains.grid_features import GridFeatureConfig, problem_cnds, qualitative_table
from qcbrl_core.domains.gridworld import standard_layout
from qcbrl_core.domains.lava import LAYOUTS
from qcbrl_core.domains.soccer.features import (
    NONE_DISTANCE,
    QualitativeDiscretiser,
    SoccerFeatures,
    compute_features,
    hfo_problem_space,
    hfo_state_builder,
)
from qcbrl_core.domains.soccer.rules import FieldGeometry
from qcbrl_core.qualitative import DEFAULT_EOPRA, EopraConfig, full_cnd, relation_index


def test_doctests():
    result = doctest.testmod(builder_module)
    assert result.attempted > 0 and result.failed == 0


def test_relation_kinds_and_their_cnds():
    b = QualitativeStateBuilder(
        [ObjectSlot("a"), ObjectSlot("b", "distance"), ObjectSlot("c", "orientation")]
    )
    assert b.space.sizes == (49, 6, 8)
    assert b.space.cnds[0] == full_cnd(DEFAULT_EOPRA)
    me = Observer(1.0, 1.0, heading=0.0)
    # every object 1.2 m to the observer's left: left/far, far, left
    p = b.build(me, {"a": (1.0, 2.2), "b": (1.0, 2.2), "c": (1.0, 2.2)})
    assert p == (relation_index(1.2, math.pi / 2), 3, 2)
    assert b.describe(p) == "a=l,f b=f c=l"
    assert b.build(me, {"a": None, "b": None, "c": None}) == (5, 5, 0)  # absent: front, farthest
    assert b.build(me, {"a": (1.0, 1.0), "b": (1.0, 1.0), "c": (2.0, 1.0)})[0] == 48  # EQ


def test_heading_and_elevation():
    b = QualitativeStateBuilder(["goal"])
    ahead = b.build(Observer(0.0, 0.0, heading=-math.pi / 2), {"goal": (0.0, -0.8)})
    assert b.describe(ahead) == "goal=f,c"
    tall = b.build(Observer(0.0, 0.0, -math.pi / 2, elevation=2.0), {"goal": (0.0, -0.8)})
    assert b.describe(tall) == "goal=f,vc"  # the boundaries scale with the elevation


def test_own_config_and_absent_index():
    degrees = EopraConfig(
        m=3, distance_boundaries=(4.0, 8.0), distance_names=("shut", "slit", "open")
    )
    b = QualitativeStateBuilder([ObjectSlot("gap", "distance", degrees, absent=0)])
    assert b.space.sizes == (3,)
    assert b.build_polar({"gap": (10.0, 0.0)}, elevation=5.0) == (2,)  # own config: no scaling
    assert b.build_polar({"gap": None}) == (0,)
    assert b.describe((1,)) == "gap=slit"


@pytest.mark.parametrize(
    ("objects", "message"),
    [
        ({"goal": (1.0, 1.0)}, r"missing \['lava'\]"),
        ({"goal": None, "lava": None, "x": None}, r"unknown \['x'\]"),
        ({"goal": (math.nan, 0.0), "lava": None}, "position of 'goal' must be finite"),
        ({"goal": (1.0,), "lava": None}, r"position of 'goal' must be \(x, y\)"),
    ],
)
def test_bad_objects(objects, message):
    b = QualitativeStateBuilder(["goal", ObjectSlot("lava", "distance")])
    with pytest.raises(ValueError, match=message):
        b.build(Observer(0.0, 0.0), objects)


def test_bad_slots_and_observers():
    with pytest.raises(ValueError, match="relation must be one of"):
        ObjectSlot("a", "angle")
    with pytest.raises(ValueError, match=r"duplicate object names \['a'\]"):
        QualitativeStateBuilder(["a", "a"])
    with pytest.raises(ValueError, match="at least one object slot"):
        QualitativeStateBuilder([])
    with pytest.raises(ValueError, match=r"absent index 9 outside \[0, 6\)"):
        QualitativeStateBuilder([ObjectSlot("a", "distance", absent=9)])
    with pytest.raises(ValueError, match="Observer.heading must be a finite number"):
        Observer(0.0, 0.0, math.inf)
    with pytest.raises(ValueError, match="Observer.elevation must be a finite number > 0"):
        Observer(0.0, 0.0, 0.0, elevation=0.0)
    with pytest.raises(KeyError, match="unknown object 'b'; known: a"):
        QualitativeStateBuilder(["a"]).slot("b")


def _grid_frame(row: int, col: int) -> tuple[float, float]:
    """A cell in the grid features' observer frame: x = north (-row), y = west (-col)."""
    return (-float(row), -float(col))


@pytest.mark.parametrize("hazards", ["rays", "nearest"])
@pytest.mark.parametrize("layout", [standard_layout(5), standard_layout(10), LAYOUTS["lava_train"]])
def test_grid_goal_and_nearest_hazards_are_the_builders_positions(layout, hazards):
    cfg = GridFeatureConfig(hazards=hazards)
    table = qualitative_table(layout, cfg)
    b = cfg.builder
    assert b.space.cnds == tuple(problem_cnds(cfg))
    assert b.names == cfg.slot_names
    goal = _grid_frame(*layout.goal)
    for cell in range(layout.height * layout.width):
        me = Observer(*_grid_frame(*divmod(cell, layout.width)), heading=0.0)
        rel = b.relation(0, *b.polar(me, goal))
        assert table[cell, 0] == rel
        if hazards == "nearest" and layout.hazards:
            # slot 1 is the nearest hazard (ties: the builder gives every tied one's relation)
            dists = {h: math.dist(_grid_frame(*h), (me.x, me.y)) for h in layout.hazards}
            near = min(dists.values())
            options = {
                b.relation(1, *b.polar(me, _grid_frame(*h)))
                for h, d in dists.items()
                if abs(d - near) < 1e-9
            }
            assert table[cell, 1] in options


def test_hfo_space_and_discretiser_are_the_builders():
    b = hfo_state_builder()
    assert hfo_problem_space() == b.space
    assert b.names == ("goal", "open_goal", "opponent")
    q = QualitativeDiscretiser()
    rng = np.random.default_rng(5)
    geo = FieldGeometry()
    for _ in range(500):
        pose = (rng.uniform(-0.5, 4.4), rng.uniform(-3, 3), rng.uniform(-4, 4))
        opp = [tuple(rng.uniform((0, -3), (4.5, 3))) for _ in range(rng.integers(0, 3))]
        f = compute_features(pose, geo, opp)
        polar = {
            "goal": (f.goal_distance, f.goal_angle),
            "open_goal": (math.degrees(f.open_goal_angle), 0.0),
            "opponent": None if not opp else (f.opponent_distance, 0.0),
        }
        assert q(f) == b.build_polar(polar)
        # the goal's relation from the positions, as an observer at the agent's pose sees it
        me = Observer(pose[0], pose[1], pose[2])
        assert q(f)[0] == b.relation(0, *b.polar(me, geo.goal_centre))
    # the slow paths (EQ, wrapped angles) agree too
    for f in (
        SoccerFeatures(0.0, 0.0, 0.0, 0.0),
        SoccerFeatures(2.0, 7.0, 0.1, NONE_DISTANCE),
        SoccerFeatures(2.0, -math.pi, 0.1, 1.0),
    ):
        assert q(f) == b.build_polar(
            {
                "goal": (f.goal_distance, f.goal_angle),
                "open_goal": (math.degrees(f.open_goal_angle), 0.0),
                "opponent": (f.opponent_distance, 0.0),
            }
        )


def test_hfo_builder_follows_the_config_eopra():
    cfg = dataclasses.replace(DEFAULT_EOPRA, elevation=2.0)
    assert hfo_state_builder(cfg).config(0).elevation == 2.0
    assert hfo_state_builder(cfg).config(1).elevation == 1.0  # the open goal's degrees
