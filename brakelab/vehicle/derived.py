"""Quantities derived from a vehicle's parameters (pure functions, SI units)."""

from __future__ import annotations

from brakelab.vehicle.model import Vehicle


def rear_wheel_inertia(vehicle: Vehicle) -> float:
    """Rear wheel spin inertia with the motor rotor reflected through the reduction [kg m^2]."""
    m = vehicle.motor
    return vehicle.wheels.spin_inertia_rear_kgm2 + m.rotor_inertia_kgm2 * m.reduction_ratio**2
