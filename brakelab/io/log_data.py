"""What the analysis reads from a log: named quantities as time series, SI units.

Readers (brakelab's own logs, or a foreign log through a mapping) produce a :class:`LogData`.
Only what a real logger records goes into ``signals``; ground truth from ``/truth/...`` topics
is kept apart in ``truth`` and must never be used as analysis input (validation only).

Damage the reader found (a truncated file, a lost chunk, a gap in a channel, duplicated or
out-of-order messages, a failed CRC) is in ``warnings`` as text and in ``damage`` as
:class:`Damage` records the analysis acts on (docs/log-format.md, "Damaged input").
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


# Kinds of damage (Damage.kind)
GAP = "gap"  # a channel misses samples over [t0_s, t1_s] (by its sequence numbers or its sample period)
TRUNCATED = "truncated"  # the file ends early (no data end, footer or summary); t0_s: its last log time
CHUNK_LOST = "chunk_lost"  # a chunk could not be read (CRC, decompression): its messages are lost
RECORD = "record"  # other unreadable records (framing, unknown channels, impossible log times)
DUPLICATE = "duplicate"  # repeated messages (same channel, log time, sequence and payload): dropped
OUT_OF_ORDER = "out_of_order"  # messages of a channel not in log-time order in the file: sorted
CONFLICT = "conflict"  # (analysis) samples of a spline-resampled quantity at one time with different values
DROPOUT = "dropout"  # messages missing by sequence number over no more than a gap's span: bridged
CRC = "crc"  # the data-section CRC does not match: a record outside the chunks' own CRCs is damaged
METADATA = "metadata"  # the metadata record cannot be trusted (damaged, or in a data section failing its CRC)
SUMMARY = "summary"  # the summary or footer is missing or damaged (its CRC): the data section is not affected
DAMAGE_KINDS = (GAP, TRUNCATED, CHUNK_LOST, RECORD, DUPLICATE, OUT_OF_ORDER, CONFLICT, DROPOUT, CRC, METADATA,
                SUMMARY)
# damage that makes the file untrustworthy as a whole (a run with it is in error); a truncation
# is not (a logger that lost power after the stop): the analysis judges it per event
INTEGRITY_KINDS = (CHUNK_LOST, RECORD, CRC, METADATA)


@dataclass(frozen=True)
class Damage:
    """One damage found in a log: kind (above), what it says, where (topic, log-time span [s])."""

    kind: str
    message: str
    topic: str | None = None
    t0_s: float | None = None  # start of the missing span (last sample before it) [s from the log epoch]
    t1_s: float | None = None  # end of it (first sample after it; None: to the end of the log)
    quantities: tuple[str, ...] = ()  # quantities (signals) the damage touches; () for none or unknown

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "message": self.message, "topic": self.topic, "t0_s": self.t0_s,
                "t1_s": self.t1_s, "quantities": list(self.quantities)}


@dataclass
class LogData:
    path: str
    sha256: str
    source: str  # "brakelab" (own log) or "mapped" (foreign log through a mapping)
    metadata: dict[str, Any] = field(default_factory=dict)  # brakelab metadata record (vehicle, scenario, seed, version)
    signals: dict[str, Signal] = field(default_factory=dict)
    truth: dict[str, Signal] = field(default_factory=dict)  # validation only: "/truth/vehicle.v_mps", "/truth/wheels.slip[0]"...
    warnings: list[str] = field(default_factory=list)
    topics: list[dict[str, Any]] = field(default_factory=list)  # for inspect: name, schema, schema_encoding, message_encoding, count, rate_hz, first_s, last_s, duplicates, gaps
    damage: list[Damage] = field(default_factory=list)  # structured damage (also in warnings as text)

    def has(self, quantity: str) -> bool:
        return quantity in self.signals and len(self.signals[quantity]) > 0

    def damaged(self, *kinds: str) -> list[Damage]:
        """The damage of the given kinds (all without kinds)."""
        return [d for d in self.damage if not kinds or d.kind in kinds]

    @property
    def metadata_suspect(self) -> str | None:
        """Why values read from the metadata record (vehicle, scenario) cannot be trusted, or None."""
        found = self.damaged(METADATA)
        return found[0].message if found else None
