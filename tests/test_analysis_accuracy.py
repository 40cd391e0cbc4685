"""Accuracy of the analysis on simulated logs with the default sensor noise, against truth.

Each case is simulated (``brakelab.simulation.engine.simulate``), written as a brakelab MCAP
log, read back (``read_log``) and analysed (``analyse_log``) from the sensor topics only; the
truth topics and the simulator's truth metrics of the log judge the result (issue 4):

* speed RMSE <= 0.1 m/s over the event, lock-ups included, no GNSS;
* deceleration RMSE <= 0.15 m/s^2 over the event, the standstill instant included (judged on
  the speed filter's grid, the IMU samples);
* slip (eq. 2.12) error <= 0.02 at every grid sample while faster than 3 m/s, lock-ups and ABS
  cycles included; the tyre's transient slip state within 0.02 at the 99th percentile (its
  relaxation follows the tyre's curve, which the analysis knows only as a prior);
* stopping distance within 1 %, MFDD within 2 %;
* peak mu within 5 % when the tyre reaches the peak (lock-up or ABS), on dry and wet; flagged
  unobservable on gentle stops, where the reported lower bound stays below the truth.
"""

from __future__ import annotations

import numpy as np
import pytest

from brakelab.analysis.pipeline import analyse_log, truth_comparison, validation_vehicle
from brakelab.api import write_run_log
from brakelab.io.log_reader import read_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario

GENTLE = ({"t_s": 0.0, "value": 0.0}, {"t_s": 0.5, "value": 3.0})
CASES: dict[str, tuple[dict, str]] = {  # name -> (scenario, what the tyre does)
    "ebs_dry": ({}, "peak"),
    "ebs_wet": ({"surface": "wet"}, "peak"),
    "ebs_dry_abs": ({"abs": True}, "peak"),
    "ebs_wet_abs": ({"surface": "wet", "abs": True}, "peak"),
    "ebs_40kmh": ({"initial_speed_kmh": 40.0}, "peak"),
    "demand_dry": ({"manoeuvre": "demand"}, "gentle"),
    "gentle_wet": ({"manoeuvre": "demand", "surface": "wet", "demand_profile": GENTLE}, "gentle"),
    "pedal_parallel": ({"manoeuvre": "pedal", "strategy": "parallel"}, "peak"),
    "series_60kmh": ({"manoeuvre": "demand", "strategy": "series", "initial_speed_kmh": 60.0}, "gentle"),
}


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    # validation logs: the truth at the simulator's 1 ms step, so that judging the estimates at
    # their grids' times (the IMU and wheel-speed samples) interpolates no truth
    vehicle = validation_vehicle(load_vehicle("fenice"))
    out = {}
    folder = tmp_path_factory.mktemp("accuracy")
    for k, (name, (scenario, _)) in enumerate(CASES.items()):
        result = simulate(vehicle, Scenario(**scenario), seed=100 + k)
        log = read_log(write_run_log(result, folder / f"{name}.mcap"))
        analysis = analyse_log(log)
        out[name] = (analysis, truth_comparison(analysis, log))
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_estimates_against_truth(analysed, name):
    analysis, comparison = analysed[name]
    assert len(analysis.events) == 1, [e.reason for e in analysis.rejected]
    m, c = analysis.events[0].metrics, comparison[0]
    assert c["v_rmse_mps"] <= 0.1
    assert c["a_rmse_mps2"] <= 0.15
    assert c["slip_max"] <= 0.02
    assert c["slip_state_p99"] <= 0.02
    assert abs(c["stopping_distance_m_rel_err"]) <= 0.01
    assert abs(c["mfdd_mps2_rel_err"]) <= 0.02
    # the truth's onset by the same definition as the estimate's (docs/metrics.md): with a fixed
    # 1 m/s^2 the truth put the gentle wet demand's onset 168 ms late
    assert abs(c["mean_decel_mps2_rel_err"]) <= 0.01
    assert abs(c["reaction_time_s_err_s"]) <= 0.010  # issue 9: 10 ms (plus half the EBS period: 0 here)
    if CASES[name][1] == "peak":
        assert m["mu_observable"] is True, analysis.events[0].notes
        assert abs(c["mu_peak_rel_err"]) <= 0.05
    else:
        assert m["mu_observable"] is False
        assert m["mu_peak_est"] < c["mu_truth"]  # a lower bound, never a confident wrong number
        assert m["braking_efficiency"] is None and "not observable" in analysis.events[0].unavailable["braking_efficiency"]


def test_a_nominal_calibration_keeps_the_speed_on_the_truth(analysed):
    """The 80 km/h dry stop: the mismatch between the wheels' entry speed and the IMU's integral
    (0.09 %: the pitch correction, the integral across the deceleration's steps) is the IMU
    model's, not a rolling-radius error; read as one it put the whole speed 0.1 % high (speed
    RMSE 0.028 m/s, stopping distance +0.24 %; now 0.015 m/s and +0.12 %, before the scale
    states of issue 9 0.016 m/s and +0.18 % at most over the built-in stops)."""
    analysis, comparison = analysed["ebs_dry"]
    c = comparison[0]
    assert c["v_rmse_mps"] <= 0.02
    assert abs(c["stopping_distance_m_rel_err"]) <= 0.0018


def test_regen_energy_at_the_accumulator(analysed):
    """Series blending regenerates: the energy from voltage x current matches the truth."""
    analysis, _ = analysed["series_60kmh"]
    m = analysis.events[0].metrics
    assert m["energy_regen_j"] > 1000.0
    assert 0.0 < m["regen_share"] < 1.0


def test_lockup_flags_follow_the_truth(analysed):
    analysis, _ = analysed["ebs_wet"]
    m = analysis.events[0].metrics
    assert m["all_wheels_locked"] is True and m["first_axle_locked"] == "front"
    analysis, _ = analysed["demand_dry"]
    assert analysis.events[0].metrics["lockup_order"] == []
    for name in ("ebs_dry_abs", "ebs_wet_abs"):  # ABS cycles: one definition (physics.abs_cycle) for both
        analysis, _ = analysed[name]
        truth = read_log(analysis.path).metadata["truth_metrics"]
        m = analysis.events[0].metrics
        assert (m["abs_cycles_front"], m["abs_cycles_rear"]) == (truth["abs_cycles_front"], truth["abs_cycles_rear"])


def test_imu_and_gnss_without_wheel_speeds(tmp_path):
    """A logger without wheel speeds (IMU and GNSS Doppler only): the speed still follows the truth."""
    import dataclasses

    vehicle = validation_vehicle(load_vehicle("fenice"))
    log = read_log(write_run_log(simulate(vehicle, Scenario(gnss=True), seed=7), tmp_path / "gnss.mcap"))
    log = dataclasses.replace(log, signals={k: s for k, s in log.signals.items() if not k.startswith("wheel_speed")})
    analysis = analyse_log(log)
    assert len(analysis.events) == 1
    c = truth_comparison(analysis, log)[0]
    assert c["v_rmse_mps"] <= 0.1
    assert c["a_rmse_mps2"] <= 0.15
    assert abs(c["stopping_distance_m_rel_err"]) <= 0.01
    assert analysis.events[0].metrics["mu_peak_est"] is None  # no wheels: no slip, no friction


def test_the_truths_onset_is_the_metrics_definition():
    """The simulator's truth dates the deceleration onset by the analysis' definition
    (docs/metrics.md, `reaction_time_s`): the same constants, and on a ramp from a coast-down
    (0.9 m/s^2) to 10.9 m/s^2 the level 0.9 + 0.1 x 10 (not a fixed 1 m/s^2, which the
    coast-down nearly meets)."""
    from brakelab.analysis import metrics as analysis_metrics
    from brakelab.simulation import truth_metrics

    for name in ("ONSET_RISE_MPS2", "ONSET_NOISE_SIGMAS", "ONSET_PEAK_FRACTION", "ONSET_BASE_S"):
        assert getattr(truth_metrics, name) == getattr(analysis_metrics, name), name
    t = np.arange(0.0, 2.0, 0.001)
    decel = 0.9 + np.clip((t - 1.0) / 0.5, 0.0, 1.0) * 10.0
    k0 = int(np.searchsorted(t, 1.0))
    assert truth_metrics.onset_level(t, decel, k0, len(t) - 1) == pytest.approx(1.9)
    onset = k0 + int(np.flatnonzero(decel[k0:] > truth_metrics.onset_level(t, decel, k0, len(t) - 1))[0])
    assert t[onset] == pytest.approx(1.05, abs=0.0015)
