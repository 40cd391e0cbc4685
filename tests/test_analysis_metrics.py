"""Event metrics on constructed speed profiles with closed-form answers (seed eq. 2.2-2.5,
UN R13 MFDD), and the counting metrics (ABS cycles, lock-ups, energy at the accumulator)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from brakelab.analysis.estimation import Grid, SpeedEstimate
from brakelab.analysis.metrics import (METRIC_NAMES, EventWindow, MetricSet, abs_metrics, energy_metrics,
                                       lockup_metrics, motion_metrics)
from brakelab.analysis.wheels import WheelEstimate
from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics.abs_cycle import count_abs_cycles
from brakelab.physics.motion import drag_force

VEH = load_vehicle("fenice")
DT = 0.001


def _estimate(t, v, a, v_std=None, a_std=None) -> SpeedEstimate:
    z = np.zeros(t.size)
    v_std = z if v_std is None else v_std
    a_std = z if a_std is None else a_std
    return SpeedEstimate(t_s=t, v_mps=v, a_mps2=a, bias_mps2=z, v_std_mps=v_std, a_std_mps2=a_std, f_corr_mps2=a,
                         v_wheel_mps=v, wheel_used=np.zeros(t.size, bool), standstill=np.zeros(t.size, bool),
                         imu_gain=1.0)


def _window(t, t_start, t_end, stopped=True) -> EventWindow:
    return EventWindow(k_start=int(np.searchsorted(t, t_start)), k_end=int(np.searchsorted(t, t_end)),
                       t_start_s=t_start, t_end_s=t_end, t_control_s=t_start, stopped=stopped)


def test_constant_deceleration_stop():
    v0, d, t_c, t_r = 20.0, 8.0, 1.0, 0.1
    t = np.arange(0.0, 5.0, DT)
    t_on = t_c + t_r
    v = np.clip(v0 - d * (t - t_on), 0.0, v0)
    a = np.where((t > t_on) & (v > 0), -d, 0.0)
    t_stop = t_on + v0 / d
    ms = MetricSet()
    mot = motion_metrics(_window(t, t_c, t_stop), _estimate(t, v, a), VEH, ms)
    m = ms.values
    assert m["initial_speed_kmh"] == pytest.approx(72.0)
    assert m["stopping_distance_m"] == pytest.approx(v0 * t_r + v0**2 / (2 * d), rel=1e-6)  # eq. 2.2 plus reaction
    assert m["time_to_stop_s"] == pytest.approx(t_r + v0 / d)
    assert m["reaction_time_s"] == pytest.approx(t_r, abs=DT)
    assert m["mean_decel_mps2"] == pytest.approx(d, rel=1e-3)
    assert m["mfdd_mps2"] == pytest.approx(d, rel=1e-6)  # constant deceleration: MFDD is it
    assert m["stopping_distance_eq22_m"] == pytest.approx(m["stopping_distance_m"], rel=1e-3)
    assert m["energy_kinetic_j"] == pytest.approx(0.5 * VEH.chassis.mass_kg * v0**2)  # eq. 2.4
    assert m["mean_brake_power_w"] == pytest.approx(0.5 * VEH.chassis.mass_kg * v0**2 / (t_r + v0 / d))  # eq. 2.5
    assert mot["mfdd"] == m["mfdd_mps2"]


def test_eq_2_3_predicts_a_stop_against_brake_force_and_drag():
    """The speed of dv/dt = -(Fb + C v^2)/M: eq. 2.3 gives its distance, eq. 2.2 does not."""
    mass, fb, v0 = VEH.chassis.mass_kg, 1500.0, 30.0
    ae = VEH.aero
    t = np.arange(0.0, 10.0, DT)
    v = np.empty(t.size)
    v[0] = v0
    def f(x):
        return -(fb + drag_force(x, ae.air_density_kgpm3, ae.drag_coefficient, ae.frontal_area_m2)) / mass if x > 0 else 0.0

    for k in range(1, t.size):  # RK2
        vm = v[k - 1] + 0.5 * DT * f(v[k - 1])
        v[k] = max(v[k - 1] + DT * f(vm), 0.0)
    a = np.gradient(v, t)
    t_stop = t[np.argmax(v <= 0.0)]
    ms = MetricSet()
    motion_metrics(_window(t, 0.0, t_stop), _estimate(t, v, a), VEH, ms)
    m = ms.values
    err23 = abs(m["stopping_distance_eq23_m"] / m["stopping_distance_m"] - 1)
    err22 = abs(m["stopping_distance_eq22_m"] / m["stopping_distance_m"] - 1)
    assert err23 < 2e-3
    assert err22 > 3 * err23


def test_release_before_standstill():
    t = np.arange(0.0, 4.0, DT)
    v = np.clip(20.0 - 5.0 * (t - 1.0), 8.0, 20.0)
    a = np.where((t > 1.0) & (v > 8.0), -5.0, 0.0)
    ms = MetricSet()
    motion_metrics(_window(t, 1.0, 3.4, stopped=False), _estimate(t, v, a), VEH, ms)
    assert ms.values["stopped"] is False
    assert ms.values["final_speed_kmh"] == pytest.approx(8.0 * 3.6, rel=1e-3)
    assert ms.values["mfdd_mps2"] is None and "0.1 v0" in ms.unavailable["mfdd_mps2"]
    assert ms.values["energy_kinetic_j"] == pytest.approx(0.5 * VEH.chassis.mass_kg * (20.0**2 - 8.0**2), rel=1e-3)


def test_abs_cycles_are_counted_from_the_line_pressure():
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 2.0, 0.005)
    p = np.clip(t * 400e5, 0, 60e5)
    for t0 in (0.5, 0.9, 1.3):  # three releases to 30 bar and reapplies
        p = np.where((t > t0) & (t < t0 + 0.1), 30e5, p)
    assert count_abs_cycles(t, p + rng.normal(0, 0.3e5, t.size)) == 3
    assert count_abs_cycles(t, np.clip(t * 400e5, 0, 60e5) + rng.normal(0, 0.3e5, t.size)) == 0
    grid = Grid(t_s=t, dt_s=0.005, channels={"brake_pressure_front_pa": p})
    ms = MetricSet()
    abs_metrics(_window(t, 0.0, 1.99), grid, ms)
    assert ms.values["abs_cycles_front"] == 3
    assert ms.values["abs_cycles"] is None and "rear" in ms.unavailable["abs_cycles"]


def _wheels(n: int, locked: np.ndarray) -> WheelEstimate:
    z = np.zeros((n, 4))
    return WheelEstimate(omega_radps=np.ones((n, 4)), alpha_radps2=z, slip_kinematic=locked * 1.0, slip=locked * 1.0,
                         brake_torque_nm=z, regen_torque_nm=z, fx_n=z, fx_from_torque=~locked, fz_n=z + 600.0,
                         mu_used=z, locked=locked, axle_force_n=np.zeros((n, 2)), axle_load_n=np.ones((n, 2)),
                         total_ground_force_n=np.zeros(n))


def test_lockup_flags_order_and_durations():
    n = 200
    t = np.arange(n) * 0.005
    locked = np.zeros((n, 4), bool)
    locked[60:100, 3] = True  # RR first, for 0.2 s
    locked[80:180, 0] = True  # then FL, 0.5 s
    ms = MetricSet()
    lockup_metrics(_window(t, 0.0, t[-1]), _wheels(n, locked), 0.005, ms)
    m = ms.values
    assert m["lockup_order"] == ["rr", "fl"]
    assert m["first_axle_locked"] == "rear"
    assert (m["locked_fl"], m["locked_fr"], m["locked_rl"], m["locked_rr"]) == (True, False, False, True)
    assert m["lockup_duration_s_fl"] == pytest.approx(0.5) and m["lockup_duration_s_rr"] == pytest.approx(0.2)
    assert m["all_wheels_locked"] is False and m["front_locked"] and m["rear_locked"]


def test_regenerated_energy_from_voltage_and_current():
    t = np.arange(0.0, 3.0, 0.005)
    n = t.size
    grid = Grid(t_s=t, dt_s=0.005, channels={"battery_voltage_v": np.full(n, 400.0),
                                              "battery_current_a": np.where((t > 1.0) & (t < 2.0), -25.0, 0.0)})
    ms = MetricSet()
    ms.put("energy_kinetic_j", 50e3)
    energy_metrics(_window(t, 0.5, 2.5), grid, _estimate(t, np.zeros(n), np.zeros(n)), None, VEH, False, ms)
    assert ms.values["energy_regen_j"] == pytest.approx(400 * 25 * 1.0, rel=0.01)
    assert ms.values["regen_share"] == pytest.approx(10e3 / 50e3, rel=0.01)
    assert "pressure" in ms.unavailable["energy_friction_j"]


def test_docs_define_every_metric():
    text = (Path(__file__).resolve().parents[1] / "docs" / "metrics.md").read_text()
    table = {line.split("|")[1] for line in text.splitlines() if line.startswith("| `")}
    missing = [m for m in METRIC_NAMES if not any(f"`{m}`" in cell for cell in table)]
    assert not missing, missing


def test_the_onset_is_relative_to_the_coast_down_and_the_peak():
    """A car coasting at 0.94 m/s^2 (drag at 120 km/h) with noise, braked 100 ms after the
    trigger: a fixed 1 m/s^2 onset meets the coast-down within milliseconds of the trigger
    (issue 9: 22 ms); the onset relative to the level before the actuation finds the brakes."""
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 6.0, DT)
    t_c, t_r, d = 1.0, 0.1, 12.0
    decel = np.where(t < t_c + t_r, 0.94, 0.94 + np.minimum((t - t_c - t_r) / 0.05, 1.0) * (d - 0.94))
    decel = decel + rng.normal(0.0, 0.04, t.size)
    v = 33.0 - np.concatenate(([0.0], np.cumsum(decel[1:] * DT)))
    stop = int(np.argmax(v <= 0.0))
    v[stop:], decel[stop:] = 0.0, 0.0
    ms = MetricSet()
    motion_metrics(_window(t, t_c, t[stop]), _estimate(t, v, -decel), VEH, ms)
    rt = ms.values["reaction_time_s"]
    assert rt == pytest.approx(t_r, abs=0.008)  # the rise to 0.1 of the peak takes 4.5 ms
    assert t[np.argmax(decel[int(t_c / DT):] > 1.0) + int(t_c / DT)] - t_c < 0.05  # the fixed threshold would not


def test_every_numeric_metric_carries_its_uncertainty():
    """Speed std 0.1 m/s, deceleration std 0.2 m/s^2, the trigger known to 5 ms: the stds are
    there, positive, and follow the closed forms of their sources."""
    v0, d, t_c, t_r = 20.0, 8.0, 1.0, 0.1
    t = np.arange(0.0, 5.0, DT)
    t_on = t_c + t_r
    v = np.clip(v0 - d * (t - t_on), 0.0, v0)
    a = np.where((t > t_on) & (v > 0), -d, 0.0)
    t_stop = t_on + v0 / d
    w = _window(t, t_c, t_stop)
    w.t_start_std_s, w.t_end_std_s = 0.005, 0.002
    ms = MetricSet()
    motion_metrics(w, _estimate(t, v, a, np.full(t.size, 0.1), np.full(t.size, 0.2)), VEH, ms)
    m = ms.values
    for name in ("initial_speed_kmh", "stopping_distance_m", "time_to_stop_s", "reaction_time_s", "mean_decel_mps2",
                 "peak_decel_mps2", "mfdd_mps2", "energy_kinetic_j", "mean_brake_power_w", "stopping_distance_eq22_m"):
        assert m[f"{name}_std"] > 0, name
        assert f"{name}_std" in METRIC_NAMES
    assert m["time_to_stop_s_std"] == pytest.approx(np.hypot(0.005, 0.002))
    # the distance: the integrated speed std (fully correlated) and v0 x the trigger's std
    assert m["stopping_distance_m_std"] == pytest.approx(np.hypot(0.1 * (t_stop - t_c), v0 * 0.005), rel=1e-3)
    assert m["initial_speed_kmh_std"] == pytest.approx(0.1 * 3.6, rel=1e-6)
    assert m["peak_decel_mps2_std"] == pytest.approx(0.2)
    assert m["mfdd_mps2_std"] == pytest.approx(d * 0.1 / (0.8 * v0), rel=1e-3)
