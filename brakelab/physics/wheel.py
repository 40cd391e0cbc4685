"""Wheel spin dynamics (seed eq. 2.10) with a friction brake that can hold the wheel.

I_w d(omega)/dt = r F_x - T_b - T_other, i.e. F_b = (T_b - I_w alpha_w)/r (eq. 2.10).

The friction brake is a Coulomb friction solved implicitly over the step (Karnopp): if the torque
needed to bring the wheel to rest within the step is within the brake's capacity, the wheel is
held (omega = 0, stiction) and the brake gives exactly that torque; otherwise the pads slide and
give their full capacity against the motion the other torques would cause. A locked wheel
therefore stands still: the source model's regularised sign, T_cap sin(atan(omega / 1 rad/s)),
let it creep at about 1 rad/s wherever T_cap sin(atan(omega)) balanced the tyre's torque (the
rears of a dry EBS stop). The tyre's low-speed damping is implicit.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def wheel_step(omega_radps: float, inertia_kgm2: float, radius_m: float, tyre_force_n: float,
               damping_nspm: float, speed_mps: float, other_torque_nm: float, brake_capacity_nm: float,
               dt_s: float) -> tuple[float, float, float]:
    """Advance one wheel by ``dt_s``.

    ``tyre_force_n``: slip force at the contact patch (positive retarding the car, i.e. driving the
    wheel forward); ``damping_nspm`` adds c (V - omega r) to it, implicit in omega;
    ``other_torque_nm``: torques on the wheel other than tyre and friction brake, positive
    accelerating it (motor at the wheel minus driveline drag); ``brake_capacity_nm`` >= 0.

    Returns (omega_new [rad/s], brake torque applied (positive opposing forward spin) [N m],
    total tyre force applied (slip force plus damping) [N]).
    """
    a = inertia_kgm2 / dt_s + damping_nspm * radius_m * radius_m
    b = inertia_kgm2 * omega_radps / dt_s + radius_m * (tyre_force_n + damping_nspm * speed_mps) + other_torque_nm
    # torque the brake would need to give for omega_new = 0
    if abs(b) <= brake_capacity_nm:
        omega_new = 0.0
        brake = b
    else:
        # sliding: full capacity against the motion the other torques would give (b / a)
        brake = math.copysign(brake_capacity_nm, b)
        omega_new = (b - brake) / a
    force = tyre_force_n + damping_nspm * (speed_mps - omega_new * radius_m)
    return omega_new, brake, force
