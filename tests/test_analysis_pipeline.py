"""analyse_log on real (simulated) logs: the vehicle it uses, missing channels, logs with nothing
to analyse, criteria, foreign (mapped) logs, determinism and random channel loss."""

from __future__ import annotations

import dataclasses
import json
import random

import numpy as np
import pytest

from brakelab.analysis.metrics import METRIC_NAMES
from brakelab.analysis.pipeline import analyse_log
from brakelab.api import write_run_log
from brakelab.criteria import Criterion
from brakelab.errors import BrakelabInputError
from brakelab.io.analysis_output import analysis_document
from brakelab.io.log_data import Signal
from brakelab.io.log_reader import read_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario

FENICE = load_vehicle("fenice")


@pytest.fixture(scope="module")
def regen_log(tmp_path_factory):
    """A demand stop with series regeneration, GNSS logged."""
    result = simulate(FENICE, Scenario(manoeuvre="demand", strategy="series", gnss=True), seed=7)
    return read_log(write_run_log(result, tmp_path_factory.mktemp("logs") / "regen.mcap"))


def _without(log, *names):
    return dataclasses.replace(log, signals={k: v for k, v in log.signals.items() if k not in names})


def test_every_metric_is_a_value_or_unavailable_with_a_reason(regen_log):
    (ev,) = analyse_log(regen_log).events
    assert set(ev.metrics) == set(METRIC_NAMES)
    for name, value in ev.metrics.items():
        assert value is not None or ev.unavailable.get(name), name
    assert ev.metrics["energy_regen_j"] > 0 and ev.metrics["stopped"] is True


@pytest.mark.parametrize("dropped, metric, words", [
    (("brake_pressure_front_pa", "brake_pressure_rear_pa"), "mu_peak_est", "pressure"),
    (("brake_pressure_front_pa", "brake_pressure_rear_pa"), "adhesion_utilisation_front", "pressure"),
    (("battery_voltage_v", "battery_current_a"), "energy_regen_j", "accumulator"),
    (("demand_decel_mps2", "pedal_travel", "ebs_triggered"), "reaction_time_s", "demand"),
    (("accel_x_mps2",), "stopping_distance_m", "IMU"),
])
def test_missing_channels_make_metrics_unavailable_with_the_reason(regen_log, dropped, metric, words):
    (ev,) = analyse_log(_without(regen_log, *dropped)).events
    assert ev.metrics[metric] is None
    assert words in ev.unavailable[metric]


def test_the_log_records_its_vehicle(tmp_path):
    heavy = FENICE.model_copy(update={"chassis": FENICE.chassis.model_copy(update={"mass_kg": 320.0})})
    log = read_log(write_run_log(simulate(heavy, Scenario(), seed=2), tmp_path / "heavy.mcap"))
    result = analyse_log(log, FENICE)
    assert result.vehicle.chassis.mass_kg == 320.0 and result.vehicle_source == "log metadata"
    assert any("instead of the one given" in w for w in result.warnings)
    # the kinetic energy uses the recorded mass (eq. 2.4)
    v0 = result.events[0].metrics["initial_speed_kmh"] / 3.6
    assert result.events[0].metrics["energy_kinetic_j"] == pytest.approx(0.5 * 320.0 * v0**2)


def test_a_mapped_log_needs_a_vehicle_and_then_gives_the_same_answers(regen_log):
    # a mapped log's latencies are its mapping's (latency_s per entry), applied by the reader:
    # the same log read through a mapping with the vehicle's latencies
    from brakelab.analysis.estimation import align_latency

    foreign = dataclasses.replace(regen_log, source="mapped", metadata={}, truth={},
                                  signals=align_latency(dict(regen_log.signals), FENICE))
    with pytest.raises(BrakelabInputError, match="vehicle"):
        analyse_log(foreign)
    a = analyse_log(regen_log).events[0].metrics
    b = analyse_log(foreign, FENICE).events[0].metrics
    # a log that brakelab's simulator did not make (no scenario in its metadata) is a real car's:
    # its normal loads take the body's pitching moment from the gyro, where the simulator's are
    # quasi-static (eq. 2.13). Only the metrics of the loads differ, and little on a gentle stop.
    loads = {k for k in a if k.startswith(("mu_", "adhesion_utilisation_", "braking_efficiency", "ideal_brake_balance"))}
    assert {k: v for k, v in a.items() if k not in loads} == {k: v for k, v in b.items() if k not in loads}
    differ = {k for k in loads if a[k] != b[k]}
    assert differ and differ <= loads
    for k in differ:
        assert b[k] == pytest.approx(a[k], rel=0.01), k


def test_criteria_are_judged_on_each_event(regen_log):
    criteria = {"stopping_distance_m": Criterion(max=60.0, source="test"),
                "mean_decel_mps2": Criterion(min=50.0),
                "mu_peak_std": Criterion(max=1.0)}
    result = analyse_log(regen_log, criteria=criteria)
    statuses = {v.metric: v.status for v in result.verdicts}
    assert statuses == {"stopping_distance_m": "pass", "mean_decel_mps2": "fail", "mu_peak_std": "pass"}
    assert result.passed is False


def test_analysis_is_deterministic(regen_log):
    one = json.dumps(analysis_document(analyse_log(regen_log)))
    two = json.dumps(analysis_document(analyse_log(regen_log)))
    assert one == two


def test_conformance_and_rosbag2_files_have_nothing_to_analyse(shared_data):
    files = sorted((shared_data / "mcap-conformance").rglob("*.mcap"))[::8]
    files += sorted((shared_data / "rosbag2").rglob("*.mcap"))
    assert len(files) > 60
    for path in files:
        result = analyse_log(read_log(path), FENICE)
        assert result.events == [] and result.rejected == []
        assert any(w.startswith("nothing to analyse") for w in result.warnings), (path, result.warnings)


def test_a_log_without_braking_says_so(regen_log):
    cruise = {k: Signal(v.t_s[v.t_s < 0.45], v.values[v.t_s < 0.45]) for k, v in regen_log.signals.items()}
    result = analyse_log(dataclasses.replace(regen_log, signals=cruise))
    assert result.events == [] and result.rejected == []
    assert any("no braking event" in w for w in result.warnings)


def test_random_channel_loss_and_truncation_never_raise(regen_log):
    """Seeded: drop channels, cut them short, put NaN in; the analysis reports, never raises."""
    rng = random.Random(4)
    names = sorted(regen_log.signals)
    for _ in range(40):
        signals = {}
        for name in (n for n in names if rng.random() > 0.3):
            sig = regen_log.signals[name]
            t0, t1 = (rng.uniform(-1.0, 2.0), rng.uniform(0.5, 5.0)) if rng.random() < 0.3 else (-1.0, 99.0)
            keep = (sig.t_s >= t0) & (sig.t_s <= t1)
            values = sig.values[keep].copy()
            if values.size and rng.random() < 0.2:
                values[rng.randrange(values.size)] = np.nan
            signals[name] = Signal(sig.t_s[keep], values)
        result = analyse_log(dataclasses.replace(regen_log, signals=signals), FENICE)
        json.dumps(analysis_document(result), allow_nan=False)
        for ev in result.events:
            assert all(v is not None or ev.unavailable.get(k) for k, v in ev.metrics.items()), \
                [k for k, v in ev.metrics.items() if v is None and not ev.unavailable.get(k)]


def test_a_standstill_inside_an_imu_dropout_carries_the_gap_in_its_instant():
    """The speed filter bridges an IMU dropout with the line across it, which puts the crossing of
    a standstill inside the gap in its middle: the instant's std holds the gap's span / sqrt 12."""
    from types import SimpleNamespace

    from brakelab.analysis.estimation import SpeedEstimate
    from brakelab.analysis.pipeline import _end_of_event

    t = np.arange(0.0, 2.0, 0.005)
    v = np.maximum(10.0 - 10.0 * t, 0.0)
    f = np.where(v > 0, -10.0, 0.0)
    n = t.size

    def est(f_corr):
        return SpeedEstimate(t_s=t, v_mps=v, a_mps2=np.where(v > 0, -10.0, 0.0), bias_mps2=np.zeros(n),
                             v_std_mps=np.full(n, 0.01), a_std_mps2=np.full(n, 0.05), f_corr_mps2=f_corr,
                             v_wheel_mps=np.full(n, np.nan), wheel_used=np.zeros(n, bool),
                             standstill=np.zeros(n, bool), imu_gain=1.0)

    ev = SimpleNamespace(t_release_s=1.9)
    still = np.zeros(n, bool)
    _, t_stop, stopped, std = _end_of_event(ev, est(f), 0, still)
    assert stopped and t_stop == pytest.approx(0.999, abs=0.002)
    assert std < 0.003
    gap = f.copy()
    gap[(t > 0.97) & (t < 1.03)] = np.nan  # a 60 ms dropout over the standstill
    _, t_gap, _, std_gap = _end_of_event(ev, est(gap), 0, still)
    assert t_gap == t_stop
    assert std_gap == pytest.approx(np.hypot(std, 0.065 / np.sqrt(12.0)), rel=0.1)
