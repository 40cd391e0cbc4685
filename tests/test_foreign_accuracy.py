"""brakelab on logs it did not write (issue 9): the independent bench's CI matrix
(``tests/independent``: a second car model sharing no code with brakelab, a sensor-fault matrix,
brakelab-format logs and ROS 2 bags) analysed from the sensor topics, judged against the
model's truth with the bench's scoring (``independent.score``).

Targets, worst case over the matrix: stopping distance 1.5 %, MFDD 2 %, time to stop 2 %, mean
deceleration 2 %, reaction time 10 ms + half the EBS period; peak mu observable within 5 % and
|err|/std <= 3 (99 %), never above 5; not observable: the bound never above the truth by more
than 2 %; a criterion's verdict as the truth's unless the truth lies within 2 std of the limit
(a marginal verdict, too close to call, honest: the truth within 3 std of the value).

What cannot be met, asserted as strict expected failures (so that a fix shows): timing the
analysis cannot know (a latency or clock offset the vehicle file does not declare; an EBS state
sampled at 10 Hz, whose trigger is known to +-50 ms only). The observed peak friction, once
5-12 % low (quasi-static loads on a pitching body), is now a test that passes.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from independent import make_case, matrix  # noqa: E402
from independent.score import (MU_BOUND_OVER, MU_REL_TARGET, MU_Z_MAX, MU_Z_P99, REL_TARGETS, SLOW_TRIGGER_HZ,  # noqa: E402
                               UNDECLARED_TIMING, score_case, timing_known)

from brakelab.criteria import KNOWN_METRICS  # noqa: E402

ROS_TOO = ("nominal", "imu_scale+1.5%", "joint_order", "corner_scale+3%_bias+0.3_radius-2%", "dropouts")


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    folder = tmp_path_factory.mktemp("foreign")
    out = []
    for spec, faults, seed in matrix("ci"):
        case = make_case(spec, faults, seed, folder)
        formats = ("brakelab", "ros2") if faults.name in ROS_TOO else ("brakelab",)
        for fmt in formats:
            out.append((faults, score_case(case, fmt)))
    return out


def test_every_log_gives_its_event_with_uncertainties(scored):
    for _, r in scored:
        assert r["event"] is not None, (r["case"], r["misses"])
        m = r["event"]
        for name in ("stopping_distance_m", "time_to_stop_s", "mean_decel_mps2", "mfdd_mps2", "reaction_time_s"):
            assert f"{name}_std" in KNOWN_METRICS
            assert m[f"{name}_std"] is not None and m[f"{name}_std"] > 0, (r["case"], name)


@pytest.mark.parametrize("name", ["mfdd_mps2", "mean_decel_mps2"])
def test_decelerations_within_target_everywhere(scored, name):
    worst = max(abs(r["errors"][name]) for _, r in scored)
    assert worst <= REL_TARGETS[name], worst


@pytest.mark.parametrize("name", ["stopping_distance_m", "time_to_stop_s"])
def test_distance_and_time_within_target_where_the_timing_is_known(scored, name):
    rows = [(f, r) for f, r in scored if timing_known(f)]
    assert len(rows) >= 15
    worst = max(abs(r["errors"][name]) for _, r in rows)
    assert worst <= REL_TARGETS[name], worst


def test_reaction_time_within_target_where_the_timing_is_known(scored):
    for f, r in scored:
        if f.name in UNDECLARED_TIMING:
            continue
        assert abs(r["errors"]["reaction_time_s"]) <= r["reaction_allowance_s"], (r["case"], r["errors"])


def test_a_slow_trigger_is_honest_about_itself(scored):
    """EBS at 10 Hz (alone or in the slow stack of the corner cases): the trigger is anywhere in a
    100 ms period. The distance and time errors
    may exceed the targets but stay within 3 of their reported standard uncertainties."""
    rows = [r for f, r in scored if f.ebs.rate_hz < SLOW_TRIGGER_HZ and f.name not in UNDECLARED_TIMING]
    assert len(rows) >= 3
    for r in rows:
        m = r["event"]
        for name in ("stopping_distance_m", "time_to_stop_s"):
            err_abs = r["errors"][name] * m[name] / (1.0 + r["errors"][name])  # estimate - truth
            assert abs(err_abs) <= 3.0 * m[f"{name}_std"], (r["case"], name, err_abs, m[f"{name}_std"])


@pytest.mark.xfail(strict=True, reason="a latency the mapping or vehicle file does not declare, common to the IMU, "
                                       "wheels and pressures, looks exactly like a later brake: 20 ms give a 40 km/h "
                                       "stopping distance +3.22 % (bag +3.15 %), time to stop +1.76 %, reaction +22.4 ms "
                                       "(measured; target 1.5 %)")
def test_undeclared_latency_would_need_declaring(scored):
    rows = [r for f, r in scored if f.name in UNDECLARED_TIMING]
    assert max(abs(r["errors"]["stopping_distance_m"]) for r in rows) <= REL_TARGETS["stopping_distance_m"]
    assert max(abs(r["errors"]["time_to_stop_s"]) for r in rows) <= REL_TARGETS["time_to_stop_s"]


def test_peak_friction_is_never_confidently_wrong(scored):
    """Observable: |error|/std never above 5. Not observable: the bound never above the truth
    by more than 2 % (the whole car's friction used: no tyre can use more than its peak)."""
    zs = []
    for _, r in scored:
        mu = r["mu"]
        if mu["observable"]:
            zs.append(mu["z"])
            assert mu["z"] <= MU_Z_MAX, (r["case"], mu)
        else:
            assert mu["rel_err"] <= MU_BOUND_OVER, (r["case"], mu)
    assert zs and all(math.isfinite(z) for z in zs)


def test_observed_peak_friction_within_5_percent(scored):
    """The loads follow the body's pitch (the gyro's pitching moment) and the peak comes from the
    samples around it (the bench's magic-formula tyre falls to its slide unlike brakelab's curve
    law): every observable peak within 5 %, |err|/std <= 3 for 99 % (was 5-12 % low, 3.9 sigma)."""
    obs = [r for _, r in scored if r["mu"]["observable"]]
    assert len(obs) >= 10
    assert max(abs(r["mu"]["rel_err"]) for r in obs) <= MU_REL_TARGET
    zs = sorted(r["mu"]["z"] for r in obs)
    assert zs[min(len(zs) - 1, math.ceil(0.99 * len(zs)) - 1)] <= MU_Z_P99


def test_verdicts_follow_the_truth_unless_it_is_within_the_uncertainty(scored):
    """A pass or a fail equals the truth's, unless the truth lies within 2 reported std of the
    limit. A marginal verdict (the limit within 2 std of the value: too close to call, a fail in
    CI unless the criterion says ``marginal: pass``) must be honest: the truth within 3 std of
    the value. (The bench's own count takes a marginal verdict on a truth farther from the limit
    as differing: a 10 Hz EBS state's reaction time 1.5 std off the truth can be marginal while
    the truth is 2.9 std from the limit.)"""
    judged = 0
    for _, r in scored:
        for v in r["verdicts"]:
            judged += 1
            limit = float(v["limit"].split()[1])
            near = v["std"] is not None and abs(v["truth"] - limit) <= 2.0 * v["std"]
            if v["status"] == "marginal":
                assert abs(v["value"] - v["truth"]) <= 3.0 * v["std"], (r["case"], v)
            else:
                assert v["status"] == v["truth_status"] or near, (r["case"], v)
    assert judged >= 30


def test_the_road_grade_on_the_independent_model(tmp_path):
    """The grade read from the IMU offset (``wheels.road_grade``), checked on the independent
    model (its own integrator on a road of +-5 %): read within 0.3 points, and the peak friction
    on the grade within 1 % of the same stop on a level road (the grade's effect removed; without
    the grade the downhill stop read 1.8 points lower)."""
    import dataclasses

    from independent import CASES, FaultSpec
    from independent.score import analyse

    import brakelab.analysis.wheels as wheels

    grades: list[float] = []
    read = wheels.road_grade

    def spy(est, vehicle, *args, **kwargs):
        grades.append(read(est, vehicle, *args, **kwargs))
        return grades[-1]

    mu = {}
    for pct in (0.0, 5.0, -5.0):
        spec = dataclasses.replace(CASES["ebs80_mu14_slide08"], name=f"grade{pct:+.0f}", grade_pct=pct)
        case = make_case(spec, FaultSpec(), 1, tmp_path)
        grades.clear()
        wheels.road_grade = spy
        try:
            result, _ = analyse(case, "brakelab")
        finally:
            wheels.road_grade = read
        sc = score_case(case, "brakelab", result)
        assert sc["mu"]["observable"], pct
        assert not [m for m in sc["misses"] if m in REL_TARGETS], (pct, sc["misses"])
        assert math.tan(grades[0]) * 100 == pytest.approx(pct, abs=0.3)
        mu[pct] = sc["mu"]["est"]
    assert mu[5.0] == pytest.approx(mu[0.0], rel=0.01)
    assert mu[-5.0] == pytest.approx(mu[0.0], rel=0.01)


def test_topics_that_end_apart_after_the_stop_are_not_damage(tmp_path):
    """A log's topics end at different times: their clocks and rates differ (the bench's clock
    offsets put the IMU +12 ms and the wheels -8 ms off, so the wheels end 20 ms before the
    IMU). On the 120 km/h coast-down every wheel locks, so only the speed filter finds the
    standstill, and the window ran on to the end of the data: the wheels' earlier end made every
    metric unavailable, "ends inside the event" (the full matrix's 4 logs without metrics). The
    metrics use the data up to the standstill and the zero-velocity updates after it only."""
    from independent import CASES, FAULTS

    case = make_case(CASES["ebs120_coast_mu12"], FAULTS["clock_offset"], 1, tmp_path)
    for fmt in ("brakelab", "ros2"):
        r = score_case(case, fmt)
        m = r["event"]
        for name in ("stopping_distance_m", "time_to_stop_s", "mean_decel_mps2", "mfdd_mps2", "reaction_time_s",
                     "stopped"):
            assert m.get(name) is not None, (fmt, name)
        assert abs(r["errors"]["stopping_distance_m"]) <= REL_TARGETS["stopping_distance_m"], (fmt, r["errors"])
        assert abs(r["errors"]["mfdd_mps2"]) <= REL_TARGETS["mfdd_mps2"], (fmt, r["errors"])
