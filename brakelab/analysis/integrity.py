"""Incomplete and untrustworthy data: which metrics of a braking event the damage of its log
touches (docs/metrics.md, "Verdicts"; docs/log-format.md, "Damaged input").

The rule: a metric computed from incomplete or untrustworthy data is unavailable, with the
reason, and so is its verdict (never a pass). An event is incomplete when, over the span the
analysis reads for it (its calibration cruise to its standstill or release):

- a channel it reads has a gap (``LogData.damage`` of kind ``gap``, found by the reader from the
  sequence numbers or the sample period), or starts or ends inside the span;
- the data end while the car still brakes: not at standstill, and the actuation lasts to the
  end of the data (or ends less than the post-event window before it), e.g. a truncated file.

The metrics that depend on the missing span become unavailable: every metric depends on the
speed estimate, and so on the IMU, the wheel speeds, GNSS, the actuation channels (the
event's start) and the brake pressures and motor torques (which axles roll freely); the
accumulator's voltage and current feed only the regenerated energy. The speed estimate is
smoothed over the event's whole window (Kalman filter and RTS smoother), so even the entry
metrics (initial speed, reaction time) move with data later in the event: they go too. The
metrics of the log's other events, whose windows the damage does not touch, stay. A metadata
record that fails its integrity check makes every metric unavailable when the vehicle comes
from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from brakelab.analysis.estimation import CUBIC, MONOTONE
from brakelab.analysis.events import CORE_CHANNELS, BrakingEvent
from brakelab.analysis.metrics import METRIC_NAMES
from brakelab.io.log_data import GAP, TRUNCATED, LogData, Signal
from brakelab.median import median

# quantities that feed only some metrics; every other one feeds them all (through the speed estimate)
ONLY_FEEDS: dict[str, tuple[str, ...]] = {
    "battery_voltage_v": ("energy_regen_j", "regen_share"),
    "battery_current_a": ("energy_regen_j", "regen_share"),
    "soc": (),
    "motor_speed_rl_radps": (),
    "motor_speed_rr_radps": (),
}
STRICT = tuple(CUBIC) + tuple(MONOTONE)  # resampled by splines: their times must strictly increase


def metrics_fed_by(quantity: str) -> tuple[str, ...]:
    """The metrics a quantity feeds."""
    return ONLY_FEEDS.get(quantity, METRIC_NAMES)


def strictly_increasing(signals: dict[str, Signal]) -> tuple[dict[str, Signal], list[str]]:
    """The spline-resampled signals with one sample per time (the first kept), and warnings for
    those that had samples at the same time with different values. (The reader drops exact
    repeats; same-time samples of other quantities stay: an event topic's step.)"""
    out = dict(signals)
    warnings = []
    for name in STRICT:
        sig = signals.get(name)
        if sig is None or len(sig) < 2:
            continue
        same = np.flatnonzero(np.diff(sig.t_s) <= 0)
        if same.size:
            keep = np.concatenate(([True], np.diff(sig.t_s) > 0))
            out[name] = Signal(sig.t_s[keep], sig.values[keep])
            warnings.append(f"{name}: {same.size} samples at the same time as another with a different value "
                            "dropped (the first kept)")
    return out, warnings


@dataclass
class EventDamage:
    """What the damage of a log does to one event: metric -> reason, and the reasons in order."""

    unavailable: dict[str, str] = field(default_factory=dict)
    reasons: list[str] = field(default_factory=list)
    truncated: bool = False  # the data end while the car still brakes

    def mark(self, reason: str, names) -> None:
        if reason not in self.reasons:
            self.reasons.append(reason)
        for name in names:
            if name in self.unavailable:
                if reason not in self.unavailable[name] and self.unavailable[name].count(";") < 1:
                    self.unavailable[name] += f"; {reason}"
            else:
                self.unavailable[name] = reason


RELEASE_END_TOLERANCE_S = 0.05  # a release this close to the end of the data may be the cut itself [s]


def _s(t: float) -> str:
    """A time [s] as text, 2 decimals (no "-0.00")."""
    return f"{round(t, 2) + 0.0:.2f}"


def _period(sig: Signal) -> float:
    dt = np.diff(sig.t_s)
    dt = dt[dt > 0]
    return float(median(dt)) if dt.size else 0.0


def _shift(log: LogData, signals: dict[str, Signal], name: str, topic: str | None) -> float:
    """How far the analysis' times of ``name`` lie from the log times of its topic (latency
    alignment, header stamps) [s]."""
    first = next((t["first_s"] for t in log.topics if t["name"] == topic and t["first_s"] is not None), None)
    sig = signals.get(name)
    if first is None or sig is None or not len(sig):
        return 0.0
    return float(sig.t_s[0]) - first


def event_damage(log: LogData, signals: dict[str, Signal], ev: BrakingEvent, t_end_s: float, stopped: bool,
                 final_speed_kmh: float | None, post_window_s: float,
                 metadata_reason: str | None = None, window_s: tuple[float, float] | None = None,
                 standstill_kept_s: float | None = None) -> EventDamage:
    """The metrics of an event that the damage of its log makes unavailable, with the reasons.

    ``signals`` are those the analysis read (latency-aligned); the event spans
    [``ev.t_calib_start_s``, ``t_end_s``] (standstill or release), and the speed estimate is
    smoothed over ``window_s`` (default that span; the analysis keeps some standstill after the
    stop for the filter's zero-velocity updates: data missing there move the metrics too);
    ``metadata_reason`` says why the vehicle the analysis uses (from the log's metadata) cannot
    be trusted, if it cannot. ``standstill_kept_s``: when the car ``stopped``, how long after the
    standstill the metrics use data (the filter's zero-velocity updates); beyond that, a channel
    may end or have a gap without touching them (the topics of a log end at different times: their
    clocks and rates differ)."""
    out = EventDamage()
    t0, t1 = window_s if window_s is not None else (ev.t_calib_start_s, t_end_s)
    t0, t1 = min(t0, ev.t_calib_start_s), max(t1, t_end_s)
    if stopped and standstill_kept_s is not None:
        t1 = min(t1, t_end_s + standstill_kept_s)
    span = (f"{_s(ev.t_calib_start_s)}-{_s(t_end_s)} s, cruise to {'standstill' if stopped else 'release'}"
            + (f", analysed to {_s(t1)} s" if t1 > t_end_s + 0.005 else ""))
    if metadata_reason:
        out.mark(metadata_reason, METRIC_NAMES)
    # gaps the reader found, on the analysis' time axis
    for d in log.damaged(GAP):
        names = [q for q in d.quantities if q in signals]
        if not names or d.t0_s is None or d.t1_s is None:
            continue
        shift = _shift(log, signals, names[0], d.topic)
        margin = 2.0 * max(_period(signals[names[0]]), 1e-3)
        g0, g1 = d.t0_s + shift, d.t1_s + shift
        if g0 < t1 + margin and g1 > t0 - margin:
            fed = tuple(dict.fromkeys(m for q in names for m in metrics_fed_by(q)))
            out.mark(f"gap of {d.t1_s - d.t0_s:.2f} s in {d.topic} at {_s(g0)}-{_s(g1)} s inside the event "
                     f"({span})", fed)
    # channels that start or end inside the event
    for name, sig in signals.items():
        if len(sig) < 2:
            continue
        fed = metrics_fed_by(name)
        if not fed or (sig.t_s[0] <= t0 and sig.t_s[-1] >= t1):  # (tol > 0: covers the span)
            continue
        tol = 2.5 * _period(sig) + 1e-6
        if sig.t_s[0] > t0 + tol:
            out.mark(f"{name} starts at {_s(sig.t_s[0])} s, inside the event ({span})",
                     fed)
        if sig.t_s[-1] < t1 - tol:
            out.mark(f"{name} ends at {_s(sig.t_s[-1])} s, inside the event ({span})",
                     fed)
    # the data end while the car still brakes
    core = [s for n, s in signals.items() if n in CORE_CHANNELS and len(s)]
    if not stopped and core:
        t_data_end = min(float(s.t_s[-1]) for s in core)
        # the actuation lasts to the end of the data (a release found before it, even with
        # less than the post window of data after it, is a complete braking)
        if ev.t_release_s >= t_data_end - RELEASE_END_TOLERANCE_S:
            truncated = log.damaged(TRUNCATED)
            speed = f" at {final_speed_kmh:.1f} km/h" if final_speed_kmh is not None else ""
            why = "the file is truncated" if truncated else "the braking lasts to the end of the data"
            out.truncated = True
            out.mark(f"the log ends at {_s(t_data_end)} s while the car still brakes{speed}, before standstill "
                     f"({why})", METRIC_NAMES)
    return out
