"""Mean and spread over repeated runs, with Student-t confidence intervals."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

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
    half = float(stats.t.ppf(0.5 + CONFIDENCE / 2, x.size - 1)) * std / math.sqrt(x.size)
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
