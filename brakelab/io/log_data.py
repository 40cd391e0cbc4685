"""What the analysis reads from a log: named quantities as time series, SI units.

Readers (brakelab's own logs, or a foreign log through a mapping) produce a :class:`LogData`.
Only what a real logger records goes into ``signals``; ground truth from ``/truth/...`` topics
is kept apart in ``truth`` and must never be used as analysis input (validation only).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

# The quantities brakelab's analysis knows, with their SI unit. A reader fills those it finds.
QUANTITIES: dict[str, str] = {
    "wheel_speed_fl_radps": "rad/s",
    "wheel_speed_fr_radps": "rad/s",
    "wheel_speed_rl_radps": "rad/s",
    "wheel_speed_rr_radps": "rad/s",
    "accel_x_mps2": "m/s^2",
    "accel_z_mps2": "m/s^2",
    "pitch_rate_radps": "rad/s",
    "brake_pressure_front_pa": "Pa",
    "brake_pressure_rear_pa": "Pa",
    "motor_torque_rl_nm": "N m",
    "motor_torque_rr_nm": "N m",
    "motor_speed_rl_radps": "rad/s",
    "motor_speed_rr_radps": "rad/s",
    "battery_voltage_v": "V",
    "battery_current_a": "A",
    "soc": "1",
    "gnss_speed_mps": "m/s",
    "demand_decel_mps2": "m/s^2",
    "pedal_travel": "1",
    "ebs_triggered": "1",
}


@dataclass
class Signal:
    """One quantity: sample times [s from the log epoch] and values [SI]."""

    t_s: np.ndarray
    values: np.ndarray

    def __len__(self) -> int:
        return len(self.t_s)


@dataclass
class LogData:
    path: str
    sha256: str
    source: str  # "brakelab" (own log) or "mapped" (foreign log through a mapping)
    metadata: dict[str, Any] = field(default_factory=dict)  # brakelab metadata record (vehicle, scenario, seed, version)
    signals: dict[str, Signal] = field(default_factory=dict)
    truth: dict[str, Signal] = field(default_factory=dict)  # validation only: "/truth/vehicle.v_mps", "/truth/wheels.slip[0]"...
    warnings: list[str] = field(default_factory=list)
    topics: list[dict[str, Any]] = field(default_factory=list)  # for inspect: name, schema, schema_encoding, message_encoding, count, rate_hz, first_s, last_s

    def has(self, quantity: str) -> bool:
        return quantity in self.signals and len(self.signals[quantity]) > 0
