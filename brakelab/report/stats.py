"""Mean and spread over repeated runs, with Student-t confidence intervals."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakelab.lazy import lazy_module

# on first use: the run views import this module, not scipy. scipy.special, not scipy.stats:
# the same functions (scipy.stats' t.ppf, norm.ppf and spearmanr's p-value call these), for a
# quarter of the import time (about 0.2 s against 0.9 s, and less memory)
special = lazy_module("scipy.special")

CONFIDENCE = 0.95


@dataclass(frozen=True)
class Summary:
    """n values: mean, sample standard deviation and the 95 % interval of the mean."""

    n: int
    mean: float
    std: float
    ci_low: float
    ci_high: float


def summarise(values) -> Summary | None:
    """Summary of the finite values, or None when there are none. With one value the
    interval collapses to it (std 0)."""
    x = np.asarray([v for v in values if v is not None and not isinstance(v, bool)], dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return None
    mean = float(x.mean())
    if x.size == 1:
        return Summary(1, mean, 0.0, mean, mean)
    std = float(x.std(ddof=1))
    half = t_quantile(0.5 + CONFIDENCE / 2, x.size - 1) * std / math.sqrt(x.size)
    return Summary(int(x.size), mean, std, mean - half, mean + half)


@dataclass(frozen=True)
class GroupStats:
    """Summaries at each x of a sweep (arrays of the same length)."""

    x: np.ndarray
    n: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray


def group_stats(points: dict[float, list]) -> GroupStats:
    """``{x: [values at x]}`` -> GroupStats sorted by x (x without finite values left out)."""
    rows = [(x, s) for x, s in ((x, summarise(v)) for x, v in sorted(points.items())) if s is not None]
    col = lambda f: np.array([f(x, s) for x, s in rows], dtype=float)  # noqa: E731
    return GroupStats(
        x=col(lambda x, s: x),
        n=col(lambda x, s: s.n),
        mean=col(lambda x, s: s.mean),
        std=col(lambda x, s: s.std),
        ci_low=col(lambda x, s: s.ci_low),
        ci_high=col(lambda x, s: s.ci_high),
    )


def wilson_interval(failures: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``failures`` of ``n``), e.g. P(fail);
    (0, 1) when n is 0. Unlike the normal approximation it stays inside [0, 1] and is not
    empty at 0 or n failures."""
    if n <= 0:
        return 0.0, 1.0
    z = float(special.ndtri(0.5 + confidence / 2))
    p = failures / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def ecdf(values) -> tuple[np.ndarray, np.ndarray]:
    """Sorted finite values and their empirical cumulative probabilities (i / n)."""
    x = np.sort(np.asarray([v for v in values if v is not None and not isinstance(v, bool)], dtype=float))
    x = x[np.isfinite(x)]
    return x, np.arange(1, x.size + 1) / max(x.size, 1)


@dataclass(frozen=True)
class RankEffect:
    """How strongly a spread parameter drives a metric: Spearman's rank correlation."""

    parameter: str
    metric: str
    n: int
    rho: float  # in [-1, 1]; NaN when a side is constant
    p_value: float


def rank_effect(parameter: str, metric: str, x, y) -> RankEffect:
    """Spearman's rho between paired finite values of ``x`` and ``y``."""
    a = np.asarray(x, dtype=float)
    b = np.asarray(y, dtype=float)
    keep = np.isfinite(a) & np.isfinite(b)
    a, b = a[keep], b[keep]
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return RankEffect(parameter, metric, int(a.size), math.nan, math.nan)
    rho, p_value = spearman(a, b)
    return RankEffect(parameter, metric, int(a.size), rho, p_value)


def t_quantile(q: float, dof: int) -> float:
    """Quantile ``q`` of Student's t with ``dof`` degrees of freedom (``scipy.stats.t.ppf``)."""
    return float(special.stdtrit(dof, q))


def average_ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n of ``x``, ties given the mean of their ranks (``scipy.stats.rankdata``)."""
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    first = np.concatenate(([True], xs[1:] != xs[:-1]))  # starts of the runs of equal values
    starts = np.flatnonzero(first)
    ends = np.concatenate((starts[1:], [x.size]))  # one past the end of each run
    ranks = np.empty(x.size, dtype=float)
    ranks[order] = np.repeat((starts + ends + 1) / 2.0, ends - starts)  # mean of ranks start+1..end
    return ranks


def spearman(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Spearman's rho of finite, non-constant ``x`` and ``y`` (at least 3 pairs) and its two-sided
    p-value from Student's t with n - 2 degrees of freedom, computed as ``scipy.stats.spearmanr``
    does: the Pearson correlation of the average ranks."""
    rs = np.corrcoef(np.column_stack((average_ranks(x), average_ranks(y))), rowvar=False)[1, 0]
    dof = x.size - 2
    with np.errstate(divide="ignore"):
        t = rs * np.sqrt(max(dof / ((rs + 1.0) * (1.0 - rs)), 0.0))
    return float(rs), float(2 * special.stdtr(dof, -abs(t)))
