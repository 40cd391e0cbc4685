"""What counts as an ABS cycle and as a locked wheel: one definition, below both the simulator's
ground-truth metrics and the analysis of a log (pure functions of the recorded signals).

ABS cycle (:func:`count_abs_cycles`)
    One pressure dump-and-reapply of a brake circuit, detected on its line pressure with
    hysteresis: the pressure falls from its running peak by at least
    ``max(CYCLE_DROP_PA, CYCLE_DROP_FRACTION x peak)``, then rises from the lowest point since by at
    least ``max(CYCLE_DROP_PA, CYCLE_DROP_FRACTION x pressure)``. A cycle is counted at the rise.
    The 3 bar floor is ten times the pressure transducers' noise (0.3 bar), so a 200 Hz logged
    trace and the simulator's 1 kHz truth count the same cycles. The last release of a stop (the
    driver letting go) is not a cycle: no reapply follows it.

Locked wheel (:func:`wheel_locked`)
    The wheel is near standstill while the car moves: the car is faster than ``LOCK_MIN_SPEED_MPS``
    and the wheel's surface speed omega r is below ``min(LOCK_WHEEL_SPEED_MPS, LOCK_SLIP_FLOOR x V)``
    (below 0.5 m/s, and slip above 0.9 at the lowest speeds). At 80 km/h this is slip above 0.977:
    a wheel that still turns at 1 rad/s (0.2 m/s) counts, one at 3 rad/s does not.
"""

from __future__ import annotations

import numpy as np

CYCLE_DROP_PA = 3.0e5  # a dump: the pressure falls by at least this ...
CYCLE_DROP_FRACTION = 0.10  # ... and this share of the pressure it fell from; the reapply likewise

LOCK_MIN_SPEED_MPS = 1.0  # the car moves: faster than this [m/s]
LOCK_WHEEL_SPEED_MPS = 0.5  # the wheel near standstill: omega r below this [m/s] ...
LOCK_SLIP_FLOOR = 0.1  # ... and below this share of the car's speed (slip > 0.9) [-]


def count_abs_cycles(pressure_pa: np.ndarray) -> int:
    """Dump-and-reapply cycles of one circuit's line pressure [Pa] (NaN samples are skipped)."""
    p = np.asarray(pressure_pa, dtype=float)
    p = p[np.isfinite(p)]
    if p.size == 0:
        return 0
    cycles = 0
    peak = float(p[0])
    trough = None
    for x in p.tolist():
        if trough is None:
            if x > peak:
                peak = x
            elif peak - x >= max(CYCLE_DROP_PA, CYCLE_DROP_FRACTION * peak):
                trough = x
        else:
            if x < trough:
                trough = x
            elif x - trough >= max(CYCLE_DROP_PA, CYCLE_DROP_FRACTION * x):
                cycles += 1
                peak, trough = x, None
    return cycles


def wheel_locked(vehicle_speed_mps: np.ndarray, wheel_surface_speed_mps: np.ndarray) -> np.ndarray:
    """Boolean mask: the wheel is locked (near standstill while the car moves), elementwise.

    ``wheel_surface_speed_mps`` is omega r; shapes broadcast ((n,) against (n, 4) needs [:, None])."""
    v = np.asarray(vehicle_speed_mps, dtype=float)
    w = np.abs(np.asarray(wheel_surface_speed_mps, dtype=float))
    return (v > LOCK_MIN_SPEED_MPS) & (w < np.minimum(LOCK_WHEEL_SPEED_MPS, LOCK_SLIP_FLOOR * v))
