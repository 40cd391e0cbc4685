"""Accumulator model: closed forms, conservation, limits, the telemetry reader, and validation
against the measured FENICE pack telemetry (shared/data/fenice)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from brakelab.errors import BrakelabInputError
from brakelab.io.telemetry_csv import CURRENT_COLUMNS, read_channel, read_telemetry_run
from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics.accumulator import (
    PackParams,
    cell_parameters,
    initial_soc_from_voltage,
    lookup,
    max_charge_current_pack,
    ocv_integral,
    pack_energy_terms,
    pack_terminal_voltage,
    rc_step,
    simulate_pack,
    soc_step,
    zero_order_hold,
)

DATA_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "fenice"
RUNS = ("20220828_run2_001", "20230724_Acceleration000")
CELL_NOMINAL_V = 3.6  # INR21700-40T nominal cell voltage [V]


@pytest.fixture(scope="module")
def params() -> PackParams:
    """The default pack at constant temperature (the thermal model is tested in
    test_accumulator_validation.py; these closed forms hold with R0 at its table values)."""
    return dataclasses.replace(PackParams.from_vehicle(load_vehicle("fenice").accumulator), thermal=None)


def flat(params: PackParams, r1_ohm: float, tau1_s: float) -> PackParams:
    """The default pack with SOC-independent R1 and tau1 (so that closed forms apply)."""
    n = params.soc_tab.size
    return dataclasses.replace(params, r1_tab=np.full(n, r1_ohm), tau_tab=np.full(n, tau1_s))


# ---------------------------------------------------------------- tables and parameters


def test_from_vehicle_copies_the_tables(params):
    acc = load_vehicle("fenice").accumulator
    assert (params.cells_series, params.cells_parallel, params.capacity_ah) == (108, 4, 4.0)
    np.testing.assert_array_equal(params.ocv_tab, acc.equivalent_circuit.ocv_v)
    np.testing.assert_array_equal(params.r0c_tab, acc.equivalent_circuit.r0_charge_ohm)
    assert params.ocv_tab.dtype == np.float64 and not params.ocv_tab.flags.writeable


def test_lookup_matches_numpy_interp_and_clamps(params):
    rng = np.random.default_rng(7)
    for soc in np.concatenate([rng.uniform(-0.3, 1.3, 200), params.soc_tab]):
        assert lookup(soc, params.soc_tab, params.ocv_tab) == pytest.approx(
            np.interp(soc, params.soc_tab, params.ocv_tab), rel=1e-14
        )
    assert lookup(-5.0, params.soc_tab, params.tau_tab) == params.tau_tab[0]
    assert lookup(7.0, params.soc_tab, params.tau_tab) == params.tau_tab[-1]


def test_r0_charge_or_discharge_picked_by_sign(params):
    soc = 0.7  # table node where R0 charge 0.0137404 and discharge 0.0133257 differ
    _, r0_dis, _, _ = cell_parameters(soc, 5.0, *params.tables)
    _, r0_chg, _, _ = cell_parameters(soc, -5.0, *params.tables)
    _, r0_zero, _, _ = cell_parameters(soc, 0.0, *params.tables)
    assert r0_dis == pytest.approx(0.0133257) and r0_chg == pytest.approx(0.0137404)
    assert r0_zero == r0_dis
    # terminal voltage: below OCV discharging, above OCV charging
    ocv = lookup(soc, params.soc_tab, params.ocv_tab)
    assert pack_terminal_voltage(ocv, 0.0, r0_dis, 5.0, 108) == pytest.approx(108 * (ocv - 5.0 * 0.0133257))
    assert pack_terminal_voltage(ocv, 0.0, r0_chg, -5.0, 108) == pytest.approx(108 * (ocv + 5.0 * 0.0137404))


# ---------------------------------------------------------------- closed forms


def test_rc_step_constant_current_matches_closed_form():
    rng = np.random.default_rng(11)
    i_a, r1, tau = 17.3, 0.0066, 12.1
    t = np.cumsum(rng.uniform(0.001, 3.0, 80))  # irregular steps
    v1 = 0.0
    previous = 0.0
    for tk in t:
        v1 = rc_step(v1, i_a, r1, tau, tk - previous)
        previous = tk
        assert v1 == pytest.approx(i_a * r1 * (1.0 - math.exp(-tk / tau)), rel=1e-12)


def test_pack_step_response_closed_form(params):
    """Constant pack current from rest: V(t) = Ns (OCV(SOC(t)) - R0 i - i R1 (1 - exp(-t/tau)))."""
    r1, tau = 0.0065, 11.0
    p = flat(params, r1, tau)
    rng = np.random.default_rng(3)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 0.5, 400))])
    i_pack = 80.0
    v, soc = simulate_pack(t, np.full(t.size, i_pack), p, soc0=0.8)
    i_cell = i_pack / 4
    soc_exact = 0.8 - i_cell * t / (3600.0 * 4.0)
    np.testing.assert_allclose(soc, soc_exact, rtol=0, atol=1e-13)
    r0 = np.interp(soc_exact, p.soc_tab, p.r0d_tab)
    v_exact = 108 * (np.interp(soc_exact, p.soc_tab, p.ocv_tab) - r0 * i_cell - i_cell * r1 * (1 - np.exp(-t / tau)))
    np.testing.assert_allclose(v, v_exact, rtol=1e-12)


def test_coulomb_counting(params):
    # one hour at 1 C (pack 16 A) empties exactly one unit of SOC
    assert soc_step(1.0, 4.0, 4.0, 3600.0) == pytest.approx(0.0, abs=1e-15)
    rng = np.random.default_rng(5)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.02, 0.3, 2000))])
    i = rng.normal(10.0, 40.0, t.size)  # charge and discharge
    _, soc = simulate_pack(t, i, params, soc0=0.6)
    drawn_ah = np.cumsum(i[:-1] * np.diff(t)) / 3600.0
    np.testing.assert_allclose(soc[1:], 0.6 - drawn_ah / params.pack_capacity_ah, rtol=0, atol=1e-12)


def test_ocv_integral_against_quadrature(params):
    def f(s):
        return np.interp(s, params.soc_tab, params.ocv_tab)

    for a, b in ((0.13, 0.87), (0.9, 0.2), (-0.2, 0.05), (0.95, 1.3), (-0.1, 1.1), (0.4, 0.4)):
        lo, hi = min(a, b), max(a, b)
        kinks = [s for s in params.soc_tab if lo < s < hi]
        ref = quad(f, lo, hi, points=kinks or None, epsabs=0, epsrel=1e-13, limit=200)[0] if hi > lo else 0.0
        assert ocv_integral(a, b, params.soc_tab, params.ocv_tab) == pytest.approx(math.copysign(1, b - a) * ref, abs=1e-12)


# ---------------------------------------------------------------- energy


def test_energy_balance_terminal_equals_chemical_minus_losses(params):
    """Integral of V I dt (quadrature of the continuous step solution) = chemical - losses - RC store."""
    rng = np.random.default_rng(2024)
    ns, nparallel, cap = params.cells_series, params.cells_parallel, params.capacity_ah
    soc, v1 = 0.62, 0.0
    soc0 = soc
    total = {"terminal": 0.0, "chemical": 0.0, "loss": 0.0, "stored": 0.0, "quad_terminal": 0.0, "quad_loss": 0.0}
    throughput = 0.0
    for _ in range(40):
        i_cell = rng.choice([-1.0, 1.0]) * rng.uniform(1.0, 25.0)
        dt = rng.uniform(0.2, 8.0)
        ocv, r0, r1, tau = cell_parameters(soc, i_cell, *params.tables)
        terminal, chemical, loss, stored = pack_energy_terms(
            soc, v1, i_cell, dt, r0, r1, tau, cap, params.soc_tab, params.ocv_tab, ns, nparallel
        )

        def v1_at(s, v1=v1, i_cell=i_cell, r1=r1, tau=tau):
            return rc_step(v1, i_cell, r1, tau, s)

        def power(s, soc=soc, i_cell=i_cell, r0=r0):
            ocv_s = lookup(soc_step(soc, i_cell, cap, s), params.soc_tab, params.ocv_tab)
            return pack_terminal_voltage(ocv_s, v1_at(s), r0, i_cell, ns) * nparallel * i_cell

        def heat(s, i_cell=i_cell, r0=r0, r1=r1):
            return ns * nparallel * (r0 * i_cell**2 + v1_at(s) ** 2 / r1)

        soc_end = soc_step(soc, i_cell, cap, dt)
        kinks = [(soc - s) * 3600.0 * cap / i_cell for s in params.soc_tab if min(soc, soc_end) < s < max(soc, soc_end)]
        total["quad_terminal"] += quad(power, 0.0, dt, points=kinks or None, epsabs=0, epsrel=1e-12, limit=200)[0]
        total["quad_loss"] += quad(heat, 0.0, dt, epsabs=0, epsrel=1e-12)[0]
        for key, value in (("terminal", terminal), ("chemical", chemical), ("loss", loss), ("stored", stored)):
            total[key] += value
        throughput += abs(terminal)
        soc, v1 = soc_end, rc_step(v1, i_cell, r1, tau, dt)

    assert total["loss"] > 0
    assert total["quad_terminal"] == pytest.approx(total["chemical"] - total["loss"] - total["stored"], rel=0, abs=1e-6 * throughput)
    assert total["terminal"] == pytest.approx(total["quad_terminal"], rel=0, abs=1e-6 * throughput)
    assert total["quad_loss"] == pytest.approx(total["loss"], rel=1e-6)
    assert abs(total["stored"]) > 1e-6 * throughput  # the RC store matters at this tolerance
    # chemical energy is a function of SOC alone: its sum telescopes
    chem_ref = ns * nparallel * 3600.0 * cap * ocv_integral(soc, soc0, params.soc_tab, params.ocv_tab)
    assert total["chemical"] == pytest.approx(chem_ref, rel=1e-9)


# ---------------------------------------------------------------- charge limit


@settings(max_examples=300, deadline=None)
@given(soc=st.floats(0.0, 1.0), v1=st.floats(-0.2, 0.2))
def test_charge_limit_bounded_and_respects_cell_max_voltage(params, soc, v1):
    ocv, r0, _, _ = cell_parameters(soc, -1.0, *params.tables)
    limit = max_charge_current_pack(soc, v1, ocv, r0, 108, 4, 4.2, 6.0, 0.95)
    assert 0.0 <= limit <= 24.0
    if limit > 0:
        assert ocv + r0 * limit / 4 - v1 <= 4.2 + 1e-12


def test_charge_limit_cases(params):
    acc = load_vehicle("fenice").accumulator
    args = (acc.cells_series, acc.cells_parallel, acc.cell_max_voltage_v, acc.cell_charge_current_limit_a)
    ocv, r0, _, _ = cell_parameters(0.5, -1.0, *params.tables)
    assert max_charge_current_pack(0.5, 0.0, ocv, r0, *args, acc.regen_soc_taper_start) == pytest.approx(24.0)
    # taper alone (voltage limit not reached at SOC 0.75): half-way from 0.5 to 1 -> half current
    ocv, r0, _, _ = cell_parameters(0.75, -1.0, *params.tables)
    assert (4.2 - ocv) / r0 > 3.0  # the voltage limit is above the tapered 3 A per cell
    assert max_charge_current_pack(0.75, 0.0, ocv, r0, *args, 0.5) == pytest.approx(12.0)
    # near full: the cell terminal voltage limit binds and lands exactly on 4.2 V
    ocv, r0, _, _ = cell_parameters(0.93, -1.0, *params.tables)
    limit = max_charge_current_pack(0.93, 0.0, ocv, r0, *args, acc.regen_soc_taper_start)
    assert 0 < limit < 24.0
    assert ocv + r0 * limit / 4 == pytest.approx(4.2, abs=1e-12)
    ocv, r0, _, _ = cell_parameters(1.0, -1.0, *params.tables)
    assert max_charge_current_pack(1.0, 0.0, ocv, r0, *args, acc.regen_soc_taper_start) == 0.0


# ---------------------------------------------------------------- SOC from voltage, input checks


def test_zero_order_hold():
    held = zero_order_hold(np.array([0.0, 1.0, 2.0]), np.array([10.0, 20.0, 30.0]), np.array([-1.0, 0.0, 0.5, 1.0, 2.5]))
    np.testing.assert_array_equal(held, [10.0, 10.0, 10.0, 20.0, 30.0])


@pytest.mark.parametrize("soc, current", [(0.05, 0.0), (0.42, 30.0), (0.737, -20.0), (0.99, 0.0)])
def test_initial_soc_from_voltage_round_trip(params, soc, current):
    i_cell = current / 4
    ocv, r0, _, _ = cell_parameters(soc, i_cell, *params.tables)
    v = pack_terminal_voltage(ocv, 0.0, r0, i_cell, 108)
    assert initial_soc_from_voltage(v, params, current) == pytest.approx(soc, abs=1e-9)


def test_initial_soc_out_of_range(params):
    with pytest.raises(BrakelabInputError, match="outside the range"):
        initial_soc_from_voltage(480.0, params)


def test_simulate_pack_rejects_bad_time(params):
    with pytest.raises(BrakelabInputError, match="strictly increasing"):
        simulate_pack(np.array([0.0, 1.0, 1.0]), np.zeros(3), params, 0.5)
    with pytest.raises(BrakelabInputError, match="same length"):
        simulate_pack(np.array([0.0, 1.0]), np.zeros(3), params, 0.5)


# ---------------------------------------------------------------- telemetry reader


def test_read_telemetry_run_real_files():
    run = read_telemetry_run(DATA_DIR, RUNS[0])
    assert run.current_time_s.size == 7267 and run.voltage_time_s.size == 7304
    assert np.all(np.diff(run.current_time_s) > 0) and run.voltage_v.max() < 450.0


def test_read_telemetry_missing_run_suggests(tmp_path):
    with pytest.raises(BrakelabInputError, match="did you mean '20220828_run2_001'") as err:
        read_telemetry_run(DATA_DIR, "20220828_run2_01")
    assert "telemetry_20220828_run2_01_current.csv" in str(err.value)
    with pytest.raises(BrakelabInputError, match="no such telemetry file"):
        read_channel(tmp_path / "nothing.csv", CURRENT_COLUMNS)


@pytest.mark.parametrize(
    "text, match",
    [
        ("time,pack_current_A\n0,1\n", r"header.*expected time_s,pack_current_A.*did you mean 'time_s'"),
        ("", r"header.*\(empty file\)"),
        ("time_s,pack_current_A\n0,1\n0.1,abc\n", r"x\.csv:3: pack_current_A: not a finite number"),
        ("time_s,pack_current_A\n0,1\n0.1,2\n0.1,3\n", r"x\.csv:4: time_s: time must increase strictly"),
        ("time_s,pack_current_A\n0,1,2\n", r"wrong number of columns"),
        ("time_s,pack_current_A\n", r"no data rows"),
    ],
)
def test_read_channel_bad_files(tmp_path, text, match):
    path = tmp_path / "x.csv"
    path.write_text(text)
    with pytest.raises(BrakelabInputError, match=match):
        read_channel(path, CURRENT_COLUMNS)


# ---------------------------------------------------------------- validation against telemetry


def model_error(run, params: PackParams, current_offset_a: float = 0.0) -> np.ndarray:
    """Model minus measured pack voltage on the voltage time base [V].

    The current is held between its samples; the model is evaluated on the union of both time
    bases so that voltage instants get the exact held-current state. Initial SOC from the
    first voltage sample (v1 = 0).
    """
    t = np.union1d(run.current_time_s, run.voltage_time_s)
    current = zero_order_hold(run.current_time_s, run.current_a, t) + current_offset_a
    soc0 = initial_soc_from_voltage(run.voltage_v[0], params, current[0])
    v_model, _soc = simulate_pack(t, current, params, soc0)
    return v_model[np.searchsorted(t, run.voltage_time_s)] - run.voltage_v


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2)))


@pytest.mark.parametrize("run_name", RUNS)
def test_validation_against_fenice_telemetry(params, run_name, record_property):
    run = read_telemetry_run(DATA_DIR, run_name)
    error = model_error(run, params)
    nominal_v = params.cells_series * CELL_NOMINAL_V
    figures = {
        "rms_v": rms(error),
        "rms_pct_nominal": 100 * rms(error) / nominal_v,
        "max_abs_v": float(np.abs(error).max()),
        "mean_v": float(error.mean()),
        "samples": error.size,
    }
    for key, value in figures.items():
        record_property(key, value)
    print(f"\n{run_name}: " + ", ".join(f"{k} {v:.4g}" for k, v in figures.items()))
    assert figures["rms_pct_nominal"] < 1.0


@pytest.mark.parametrize("run_name", RUNS)
def test_idle_offset_correction_does_not_improve_the_fit(params, run_name):
    """The data README mentions a -3 A idle offset; correcting it (+3 A) makes both runs worse."""
    run = read_telemetry_run(DATA_DIR, run_name)
    plain, corrected = rms(model_error(run, params)), rms(model_error(run, params, +3.0))
    print(f"\n{run_name}: rms {plain:.3f} V as measured, {corrected:.3f} V with +3 A")
    assert plain < corrected
