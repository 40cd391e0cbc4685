"""Analysis of one log: events -> speed estimate -> wheels -> friction -> metrics -> criteria.

:func:`analyse_log` takes a :class:`~brakelab.io.log_data.LogData` (already read) and a vehicle
and touches no file. It reads only ``log.signals`` (what a real logger records); the truth
topics are for :func:`truth_columns`, the validation helper.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import ValidationError

from brakelab import __version__
from brakelab.analysis.estimation import (SPEED_GRID_CHANNELS, WHEEL_SPEEDS, WHEELS, Grid, SpeedEstimate, SpeedSettings,
                                          align_latency,
                                          estimate_speed, pitch_corrected_specific_force, resample, standstill_mask,
                                          wheel_reference_speed)
from brakelab.analysis.events import BrakingEvent, EventSettings, find_events
from brakelab.analysis.friction import PRIOR, TIMING_STD_S, FrictionEstimate, estimate_friction
from brakelab.analysis.integrity import event_damage, strictly_increasing
from brakelab.analysis.pack_current import MIN_REST_S, CurrentOffset, declared_offset, offset_from_signals
from brakelab.analysis.metrics import (METRIC_NAMES, EventWindow, MetricSet, abs_metrics, energy_metrics,
                                       force_metrics, friction_metrics, lockup_metrics, motion_metrics)
from brakelab.analysis.wheels import WheelEstimate, wheel_estimate
from brakelab.criteria import Criterion, Verdict, evaluate_criteria
from brakelab.errors import BrakelabDataError, BrakelabInputError
from brakelab.io.log_data import INTEGRITY_KINDS, LogData, Signal
from brakelab.median import median
from brakelab.vehicle.model import Vehicle

if TYPE_CHECKING:  # pandas (0.4 s, 40 MB) is imported when a series is first asked for
    import pandas as pd

GRID_HZ = 200.0
STANDSTILL_MPS = 0.01  # the event ends when the estimated speed falls to this
MAX_EVENT_S = 120.0  # longest braking analysed
ZUPT_KEPT_S = 0.2  # standstill kept in the window after the zero-velocity updates start
SHORT_CALIBRATION_S = 0.3  # a shorter cruise before braking is noted


@dataclass
class EventResult:
    """One analysed braking event."""

    event: BrakingEvent
    metrics: dict[str, Any]
    unavailable: dict[str, str]  # metric -> why it could not be computed
    # estimates next to measurements on the analysis (wheel-speed) grid, column -> values; the
    # DataFrame ``series`` is built from them when first used (an analysis without --out, or a
    # campaign worker, never imports pandas)
    series_columns: dict[str, np.ndarray]
    t_end_s: float  # standstill or release
    notes: list[str] = field(default_factory=list)
    verdicts: list[Verdict] = field(default_factory=list)
    friction: FrictionEstimate | None = None  # the peak-friction estimate, with its fitted curve
    # the speed filter's series on its own grid (the IMU samples); ``series`` is on the wheel
    # speeds' samples, with the speed estimate interpolated there
    speed_series_columns: dict[str, np.ndarray] | None = None  # -> ``speed_series``
    # why the event's data are incomplete or untrustworthy (a gap, the log ending while it brakes,
    # a metadata record failing its CRC): the metrics they touch are in ``unavailable``
    damage: list[str] = field(default_factory=list)
    _frames: dict[str, pd.DataFrame] = field(default_factory=dict, init=False, repr=False, compare=False)

    def _frame(self, which: str, columns: dict[str, np.ndarray] | None) -> pd.DataFrame | None:
        if columns is None:
            return None
        if which not in self._frames:
            import pandas as pd

            self._frames[which] = pd.DataFrame(columns)
        return self._frames[which]

    @property
    def series(self) -> pd.DataFrame:
        """The event's series (``series_columns``) as a DataFrame."""
        return self._frame("series", self.series_columns)

    @property
    def speed_series(self) -> pd.DataFrame | None:
        """The speed filter's series on its own grid (``speed_series_columns``) as a DataFrame."""
        return self._frame("speed_series", self.speed_series_columns)

    @property
    def passed(self) -> bool:
        return all(v.passed for v in self.verdicts)


@dataclass
class AnalysisResult:
    """The analysis of one log."""

    path: str
    sha256: str
    vehicle: Vehicle
    vehicle_source: str  # "log metadata" or "given"
    events: list[EventResult]
    rejected: list[BrakingEvent]
    warnings: list[str]
    brakelab_version: str = __version__
    file_damage: list[str] = field(default_factory=list)  # the log's integrity damage (reader's text)

    @property
    def passed(self) -> bool:
        return all(e.passed for e in self.events)

    @property
    def integrity(self) -> list[str]:
        """Why the log's data cannot be trusted as a whole (integrity damage of the file: CRC
        mismatch, truncation, lost chunks, unreadable records) or in one of its events (a gap or
        the end of the data inside it); empty when they can."""
        return self.file_damage + [f"event {k}: {r}" for k, e in enumerate(self.events) for r in e.damage]

    @property
    def verdicts(self) -> list[Verdict]:
        return [v for e in self.events for v in e.verdicts]


def vehicle_for(log: LogData, vehicle: Vehicle | None) -> tuple[Vehicle, str, list[str]]:
    """The vehicle of a brakelab log's metadata (with the run's ``payload_kg`` added to its mass:
    the car as tested), else ``vehicle``: (vehicle, source, warnings)."""
    meta = log.metadata.get("vehicle") if isinstance(log.metadata, dict) else None
    if meta and vehicle is not None and log.metadata_suspect:
        return vehicle, "given", [f"the log's metadata cannot be trusted ({log.metadata_suspect}): the vehicle given "
                                  f"({vehicle.name}) is used, not the one it records"]
    if meta:
        try:
            from_log = Vehicle.model_validate(meta)
        except ValidationError as err:
            raise BrakelabDataError(f"{log.path}: the vehicle in the log's metadata is not valid "
                                    f"({err.errors()[0]['msg']})") from None
        scenario = log.metadata.get("scenario")
        payload = scenario.get("payload_kg", 0.0) if isinstance(scenario, dict) else 0.0
        if payload:  # the car as tested: the run's payload (a driver less, ballast) is part of its mass
            chassis = from_log.chassis.model_copy(update={"mass_kg": from_log.chassis.mass_kg + float(payload)})
            from_log = from_log.model_copy(update={"chassis": chassis})
        notes = []
        if vehicle is not None and vehicle != from_log:
            notes.append(f"the log records its vehicle ({from_log.name}); it is used instead of the one given "
                         f"({vehicle.name})")
        return from_log, "log metadata", notes
    if vehicle is None:
        raise BrakelabInputError("the log has no brakelab vehicle metadata: a vehicle is needed", file=log.path,
                                 field="vehicle", suggestion="pass --vehicle NAME or FILE")
    return vehicle, "given", []


def _window(grid: Grid, k0: int, k1: int) -> Grid:
    """The grid cut to [k0, k1)."""
    gn = None
    if grid.gnss is not None:
        idx, val = grid.gnss
        keep = (idx >= k0) & (idx < k1)
        gn = (idx[keep] - k0, val[keep])
    return Grid(t_s=grid.t_s[k0:k1], dt_s=grid.dt_s, channels={k: v[k0:k1] for k, v in grid.channels.items()}, gnss=gn)


def _estimate_columns(grid: Grid, est: SpeedEstimate, channels: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """The speed estimate's columns on ``grid``, with its measurements (``channels``, or all)
    and the GNSS fixes."""
    cols: dict[str, np.ndarray] = {
        "t_s": grid.t_s, "v_est_mps": est.v_mps, "v_std_mps": est.v_std_mps, "a_est_mps2": est.a_mps2,
        "a_std_mps2": est.a_std_mps2, "imu_offset_mps2": est.bias_mps2, "f_corr_mps2": est.f_corr_mps2,
        "v_wheel_ref_mps": est.v_wheel_mps, "wheel_used": est.wheel_used, "standstill": est.standstill,
    }
    for name, values in grid.channels.items():
        if channels is None or name in channels:
            cols[name] = values
    if grid.gnss is not None:
        g = np.full(len(grid), np.nan)
        g[grid.gnss[0]] = grid.gnss[1]
        cols["gnss_speed_mps"] = g
    return cols


def _series(grid: Grid, est: SpeedEstimate, wh: WheelEstimate | None) -> dict[str, np.ndarray]:
    cols = _estimate_columns(grid, est)
    if wh is not None:
        for i, w in enumerate(WHEELS):
            cols[f"slip_{w}"] = wh.slip[:, i]
            cols[f"slip_kinematic_{w}"] = wh.slip_kinematic[:, i]
            cols[f"wheel_accel_{w}_radps2"] = wh.alpha_radps2[:, i]
            cols[f"brake_torque_{w}_nm"] = wh.brake_torque_nm[:, i]
            cols[f"fx_{w}_n"] = wh.fx_n[:, i]
            cols[f"fz_{w}_n"] = wh.fz_n[:, i]
            cols[f"mu_used_{w}"] = wh.mu_used[:, i]
            cols[f"locked_{w}"] = wh.locked[:, i]
        for j, ax in enumerate(("front", "rear")):
            cols[f"fx_{ax}_n"] = wh.axle_force_n[:, j]
            cols[f"fz_{ax}_n"] = wh.axle_load_n[:, j]
    return cols


def grid_phase(signals: dict[str, Signal], names: tuple[str, ...], t_s: float, rate_hz: float) -> float:
    """Offset in [0, 1/rate) of the samples (latency-aligned times) of the first of ``names``
    found, near ``t_s``, from the multiples of the grid step [s]; 0 if none is logged.

    The median offset of up to 50 samples, taken circularly (a sample jitter around a multiple
    of the step does not average to half a step)."""
    dt = 1.0 / rate_hz
    for name in names:
        sig = signals.get(name)
        if sig is None or len(sig) < 2:
            continue
        k = int(np.searchsorted(sig.t_s, t_s))
        ts = np.asarray(sig.t_s[k:k + 50], dtype=float)
        if ts.size == 0:
            continue
        frac = np.mod(ts * rate_hz, 1.0)
        ref = frac[0]
        rel = np.mod(frac - ref + 0.5, 1.0) - 0.5  # offsets from the first, in (-0.5, 0.5]
        return float(np.mod(ref + median(rel), 1.0)) % 1.0 * dt
    return 0.0


def phased_start(t_s: float, phase_s: float, rate_hz: float) -> float:
    """First time at or after ``t_s`` on the grid ``phase + k / rate`` [s]."""
    return float(np.ceil((t_s - phase_s) * rate_hz - 1e-9) / rate_hz + phase_s)


def estimate_on(est: SpeedEstimate, t_s: np.ndarray) -> SpeedEstimate:
    """The speed estimate carried to other times: continuous quantities linearly, flags from the
    nearest sample (the wheel grid lies a fraction of a step from the filter's)."""
    def lin(y: np.ndarray) -> np.ndarray:
        return np.interp(t_s, est.t_s, y)

    nearest = np.clip(np.rint(np.interp(t_s, est.t_s, np.arange(len(est.t_s)))).astype(int), 0, len(est.t_s) - 1)
    return SpeedEstimate(
        t_s=t_s, v_mps=lin(est.v_mps), a_mps2=lin(est.a_mps2), bias_mps2=lin(est.bias_mps2),
        v_std_mps=lin(est.v_std_mps), a_std_mps2=lin(est.a_std_mps2), f_corr_mps2=lin(est.f_corr_mps2),
        v_wheel_mps=lin(est.v_wheel_mps), wheel_used=est.wheel_used[nearest], standstill=est.standstill[nearest],
        imu_gain=est.imu_gain, imu_scale=est.imu_scale, imu_scale_std=est.imu_scale_std,
        radius_scale=est.radius_scale, radius_scale_std=est.radius_scale_std, imu_noise_mps2=est.imu_noise_mps2,
        bias_std_mps2=est.bias_std_mps2)


def _speed_series(grid: Grid, est: SpeedEstimate) -> dict[str, np.ndarray]:
    """The speed filter's own series, on its grid (the IMU samples)."""
    return _estimate_columns(grid, est, ("accel_x_mps2", "pitch_rate_radps"))


def _end_of_event(ev: BrakingEvent, est: SpeedEstimate, k_start: int, still: np.ndarray) -> tuple[int, float, bool, float]:
    """(grid index, time, stopped, std of the time) of standstill, or of the release when the
    car did not stop.

    The standstill is where the estimated speed falls to STANDSTILL_MPS, at the latest where
    the zero-velocity detection (``still``: every wheel stopped, the IMU quiet) begins. Its
    uncertainty: the speed's std there over the deceleration before it, and the grid's sample
    period (the stop falls anywhere between two samples), and an IMU dropout the standstill falls
    in (the gap's span / sqrt 12)."""
    t, v = est.t_s, est.v_mps
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    below = np.flatnonzero(v[k_start:] <= STANDSTILL_MPS)
    k_rel = min(int(np.searchsorted(t, ev.t_release_s)), len(t) - 1)
    detected = np.flatnonzero(still[k_start:])
    k_below = k_start + int(below[0]) if below.size else None
    k_det = k_start + int(detected[0]) if detected.size else None
    if k_below is not None and k_det is not None and k_det < k_below:
        k_below = None  # the speed estimate still creeps: the detection ends the stop
    if k_below is not None and k_below <= k_rel:
        k = k_below
        if k > k_start and v[k - 1] != v[k]:
            t_stop = t[k - 1] + (v[k - 1] - STANDSTILL_MPS) / (v[k - 1] - v[k]) * (t[k] - t[k - 1])
        else:
            t_stop = t[k]
    elif k_det is not None and k_det <= k_rel:
        k, t_stop = k_det, float(t[k_det])
    else:
        return k_rel, float(t[k_rel]), False, dt / math.sqrt(12.0)
    k0 = max(k - int(round(0.05 / dt)) if dt else k, k_start)
    decel = max(float(-np.mean(est.a_mps2[k0:k + 1])), 1.0)
    var = (float(est.v_std_mps[k]) / decel) ** 2 + dt**2 / 12.0
    # a standstill inside an IMU dropout: the step falls anywhere in the gap (the filter's line
    # across it puts the crossing in its middle), so the instant is known to the gap / sqrt 12
    f = est.f_corr_mps2
    if not (np.isfinite(f[k]) and np.isfinite(f[max(k - 1, 0)])):
        lo = k if not np.isfinite(f[k]) else k - 1
        hi = lo
        while lo > 0 and not np.isfinite(f[lo - 1]):
            lo -= 1
        while hi + 1 < len(f) and not np.isfinite(f[hi + 1]):
            hi += 1
        var += ((hi - lo + 2) * dt) ** 2 / 12.0
    return k, float(t_stop), True, math.sqrt(var)


def simulator_log(log: LogData | None) -> bool:
    """Whether the log was made by brakelab's simulator (its metadata records the scenario it
    ran). Two things the analysis assumes of any other log, a real car's or another model's, the
    simulator declares otherwise:

    - its loads move between the axles quasi-statically (eq. 2.13): its body pitches (the IMU
      sees it) but the pitch moves no load, so the pitching moment of :func:`~brakelab.analysis.
      wheels.axle_loads` would put load where the simulator has none;
    - its sensor timing is exact (it declares every latency it applies): its friction fit takes
      no undeclared timing between the pressures and the wheel speeds (friction.TIMING_STD_S)."""
    return log is not None and log.source == "brakelab" and "scenario" in (log.metadata or {})


def analyse_event(signals: dict[str, Signal], ev: BrakingEvent, vehicle: Vehicle, t_data_end: float,
                  settings: EventSettings, speed: SpeedSettings, log: LogData | None = None,
                  metadata_reason: str | None = None, current_offset: CurrentOffset | None = None) -> EventResult:
    """Estimate and measure one accepted event; with ``log``, the metrics its damage touches
    (:func:`brakelab.analysis.integrity.event_damage`) are unavailable. ``current_offset``: the
    pack current sensor's offset over the log (:func:`~brakelab.analysis.pack_current.offset_from_signals`)."""
    t1 = min(ev.t_release_s, ev.t_start_s + MAX_EVENT_S) + settings.post_window_s
    # two grids at GRID_HZ, each on the samples (after their latency) of what it estimates from:
    # the speed filter's on the IMU's, so the acceleration enters as measured (a stopping car's
    # deceleration steps between two samples); the wheels' on the wheel speeds', so the slip
    # does (a locking wheel stops within one sample). The wheel grid gets the speed estimate
    # interpolated (it is smooth), and the series of both are reported.
    t0 = phased_start(ev.t_calib_start_s, grid_phase(signals, ("accel_x_mps2",), ev.t_calib_start_s, GRID_HZ), GRID_HZ)
    grid = resample(signals, t0, min(t1, t_data_end), GRID_HZ, SPEED_GRID_CHANNELS)  # what the speed filter reads
    k_start = int(np.searchsorted(grid.t_s, ev.t_start_s))
    calib = slice(0, max(k_start, 1))
    if grid.get("accel_x_mps2") is None:
        ms = MetricSet()
        ms.miss("no longitudinal acceleration (IMU) channel: the speed cannot be estimated through the braking",
                *METRIC_NAMES)
        return EventResult(ev, ms.values, ms.unavailable, {"t_s": grid.t_s}, ev.t_release_s)
    # cut the window a little after the first standstill (a held EBS stop can last long)
    f_corr, _ = pitch_corrected_specific_force(grid, calib, vehicle)
    vw = wheel_reference_speed(grid, vehicle, speed)
    ok = np.isfinite(vw[calib]) & np.isfinite(f_corr[calib])
    b0 = float(np.mean(f_corr[calib][ok])) if ok.any() else 0.0
    noise = float(np.std(np.diff(f_corr[calib][ok])) / np.sqrt(2.0)) if ok.sum() > 10 else 0.0
    still = standstill_mask(grid, f_corr, b0, vehicle, speed, noise)
    after = np.flatnonzero(still[k_start:])
    if after.size:  # zero-velocity updates start at after[0]: keep enough for the filter to find them again
        k_cut = k_start + int(after[0]) + int((speed.still_min_s + ZUPT_KEPT_S) * GRID_HZ)
        grid = _window(grid, 0, min(k_cut, len(grid)))
    # the wheels' reference speed is sample by sample: the cut grid's is the first samples of the whole one's
    est = estimate_speed(grid, vehicle, calib, speed, v_wheel=vw[:len(grid)])
    detected = standstill_mask(grid, est.f_corr_mps2, b0, vehicle, speed, noise, settle=False)
    k_end, t_end, stopped, t_end_std = _end_of_event(ev, est, k_start, detected)
    window = EventWindow(k_start=k_start, k_end=k_end, t_start_s=ev.t_start_s, t_end_s=t_end,
                         t_control_s=ev.t_control_s, stopped=stopped, t_start_std_s=ev.t_start_std_s,
                         t_end_std_s=t_end_std)
    # the wheel grid over the same span, and the event's indices on it
    tw0 = phased_start(float(grid.t_s[0]), grid_phase(signals, WHEEL_SPEEDS, ev.t_calib_start_s, GRID_HZ), GRID_HZ)
    wgrid = resample(signals, tw0, float(grid.t_s[-1]), GRID_HZ)
    west = estimate_on(est, wgrid.t_s)
    kw_start = min(int(np.searchsorted(wgrid.t_s, ev.t_start_s)), len(wgrid) - 1)
    kw_end = max(min(int(np.searchsorted(wgrid.t_s, t_end)), len(wgrid) - 1), kw_start)
    wwindow = EventWindow(k_start=kw_start, k_end=kw_end, t_start_s=ev.t_start_s, t_end_s=t_end,
                          t_control_s=ev.t_control_s, stopped=stopped, t_start_std_s=ev.t_start_std_s,
                          t_end_std_s=t_end_std)
    has_wheels = any(wgrid.get(name) is not None for name in WHEEL_SPEEDS)
    has_pressure = wgrid.get("brake_pressure_front_pa") is not None and wgrid.get("brake_pressure_rear_pa") is not None
    wh: WheelEstimate | None = None
    fr: FrictionEstimate | None = None
    if has_wheels:
        simulated = simulator_log(log)
        wh = wheel_estimate(wgrid, west, vehicle, PRIOR, pitch_loads=not simulated)
        if has_pressure:
            fr = estimate_friction(wh, west.v_mps, vehicle, dt_s=wgrid.dt_s,
                                   timing_std_s=0.0 if simulated else TIMING_STD_S)
    ms = MetricSet()
    mot = motion_metrics(window, est, vehicle, ms)
    friction_metrics(window, fr, mot["mfdd"], has_pressure, vehicle, ms)
    force_metrics(wwindow, west, wh, mot, has_pressure, ms)
    lockup_metrics(wwindow, wh, wgrid.dt_s, ms)
    abs_metrics(wwindow, wgrid, ms)
    energy_metrics(wwindow, wgrid, west, wh, vehicle, has_pressure, ms, current_offset)
    notes = list(ev.notes)
    if ev.t_start_s - ev.t_calib_start_s < SHORT_CALIBRATION_S:
        notes.append(f"only {ev.t_start_s - ev.t_calib_start_s:.2f} s of free rolling before braking to calibrate "
                     "the IMU offset on: the speed estimate leans on the standstill at the end")
    if fr is not None:
        notes.append(f"friction: {fr.reason}")
    damage = event_damage(log, signals, ev, t_end, stopped, ms.values.get("final_speed_kmh"),
                          settings.post_window_s, metadata_reason,
                          (float(grid.t_s[0]), float(grid.t_s[-1])),
                          standstill_kept_s=speed.still_min_s + ZUPT_KEPT_S) if log else None
    if damage is not None and damage.truncated:
        notes.append(next(r for r in damage.reasons if r.startswith("the log ends")))
    elif not stopped:
        notes.append(f"released at {ms.values['final_speed_kmh']:.1f} km/h before standstill")
    if damage is not None:
        for name, reason in damage.unavailable.items():
            if name not in ms.unavailable:  # (one already unavailable keeps its own reason)
                ms.miss(reason, name)
    values = {name: ms.values.get(name) for name in METRIC_NAMES}
    return EventResult(ev, values, ms.unavailable, _series(wgrid, west, wh), t_end, notes, friction=fr,
                       speed_series_columns=_speed_series(grid, est), damage=damage.reasons if damage else [])


def analyse_log(log: LogData, vehicle: Vehicle | None = None, criteria: Mapping[str, Criterion] | None = None,
                *, events: EventSettings = EventSettings(), speed: SpeedSettings = SpeedSettings()) -> AnalysisResult:
    """Find the braking events of ``log``, estimate and measure each, judge ``criteria``.

    The vehicle comes from the log's metadata when it is a brakelab log, else ``vehicle``.
    """
    veh, source, warnings = vehicle_for(log, vehicle)
    warnings = list(log.warnings) + warnings
    signals = {k: s for k, s in log.signals.items() if len(s)}
    if log.source == "brakelab":  # a mapped log's latencies are its mapping's (latency_s), applied by the reader
        signals = align_latency(signals, veh)
    signals, repeated = strictly_increasing(signals)
    warnings += repeated
    metadata_reason = None
    if log.metadata_suspect and (source == "log metadata" or not log.metadata.get("vehicle")):
        metadata_reason = log.metadata_suspect + (
            "; give the vehicle (--vehicle) to analyse the log with it" if source == "log metadata" else
            "; the vehicle and scenario it records are lost")
    found = find_events(signals, veh, events) if signals else []
    results: list[EventResult] = []
    rejected = [e for e in found if not e.accepted]
    said = any(w.startswith("nothing to analyse") for w in warnings)
    if not signals and not said:
        warnings.append("nothing to analyse: the log holds none of the quantities brakelab needs")
    elif signals and not found:
        warnings.append("nothing to analyse: no braking event found (no actuation or deceleration above threshold)")
    t_end = max(float(s.t_s[-1]) for s in signals.values()) if signals else 0.0
    offset = offset_from_signals(signals)  # once per log: rest intervals anywhere in it
    if offset is not None and not offset.found:
        spec = veh.sensors.accumulator_current
        offset = declared_offset(spec.bias, spec.noise_std)
        # a brakelab log records the sensor model it was made with: its declared bias is the bias;
        # a foreign log's vehicle file is the team's word for it, worth saying
        if log.source != "brakelab" and any(s.startswith("battery_") for s in signals):
            warnings.append(f"no rest interval (motors without torque for {MIN_REST_S:g} s) to measure the pack "
                            f"current sensor's offset: the vehicle file's bias ({spec.bias:g} A) is used")
    for ev in (e for e in found if e.accepted):
        res = analyse_event(signals, ev, veh, t_end, events, speed, log, metadata_reason, offset)
        if criteria:
            res.verdicts = evaluate_criteria(criteria, res.metrics, res.unavailable)
        results.append(res)
    if found and not results:
        warnings.append("nothing to analyse: every braking event was rejected (see the reasons)")
    return AnalysisResult(path=log.path, sha256=log.sha256, vehicle=veh, vehicle_source=source, events=results,
                          rejected=rejected, warnings=warnings,
                          file_damage=[d.message for d in log.damaged(*INTEGRITY_KINDS)])


def validation_vehicle(vehicle: Vehicle) -> Vehicle:
    """Validation helper: ``vehicle`` with its truth logged at the simulator's 1 ms step, so that
    :func:`truth_comparison` interpolates no truth at the grids' times."""
    return vehicle.model_copy(update={"sensors": vehicle.sensors.model_copy(update={"truth_rate_hz": 1000.0})})


def truth_columns(series: pd.DataFrame, log: LogData) -> pd.DataFrame:
    """Validation helper: ``series`` with the log's ground truth interpolated at its times
    (columns ``truth:<topic.field>``). Never used by the analysis itself."""
    out = series.copy()
    t = series["t_s"].to_numpy()
    for name, sig in sorted(log.truth.items()):
        if len(sig) < 2:
            continue
        values = np.asarray(sig.values, dtype=float)
        columns = [(name, values)] if values.ndim == 1 else [(f"{name}[{j}]", values[:, j]) for j in range(values.shape[1])]
        for col, y in columns:
            out[f"truth:{col}"] = np.interp(t, sig.t_s, y, left=np.nan, right=np.nan)
    return out


def truth_comparison(result: AnalysisResult, log: LogData) -> list[dict[str, float | None]]:
    """Validation helper: per event, the estimation errors against the log's ground truth.

    ``v_rmse_mps`` and ``a_rmse_mps2`` over [start, end] (the deceleration also while the true
    speed is above 0.1 m/s, ``a_rmse_moving_mps2``: the standstill step falls between two IMU
    samples); slip errors while the true speed is above 3 m/s: of the slip of eq. 2.12 against
    (V - omega r)/max(V, Vlow) of the true speeds (``slip_max``, ``slip_p99``, ``slip_rms``) and
    of the tyre's transient slip state against the truth's (``slip_state_max``,
    ``slip_state_p99``); and, for a log whose metadata holds the simulator's truth metrics (its
    first braking), the relative errors of stopping distance, MFDD, time to stop, mean
    deceleration and (when observable) peak mu, and the reaction time's error [s].

    The truth is interpolated at the grids' times: log it at the simulator's step
    (``sensors.truth_rate_hz`` 1000) for a comparison that interpolates nothing (the speed grid
    sits on the IMU samples, the wheel grid on the wheel speeds', both between the 200 Hz truth
    samples by their latency).
    """
    out = []
    truth_metrics = log.metadata.get("truth_metrics") if isinstance(log.metadata, dict) else None
    for k, ev in enumerate(result.events):
        row: dict[str, float | None] = {}
        # speed and acceleration on the filter's own grid, slip on the wheel grid
        ds = truth_columns(ev.speed_series if ev.speed_series is not None else ev.series, log)
        if "truth:/truth/vehicle.v_mps" in ds:
            t = ds["t_s"].to_numpy()
            inside = (t >= ev.event.t_start_s) & (t <= ev.t_end_s)
            vt = ds["truth:/truth/vehicle.v_mps"].to_numpy()
            ev_ = ds["v_est_mps"].to_numpy() - vt
            ea = ds["a_est_mps2"].to_numpy() - ds["truth:/truth/vehicle.a_mps2"].to_numpy()
            row["v_rmse_mps"] = float(np.sqrt(np.nanmean(ev_[inside] ** 2)))
            row["a_rmse_mps2"] = float(np.sqrt(np.nanmean(ea[inside] ** 2)))
            moving = inside & (vt > 0.1)
            row["a_rmse_moving_mps2"] = float(np.sqrt(np.nanmean(ea[moving] ** 2))) if moving.any() else None
        df = truth_columns(ev.series, log)
        if "truth:/truth/vehicle.v_mps" in df:
            t = df["t_s"].to_numpy()
            inside = (t >= ev.event.t_start_s) & (t <= ev.t_end_s)
            vt = df["truth:/truth/vehicle.v_mps"].to_numpy()
            fast = inside & (vt > 3.0)
            veh = result.vehicle
            radii = [veh.wheels.rolling_radius_front_m] * 2 + [veh.wheels.rolling_radius_rear_m] * 2
            kin, state = [], []
            for i, w in enumerate(WHEELS):
                omega_t = f"truth:/truth/wheels.omega_radps[{i}]"
                if f"slip_kinematic_{w}" in df and omega_t in df:
                    s_true = (vt - df[omega_t].to_numpy() * radii[i]) / np.maximum(vt, veh.tyre.low_speed_threshold_mps)
                    kin.append(np.abs(df[f"slip_kinematic_{w}"].to_numpy() - s_true)[fast])
                if f"slip_{w}" in df and f"truth:/truth/wheels.slip[{i}]" in df:
                    state.append(np.abs(df[f"slip_{w}"].to_numpy() - df[f"truth:/truth/wheels.slip[{i}]"].to_numpy())[fast])
            for prefix, errs in (("slip", kin), ("slip_state", state)):
                e = np.concatenate(errs) if errs else np.array([])
                e = e[np.isfinite(e)]
                row.update({f"{prefix}_p99": float(np.percentile(e, 99)) if e.size else None,
                            f"{prefix}_max": float(np.max(e)) if e.size else None,
                            f"{prefix}_rms": float(np.sqrt(np.mean(e**2))) if e.size else None})
        if k == 0 and isinstance(truth_metrics, dict):
            for name in ("stopping_distance_m", "mfdd_mps2", "time_to_stop_s", "initial_speed_kmh", "mean_decel_mps2"):
                a, b = ev.metrics.get(name), truth_metrics.get(name)
                row[f"{name}_rel_err"] = (a / b - 1.0) if a is not None and b else None
            a, b = ev.metrics.get("reaction_time_s"), truth_metrics.get("reaction_time_s")
            row["reaction_time_s_err_s"] = (a - b) if a is not None and b is not None else None
        mu_t = log.truth.get("/truth/vehicle.mu_surface_peak")
        if mu_t is not None and len(mu_t) and ev.metrics.get("mu_peak_est") is not None:
            truth_mu = float(np.interp(ev.event.t_start_s, mu_t.t_s, mu_t.values))
            row["mu_truth"] = truth_mu
            row["mu_peak_rel_err"] = ev.metrics["mu_peak_est"] / truth_mu - 1.0
        out.append(row)
    return out
