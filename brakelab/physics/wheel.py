"""Wheel spin dynamics (seed eq. 2.10) with a friction brake that can hold the wheel.

I_w d(omega)/dt = r F_x - T_b - T_other, i.e. F_b = (T_b - I_w alpha_w)/r (eq. 2.10).

The brake torque opposes rotation with the regularised sign of the source model,
T_b = T_cap sin(atan(omega / omega_s)) (omega_s = 1 rad/s). So that a stopped wheel stays
stopped, the step is solved as a Coulomb (Karnopp) friction: if the torque needed to bring the
wheel to rest within the step is within the brake's capacity the wheel is held (omega = 0), the
brake giving exactly that torque; otherwise it slides. The tyre's low-speed damping is implicit.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def wheel_step(omega_radps: float, inertia_kgm2: float, radius_m: float, tyre_force_n: float,
               damping_nspm: float, speed_mps: float, other_torque_nm: float, brake_capacity_nm: float,
               sign_scale_radps: float, dt_s: float) -> tuple[float, float, float]:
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
        # sliding: the regularised sign of the wheel's spin; breaking away from rest, full friction
        if omega_radps != 0.0:
            rs = omega_radps / math.sqrt(omega_radps * omega_radps + sign_scale_radps * sign_scale_radps)
        else:
            rs = math.copysign(1.0, b)
        brake = brake_capacity_nm * rs
        omega_new = (b - brake) / a
    force = tyre_force_n + damping_nspm * (speed_mps - omega_new * radius_m)
    return omega_new, brake, force
