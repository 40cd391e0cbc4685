"""Speed and acceleration filter on constructed signals with a closed-form truth.

The car cruises, brakes at a constant deceleration to a stop with all wheels locked (they read
zero while it slides) and stands still; the IMU reads a + offset - g pitch with the pitch of a
static pitch gradient, and noise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakelab.analysis.estimation import (Grid, SpeedSettings, split_scale, align_latency, estimate_speed, resample,
                                          standstill_mask)
from brakelab.io.log_data import Signal
from brakelab.io.vehicle_file import load_vehicle
from brakelab.units import G_MPS2

VEH = load_vehicle("fenice")
R = VEH.wheels.rolling_radius_front_m
K = np.deg2rad(VEH.chassis.pitch_gradient_deg_per_g)  # [rad/g]
V0, D, T_BRAKE, OFFSET = 20.0, 10.0, 2.0, 0.3
T_STOP = T_BRAKE + V0 / D


def truth(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.clip(V0 - D * (t - T_BRAKE), 0.0, V0)
    a = np.where((t >= T_BRAKE) & (t < T_STOP), -D, 0.0)
    return v, a


def signals(seed: int = 1, gyro: bool = True, gnss: bool = False, lock: bool = True) -> dict[str, Signal]:
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, T_STOP + 1.0, 0.005)
    v, a = truth(t)
    pitch = np.zeros_like(t)  # first-order response (50 ms) to the static pitch K D / g
    target = K * (-a) / G_MPS2
    for k in range(1, t.size):
        pitch[k] = pitch[k - 1] + (target[k] - pitch[k - 1]) * (1.0 - np.exp(-(t[k] - t[k - 1]) / 0.05))
    out = {"accel_x_mps2": Signal(t, a + OFFSET - G_MPS2 * np.sin(pitch) + rng.normal(0, 0.05, t.size))}
    if gyro:
        out["pitch_rate_radps"] = Signal(t, np.gradient(pitch, t) + rng.normal(0, 0.002, t.size))
    braking = (t >= T_BRAKE) & (t < T_STOP + 0.5)
    wheel_v = np.where(braking & (t > T_BRAKE + 0.05), 0.0, v) if lock else v * np.where(braking, 0.9, 1.0)
    for w in ("fl", "fr", "rl", "rr"):
        out[f"wheel_speed_{w}_radps"] = Signal(t, wheel_v / R + rng.normal(0, 0.05, t.size))
    out["brake_pressure_front_pa"] = Signal(t, np.where(braking, 80e5, 0.0))
    out["brake_pressure_rear_pa"] = Signal(t, np.where(braking, 20e5, 0.0))
    if gnss:
        tg = np.arange(0.0, T_STOP + 1.0, 0.1)
        out["gnss_speed_mps"] = Signal(tg, truth(tg)[0] + rng.normal(0, 0.05, tg.size))
    return out


def run(sig: dict[str, Signal]):
    grid = resample(sig, 0.0, T_STOP + 1.0, 200.0)
    est = estimate_speed(grid, VEH, slice(0, int(T_BRAKE * 200)))
    v, a = truth(grid.t_s)
    inside = (grid.t_s >= T_BRAKE) & (grid.t_s <= T_STOP)
    return est, v, a, inside


@pytest.mark.parametrize("gyro", [True, False])
def test_dead_reckons_through_a_locked_slide(gyro):
    est, v, a, inside = run(signals(gyro=gyro))
    rmse = np.sqrt(np.mean((est.v_mps - v)[inside] ** 2))
    assert rmse < 0.05, rmse
    # the locked wheels were never believed while the car slid
    assert not est.wheel_used[inside & (est.t_s > T_BRAKE + 0.1)].any()
    moving = inside & (est.t_s > T_BRAKE + 0.05) & (est.t_s < T_STOP - 0.05)
    assert np.sqrt(np.mean((est.a_mps2 - a)[moving] ** 2)) < 0.08  # the IMU noise is 0.05
    # the offset is calibrated on the cruise and at standstill
    assert est.bias_mps2[inside].mean() == pytest.approx(OFFSET, abs=0.02)


def test_believing_the_locked_wheels_would_fail():
    """The same data with the free-rolling test off (pressure missing, gate wide): the filter
    follows the locked wheels and the error is large, so the test above can fail."""
    sig = signals()
    del sig["brake_pressure_front_pa"], sig["brake_pressure_rear_pa"]
    grid = resample(sig, 0.0, T_STOP + 1.0, 200.0)
    est = estimate_speed(grid, VEH, slice(0, 400), SpeedSettings(gate_sigma=1e6, wheel_accel_margin_mps2=1e6))
    v, _ = truth(grid.t_s)
    inside = (grid.t_s >= T_BRAKE) & (grid.t_s <= T_STOP)
    assert np.sqrt(np.mean((est.v_mps - v)[inside] ** 2)) > 1.0


def test_gate_and_inflation_refuse_locked_wheels_without_pressure_channels():
    sig = signals()
    del sig["brake_pressure_front_pa"], sig["brake_pressure_rear_pa"]
    est, v, _, inside = run(sig)
    assert np.sqrt(np.mean((est.v_mps - v)[inside] ** 2)) < 0.1


def test_gnss_speed_is_fused():
    est, v, _, inside = run(signals(gnss=True, seed=2))
    assert np.sqrt(np.mean((est.v_mps - v)[inside] ** 2)) < 0.05


def test_slipping_wheels_under_pressure_are_not_used():
    est, v, _, inside = run(signals(lock=False))  # wheels read 10 % low while braked
    assert np.sqrt(np.mean((est.v_mps - v)[inside] ** 2)) < 0.05


def test_standstill_is_found_after_the_stop_only():
    sig = signals()
    grid = resample(sig, 0.0, T_STOP + 1.0, 200.0)
    still = standstill_mask(grid, grid.get("accel_x_mps2") - OFFSET, 0.0, VEH, SpeedSettings())
    first = grid.t_s[np.argmax(still)]
    settle = SpeedSettings().still_settle_s
    assert T_STOP + settle <= first <= T_STOP + settle + 0.05
    assert not still[grid.t_s < T_STOP].any()


def test_latency_alignment_and_dropouts():
    t = np.arange(0.0, 1.0, 0.005)
    sig = {"wheel_speed_fl_radps": Signal(t, t.copy()), "accel_x_mps2": Signal(t, t.copy())}
    aligned = align_latency(sig, VEH)
    assert aligned["wheel_speed_fl_radps"].t_s[0] == pytest.approx(-VEH.sensors.wheel_speed.latency_s)
    assert aligned["accel_x_mps2"].t_s[0] == pytest.approx(-VEH.sensors.imu_accel.latency_s)
    keep = (t < 0.4) | (t > 0.6)  # a 0.2 s dropout is not bridged
    g = resample({"wheel_speed_fl_radps": Signal(t[keep], t[keep])}, 0.0, 0.99, 200.0)
    y = g.get("wheel_speed_fl_radps")
    assert np.isnan(y[(g.t_s > 0.43) & (g.t_s < 0.57)]).all()
    assert np.allclose(y[g.t_s < 0.39], g.t_s[g.t_s < 0.39])
    assert isinstance(g, Grid) and len(g) == 199


def test_small_inverse_matches_numpy():
    from brakelab.analysis.estimation import _small_inverse

    rng = np.random.default_rng(3)
    for dim in (1, 2, 3):
        a = rng.normal(size=(dim, dim))
        s = a @ a.T + np.eye(dim)  # an innovation covariance: symmetric positive definite
        np.testing.assert_allclose(_small_inverse(s), np.linalg.inv(s), rtol=1e-12, atol=1e-14)


def _smoother_case(n: int, seed: int):
    """A filter run's inputs to filterpy's smoother: states, covariances (a list of 4 x 4 SPD
    arrays) and the steps' F (identity plus the coupling entries) and Q."""
    rng = np.random.default_rng(seed)
    xs = rng.normal(size=(n, 4))
    P = []
    for _ in range(n):
        a = rng.normal(size=(4, 4))
        P.append(a @ a.T + 0.1 * np.eye(4))
    Fs = np.repeat(np.eye(4)[None], n, axis=0)
    Fs[:, 0, 1] = rng.uniform(0.004, 0.006, n)
    Fs[:, 0, 3] = rng.normal(scale=0.05, size=n)
    Qs = np.repeat(np.diag([1e-4, 2.0, 1e-6, 1e-14])[None], n, axis=0)
    return xs, P, Fs, Qs


def test_smoother_inverse_gives_the_smoothers_own_result(monkeypatch):
    """The smoother with the inverses made at once gives, byte for byte, what it gives with
    kalman.inv called at each step (numpy.linalg.inv's bits), and every step takes a made one."""
    import brakelab.analysis.estimation as estimation
    from brakelab.analysis.kalman import KalmanFilter, inv

    kf = KalmanFilter(dim_x=4, dim_z=1)
    for n, seed in ((2, 1), (5, 2), (300, 3)):
        xs, P, Fs, Qs = _smoother_case(n, seed)
        ref = kf.rts_smoother(xs, [p.copy() for p in P], Fs=list(Fs), Qs=list(Qs), inv=inv)
        P_in = [p.copy() for p in P]
        hook = estimation._smoother_inverse(Fs, P_in, Qs)
        asked = []
        monkeypatch.setattr(estimation, "inv", lambda a: asked.append(a) or inv(a))  # a step not made at once
        got = kf.rts_smoother(xs, P_in, Fs=list(Fs), Qs=list(Qs), inv=hook)
        monkeypatch.undo()
        assert asked == []
        for r, g in zip(ref, got):
            assert np.asarray(r).tobytes() == np.asarray(g).tobytes()


def test_smoother_inverse_inverts_what_it_did_not_expect():
    """A matrix other than the one expected (or a call beyond the expected ones) is inverted as
    it is; a singular stack leaves every inversion to kalman.inv (which raises at it)."""
    from brakelab.analysis.estimation import _smoother_inverse
    from brakelab.analysis.kalman import inv

    xs, P, Fs, Qs = _smoother_case(4, 5)
    hook = _smoother_inverse(Fs, P, Qs)
    other = P[0] + np.eye(4)
    assert hook(other).tobytes() == np.linalg.inv(other).tobytes()
    for _ in range(5):  # past the expected calls
        assert hook(other).tobytes() == np.linalg.inv(other).tobytes()
    singular = [np.zeros((4, 4)) for _ in P]
    assert _smoother_inverse(np.zeros_like(Fs), singular, np.zeros_like(Qs)) is inv


def test_grid_phase_follows_the_samples():
    from brakelab.analysis.pipeline import grid_phase, phased_start

    t = np.arange(400) / 200.0 - 0.004  # 200 Hz samples moved back by a 4 ms latency
    sig = Signal(t, np.zeros_like(t))
    assert grid_phase({"wheel_speed_fl_radps": sig}, ("wheel_speed_fl_radps",), 0.3, 200.0) == pytest.approx(0.001)
    jitter = np.random.default_rng(1).normal(0.0, 2e-4, t.size)  # +/- 0.2 ms around a multiple: not half a step
    sig = Signal(np.arange(400) / 200.0 + jitter, np.zeros_like(t))
    assert min(grid_phase({"x": sig}, ("x",), 0.3, 200.0), 0.005 - grid_phase({"x": sig}, ("x",), 0.3, 200.0)) < 2e-4
    assert grid_phase({}, ("x",), 0.3, 200.0) == 0.0
    assert phased_start(0.3004, 0.001, 200.0) == pytest.approx(0.301)
    assert phased_start(0.301, 0.001, 200.0) == pytest.approx(0.301)


def test_a_wheel_logged_at_100_hz_stops_dead_on_the_grid():
    """Monotone cubic between samples: a wheel that stops between two samples comes out neither
    turning backwards nor speeding up (a plain cubic spline does both), and stays stopped."""
    from scipy.interpolate import CubicSpline

    ts = np.arange(0.0, 0.2, 0.01)
    omega = np.where(ts < 0.1, 60.0 - 400.0 * ts, 0.0)  # decelerating, stopped from 0.1 s on
    grid = resample({"wheel_speed_fl_radps": Signal(ts, omega)}, 0.002, 0.21, 200.0)
    y = grid.get("wheel_speed_fl_radps")
    assert np.all(np.diff(y) <= 1e-12) and np.all(y >= 0.0)  # monotone, never backwards
    np.testing.assert_allclose(y[grid.t_s >= 0.1], 0.0, atol=1e-12)  # stopped, also past the last sample
    plain = CubicSpline(ts, omega)(grid.t_s[grid.t_s <= ts[-1]])
    assert plain.min() < -0.1 and np.any(np.diff(plain) > 0.1)  # what the monotone cubic avoids


def test_wheel_reference_prefers_the_undriven_axle_when_its_pressure_is_logged():
    """Cruise: the driven rears read high by their driving slip; the free fronts give the speed.
    Without a front pressure channel "free" is a guess: the fastest wheel (a braked one reads low)."""
    from brakelab.analysis.estimation import wheel_reference_speed

    n = 50
    r = VEH.wheels.rolling_radius_front_m
    chans = {f"wheel_speed_{w}_radps": np.full(n, v / r) for w, v in (("fl", 20.0), ("fr", 20.02), ("rl", 20.1), ("rr", 20.1))}
    grid = Grid(t_s=np.arange(n) * 0.005, dt_s=0.005, channels=dict(chans))
    np.testing.assert_allclose(wheel_reference_speed(grid, VEH, SpeedSettings()), 20.1, rtol=1e-9)  # no pressures: fastest
    grid.channels.update(brake_pressure_front_pa=np.zeros(n), brake_pressure_rear_pa=np.zeros(n),
                         motor_torque_rl_nm=np.full(n, 1.0), motor_torque_rr_nm=np.full(n, 1.0))
    np.testing.assert_allclose(wheel_reference_speed(grid, VEH, SpeedSettings()), 20.01, rtol=1e-9)  # front mean
    grid.channels["brake_pressure_front_pa"] = np.full(n, 20e5)  # fronts braked: the free rear, fastest
    grid.channels["brake_pressure_rear_pa"] = np.zeros(n)
    np.testing.assert_allclose(wheel_reference_speed(grid, VEH, SpeedSettings()), 20.1, rtol=1e-9)


@pytest.mark.parametrize("scale", [0.97, 0.985, 1.015, 1.03])
def test_an_imu_scale_error_is_calibrated_against_the_wheels_and_the_standstill(scale):
    """The IMU reads (1 + s) a: without a scale state the speed creeps at the end of the stop
    (by s v0, 0.3-0.6 m/s here) until the zero-velocity update. With it the speed stays on the
    truth, within the part of the mismatch the filter has to leave to the rolling radius, and the
    split of the two errors is reported with its std."""
    sig = signals(seed=3)
    a = sig["accel_x_mps2"]
    sig["accel_x_mps2"] = Signal(a.t_s, (a.values - OFFSET) * scale + OFFSET)
    est, v, _, inside = run(sig)
    err = (est.v_mps - v)[inside]
    # the radius takes its prior's share of the mismatch: rho = -var_rho / (var_s + var_rho) lam
    st = SpeedSettings()
    share = st.radius_scale_std**2 / (st.imu_scale_std**2 + st.radius_scale_std**2)
    assert est.radius_scale == pytest.approx(-share * (scale - 1.0), abs=0.002)
    assert est.imu_scale == pytest.approx((1.0 - share) * (scale - 1.0), abs=0.002)
    moving = inside & (v > 2.0)
    rel = est.v_mps[moving] / v[moving] - 1.0
    assert np.std(rel) < 0.005  # the speed follows the truth in shape ...
    assert abs(np.mean(rel)) < share * abs(scale - 1.0) + 0.004  # ... and in scale, within the radius' share
    assert np.sqrt(np.mean(err**2)) < 0.3
    # the truth within 3 sigma at the entry, where the radius' share of the std sits
    k0 = int(np.searchsorted(est.t_s, T_BRAKE))
    assert abs(est.v_mps[k0] - V0) < 3.0 * est.v_std_mps[k0]
    # the end of the stop: the speed falls to 0.01 m/s at the true standstill (within a sample)
    k = np.flatnonzero((est.t_s > T_BRAKE) & (est.v_mps <= 0.01))[0]
    assert abs(est.t_s[k] - T_STOP) <= 0.0051


def test_without_the_scale_state_the_speed_would_creep():
    """The same 3 % error (the IMU reading low) with the scale state pinned (prior std ~0): the
    speed creeps above 0.01 m/s for 0.06 s after the true standstill (0.2 s without the steps'
    variance, which lets part of the mismatch go at the standstill's step), so the test above
    (within a sample of the standstill) can fail."""
    sig = signals(seed=3)
    a = sig["accel_x_mps2"]
    sig["accel_x_mps2"] = Signal(a.t_s, (a.values - OFFSET) * 0.97 + OFFSET)
    grid = resample(sig, 0.0, T_STOP + 1.0, 200.0)
    est = estimate_speed(grid, VEH, slice(0, int(T_BRAKE * 200)), SpeedSettings(imu_scale_std=1e-6, radius_scale_std=1e-6))
    k = np.flatnonzero((est.t_s > T_BRAKE) & (est.v_mps <= 0.01))[0]
    assert est.t_s[k] - T_STOP > 0.04


def test_the_vertical_axis_tells_the_imu_scale_from_the_radius():
    """An IMU whose axes share a 3 % gain error, and wheels on a 2 % smaller tyre than the
    vehicle file's: the ratio alone would split the 1 % mismatch by the priors; the vertical
    axis reading 1.03 g at cruise says which is which."""
    sig = signals(seed=4)
    a = sig["accel_x_mps2"]
    sig["accel_x_mps2"] = Signal(a.t_s, (a.values - OFFSET) * 1.03 + OFFSET)
    for w in ("fl", "fr", "rl", "rr"):
        s = sig[f"wheel_speed_{w}_radps"]
        sig[f"wheel_speed_{w}_radps"] = Signal(s.t_s, s.values / 0.98)
    plain, v, _, inside = run(sig)
    rng = np.random.default_rng(9)
    sig["accel_z_mps2"] = Signal(a.t_s, 1.03 * G_MPS2 + VEH.sensors.imu_accel.bias + rng.normal(0, 0.05, a.t_s.size))
    with_z, _, _, _ = run(sig)
    err_plain = abs(np.mean((plain.v_mps - v)[inside] / np.maximum(v[inside], 1.0)))
    err_z = abs(np.mean((with_z.v_mps - v)[inside] / np.maximum(v[inside], 1.0)))
    assert err_plain > 0.015  # the priors' split: most of the 2 % left
    assert err_z < 0.5 * err_plain
    rho_true = 1 / 0.98 - 1
    assert abs(with_z.imu_scale - 0.03) < abs(plain.imu_scale - 0.03) - 0.008
    assert abs(with_z.radius_scale - rho_true) < abs(plain.radius_scale - rho_true) - 0.008
    assert abs(with_z.imu_scale - 0.03) < 3 * with_z.imu_scale_std


def test_the_split_of_a_matrix_corner_leaves_less_than_1_percent_in_the_radius():
    """The bench's corner IMU +3 %, radius -2 % (issue 9: its 60 km/h stop read the ratio at
    0.835 % +- 0.099 % and the vertical axis at +3.136 %): priors that hold the matrix' ranges
    (3 % and 2 %, taken as uniform) leave 0.8 % of the radius unexplained; the narrower 1.25 %
    and 1 % left 1.1 %, which put the stopping distance 3.8 % high."""
    rho_true = 1 / 0.98 - 1
    s, _, rho, var_rho = split_scale(0.00835, 0.00099**2, 0.03136, SpeedSettings())
    assert abs(rho - rho_true) < 0.010
    assert abs(rho - rho_true) < 2.0 * math.sqrt(var_rho)
    assert 0.015 < s < 0.03
    _, _, rho_narrow, _ = split_scale(0.00835, 0.00099**2, 0.03136,
                                      SpeedSettings(imu_scale_std=0.0125, radius_scale_std=0.01))
    assert abs(rho_narrow - rho_true) > 0.010


def test_a_ratio_the_imu_model_explains_moves_no_scale():
    """brakelab's own 80 km/h dry stop (seed 100) read a ratio of 0.088 % +- 0.053 % with the
    vertical axis at -0.07 %: the IMU model's own mismatch, not a scale error. The nominal
    hypothesis takes most of the weight and the radius stays near 0 (the plain split gave it
    -0.095 %: the whole speed 0.1 % high). A 1.5 % IMU scale error (its vertical axis reading
    the same), a 2 % radius error and the bench's corner (IMU +3 %, radius -2 %: ratio 0.81 %
    +- 0.17 %, vertical +3.4 %) leave the nominal hypothesis no weight to speak of: the plain split."""
    from brakelab.analysis.estimation import scale_hypotheses, split_scale

    st, plain = SpeedSettings(), SpeedSettings(scale_nominal_weight=0.0)
    w, x, _ = scale_hypotheses(0.00088, 0.00053**2, -0.0007, st)
    s, _, rho, rho_var = split_scale(0.00088, 0.00053**2, -0.0007, st)
    _, _, rho_plain, rho_var_plain = split_scale(0.00088, 0.00053**2, -0.0007, plain)
    assert w < 0.15
    assert rho_plain == pytest.approx(x[1]) and rho_plain < -0.0009
    assert abs(rho) < 0.15 * abs(rho_plain) and abs(s) < 0.0002
    # the std does not shrink: the ratio cannot tell a nominal calibration from two errors that cancel
    assert rho_var_plain <= rho_var < 1.05 * rho_var_plain
    for lam, lam_std, s_v in ((0.0152, 0.0005, 0.0154), (-0.022, 0.0005, -0.0001), (0.0081, 0.00167, 0.0343)):
        w, _, _ = scale_hypotheses(lam, lam_std**2, s_v, st)
        assert w > 0.999
        np.testing.assert_allclose(split_scale(lam, lam_std**2, s_v, st), split_scale(lam, lam_std**2, s_v, plain),
                                   rtol=5e-3, atol=1e-9)


def test_a_noisy_imu_still_finds_the_standstill():
    """IMU noise of 0.3 m/s^2: read sample by sample the quiet test (0.4 m/s^2) would break the
    standstill into pieces; on its moving mean, against its own noise, it holds."""
    sig = signals(seed=5)
    a = sig["accel_x_mps2"]
    rng = np.random.default_rng(5)
    sig["accel_x_mps2"] = Signal(a.t_s, a.values + rng.normal(0, 0.3, a.t_s.size))
    grid = resample(sig, 0.0, T_STOP + 1.0, 200.0)
    f = grid.get("accel_x_mps2") - OFFSET
    sample_by_sample = standstill_mask(grid, f, 0.0, VEH, SpeedSettings(still_smoothing_s=0.0, still_noise_sigmas=0.0))
    smoothed = standstill_mask(grid, f, 0.0, VEH, SpeedSettings(), imu_noise_mps2=0.3, settle=False)
    after = grid.t_s > T_STOP + 0.05
    assert sample_by_sample[after].mean() < 0.5
    assert smoothed[after].mean() > 0.9
    assert not smoothed[grid.t_s < T_STOP - 0.02].any()


def test_resample_shares_time_bases_only_between_equal_sample_times():
    """resample finds the nearest-sample distances once per set of equal sample times: each
    channel comes out as it does interpolated alone, also for sample times of the same length
    and ends but other points, and for a channel whose NaN samples are dropped."""
    from brakelab.analysis.estimation import _interpolate

    rng = np.random.default_rng(11)
    t = np.arange(0.0, 2.0, 0.005) + 0.0013
    other = t.copy()
    other[100:140] += 0.002  # same length, same ends, other times inside
    gappy = np.concatenate((t[:200], t[260:]))  # a 0.3 s dropout: grid points far from a sample
    with_nan = rng.normal(size=t.size)
    with_nan[50:55] = np.nan
    signals = {
        "wheel_speed_fl_radps": Signal(t, 50 + rng.normal(size=t.size)),
        "wheel_speed_fr_radps": Signal(t.copy(), 50 + rng.normal(size=t.size)),
        "accel_x_mps2": Signal(other, rng.normal(size=t.size)),
        "accel_z_mps2": Signal(t.copy(), rng.normal(size=t.size)),
        "pitch_rate_radps": Signal(t.copy(), with_nan),
        "brake_pressure_front_pa": Signal(gappy, rng.normal(size=gappy.size)),
        "brake_pressure_rear_pa": Signal(t.copy(), rng.normal(size=t.size)),
    }
    for t0 in (0.3, 0.3013):  # off the samples, and on them
        grid = resample(signals, t0, 1.8, 200.0)
        assert set(grid.channels) == set(signals)
        for name, sig in signals.items():
            ok = np.isfinite(sig.values)
            lo, hi = np.searchsorted(sig.t_s, t0 - 1.0), np.searchsorted(sig.t_s, 1.8 + 1.0)
            ts, ys = sig.t_s[lo:hi][ok[lo:hi]], sig.values[lo:hi][ok[lo:hi]]
            alone = _interpolate(name, ts, ys, grid.t_s, grid.dt_s)
            assert grid.channels[name].tobytes() == alone.tobytes(), name
        assert np.isnan(grid.channels["brake_pressure_front_pa"]).any()  # the dropout's mask was applied ...
        assert not np.isnan(grid.channels["brake_pressure_rear_pa"]).any()  # ... to its own channel only


def test_an_imu_dropout_is_bridged_not_made_up():
    """A cubic across a dropout made up the reading inside it (through a deceleration that ends
    in the gap); the grid leaves it NaN, and the filter bridges it with the line across the gap,
    whose variance carries where in the gap a step may fall: (m dt J)^2 / 12 for the integral."""
    from brakelab.analysis.estimation import _bridge_gaps

    t = np.arange(0.0, 1.0, 0.005)
    f = np.where(t < 0.52, -9.0, 0.0)  # the standstill's step, inside the gap below
    keep = (t < 0.5) | (t >= 0.56)
    g = resample({"accel_x_mps2": Signal(t[keep], f[keep]), "wheel_speed_fl_radps": Signal(t[keep], f[keep])},
                 0.0, 0.995, 200.0)
    ax, wheel = g.get("accel_x_mps2"), g.get("wheel_speed_fl_radps")
    inside = (g.t_s > 0.497) & (g.t_s < 0.557)
    assert np.isnan(ax[inside]).all() and np.isfinite(ax[~inside]).all()
    assert np.isfinite(wheel[inside]).sum() == 4  # (the wheels' PCHIP bridges 2.5 periods as before)
    z, r = _bridge_gaps(ax, 0.05**2)
    m = int(inside.sum())
    assert np.allclose(z[inside], np.linspace(-9.0, 0.0, m + 2)[1:-1])
    assert np.allclose(r[inside], 0.05**2 + 81.0 * m / 12.0)
    assert np.allclose(r[~inside], 0.05**2)
    # the integral's variance over the gap: m independent points of that variance, dt^2 m r
    assert 0.005**2 * m * (r[inside][0] - 0.05**2) == pytest.approx((m * 0.005 * 9.0) ** 2 / 12.0)


def test_a_dropout_mid_stop_puts_no_bump_into_the_deceleration():
    """A 50 ms IMU dropout in the middle of a stop read with a 3 % scale error: bridged by the
    line across it, the deceleration stays flat through the gap (main, with a cubic across the
    gap's edges and the acceleration a free random walk of 400 m/s^3 inside it: a bump of
    0.80 m/s^2, where the smoother put part of the wheels' mismatch; the bench's 40 km/h corner:
    -9.9 m/s^2 for a true -7.35)."""
    sig = signals(seed=5)
    a = sig["accel_x_mps2"]
    keep = (a.t_s < 2.8) | (a.t_s >= 2.85)
    sig["accel_x_mps2"] = Signal(a.t_s[keep], a.values[keep] * 0.97)
    sig["pitch_rate_radps"] = Signal(sig["pitch_rate_radps"].t_s[keep], sig["pitch_rate_radps"].values[keep])
    est, v, _, inside = run(sig)
    near = (est.t_s > 2.78) & (est.t_s < 2.87)
    assert np.max(np.abs(est.a_mps2[near] + D)) < 0.4
    assert np.max(np.abs(est.v_mps - v)[inside]) < 0.3  # (the scale split's, as without the gap)


def test_the_couplings_moving_mean_is_nan_only_in_the_windows_that_hold_a_nan():
    from brakelab.analysis.estimation import _smoothed

    x = np.arange(20, dtype=float)
    plain = _smoothed(x, 5)
    x[0] = np.nan  # an IMU that starts after the grid: its first point NaN
    got = _smoothed(x, 5)
    assert np.isnan(got[:3]).all()  # the windows over index 0 (and the padded lead)
    np.testing.assert_array_equal(got[3:], plain[3:])  # every other window as without the NaN
