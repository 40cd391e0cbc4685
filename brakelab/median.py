"""Medians equal to numpy's, without numpy's first-call cost (issue 12: start-up).

``np.median`` imports ``numpy.ma`` at its first call (its NaN check asks whether the data is a
masked array): 7.5 ms of every ``brakelab analyse``, where the log reader and the analysis take
the median of sample periods, calibration windows and noise levels. These functions do what
``np.median`` does (partition at the middle, and at the last element to find a NaN; the mean of
the two middle values for an even count; NaN if the data holds one) and give the same values bit
for bit: ``tests/test_median.py`` compares them with numpy's on random, integer, NaN and 2-D data.
Both modules outside the analysis (the log reader) and inside it use them, so they live here.
"""

from __future__ import annotations

import numpy as np


def median(a, axis: int | None = None):
    """``np.median(a, axis)`` for ``axis`` None or one axis; a float for ``axis`` None."""
    x = np.asarray(a)
    if axis is None:
        x = x.ravel()
        axis = 0
        if x.dtype.char == "d" and x.size > 1:
            return _median_of_doubles(x)
        if x.dtype == np.int64 and x.size > 1:
            return _median_of_int64(x)
    n = x.shape[axis]
    if n == 0:
        return np.median(x, axis=axis)  # numpy's own empty-slice warning and NaN
    half = n // 2
    inexact = np.issubdtype(x.dtype, np.inexact)
    kth = [half - 1, half] if n % 2 == 0 else [half]
    if inexact and n > 1:
        kth.append(-1)  # NaNs sort last: partitioning at the end finds one
    part = np.partition(x, kth, axis=axis)
    middle = [half - 1, half] if n % 2 == 0 else [half]
    mid = np.mean(np.take(part, middle, axis=axis), axis=axis)  # as numpy: the mean of the middle
    if inexact:
        last = np.take(part, -1, axis=axis)
        mid = np.where(np.isnan(last), last, mid)
    return mid[()] if isinstance(mid, np.ndarray) and mid.ndim == 0 else mid


def _median_of_doubles(x: np.ndarray) -> np.float64:
    """:func:`median` of a 1-D float64 array of two or more values, the general path's steps on
    the one axis without its generic indexing (the analysis takes some 70 medians a log): the
    same partition, the middle value(s) summed by the same ``np.add.reduce`` the mean uses and
    divided by their count, the NaN found at the end."""
    n = x.size
    half = n // 2
    if n % 2:
        part = np.partition(x, [half, -1])
        mid = np.add.reduce(part[half:half + 1]) / 1
    else:
        part = np.partition(x, [half - 1, half, -1])
        mid = np.add.reduce(part[half - 1:half + 1]) / 2
    last = part[-1]
    return last if last != last else mid  # NaN sorts last: the median is NaN


def _median_of_int64(x: np.ndarray) -> np.float64:
    """:func:`median` of a 1-D int64 array of two or more values (the log reader's intervals
    between log times [ns] and steps of sequence numbers): the general path's partition, and
    the mean of the middle value(s) as ``np.mean`` takes it of integers, summed in float64 by
    ``np.add.reduce`` and divided by their count; no NaN to look for."""
    n = x.size
    half = n // 2
    if n % 2:
        return np.add.reduce(np.partition(x, half)[half:half + 1], dtype=np.float64) / 1
    return np.add.reduce(np.partition(x, [half - 1, half])[half - 1:half + 1], dtype=np.float64) / 2


def nanmedian(a) -> float:
    """``np.nanmedian(a)`` of all the data (NaNs left out; NaN if nothing is left, without the
    warning numpy gives then)."""
    x = np.asarray(a, dtype=float).ravel()
    x = x[~np.isnan(x)]
    if x.size == 0:
        return float("nan")
    return median(x)
