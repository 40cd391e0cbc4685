"""Pack model over long runs: OCV below SOC 0, lumped thermal model, current sensor offset,
and ``brakelab accumulator validate`` on the real FENICE telemetry."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from brakelab.analysis.accumulator_validation import validate_pack
from brakelab.analysis.pack_current import estimate_current_offset
from brakelab.cli.main import app
from brakelab.io.telemetry_csv import read_telemetry_run
from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics.accumulator import (PackParams, arrhenius_factor, cell_parameters, simulate_pack,
                                          simulate_pack_states, thermal_step)

DATA_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "fenice"
RUNS = ("20220828_run2_001", "20230724_Acceleration000")


@pytest.fixture(scope="module")
def params() -> PackParams:
    return PackParams.from_vehicle(load_vehicle("fenice").accumulator)


def test_ocv_extends_below_soc0_to_the_nearly_empty_rest_voltage(params):
    assert params.soc_tab[0] < 0.0
    ocv = [cell_parameters(s, 0.0, *params.tables)[0] for s in (0.0, -0.03, params.soc_tab[0])]
    assert ocv[0] == pytest.approx(3.41774)
    assert ocv[1] == pytest.approx(3.30)  # where the FENICE pack rests nearly empty
    assert ocv[2] > load_vehicle("fenice").accumulator.cell_min_voltage_v
    assert np.all(np.diff(params.ocv_tab) > 0)


def test_thermal_step_closed_form():
    c, g, amb, p, dt = 66.6, 0.05, 25.0, 2.0, 1.0
    temp = 25.0
    for _ in range(3000):
        temp = thermal_step(temp, p * dt, c, g, amb, dt)
    tau = c / g
    assert temp == pytest.approx(amb + p / g * (1 - np.exp(-3000 / tau)), rel=1e-9)
    assert thermal_step(30.0, 5.0, 10.0, 0.0, 25.0, 1.0) == pytest.approx(30.5)  # adiabatic


def test_arrhenius_factor():
    assert arrhenius_factor(25.0, 25.0, 2000.0) == pytest.approx(1.0)
    assert arrhenius_factor(40.0, 25.0, 2000.0) == pytest.approx(np.exp(2000 * (1 / 313.15 - 1 / 298.15)))
    assert arrhenius_factor(40.0, 25.0, 2000.0) < 1.0  # a warm cell has a lower R0


def test_thermal_energy_balance(params):
    """Heat into the cells = temperature rise x heat capacity + what cooling carried away."""
    th = params.thermal
    t = np.arange(0.0, 600.0, 0.05)
    current = 80.0 + 40.0 * np.sin(t / 7.0)  # pack A, discharge
    adiabatic = dataclasses.replace(params, thermal=dataclasses.replace(th, cooling_w_per_k=0.0))
    _v, _soc, temp = simulate_pack_states(t, current, adiabatic, 0.8)
    rise = temp[-1] - temp[0]
    assert rise > 1.0
    # the heat is the R0 + R1 loss: a cell at 20 A for 600 s with ~13.5 + ~6.5 mOhm, an upper bound
    i_cell = current / params.cells_parallel
    bound = np.sum(i_cell[:-1] ** 2 * 0.0216 * np.diff(t)) / th.heat_capacity_j_per_k
    assert 0.5 * bound < rise < bound


def test_warm_pack_has_lower_r0_so_less_sag(params):
    t = np.arange(0.0, 1200.0, 0.1)
    current = np.where((t % 60) < 40, 120.0, 0.0)
    cold = dataclasses.replace(params, thermal=None)
    v_warm, _ = simulate_pack(t, current, params, 0.9)
    v_cold, _ = simulate_pack(t, current, cold, 0.9)
    loaded = current > 0
    assert np.mean(v_warm[loaded][-100:]) > np.mean(v_cold[loaded][-100:])


def synthetic_endurance(params, offset_a, seed=3):
    """A 30-minute duty of stints and rests, made by the model itself: truth, and a reading with offset."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 1800.0, 0.05)
    stint = ((t > 60) & (t < 800)) | ((t > 900) & (t < 1700))
    current = np.where(stint, 45.0 + 35.0 * np.sin(t / 3.0) + rng.normal(0, 5, t.size), 0.0)
    current = np.where(stint & (np.sin(t / 5.0) > 0.8), -20.0, current)  # regen pulses
    v, _soc = simulate_pack(t, current, params, 0.6)
    reading = current + offset_a(t) + rng.normal(0, 0.1, t.size)
    return t, current, reading, v + rng.normal(0, 0.1, t.size)


def test_offset_estimated_from_rest_intervals_with_drift(params):
    drift = lambda t: -1.4 - 1.6 * t / 1800.0  # noqa: E731 — FENICE: -1.4 A drifting to -3 A
    t, _true, reading, _v = synthetic_endurance(params, drift)
    est = estimate_current_offset(t, reading)
    assert est.found and len(est.intervals_s) >= 3
    err = est.offset_at(t) - drift(t)
    rest = np.abs(_true) == 0
    assert np.max(np.abs(err[rest])) < 0.15
    assert np.sqrt(np.mean(err**2)) < 0.2


def test_positive_rest_reading_is_taken_as_idle_draw_not_offset():
    t = np.arange(0.0, 60.0, 0.05)
    est = estimate_current_offset(t, np.full(t.size, 1.2))
    assert est.found and est.mean_a == 0.0
    assert estimate_current_offset(t, np.full(t.size, 1.2), allow_positive=True).mean_a == pytest.approx(1.2)


def test_validation_removes_a_drifting_offset(params):
    drift = lambda t: -1.4 - 1.6 * t / 1800.0  # noqa: E731
    t, _true, reading, v = synthetic_endurance(params, drift)
    raw = validate_pack(t, reading, t, v, params, offset="none")
    auto = validate_pack(t, reading, t, v, params, offset="auto")
    assert auto.offset_a == pytest.approx(-2.2, abs=0.2)
    assert auto.rms_pct_nominal < 0.1 < raw.rms_pct_nominal  # the raw reading charges the pack
    assert auto.rms_v < raw.rms_v / 3


@pytest.mark.parametrize("run_name", RUNS)
def test_shared_runs_stay_within_0p2_percent(params, run_name):
    run = read_telemetry_run(DATA_DIR, run_name)
    for offset in ("auto", "none"):
        res = validate_pack(run.current_time_s, run.current_a, run.voltage_time_s, run.voltage_v, params,
                            offset=offset, cell_nominal_v=3.6)
        print(f"\n{run_name} offset {offset}: rms {res.rms_v:.3f} V = {res.rms_pct_nominal:.3f} %, "
              f"max {res.max_abs_v:.2f} V, offset {res.offset_a:+.3f} A, T_end {res.temperature_end_c:.1f} C")
        assert res.rms_pct_nominal <= 0.2


def test_cli_validate_json_and_plot(tmp_path):
    cur = DATA_DIR / f"telemetry_{RUNS[1]}_current.csv"
    volt = DATA_DIR / f"telemetry_{RUNS[1]}_voltage.csv"
    plot = tmp_path / "pack.png"
    res = CliRunner().invoke(app, ["accumulator", "validate", "--current", str(cur), "--voltage", str(volt),
                                   "--format", "json", "--offset", "auto", "--plot", str(plot)])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert {"rms_v", "max_abs_v", "rms_pct_nominal", "offset_a", "soc0"} <= set(data)
    assert 0 < data["rms_pct_nominal"] <= 0.2
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the plot is never overwritten without --force
    again = CliRunner().invoke(app, ["accumulator", "validate", "--current", str(cur), "--voltage", str(volt),
                                     "--plot", str(plot)])
    assert again.exit_code == 2


@pytest.mark.parametrize("args, message", [
    (["--offset", "lots"], "auto, none or a number"),
    (["--offset", "nan"], "finite"),
    (["--format", "xml"], "xml"),
])
def test_cli_validate_bad_input(args, message):
    cur = DATA_DIR / f"telemetry_{RUNS[1]}_current.csv"
    volt = DATA_DIR / f"telemetry_{RUNS[1]}_voltage.csv"
    res = CliRunner().invoke(app, ["accumulator", "validate", "--current", str(cur), "--voltage", str(volt), *args])
    assert res.exit_code == 2
    assert message in res.output
    assert "Traceback" not in res.output


def test_regen_energy_with_drifting_offset_on_a_simulated_log(tmp_path):
    """A regenerating stop whose current sensor has FENICE's offset (-1.4 A, drifting): the
    offset found while the car stands with no torque is removed from the recovered energy."""
    from brakelab.analysis.pack_current import offset_from_signals, regen_energy
    from brakelab.api import simulate_to_log
    from brakelab.io.log_reader import read_log

    scenario = {"initial_speed_kmh": 60.0, "manoeuvre": "demand", "strategy": "series", "hold_time_s": 3.0}
    clean_res, clean_path = simulate_to_log(scenario=scenario, seed=5, out=tmp_path / "clean.mcap")
    biased = {"sensors.accumulator_current": "{rate_hz: 50, noise_std: 0.2, bias: -1.4, bias_drift_per_s: -0.002, "
                                             "quantum: 0.1, latency_s: 0.01}"}
    _res, biased_path = simulate_to_log(scenario=scenario, seed=5, out=tmp_path / "biased.mcap", overrides=biased)
    energies = {}
    for name, path in (("clean", clean_path), ("biased", biased_path)):
        log = read_log(path)
        cur, volt = log.signals["battery_current_a"], log.signals["battery_voltage_v"]
        u = np.interp(cur.t_s, volt.t_s, volt.values)
        raw = regen_energy(cur.t_s, u, cur.values, None)
        fixed = regen_energy(cur.t_s, u, cur.values, offset_from_signals(log.signals), current_noise_std_a=0.2)
        energies[name] = (raw, fixed)
    truth = energies["clean"][1].energy_j
    assert truth > 1000.0  # the stop regenerates
    raw_err = energies["biased"][0].energy_j - truth
    fixed = energies["biased"][1]
    assert abs(raw_err) > 0.04 * truth  # the offset inflates the recovered energy by several %
    assert abs(fixed.energy_j - truth) < 0.01 * truth
    assert abs(fixed.energy_j - truth) < 3 * fixed.std_j
    assert fixed.offset_a < -1.0


@pytest.mark.parametrize("run_name", RUNS)
def test_real_runs_offset_and_no_phantom_regen(run_name):
    """The shared FENICE runs have no regeneration: the recovered energy must stay near zero."""
    from brakelab.analysis.pack_current import regen_energy

    run = read_telemetry_run(DATA_DIR, run_name)
    u = np.interp(run.current_time_s, run.voltage_time_s, run.voltage_v)
    est = estimate_current_offset(run.current_time_s, run.current_a)
    res = regen_energy(run.current_time_s, u, run.current_a, est)
    drawn = float(np.trapezoid(u * run.current_a, run.current_time_s))
    assert est.found and abs(est.mean_a) < 0.5
    assert res.energy_j < 0.01 * drawn
