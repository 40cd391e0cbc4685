"""Pack current sensor offset: estimated from the intervals where the true current is zero.

A Hall-effect pack current sensor reads a small offset when no current flows (FENICE's reads
-1.4 A to -3 A while the car stands, drifting over a run). At the 24 A regeneration limit that
is 6-12 % of the recovered energy, and a pack model driven by the raw reading charges a parked
pack. The true pack current is zero at rest (tractive system idle, no motor torque), so there
the reading *is* the offset:

- rest intervals: windows of at least ``min_rest_s`` where the reading is steady (standard
  deviation below ``max_std_a``) and small (``|median| < max_abs_a``), and, where known, no motor
  torque is commanded and the car stands;
- each interval gives one offset sample (its median) with a standard error from its scatter;
- a pack at rest can discharge into idle loads (inverters, DC-DC) but cannot charge, so a
  negative reading at rest is certainly offset, while a positive one may be real idle draw:
  unless ``allow_positive``, an interval's offset is ``min(median, 0)`` (a positive offset is
  then left in the reading: the limit of what rest intervals can tell);
- the offset between intervals is interpolated linearly (a drift), held before the first and
  after the last. No interval: offset 0 with an uncertainty of ``max_abs_a`` (unknown).

Pure functions of arrays (SI: s, A); no file access.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakelab.median import median

MIN_REST_S = 2.0  # shortest steady, near-zero stretch taken as rest [s]
MAX_STD_A = 0.5  # scatter of the reading at rest (sensor noise and quantum) [A]
MAX_ABS_A = 5.0  # largest offset believed [A]
DRIFT_A_PER_S = 0.002  # drift allowed away from a rest interval: twice FENICE's 1.6 A over 30 min [A/s]


@dataclass(frozen=True)
class CurrentOffset:
    """The estimated offset: ``offset_at(t)`` [A], its mean, std and the rest intervals used."""

    times_s: np.ndarray  # centre of each rest interval [s]
    values_a: np.ndarray  # offset measured in each interval [A]
    intervals_s: tuple[tuple[float, float], ...]
    std_a: float  # standard uncertainty of the offset between the intervals [A]
    source: str = "rest intervals"  # or "declared" (the vehicle file's sensor bias, no rest found)

    @property
    def found(self) -> bool:
        return self.values_a.size > 0

    @property
    def mean_a(self) -> float:
        return float(np.mean(self.values_a)) if self.found else 0.0

    def std_at(self, t_s: np.ndarray) -> np.ndarray:
        """Standard uncertainty of :meth:`offset_at` [A]: the intervals' own, growing by
        :data:`DRIFT_A_PER_S` with the distance to the nearest rest interval."""
        t = np.asarray(t_s, dtype=float)
        if not self.found or self.source == "declared":
            return np.full(t.shape, self.std_a)
        dist = np.min(np.abs(t[:, None] - self.times_s[None, :]), axis=1) if t.ndim == 1 else np.abs(t - self.times_s[0])
        return np.hypot(self.std_a, DRIFT_A_PER_S * dist)

    def offset_at(self, t_s: np.ndarray) -> np.ndarray:
        """The offset [A] at ``t_s``: linear between rest intervals, held outside them."""
        t = np.asarray(t_s, dtype=float)
        if not self.found:
            return np.zeros_like(t)
        return np.interp(t, self.times_s, self.values_a)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs of the True runs of ``mask`` (stop exclusive)."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def estimate_current_offset(
    t_s: np.ndarray,
    current_a: np.ndarray,
    *,
    at_rest: np.ndarray | None = None,
    min_rest_s: float = MIN_REST_S,
    max_std_a: float = MAX_STD_A,
    max_abs_a: float = MAX_ABS_A,
    allow_positive: bool = False,
) -> CurrentOffset:
    """Estimate the offset of a pack current reading (module docstring).

    ``at_rest`` (optional, same length) marks samples where the car is known to stand with no
    motor torque (from the log's wheel speeds and torque); without it the current alone decides.
    """
    t = np.asarray(t_s, dtype=float)
    i = np.asarray(current_a, dtype=float)
    if t.size < 3:
        return CurrentOffset(np.empty(0), np.empty(0), (), max_abs_a)
    dt = float(median(np.diff(t)))
    half = max(1, int(round(0.5 * min_rest_s / dt)))
    # rolling median and spread over +-half samples (edges use what exists)
    pad = np.pad(i, half, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1)
    centre = median(windows, axis=1)
    spread = np.std(windows, axis=1)
    steady = (spread < max_std_a) & (np.abs(centre) < max_abs_a) & np.isfinite(i)
    if at_rest is not None:
        steady &= np.asarray(at_rest, dtype=bool)
    times, values, errors, intervals = [], [], [], []
    for start, stop in _runs(steady):
        if t[stop - 1] - t[start] < min_rest_s:
            continue
        seg = i[start:stop]
        times.append(0.5 * (t[start] + t[stop - 1]))
        level = float(median(seg))
        values.append(level if allow_positive else min(level, 0.0))
        # standard error of a median ~ 1.25 sigma / sqrt(n); samples are not independent
        # below the sensor's bandwidth, so count one per 0.1 s at most
        n_eff = max(1.0, min(seg.size, (t[stop - 1] - t[start]) / 0.1))
        errors.append(1.25 * float(np.std(seg)) / math.sqrt(n_eff))
        intervals.append((float(t[start]), float(t[stop - 1])))
    if not values:
        return CurrentOffset(np.empty(0), np.empty(0), (), max_abs_a)
    vals = np.array(values)
    # between intervals the offset may drift: the uncertainty is the larger of the intervals'
    # own standard error and half the change between neighbouring intervals
    drift = 0.5 * float(np.max(np.abs(np.diff(vals)))) if vals.size > 1 else 0.0
    std = max(float(np.sqrt(np.mean(np.square(errors)))), drift)
    return CurrentOffset(np.array(times), vals, tuple(intervals), std)


NO_TORQUE_NM = 1.0  # |motor torque| below this: the motors draw no current [N m]


def declared_offset(bias_a: float, std_a: float) -> CurrentOffset:
    """The offset the vehicle file declares for its current sensor (``sensors.accumulator_current``:
    ``bias``, good to its ``noise_std``), for a log with no rest interval to measure it in."""
    return CurrentOffset(np.array([0.0]), np.array([float(bias_a)]), (), float(std_a), "declared")


def offset_from_signals(signals) -> CurrentOffset | None:
    """The current offset of a log (``LogData.signals``): rest = both motor torques below
    :data:`NO_TORQUE_NM` (standstill or coasting with no torque), where logged; the current
    alone decides otherwise. None without a current channel."""
    cur = signals.get("battery_current_a")
    if cur is None or len(cur) < 3:
        return None
    t = np.asarray(cur.t_s, dtype=float)
    at_rest = None
    torques = [signals.get(f"motor_torque_{w}_nm") for w in ("rl", "rr")]
    if all(s is not None and len(s) > 1 for s in torques):
        at_rest = np.ones(t.shape, dtype=bool)
        for s in torques:
            held = np.interp(t, np.asarray(s.t_s, dtype=float), np.abs(np.asarray(s.values, dtype=float)))
            at_rest &= held < NO_TORQUE_NM
    return estimate_current_offset(t, np.asarray(cur.values, dtype=float), at_rest=at_rest)


@dataclass(frozen=True)
class RegenEnergy:
    """Energy into the accumulator over a window [J], with the offset removed, and its std."""

    energy_j: float
    std_j: float
    offset_a: float  # mean offset removed over the window [A]
    offset_std_a: float


def regen_energy(t_s: np.ndarray, voltage_v: np.ndarray, current_a: np.ndarray,
                 offset: CurrentOffset | None, *, current_noise_std_a: float = 0.0) -> RegenEnergy:
    """Net energy charged into the pack over the samples given: integral of -u (i - offset) dt,
    floored at 0 (current positive = discharge) [J].

    Standard uncertainty: the integral of |u| times the offset's std (:meth:`CurrentOffset.std_at`,
    which grows with the distance to a rest interval: one error for the whole window), and the
    sensor noise, independent per sample, added in quadrature.
    No offset (None): nothing removed, and the offset's uncertainty taken as :data:`MAX_ABS_A`.
    """
    t = np.asarray(t_s, dtype=float)
    u = np.nan_to_num(np.asarray(voltage_v, dtype=float))
    i = np.nan_to_num(np.asarray(current_a, dtype=float))
    if t.size < 2:
        return RegenEnergy(0.0, 0.0, 0.0, 0.0)
    off = offset.offset_at(t) if offset is not None and offset.found else np.zeros_like(t)
    off_std = offset.std_at(t) if offset is not None else np.full(t.shape, MAX_ABS_A)
    energy = float(np.trapezoid(-u * (i - off), t))
    offset_part = abs(float(np.trapezoid(np.abs(u) * off_std, t)))  # one error for the window: added linearly
    dt = np.diff(t)
    noise = current_noise_std_a * float(np.sqrt(np.sum((0.5 * (u[1:] + u[:-1]) * dt) ** 2)))
    std = math.hypot(offset_part, noise)
    return RegenEnergy(max(energy, 0.0), std, float(np.mean(off)), float(np.mean(off_std)))
