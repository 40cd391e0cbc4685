"""Braking-event segmentation and validity gates on hand-built signals (closed-form onsets)."""

from __future__ import annotations

import numpy as np
import pytest

from brakelab.analysis.events import EventSettings, actuation_intervals, find_events
from brakelab.io.log_data import Signal
from brakelab.io.vehicle_file import load_vehicle

VEH = load_vehicle("fenice")
R = VEH.wheels.rolling_radius_front_m


def _wheels(t: np.ndarray, v: np.ndarray) -> dict[str, Signal]:
    return {f"wheel_speed_{w}_radps": Signal(t, v / R) for w in ("fl", "fr", "rl", "rr")}


def _cruise_then_brake(t_brake: float = 2.0, v0: float = 20.0, decel: float = 8.0, dt: float = 0.005,
                       t_end: float = 6.0, rate_hz: float = 200.0):
    t = np.arange(0.0, t_end, 1.0 / rate_hz)
    v = np.where(t < t_brake, v0, np.maximum(v0 - decel * (t - t_brake), 0.0))
    return t, v


def test_pressure_ramp_onset_is_extrapolated_to_its_start():
    # a ramp that starts between two samples: 0 before t_r, 100 bar/s after
    t = np.arange(0.0, 4.0, 0.005)
    t_r = 2.0013
    p = np.clip((t - t_r) * 100e5, 0.0, 60e5)
    runs = actuation_intervals({"brake_pressure_front_pa": Signal(t, p)}, EventSettings())
    assert len(runs) == 1
    onset, release, kind = runs[0]
    assert kind == "pressure"
    assert onset == pytest.approx(t_r, abs=1e-9)
    assert release == pytest.approx(t[-1])


def test_boolean_trigger_onset_is_the_midpoint_between_samples():
    t = np.arange(0.0, 3.0, 0.01)
    ebs = (t >= 1.234).astype(float)  # first true sample 1.24, last false 1.23
    (onset, _, kind), = actuation_intervals({"ebs_triggered": Signal(t, ebs)}, EventSettings())
    assert kind == "ebs"
    assert onset == pytest.approx(1.235)


def test_a_change_message_gives_the_trigger_exactly():
    """brakelab's logs publish the EBS state on change too: the start is the trigger itself."""
    for trigger in (1.234, 1.2301, 1.2399, 1.24):  # between samples, just after, just before, on one
        t = np.arange(0.0, 3.0, 0.01)
        ebs = (t >= trigger + 1e-9).astype(float)  # a periodic sample at the trigger instant still says "not yet"
        k = int(np.searchsorted(t, trigger, side="right"))
        t, ebs = np.insert(t, k, trigger), np.insert(ebs, k, 1.0)
        (onset, _, _), = actuation_intervals({"ebs_triggered": Signal(t, ebs)}, EventSettings())
        assert onset == pytest.approx(trigger, abs=1e-12)


def test_regen_torque_counts_only_when_negative_beyond_threshold():
    t = np.arange(0.0, 3.0, 0.01)
    tq = np.where((t > 1.0) & (t < 2.0), -12.0, 4.0)  # drive torque +4 N m outside
    runs = actuation_intervals({"motor_torque_rl_nm": Signal(t, tq)}, EventSettings())
    assert [(k, round(a, 2), round(b, 2)) for a, b, k in runs] == [("regen", 1.0, 2.0)]


def test_an_accepted_event_with_its_entry_speed_and_control_time():
    t, v = _cruise_then_brake()
    sig = _wheels(t, v)
    sig["demand_decel_mps2"] = Signal(t, np.where(t >= 2.0, 8.0, 0.0))
    sig["brake_pressure_front_pa"] = Signal(t, np.where(t >= 2.05, 50e5, 0.0))
    (ev,) = find_events(sig, VEH)
    assert ev.accepted, ev.reason
    assert ev.trigger == "demand"
    assert ev.t_control_s == pytest.approx(ev.t_start_s)
    assert 1.995 <= ev.t_start_s <= 2.0
    assert ev.entry_speed_mps == pytest.approx(20.0, abs=1e-6)
    assert ev.t_calib_start_s == pytest.approx(max(ev.t_start_s - EventSettings().calibration_window_s, 0.0))


def test_abs_release_gaps_merge_into_one_event():
    t, v = _cruise_then_brake()
    p = np.where((t >= 2.0) & (t < 4.5), 60e5, 0.0)
    p[(t > 2.5) & (t < 2.6)] = 0.0  # a 0.1 s ABS release: shorter than merge_gap_s
    sig = _wheels(t, v) | {"brake_pressure_front_pa": Signal(t, p)}
    events = find_events(sig, VEH)
    assert len(events) == 1
    assert events[0].t_release_s == pytest.approx(4.5, abs=0.01)
    split = find_events(sig, VEH, EventSettings(merge_gap_s=0.05))
    assert len(split) == 2


@pytest.mark.parametrize("case, reason", [
    ("slow", "entry speed"),
    ("skidding", "not steady before braking"),
    ("short", "actuation lasted"),
    ("early", "of data before actuation"),
    ("no_speed", "entry speed unknown"),
])
def test_rejections_name_the_reason(case, reason):
    t, v = _cruise_then_brake(v0=2.0 if case == "slow" else 20.0)
    t_on = 0.05 if case == "early" else 2.0
    t_off = t_on + (0.1 if case == "short" else 3.0)
    sig = {} if case == "no_speed" else _wheels(t, v)
    if case == "skidding":  # one front wheel already 10 % slow before the pressure rises
        sig["wheel_speed_fl_radps"] = Signal(t, 0.9 * v / R)
    sig["brake_pressure_front_pa"] = Signal(t, np.where((t >= t_on) & (t < t_off), 50e5, 0.0))
    sig["accel_x_mps2"] = Signal(t, np.zeros_like(t))
    (ev,) = find_events(sig, VEH)
    assert not ev.accepted
    assert reason in ev.reason


def test_a_braking_entered_while_accelerating_is_analysed_with_a_note():
    t, v = _cruise_then_brake()
    v = np.where(t < 2.0, 10.0 + 5.0 * t, v)  # a fade test driving straight into the next stop
    sig = _wheels(t, v) | {"brake_pressure_front_pa": Signal(t, np.where(t >= 2.0, 50e5, 0.0))}
    (ev,) = find_events(sig, VEH)
    assert ev.accepted
    assert "+5.00 m/s^2" in ev.notes[0]


def test_a_braking_too_soon_after_the_previous_is_rejected():
    t = np.arange(0.0, 12.0, 0.005)
    v = np.full_like(t, 20.0)
    p = np.where(((t >= 2.0) & (t < 4.0)) | ((t >= 4.5) & (t < 6.0)) | ((t >= 9.0) & (t < 10.0)), 50e5, 0.0)
    sig = _wheels(t, v) | {"brake_pressure_front_pa": Signal(t, p)}
    events = find_events(sig, VEH)
    assert [e.accepted for e in events] == [True, False, True]
    assert "previous braking ended" in events[1].reason


def test_deceleration_triggers_only_without_actuation_channels():
    t, v = _cruise_then_brake()
    ax = np.where((t >= 2.0) & (v > 0), -8.0, 0.0)
    sig = _wheels(t, v) | {"accel_x_mps2": Signal(t, ax)}
    (ev,) = find_events(sig, VEH)
    assert ev.trigger == "decel" and ev.accepted and ev.t_control_s is None
    sig["brake_pressure_front_pa"] = Signal(t, np.zeros_like(t))  # an actuation channel, never active
    assert find_events(sig, VEH) == []


def test_no_actuation_no_event():
    t, v = _cruise_then_brake(decel=0.0)
    assert find_events(_wheels(t, v), VEH) == []


def test_jittery_periodic_booleans_keep_the_unbiased_midpoint():
    """A periodic-only state with receive-time jitter (a ROS 2 bag of std_msgs/Bool) is not
    mistaken for change messages: the onset stays the midpoint, unbiased, within the period."""
    rng = np.random.default_rng(11)
    errors = []
    for _ in range(200):
        trigger = rng.uniform(1.0, 2.0)
        t = np.arange(0.0, 3.0, 0.01) + rng.normal(0.0, 0.001, 300)
        t.sort()
        ebs = (t >= trigger).astype(float)
        (onset, _, _), = actuation_intervals({"ebs_triggered": Signal(t, ebs)}, EventSettings())
        errors.append(onset - trigger)
    errors = np.array(errors)
    assert abs(errors.mean()) < 0.0006 and np.abs(errors).max() < 0.008


def test_the_trigger_instant_carries_its_sample_timing_uncertainty():
    """A periodic EBS state at 10 Hz bounds the trigger to a 100 ms period: std 100/sqrt 12 ms;
    its change message gives it exactly (std 0)."""
    t, v = _cruise_then_brake()
    sig = _wheels(t, v)
    te = np.arange(0.0, 6.0, 0.1)
    sig["ebs_triggered"] = Signal(te, (te >= 2.0).astype(float))
    ev, = find_events(sig, VEH)
    assert ev.t_start_std_s == pytest.approx(0.1 / np.sqrt(12.0))
    k = int(np.searchsorted(te, 2.03))
    sig["ebs_triggered"] = Signal(np.insert(te, k, 2.03), np.insert((te >= 2.03).astype(float), k, 1.0))
    ev, = find_events(sig, VEH)
    assert ev.t_start_s == pytest.approx(2.03) and ev.t_start_std_s == 0.0
