"""Braking events: where a log brakes, and whether each braking is valid for analysis.

An event runs from the first actuation (EBS trigger, deceleration demand, pedal, line pressure
or regenerative torque above its threshold; the control's own actuation, EBS, demand or pedal,
when the log holds it: UN R13 counts the stopping distance from the first actuation of the
control) to standstill or release (of the control, when logged); actuations closer than
``merge_gap_s`` are one event (ABS releases, a driver's stab). The deceleration itself is a
trigger only in logs that hold no actuation channel at all. Validity gates: the entry speed is
inside a window, and the car was rolling steadily (no brake, no skid: its undriven wheels agree)
before braking, so the estimator can calibrate on the free-rolling wheels. A braking entered
while the speed still changed (a fade test driving straight back into the next stop) is
analysed, with a note. A rejected event keeps the reason it was rejected.

The start of an actuation is where its signal left zero: a continuous signal's first rising
segment above its noise level is extrapolated back to zero; for the boolean EBS state it is the
midpoint between the last sample at rest and the first triggered one. brakelab's logs publish
the EBS state on change as well, so the two share the trigger instant and the start is exact;
a log that samples the state only periodically (at 100 Hz) gives the trigger to +/- 5 ms, which
is +/- 0.9 % of the stopping distance of a 40 km/h EBS test.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from brakelab.io.log_data import Signal
from brakelab.median import median, nanmedian
from brakelab.units import KMH_PER_MPS
from brakelab.vehicle.model import Vehicle

ACTUATION_CHANNELS = ("ebs_triggered", "demand_decel_mps2", "pedal_travel", "brake_pressure_front_pa",
                      "brake_pressure_rear_pa", "motor_torque_rl_nm", "motor_torque_rr_nm")
_KIND = {"ebs_triggered": "ebs", "demand_decel_mps2": "demand", "pedal_travel": "pedal",
         "brake_pressure_front_pa": "pressure", "brake_pressure_rear_pa": "pressure",
         "motor_torque_rl_nm": "regen", "motor_torque_rr_nm": "regen", "accel_x_mps2": "decel"}
CONTROL_KINDS = ("ebs", "demand", "pedal")
CORE_CHANNELS = ("accel_x_mps2", "wheel_speed_fl_radps", "wheel_speed_fr_radps", "wheel_speed_rl_radps",
                 "wheel_speed_rr_radps")  # the control's own actuation (reaction time starts here)


@dataclass(frozen=True)
class EventSettings:
    """Thresholds and gates of the event segmentation (SI)."""

    pressure_on_pa: float = 2.0e5
    demand_on_mps2: float = 0.5
    pedal_on: float = 0.05
    regen_torque_on_nm: float = 5.0  # motor shaft torque below minus this
    decel_on_mps2: float = 3.0  # smoothed IMU deceleration, only for logs without actuation channels
    decel_smoothing_s: float = 0.05
    merge_gap_s: float = 0.3
    min_duration_s: float = 0.2
    min_entry_speed_kmh: float = 10.0
    max_entry_speed_kmh: float = 150.0
    steady_window_s: float = 0.1  # the car must roll freely over this long before actuation ...
    steady_max_spread: float = 0.02  # ... its undriven (front) wheels agreeing within this share
    steady_max_accel_mps2: float = 1.0  # an entry faster-changing than this is noted (not rejected)
    calibration_window_s: float = 2.0  # cruise used to calibrate the estimator (at most)
    post_window_s: float = 0.5  # data kept after standstill or release


@dataclass
class BrakingEvent:
    """One braking found in a log; times from the log epoch [s], latency-corrected."""

    index: int
    t_start_s: float  # first actuation
    t_release_s: float  # last actuation ended (or the end of the data)
    trigger: str  # kind of the first actuation: ebs, demand, pedal, pressure, regen, decel
    t_control_s: float | None  # first actuation of the control (EBS, demand, pedal), if logged
    t_calib_start_s: float  # start of the pre-event cruise window
    entry_speed_mps: float | None = None
    t_start_std_s: float = 0.0  # standard uncertainty of t_start_s from the sample timing [s]
    accepted: bool = True
    reason: str | None = None  # why it was rejected
    notes: list[str] = field(default_factory=list)

    def reject(self, reason: str) -> None:
        self.accepted = False
        self.reason = reason


def _boolean_switch(t: np.ndarray, j: int) -> float:
    """When a boolean switched between its samples ``j - 1`` (before) and ``j`` (after): at
    sample ``j`` itself when that one is an extra message (published because the state changed:
    it and its two neighbours fit within 1.5 periods, where periodic samples need two), else at
    the midpoint (periodic samples only bound the switch). The period is half the median span of
    two steps, which jitter, bursts and duplicated messages do not shift much."""
    if j + 1 >= len(t):  # (the caller has j >= 1)
        return 0.5 * float(t[j - 1] + t[j])
    lo, hi = max(j - 20, 0), min(j + 22, len(t))
    spans = t[lo + 2:hi] - t[lo:hi - 2]
    if spans.size:
        period = 0.5 * float(median(spans))
        if period > 0 and t[j + 1] - t[j - 1] < 1.5 * period:
            return float(t[j])
    return 0.5 * float(t[j - 1] + t[j])


def _onset(t: np.ndarray, y: np.ndarray, i: int, rest: float, boolean: bool) -> float:
    """Time the signal left zero before its first sample ``i`` above the threshold: walk back
    while above ``rest`` (the noise level), then extrapolate the first rising segment to zero
    (not before the last sample at or below zero); a boolean switched where its change message
    says, else at the midpoint of its samples."""
    j = i
    while j > 0 and y[j - 1] > rest:
        j -= 1
    if j == 0:
        return float(t[0])
    if boolean:
        return _boolean_switch(t, j)
    if j + 1 < len(y) and y[j + 1] > y[j]:
        slope = (y[j + 1] - y[j]) / (t[j + 1] - t[j])
        t_ext = t[j] - y[j] / slope
        earliest = t[j - 1] if y[j - 1] <= 0.0 or j < 2 else t[j - 2]
        return float(min(max(t_ext, earliest), t[j]))
    return 0.5 * float(t[j - 1] + t[j])


def _intervals(sig: Signal, on: float, rest: float, boolean: bool, sign: float = 1.0) -> list[tuple[float, float]]:
    """(onset, release) of each run of ``sign * value > on``; ``rest`` is in the same sign."""
    t = sig.t_s
    y = sign * np.nan_to_num(np.asarray(sig.values, dtype=float), nan=-np.inf)
    above = y > on
    if not above.any():
        return []
    m = np.concatenate(([False], above, [False]))
    d = np.flatnonzero(m[1:] != m[:-1])
    out = []
    for a, b in zip(d[::2], d[1::2]):
        t_on = _onset(t, y, int(a), rest, boolean)
        t_off = float(t[b]) if b < len(t) else float(t[-1])
        out.append((t_on, t_off))
    return out


def _moving_mean(y: np.ndarray, n: int) -> np.ndarray:
    if n <= 1 or len(y) < n:
        return y
    c = np.cumsum(np.concatenate(([0.0], y)))
    out = (c[n:] - c[:-n]) / n
    return np.concatenate((np.full(n - 1, out[0]), out))


def actuation_intervals(signals: dict[str, Signal], settings: EventSettings) -> list[tuple[float, float, str]]:
    """All actuation runs as (onset, release, kind), before merging."""
    out: list[tuple[float, float, str]] = []
    thresholds = {
        "ebs_triggered": (0.5, 0.5, True, 1.0),
        "demand_decel_mps2": (settings.demand_on_mps2, 0.05 * settings.demand_on_mps2, False, 1.0),
        "pedal_travel": (settings.pedal_on, 0.1 * settings.pedal_on, False, 1.0),
        "brake_pressure_front_pa": (settings.pressure_on_pa, 0.25 * settings.pressure_on_pa, False, 1.0),
        "brake_pressure_rear_pa": (settings.pressure_on_pa, 0.25 * settings.pressure_on_pa, False, 1.0),
        "motor_torque_rl_nm": (settings.regen_torque_on_nm, 0.2 * settings.regen_torque_on_nm, False, -1.0),
        "motor_torque_rr_nm": (settings.regen_torque_on_nm, 0.2 * settings.regen_torque_on_nm, False, -1.0),
    }
    present = [n for n in ACTUATION_CHANNELS if n in signals and len(signals[n]) > 1]
    for name in present:
        on, rest, boolean, sign = thresholds[name]
        for t_on, t_off in _intervals(signals[name], on, rest, boolean, sign):
            out.append((t_on, t_off, _KIND[name]))
    if not present and "accel_x_mps2" in signals and len(signals["accel_x_mps2"]) > 1:
        sig = signals["accel_x_mps2"]
        period = float(median(np.diff(sig.t_s)))
        n = max(int(round(settings.decel_smoothing_s / period)), 1)
        smooth = Signal(sig.t_s, _moving_mean(np.nan_to_num(sig.values), n))
        for t_on, t_off in _intervals(smooth, settings.decel_on_mps2, 0.3 * settings.decel_on_mps2, False, -1.0):
            out.append((t_on, t_off, "decel"))
    return out


def _wheel_columns(signals: dict[str, Signal], vehicle: Vehicle, t0: float,
                   t1: float) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
    """(times, {wheel: speed [m/s]}) of the wheel-speed samples in [t0, t1], or None."""
    radii = {"fl": vehicle.wheels.rolling_radius_front_m, "fr": vehicle.wheels.rolling_radius_front_m,
             "rl": vehicle.wheels.rolling_radius_rear_m, "rr": vehicle.wheels.rolling_radius_rear_m}
    ref = None
    cols = {}
    for w, r in radii.items():
        sig = signals.get(f"wheel_speed_{w}_radps")
        if sig is None or len(sig) < 2:
            continue
        lo, hi = np.searchsorted(sig.t_s, [t0, t1])
        if hi - lo < 2:
            continue
        if ref is None:
            ref = sig.t_s[lo:hi]
        cols[w] = np.interp(ref, sig.t_s, sig.values) * r
    return (ref, cols) if ref is not None else None


def _entry(signals: dict[str, Signal], vehicle: Vehicle, ev: BrakingEvent,
           settings: EventSettings) -> tuple[float | None, float | None, float | None]:
    """(entry speed [m/s], speed slope over the steady window [m/s^2], relative spread of the
    undriven wheels [-]) before the event, from the wheels (else GNSS: no spread)."""
    w = _wheel_columns(signals, vehicle, ev.t_start_s - settings.steady_window_s, ev.t_start_s)
    if w is not None and len(w[0]) >= 3:
        tt, cols = w
        free = [cols[x] for x in ("fl", "fr") if x in cols] or list(cols.values())
        vv = np.nanmax(np.column_stack(free), axis=1)
        ok = np.isfinite(vv)
        if ok.sum() >= 3:
            slope, icpt = np.polyfit(tt[ok] - ev.t_start_s, vv[ok], 1)
            spread = None
            if len(free) > 1:
                stack = np.column_stack(free)
                spread = float(nanmedian((np.nanmax(stack, axis=1) - np.nanmin(stack, axis=1)) / np.maximum(vv, 1.0)))
            return float(icpt), float(slope), spread
    gnss = signals.get("gnss_speed_mps")
    if gnss is not None and len(gnss) >= 2:
        lo, hi = np.searchsorted(gnss.t_s, [ev.t_start_s - max(settings.steady_window_s, 0.3), ev.t_start_s])
        if hi - lo >= 2:
            slope, icpt = np.polyfit(gnss.t_s[lo:hi] - ev.t_start_s, gnss.values[lo:hi], 1)
            return float(icpt), float(slope), None
    return None, None, None


_KIND_CHANNELS = {"ebs": ("ebs_triggered",), "demand": ("demand_decel_mps2",), "pedal": ("pedal_travel",),
                  "pressure": ("brake_pressure_front_pa", "brake_pressure_rear_pa"),
                  "regen": ("motor_torque_rl_nm", "motor_torque_rr_nm"), "decel": ("accel_x_mps2",)}


def onset_std(signals: dict[str, Signal], kind: str, t_on: float) -> float:
    """Standard uncertainty of an actuation's onset ``t_on`` from its channel's sample timing [s].

    A boolean switch taken from its change message is exact (0); between periodic samples the
    switch is anywhere in the period (uniform: period / sqrt 12); a continuous signal's onset,
    extrapolated within the period before its first sample above the threshold, gets the same."""
    best = None
    for name in _KIND_CHANNELS.get(kind, ()):
        sig = signals.get(name)
        if sig is None or len(sig) < 2:
            continue
        t = np.asarray(sig.t_s, dtype=float)
        j = int(np.clip(np.searchsorted(t, t_on), 1, len(t) - 1))
        if kind == "ebs" and min(abs(t[j] - t_on), abs(t[j - 1] - t_on)) < 1e-9:
            return 0.0  # the switch's own message
        lo, hi = max(j - 10, 0), min(j + 10, len(t))
        period = float(median(np.diff(t[lo:hi]))) if hi - lo > 1 else float(t[j] - t[j - 1])
        std = max(period, 0.0) / np.sqrt(12.0)
        best = std if best is None else min(best, std)
    return float(best) if best is not None else 0.0


def find_events(signals: dict[str, Signal], vehicle: Vehicle,
                settings: EventSettings = EventSettings()) -> list[BrakingEvent]:
    """Segment latency-corrected ``signals`` into braking events and apply the validity gates."""
    runs = sorted(actuation_intervals(signals, settings))
    if not runs:
        return []
    # the data starts when the estimator's own channels (IMU, wheels) have all started
    core = [s for n, s in signals.items() if (n in CORE_CHANNELS) and len(s)] or [s for s in signals.values() if len(s)]
    t_data0 = max(float(s.t_s[0]) for s in core)
    t_data1 = max(float(s.t_s[-1]) for s in signals.values() if len(s))
    merged: list[list] = []
    for t_on, t_off, kind in runs:
        if merged and t_on <= merged[-1][1] + settings.merge_gap_s:
            cur = merged[-1]
            cur[1] = max(cur[1], t_off)
            cur[2].append((t_on, t_off, kind))
        else:
            merged.append([t_on, t_off, [(t_on, t_off, kind)]])
    events: list[BrakingEvent] = []
    ends = {float(signals[n].t_s[-1]) for n in ACTUATION_CHANNELS if n in signals and len(signals[n])}
    prev_release = -np.inf
    for _, t_off, members in merged:
        control = [m for m in members if m[2] in CONTROL_KINDS]
        # the control's own actuation starts and ends the event when the log holds it
        first = min(control or members)
        t_on = first[0]
        if control:
            t_off = max(m[1] for m in control)
        t_calib = max(t_on - settings.calibration_window_s, t_data0, prev_release + settings.post_window_s)
        ev = BrakingEvent(index=len(events), t_start_s=t_on, t_release_s=min(t_off, t_data1), trigger=first[2],
                          t_control_s=t_on if control else None, t_calib_start_s=t_calib,
                          t_start_std_s=onset_std(signals, first[2], t_on))
        events.append(ev)
        _gate(signals, vehicle, ev, settings, prev_release, t_data0, t_off in ends or ev.t_release_s >= t_data1)
        prev_release = ev.t_release_s
    return events


def _gate(signals, vehicle, ev: BrakingEvent, settings: EventSettings, prev_release: float, t_data0: float,
          at_end: bool = False) -> None:
    if ev.t_release_s - ev.t_start_s < settings.min_duration_s:
        if at_end:  # still actuated at the end of its data: the log ends, not the braking
            ev.reject(f"the log ends {ev.t_release_s - ev.t_start_s:.3f} s after the actuation, while still braking "
                      f"(less than {settings.min_duration_s} s of braking to analyse)")
        else:
            ev.reject(f"actuation lasted {ev.t_release_s - ev.t_start_s:.3f} s, less than {settings.min_duration_s} s")
        return
    if ev.t_start_s - settings.steady_window_s < t_data0:
        ev.reject(f"only {ev.t_start_s - t_data0:.3f} s of data before actuation "
                  f"(need {settings.steady_window_s} s of steady running)")
        return
    if ev.t_start_s - prev_release < settings.steady_window_s + settings.post_window_s:
        ev.reject(f"the previous braking ended only {ev.t_start_s - prev_release:.3f} s before "
                  f"(need {settings.steady_window_s + settings.post_window_s} s)")
        return
    v0, slope, spread = _entry(signals, vehicle, ev, settings)
    if v0 is None:
        ev.reject("no wheel speed or GNSS speed before actuation: entry speed unknown")
        return
    ev.entry_speed_mps = v0
    v_kmh = v0 * KMH_PER_MPS
    if not settings.min_entry_speed_kmh <= v_kmh <= settings.max_entry_speed_kmh:
        ev.reject(f"entry speed {v_kmh:.1f} km/h outside [{settings.min_entry_speed_kmh}, "
                  f"{settings.max_entry_speed_kmh}] km/h")
        return
    if spread is not None and spread > settings.steady_max_spread:
        ev.reject(f"not steady before braking: the undriven wheels disagree by {100 * spread:.1f} % over the last "
                  f"{settings.steady_window_s} s (limit {100 * settings.steady_max_spread:.0f} %): braked or skidding")
        return
    if abs(slope) > settings.steady_max_accel_mps2:
        ev.notes.append(f"entered the braking with the speed changing at {slope:+.2f} m/s^2 (not at a steady speed)")
