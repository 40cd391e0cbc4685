"""Axle loads under braking (seed eq. 2.13) and chassis pitch (for the IMU).

Quasi-static load transfer from the moment balance about the rear contact patch: the ground
forces (tyres and rolling resistance) act at road level, inertia, gravity and drag at the CoG
height h. Pitch is a second-order response to deceleration (it does not move the loads; it
tilts the IMU, which then sees a component of gravity).
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def axle_normal_loads(mass_kg: float, g_mps2: float, grade_angle_rad: float, wheelbase_m: float,
                      cg_to_front_m: float, cg_height_m: float, ground_braking_force_n: float,
                      downforce_n: float, downforce_front_share: float) -> tuple[float, float]:
    """(front, rear) axle normal loads [N].

    Fz_f = (W cos(Theta) Lr + h F_ground)/L + share x downforce, Fz_r = W cos(Theta) + downforce - Fz_f,
    with F_ground the sum of braking forces at the road (eq. 2.13: h/L W/g Dx when only brakes act).
    """
    w_normal = mass_kg * g_mps2 * math.cos(grade_angle_rad)
    lr = wheelbase_m - cg_to_front_m
    fz_f = (w_normal * lr + cg_height_m * ground_braking_force_n) / wheelbase_m + downforce_front_share * downforce_n
    fz_r = w_normal + downforce_n - fz_f
    return max(fz_f, 0.0), max(fz_r, 0.0)


@njit(cache=True)
def pitch_step(pitch_rad: float, pitch_rate_radps: float, decel_mps2: float, g_mps2: float,
               gradient_rad_per_g: float, omega_n_radps: float, zeta: float, dt_s: float) -> tuple[float, float]:
    """One semi-implicit step of theta'' = wn^2 (K D/g - theta) - 2 zeta wn theta' (nose down +) [rad, rad/s]."""
    target = gradient_rad_per_g * decel_mps2 / g_mps2
    acc = omega_n_radps * omega_n_radps * (target - pitch_rad) - 2.0 * zeta * omega_n_radps * pitch_rate_radps
    rate = pitch_rate_radps + dt_s * acc
    return pitch_rad + dt_s * rate, rate


@njit(cache=True)
def imu_specific_force(accel_mps2: float, g_mps2: float, grade_angle_rad: float, pitch_rad: float) -> tuple[float, float]:
    """Specific force seen by an IMU fixed to the chassis (x forward, z up) [m/s^2].

    In the road frame it is (a + g sin(Theta), g cos(Theta)); the chassis is pitched nose down by
    ``pitch_rad`` relative to the road.
    """
    fx_road = accel_mps2 + g_mps2 * math.sin(grade_angle_rad)
    fz_road = g_mps2 * math.cos(grade_angle_rad)
    c = math.cos(pitch_rad)
    s = math.sin(pitch_rad)
    return fx_road * c - fz_road * s, fx_road * s + fz_road * c
