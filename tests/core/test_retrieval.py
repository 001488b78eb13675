"""The fast Retrieve agrees with the reference loop of Algorithm 3 on 10,000 random instances."""

import numpy as np
import pytest

from qcbrl_core.cbr.case import Trust
from qcbrl_core.cbr.case_base import CaseBase
from qcbrl_core.cbr.retrieve import retrieve, retrieve_reference
from qcbrl_core.cbr.similarity import ProblemSpace
from qcbrl_core.qualitative.cnd import distance_cnd, full_cnd, orientation_cnd

CNDS = (full_cnd(), distance_cnd(), orientation_cnd())
THRESHOLDS = (0.0, 0.1, 0.5, 0.75, 0.8, 0.9, 0.95, 1.0)


def _random_space(rng):
    slots = int(rng.integers(1, 6))
    return ProblemSpace(tuple(CNDS[int(k)] for k in rng.integers(0, 3, size=slots)))


def _random_problem(rng, space, near=None):
    if near is not None and rng.random() < 0.6:  # a neighbour-ish problem: many ties
        p = list(near)
        s = int(rng.integers(space.n_slots))
        nb = space.cnds[s].neighbours(p[s])
        p[s] = int(nb[int(rng.integers(len(nb)))])
        return tuple(p)
    return tuple(int(rng.integers(c.size)) for c in space.cnds)


@pytest.mark.slow
def test_fast_and_reference_agree_on_10000_random_instances():
    rng = np.random.default_rng(20240611)
    instances = hits = nulls = exact = 0
    while instances < 10_000:
        space = _random_space(rng)
        cb = CaseBase(space, capacity=int(rng.integers(1, 8)))
        target = int(rng.integers(0, 25))
        seed_problem = _random_problem(rng, space)
        for _ in range(target):
            p = _random_problem(rng, space, seed_problem)
            if cb.find_exact(p) is None:
                cb.insert(p, int(rng.integers(3)), Trust(int(rng.integers(0, 11))))
        for cid in list(cb.ids()):  # exercise swap-removal
            if rng.random() < 0.15:
                cb.remove(cid)
        cases = list(cb)
        for _ in range(5):
            q = _random_problem(rng, space, seed_problem)
            thr = float(THRESHOLDS[int(rng.integers(len(THRESHOLDS)))])
            if rng.random() < 0.3:
                thr = float(rng.random())
            ref = retrieve_reference(q, cases, space, thr)
            fast = retrieve(q, cb, thr)
            assert (None if ref is None else ref.case_id) == (
                None if fast is None else fast.case_id
            ), (space.sizes, q, thr, cases)
            if fast is not None:
                assert fast == ref
                hits += 1
                exact += fast.problem == q
            else:
                nulls += 1
            instances += 1
    assert hits > 2000 and nulls > 1000 and exact > 500  # the instances cover every branch


def test_exact_match_wins_over_higher_trust():
    space = ProblemSpace.uniform(full_cnd(), 2)
    cb = CaseBase(space)
    a = cb.insert((10, 10), 0, Trust(7))
    cb.insert((11, 10), 1, Trust(10))
    assert cb.retrieve((10, 10), 0.5).case_id == a
    assert retrieve_reference((10, 10), list(cb), space, 0.5).case_id == a


def test_tie_break_similarity_then_trust_then_id():
    space = ProblemSpace.uniform(orientation_cnd(), 1)
    cb = CaseBase(space)
    c1 = cb.insert((1,), 0, Trust(8))
    c2 = cb.insert((7,), 1, Trust(9))  # same distance 1 from (0,), more trust
    c3 = cb.insert((2,), 1, Trust(10))  # farther
    assert cb.retrieve((0,), 0.5).case_id == c2
    cb.set_trust(c2, Trust(8))
    assert cb.retrieve((0,), 0.5).case_id == c1  # equal trust: smaller id
    assert cb.retrieve((0,), 0.9) is None  # 3/4 < 0.9
    assert cb.retrieve((3,), 0.75).case_id == c3


@pytest.mark.parametrize("thr", [0.9, 0.1])
def test_threshold_is_inclusive(thr):
    space = ProblemSpace.uniform(full_cnd(), 4)  # M = 32: cutoff 3 for 0.9, 28 for 0.1
    cutoff = space.max_dist_within(thr)
    rng = np.random.default_rng(3)
    base = (1, 1, 1, 1)
    found = {}
    while len(found) < 2:
        p = tuple(int(x) for x in rng.integers(0, 49, size=4))
        d = space.dist_q(base, p)
        if d in (cutoff, cutoff + 1):
            found.setdefault(d, p)
    for d, p in found.items():
        cb = CaseBase(space)
        cb.insert(p, 1)
        got, ref = cb.retrieve(base, thr), retrieve_reference(base, list(cb), space, thr)
        if d == cutoff:
            assert got is not None and ref is not None and got.case_id == ref.case_id
            assert space.sim_q(base, p) >= thr
        else:
            assert got is None and ref is None


def test_empty_case_base_and_bad_query():
    space = ProblemSpace.uniform(full_cnd(), 2)
    cb = CaseBase(space)
    assert cb.retrieve((1, 2), 0.9) is None
    with pytest.raises(ValueError, match="query"):
        cb.retrieve((1, 49), 0.9)
    cb.insert((1, 2), 0)
    with pytest.raises(ValueError, match="already has case"):
        cb.insert((1, 2), 1)
