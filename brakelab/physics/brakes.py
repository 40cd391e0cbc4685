"""Hydraulic friction brakes: actuation lag, caliper gain, balance, proportioning valve, limits,
and the pad-disc friction's dependence on speed and temperature (seed eq. 2.9, T = f(P, V, T))
through a lumped thermal model of each disc.
"""

from __future__ import annotations

import math

from numba import njit

from brakelab.physics.plain import caliper_gain_nm_per_pa  # noqa: F401  (numba-free, for the analysis)


@njit(cache=True)
def first_order_step(value: float, target: float, time_constant_s: float, dt_s: float) -> float:
    """Exact step of a first-order lag dx/dt = (target - x)/tau."""
    return lag_step(value, target, math.exp(-dt_s / time_constant_s))


@njit(cache=True)
def lag_step(value: float, target: float, decay: float) -> float:
    """First-order lag step with a precomputed decay = exp(-dt/tau)."""
    return target + (value - target) * decay


@njit(cache=True)
def proportioning_valve(pressure_in_pa: float, knee_pa: float, factor: float) -> float:
    """Rear pressure after the valve: unchanged up to the knee, slope 1/factor above it [Pa]."""
    if pressure_in_pa <= knee_pa:
        return pressure_in_pa
    return knee_pa + (pressure_in_pa - knee_pa) / factor


@njit(cache=True)
def proportioning_valve_inverse(pressure_out_pa: float, knee_pa: float, factor: float) -> float:
    """Inlet pressure that gives ``pressure_out_pa`` after the valve [Pa]."""
    if pressure_out_pa <= knee_pa:
        return pressure_out_pa
    return knee_pa + (pressure_out_pa - knee_pa) * factor


@njit(cache=True)
def pad_friction_factor(disc_temp_k: float, rubbing_speed_mps: float, onset_k: float, full_k: float,
                        fade_loss: float, speed_coefficient_spm: float) -> float:
    """Pad friction relative to cold and still (eq. 2.9): linear fade between onset and full
    temperature, and a small loss with rubbing speed [-]."""
    x = (disc_temp_k - onset_k) / (full_k - onset_k)
    x = min(max(x, 0.0), 1.0)
    return (1.0 - fade_loss * x) * max(1.0 - speed_coefficient_spm * rubbing_speed_mps, 0.5)


@njit(cache=True)
def brake_capacity(line_pressure_pa: float, gain_nm_per_pa: float, friction_factor: float, max_torque_nm: float) -> float:
    """Torque the caliper can give at this pressure, capped at the wheel's limit [N m]."""
    return min(max(line_pressure_pa, 0.0) * gain_nm_per_pa * friction_factor, max_torque_nm)


@njit(cache=True)
def disc_temperature_step(temp_k: float, heat_w: float, mass_kg: float, specific_heat: float,
                          conductance_w_per_k: float, ambient_k: float, dt_s: float) -> float:
    """m c dT/dt = P_in - hA (T - T_amb), one explicit step (the disc's time constant, tens of
    seconds, is many thousand steps) [K]."""
    return temp_k + dt_s * (heat_w - conductance_w_per_k * (temp_k - ambient_k)) / (mass_kg * specific_heat)
