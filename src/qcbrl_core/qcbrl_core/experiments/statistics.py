"""Statistics of learning curves: mean/std bands, convergence, one-way ANOVA and Tukey HSD.

The paper compares methods with an ANOVA test (sections 5.1 and 5.2) and states the confidence
level at which one method is better (90 %, 95 %, 99 %). Here the samples are per-trial numbers
(e.g. a trial's mean steps to the goal over its episodes), one group per method; with two groups
the ANOVA F equals the squared t statistic. Pairwise differences use Tukey's HSD.

Example:
    >>> groups = {"a": [1.0, 2.0, 3.0, 2.0], "b": [6.0, 7.0, 8.0, 7.0]}
    >>> res = anova(groups)
    >>> round(res["F"], 1), res["p"] < 0.01, confidence_level(res["p"])
    (75.0, True, 0.99)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

CONFIDENCE_LEVELS = (0.99, 0.95, 0.90)

CONVERGENCE_RULE = (
    "first episode e (1-based) at which the mean curve over trials, averaged over episodes "
    "e..e+{window}-1, is within {band:.0%} of the drop from its start level (mean of the first "
    "{window} episodes) to its final level (mean of the last {tail} episodes) above the final "
    "level; null if never"
)
TRIAL_CONVERGENCE_RULE = (
    "per trial: first episode (1-based) from which every later greedy evaluation reaches the goal "
    "(null if the last one fails); median over the trials that converge"
)


def mean_std(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-episode mean and (population) standard deviation over trials of ``(trials, episodes)``.

    Example:
        >>> m, s = mean_std(np.array([[1.0, 2.0], [3.0, 2.0]]))
        >>> m.tolist(), s.tolist()
        ([2.0, 2.0], [1.0, 0.0])
    """
    curves = np.asarray(curves, dtype=np.float64)
    if curves.ndim != 2 or curves.shape[0] == 0:
        raise ValueError(f"curves must be a non-empty (trials, episodes) array, got {curves.shape}")
    return curves.mean(axis=0), curves.std(axis=0)


def convergence_episode(
    mean_curve: Sequence[float] | np.ndarray, window: int = 10, band: float = 0.05, tail: int = 100
) -> int | None:
    """Episode at which a mean learning curve has settled (rule: :data:`CONVERGENCE_RULE`).

    Example:
        >>> curve = [500.0] * 20 + [6.0] * 200
        >>> convergence_episode(curve)
        21
    """
    y = np.asarray(mean_curve, dtype=np.float64)
    if y.ndim != 1 or len(y) == 0:
        raise ValueError("mean_curve must be a non-empty 1-D sequence")
    w = max(1, min(window, len(y)))
    t = max(1, min(tail, len(y)))
    start, final = float(y[:w].mean()), float(y[-t:].mean())
    threshold = final + band * max(0.0, start - final)
    rolling = np.convolve(y, np.ones(w) / w, mode="valid")
    hit = np.flatnonzero(rolling <= threshold + 1e-9)
    return int(hit[0]) + 1 if len(hit) else None


def convergence_rule(window: int = 10, band: float = 0.05, tail: int = 100) -> str:
    """The text of the convergence rule for these parameters (for summary.json)."""
    return CONVERGENCE_RULE.format(window=window, band=band, tail=tail)


def trial_convergence(success: np.ndarray) -> list[int | None]:
    """Per trial of a ``(trials, episodes)`` boolean array: first episode from which all succeed.

    Example:
        >>> trial_convergence(np.array([[0, 1, 1], [1, 0, 1], [1, 1, 0]], dtype=bool))
        [2, 3, None]
    """
    success = np.asarray(success, dtype=bool)
    out: list[int | None] = []
    for row in success:
        fails = np.flatnonzero(~row)
        if len(fails) == 0:
            out.append(1)
        elif fails[-1] == len(row) - 1:
            out.append(None)
        else:
            out.append(int(fails[-1]) + 2)
    return out


def confidence_level(p: float | None) -> float | None:
    """Largest of the paper's levels (0.99, 0.95, 0.90) at which ``p`` is significant, else None."""
    if p is None or not np.isfinite(p):
        return None
    for level in CONFIDENCE_LEVELS:
        if p < 1.0 - level:
            return level
    return None


def _groups(groups: Mapping[str, Sequence[float]]) -> dict[str, np.ndarray]:
    out = {str(k): np.asarray(v, dtype=np.float64).ravel() for k, v in groups.items()}
    if len(out) < 2:
        raise ValueError(f"a comparison needs at least two groups, got {list(out)}")
    for k, v in out.items():
        if len(v) < 2:
            raise ValueError(f"group {k!r} needs at least two samples, got {len(v)}")
        if not np.isfinite(v).all():
            raise ValueError(f"group {k!r} contains non-finite values")
    return out


def anova(groups: Mapping[str, Sequence[float]]) -> dict[str, Any]:
    """One-way ANOVA (``scipy.stats.f_oneway``) over the groups.

    Returns:
        ``{"test", "F", "p", "confidence_level", "df_between", "df_within", "means"}``; F and p
        are ``None`` when every sample is identical (no variance to test).
    """
    g = _groups(groups)
    values = list(g.values())
    n = sum(len(v) for v in values)
    if all(np.ptp(v) == 0 for v in values):
        f = p = None
    else:
        res = stats.f_oneway(*values)
        f, p = float(res.statistic), float(res.pvalue)
        if not np.isfinite(f):
            f = p = None
    return {
        "test": "one-way ANOVA (scipy.stats.f_oneway) on per-trial values",
        "F": f,
        "p": p,
        "confidence_level": confidence_level(p),
        "df_between": len(values) - 1,
        "df_within": n - len(values),
        "means": {k: float(v.mean()) for k, v in g.items()},
    }


def tukey(groups: Mapping[str, Sequence[float]]) -> list[dict[str, Any]]:
    """Pairwise Tukey HSD (``scipy.stats.tukey_hsd``): one dict per pair ``a < b`` in input order.

    Each dict has ``a``, ``b``, ``mean_diff`` (mean a - mean b), ``p`` and the 95 % confidence
    interval ``ci_low``/``ci_high``; p is ``None`` when both groups have no variance.
    """
    g = _groups(groups)
    names = list(g)
    values = list(g.values())
    out: list[dict[str, Any]] = []
    degenerate = all(np.ptp(v) == 0 for v in values)
    res = None if degenerate else stats.tukey_hsd(*values)
    ci = None if res is None else res.confidence_interval(0.95)
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            out.append(
                {
                    "a": names[i],
                    "b": names[j],
                    "mean_diff": float(values[i].mean() - values[j].mean()),
                    "p": None if res is None else float(res.pvalue[i, j]),
                    "ci_low": None if ci is None else float(ci.low[i, j]),
                    "ci_high": None if ci is None else float(ci.high[i, j]),
                }
            )
    return out


def compare(groups: Mapping[str, Sequence[float]], what: str) -> dict[str, Any]:
    """ANOVA plus Tukey HSD, labelled with what the samples are."""
    return {"samples": what, **anova(groups), "posthoc_tukey_hsd": tukey(groups)}
