"""The speed-ups of the HFO hot path give the same floats as the straightforward formulas.

Each optimised function is compared, with exact equality, with a plain reference on random
inputs (and on the edge cases of its branches); the whole environment is compared with its
reference loop (``HfoEnv._run_players``, through the Player interface) decision by decision.
"""

import dataclasses
import math

import numpy as np
import pytest

from qcbrl_core.domains.soccer.features import (
    QualitativeDiscretiser,
    SoccerFeatures,
    compute_features,
    largest_open_gap,
    open_goal_config,
    wrap_angle,
)
from qcbrl_core.domains.soccer.rules import FieldGeometry, random_start
from qcbrl_core.qualitative import DEFAULT_EOPRA, EopraConfig, discretise_distance, relation_index
from qcbrl_sim import behaviours
from qcbrl_sim.hfo_env import HfoEnv, default_params

G = FieldGeometry()
P = default_params()


# -- straightforward references (the formulas as first written) ------------------------------
def ref_largest_open_gap(origin, geometry, opponents, blocker_radius):
    ox, oy = origin
    (lx, ly), (rx, ry) = geometry.posts
    left = math.atan2(ly - oy, lx - ox)
    right = math.atan2(ry - oy, rx - ox)
    if left < right:
        return 0.0, math.atan2(-oy, geometry.goal_x - ox)
    gaps = [(right, left)]
    for px, py in opponents:
        d = math.hypot(px - ox, py - oy)
        if d <= 1e-9 or px < ox - blocker_radius:
            continue
        if px > geometry.goal_x + blocker_radius:
            continue
        bearing = math.atan2(py - oy, px - ox)
        half = math.asin(min(1.0, blocker_radius / d))
        lo, hi = bearing - half, bearing + half
        nxt = []
        for a, b in gaps:
            if hi <= a or lo >= b:
                nxt.append((a, b))
                continue
            if lo > a:
                nxt.append((a, lo))
            if hi < b:
                nxt.append((hi, b))
        gaps = nxt
    if not gaps:
        return 0.0, math.atan2(-oy, geometry.goal_x - ox)
    a, b = max(gaps, key=lambda g: g[1] - g[0])
    return b - a, 0.5 * (a + b)


def ref_compute_features(agent_pose, goal, opponents, blocker_radius):
    x, y, yaw = agent_pose
    gx, gy = goal.goal_centre
    goal_distance = math.hypot(gx - x, gy - y)
    goal_angle = wrap_angle(math.atan2(gy - y, gx - x) - yaw)
    width, middle = ref_largest_open_gap((x, y), goal, opponents, blocker_radius)
    opp_distance, opp_angle = 10.0, 0.0
    for px, py in opponents:
        d = math.hypot(px - x, py - y)
        if d < opp_distance:
            opp_distance = d
            opp_angle = wrap_angle(math.atan2(py - y, px - x) - yaw)
    return SoccerFeatures(goal_distance, goal_angle, width, opp_distance, middle, opp_angle)


def ref_qwd(f, cfg):
    return (
        relation_index(f.goal_distance, f.goal_angle, cfg),
        discretise_distance(math.degrees(f.open_goal_angle), open_goal_config()),
        discretise_distance(f.opponent_distance, cfg),
    )


def _opponents(rng, n):
    """Opponents anywhere around the goal mouth, some on top of one another or of the agent."""
    pts = [(float(rng.uniform(-1.0, 5.5)), float(rng.uniform(-3.5, 3.5))) for _ in range(n)]
    if n >= 2 and rng.random() < 0.2:
        pts[1] = pts[0]
    return pts


# -- features (shared with the referee and the humanoid system) ------------------------------
def test_largest_open_gap_equals_the_reference_on_random_layouts():
    rng = np.random.default_rng(0)
    for _ in range(20000):
        origin = (float(rng.uniform(-1.0, 5.0)), float(rng.uniform(-3.5, 3.5)))
        opp = _opponents(rng, int(rng.integers(0, 5)))
        if rng.random() < 0.1:
            opp.append(origin)  # an opponent on the agent (d = 0)
        radius = float(rng.choice([0.0, 0.19, 0.5, 3.0]))  # 3.0: wider than a close opponent
        assert largest_open_gap(origin, G, opp, radius) == ref_largest_open_gap(
            origin, G, opp, radius
        )


def test_largest_open_gap_keeps_the_first_of_equal_gaps():
    # An opponent exactly on the goal's axis splits the mouth into two equal gaps.
    w, m = largest_open_gap((2.0, 0.0), G, [(3.0, 0.0)], 0.19)
    assert (w, m) == ref_largest_open_gap((2.0, 0.0), G, [(3.0, 0.0)], 0.19)
    assert m < 0.0  # the right-hand gap comes first


@pytest.mark.slow
def test_compute_features_equals_the_reference_on_random_layouts():
    rng = np.random.default_rng(1)
    for _ in range(20000):
        pose = (
            float(rng.uniform(-1.0, 5.0)),
            float(rng.choice([0.0, -0.0, rng.uniform(-3.5, 3.5)])),
            float(rng.uniform(-7.0, 7.0)),
        )
        opp = _opponents(rng, int(rng.integers(0, 4)))
        assert compute_features(pose, G, opp, 0.19) == ref_compute_features(pose, G, opp, 0.19)


@pytest.mark.parametrize("cfg", [DEFAULT_EOPRA, EopraConfig(elevation=1.7)])
def test_qualitative_discretiser_equals_the_eopra_functions(cfg):
    qwd = QualitativeDiscretiser(cfg)
    rng = np.random.default_rng(2)
    edges = [math.radians(e) for e in cfg.orientation_edges_deg]
    for i in range(6000):
        angle = float(rng.uniform(-12.0, 12.0))
        if i % 7 == 0:
            angle = float(rng.choice(edges + [edges[0] + 2 * math.pi, math.pi, -math.pi]))
        dist = float(rng.choice([0.0, rng.uniform(0.0, 0.4), rng.uniform(0.0, 8.0)]))
        if i % 11 == 0:
            dist = float(rng.choice(cfg.scaled_distance_boundaries))
        width = float(rng.choice([0.0, math.radians(8.0), rng.uniform(0.0, 2.0)]))
        opp = float(rng.choice([10.0, 0.0, rng.uniform(0.0, 6.0)]))
        f = SoccerFeatures(dist, angle, width, opp)
        assert qwd(f) == ref_qwd(f, cfg)


@pytest.mark.parametrize(
    "f",
    [
        SoccerFeatures(math.nan, 0.0, 0.1, 1.0),
        SoccerFeatures(1.0, math.inf, 0.1, 1.0),
        SoccerFeatures(1.0, 0.0, -0.1, 1.0),
        SoccerFeatures(1.0, 0.0, 0.1, -1.0),
        SoccerFeatures(1.0, 0.0, 0.1, math.nan),
    ],
)
def test_qualitative_discretiser_rejects_what_the_eopra_functions_reject(f):
    with pytest.raises(ValueError):
        ref_qwd(f, DEFAULT_EOPRA)
    with pytest.raises(ValueError):
        QualitativeDiscretiser()(f)


def test_random_start_equals_the_layout_computed_on_numpy_floats():
    for seed in range(50):
        layout = random_start(np.random.default_rng(seed), 2, True)
        expected = np.random.default_rng(seed).random(7)  # numpy float64 arithmetic below
        bx = float(0.3 + (1.2 - 0.3) * expected[0])
        by = float(-2.0 + (2.0 - -2.0) * expected[1])
        assert layout.ball == (bx, by)
        assert layout.goalkeeper[1] == float(-0.3 + (0.3 - -0.3) * expected[2])
        assert layout.defenders[1][:2] == (
            float(2.0 + (3.6 - 2.0) * expected[5]),
            float(-1.5 + (1.5 - -1.5) * expected[6]),
        )


# -- behaviours -------------------------------------------------------------------------------
def _ball_states(rng, n):
    for i in range(n):
        pose = (
            float(rng.uniform(-0.5, 5.0)),
            float(rng.uniform(-3.2, 3.2)),
            float(rng.uniform(-7.0, 7.0)),
        )
        if i % 5 == 0:
            ball = (pose[0], pose[1])  # on the player: a zero-length move
        elif i % 5 == 1:
            ball = (pose[0] + float(rng.uniform(-0.3, 0.3)), pose[1])  # within the slow zone
        else:
            ball = (float(rng.uniform(-0.5, 5.0)), float(rng.uniform(-3.2, 3.2)))
        vel = (float(rng.normal(0.0, 2.0)), float(rng.normal(0.0, 2.0)))
        if i % 3 == 0:
            vel = (0.0, 0.0)
        yield pose, ball, vel


def test_chase_equals_go_to_the_intercept_point():
    rng = np.random.default_rng(3)
    for pose, ball, vel in _ball_states(rng, 20000):
        for speed, slow in ((P.player.speed, 0.05), (P.defender.speed, 0.05), (0.3, 0.5)):
            target = behaviours.intercept_point((pose[0], pose[1]), speed, ball, vel)
            expected = behaviours.go_to(pose, target, speed, ball, P.player.turn_rate, slow=slow)
            got = behaviours.chase(*pose, *ball, *vel, speed, P.player.turn_rate, slow)
            assert got == expected


def test_chase_with_a_standoff_equals_go_to_behind_the_intercept_point():
    rng = np.random.default_rng(13)
    goal = G.goal_centre
    for pose, ball, vel in _ball_states(rng, 20000):
        for standoff in (0.22, 0.5):
            xy = (pose[0], pose[1])
            target = behaviours.intercept_point(xy, P.player.speed, ball, vel, standoff)
            target = behaviours.behind(target, goal, standoff)
            expected = behaviours.go_to(
                pose, target, P.player.speed, ball, P.player.turn_rate, 0.05
            )
            got = behaviours.chase(
                *pose, *ball, *vel, P.player.speed, P.player.turn_rate, 0.05, standoff, *goal
            )
            assert got == expected


def test_move_to_ball_and_the_defenders_follow_their_definitions():
    rng = np.random.default_rng(4)
    goal = G.goal_centre
    standoff = P.offense.approach_distance
    assert standoff > 0 and P.defender.mark_distance > 0
    chaser = dataclasses.replace(P, defender=dataclasses.replace(P.defender, mark_distance=0.0))
    mark = behaviours.Defender(P, goal)
    for pose, ball, vel in _ball_states(rng, 4000):
        xy = (pose[0], pose[1])
        t = behaviours.intercept_point(xy, P.player.speed, ball, vel, standoff)
        assert behaviours.move_to_ball(pose, ball, vel, P, goal) == behaviours.go_to(
            pose,
            behaviours.behind(t, goal, standoff),
            P.player.speed,
            ball,
            P.player.turn_rate,
            slow=0.05,
        )
        # A chasing defender closes down the interception point...
        t = behaviours.intercept_point(xy, P.defender.speed, ball, vel)
        chase = behaviours.go_to(pose, t, P.defender.speed, ball, P.player.turn_rate, slow=0.05)
        assert behaviours.defender(pose, ball, vel, chaser, goal) == chase
        # ...a marking one stands in the shooting lane until the ball comes close.
        d = P.defender
        near = math.hypot(ball[0] - pose[0], ball[1] - pose[1]) < d.engage_distance
        lane = behaviours.mark_point(ball, goal, d.mark_distance, d.mark_goal_distance)
        expected = (
            chase
            if near
            else behaviours.go_to(pose, lane, d.speed, ball, P.player.turn_rate, slow=0.1)
        )
        assert behaviours.defender(pose, ball, vel, P, goal) == expected
        assert mark(*pose, *ball, *vel) == expected


def test_the_mark_point_stays_on_the_ball_goal_line_and_off_the_goal():
    goal = G.goal_centre
    rng = np.random.default_rng(8)
    for _ in range(2000):
        ball = (float(rng.uniform(0.0, 4.4)), float(rng.uniform(-3.0, 3.0)))
        m = behaviours.mark_point(ball, goal, 1.5, 1.0)
        to_goal = math.hypot(goal[0] - ball[0], goal[1] - ball[1])
        along = math.hypot(m[0] - ball[0], m[1] - ball[1])
        cross = (m[0] - ball[0]) * (goal[1] - ball[1]) - (m[1] - ball[1]) * (goal[0] - ball[0])
        assert abs(cross) < 1e-9
        assert along == pytest.approx(min(1.5, max(0.0, to_goal - 1.0)), abs=1e-9)


def test_goalkeeper_object_equals_the_goalkeeper_function():
    keeper = behaviours.Goalkeeper(P, G)
    rng = np.random.default_rng(5)
    branches = set()
    for i in range(30000):
        pose = (
            float(rng.uniform(3.5, 4.6)),
            float(rng.uniform(-1.6, 1.6)),
            float(rng.uniform(-7.0, 7.0)),
        )
        if i % 4 == 0:  # a shot rolling at the goal, maybe wide
            ball = (float(rng.uniform(1.0, 4.4)), float(rng.uniform(-3.0, 3.0)))
            vel = (float(rng.uniform(0.4, 5.0)), float(rng.normal(0.0, 1.5)))
        elif i % 4 == 1:  # close to the keeper: a rush
            ball = (pose[0] - float(rng.uniform(0.0, 1.3)), pose[1] + float(rng.normal(0, 0.5)))
            vel = (float(rng.normal(0.0, 0.3)), float(rng.normal(0.0, 0.3)))
        elif i % 4 == 2:  # the ball on the goal centre, or the keeper at its target
            ball = (G.goal_x, 0.0) if i % 8 == 2 else (pose[0], pose[1])
            vel = (0.0, 0.0)
        else:
            ball = (float(rng.uniform(-0.5, 4.5)), float(rng.uniform(-3.2, 3.2)))
            vel = (float(rng.normal(0.0, 2.0)), float(rng.normal(0.0, 2.0)))
        _, _, slow = behaviours.goalkeeper_target(pose, ball, vel, P, G)
        branches.add(slow)
        assert keeper(*pose, *ball, *vel) == behaviours.goalkeeper(pose, ball, vel, P, G)
    assert branches == {0.02, 0.1}


# -- the environment ----------------------------------------------------------------------------
def _trace(scenario, seed, fast, decisions=400):
    env = HfoEnv(scenario, seed=seed)
    assert env.fast_path  # the fast fidelity's players expose their state addresses
    env.fast_path = fast
    rng = np.random.default_rng(seed + 100)
    rows = []

    def state():
        d = env.world.data
        return (d.qpos.tobytes(), d.qvel.tobytes(), d.ctrl.tobytes(), env._t, env.physics_steps)

    obs, info = env.reset()
    rows.append((obs.qualitative, obs.numeric.tobytes(), repr(info), state()))
    for _ in range(decisions):
        obs, r, term, trunc, info = env.step(int(rng.integers(2)))
        rows.append((obs.qualitative, obs.numeric.tobytes(), r, term, repr(info), state()))
        if term:
            obs, info = env.reset()
            rows.append((obs.qualitative, obs.numeric.tobytes(), repr(info), state()))
    return rows


@pytest.mark.parametrize("scenario", ["1v0", "1v1", "1v2"])
@pytest.mark.parametrize("seed", [0, 5])
def test_fast_loop_reproduces_the_player_interface_loop_bit_for_bit(scenario, seed):
    assert _trace(scenario, seed, fast=True) == _trace(scenario, seed, fast=False)


def test_a_reset_without_forward_simulates_the_same():
    a, b = HfoEnv("1v2"), HfoEnv("1v2")
    poses = {"attacker": (1.0, 0.5, 0.0), "goalkeeper": (4.2, 0.1, math.pi)}
    poses["defender1"] = (2.0, 0.4, math.pi)
    a.world.reset((1.3, 0.5), poses)
    b.world.reset((1.3, 0.5), poses, forward=False)
    for w in (a.world, b.world):
        w.by_name["attacker"].command_field(0.5, -0.1, 0.3)
        w.request_kick(2.0, 0.3)
        w.step(25)
    for field in ("qpos", "qvel", "xpos", "qacc"):
        np.testing.assert_array_equal(getattr(a.world.data, field), getattr(b.world.data, field))
