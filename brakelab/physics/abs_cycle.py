"""What counts as an ABS cycle and as a locked wheel: one definition, below both the simulator's
ground-truth metrics and the analysis of a log (pure functions of the recorded signals).

ABS cycle (:func:`count_abs_cycles`)
    One pressure dump-and-reapply of a brake circuit, detected on its line pressure with
    hysteresis, after a centred moving mean over ``CYCLE_SMOOTHING_S``: the pressure falls from its
    running peak by at least ``max(CYCLE_DROP_PA, CYCLE_DROP_FRACTION x peak)``, then rises from
    the lowest point since by at least ``max(CYCLE_DROP_PA, CYCLE_DROP_FRACTION x pressure)``. A
    cycle is counted at the rise. The last release of a stop (the driver letting go) is not a
    cycle: no reapply follows it. The moving mean is of the piecewise-linear trace (exact for any
    sampling), so a 200 Hz logged trace with the transducers' 0.3 bar noise and the simulator's
    1 kHz truth count the same cycles: without it, excursions within the noise of a threshold
    were counted in one and not the other (6 of 36 axle traces of patchy-surface ABS stops
    disagreed by one; with the 20 ms mean none did).

numpy only, no numba: the analysis counts cycles of a log and the simulator's truth metrics count
them after a run, neither in a compiled loop, and the analysis must not import numba (issue 12).

Locked wheel (:func:`wheel_locked`)
    The wheel is near standstill while the car moves: the car is faster than ``LOCK_MIN_SPEED_MPS``
    and the wheel's surface speed omega r is below ``min(LOCK_WHEEL_SPEED_MPS, LOCK_SLIP_FLOOR x V)``
    (below 0.5 m/s, and slip above 0.9 at the lowest speeds). At 80 km/h this is slip above 0.977:
    a wheel that still turns at 1 rad/s (0.2 m/s) counts, one at 3 rad/s does not.
"""

from __future__ import annotations

import numpy as np

CYCLE_DROP_PA = 5.0e5  # a dump: the pressure falls by at least this ...
CYCLE_DROP_FRACTION = 0.20  # ... and this share of the pressure it fell from; the reapply likewise
CYCLE_SMOOTHING_S = 0.02  # centred moving mean of the trace before the hysteresis [s]

LOCK_MIN_SPEED_MPS = 1.0  # the car moves: faster than this [m/s]
LOCK_WHEEL_SPEED_MPS = 0.5  # the wheel near standstill: omega r below this [m/s] ...
LOCK_SLIP_FLOOR = 0.1  # ... and below this share of the car's speed (slip > 0.9) [-]


def moving_mean(t_s: np.ndarray, values: np.ndarray, window_s: float) -> np.ndarray:
    """Centred moving mean over ``window_s`` of the piecewise-linear signal, at its samples (the
    window is cut at the ends of the record; ``t_s`` increasing)."""
    t = np.ascontiguousarray(t_s, dtype=np.float64)
    y = np.ascontiguousarray(values, dtype=np.float64)
    if t.size < 2 or window_s <= 0.0:
        return y.copy()
    n = t.size
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))))
    lo = np.maximum(t - 0.5 * window_s, t[0])
    hi = np.minimum(t + 0.5 * window_s, t[n - 1])
    span = hi - lo
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = (_integral_to(hi, t, y, cum) - _integral_to(lo, t, y, cum)) / span
    return np.where(span > 0.0, mean, y)


def _integral_to(x: np.ndarray, t: np.ndarray, y: np.ndarray, cum: np.ndarray) -> np.ndarray:
    """Integral of the linear interpolant from t[0] to each x (within [t[0], t[-1]])."""
    k = np.clip(np.searchsorted(t, x, side="right") - 1, 0, t.size - 2)  # t[k] <= x, k <= n - 2
    dt = x - t[k]
    width = t[k + 1] - t[k]
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(width > 0.0, (y[k + 1] - y[k]) / width, 0.0)
    return cum[k] + y[k] * dt + 0.5 * slope * dt * dt


def count_abs_cycles(t_s: np.ndarray, pressure_pa: np.ndarray) -> int:
    """Dump-and-reapply cycles of one circuit's line pressure [Pa] sampled at ``t_s`` [s]
    (NaN samples are skipped)."""
    t = np.asarray(t_s, dtype=float)
    p = np.asarray(pressure_pa, dtype=float)
    ok = np.isfinite(p) & np.isfinite(t)
    t, p = t[ok], p[ok]
    if p.size == 0:
        return 0
    return _hysteresis_cycles(moving_mean(t, p, CYCLE_SMOOTHING_S), CYCLE_DROP_PA, CYCLE_DROP_FRACTION)


def _hysteresis_cycles(p: np.ndarray, floor: float, fraction: float) -> int:
    values = p.tolist()
    cycles = 0
    peak = values[0]
    trough = 0.0
    falling = False
    for x in values:
        if not falling:
            if x > peak:
                peak = x
            elif peak - x >= max(floor, fraction * peak):
                trough = x
                falling = True
        else:
            if x < trough:
                trough = x
            elif x - trough >= max(floor, fraction * x):
                cycles += 1
                peak = x
                falling = False
    return cycles


def wheel_locked(vehicle_speed_mps: np.ndarray, wheel_surface_speed_mps: np.ndarray) -> np.ndarray:
    """Boolean mask: the wheel is locked (near standstill while the car moves), elementwise.

    ``wheel_surface_speed_mps`` is omega r; shapes broadcast ((n,) against (n, 4) needs [:, None])."""
    v = np.asarray(vehicle_speed_mps, dtype=float)
    w = np.abs(np.asarray(wheel_surface_speed_mps, dtype=float))
    return (v > LOCK_MIN_SPEED_MPS) & (w < np.minimum(LOCK_WHEEL_SPEED_MPS, LOCK_SLIP_FLOOR * v))
