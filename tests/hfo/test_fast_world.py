"""The fast world's model optimisations change nothing but the speed.

Explicit contact pairs (instead of contype/conaffinity) and the geoms a non-visual world leaves
out give the same episodes, float for float, as the world built the plain way
(``FastPlayerBuilder.contact_pairs = False``: bitmasks, every geom); so does switching MuJoCo's
profiler off.
"""

import hashlib
import math

import mujoco
import numpy as np
import pytest

from qcbrl_core.domains.soccer.rules import Outcome, PlaySnapshot, judge
from qcbrl_sim import mujoco_timers
from qcbrl_sim.fast_players import SPEED_LIMIT, FastPlayerBuilder
from qcbrl_sim.hfo_env import HfoEnv


def _trace_hash(scenario, seed, decisions, visual=False, after_build=None):
    """Hash of everything an episode shows (observations, rewards, infos) and of the state
    after each decision, for random actions (``after_build()`` runs once the env is built)."""
    env = HfoEnv(scenario, seed=seed, visual=visual)
    if after_build is not None:
        after_build()
    d = env.world.data
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    obs, info = env.reset()
    for _ in range(decisions):
        obs, r, term, _, info = env.step(int(rng.integers(2)))
        for row in (obs.qualitative, obs.numeric.tobytes(), r, term, info):
            h.update(repr(row).encode())
        h.update(d.qpos.tobytes() + d.qvel.tobytes() + d.ctrl.tobytes())
        if term:
            obs, info = env.reset()
    return h.hexdigest(), env.world.model


@pytest.fixture
def bitmask_world(monkeypatch):
    """Build fast worlds the plain way; count the physics steps that had a contact."""
    monkeypatch.setattr(FastPlayerBuilder, "contact_pairs", False)
    counts = {"steps": 0, "with_contact": 0}
    mj_step = mujoco.mj_step

    def counting_step(m, d, nstep=1):
        for _ in range(nstep):  # mj_step(m, d, n) is n single steps
            mj_step(m, d)
            counts["steps"] += 1
            counts["with_contact"] += d.ncon > 0

    monkeypatch.setattr(mujoco, "mj_step", counting_step)
    return counts


@pytest.mark.slow
@pytest.mark.parametrize("visual", [False, True])
@pytest.mark.parametrize("scenario", ["1v0", "1v1", "1v2"])
def test_the_fast_world_plays_as_the_bitmask_world(scenario, visual, request):
    fast, model = _trace_hash(scenario, 3, 1500, visual)
    assert model.npair > 0 and not model.geom_contype.any() and not model.geom_conaffinity.any()
    counts = request.getfixturevalue("bitmask_world")
    plain, plain_model = _trace_hash(scenario, 3, 1500, visual)
    assert plain_model.npair == 0
    assert counts["with_contact"] > 50  # the ball hit posts, nets and players
    assert fast == plain


def test_the_fast_world_pairs_the_ball_with_what_it_can_reach():
    for visual in (False, True):
        m = HfoEnv("1v2", visual=visual).world.model
        pairs = {
            frozenset((m.geom(m.pair_geom1[i]).name, m.geom(m.pair_geom2[i]).name))
            for i in range(m.npair)
        }
        reachable = {"attacker", "goalkeeper", "defender1"} | {
            f"goal_attacked_{part}" for part in ("post_left", "post_right", "net_back")
        }
        reachable |= {"goal_attacked_net_left", "goal_attacked_net_right"}
        assert pairs == {frozenset(("ball", g)) for g in reachable}


def test_a_visual_world_keeps_every_geom_and_a_plain_one_only_what_can_collide():
    def names(model):
        return {model.geom(i).name for i in range(model.ngeom)}

    plain = HfoEnv("1v2", visual=False).world.model
    visual = HfoEnv("1v2", visual=True).world.model
    assert names(plain) == {"ball", "attacker", "goalkeeper", "defender1"} | {
        f"goal_attacked_{p}"
        for p in ("post_left", "post_right", "net_back", "net_left", "net_right")
    }
    assert {"ground", "line_halfway", "attacker_front", "goal_own_net_back"} <= names(visual)
    assert {"goal_attacked_crossbar", "goal_attacked_net_top"} <= names(visual)


def test_the_own_goal_is_beyond_the_reach_of_a_period():
    """Play ends (OUT_OF_BOUNDS) once the ball is wholly behind the half-way line, judged every
    control period; even a shot 8 standard deviations hard plus a bounce off the fastest player
    cannot carry it from there to the own goal within a period."""
    env = HfoEnv("1v2")
    g, p = env.geometry, env.params
    r = p.ball.radius
    assert judge(PlaySnapshot((-r - 1e-9, 0.0, r), False, 0.0, 1.0), g) == Outcome.OUT_OF_BOUNDS
    fastest = p.offense.shot_power * (1.0 + 8.0 * p.offense.shot_noise_power)
    fastest += 2.0 * math.sqrt(2.0) * SPEED_LIMIT
    own_goal_front = -g.goal_x  # the own goal's posts and nets lie behind its line
    assert -r - fastest * env.period > own_goal_front + r


def test_the_fast_environment_turns_the_profiler_off_and_it_changes_nothing():
    callback = mujoco_timers._timer_callback()
    saved = callback.value
    try:
        env = HfoEnv("1v2")
        assert mujoco_timers.profiler_installed() is False
        env.reset(seed=1)
        env.step(1)
        assert env.world.data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration == 0.0
        off, _ = _trace_hash("1v2", 4, 300)
        calls = []

        def timer():
            calls.append(None)
            return float(len(calls))

        on, _ = _trace_hash("1v2", 4, 300, after_build=lambda: mujoco.set_mjcb_time(timer))
        assert calls  # the profiler ran
        assert on == off
    finally:
        mujoco.set_mjcb_time(None)
        callback.value = saved
