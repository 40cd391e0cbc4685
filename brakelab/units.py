"""Unit conversions used at the edges (files, CLI, logs). Inside brakelab everything is SI."""

from __future__ import annotations

import math

G_MPS2 = 9.80665  # standard gravity [m/s^2]
KMH_PER_MPS = 3.6
PA_PER_BAR = 1.0e5
RADPS_PER_RPM = 2.0 * math.pi / 60.0
KELVIN_OFFSET = 273.15
PA_PER_PSI = 6894.757293168


def kmh_to_mps(v_kmh: float) -> float:
    return v_kmh / KMH_PER_MPS


def mps_to_kmh(v_mps: float) -> float:
    return v_mps * KMH_PER_MPS


def bar_to_pa(p_bar: float) -> float:
    return p_bar * PA_PER_BAR


def pa_to_bar(p_pa: float) -> float:
    return p_pa / PA_PER_BAR


def rpm_to_radps(n_rpm: float) -> float:
    return n_rpm * RADPS_PER_RPM


def radps_to_rpm(w_radps: float) -> float:
    return w_radps / RADPS_PER_RPM


def celsius_to_kelvin(t_c: float) -> float:
    return t_c + KELVIN_OFFSET


def kelvin_to_celsius(t_k: float) -> float:
    return t_k - KELVIN_OFFSET


# Scale factors to SI for the units a foreign log may use (used by log mappings).
# value_SI = value * factor + offset
UNIT_TO_SI: dict[str, tuple[float, float]] = {
    # speed
    "m/s": (1.0, 0.0),
    "km/h": (1.0 / KMH_PER_MPS, 0.0),
    "mph": (0.44704, 0.0),
    # angular speed
    "rad/s": (1.0, 0.0),
    "rpm": (RADPS_PER_RPM, 0.0),
    "deg/s": (math.pi / 180.0, 0.0),
    # acceleration
    "m/s^2": (1.0, 0.0),
    "g": (G_MPS2, 0.0),
    # pressure
    "Pa": (1.0, 0.0),
    "kPa": (1.0e3, 0.0),
    "bar": (PA_PER_BAR, 0.0),
    "psi": (PA_PER_PSI, 0.0),
    "MPa": (1.0e6, 0.0),
    # torque, voltage, current, power, energy
    "N m": (1.0, 0.0),
    "Nm": (1.0, 0.0),
    "V": (1.0, 0.0),
    "A": (1.0, 0.0),
    "mA": (1.0e-3, 0.0),
    "W": (1.0, 0.0),
    "kW": (1.0e3, 0.0),
    # fractions
    "1": (1.0, 0.0),
    "%": (0.01, 0.0),
    # temperature
    "K": (1.0, 0.0),
    "degC": (1.0, KELVIN_OFFSET),
    # distance / time
    "m": (1.0, 0.0),
    "s": (1.0, 0.0),
    "rad": (1.0, 0.0),
    "deg": (math.pi / 180.0, 0.0),
}


def to_si(value, unit: str):
    """Convert ``value`` given in ``unit`` to SI (works on floats and numpy arrays)."""
    factor, offset = UNIT_TO_SI[unit]
    return value * factor + offset
