"""Sensor models: what the car's logger records of a simulated run, and truth sampling.

Every sensor topic of :mod:`brakelab.io.log_schema` is sampled from the ground-truth channels
of a :class:`~brakelab.simulation.result.SimResult` with the vehicle's sensor specs
(:class:`~brakelab.vehicle.model.SensorSpec`, values in the unit of the logged field):

* sample times ``t_k = k / rate_hz`` on the fixed log epoch (t = 0 at the start of the run),
  up to the end of the record;
* value ``y_k = truth(t_k - latency_s) + bias + bias_drift_per_s t_k + noise_std * noise_scale * n_k``, the truth
  linearly interpolated in the recorded channel (its first value held before t = 0),
  ``n_k`` standard normal;
* then quantised to the nearest multiple of ``quantum`` (0 = no quantisation).

The bias is the spec's ``bias``, the same in every run (not drawn); ``noise_scale`` of the
scenario scales the noise only. Noise streams are independent per field and keyed by a stable
hash of ``"<topic>.<field>"`` (``SeedSequence(seed, spawn_key=(crc32,))``, PCG64), so adding a
sensor or changing another sensor's spec leaves every other stream unchanged.

A topic is one message with all its fields, so it is sampled at the rate of its first spec
(IMU: ``imu_accel``, motor: ``motor_torque``, accumulator: ``accumulator_voltage``); each
field uses the latency, bias, noise and quantum of its own spec. Fields without a spec of
their own (BMS SOC, control demand and EBS state) take the topic's latency and are exact:
no bias, noise or quantisation. ``/control/ebs`` is an event topic: besides its periodic
samples it has one message at the trigger instant (the state published on change).
``/sensors/gnss`` exists only when ``scenario.gnss``.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from decimal import Decimal
from typing import NamedTuple

import numpy as np

from brakelab.io.log_schema import SENSOR_TOPICS, TRUTH_TOPICS
from brakelab.simulation.result import SimResult
from brakelab.units import KELVIN_OFFSET, PA_PER_BAR, RADPS_PER_RPM
from brakelab.vehicle.model import SensorSpec

Samples = dict[str, dict[str, np.ndarray]]


@dataclass(frozen=True)
class _Source:
    """Where a logged field comes from: truth channel, column, unit factor, spec (None = exact)."""

    channel: str
    column: int | None = None
    factor: float = 1.0
    spec: str | None = None


_BAR = 1.0 / PA_PER_BAR
_RPM = 1.0 / RADPS_PER_RPM

# topic -> (spec giving the topic's rate and the exact fields' latency, {field: source})
_SENSOR_SOURCES: dict[str, tuple[str, dict[str, _Source]]] = {
    "/sensors/wheel_speed": ("wheel_speed", {
        f"{w}_radps": _Source("omega_radps", i, spec="wheel_speed") for i, w in enumerate(("fl", "fr", "rl", "rr"))
    }),
    "/sensors/imu": ("imu_accel", {
        "ax_mps2": _Source("imu_ax_mps2", spec="imu_accel"),
        "az_mps2": _Source("imu_az_mps2", spec="imu_accel"),
        "pitch_rate_radps": _Source("pitch_rate_radps", spec="imu_gyro"),
    }),
    "/sensors/brake_pressure": ("brake_pressure", {
        "front_bar": _Source("line_pressure_pa", 0, _BAR, "brake_pressure"),
        "rear_bar": _Source("line_pressure_pa", 1, _BAR, "brake_pressure"),
    }),
    "/sensors/motor": ("motor_torque", {
        "rl_torque_nm": _Source("motor_torque_nm", 0, spec="motor_torque"),
        "rr_torque_nm": _Source("motor_torque_nm", 1, spec="motor_torque"),
        "rl_speed_rpm": _Source("motor_speed_radps", 0, _RPM, "motor_speed"),
        "rr_speed_rpm": _Source("motor_speed_radps", 1, _RPM, "motor_speed"),
    }),
    "/sensors/accumulator": ("accumulator_voltage", {
        "voltage_v": _Source("battery_voltage_v", spec="accumulator_voltage"),
        "current_a": _Source("battery_current_a", spec="accumulator_current"),
        "soc": _Source("soc"),
    }),
    "/sensors/gnss": ("gnss_speed", {
        "speed_mps": _Source("v_mps", spec="gnss_speed"),
    }),
    "/control/demand": ("demand", {
        "decel_request_mps2": _Source("demand_decel_mps2"),
        "pedal_travel": _Source("pedal_travel"),
        "friction_torque_request_nm": _Source("friction_torque_request_nm"),
        "regen_torque_request_nm": _Source("regen_torque_request_nm"),
    }),
    "/control/ebs": ("demand", {}),
}

# truth fields whose channel is not the field's own name: (channel, factor, offset)
_TRUTH_CONVERSIONS = {
    "disc_temp_c": ("disc_temp_k", 1.0, -KELVIN_OFFSET),
    "line_pressure_bar": ("line_pressure_pa", _BAR, 0.0),
}


def sample_times(t_end_s: float, rate_hz: float) -> np.ndarray:
    """Sample times k / rate_hz [s] for k = 0 .. floor(t_end_s * rate_hz)."""
    n = int(np.floor(t_end_s * rate_hz + 1e-9)) + 1
    return np.arange(n) / rate_hz


class _Interpolant(NamedTuple):
    """Linear interpolation at given times: left record index ``i`` (and ``i1 = i + 1``), weight
    ``w``, and where the weight is exactly 1 or 0 (the sample is a record point's value). Found
    once per set of sample times, for every channel taken at them."""

    i: np.ndarray
    i1: np.ndarray
    w: np.ndarray
    one: np.ndarray  # w == 1.0
    zero: np.ndarray  # w == 0.0


def _interpolant(t_rec: np.ndarray, t_s: np.ndarray) -> _Interpolant:
    """Left record index and weight of linear interpolation at ``t_s``; ends held.

    A time within 1 ns of a record point gets that point's value exactly.
    """
    i = np.clip(np.searchsorted(t_rec, t_s, side="right") - 1, 0, len(t_rec) - 2)
    left, right = t_rec[i], t_rec[i + 1]
    w = np.clip((t_s - left) / (right - left), 0.0, 1.0)
    w[np.abs(t_s - left) < 1e-9] = 0.0
    w[np.abs(right - t_s) < 1e-9] = 1.0
    return _Interpolant(i, i + 1, w, w == 1.0, w == 0.0)


def _at(result: SimResult, channel: str, column: int | None, where: _Interpolant) -> np.ndarray:
    """Truth ``channel`` (its ``column``, or all columns) at the interpolant ``where``.

    Exact at record points and on constant stretches (so inf and NaN stay where they are).
    """
    y = np.asarray(result.channels[channel], dtype=float)
    if column is not None:
        y = y[:, column]
    if y.ndim == 1:
        return _at_column(y, where)
    if y.ndim == 2:  # column by column: each value is its column's alone (a record's channels are
        # strided views of its table, whose rows numpy gathers and masks several times slower)
        out = np.empty((len(where.i), y.shape[1]))
        for c in range(y.shape[1]):
            out[:, c] = _at_column(y[:, c], where)
        return out
    w, one, zero = where.w[:, None], where.one[:, None], where.zero[:, None]
    lo, hi = y[where.i], y[where.i1]
    with np.errstate(invalid="ignore"):
        mid = lo + w * (hi - lo)
    return np.where(one, hi, np.where(zero | (lo == hi), lo, mid))


def _at_column(y: np.ndarray, where: _Interpolant) -> np.ndarray:
    """:func:`_at` of one column ``y``: ``np.where(one, hi, np.where(zero | (lo == hi), lo, mid))``,
    the interpolated value ``mid`` replaced in place (issue 13)."""
    lo, hi = y[where.i], y[where.i1]
    with np.errstate(invalid="ignore"):  # inf - inf: those samples are taken from the ends below
        mid = lo + where.w * (hi - lo)
    # the record point's value where the weight is exactly 0 or 1 or both ends are equal (1
    # written last: it wins, as in the nested where)
    np.copyto(mid, lo, where=where.zero | (lo == hi))
    np.copyto(mid, hi, where=where.one)
    return mid


def quantise(values: np.ndarray, quantum: float) -> np.ndarray:
    """Round to the nearest multiple of ``quantum`` (0 = unchanged).

    The result is rounded to the quantum's decimal places so that it prints short (0.3, not
    0.30000000000000004); ``+ 0.0`` turns -0.0 into 0.0.
    """
    if quantum == 0:
        return values
    decimals = max(0, -Decimal(repr(float(quantum))).as_tuple().exponent)
    return np.round(np.rint(values / quantum) * quantum, decimals) + 0.0


def noise_stream(seed: int, topic: str, field: str) -> np.random.Generator:
    """The independent noise generator of one field: keyed by crc32 of ``"<topic>.<field>"``."""
    key = zlib.crc32(f"{topic}.{field}".encode())
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(key,))))


def _measure(truth: np.ndarray, spec: SensorSpec, noise_scale: float, rng: np.random.Generator,
             t_s: np.ndarray) -> np.ndarray:
    noise = rng.standard_normal(truth.shape) * (spec.noise_std * noise_scale)
    offset = spec.bias + spec.bias_drift_per_s * t_s if spec.bias_drift_per_s else spec.bias
    return quantise(truth + offset + noise, spec.quantum)


def sample_sensors(result: SimResult, seed: int) -> Samples:
    """What the logger records: topic -> {"t_s": times [s], field: values [field unit]}.

    ``seed`` seeds the sensor noise (the module docstring gives the model).
    """
    sensors = result.vehicle.sensors
    scenario = result.scenario
    t_end = float(result.t_s[-1])
    out: Samples = {}
    interpolants: dict[tuple[float, float], _Interpolant] = {}  # by (rate, latency): the fields sharing them

    def interpolant(rate_hz: float, t: np.ndarray, latency_s: float) -> _Interpolant:
        key = (rate_hz, latency_s)  # t: sample_times(t_end, rate_hz)
        if key not in interpolants:
            interpolants[key] = _interpolant(result.t_s, t - latency_s)
        return interpolants[key]

    for topic in SENSOR_TOPICS:
        if topic.name == "/sensors/gnss" and not scenario.gnss:
            continue
        timing_name, sources = _SENSOR_SOURCES[topic.name]
        timing: SensorSpec = getattr(sensors, timing_name)
        t = sample_times(t_end, timing.rate_hz)
        data: dict[str, np.ndarray] = {"t_s": t}
        for name, src in sources.items():
            spec = getattr(sensors, src.spec) if src.spec else timing
            truth = _at(result, src.channel, src.column, interpolant(timing.rate_hz, t, spec.latency_s)) * src.factor
            if src.spec:
                truth = _measure(truth, spec, scenario.noise_scale, noise_stream(seed, topic.name, name), t)
            data[name] = truth
        if topic.name == "/control/demand":
            data["strategy"] = np.full(t.shape, scenario.strategy)
        elif topic.name == "/control/ebs":
            data["triggered"] = _at(result, "ebs_triggered", None, interpolant(timing.rate_hz, t, timing.latency_s)) > 0.5
            t_trigger = result.events.get("ebs_trigger_s")
            if t_trigger is not None and t_trigger + timing.latency_s <= t_end:
                # an event topic: the state is also published when it changes, at the trigger
                # instant (after a periodic sample of the same time, which still says "not yet")
                t_on = t_trigger + timing.latency_s
                i = int(np.searchsorted(t, t_on, side="right"))
                data["t_s"] = np.insert(t, i, t_on)
                data["triggered"] = np.insert(data["triggered"], i, True)
        out[topic.name] = data
    return out


def sample_truth(result: SimResult) -> Samples:
    """Ground truth for the ``/truth/...`` topics at ``sensors.truth_rate_hz``, no noise.

    Same form as :func:`sample_sensors`; disc temperature in degC, line pressure in bar,
    ``/truth/energy`` field ``<name>_j`` from channel ``e_<name>_j``.
    """
    t = sample_times(float(result.t_s[-1]), result.vehicle.sensors.truth_rate_hz)
    where = _interpolant(result.t_s, t)
    out: Samples = {}
    for topic in TRUTH_TOPICS:
        data: dict[str, np.ndarray] = {"t_s": t}
        for f in topic.fields:
            default = ("e_" + f.name if topic.name == "/truth/energy" else f.name, 1.0, 0.0)
            channel, factor, offset = _TRUTH_CONVERSIONS.get(f.name, default)
            data[f.name] = _at(result, channel, None, where) * factor + offset
        out[topic.name] = data
    return out
