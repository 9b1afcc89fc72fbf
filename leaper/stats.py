"""Small statistics shared by training, evaluation and the reports: the Wilson interval of a success
rate, the Student-t interval of a mean across seeds, the exact McNemar test of two controllers
evaluated on the same episodes, and the exact sign test of two methods' episodes to a threshold seed by seed."""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np


def wilson_interval(successes: int, trials: int, confidence: float = 0.90) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (two-sided, `confidence` = 0.90 gives the 90 % CI).

    Chosen over the normal (Wald) interval because it stays inside [0, 1] and is not degenerate at
    0 % or 100 % success, which is where trained policies and open-loop baselines often sit.
    """
    if trials <= 0:
        raise ValueError(f"wilson_interval needs trials > 0, got {trials}")
    if not 0 <= successes <= trials:
        raise ValueError(f"wilson_interval needs 0 <= successes <= trials, got {successes}/{trials}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = successes / trials
    denom = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    # Rounding can push an end a hair past the exact 0 / 1 it should hit.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def mean_ci(values, confidence: float = 0.90, axis: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and Student-t interval of the mean across `axis` (seeds); one seed gives a zero-width band.

    Not clipped: callers plotting a rate clip its band to [0, 1]; a KL has no such bound.
    """
    from scipy import stats

    values = np.asarray(values, dtype=np.float64)
    n = values.shape[axis]
    mean = values.mean(axis=axis)
    if n < 2:
        return mean, mean.copy(), mean.copy()
    half = stats.t.ppf(0.5 + confidence / 2, n - 1) * values.std(axis=axis, ddof=1) / np.sqrt(n)
    return mean, mean - half, mean + half


def paired_comparison(a, b) -> dict:
    """Two controllers' successes on the same episodes (eval seed and episode ids equal, so the same start states and
    physics draws): how many succeed with both, only with a, only with b, and the exact McNemar p, the two-sided binomial
    test of the discordant pairs against 1/2 (scipy.stats.binomtest; 1.0 when there are none). Paired, it tells two
    controllers apart where their Wilson intervals overlap."""
    from scipy.stats import binomtest

    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired_comparison needs two outcome lists of one length, got {a.shape} and {b.shape}")
    only_a, only_b = int((a & ~b).sum()), int((b & ~a).sum())
    p = binomtest(only_a, only_a + only_b, 0.5).pvalue if only_a + only_b else 1.0
    return {"both": int((a & b).sum()), "only_a": only_a, "only_b": only_b, "neither": int((~a & ~b).sum()),
            "exact_mcnemar_p": float(p)}


def paired_seed_comparison(a: dict, b: dict) -> dict:
    """Two methods' episodes to a success threshold on the learner seeds both ran (`a`, `b`: seed -> episodes, inf when
    the run never got there): in how many seeds each got there first and how many tie, the exact sign test of the untied
    seeds (two-sided binomial test against 1/2, scipy.stats.binomtest; 1.0 when every seed ties), and the median over
    the seeds where both got there of episodes(a) / episodes(b), how many times fewer episodes b needed.

    A sign test rather than Wilcoxon's signed-rank test because a run that never got there has no number of episodes,
    only a sign: it counts as the later of the two (both never: a tie). With few seeds it is weak, and says so: five seeds
    all one way give p = 0.0625."""
    from scipy.stats import binomtest

    seeds = sorted(set(a) & set(b))
    x = np.array([a[s] for s in seeds], dtype=float)
    y = np.array([b[s] for s in seeds], dtype=float)
    a_first, b_first = int((x < y).sum()), int((y < x).sum())
    both = np.isfinite(x) & np.isfinite(y)
    return {"seeds": seeds, "a_first": a_first, "b_first": b_first, "ties": len(seeds) - a_first - b_first,
            "sign_test_p": float(binomtest(a_first, a_first + b_first, 0.5).pvalue) if a_first + b_first else 1.0,
            "median_ratio": float(np.median(x[both] / y[both])) if both.any() else float("nan")}
