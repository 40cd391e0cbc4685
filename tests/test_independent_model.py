"""The independent bench (tests/independent): its model against closed forms, its sensor faults,
and its writers round-tripping through brakelab's reader. Nothing here judges brakelab's
accuracy (that is tests/test_foreign_accuracy.py's, against the issue's targets)."""

from __future__ import annotations

import ast
import hashlib
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from independent import CASES, FAULTS, CaseSpec, FaultSpec, Timing, TyreCurve, make_case, matrix  # noqa: E402
from independent import model  # noqa: E402
from independent.faults import WHEELS, apply_faults  # noqa: E402
from independent.model import G_MPS2, MASS_KG, simulate_case  # noqa: E402

QUIET = FaultSpec(name="quiet", accel_noise_mps2=0.0, gyro_noise_radps=0.0, wheel_noise_radps=0.0, pressure_noise_bar=0.0,
                  imu=Timing(500.0), wheel=Timing(200.0), pressure=Timing(500.0), ebs=Timing(50.0))
# instant full lock, no drag: the car slides at mu_locked g from the lock to standstill
SLIDE = CaseSpec(name="slide", resistance=False, ebs_delay_s=0.0, ramp_s=0.0, hydraulic_tau_s=0.002,
                 front_pressure_bar=150.0, rear_pressure_bar=100.0, cruise_s=0.5, after_stop_s=0.5)


def _all_locked(run) -> int:
    lk = np.all([run[f"slip_{w}"] >= 1.0 for w in WHEELS], axis=0) & (run["v_mps"] > 0)
    return int(np.flatnonzero(lk)[0])


def _energy(run) -> np.ndarray:
    spin = (model.SPIN_INERTIA_FRONT_KGM2 * (run["omega_fl"] ** 2 + run["omega_fr"] ** 2)
            + model.REAR_SPIN_INERTIA_KGM2 * (run["omega_rl"] ** 2 + run["omega_rr"] ** 2))
    return 0.5 * MASS_KG * run["v_mps"] ** 2 + 0.5 * spin


@pytest.fixture(scope="module")
def slide():
    return simulate_case(SLIDE)


@pytest.fixture(scope="module")
def ebs80():
    return simulate_case(CASES["ebs80_mu12_axle"])


# --- tyre ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("curve", [TyreCurve(1.2, 0.12, 0.75), TyreCurve(1.4, 0.10, 0.7), TyreCurve(1.4, 0.08, 0.6, E=-0.5),
                                   TyreCurve(1.0, 0.15, 0.9), TyreCurve(0.8, 0.10, 0.8)])
def test_magic_formula_peaks_where_asked(curve):
    s = np.linspace(0.0, 1.0, 200001)
    mu = curve.mu(s)
    k = int(np.argmax(mu))
    assert s[k] == pytest.approx(curve.peak_slip, abs=2e-5)
    assert mu[k] == pytest.approx(curve.mu_peak, rel=1e-9)
    assert float(curve.mu(1.0)) / curve.mu_peak == pytest.approx(curve.locked_ratio, rel=1e-9)
    np.testing.assert_allclose(curve.mu(-s), -mu)  # odd: driving slip drives
    assert 0.6 <= curve.locked_ratio <= 0.9


def test_load_sensitivity_on_and_off():
    on, off = TyreCurve(1.4, 0.1, 0.7, load_sensitivity=0.12), TyreCurve(1.4, 0.1, 0.7)
    fz0 = model.NOMINAL_LOAD_N
    assert float(on.mu(0.1, 2 * fz0)) == pytest.approx(1.4 * (1 - 0.12), rel=1e-9)
    assert float(on.mu(0.1, fz0)) == pytest.approx(1.4, rel=1e-9)
    assert float(off.mu(0.1, 2 * fz0)) == pytest.approx(1.4, rel=1e-9)


# --- vehicle model ------------------------------------------------------------------------------

def test_locked_slide_stops_in_v_squared_over_2a(slide):
    """All four locked, no drag: the ground force is mu_locked m g whatever the load transfer."""
    k = _all_locked(slide)
    a = slide.metrics["mu_locked"] * G_MPS2
    v = slide["v_mps"][k]
    assert slide["t_s"][k] - SLIDE.trigger_s < 0.1  # locks within the brakes' lag
    assert slide.stop_distance_from_start_m - slide["x_m"][k] == pytest.approx(v**2 / (2 * a), rel=1e-6)
    assert slide.standstill_s - slide["t_s"][k] == pytest.approx(v / a, rel=1e-6)
    np.testing.assert_allclose(-slide["a_mps2"][k:][slide["v_mps"][k:] > 0], a, rtol=1e-9)
    # locked before 0.8 v0: the UN R13 MFDD is the sliding deceleration
    assert slide["v_mps"][k] > 0.8 * slide["v_mps"][0]
    assert slide.metrics["mfdd_mps2"] == pytest.approx(a, rel=1e-6)


def test_locked_slide_with_drag_follows_eq_2_3():
    """m v' = -(F + C v^2): distance m/(2C) ln((F + C v^2)/F), F = (mu_locked + f_roll) m g."""
    run = simulate_case(replace(SLIDE, resistance=True, speed_kmh=120.0))
    k = _all_locked(run)
    C = 0.5 * model.AIR_DENSITY_KGPM3 * model.DRAG_COEFFICIENT * model.FRONTAL_AREA_M2
    F = (run.metrics["mu_locked"] + model.ROLLING_RESISTANCE) * MASS_KG * G_MPS2
    v = run["v_mps"][k]
    expected = MASS_KG / (2 * C) * math.log((F + C * v**2) / F)
    assert run.stop_distance_from_start_m - run["x_m"][k] == pytest.approx(expected, rel=1e-6)
    # the drag matters here: the drag-free distance is over 3 % longer
    assert v**2 * MASS_KG / (2 * F) > 1.03 * expected


@pytest.mark.parametrize("name", ["ebs80_mu12_axle", "ebs120_coast_mu14_wheel", "ebs80_mu12_lowp_slowramp"])
def test_energy_balance(name):
    """Kinetic and spin energy lost = brake heat + drag and rolling + tyre slip - motor work."""
    run = simulate_case(CASES[name])
    lost = _energy(run)[0] - _energy(run)
    work = run["e_brake_j"] + run["e_resistance_j"] + run["e_slip_j"] - run["e_motor_j"]
    assert np.max(np.abs(lost - work)) < 1e-6 * _energy(run)[0]
    assert run["e_brake_j"][-1] > 0 and run["e_slip_j"][-1] > 0 and run["e_resistance_j"][-1] > 0


def test_standstill_holds(ebs80):
    after = ebs80["t_s"] > ebs80.standstill_s
    assert ebs80["t_s"][-1] - ebs80.standstill_s == pytest.approx(CASES["ebs80_mu12_axle"].after_stop_s, abs=1e-3)
    assert np.all(ebs80["v_mps"][after] == 0.0) and np.all(ebs80["a_mps2"][after] == 0.0)
    assert np.ptp(ebs80["x_m"][after]) == 0.0
    assert all(np.all(ebs80[f"omega_{w}"][after] == 0.0) for w in WHEELS)
    # the body springs back and settles
    pitch = ebs80["pitch_rad"]
    assert abs(pitch[-1]) < 0.1 * np.max(pitch)
    assert np.all(np.diff(ebs80["x_m"]) >= 0)


def test_steady_load_transfer_and_pitch(slide):
    """Constant deceleration, body settled: front axle load m g Lr/L + m D h/L (the anti
    geometry only shares the moment with the springs)."""
    k = _all_locked(slide)
    t = slide["t_s"]
    settled = (t > t[k] + 0.8) & (slide["v_mps"] > 0)
    assert settled.sum() > 100
    D = slide.metrics["mu_locked"] * G_MPS2
    front = slide["fz_fl"][settled] + slide["fz_fr"][settled]
    expected = MASS_KG * G_MPS2 * model.CG_TO_REAR_M / model.WHEELBASE_M + MASS_KG * D * model.CG_HEIGHT_M / model.WHEELBASE_M
    np.testing.assert_allclose(front, expected, rtol=2e-3)
    assert np.all(slide["pitch_rad"][settled] > 0)  # nose down
    np.testing.assert_allclose(slide["fz_fl"] + slide["fz_fr"] + slide["fz_rl"] + slide["fz_rr"], MASS_KG * G_MPS2, rtol=1e-12)


def test_integrator_converged(ebs80):
    fine = simulate_case(CASES["ebs80_mu12_axle"], dt_s=model.DT_S / 2, record_every=2 * model.RECORD_EVERY)
    for name in ("stopping_distance_m", "time_to_stop_s", "mfdd_mps2", "reaction_time_s", "mean_decel_mps2"):
        assert fine.metrics[name] == pytest.approx(ebs80.metrics[name], rel=1e-5, abs=1e-6), name


def test_truth_reaction_time_and_coast_down():
    run = simulate_case(CASES["ebs120_coast_mu12"])
    m, spec = run.metrics, CASES["ebs120_coast_mu12"]
    # the coast-down: about 0.94 m/s^2 of drag and rolling resistance at the trigger
    assert 0.85 < m["decel_at_trigger_mps2"] < 1.0
    assert spec.ebs_delay_s < m["reaction_time_s"] < spec.ebs_delay_s + spec.ramp_s + 3 * spec.hydraulic_tau_s
    assert m["initial_speed_kmh"] < spec.speed_kmh  # slowed while coasting
    assert m["mean_decel_mps2"] < m["peak_decel_mps2"]


def test_brake_layouts_differ_only_by_the_calipers():
    axle = simulate_case(replace(CASES["ebs80_mu14_wheel"], brake_layout="axle"))
    wheel = simulate_case(CASES["ebs80_mu14_wheel"])
    assert np.array_equal(axle["tb_fl"], axle["tb_fr"])
    assert not np.array_equal(wheel["tb_fl"], wheel["tb_fr"])
    k = np.searchsorted(wheel["t_s"], wheel.trigger_s + 0.4)
    assert wheel["tb_fl"][k] / wheel["tb_fr"][k] == pytest.approx(1.03 / 0.98, rel=1e-3)


# --- faults -------------------------------------------------------------------------------------

def test_faults_scale_bias_mounting_radius(ebs80):
    f = QUIET.with_(imu_scale=0.03, imu_bias_mps2=-0.3, imu_pitch_deg=2.0, radius_err=(0.02, -0.02, 0.01, 0.0))
    s = apply_faults(ebs80, f, 1)
    cruise = s["imu"].t_s < 1.5  # steady cruise: a = 0, the body at its (tiny) squat
    theta = ebs80["pitch_rad"][0] + math.radians(2.0)
    assert abs(ebs80["pitch_rad"][0]) < 1e-3 and np.ptp(ebs80["pitch_rad"][ebs80["t_s"] < 1.5]) < 1e-9
    np.testing.assert_allclose(s["imu"].values["ax"][cruise], 1.03 * -G_MPS2 * math.sin(theta) - 0.3, atol=1e-7)
    np.testing.assert_allclose(s["imu"].values["az"][cruise], 1.03 * G_MPS2 * math.cos(theta), atol=1e-7)
    # an IMU 0.3 m above the pitch axis adds 0.3 m x the pitch acceleration
    lever = apply_faults(ebs80, QUIET.with_(imu_height_m=0.3), 1)["imu"]
    plain = apply_faults(ebs80, QUIET, 1)["imu"]
    expected = plain.values["ax"] + 0.3 * np.interp(plain.t_s, ebs80["t_s"], ebs80["pitch_acc_radps2"])
    np.testing.assert_allclose(lever.values["ax"], expected, atol=1e-9)
    assert np.max(np.abs(lever.values["ax"] - plain.values["ax"])) > 0.1
    w = s["wheel"]
    v0 = CASES["ebs80_mu12_axle"].speed_kmh / 3.6
    np.testing.assert_allclose(w.values["fl"][w.t_s < 1.5], v0 / model.WHEEL_RADIUS_M / 1.02, atol=1e-9)
    np.testing.assert_allclose(w.values["fr"][w.t_s < 1.5], v0 / model.WHEEL_RADIUS_M / 0.98, atol=1e-9)


def test_faults_timing(ebs80):
    f = QUIET.with_(imu=Timing(500.0, latency_s=0.02, clock_offset_s=0.01), wheel=Timing(100.0, dropouts=2),
                    ebs=Timing(10.0, phase_s=0.03))
    s = apply_faults(ebs80, f, 3)
    # periodic EBS at 10 Hz, no message at the change
    np.testing.assert_allclose(np.diff(s["ebs"].t_s), 0.1, atol=1e-12)
    first = s["ebs"].t_s[np.argmax(s["ebs"].values["triggered"])]
    assert 0 <= first - ebs80.trigger_s < 0.1
    late = apply_faults(ebs80, QUIET.with_(ebs=Timing(10.0, after_trigger_s=0.001)), 3)["ebs"]
    first_late = late.t_s[np.argmax(late.values["triggered"])]
    assert first_late - ebs80.trigger_s == pytest.approx(0.001, abs=1e-9)
    # the IMU: stamp = measurement time + offset, value = the quantity 20 ms earlier
    t_meas = s["imu"].t_s - 0.01
    base = apply_faults(ebs80, QUIET, 3)["imu"]
    np.testing.assert_allclose(t_meas, base.t_s, atol=1e-12)
    np.testing.assert_allclose(s["imu"].values["ax"], np.interp(t_meas - 0.02, base.t_s, base.values["ax"]), atol=0.05)
    # a hall sensor's cut-off: 0 below 3 rad/s, the speed above
    cut = apply_faults(ebs80, QUIET.with_(wheel_cutoff_radps=3.0), 3)["wheel"].values["rl"]
    full = apply_faults(ebs80, QUIET, 3)["wheel"].values["rl"]
    assert np.array_equal(cut, np.where(full < 3.0, 0.0, full)) and np.any((full > 0) & (full < 3.0))
    # two 50 ms dropouts of the wheel speeds
    gaps = np.diff(s["wheel"].t_s)
    assert 1 <= int(np.sum(gaps > 0.015)) <= 2 and gaps.max() >= 0.05


def test_faults_seeded(ebs80):
    a, b, c = (apply_faults(ebs80, FaultSpec(), seed) for seed in (4, 4, 5))
    assert np.array_equal(a["imu"].values["ax"], b["imu"].values["ax"])
    assert not np.array_equal(a["imu"].values["ax"], c["imu"].values["ax"])


def test_matrix_levels():
    ci, full = matrix("ci"), matrix("full")
    assert 12 <= len(ci) <= 20 and len(full) > 300
    # every fault type of the issue appears in CI
    names = {f.name for _, f, _ in ci}
    for kind in ("imu_scale", "imu_bias", "imu_pitch", "imu_height", "radius", "latency", "rates", "jitter", "dropouts", "clock_offset",
                 "quantum", "ebs10hz", "corner"):
        assert any(kind in n for n in names), kind
    assert any(f.joint_order != WHEELS for _, f, _ in ci)
    assert {f.name for _, f, _ in full} == set(FAULTS)
    with pytest.raises(ValueError):
        matrix("huge")


# --- writers ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def case(tmp_path_factory):
    spec = CASES["ebs80_mu08_wet"]
    return make_case(spec, FAULTS["joint_order"].with_(name="joint_order_offset", pressure=Timing(500.0, quantum=0.1, clock_offset_s=0.003)),
                     7, tmp_path_factory.mktemp("bench"), keep_run=True)


def test_brakelab_format_round_trip(case):
    from brakelab.io.log_reader import read_log
    from brakelab.vehicle.model import Vehicle

    log = read_log(case.brakelab_log)
    assert log.source == "brakelab" and not log.warnings
    samples = apply_faults(case.run, case.faults, case.seed)
    assert set(log.signals) == {f"wheel_speed_{w}_radps" for w in WHEELS} | {
        "accel_x_mps2", "accel_z_mps2", "pitch_rate_radps", "brake_pressure_front_pa", "brake_pressure_rear_pa", "ebs_triggered"}
    np.testing.assert_allclose(log.signals["accel_x_mps2"].t_s, samples["imu"].t_s, atol=1e-9)
    np.testing.assert_allclose(log.signals["accel_x_mps2"].values, samples["imu"].values["ax"], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(log.signals["brake_pressure_rear_pa"].values, samples["pressure"].values["rear"] * 1e5, rtol=1e-11, atol=1e-6)
    np.testing.assert_allclose(log.signals["brake_pressure_rear_pa"].t_s, samples["pressure"].t_s, atol=1e-9)
    for w in WHEELS:
        np.testing.assert_allclose(log.signals[f"wheel_speed_{w}_radps"].values, samples["wheel"].values[w], rtol=1e-11, atol=1e-12)
    assert set(np.unique(log.signals["ebs_triggered"].values)) == {0.0, 1.0}
    assert "/truth/vehicle.v_mps" in log.truth  # validation only
    Vehicle.model_validate(log.metadata["vehicle"])
    assert log.metadata["truth_metrics"]["stopping_distance_m"] == pytest.approx(case.truth["stopping_distance_m"], rel=1e-11)


def test_ros2_bag_round_trip_with_reordered_joints(case):
    from brakelab.io.log_reader import read_log
    from brakelab.io.mapping import load_mapping
    from brakelab.io.vehicle_file import load_vehicle

    assert case.faults.joint_order != WHEELS
    log = read_log(case.ros_bag, load_mapping(case.mapping))
    assert log.source == "mapped" and not log.warnings
    samples = apply_faults(case.run, case.faults, case.seed)
    t0 = case.time_zero_s["ros2"]
    for w in WHEELS:  # each wheel where it belongs, whatever the name order
        sig = log.signals[f"wheel_speed_{w}_radps"]
        np.testing.assert_allclose(sig.values, samples["wheel"].values[w], rtol=1e-12)
        np.testing.assert_allclose(sig.t_s, samples["wheel"].t_s - t0, atol=2e-9)  # header stamps
    np.testing.assert_allclose(log.signals["accel_z_mps2"].values, samples["imu"].values["az"], rtol=1e-12)
    p = log.signals["brake_pressure_front_pa"]  # Float32 on the wire, log time = stamp + transport
    np.testing.assert_allclose(p.values, samples["pressure"].values["front"].astype(np.float32).astype(float) * 1e5, rtol=1e-12)
    np.testing.assert_allclose(p.t_s, samples["pressure"].t_s + 0.0005 - t0, atol=2e-9)
    load_vehicle(case.vehicle_file)


def test_both_formats_analysable(case):
    from independent.score import score_case

    for fmt in ("brakelab", "ros2"):
        s = score_case(case, fmt)
        assert s["event"] is not None, (fmt, s["warnings"])
        assert set(s["errors"]) >= {"stopping_distance_m", "mfdd_mps2", "time_to_stop_s", "mean_decel_mps2", "reaction_time_s"}
        assert s["event"]["initial_speed_kmh"] == pytest.approx(case.truth["initial_speed_kmh"], rel=0.05)


def test_logs_byte_identical(tmp_path):
    spec, f = CASES["ebs40_mu12"], FAULTS["jitter"]
    a, b = make_case(spec, f, 3, tmp_path / "a"), make_case(spec, f, 3, tmp_path / "b")
    for x, y in ((a.brakelab_log, b.brakelab_log), (a.ros_bag, b.ros_bag), (a.mapping, b.mapping), (a.vehicle_file, b.vehicle_file)):
        assert hashlib.sha256(x.read_bytes()).digest() == hashlib.sha256(y.read_bytes()).digest(), x.name


def test_bench_shares_no_code_with_brakelab_model_or_estimator():
    folder = Path(__file__).resolve().parent / "independent"
    for path in folder.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for n in names:
                if n.startswith("brakelab"):
                    assert path.name == "score.py", f"{path.name} imports {n}"
                    assert not n.startswith(("brakelab.physics", "brakelab.simulation")), f"{path.name} imports {n}"


def test_brakelab_analyse_reads_both_formats(case):
    """``brakelab analyse`` (the CLI) on the brakelab log and on the bag with its mapping and vehicle file."""
    import json

    from typer.testing import CliRunner

    from brakelab.cli.main import app

    runner = CliRunner()
    for args in ([str(case.brakelab_log)],
                 [str(case.ros_bag), "--mapping", str(case.mapping), "--vehicle", str(case.vehicle_file)]):
        result = runner.invoke(app, ["analyse", *args, "--format", "json"])
        assert result.exit_code == 0, result.output
        doc = json.loads(result.output)
        assert len(doc["events"]) == 1 and doc["events"][0]["trigger"] == "ebs", args


def test_make_case_reuses_only_the_same_case(tmp_path):
    spec, f = CASES["ebs40_mu12"], FAULTS["nominal"]
    a = make_case(spec, f, 3, tmp_path)
    stamp = a.brakelab_log.stat().st_mtime_ns
    b = make_case(spec, f, 3, tmp_path, reuse=True)
    assert b.brakelab_log.stat().st_mtime_ns == stamp and b.truth == a.truth
    c = make_case(spec, f.with_(imu_scale=0.01), 3, tmp_path, reuse=True)  # same name, other faults: remade
    assert c.brakelab_log.stat().st_mtime_ns != stamp and c.truth == a.truth


# --- scoring (the bench's own rules, on plain rows) ---------------------------------------------

def _row(name, fmt="ros2", sd=0.0, mfdd=0.0, tstop=0.0, mdec=0.0, react=0.0, allow=0.02, mu=None, verdicts=(), event=True):
    mu = mu or {"observable": True, "rel_err": 0.0, "z": 0.0}
    return {"case": name, "format": fmt, "errors": {"stopping_distance_m": sd, "mfdd_mps2": mfdd, "time_to_stop_s": tstop,
                                                    "mean_decel_mps2": mdec, "reaction_time_s": react},
            "reaction_allowance_s": allow, "mu": mu, "verdicts": list(verdicts), "event": {} if event else None}


def test_worst_case_picks_the_worst_and_judges_it():
    from independent.score import worst_case

    rows = [_row("a", sd=0.010, react=0.015, allow=0.02), _row("b", sd=-0.016, react=0.025, allow=0.06),
            _row("c", mdec=0.019, react=-0.021, allow=0.02, mu={"observable": False, "rel_err": 0.03, "z": None})]
    w = {x["quantity"]: x for x in worst_case(rows)}
    assert w["stopping distance"]["where"] == "b [ros2]" and not w["stopping distance"]["ok"]  # |-1.6 %| > 1.5 %
    assert w["mean deceleration"]["ok"] and w["mean deceleration"]["value"] == pytest.approx(0.019)
    # reaction time against each log's own allowance: c misses by 1 ms, b is inside its 60 ms
    assert w["reaction time"]["where"] == "c [ros2]" and not w["reaction time"]["ok"]
    assert not w["peak mu, not observable (1 logs)"]["ok"]  # bound 3 % above the truth
    assert w["peak mu, observable (2 logs)"]["ok"]
    # a quantity a log does not produce counts against the target
    rows[0]["errors"]["mfdd_mps2"] = None
    assert not {x["quantity"]: x for x in worst_case(rows)}["MFDD"]["ok"]
    assert not {x["quantity"]: x for x in worst_case(rows + [_row("d", event=False)])}["logs analysed (an event found)"]["ok"]


def test_verdicts_may_differ_from_the_truth_only_within_the_reported_uncertainty():
    from independent.score import judge_verdicts

    truth = {"initial_speed_kmh": 80.0, "mean_decel_mps2": 10.1, "reaction_time_s": 0.1}

    def judge(value, std=None):
        metrics = {"mean_decel_mps2": value, "reaction_time_s": 0.1}
        if std is not None:
            metrics["mean_decel_mps2_std"] = std
        return next(v for v in judge_verdicts(metrics, {}, truth) if v["metric"] == "mean_decel_mps2")

    assert judge(10.3)["ok"] and judge(10.3)["status"] == "pass"
    assert not judge(9.9)["ok"]                      # fail on a true pass, no uncertainty given
    v = judge(9.9, std=0.2)                          # marginal, the truth within 2 std of the limit
    assert v["status"] == "marginal" and v["ok"]
    assert not judge(9.0, std=0.01)["ok"]            # confidently wrong
    # the 40 km/h stopping-distance criterion is judged only at 40 km/h
    assert "stopping_distance_m" not in {v["metric"] for v in judge_verdicts({"stopping_distance_m": 9.0}, {}, truth | {"stopping_distance_m": 9.5})}
    assert "stopping_distance_m" in {v["metric"] for v in judge_verdicts(
        {"stopping_distance_m": 9.0}, {}, {"initial_speed_kmh": 40.0, "stopping_distance_m": 9.5})}
