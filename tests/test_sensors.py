"""Sensor models: sampling grid, latency, bias, noise, quantisation, independence of streams.

Most tests use :func:`analytic_stop`, a SimResult built from a closed-form constant-deceleration
stop (v = v0 - a (t - t0), x = v0 t - a (t - t0)^2 / 2), so the truth is known exactly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from brakelab.io.log_schema import SENSOR_TOPICS, TRUTH_TOPICS
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.result import ENERGY_ACCOUNTS, SimResult
from brakelab.simulation.scenario import Scenario
from brakelab.simulation.sensors import noise_stream, quantise, sample_sensors, sample_times, sample_truth
from brakelab.units import G_MPS2, KELVIN_OFFSET, PA_PER_BAR, RADPS_PER_RPM

RECORD_DT_S = 0.001


def analytic_stop(
    vehicle=None, scenario: Scenario | None = None, decel_mps2: float = 8.0, duration_s: float | None = None,
    seed: int = 0,
) -> SimResult:
    """A SimResult of a constant-deceleration stop from the scenario's speed (decel 0: cruise).

    Braking starts at ``scenario.trigger_time_s``; the record lasts to ``hold_time_s`` after
    standstill unless ``duration_s`` is given. Every channel of result.py is filled.
    """
    vehicle = vehicle or load_vehicle("fenice")
    scenario = scenario or Scenario()
    v0 = scenario.initial_speed_kmh / 3.6
    t0 = scenario.trigger_time_s
    t_stop = t0 + (v0 / decel_mps2 if decel_mps2 > 0 else math.inf)
    if duration_s is None:
        duration_s = t_stop + scenario.hold_time_s
    n = int(round(duration_s / RECORD_DT_S)) + 1
    t = np.arange(n) * RECORD_DT_S
    tb = np.clip(t - t0, 0.0, t_stop - t0)  # braking time so far
    v = v0 - decel_mps2 * tb
    x = v0 * np.minimum(t, t0) + v0 * tb - 0.5 * decel_mps2 * tb**2
    braking = (t >= t0) & (t < t_stop)
    a = np.where(braking, -decel_mps2, 0.0)
    m = vehicle.chassis.mass_kg
    r = np.array([vehicle.wheels.rolling_radius_front_m] * 2 + [vehicle.wheels.rolling_radius_rear_m] * 2)
    omega = v[:, None] / r[None, :]
    fz = np.full((n, 4), m * G_MPS2 / 4)
    fx = np.outer(-a * m, np.full(4, 0.25))
    torque = fx * r[None, :]
    pressure = np.outer(np.where(braking, 60e5, 0.0), [1.0, 0.8])
    motor_speed = omega[:, 2:] * vehicle.motor.reduction_ratio
    ch = {
        "x_m": x,
        "v_mps": v,
        "a_mps2": a,
        "pitch_rad": np.where(braking, 0.01, 0.0),
        "pitch_rate_radps": np.zeros(n),
        "imu_ax_mps2": a,
        "imu_az_mps2": np.full(n, G_MPS2),
        "omega_radps": omega,
        "slip": np.zeros((n, 4)),
        "fz_n": fz,
        "fx_n": fx,
        "mu_peak": np.full((n, 4), 1.5),
        "brake_torque_nm": torque,
        "brake_capacity_nm": torque * 1.2,
        "disc_temp_k": np.full((n, 4), 298.15) + np.cumsum(np.abs(torque) * omega, axis=0) * RECORD_DT_S / 2000.0,
        "line_pressure_pa": pressure,
        "motor_torque_nm": np.zeros((n, 2)),
        "motor_speed_radps": motor_speed,
        "regen_torque_wheel_nm": np.zeros((n, 2)),
        "battery_current_a": np.full(n, 2.0),
        "battery_voltage_v": np.full(n, 550.0),
        "soc": np.full(n, 0.9),
        "demand_decel_mps2": np.where(braking, decel_mps2, 0.0),
        "pedal_travel": np.zeros(n),
        "friction_torque_request_nm": torque.sum(axis=1),
        "regen_torque_request_nm": np.zeros(n),
        "ebs_triggered": (t >= t0).astype(float),
        "abs_active": np.zeros((n, 2)),
        "mu_surface_peak": np.full(n, 1.5),
    }
    ch.update({name: np.zeros(n) for name in ENERGY_ACCOUNTS})
    ch["e_kinetic_j"] = 0.5 * m * v**2
    ch["e_friction_j"] = ch["e_kinetic_j"][0] - ch["e_kinetic_j"]
    return SimResult(
        vehicle=vehicle, scenario=scenario, seed=seed, dt_s=RECORD_DT_S / 4, record_dt_s=RECORD_DT_S,
        t_s=t, channels=ch, events={"trigger_s": t0, "stop_s": t_stop if math.isfinite(t_stop) else None},
        metrics={"stopping_distance_m": float(x[-1] - x[int(t0 / RECORD_DT_S)]), "peak_decel_mps2": decel_mps2},
    )


def spec(**kw) -> dict:
    """A sensor spec dict for vehicle overrides: exact, 200 Hz, unless given."""
    return {"rate_hz": 200.0, "noise_std": 0.0, "bias": 0.0, "quantum": 0.0, "latency_s": 0.0} | kw


# ---------------------------------------------------------------------------- topics and fields


def test_every_sensor_topic_and_field_of_the_contract():
    out = sample_sensors(analytic_stop(scenario=Scenario(gnss=True)), seed=1)
    assert list(out) == [t.name for t in SENSOR_TOPICS]
    for topic in SENSOR_TOPICS:
        assert list(out[topic.name]) == ["t_s"] + [f.name for f in topic.fields], topic.name
        n = len(out[topic.name]["t_s"])
        for f in topic.fields:
            assert out[topic.name][f.name].shape == (n,), (topic.name, f.name)


def test_every_truth_topic_and_field_of_the_contract():
    out = sample_truth(analytic_stop())
    assert list(out) == [t.name for t in TRUTH_TOPICS]
    for topic in TRUTH_TOPICS:
        data = out[topic.name]
        assert list(data) == ["t_s"] + [f.name for f in topic.fields]
        n = len(data["t_s"])
        for f in topic.fields:
            width = {"array4": (4,), "array2": (2,)}.get(f.kind, ())
            assert data[f.name].shape == (n, *width), (topic.name, f.name)
            assert np.isfinite(data[f.name]).all()


def test_gnss_only_when_the_scenario_has_it():
    assert "/sensors/gnss" not in sample_sensors(analytic_stop(scenario=Scenario(gnss=False)), 0)
    with_gnss = sample_sensors(analytic_stop(scenario=Scenario(gnss=True)), 0)
    assert len(with_gnss["/sensors/gnss"]["t_s"]) > 0


# ---------------------------------------------------------------------------- time base


@pytest.mark.parametrize("rate_hz", [200.0, 100.0, 50.0, 30.0, 7.0])
def test_sample_times_are_k_over_rate_on_the_fixed_epoch(rate_hz):
    v = load_vehicle("fenice", {"sensors.wheel_speed": spec(rate_hz=rate_hz)})
    result = analytic_stop(v, duration_s=3.4567)
    t = sample_sensors(result, 0)["/sensors/wheel_speed"]["t_s"]
    assert t[0] == 0.0
    assert len(t) == math.floor(3.4567 * rate_hz) + 1
    np.testing.assert_array_equal(t, np.arange(len(t)) / rate_hz)
    assert t[-1] <= result.t_s[-1]


def test_topic_rates_follow_the_vehicle_specs():
    v = load_vehicle("fenice")
    out = sample_sensors(analytic_stop(v, scenario=Scenario(gnss=True), duration_s=2.0), 0)
    s = v.sensors
    rates = {
        "/sensors/wheel_speed": s.wheel_speed.rate_hz, "/sensors/imu": s.imu_accel.rate_hz,
        "/sensors/brake_pressure": s.brake_pressure.rate_hz, "/sensors/motor": s.motor_torque.rate_hz,
        "/sensors/accumulator": s.accumulator_voltage.rate_hz, "/sensors/gnss": s.gnss_speed.rate_hz,
        "/control/demand": s.demand.rate_hz, "/control/ebs": s.demand.rate_hz,
    }
    for topic, rate in rates.items():
        assert len(out[topic]["t_s"]) == math.floor(2.0 * rate) + 1, topic
    truth = sample_truth(analytic_stop(v, duration_s=2.0))
    assert all(len(d["t_s"]) == math.floor(2.0 * s.truth_rate_hz) + 1 for d in truth.values())


# ---------------------------------------------------------------------------- value model


def exact_vehicle(**sensor_overrides):
    """FENICE with every sensor exact (no noise, bias, quantum, latency) except the overrides."""
    names = ("wheel_speed", "imu_accel", "imu_gyro", "brake_pressure", "motor_torque", "motor_speed",
             "accumulator_voltage", "accumulator_current", "gnss_speed", "demand")
    over = {f"sensors.{n}": spec() for n in names}
    over.update({f"sensors.{n}": spec(**kw) for n, kw in sensor_overrides.items()})
    return load_vehicle("fenice", over)


def test_exact_sensors_read_the_truth_in_the_field_units():
    result = analytic_stop(exact_vehicle(), scenario=Scenario(gnss=True))
    out = sample_sensors(result, 0)
    t = out["/sensors/wheel_speed"]["t_s"]
    idx = np.rint(t / RECORD_DT_S).astype(int)  # 200 Hz samples fall on record points
    omega = result["omega_radps"][idx]
    for j, w in enumerate(("fl", "fr", "rl", "rr")):
        np.testing.assert_allclose(out["/sensors/wheel_speed"][f"{w}_radps"], omega[:, j], rtol=1e-12)
    pressure = out["/sensors/brake_pressure"]
    np.testing.assert_allclose(pressure["front_bar"], result["line_pressure_pa"][idx, 0] / PA_PER_BAR)
    np.testing.assert_allclose(pressure["rear_bar"], result["line_pressure_pa"][idx, 1] / 1e5)
    np.testing.assert_allclose(out["/sensors/imu"]["az_mps2"], G_MPS2)
    tm = out["/sensors/motor"]["t_s"]
    im = np.rint(tm / RECORD_DT_S).astype(int)
    motor = out["/sensors/motor"]
    np.testing.assert_allclose(motor["rl_speed_rpm"], result["motor_speed_radps"][im, 0] * 60 / (2 * np.pi))
    np.testing.assert_allclose(motor["rr_speed_rpm"], result["motor_speed_radps"][im, 1] / RADPS_PER_RPM)
    tg = out["/sensors/gnss"]["t_s"]
    np.testing.assert_allclose(out["/sensors/gnss"]["speed_mps"], np.interp(tg, result.t_s, result["v_mps"]))
    acc = out["/sensors/accumulator"]
    assert (acc["voltage_v"] == 550.0).all() and (acc["current_a"] == 2.0).all() and (acc["soc"] == 0.9).all()


def test_latency_delays_the_truth_and_holds_the_first_value_before_zero():
    latency = 0.05
    v = exact_vehicle(wheel_speed={"latency_s": latency})
    result = analytic_stop(v, scenario=Scenario(trigger_time_s=0.0), decel_mps2=8.0, duration_s=1.0)
    data = sample_sensors(result, 0)["/sensors/wheel_speed"]
    t, w = data["t_s"], data["fl_radps"]
    r = v.wheels.rolling_radius_front_m
    v0 = 80 / 3.6
    late = t >= latency
    # on the ramp v = v0 - a t the reading lags by exactly the latency: (reading - v(t)) / a = latency
    np.testing.assert_allclose((w[late] * r - (v0 - 8.0 * t[late])) / 8.0, latency, atol=1e-9)
    np.testing.assert_allclose(w[~late], v0 / r)  # before the epoch, the first value is held


def test_latency_shift_measured_on_a_step():
    latency = 0.1
    v = exact_vehicle(brake_pressure={"latency_s": latency, "rate_hz": 1000.0})
    result = analytic_stop(v, scenario=Scenario(trigger_time_s=0.5), duration_s=1.5)
    data = sample_sensors(result, 0)["/sensors/brake_pressure"]
    first_truth = result.t_s[np.argmax(result["line_pressure_pa"][:, 0] > 30e5)]
    first_read = data["t_s"][np.argmax(data["front_bar"] > 30.0)]
    assert first_read - first_truth == pytest.approx(latency, abs=1.5e-3)


def test_bias_and_noise_std_on_a_long_constant_signal():
    bias, std = 0.08, 0.05
    v = exact_vehicle(imu_accel={"bias": bias, "noise_std": std})
    result = analytic_stop(v, decel_mps2=0.0, duration_s=60.0)  # cruise: ax = 0, az = g
    imu = sample_sensors(result, 7)["/sensors/imu"]
    n = len(imu["t_s"])
    for name, truth in (("ax_mps2", 0.0), ("az_mps2", G_MPS2)):
        err = imu[name] - truth
        assert err.mean() == pytest.approx(bias, abs=5 * std / math.sqrt(n))
        assert err.std() == pytest.approx(std, rel=5 / math.sqrt(2 * n))
    assert np.corrcoef(imu["ax_mps2"], imu["az_mps2"])[0, 1] == pytest.approx(0.0, abs=5 / math.sqrt(n))
    assert (imu["pitch_rate_radps"] == 0.0).all()  # gyro spec stays exact


@pytest.mark.parametrize("noise_scale", [0.0, 0.5, 3.0])
def test_noise_scale_scales_the_noise_only(noise_scale):
    std, bias = 0.2, 1.5
    v = exact_vehicle(accumulator_voltage={"rate_hz": 200.0, "noise_std": std, "bias": bias})
    result = analytic_stop(v, scenario=Scenario(noise_scale=noise_scale), decel_mps2=0.0, duration_s=30.0)
    volt = sample_sensors(result, 3)["/sensors/accumulator"]["voltage_v"]
    n = len(volt)
    assert volt.mean() - 550.0 == pytest.approx(bias, abs=5 * std * noise_scale / math.sqrt(n) + 1e-9)
    assert volt.std() == pytest.approx(std * noise_scale, rel=5 / math.sqrt(2 * n), abs=1e-12)


def test_quantisation_step():
    q = 0.25
    v = exact_vehicle(motor_torque={"rate_hz": 100.0, "noise_std": 1.0, "quantum": q})
    result = analytic_stop(v, decel_mps2=0.0, duration_s=20.0)
    torque = sample_sensors(result, 11)["/sensors/motor"]["rl_torque_nm"]
    steps = torque / q
    np.testing.assert_array_equal(steps, np.rint(steps))
    assert np.min(np.diff(np.unique(torque))) == q
    assert torque.std() == pytest.approx(math.sqrt(1.0 + q**2 / 12), rel=0.05)  # Sheppard: var + q^2/12


def test_quantise_rounds_to_the_nearest_multiple_and_prints_short():
    x = np.array([10.3, -0.04, 0.05000001, 0.14999, 2.0])
    np.testing.assert_array_equal(quantise(x, 0.1), [10.3, 0.0, 0.1, 0.1, 2.0])
    assert [repr(v) for v in quantise(np.array([0.3, 0.7, 1.1]), 0.1).tolist()] == ["0.3", "0.7", "1.1"]
    assert repr(float(quantise(np.array([-0.01]), 0.1)[0])) == "0.0"
    np.testing.assert_array_equal(quantise(x, 0.0), x)
    np.testing.assert_array_equal(quantise(np.array([10.3]), 0.5), [10.5])


def test_control_topics_are_exact_even_with_noise():
    v = load_vehicle("fenice", {"sensors.demand": spec(rate_hz=100.0, noise_std=5.0, bias=1.0, quantum=3.0)})
    result = analytic_stop(v, scenario=Scenario(noise_scale=10.0, strategy="series"))
    out = sample_sensors(result, 0)
    demand, ebs = out["/control/demand"], out["/control/ebs"]
    idx = np.rint(demand["t_s"] / RECORD_DT_S).astype(int)
    np.testing.assert_array_equal(demand["decel_request_mps2"], result["demand_decel_mps2"][idx])
    np.testing.assert_array_equal(demand["friction_torque_request_nm"], result["friction_torque_request_nm"][idx])
    assert set(demand["strategy"].tolist()) == {"series"}
    assert ebs["triggered"].dtype == bool
    np.testing.assert_array_equal(ebs["triggered"], ebs["t_s"] >= result.scenario.trigger_time_s - 1e-12)


def test_truth_units_and_values():
    result = analytic_stop()
    truth = sample_truth(result)
    t = truth["/truth/wheels"]["t_s"]
    idx = np.rint(t / RECORD_DT_S).astype(int)
    np.testing.assert_allclose(truth["/truth/wheels"]["disc_temp_c"], result["disc_temp_k"][idx] - KELVIN_OFFSET)
    np.testing.assert_allclose(truth["/truth/powertrain"]["line_pressure_bar"], result["line_pressure_pa"][idx] / 1e5)
    np.testing.assert_allclose(truth["/truth/energy"]["kinetic_j"], result["e_kinetic_j"][idx])
    np.testing.assert_array_equal(truth["/truth/vehicle"]["v_mps"], result["v_mps"][idx])


# ---------------------------------------------------------------------------- seeds and streams


def test_same_seed_same_samples_different_seed_different_noise():
    result = analytic_stop()
    a, b, c = sample_sensors(result, 5), sample_sensors(result, 5), sample_sensors(result, 6)
    for topic in a:
        for name in a[topic]:
            np.testing.assert_array_equal(a[topic][name], b[topic][name])
    assert not np.array_equal(a["/sensors/imu"]["ax_mps2"], c["/sensors/imu"]["ax_mps2"])
    assert not np.array_equal(a["/sensors/wheel_speed"]["fl_radps"], c["/sensors/wheel_speed"]["fl_radps"])
    assert np.array_equal(a["/control/demand"]["decel_request_mps2"], c["/control/demand"]["decel_request_mps2"])


def test_streams_are_independent_of_other_sensors():
    base = sample_sensors(analytic_stop(scenario=Scenario(gnss=False)), 9)
    more = sample_sensors(analytic_stop(scenario=Scenario(gnss=True)), 9)  # one sensor added
    other_spec = load_vehicle("fenice", {"sensors.wheel_speed.noise_std": 0.5, "sensors.wheel_speed.rate_hz": 80})
    changed = sample_sensors(analytic_stop(other_spec, scenario=Scenario(gnss=False)), 9)
    for topic in base:
        for name in base[topic]:
            np.testing.assert_array_equal(base[topic][name], more[topic][name])
            if topic != "/sensors/wheel_speed":
                np.testing.assert_array_equal(base[topic][name], changed[topic][name])
    fl = base["/sensors/wheel_speed"]["fl_radps"] - base["/sensors/wheel_speed"]["fr_radps"]
    assert np.abs(fl).max() > 0  # the four wheel sensors do not share a stream


def test_noise_stream_keys_are_stable():
    # crc32 keys: the stream of a field depends only on seed, topic and field names
    a = noise_stream(3, "/sensors/imu", "ax_mps2").standard_normal(4)
    b = noise_stream(3, "/sensors/imu", "ax_mps2").standard_normal(4)
    c = noise_stream(3, "/sensors/imu", "az_mps2").standard_normal(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_sample_times_helper():
    np.testing.assert_array_equal(sample_times(0.05, 100.0), [0.0, 0.01, 0.02, 0.03, 0.04, 0.05])
    assert len(sample_times(0.0499999, 100.0)) == 5


# ---------------------------------------------------------------------------- real simulated runs

MEASURED = ("wheel_speed", "imu_accel", "imu_gyro", "brake_pressure", "motor_torque", "motor_speed",
            "accumulator_voltage", "accumulator_current", "gnss_speed")
# field -> spec of the measured fields (the topic-to-spec mapping of the sensor model docs)
FIELD_SPEC = {
    **{("/sensors/wheel_speed", f"{w}_radps"): "wheel_speed" for w in ("fl", "fr", "rl", "rr")},
    ("/sensors/imu", "ax_mps2"): "imu_accel", ("/sensors/imu", "az_mps2"): "imu_accel",
    ("/sensors/imu", "pitch_rate_radps"): "imu_gyro",
    ("/sensors/brake_pressure", "front_bar"): "brake_pressure",
    ("/sensors/brake_pressure", "rear_bar"): "brake_pressure",
    **{("/sensors/motor", f"{m}_torque_nm"): "motor_torque" for m in ("rl", "rr")},
    **{("/sensors/motor", f"{m}_speed_rpm"): "motor_speed" for m in ("rl", "rr")},
    ("/sensors/accumulator", "voltage_v"): "accumulator_voltage",
    ("/sensors/accumulator", "current_a"): "accumulator_current",
    ("/sensors/gnss", "speed_mps"): "gnss_speed",
}


@pytest.fixture(scope="module")
def real_run():
    from brakelab.simulation.engine import simulate

    return simulate(load_vehicle("fenice"), Scenario(gnss=True), seed=0)


def test_real_run_sensor_errors_match_the_specs(real_run):
    """Noisy minus noiseless reading (same rates and latencies): mean = bias, std = sqrt(s^2 + q^2/12)."""
    zero = {f"sensors.{n}.{k}": 0.0 for n in MEASURED for k in ("noise_std", "bias", "quantum")}
    clean = sample_sensors(dataclasses.replace(real_run, vehicle=load_vehicle("fenice", zero)), 0)
    noisy = sample_sensors(real_run, 0)
    assert set(noisy) == set(clean) == {t.name for t in SENSOR_TOPICS}
    specs = real_run.vehicle.sensors
    for (topic, name), spec_name in FIELD_SPEC.items():
        s = getattr(specs, spec_name)
        err = noisy[topic][name] - clean[topic][name]
        n = len(err)
        expected_std = math.sqrt(s.noise_std**2 + s.quantum**2 / 12)
        assert err.mean() == pytest.approx(s.bias, abs=5 * expected_std / math.sqrt(n) + 1e-12), (topic, name)
        assert err.std() == pytest.approx(expected_std, rel=6 / math.sqrt(2 * n)), (topic, name)
    for topic in ("/control/demand", "/control/ebs"):
        for name in noisy[topic]:
            np.testing.assert_array_equal(noisy[topic][name], clean[topic][name])


def test_real_run_truth_follows_the_record(real_run):
    truth = sample_truth(real_run)
    v = truth["/truth/vehicle"]
    np.testing.assert_allclose(v["v_mps"], np.interp(v["t_s"], real_run.t_s, real_run["v_mps"]), atol=1e-12)
    assert v["v_mps"][0] == pytest.approx(80 / 3.6, rel=1e-2) and v["v_mps"][-1] < 0.1
    np.testing.assert_allclose(truth["/truth/wheels"]["disc_temp_c"][0], real_run["disc_temp_k"][0] - KELVIN_OFFSET)


def test_ebs_state_is_also_published_at_the_trigger_instant():
    """An event topic: the periodic samples (100 Hz) and one message when the state changes."""
    from brakelab.simulation.engine import simulate

    for trigger_s in (0.5, 0.5037):  # on a periodic sample instant, and between two
        result = simulate(load_vehicle("fenice"), Scenario(initial_speed_kmh=40.0, trigger_time_s=trigger_s), seed=1)
        assert result.events["ebs_trigger_s"] == pytest.approx(trigger_s, abs=1e-3)
        ebs = sample_sensors(result, 0)["/control/ebs"]
        t, on = ebs["t_s"], ebs["triggered"]
        k = int(np.flatnonzero(on)[0])
        assert t[k] == result.events["ebs_trigger_s"]  # the change message holds the trigger time
        assert not on[:k].any() and on[k:].all()
        assert np.all(np.diff(t) >= 0.0)
        periodic = np.delete(t, k)
        np.testing.assert_allclose(periodic, sample_times(float(result.t_s[-1]), 100.0))


def test_interpolation_at_sample_times_is_the_nested_where_of_its_definition():
    """sensors._at (column by column, the exact-weight and equal-ends cases written in place)
    gives, bit for bit, np.where(one, hi, np.where(zero | (lo == hi), lo, lo + w (hi - lo)))."""
    from types import SimpleNamespace

    from brakelab.simulation import sensors

    rng = np.random.default_rng(23)
    t_rec = np.cumsum(rng.uniform(0.0005, 0.0015, 400))
    t_rec[50:53] = t_rec[50] + np.array([0.0, 1e-10, 0.002])  # points closer than 2 ns
    table = rng.normal(size=(400, 12))  # a record's channels are strided views of its table
    channels = {"one": rng.normal(size=400), "rows": rng.normal(size=(400, 4)), "view": table[:, 5:9],
                "col": table[:, 2]}
    for y in channels.values():
        y[rng.integers(0, 400, 25)] = np.inf
        y[rng.integers(0, 400, 25)] = -np.inf
        y[rng.integers(0, 400, 25)] = np.nan
        y[100:120] = 3.25  # a constant stretch
    result = SimpleNamespace(channels=channels)
    for t in (np.sort(rng.uniform(t_rec[0] - 0.01, t_rec[-1] + 0.01, 300)), t_rec[::3].copy(), t_rec[::2] + 5e-10):
        where = sensors._interpolant(t_rec, t)
        for name, column in (("one", None), ("rows", None), ("rows", 2), ("view", None), ("view", 1), ("col", None)):
            y = channels[name] if column is None else channels[name][:, column]
            w, one, zero = where.w, where.one, where.zero
            if y.ndim == 2:
                w, one, zero = w[:, None], one[:, None], zero[:, None]
            lo, hi = y[where.i], y[where.i1]
            with np.errstate(invalid="ignore"):
                want = np.where(one, hi, np.where(zero | (lo == hi), lo, lo + w * (hi - lo)))
            got = sensors._at(result, name, column, where)
            assert got.shape == want.shape and got.dtype == want.dtype
            assert got.tobytes() == want.tobytes(), (name, column)
