"""Vehicle speed and acceleration during a braking event: a Kalman filter (filterpy) and its
RTS smoother, on a uniform grid over the event window only.

All four wheels of the car are braked, so under braking every wheel reads low by its slip and a
locked wheel reads zero while the car slides. The filter therefore dead-reckons through the
braking on the IMU and uses the wheels only when they are trustworthy:

* state ``x = [v, a, b]``: speed [m/s], acceleration [m/s^2], IMU offset [m/s^2];
* IMU: the chassis accelerometer reads the specific force ``f = a + g sin(Theta - theta) + bias``
  (grade ``Theta``, pitch ``theta`` nose down). The pitch change during the event is integrated
  from the pitch-rate gyro and its gravity component removed, so that ``f_corr = a + b`` where
  ``b`` (sensor bias plus grade plus the cruise pitch) is a slowly drifting random-walk state.
  Without a gyro, the static pitch gradient of the vehicle is used: ``f = (1 + K) a + b``;
* wheels: where an axle is free rolling (no line pressure, no motor torque on that axle),
  ``v = omega r`` of the front axle's mean (the undriven one, when its pressure is logged) or of
  the fastest free wheel (:func:`wheel_reference_speed`); refused when the innovation is beyond a gate, and its
  variance inflated when the wheel decelerates or spins up faster than the vehicle can. Before
  braking (cruise) the wheels are trustworthy: this is what calibrates the IMU offset;
* GNSS Doppler speed when the log has it;
* standstill: all wheels stopped and the IMU quiet for a while gives ``v = 0`` and ``a = 0``
  (a zero-velocity update, after the body has settled on its tyres), which also anchors the end
  of a locked-wheel slide.

Times are corrected for each sensor's latency (vehicle ``sensors.*.latency_s``): a sample
logged at ``t`` holds the quantity at ``t - latency``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection
from dataclasses import dataclass, field, replace

import numpy as np

from brakelab.analysis.kalman import KalmanFilter, Q_discrete_white_noise, inv  # filterpy's, without scipy
from brakelab.analysis.numerics import block_diag, cubic_spline, filtfilt, pchip
from brakelab.io.log_data import Signal
from brakelab.median import median, nanmedian
from brakelab.units import G_MPS2
from brakelab.vehicle.model import Vehicle

WHEELS = ("fl", "fr", "rl", "rr")

# quantity -> the vehicle sensor spec whose latency applies (fields without a spec of their own
# take their topic's, as brakelab.simulation.sensors documents)
LATENCY_SPEC: dict[str, str] = {
    **{f"wheel_speed_{w}_radps": "wheel_speed" for w in WHEELS},
    "accel_x_mps2": "imu_accel",
    "accel_z_mps2": "imu_accel",
    "pitch_rate_radps": "imu_gyro",
    "brake_pressure_front_pa": "brake_pressure",
    "brake_pressure_rear_pa": "brake_pressure",
    "motor_torque_rl_nm": "motor_torque",
    "motor_torque_rr_nm": "motor_torque",
    "motor_speed_rl_radps": "motor_speed",
    "motor_speed_rr_radps": "motor_speed",
    "battery_voltage_v": "accumulator_voltage",
    "battery_current_a": "accumulator_current",
    "soc": "accumulator_voltage",
    "gnss_speed_mps": "gnss_speed",
    "demand_decel_mps2": "demand",
    "pedal_travel": "demand",
    "ebs_triggered": "demand",
}


# quantities resampled with a cubic spline: the acceleration has content up to the IMU's Nyquist
# (lock-up and ABS transients), which linear interpolation between samples flattens
CUBIC = ("accel_x_mps2",)
# quantities resampled with a monotone cubic (PCHIP): a wheel that locks decelerates at thousands
# of rad/s^2 and stops dead within one sample period; linear interpolation cuts that corner (a
# wheel still turning at 5 rad/s when it has stopped), PCHIP follows it without overshoot. (The
# pipeline puts its grid on the wheel-speed samples; this matters for wheels logged at another rate.)
WHEEL_SPEEDS = tuple(f"wheel_speed_{w}_radps" for w in WHEELS)
MONOTONE = WHEEL_SPEEDS


PITCH_BLEND_S = 1.0  # crossover of the gyro / static-pitch complementary filter [s]

# what :func:`estimate_speed` reads of its grid (and the functions it calls: the pitch
# correction, the wheels' reference speed and free axles, the standstill, the vertical scale);
# the pipeline resamples only these on the speed filter's grid (:func:`resample`'s ``names``)
SPEED_GRID_CHANNELS = frozenset((*WHEEL_SPEEDS, "accel_x_mps2", "accel_z_mps2", "pitch_rate_radps",
                                 "brake_pressure_front_pa", "brake_pressure_rear_pa", "motor_torque_rl_nm",
                                 "motor_torque_rr_nm", "gnss_speed_mps"))


def align_latency(signals: dict[str, Signal], vehicle: Vehicle) -> dict[str, Signal]:
    """Signals with their times moved back by the sensor latency: ``t - latency_s`` [s]."""
    out = {}
    for name, sig in signals.items():
        spec = LATENCY_SPEC.get(name)
        lat = getattr(vehicle.sensors, spec).latency_s if spec else 0.0
        out[name] = Signal(np.asarray(sig.t_s, dtype=float) - lat, np.asarray(sig.values, dtype=float)) if lat else sig
    return out


@dataclass
class Grid:
    """Signals resampled on a uniform time grid (NaN where a signal has no sample near)."""

    t_s: np.ndarray
    dt_s: float
    channels: dict[str, np.ndarray] = field(default_factory=dict)
    gnss: tuple[np.ndarray, np.ndarray] | None = None  # (grid index, speed [m/s]) of GNSS fixes

    def get(self, name: str) -> np.ndarray | None:
        return self.channels.get(name)

    def __len__(self) -> int:
        return len(self.t_s)


def resample(signals: dict[str, Signal], t0_s: float, t1_s: float, rate_hz: float,
             names: Collection[str] | None = None) -> Grid:
    """Interpolation of every signal (of those in ``names``, when given) on ``t0 + k/rate``
    over [t0, t1] (linear; cubic for CUBIC).

    A grid point farther than 2.5 sample periods of its signal from any sample is NaN (a dropout
    is not bridged). GNSS fixes are kept as sparse measurements at their nearest grid point.
    Each channel is interpolated on its own: leaving a signal out changes no other channel.
    """
    dt = 1.0 / rate_hz
    n = int(np.floor((t1_s - t0_s) * rate_hz + 1e-9)) + 1
    t = t0_s + dt * np.arange(n)
    grid = Grid(t_s=t, dt_s=dt)
    bases: list[_TimeBase] = []  # the sample times met so far (the fields of a topic share theirs)
    for name, sig in signals.items():
        if names is not None and name not in names:
            continue
        ts = sig.t_s
        lo = max(int(ts.searchsorted(t0_s - 1.0)), 0)  # (the method: np.searchsorted's, without its wrapper)
        hi = min(int(ts.searchsorted(t1_s + 1.0)), len(ts))
        ts, ys = ts[lo:hi], sig.values[lo:hi]
        if len(ts) < 2:
            continue
        if name == "gnss_speed_mps":
            inside = (ts >= t0_s) & (ts <= t1_s) & np.isfinite(ys)
            idx = np.rint((ts[inside] - t0_s) * rate_hz).astype(int)
            grid.gnss = (idx, ys[inside])
            continue
        good = np.isfinite(ys)
        if not good.all():
            ts, ys = ts[good], ys[good]
        if len(ts) < 2:
            continue
        grid.channels[name] = _interpolate(name, ts, ys, t, dt, _time_base(bases, ts, t, dt))
    return grid


@dataclass
class _TimeBase:
    """What :func:`_interpolate` needs of sample times ``ts`` on the grid times ``t``: found once
    for every signal with these very sample times."""

    ts: np.ndarray
    on_samples: bool  # every grid point is a sample: nothing to interpolate
    far: np.ndarray | None  # grid points farther than 2.5 sample periods from a sample (None: none)
    in_gap: np.ndarray | None = None  # the other grid points inside a dropout, off its samples (None: none)


def _time_base(bases: list[_TimeBase], ts: np.ndarray, t: np.ndarray, dt: float) -> _TimeBase:
    """The entry of ``bases`` with sample times equal to ``ts`` (element by element), else a new
    one, appended."""
    for b in bases:
        # (np.array_equal of two 1-D arrays of one length, without its wrapper)
        if len(b.ts) == len(ts) and b.ts[0] == ts[0] and b.ts[-1] == ts[-1] and (b.ts == ts).all():
            return b
    pos = np.minimum(np.maximum(np.searchsorted(ts, t), 1), len(ts) - 1)
    gap = np.minimum(np.abs(t - ts[pos - 1]), np.abs(ts[pos] - t))  # to the nearest sample [s]
    steps = np.diff(ts)
    period = float(median(steps))
    limit = 2.5 * max(period, dt)
    far = gap > limit
    in_gap = None
    if steps.max() > limit:
        # inside a dropout (samples farther apart than the limit), the points off its samples
        in_gap = (steps[pos - 1] > limit) & (gap > 0.25 * max(period, dt)) & ~far
        if not in_gap.any():
            in_gap = None
    b = _TimeBase(ts, bool(np.all(gap < 1e-7)), far if far.any() else None, in_gap)
    bases.append(b)
    return b


def _interpolate(name: str, ts: np.ndarray, ys: np.ndarray, t: np.ndarray, dt: float,
                 base: _TimeBase | None = None) -> np.ndarray:
    """Samples (finite, at least 2) at the times ``t``: cubic for CUBIC, PCHIP for MONOTONE,
    else linear; NaN farther than 2.5 sample periods from a sample. ``base``: ``ts``'s
    :class:`_TimeBase` on ``t``, when known."""
    if base is None:
        base = _time_base([], ts, t, dt)
    if name in CUBIC and len(ts) >= 4 and not base.on_samples:
        y = cubic_spline(ts, ys, t)
    elif name in MONOTONE and len(ts) >= 4 and not base.on_samples:
        y = pchip(ts, ys, t)
        outside = np.isnan(y)
        y[outside] = np.interp(t[outside], ts, ys)  # beyond the samples: the end value held
    else:
        y = np.interp(t, ts, ys)
    if base.far is not None:
        y[base.far] = np.nan
    if name in CUBIC and base.in_gap is not None:
        # a cubic across a dropout makes up the signal inside it (through a deceleration that
        # ends in the gap it read 0.08 m/s of it that was not there): NaN, as the speed filter
        # bridges a dropout itself (estimation._bridge_gaps)
        y[base.in_gap] = np.nan
    return y


def wheel_linear_speeds(grid: Grid, vehicle: Vehicle) -> np.ndarray:
    """(n, 4) wheel circumferential speeds omega r, FL FR RL RR (NaN when not logged) [m/s]."""
    radii = (vehicle.wheels.rolling_radius_front_m,) * 2 + (vehicle.wheels.rolling_radius_rear_m,) * 2
    out = np.full((len(grid), 4), np.nan)
    for i, w in enumerate(WHEELS):
        omega = grid.get(f"wheel_speed_{w}_radps")
        if omega is not None:
            out[:, i] = omega * radii[i]
    return out


def free_rolling_axles(grid: Grid, pressure_free_pa: float, torque_free_nm: float) -> tuple[np.ndarray, np.ndarray]:
    """(front, rear) masks of samples where the axle is neither braked nor driven.

    An axle without a pressure channel counts as free (the innovation gate then guards it); the
    rear is not free while either motor gives torque (drive slip or regeneration).
    """
    n = len(grid)
    front = np.ones(n, dtype=bool)
    rear = np.ones(n, dtype=bool)
    pf = grid.get("brake_pressure_front_pa")
    pr = grid.get("brake_pressure_rear_pa")
    if pf is not None:
        front &= _not_above(pf, pressure_free_pa)
    if pr is not None:
        rear &= _not_above(pr, pressure_free_pa)
    for m in ("motor_torque_rl_nm", "motor_torque_rr_nm"):
        tq = grid.get(m)
        if tq is not None:
            rear &= _not_above(np.abs(tq), torque_free_nm)
    return front, rear


_MAX_FLOAT = float(np.finfo(np.float64).max)
_INF = math.inf


def _abs_below(x: np.ndarray, limit: float) -> np.ndarray:
    """``np.all(np.abs(nan_to_num(x, nan=inf)) < limit, axis=1)``: every column's magnitude below
    the limit, NaN counted above it. For a finite ``limit`` the magnitudes compare as they are
    (NaN compares false; +-inf and nan_to_num's +-max float are below no finite limit), without
    nan_to_num's copies (issue 13); else the definition itself."""
    if math.isfinite(limit):
        return np.all(np.abs(x) < limit, axis=1)
    return np.all(np.abs(np.nan_to_num(x, nan=np.inf)) < limit, axis=1)


def _not_above(x: np.ndarray, limit: float) -> np.ndarray:
    """``~(nan_to_num(x, nan=inf) > limit)``: x within the limit, NaN counted above it. For a
    ``limit`` strictly within +-max float that is ``x <= limit`` (NaN compares false; nan_to_num's
    +-inf -> +-max float compares with such a limit as +-inf does), without nan_to_num's copies
    (issue 13); else the definition itself."""
    if -_MAX_FLOAT < limit < _MAX_FLOAT:
        return x <= limit
    return ~(np.nan_to_num(x, nan=np.inf) > limit)


@dataclass(frozen=True)
class SpeedSettings:
    """Tuning of the speed filter (SI)."""

    jerk_std_mps3: float = 400.0  # process noise of the acceleration state (piecewise white jerk)
    bias_walk_mps2_per_sqrt_s: float = 0.003  # drift of the IMU offset state
    imu_noise_floor_mps2: float = 0.02
    wheel_noise_floor_mps: float = 0.005
    gnss_noise_floor_mps: float = 0.02
    pressure_free_pa: float = 1.0e5  # an axle is free rolling below 1 bar ...
    torque_free_nm: float = 2.0  # ... and (rear) with less motor torque than this
    gate_sigma: float = 5.0  # innovation gate of wheel and GNSS speeds
    wheel_accel_margin_mps2: float = 2.0  # wheel decelerating / spinning up faster than the car by this
    inflation: float = 1.0e4  # R factor for such wheel samples
    # the wheel speeds' timing against the IMU's, beyond what the vehicle file declares (sample
    # jitter, an undeclared latency of one topic): a wheel speed is off by a x this while the car
    # accelerates, which at the brakes' onset (a few samples, a speed change of a few cm/s) the
    # filter would otherwise read as the IMU-to-wheel scale ratio
    wheel_timing_std_s: float = 0.01
    still_wheel_mps: float = 0.06  # standstill: every wheel slower than this ...
    still_accel_mps2: float = 0.4  # ... and |f_corr - b| below this ...
    still_min_s: float = 0.1  # ... for at least this long
    still_settle_s: float = 0.25  # the first part of a standstill is left to the IMU (the body rocks on the tyres)
    still_smoothing_s: float = 0.025  # the IMU's quiet test is on its moving mean over this ...
    still_noise_sigmas: float = 5.0  # ... its threshold at least this many of that mean's noise std
    zupt_noise_mps: float = 0.003
    # unknown scale errors, as states with these prior standard deviations: the IMU's scale
    # factor (f = (1 + s) a + b; a MEMS accelerometer's is good to 2-3 %) and the rolling radius
    # (v = omega r (1 + rho); tyre pressure, wear, load: +-2 %). Wheels and the IMU see only
    # their ratio (the wheels give v, the IMU its change, and a standstill ties the two): the
    # filter splits a mismatch between them in proportion to these variances, and their
    # uncertainty stays in the speed's. Each is the std of its range taken as uniform (3 %/sqrt 3,
    # 2 %/sqrt 3): the issue-9 matrix's everyday errors are anywhere inside those ranges
    imu_scale_std: float = 0.0173
    radius_scale_std: float = 0.0115
    # the IMU's vertical axis (when logged) reads g at rest, which gives its own scale error:
    # the longitudinal axis' is taken as the same within this (axis mismatch, vertical bias)
    imu_axis_scale_std: float = 0.008
    # the ratio's prior is a mixture (scale_hypotheses): with the weight scale_nominal_weight the
    # log's declared calibration holds (IMU scale and radius nominal), and the ratio's mismatch
    # is only the IMU model's own error (pitch correction, the integral across deceleration
    # steps, the offset's noise: up to about 0.2 % on brakelab's own stops), of std
    # imu_model_std; otherwise the priors above. The estimate is the posterior mixture: a
    # mismatch the nominal hypothesis explains moves neither scale
    imu_model_std: float = 0.002
    scale_nominal_weight: float = 0.5
    # a step of the deceleration between two IMU samples (the brakes' onset, a wheel locking,
    # the standstill) falls somewhere in the interval, and the integral across it is uncertain
    # by (dt J)^2 / 12 for a jump J of the reading (less the noise's share, 2 r_imu): added to
    # the speed's process variance of that step, so that the filter can put a mismatch between
    # the wheels and the IMU's integral where the integral is uncertain
    step_variance: bool = True


@dataclass
class SpeedEstimate:
    """Smoothed estimate on the grid, with what the filter used."""

    t_s: np.ndarray
    v_mps: np.ndarray
    a_mps2: np.ndarray
    bias_mps2: np.ndarray
    v_std_mps: np.ndarray
    a_std_mps2: np.ndarray
    f_corr_mps2: np.ndarray  # IMU specific force with the pitch change removed [m/s^2]
    v_wheel_mps: np.ndarray  # speed offered by the free-rolling wheels (wheel_reference_speed), NaN if none
    wheel_used: np.ndarray  # bool: wheel speed update applied with its nominal variance
    standstill: np.ndarray  # bool: zero-velocity update applied
    imu_gain: float  # H of a in the IMU model: 1 with the gyro, 1 + K without [-]
    imu_scale: float = 0.0  # estimated IMU scale error s (f = (1 + s) a + b) [-]
    imu_scale_std: float = 0.0
    radius_scale: float = 0.0  # estimated rolling-radius error rho (v = omega r (1 + rho)) [-]
    radius_scale_std: float = 0.0
    imu_noise_mps2: float = float("nan")  # IMU noise std from the cruise (successive differences)
    bias_std_mps2: float = float("nan")  # std of the IMU offset b (median over the window) [m/s^2]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index pairs of the True runs of ``mask``."""
    m = np.concatenate(([False], mask, [False]))
    d = np.flatnonzero(m[1:] != m[:-1])
    return list(zip(d[::2].tolist(), d[1::2].tolist()))


def pitch_corrected_specific_force(grid: Grid, calib: slice, vehicle: Vehicle,
                                   blend_s: float = PITCH_BLEND_S) -> tuple[np.ndarray, float]:
    """(f_corr, gain of a): the IMU's specific force with the pitch change since the cruise
    removed, f + g sin(delta theta) [m/s^2, -].

    The pitch is the gyro's integral (its offset the median over the calibration samples)
    blended with the static pitch of the deceleration, K D / g (pitch gradient K [rad/g]): a
    complementary filter, zero-phase, crossover ``blend_s``. The gyro gives the fast pitching,
    the static model keeps its integral from drifting (a stopped car sits level again).
    Without a gyro the static model alone gives f = (1 + K) a + b: f is returned as it is, with
    the gain 1 + K."""
    f = grid.get("accel_x_mps2")
    q = grid.get("pitch_rate_radps")
    k_rad_per_g = np.deg2rad(vehicle.chassis.pitch_gradient_deg_per_g)
    if q is None or np.isfinite(q).mean() <= 0.9 or len(grid) < 16:
        return f.copy(), 1.0 + k_rad_per_g
    q_cal = q[calib][np.isfinite(q[calib])]
    q0 = float(median(q_cal)) if q_cal.size else 0.0
    rate = np.where(np.isfinite(q), q, q0) - q0  # a dropout adds no pitch
    theta_gyro = np.concatenate(([0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1])) * grid.dt_s))
    f_ok = np.where(np.isfinite(f), f, nanmedian(f))
    f_cal = float(median(f_ok[calib])) if calib.stop > calib.start else 0.0
    theta_static = k_rad_per_g * (f_cal - f_ok) / (G_MPS2 * (1.0 + k_rad_per_g))  # K D / g, D from f
    alpha = grid.dt_s / (blend_s + grid.dt_s)
    drift = filtfilt([alpha], [1.0, alpha - 1.0], theta_gyro - theta_static)
    theta = theta_gyro - drift
    cal = theta[calib] if calib.stop > calib.start else theta[:1]
    return f + G_MPS2 * np.sin(theta - float(np.mean(cal))), 1.0


def wheel_reference_speed(grid: Grid, vehicle: Vehicle, settings: SpeedSettings) -> np.ndarray:
    """Speed the wheels give where an axle rolls freely, NaN where none does [m/s].

    With a front pressure channel, the front (undriven) axle first where it is free, the mean of
    its wheels: on a rear-driven car the rear wheels read high by their driving slip whenever the
    motors push, even below the torque threshold (at 110 km/h, 1 N m of motor torque is 0.2 % of
    slip, 0.07 m/s). Elsewhere (front braked or its wheels not logged, or no front pressure
    channel, when "free" is only a guess the innovation gate has to check) the fastest wheel of
    the free axles, as a braked wheel reads low."""
    vw = wheel_linear_speeds(grid, vehicle)
    front, rear = free_rolling_axles(grid, settings.pressure_free_pa, settings.torque_free_nm)
    usable = np.column_stack([front, front, rear, rear]) & np.isfinite(vw)
    fastest = np.where(usable, vw, -np.inf).max(axis=1)
    fastest = np.where(np.isfinite(fastest), fastest, np.nan)
    if grid.get("brake_pressure_front_pa") is None:
        return fastest
    fronts = vw[:, :2]
    n_front = np.isfinite(fronts).sum(axis=1)
    # (np.sum: nan_to_num leaves no NaN for np.nansum to replace, which then sums as np.sum does)
    v_front = np.where(n_front > 0, np.sum(np.nan_to_num(fronts, nan=0.0), axis=1) / np.maximum(n_front, 1), np.nan)
    return np.where(front & (n_front > 0), v_front, fastest)


def standstill_mask(grid: Grid, f_corr: np.ndarray, bias: float, vehicle: Vehicle, settings: SpeedSettings,
                    imu_noise_mps2: float = 0.0, settle: bool = True) -> np.ndarray:
    """Samples of standstill: every logged wheel below ``still_wheel_mps`` and the IMU quiet
    for at least ``still_min_s``, less the first ``still_settle_s`` of each such run (a stopped
    car rocks back on its tyres: the IMU sees that motion, a zero-velocity update would not;
    ``settle=False`` keeps them: the zero-velocity detection itself).

    Quiet: the IMU's moving mean over ``still_smoothing_s`` within ``still_accel_mps2`` of the
    offset, or within ``still_noise_sigmas`` of that mean's noise std (``imu_noise_mps2`` per
    sample) when that is larger: a noisy IMU read sample by sample would break a standstill
    into pieces shorter than the minimum."""
    vw = wheel_linear_speeds(grid, vehicle)
    logged = np.isfinite(vw).any(axis=0)
    if not logged.any():
        return np.zeros(len(grid), dtype=bool)
    still = _abs_below(vw[:, logged], settings.still_wheel_mps)
    n_mean = max(int(round(settings.still_smoothing_s / grid.dt_s)), 1)
    dev = np.nan_to_num(f_corr - bias, nan=np.inf)
    if n_mean > 1 and len(dev) >= n_mean:
        c = np.concatenate(([0.0], np.cumsum(np.where(np.isfinite(dev), dev, 1e6))))
        mean = (c[n_mean:] - c[:-n_mean]) / n_mean  # trailing mean, centred below
        lead = (n_mean - 1) // 2
        dev = np.concatenate((np.full(lead, mean[0]), mean, np.full(n_mean - 1 - lead, mean[-1])))
    noise = imu_noise_mps2 if np.isfinite(imu_noise_mps2) else 0.0
    limit = max(settings.still_accel_mps2, settings.still_noise_sigmas * noise / np.sqrt(n_mean))
    still &= np.abs(dev) < limit
    out = np.zeros(len(grid), dtype=bool)
    n_min = max(int(round(settings.still_min_s / grid.dt_s)), 1)
    n_settle = int(round(settings.still_settle_s / grid.dt_s)) if settle else 0
    for a, b in _runs(still):
        if b - a >= n_min + n_settle:
            out[a + n_settle:b] = True
    return out


def _cruise_slope(v: np.ndarray, ok: np.ndarray, dt: float, fits: dict[bytes, float] | None = None) -> float:
    """Slope of the line fitted to the cruise's wheel speed ``v`` at its ``ok`` samples [m/s^2];
    ``fits``: the slopes found already for this ``v`` by mask (the offset's and the gravity's
    fits take the same samples when the IMU's raw and corrected readings are finite alike)."""
    key = ok.tobytes()
    if fits is not None and key in fits:
        return fits[key]
    slope = np.polyfit(np.arange(len(v))[ok] * dt, v[ok], 1)[0]
    if fits is not None:
        fits[key] = slope
    return slope


def _calibration(v_wheel: np.ndarray, f_corr: np.ndarray, calib: slice, dt: float,
                 fits: dict[bytes, float] | None = None) -> tuple[float, float, float]:
    """(offset b, IMU noise std, wheel noise std) from the pre-event cruise: b = mean(f) minus
    the slope of a line fitted to the wheel speed; the noise levels from successive differences
    (std(diff)/sqrt 2: blind to a slowly changing speed). ``fits``: see :func:`_cruise_slope`."""
    v = v_wheel[calib]
    f = f_corr[calib]
    ok = np.isfinite(v) & np.isfinite(f)
    if ok.sum() < 10:
        return float(np.nanmean(f)) if np.isfinite(f).any() else 0.0, np.nan, np.nan
    slope = _cruise_slope(v, ok, dt, fits)
    sw = float(np.std(np.diff(v[ok])) / np.sqrt(2.0))
    sf = float(np.std(np.diff(f[ok])) / np.sqrt(2.0))
    return float(np.mean(f[ok]) - slope), sf, sw


def _small_inverse(s: np.ndarray) -> np.ndarray:
    """Inverse of the (1x1 to 3x3) innovation covariance: closed form for 1x1 and 2x2 (one or two
    measurements a step, nearly always), numpy for larger; the filter's cost is mostly this call."""
    m = len(s)
    if m == 1:
        # the same IEEE division in a float, but where numpy's warns: by zero (which raises for a
        # float) and an overflow to inf (which a float does silently)
        v = s.item(0)
        if v != 0.0 and s.dtype.char == "d":
            r = 1.0 / v
            if r != _INF and r != -_INF:
                out = np.empty((1, 1))
                out[0, 0] = r
                return out
        return 1.0 / s
    if m == 2:  # each entry divided by the determinant as numpy divides an array by a float
        a, b, c, d = s.ravel().tolist()
        det = a * d - b * c
        if det == 0.0:  # numpy's inf/nan (with its warning), where a float division raises
            return np.array([[d, -b], [-c, a]]) / det
        return np.array([[d / det, -b / det], [-c / det, a / det]])
    return inv(s)


def _diagonal(values: list[float]) -> np.ndarray:
    """``np.diag(values)`` of a short list of floats (the same float64 matrix), without its
    generic work: the one-measurement case a nested list."""
    m = len(values)
    if m == 1:
        return np.array([[float(values[0])]])
    out = np.zeros((m, m))
    out.reshape(-1)[::m + 1] = values
    return out


def _smoother_inverse(Fs: np.ndarray, P_steps: list[np.ndarray], Qs: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """The ``inv`` for filterpy's ``rts_smoother(xs, P_steps, Fs, Qs)``: :data:`inv`'s result,
    the inverses of the matrices the smoother will ask for made in one call (issue 13: a call
    per 4 x 4 matrix costs five times the matrix's share of one call on all).

    The smoother inverts ``Pp[k] = F[k+1] P[k] F[k+1]' + Q[k+1]`` for k = n-2 down to 0, with
    ``P[k]`` still the filter's (it updates ``P[k]`` after). Those are made here at once
    (numpy's matmul, stacked) and inverted at once (numpy.linalg.inv of the stack: LAPACK's
    ``gesv`` on each matrix, the same as one at a time). Each call then gives the inverse made
    of the very matrix it is handed, byte for byte, and inverts any other itself (a stacked
    product that rounds otherwise than the smoother's ``dot``, a call out of the expected
    order): the result is :data:`inv`'s in every case."""
    n = len(P_steps)
    if n < 2:
        return inv
    try:
        with np.errstate(all="ignore"):  # (warnings are the smoother's own products' to give, as before)
            pp = np.matmul(np.matmul(Fs[1:], np.array(P_steps[:-1])), Fs[1:].transpose(0, 2, 1)) + Qs[1:]
            inverses = np.linalg.inv(pp)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        return inv  # (a singular matrix: the smoother's own call raises at it, as before)
    expected = [m.tobytes() for m in pp]
    inverses = list(inverses)
    order = iter(range(n - 2, -1, -1))

    def smoother_inv(a: np.ndarray) -> np.ndarray:
        k = next(order, -1)
        if k >= 0 and type(a) is np.ndarray and a.shape == (4, 4) and a.dtype.char == "d" \
                and a.tobytes() == expected[k]:
            return inverses[k]
        return inv(a)

    return smoother_inv


def vertical_scale(grid: Grid, calib: slice, bias_mps2: float = 0.0, gravity_x_mps2: float = 0.0) -> float | None:
    """The IMU's scale error seen in gravity: cruising at a steady speed, the specific force in
    the car's x-z plane is gravity alone, whatever the grade and the mounting pitch, so
    ``|(gravity_x, mean(f_z) - bias)| / g - 1`` over the cruise; ``gravity_x_mps2`` the
    longitudinal reading less the cruise's acceleration (the filter's offset b), ``bias`` the
    declared one (vehicle ``sensors.imu_accel.bias``). None without a vertical channel or
    cruise samples."""
    fz = grid.get("accel_z_mps2")
    if fz is None or calib.stop - calib.start < 10:
        return None
    seg = fz[calib]
    seg = seg[np.isfinite(seg)]
    if seg.size < 10:
        return None
    return float(np.hypot(gravity_x_mps2, float(np.mean(seg)) - bias_mps2)) / G_MPS2 - 1.0


def _gravity_x(grid: Grid, v_wheel: np.ndarray, calib: slice, dt: float, fits: dict[bytes, float] | None = None) -> float:
    """The raw longitudinal reading over the cruise less the cruise's acceleration (the slope of
    the wheels' speed): gravity's x component (grade and mounting pitch) and the x bias [m/s^2].
    ``fits``: see :func:`_cruise_slope`."""
    f = grid.get("accel_x_mps2")
    v, fc = v_wheel[calib], f[calib]
    ok = np.isfinite(v) & np.isfinite(fc)
    if ok.sum() < 10:
        return 0.0
    slope = _cruise_slope(v, ok, dt, fits)
    return float(np.mean(fc[ok]) - slope)


def scale_hypotheses(lam: float, lam_var: float, s_vertical: float | None,
                     settings: SpeedSettings) -> tuple[float, np.ndarray, np.ndarray]:
    """(w, x, P): the posterior weight of the hypothesis that the log's scales are off, and its
    posterior of (s, rho) with their covariance, from the filter's ratio ``lam`` (= s - rho to
    first order) and, when the log has it, the vertical axis' scale error ``s_vertical`` (= s
    within ``imu_axis_scale_std``: the axes of one accelerometer share most of their scale
    error; the vertical one's bias counts in that std too).

    Two hypotheses, with the prior weights ``1 - scale_nominal_weight`` and
    ``scale_nominal_weight``, each weighted after by how well it explains the data (its marginal
    likelihood): the scales are off, with the priors ``imu_scale_std`` and ``radius_scale_std``
    (the posterior of a linear Gaussian model; without the vertical axis a mismatch between
    wheels and IMU is split in proportion to the priors' variances), or the calibration is
    nominal (s = rho = 0): then ``lam`` is only the IMU model's own error (pitch correction,
    the integral across deceleration steps, the offset's noise), of std ``imu_model_std``, and
    the vertical axis reads g within its std."""
    P0 = np.diag([settings.imu_scale_std**2, max(settings.radius_scale_std, 1e-9) ** 2])
    rows, zs, rs = [[1.0, -1.0]], [lam], [max(lam_var, 1e-12)]
    if s_vertical is not None and np.isfinite(s_vertical):
        rows.append([1.0, 0.0]), zs.append(s_vertical), rs.append(settings.imu_axis_scale_std**2)
    H, z, R = np.array(rows), np.array(zs), np.diag(rs)
    R_inv = np.diag(1.0 / np.array(rs))
    P = np.linalg.inv(np.linalg.inv(P0) + H.T @ R_inv @ H)
    x = P @ H.T @ R_inv @ z
    w0 = settings.scale_nominal_weight
    if w0 <= 0.0:
        return 1.0, x, P
    if w0 >= 1.0:
        return 0.0, x, P
    C0 = R.copy()
    C0[0, 0] += settings.imu_model_std**2
    C1 = H @ P0 @ H.T + R

    def log_lik(C: np.ndarray) -> float:  # of z ~ N(0, C), less the constant
        return float(-0.5 * z @ np.linalg.solve(C, z) - 0.5 * np.log(np.linalg.det(C)))

    odds = (1.0 - w0) / w0 * math.exp(min(log_lik(C1) - log_lik(C0), 700.0))
    return odds / (1.0 + odds), x, P


def split_scale(lam: float, lam_var: float, s_vertical: float | None,
                settings: SpeedSettings) -> tuple[float, float, float, float]:
    """(s, var s, rho, var rho): the IMU scale error and rolling-radius error, the mean and
    variance of the posterior mixture of :func:`scale_hypotheses` (the nominal hypothesis'
    s = rho = 0 with the weight 1 - w; the variance the scaled hypothesis', see
    :func:`_mixture_moments`)."""
    return _mixture_moments(*scale_hypotheses(lam, lam_var, s_vertical, settings))


def _mixture_moments(w: float, x: np.ndarray, P: np.ndarray) -> tuple[float, float, float, float]:
    """(s, var s, rho, var rho) of the mixture: the mean x with the weight w, 0 with 1 - w, each
    with the variance P. The nominal hypothesis keeps the scaled one's variance: the data do not
    tell a nominal calibration from an IMU and a tyre off by the same amount (their ratio the
    same); only the priors and the vertical axis bound that, as P says."""
    return (float(w * x[0]), float(P[0, 0] + w * (1.0 - w) * x[0] ** 2),
            float(w * x[1]), float(P[1, 1] + w * (1.0 - w) * x[1] ** 2))


COUPLING_SMOOTHING_S = 0.025  # the IMU reading's centred mean taken as the ratio's coupling


def _smoothed(x: np.ndarray, m: int) -> np.ndarray:
    """Centred moving mean of ``x`` over ``m`` samples (NaN where any of them is NaN; the ends
    over the samples there are)."""
    if m <= 1 or len(x) < m:
        return x.copy()
    bad = ~np.isfinite(x)
    c = np.concatenate(([0.0], np.cumsum(np.where(bad, 0.0, x))))  # (a NaN summed in would end every later mean)
    mean = (c[m:] - c[:-m]) / m
    if bad.any():
        nb = np.concatenate(([0], np.cumsum(bad)))
        mean[nb[m:] - nb[:-m] > 0] = np.nan
    lead = (m - 1) // 2
    return np.concatenate((np.full(lead, mean[0]), mean, np.full(m - 1 - lead, mean[-1])))


def _bridge_gaps(f: np.ndarray, r_imu: float) -> tuple[np.ndarray, np.ndarray]:
    """(reading, its variance) on every grid point: the samples with ``r_imu``, and across a
    dropout of the IMU (NaN between two samples) a pseudo-reading: the line between the samples
    either side, with the variance ``r_imu + J^2 m / 12`` for a jump ``J`` between them over
    the ``m`` points of the gap. The acceleration is continuous across a gap unless it steps there
    (the standstill), and where in the gap the step falls the samples do not say: the integral
    across the gap is then uncertain by ``(m dt J)^2 / 12``, which m independent points of that
    variance carry. (Without them the filter's acceleration, a random walk of 400 m/s^3, is free
    within the gap: a dropout in the middle of a stop let the smoother put its share of the
    wheels' mismatch there, -9.9 m/s^2 for a true -7.35 on the bench's 40 km/h corner, and one
    over the standstill's step all of it, leaving the IMU's scale ratio unseen.) NaN before the first sample and after the last."""
    n = len(f)
    z = f.copy()
    r = np.full(n, r_imu)
    ok = np.flatnonzero(np.isfinite(f))
    if ok.size < 2:
        r[~np.isfinite(f)] = np.nan
        return z, r
    span = np.diff(ok)
    for k0, m1 in zip(ok[:-1][span > 1].tolist(), span[span > 1].tolist()):
        k1 = k0 + m1
        jump = f[k1] - f[k0]
        idx = np.arange(k0 + 1, k1)
        z[idx] = f[k0] + jump * (idx - k0) / m1
        r[idx] = r_imu + jump**2 * (m1 - 1) / 12.0
    r[: ok[0]] = np.nan
    r[ok[-1] + 1:] = np.nan
    return z, r


def estimate_speed(grid: Grid, vehicle: Vehicle, calib: slice, settings: SpeedSettings = SpeedSettings(), *,
                   v_wheel: np.ndarray | None = None) -> SpeedEstimate:
    """Kalman filter (filterpy) forward over the grid, RTS smoother back.

    ``calib`` selects the pre-event cruise samples (free rolling, used for the IMU offset, the
    gyro offset and the noise levels).

    State ``[v, a, b, s, rho]``: speed, acceleration, IMU offset, IMU scale error and rolling
    radius error (both constant). The IMU reads ``(1 + s) h a + b``, a free wheel
    ``(1 + rho) v``: both are linearised at the prediction (an extended filter; the errors are
    a few per cent). The scale is seen wherever the car's speed changes while the speed is
    measured: free-rolling wheels during the braking (a braked axle is not), GNSS, and the
    standstill at the end, which ties the IMU's integral to the wheels' entry speed. Whether
    the ratio's mismatch is a scale error at all is :func:`scale_hypotheses`' question: the
    result is the posterior mixture of the states with the scales off and with lam = 0.

    ``v_wheel``: :func:`wheel_reference_speed` of this grid with these settings, when the caller
    has it (sample by sample: the pipeline's of the grid before it was cut); else computed.
    """
    dt = grid.dt_s
    n = len(grid)
    f_corr, h_a = pitch_corrected_specific_force(grid, calib, vehicle)
    if v_wheel is None:
        v_wheel = wheel_reference_speed(grid, vehicle, settings)
    fits: dict[bytes, float] = {}  # the cruise's wheel-speed slopes (v_wheel[calib]) by samples taken
    b0, sf, sw = _calibration(v_wheel, f_corr, calib, dt, fits)
    r_imu = max(sf if np.isfinite(sf) else 0.0, settings.imu_noise_floor_mps2) ** 2
    r_wheel = max(sw if np.isfinite(sw) else 0.0, settings.wheel_noise_floor_mps) ** 2
    r_gnss = max(vehicle.sensors.gnss_speed.noise_std, settings.gnss_noise_floor_mps) ** 2
    still = standstill_mask(grid, f_corr, b0, vehicle, settings, sf)
    # wheel acceleration (central difference) for the "faster than the car can" test
    a_wheel = np.gradient(v_wheel, dt) if n > 1 else np.zeros(n)
    gnss_at = np.full(n, np.nan)
    if grid.gnss is not None:
        idx, val = grid.gnss
        keep = (idx >= 0) & (idx < n)
        gnss_at[idx[keep]] = val[keep]

    # state [u, c, b, lam]: the speed on the wheels' scale (what a free wheel reads:
    # u = (1 + rho) v), the acceleration as the IMU sees it (c = (1 + lam) h alpha, alpha = du/dt),
    # the IMU offset, and the ratio of the IMU's scale to the wheels', 1 + lam = (1 + s) / (1 + rho),
    # the one combination the data hold. The IMU reads c + b, linear in the state: the ratio
    # enters where it acts, in the integral du/dt = c / (h (1 + lam)) (the dynamics, linearised
    # at the filtered state and, for the coupling, at the IMU reading's 25 ms mean: an extended
    # filter), and is seen only where that integral meets a measured speed (wheels free during
    # the stop, GNSS, the standstill). (To first order the model of the ratio in the reading,
    # (1 + lam) h alpha + b; the coupling taken from the filter's own acceleration, noisy and
    # correlated with the next wheel innovation, drifted lam by +0.5 % over a 2 s cruise of the
    # bench's slow stack, from its mean +0.34 %.) The split of lam between s and rho comes from
    # their priors, after.
    if not np.isfinite(v_wheel).any():  # no wheel speeds: the "wheels' scale" is the true one
        settings = replace(settings, radius_scale_std=0.0)
    radius_std = settings.radius_scale_std
    var_s, var_rho = settings.imu_scale_std**2, settings.radius_scale_std**2
    Q = block_diag(Q_discrete_white_noise(dim=2, dt=dt, var=(settings.jerk_std_mps3 * h_a) ** 2),
                   [[settings.bias_walk_mps2_per_sqrt_s**2 * dt]], [[1e-14]])
    kf = KalmanFilter(dim_x=4, dim_z=1)
    kf.inv = _small_inverse  # filterpy's hook for the innovation covariance inverse
    kf.Q = Q
    # the initial speed: the first wheel reference, else the first GNSS fix (not their mean over
    # the window: a stop's mean is half its entry speed, and the innovation gate would then
    # refuse every fix), with an uncertainty that lets the first measurements in
    first_v = np.flatnonzero(np.isfinite(v_wheel))
    first_g = np.flatnonzero(np.isfinite(gnss_at))
    if first_v.size:
        v0, v0_std = float(v_wheel[first_v[0]]), 0.5
    elif first_g.size:
        v0, v0_std = float(gnss_at[first_g[0]]), 2.0
    else:
        v0, v0_std = 0.0, 0.5
    f0 = float(f_corr[0]) if np.isfinite(f_corr[0]) else b0
    kf.x = np.array([[v0], [f0 - b0], [b0], [0.0]])
    kf.P = np.diag([v0_std**2, (2.0 * h_a) ** 2, 0.3**2, var_s + var_rho])
    r_zupt = settings.zupt_noise_mps**2
    # the speed's process variance across each interval, for a step of the reading in it (a
    # jump J of f): (dt J)^2 / 12 (the step's position uniform in the interval), less the
    # noise's share of J^2 (2 r_imu); the same Q elsewhere
    f_meas, r_meas = _bridge_gaps(f_corr, r_imu)
    q_step = [0.0] * n
    if settings.step_variance and n > 1:
        jump2 = np.diff(np.where(np.isfinite(f_meas), f_meas, b0)) ** 2
        q_step = [0.0] + (np.maximum(jump2 - 2.0 * r_imu, 0.0) * dt**2 / (12.0 * h_a**2)).tolist()
    gate2 = settings.gate_sigma**2
    r_timing = settings.wheel_timing_std_s**2
    margin, inflation = settings.wheel_accel_margin_mps2, settings.inflation
    used = np.zeros(n, dtype=bool)
    # the loop reads plain floats and bools (the same values: numpy's scalars compute in the
    # same IEEE doubles, ** 2 included, which both take from the C library's pow); the filter's
    # arrays are built once where they do not change (the update neither keeps nor alters R or H)
    imu_ok = np.isfinite(f_meas).tolist()
    wheel_ok = np.isfinite(v_wheel).tolist()
    gnss_ok = np.isfinite(gnss_at).tolist()
    still_l, f_l, vw_l, aw_l, gnss_l = still.tolist(), f_meas.tolist(), v_wheel.tolist(), a_wheel.tolist(), gnss_at.tolist()
    r_l = r_meas.tolist()
    # the rows of H by measurement: the IMU (c + b), the speed (wheels, GNSS, zero velocity) and
    # the acceleration (zero)
    rows_of = {"f": [0.0, 1.0, 1.0, 0.0], "v": [1.0, 0.0, 0.0, 0.0], "a": [0.0, 1.0, 0.0, 0.0]}
    H_sets: dict[str, np.ndarray] = {}  # H of each set of measurements a step can have ("f", "fva", "fv", ...)
    R_fixed: dict[tuple[float, ...], np.ndarray] = {}  # diag(rs) of the measurement sets without GNSS
    # filterpy assigns new arrays to x and P at every predict and update (never in place): the
    # states of the steps are kept as they are and stacked once
    x_steps: list[np.ndarray] = []
    P_steps: list[np.ndarray] = []
    # the transition from step k - 1 to k, linearised at the filtered state of k - 1:
    # u += dt c / (h (1 + lam)); F x leaves out the remainder dt c lam / (h (1 + lam)^2), added to
    # the prediction (offsets[k]) and taken out of the states the smoother sees (its F x is the
    # prediction then)
    Fs = np.repeat(np.eye(4)[None], n, axis=0)
    F_list = list(Fs)  # the steps' F, views of Fs (made once: the predicts and the smoother take them)
    F_flat = Fs.reshape(-1)  # a view of Fs: F[k][0, j] is F_flat[16 k + j]
    offsets = [0.0] * n
    c_in = _smoothed(f_meas - b0, max(int(round(COUPLING_SMOOTHING_S / dt)), 1)).tolist()
    # the process noise of each step, made at once (the smoother takes them too): Qs[k], from step
    # k - 1 to k, is Q with the step's variance added to its [0, 0], as the predict of step k takes it
    Qs = np.repeat(Q[None], n, axis=0)
    Qs[1:, 0, 0] += q_step[1:]
    for k in range(n):
        if k:
            _, c_f, _, lam_f = kf.x.ravel().tolist()
            c_lin = c_in[k - 1]
            if c_lin != c_lin:  # NaN: no reading there
                c_lin = c_f
            g = 1.0 / (h_a * (1.0 + lam_f))
            F_flat[16 * k + 1] = dt * g
            F_flat[16 * k + 3] = -dt * g * c_lin / (1.0 + lam_f)
            off = offsets[k] = dt * g * c_lin * lam_f / (1.0 + lam_f)
            kf.F = F_list[k]
            if q_step[k] > 0.0:
                kf.predict(Q=Qs[k])
            else:
                kf.predict()
            # the prediction's speed plus the remainder (the float sum numpy's += makes), in place
            v_pred, c_pred, _, lam_pred = kf.x.ravel().tolist()
            v_pred += off
            kf.x[0, 0] = v_pred
        else:
            v_pred, c_pred, _, lam_pred = kf.x.ravel().tolist()
        # this step's measurements, judged on the prediction, then one (stacked) update
        a_pred = c_pred / (h_a * (1.0 + lam_pred))
        p_vv = kf.P.item(0)
        kinds, zs, rs = "", [], []
        if imu_ok[k]:
            kinds = "f"
            zs.append(f_l[k])
            rs.append(r_l[k])
        gnss = False
        if still_l[k]:
            kinds += "va"
            zs += [0.0, 0.0]
            rs += [r_zupt, r_zupt]
        else:
            # a wheel changing faster than the car (locking, spinning up): let in with its
            # variance inflated, gated the same
            if wheel_ok[k]:
                # (the wheels' timing against the IMU's known within wheel_timing_std_s: a speed
                # error of a times that while the car decelerates)
                r_k = r_wheel + r_timing * a_pred * a_pred
                fast = abs(aw_l[k] - a_pred) > margin
                r = r_k * inflation if fast else r_k
                if (vw_l[k] - v_pred) ** 2 <= gate2 * (p_vv + r):
                    kinds += "v"
                    zs.append(vw_l[k]), rs.append(r)
                    used[k] = not fast
            # GNSS measures v itself, u / (1 + rho): on the wheels' scale with the radius's
            # uncertainty added
            if gnss_ok[k]:
                r_g = r_gnss + (v_pred * radius_std) ** 2
                if (gnss_l[k] - v_pred) ** 2 <= gate2 * (p_vv + r_g):
                    kinds += "v"
                    zs.append(gnss_l[k]), rs.append(r_g)
                    gnss = True
        if kinds:
            # filterpy's update keeps neither H nor R, nor changes them: one array of each per set
            H = H_sets.get(kinds)
            if H is None:
                H = H_sets[kinds] = np.array([rows_of[c] for c in kinds])
            if gnss:
                R = _diagonal(rs)
            else:
                key = tuple(rs)
                R = R_fixed.get(key)
                if R is None:
                    R = R_fixed[key] = _diagonal(rs)
            # one measurement: z a float (filterpy's z - H x is then the same (1, 1) array). R as
            # the filter's own (update(z, None, H) takes self.R as it is, where a given R is first
            # tested with numpy.isscalar); H given, so z is not reshaped
            kf.R = R
            kf.update(zs[0] if len(zs) == 1 else np.array(zs)[:, None], None, H)
        x_steps.append(kf.x)
        P_steps.append(kf.P)
    xs = np.array(x_steps).reshape(n, 4)
    # filterpy's RTS smoother, the filter's method form: the filter's F and Q (with the steps'
    # variance) of every step (Fs[k], Qs[k]: from step k - 1 to k, as filterpy indexes them),
    # on the states less the predictions' accumulated remainders, so that its F x is the
    # filter's prediction; its inverse through the hook. The covariances go in as the list of
    # the filter's own arrays (one new array per step, none shared, none used after): the
    # smoother's P[k] is then that array, not a view of a stacked one made for each use (the
    # same 4 x 4 C-ordered products, the same bits), and it updates them in place; stacked once, smoothed
    shift = np.cumsum(np.array(offsets))
    xs[:, 0] -= shift
    xsm, P_smoothed, _, _ = kf.rts_smoother(xs, P_steps, Fs=F_list, Qs=list(Qs),  # (lists: faster to index)
                                            inv=_smoother_inverse(Fs, P_steps, Qs))
    Psm = np.array(P_smoothed)
    xsm[:, 0] += shift
    lam, lam_var = float(xsm[-1, 3]), float(max(Psm[-1, 3, 3], 0.0))
    s_vertical = vertical_scale(grid, calib, vehicle.sensors.imu_accel.bias, _gravity_x(grid, v_wheel, calib, dt, fits))
    w, x1, P1 = scale_hypotheses(lam, lam_var, s_vertical, settings)
    s_imu, s_var, rho, rho_var = _mixture_moments(w, x1, P1)  # = split_scale(...)
    # the acceleration on the wheels' scale, alpha = c / (h (1 + lam)), its variance to first
    # order (c and lam with their covariance)
    u, c_imu, bias, lam_k = xsm[:, 0], xsm[:, 1], xsm[:, 2], xsm[:, 3]
    g = 1.0 / (h_a * (1.0 + lam_k))
    alpha = c_imu * g
    d_lam = -alpha / (1.0 + lam_k)
    alpha_var = np.maximum(g**2 * Psm[:, 1, 1] + 2.0 * g * d_lam * Psm[:, 1, 3] + d_lam**2 * Psm[:, 3, 3], 0.0)
    # the scales off: the states on the wheels' scale, divided by 1 + rho
    scale = 1.0 / (1.0 + float(x1[1]))
    v_mps, a_mps2 = u * scale, alpha * scale
    v_var = scale**2 * (np.maximum(Psm[:, 0, 0], 0.0) + P1[1, 1] * (u * scale) ** 2)
    a_var = scale**2 * (alpha_var + P1[1, 1] * (alpha * scale) ** 2)
    if w < 1.0 and lam_var > 0.0:
        # the calibration nominal: the states given lam = 0, what a filter without the ratio
        # gives (for the linear model, exactly: the smoothed cross-covariances with lam), and
        # the mixture of the two with the weights of scale_hypotheses
        # (with the radius' variance of the scaled hypothesis, as in _mixture_moments)
        cov = Psm[:, :3, 3]
        x0 = xsm[:, :3] - cov * (lam / lam_var)
        var0 = np.maximum(np.diagonal(Psm, axis1=1, axis2=2)[:, :3] - cov**2 / lam_var, 0.0)
        x0[:, 1] /= h_a  # lam = 0: alpha = c / h
        var0[:, 1] /= h_a**2
        var0[:, :2] += P1[1, 1] * x0[:, :2] ** 2
        w0 = 1.0 - w
        v_var = w0 * var0[:, 0] + w * v_var + w0 * w * (x0[:, 0] - v_mps) ** 2
        a_var = w0 * var0[:, 1] + w * a_var + w0 * w * (x0[:, 1] - a_mps2) ** 2
        v_mps = w0 * x0[:, 0] + w * v_mps
        a_mps2 = w0 * x0[:, 1] + w * a_mps2
        bias = w0 * x0[:, 2] + w * bias
    v_std, a_std = np.sqrt(v_var), np.sqrt(a_var)
    return SpeedEstimate(
        t_s=grid.t_s, v_mps=v_mps, a_mps2=a_mps2, bias_mps2=bias,
        v_std_mps=v_std, a_std_mps2=a_std,
        f_corr_mps2=f_corr, v_wheel_mps=v_wheel, wheel_used=used, standstill=still, imu_gain=h_a,
        imu_scale=float(s_imu), imu_scale_std=float(np.sqrt(s_var)),
        radius_scale=float(rho), radius_scale_std=float(np.sqrt(rho_var)),
        imu_noise_mps2=float(sf), bias_std_mps2=float(median(np.sqrt(np.maximum(Psm[:, 2, 2], 0.0)))),
    )
