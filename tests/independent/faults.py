"""Sensor faults applied to the independent model's ideal signals (seeded).

A sample of a channel is taken at its true measurement time ``t_k`` (periodic at the channel's
rate, from a phase, with jitter), reports the physical quantity at ``t_k - latency`` (plus the
sensor's scale, bias, mounting, noise and quantisation), and is stamped ``t_k + clock_offset``
(the logger's stamp, the clock of that topic offset from the others). Dropouts remove 50 ms of
samples. Nothing here knows how brakelab analyses the samples.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .model import G_MPS2, Run

WHEELS = ("fl", "fr", "rl", "rr")
CHANNELS = ("imu", "wheel", "pressure", "ebs")


@dataclass(frozen=True)
class Timing:
    """Timing and resolution of one sensor channel."""

    rate_hz: float
    latency_s: float = 0.0        # the value is the quantity this long before its stamp
    jitter_s: float = 0.0         # std of the measurement-time jitter (clipped to 0.4 period)
    clock_offset_s: float = 0.0   # the topic's stamps run this much ahead of the model's clock
    quantum: float = 0.0          # resolution of the value (logged unit), 0: none
    dropouts: int = 0             # number of 50 ms gaps (placed at random around the stop)
    phase_s: float = 0.0          # first sample time
    after_trigger_s: float | None = None  # instead of phase_s: a sample falls this long after the EBS trigger


@dataclass(frozen=True)
class FaultSpec:
    """The sensor faults and timing of one case's logs."""

    name: str = "nominal"
    imu_scale: float = 0.0          # relative gain error of the accelerometer (both axes)
    imu_bias_mps2: float = 0.0      # longitudinal accelerometer bias
    imu_pitch_deg: float = 0.0      # mounting pitch of the IMU, nose down positive
    imu_height_m: float = 0.0       # IMU above the body's pitch axis: sees the pitch acceleration x height
    radius_err: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # true rolling radius / nominal - 1
    imu: Timing = Timing(500.0, quantum=0.002)
    wheel: Timing = Timing(200.0, quantum=0.01)
    pressure: Timing = Timing(500.0, quantum=0.1)
    ebs: Timing = Timing(50.0)
    accel_noise_mps2: float = 0.05
    gyro_noise_radps: float = 0.002
    wheel_noise_radps: float = 0.05
    pressure_noise_bar: float = 0.3
    dropout_s: float = 0.05
    wheel_cutoff_radps: float = 0.0  # a hall sensor reads 0 below this speed (too few teeth per sample)
    joint_order: tuple[str, str, str, str] = WHEELS  # name order of the JointState wheel speeds

    def as_dict(self) -> dict:
        return asdict(self)

    def with_(self, **changes) -> "FaultSpec":
        return replace(self, **changes)


def radius(err: float | tuple) -> tuple[float, float, float, float]:
    """A radius error for all wheels or per wheel."""
    if isinstance(err, (int, float)):
        return (float(err),) * 4
    return tuple(float(e) for e in err)


@dataclass
class Samples:
    """One channel's samples: stamps [s, model clock + offset] and values by field."""

    t_s: np.ndarray
    values: dict[str, np.ndarray] = field(default_factory=dict)


def _rng(seed: int, channel: str) -> np.random.Generator:
    return np.random.default_rng([int(seed), zlib.crc32(channel.encode())])


def _quantise(x: np.ndarray, q: float) -> np.ndarray:
    return np.round(x / q) * q if q > 0 else x


def _times(timing: Timing, t_end: float, rng: np.random.Generator, window: tuple[float, float], dropout_s: float,
           trigger_s: float) -> np.ndarray:
    period = 1.0 / timing.rate_hz
    phase = timing.phase_s if timing.after_trigger_s is None else math.fmod(trigger_s + timing.after_trigger_s, period)
    n = int(math.floor((t_end - phase) / period)) + 1
    t = phase + np.arange(n) * period
    if timing.jitter_s > 0:
        t = t + np.clip(rng.normal(0.0, timing.jitter_s, n), -0.4 * period, 0.4 * period)
    keep = np.ones(n, dtype=bool)
    lo, hi = window
    for _ in range(timing.dropouts):
        start = rng.uniform(lo, max(lo, hi - dropout_s))
        keep &= ~((t >= start) & (t < start + dropout_s))
    return t[keep]


def apply_faults(run: Run, faults: FaultSpec, seed: int) -> dict[str, Samples]:
    """The channels a logger records of ``run`` under ``faults``: ``imu`` (ax, az [m/s^2],
    pitch_rate [rad/s]), ``wheel`` (fl..rr [rad/s]), ``pressure`` (front, rear [bar]),
    ``ebs`` (triggered [bool]). Stamps on the model clock plus each topic's clock offset."""
    t_truth = run.t_s
    t_end = float(t_truth[-1])
    stop = run.standstill_s if run.standstill_s is not None else t_end
    window = (run.trigger_s - 0.3, stop + 0.2)  # dropouts land where they hurt: around the stop

    def truth_at(name: str, t: np.ndarray) -> np.ndarray:
        return np.interp(t, t_truth, run[name])  # held at the ends

    out: dict[str, Samples] = {}
    # IMU: chassis-fixed, mounted pitched by imu_pitch_deg
    tm = faults.imu
    rng = _rng(seed, "imu")
    t = _times(tm, t_end, rng, window, faults.dropout_s, run.trigger_s)
    tv = t - tm.latency_s
    a = truth_at("a_mps2", tv)
    # tilt from gravity: the body's pitch (nose down +), the mounting pitch, less the road's grade (uphill +)
    th = truth_at("pitch_rad", tv) + math.radians(faults.imu_pitch_deg) - math.atan(run.case.grade_pct / 100.0)
    ax = a * np.cos(th) - G_MPS2 * np.sin(th) + faults.imu_height_m * truth_at("pitch_acc_radps2", tv)
    az = a * np.sin(th) + G_MPS2 * np.cos(th)
    gain = 1.0 + faults.imu_scale
    ax = gain * ax + faults.imu_bias_mps2 + rng.normal(0.0, faults.accel_noise_mps2, len(t))
    az = gain * az + rng.normal(0.0, faults.accel_noise_mps2, len(t))
    q = truth_at("pitch_rate_radps", tv) + rng.normal(0.0, faults.gyro_noise_radps, len(t))
    out["imu"] = Samples(t + tm.clock_offset_s, {"ax": _quantise(ax, tm.quantum), "az": _quantise(az, tm.quantum),
                                                  "pitch_rate": _quantise(q, tm.quantum / 4 if tm.quantum else 0.0)})
    # wheel speeds: a wheel whose true radius is r (1 + e) spins 1/(1 + e) as fast as the model's
    tm = faults.wheel
    rng = _rng(seed, "wheel")
    t = _times(tm, t_end, rng, window, faults.dropout_s, run.trigger_s)
    tv = t - tm.latency_s
    vals = {}
    for i, w in enumerate(WHEELS):
        om = truth_at(f"omega_{w}", tv) / (1.0 + faults.radius_err[i])
        om = om + rng.normal(0.0, faults.wheel_noise_radps, len(t)) * (om > 0.5)  # a hall sensor reads 0 at rest
        om = np.where(om < faults.wheel_cutoff_radps, 0.0, om)
        vals[w] = _quantise(np.maximum(om, 0.0), tm.quantum)
    out["wheel"] = Samples(t + tm.clock_offset_s, vals)
    # line pressures
    tm = faults.pressure
    rng = _rng(seed, "pressure")
    t = _times(tm, t_end, rng, window, faults.dropout_s, run.trigger_s)
    tv = t - tm.latency_s
    out["pressure"] = Samples(t + tm.clock_offset_s, {
        k: _quantise(truth_at(col, tv) + rng.normal(0.0, faults.pressure_noise_bar, len(t)), tm.quantum)
        for k, col in (("front", "p_front_bar"), ("rear", "p_rear_bar"))})
    # EBS state: periodic only (no message at the change)
    tm = faults.ebs
    rng = _rng(seed, "ebs")
    t = _times(tm, t_end, rng, window, faults.dropout_s, run.trigger_s)
    out["ebs"] = Samples(t + tm.clock_offset_s, {"triggered": (t - tm.latency_s) >= run.trigger_s})
    return out
