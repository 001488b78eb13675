"""``qcbrl bench retrieval``: latency of the fast and the reference Retrieve (Algorithm 3).

Random case bases of 4-object problems over the full 49-relation CND, random queries that have no
exact match (so the whole case base is scanned), all from one seeded generator. Prints one JSON
object with ``--json``: cases, fast_median_ms, reference_median_ms, speedup, case_base_mb (peak
memory traced while building the case base) and a few more details.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import tracemalloc

import numpy as np

from qcbrl_core.cbr.case import Trust
from qcbrl_core.cbr.case_base import CaseBase
from qcbrl_core.cbr.retrieve import retrieve_reference
from qcbrl_core.cbr.similarity import ProblemSpace
from qcbrl_core.qualitative.cnd import full_cnd

SLOTS = 4


def _unique_problems(rng: np.random.Generator, n: int, size: int) -> np.ndarray:
    """``n`` distinct random problems of ``SLOTS`` relations in ``[0, size)``."""
    if n > size**SLOTS:
        raise ValueError(f"at most {size**SLOTS} distinct problems exist, asked for {n}")
    out = np.zeros((0, SLOTS), dtype=np.int64)
    while len(out) < n:
        more = rng.integers(0, size, size=(2 * (n - len(out)) + 16, SLOTS))
        out = np.unique(np.concatenate([out, more]), axis=0)
    return out[rng.permutation(len(out))[:n]]


def build_case_base(
    space: ProblemSpace, problems: list[list[int]], actions: list[int], trust: list[int]
) -> CaseBase:
    """A case base holding ``problems`` with the given actions and trust tenths."""
    cb = CaseBase(space, capacity=len(problems))
    for p, a, t in zip(problems, actions, trust, strict=True):
        cb.insert(p, a, Trust(t))
    return cb


def run(cases: int, queries: int, reference_queries: int, seed: int, threshold: float) -> dict:
    """Run the benchmark and return its figures."""
    rng = np.random.default_rng(seed)
    space = ProblemSpace.uniform(full_cnd(), SLOTS)
    size = space.cnds[0].size
    problems = _unique_problems(rng, cases + queries, size)
    case_problems, query_problems = problems[:cases], problems[cases:]

    inputs = (
        case_problems.tolist(),
        rng.integers(0, 2, size=cases).tolist(),  # DRIBBLE / SHOOT
        rng.integers(7, 11, size=cases).tolist(),  # trust 0.7 .. 1.0
    )
    tracemalloc.start()
    cb = build_case_base(space, *inputs)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()

    qs = [tuple(q) for q in query_problems.tolist()]
    for q in qs[:3]:  # warm-up (caches, first-call costs)
        cb.retrieve(q, threshold)
    fast_ms, fast_ids = [], []
    for q in qs:
        t0 = time.perf_counter_ns()
        cid = cb.retrieve_id(q, threshold)
        fast_ms.append((time.perf_counter_ns() - t0) / 1e6)
        fast_ids.append(cid)

    case_list = list(cb)
    ref_ms, agree = [], True
    for q, cid in zip(qs[:reference_queries], fast_ids, strict=False):
        t0 = time.perf_counter_ns()
        ref = retrieve_reference(q, case_list, space, threshold)
        ref_ms.append((time.perf_counter_ns() - t0) / 1e6)
        agree &= (None if ref is None else ref.case_id) == cid
    fast_median = statistics.median(fast_ms)
    ref_median = statistics.median(ref_ms) if ref_ms else float("nan")
    return {
        "cases": cases,
        "fast_median_ms": round(fast_median, 4),
        "reference_median_ms": round(ref_median, 2),
        "speedup": round(ref_median / fast_median, 1),
        "case_base_mb": round(peak / 2**20, 2),
        "fast_p90_ms": round(float(np.percentile(fast_ms, 90)), 4),
        "queries": len(qs),
        "reference_queries": len(ref_ms),
        "retrieved_fraction": round(sum(c is not None for c in fast_ids) / len(qs), 3),
        "agree": bool(agree),
        "threshold": threshold,
        "seed": seed,
    }


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``qcbrl bench retrieval``."""
    ap = argparse.ArgumentParser(
        prog="qcbrl bench retrieval",
        description="Latency of the fast and the reference Retrieve (Algorithm 3).",
    )
    ap.add_argument("--cases", type=int, default=100_000, help="case-base size (default 100000)")
    ap.add_argument("--queries", type=int, default=300, help="fast-retrieval queries (default 300)")
    ap.add_argument(
        "--reference-queries", type=int, default=7, help="reference-loop queries (default 7)"
    )
    ap.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    ap.add_argument("--threshold", type=float, default=0.9, help="Sim_Q threshold (default 0.9)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    if args.cases < 1 or args.queries < 1 or args.reference_queries < 0:
        ap.error("--cases and --queries must be >= 1, --reference-queries >= 0")
    res = run(args.cases, args.queries, args.reference_queries, args.seed, args.threshold)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:>20}: {v}")
    return 0 if res["agree"] else 1


if __name__ == "__main__":
    sys.exit(main())
