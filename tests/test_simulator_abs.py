"""The ABS against locked wheels and the ideal stop at peak friction (issue 11 targets), its speed
reference, and one ABS-cycle definition for ground truth and the analysis of a log."""

from __future__ import annotations

import numpy as np
import pytest

from brakelab.analysis.pipeline import analyse_log
from brakelab.api import simulate_to_log
from brakelab.io.log_reader import read_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics.abs_control import reference_speed_step
from brakelab.physics.abs_cycle import count_abs_cycles, moving_mean, wheel_locked
from brakelab.physics.closed_form import ideal_stop_distance, stopping_distance_constant_decel
from brakelab.simulation.engine import simulate
from brakelab.simulation.ideal import ideal_stop
from brakelab.simulation.scenario import Scenario

VEHICLE = load_vehicle("fenice")
VS_LOCKED = {"dry": 0.95, "wet": 0.92}
VS_IDEAL = 1.08


@pytest.mark.parametrize("surface,speed", [("dry", 40), ("dry", 70), ("dry", 100), ("wet", 40), ("wet", 80)])
def test_abs_beats_locked_wheels_and_stays_near_the_ideal(surface, speed):
    base = dict(manoeuvre="ebs", initial_speed_kmh=speed, surface=surface)
    locked = simulate(VEHICLE, Scenario(**base)).metrics["stopping_distance_m"]
    run = simulate(VEHICLE, Scenario(**base, abs=True))
    ideal = ideal_stop(VEHICLE, Scenario(**base)).distance_m
    dist = run.metrics["stopping_distance_m"]
    assert dist <= VS_LOCKED[surface] * locked
    assert dist <= VS_IDEAL * ideal
    assert dist > ideal  # nothing beats peak friction on every wheel
    # the slip is held near the target, on the flat top of the curve, while ABS is in charge
    handover = VEHICLE.control.abs_min_speed_kmh / 3.6
    moving = (run["v_mps"] > handover + 1.0) & (run["line_pressure_pa"][:, 0] > 1e5)
    slip = run["slip"][moving]
    target = VEHICLE.control.abs_slip_target
    assert np.median(slip) == pytest.approx(target, abs=0.015)
    assert np.mean((slip > 0.08) & (slip < 0.30)) > 0.8


def test_ideal_stop_reduces_to_eq_2_2_without_delay_lag_or_resistance():
    v0, d = 22.0, 15.0
    x = ideal_stop_distance(v0, 0.0, 1e-6, 1e3, d)
    assert x == pytest.approx(stopping_distance_constant_decel(v0, d), rel=1e-4)
    # a reaction delay adds v0 t; the lag towards a capacity of 2 d reaches d after tau ln 2,
    # losing tau (1 - ln 2) of full braking: about v0 tau (1 - ln 2) more (to order d tau^2)
    assert ideal_stop_distance(v0, 0.1, 1e-6, 1e3, d) == pytest.approx(x + 0.1 * v0, rel=1e-4)
    tau = 0.03
    lagged = ideal_stop_distance(v0, 0.0, tau, 2 * d, d)
    assert lagged - x == pytest.approx(v0 * tau * (1.0 - np.log(2.0)), abs=d * tau**2)


def test_speed_reference_follows_the_car_while_every_wheel_slips():
    # the car brakes at 15 m/s^2 from 25 m/s on a 2 % downhill, the wheels slip 12 %: the
    # reference integrates the accelerometer (grade offset learnt before braking, pitch known)
    g, grade, pitch_gain, dt = 9.81, np.arctan(-0.02), np.radians(0.8), 0.001
    v, vref, off, front_prev = 25.0, 25.0, 0.0, 25.0
    for _ in range(500):  # cruising: wheels at the car's speed, the reading is the grade
        vref, off = reference_speed_step(vref, off, v, v, front_prev, g * np.sin(grade), pitch_gain, False, 20.0, dt)
        front_prev = v
    errors = []
    while v > 3.0:
        a = -15.0
        pitch = pitch_gain * (-a) / g
        reading = (a + g * np.sin(grade)) * np.cos(pitch) - g * np.cos(grade) * np.sin(pitch)
        v += a * dt
        wheels = 0.88 * v
        vref, off = reference_speed_step(vref, off, wheels, wheels, front_prev, reading, pitch_gain, True, 20.0, dt)
        errors.append(vref - v)
    assert np.max(np.abs(errors)) < 0.1  # m/s over a 1.5 s stop; the wheels alone would be 12 % low


def test_locked_means_near_standstill_while_the_car_moves():
    v = np.array([20.0, 20.0, 20.0, 3.0, 3.0, 0.9])
    w = np.array([0.0, 0.2, 3 * 0.203, 0.2, 0.4, 0.0])  # omega r [m/s]
    assert wheel_locked(v, w).tolist() == [True, True, False, True, False, False]


def test_a_locked_wheel_holds_by_stiction():
    run = simulate(VEHICLE, Scenario(manoeuvre="ebs", initial_speed_kmh=80, surface="dry"))
    v = run["v_mps"]
    for i in range(4):
        locked = wheel_locked(v, run["omega_radps"][:, i] * 0.203)
        assert locked.sum() * run.record_dt_s > 0.3
        # once locked a wheel stands still (it crept at about 1 rad/s with the regularised sign)
        k = int(np.argmax(locked)) + 20
        assert np.all(run["omega_radps"][k:, i][v[k:] > 1.0] == 0.0)


def test_cycle_count_is_blind_to_noise_and_sampling():
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 2.0, 0.001)
    p = np.clip(t * 400e5, 0, 60e5)
    for t0 in (0.5, 0.9, 1.3):
        p = np.where((t > t0) & (t < t0 + 0.1), 30e5, p)
    assert count_abs_cycles(t, p) == 3
    ts = t[::5] + 0.002
    noisy = np.interp(ts, t, p) + rng.normal(0.0, 0.3e5, ts.size)
    assert count_abs_cycles(ts, noisy) == 3
    assert count_abs_cycles(ts, np.clip(ts * 400e5, 0, 60e5) + rng.normal(0, 0.3e5, ts.size)) == 0
    # the moving mean of a linear signal is itself away from the ends
    assert np.allclose(moving_mean(t, 3.0 * t, 0.02)[20:-20], 3.0 * t[20:-20])


def test_moving_mean_is_the_mean_of_the_linear_interpolant():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.001, 0.008, 200))
    y = rng.normal(size=200)
    got = moving_mean(t, y, 0.02)
    for i in (0, 3, 100, 199):
        lo, hi = max(t[i] - 0.01, t[0]), min(t[i] + 0.01, t[-1])
        xs = np.linspace(lo, hi, 20001)
        assert got[i] == pytest.approx(np.trapezoid(np.interp(xs, t, y), xs) / (hi - lo), abs=1e-6)


def _patches(first: str, every_m: float) -> list[dict]:
    other = {"dry": "wet", "wet": "dry"}[first]
    return [{"from_x_m": every_m * k, "surface": (other, first)[(k + 1) % 2]} for k in range(1, 16)]


@pytest.mark.parametrize("surface,speed,every_m", [("dry", 80, 4.0), ("wet", 60, 6.0), ("dry", 100, 5.0)])
def test_truth_and_analysis_count_the_same_abs_cycles(tmp_path, surface, speed, every_m):
    sc = dict(manoeuvre="ebs", initial_speed_kmh=speed, abs=True, surface=surface,
              surface_changes=_patches(surface, every_m))
    result, path = simulate_to_log("fenice", sc, seed=1, out=tmp_path / "run.mcap")
    event = analyse_log(read_log(path)).events[0]
    truth = (result.metrics["abs_cycles_front"], result.metrics["abs_cycles_rear"])
    assert sum(truth) >= 2  # patches of wet and dry make the modulator dump and reapply
    assert (event.metrics["abs_cycles_front"], event.metrics["abs_cycles_rear"]) == truth
