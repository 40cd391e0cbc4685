"""Longitudinal motion (seed eq. 2.1) and the resistances that aid the brakes.

M a_x = -F_xf - F_xr - D_A - R_x - W sin(Theta)   (rolling resistance R_x of eq. 2.6 added)
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def drag_force(speed_mps: float, rho_kgpm3: float, cx: float, area_m2: float) -> float:
    """Aerodynamic drag D_A = 1/2 rho Cx A V|V|, positive retarding [N]."""
    return 0.5 * rho_kgpm3 * cx * area_m2 * speed_mps * abs(speed_mps)


@njit(cache=True)
def downforce(speed_mps: float, rho_kgpm3: float, cz: float, area_m2: float) -> float:
    """Aerodynamic downforce 1/2 rho Cz A V^2 [N]."""
    return 0.5 * rho_kgpm3 * cz * area_m2 * speed_mps * speed_mps


@njit(cache=True)
def regularised_sign(x: float, scale: float) -> float:
    """Smooth sign: sin(atan(x/scale)) = x / sqrt(x^2 + scale^2) [-]."""
    return x / math.sqrt(x * x + scale * scale)


@njit(cache=True)
def rolling_resistance(f_r: float, normal_load_n: float, speed_mps: float) -> float:
    """Seed eq. 2.6: R_x = f_r W, opposing motion (regularised sign, 0.05 m/s scale) [N]."""
    return f_r * normal_load_n * regularised_sign(speed_mps, 0.05)


@njit(cache=True)
def grade_force(mass_kg: float, g_mps2: float, grade_angle_rad: float) -> float:
    """Seed eq. 2.7: R_g = W sin(Theta), uphill positive (retarding) [N]."""
    return mass_kg * g_mps2 * math.sin(grade_angle_rad)


@njit(cache=True)
def acceleration(mass_kg: float, tyre_forces_n: float, drag_n: float, rolling_n: float, grade_n: float) -> float:
    """Seed eq. 2.1 solved for a_x: (-sum F_x - D_A - R_x - R_g)/M [m/s^2]."""
    return -(tyre_forces_n + drag_n + rolling_n + grade_n) / mass_kg
