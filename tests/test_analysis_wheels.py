"""Per-wheel torques, forces, loads and slip against closed forms (seed eq. 2.10, 2.12, 2.13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakelab.analysis.estimation import Grid, SpeedEstimate
from brakelab.analysis.wheels import Curve, axle_loads, transient_slip, wheel_estimate
from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics.closed_form import axle_loads as closed_axle_loads
from brakelab.physics.motion import drag_force
from brakelab.units import G_MPS2

VEH = load_vehicle("fenice")
DRY = Curve(1.872, 30.0, 0.35)
DT = 0.005


def _estimate(t, v, a) -> SpeedEstimate:
    n = len(t)
    z = np.zeros(n)
    return SpeedEstimate(t_s=t, v_mps=v, a_mps2=a, bias_mps2=z, v_std_mps=z, a_std_mps2=z, f_corr_mps2=a,
                         v_wheel_mps=v, wheel_used=np.zeros(n, bool), standstill=np.zeros(n, bool), imu_gain=1.0)


def _grid(t, omega, p_front, p_rear, motor=None) -> Grid:
    ch = {f"wheel_speed_{w}_radps": omega[:, i] for i, w in enumerate(("fl", "fr", "rl", "rr"))}
    ch["brake_pressure_front_pa"] = p_front
    ch["brake_pressure_rear_pa"] = p_rear
    if motor is not None:
        ch["motor_torque_rl_nm"] = ch["motor_torque_rr_nm"] = motor
    return Grid(t_s=t, dt_s=DT, channels=ch)


def test_fx_from_pressure_regen_and_wheel_deceleration_eq_2_10():
    t = np.arange(0.0, 1.0, DT)
    n = t.size
    alpha = -40.0  # every wheel decelerates at 40 rad/s^2 [rad/s^2]
    omega = np.column_stack([80.0 + alpha * t] * 4)
    p_f, p_r = np.full(n, 50e5), np.full(n, 20e5)
    motor = np.full(n, -10.0)  # regenerating 10 N m at each rear motor shaft
    v = omega[:, 0] * VEH.wheels.rolling_radius_front_m / 0.95  # 5 % slip
    we = wheel_estimate(_grid(t, omega, p_f, p_r, motor), _estimate(t, v, np.full(n, alpha * 0.203)), VEH, DRY)
    b, m, w = VEH.brakes, VEH.motor, VEH.wheels
    # caliper gain written out from the vehicle file (FENICE: 6.74 N m/bar)
    piston_area = b.caliper_pistons / 2 * math.pi * b.caliper_piston_diameter_m**2 / 4  # one side
    gain = 2 * b.pad_friction * piston_area * b.pad_effective_radius_m
    assert gain * 1e5 == pytest.approx(6.74, abs=0.01)
    k = n // 2
    om = omega[k, 0]
    pad = 1.0 - b.pad_friction_speed_coefficient_spm * om * b.pad_effective_radius_m
    sign = om / math.sqrt(om**2 + b.regular_sign_scale_radps**2)
    t_front = gain * 50e5 * pad * sign
    t_rear = min(gain * 20e5 * pad, b.max_torque_rear_nm) * sign
    regen = 10.0 * m.reduction_ratio / m.gearbox_efficiency  # the gearbox loss adds to the retarding torque
    drag = m.driveline_drag_torque_nm * sign + m.driveline_viscous_nms * om
    i_rear = w.spin_inertia_rear_kgm2 + m.rotor_inertia_kgm2 * m.reduction_ratio**2
    assert we.brake_torque_nm[k, 0] == pytest.approx(t_front, rel=1e-9)
    assert we.brake_torque_nm[k, 2] == pytest.approx(t_rear, rel=1e-9)
    assert we.fx_n[k, 0] == pytest.approx((t_front + w.spin_inertia_front_kgm2 * alpha) / w.rolling_radius_front_m, rel=1e-6)
    assert we.fx_n[k, 2] == pytest.approx((t_rear + regen + drag + i_rear * alpha) / w.rolling_radius_rear_m, rel=1e-6)
    assert we.fx_from_torque[k].all()


def test_front_torque_is_capped_at_its_limit():
    t = np.arange(0.0, 0.2, DT)
    omega = np.full((t.size, 4), 100.0)
    we = wheel_estimate(_grid(t, omega, np.full(t.size, 200e5), np.zeros(t.size)),
                        _estimate(t, np.full(t.size, 20.3), np.zeros(t.size)), VEH, DRY)
    assert np.allclose(we.brake_torque_nm[:, 0], VEH.brakes.max_torque_front_nm * 100 / math.sqrt(100**2 + 1))


def test_loads_follow_eq_2_13_with_the_estimated_deceleration():
    t = np.arange(0.0, 0.1, DT)
    v = np.full(t.size, 15.0)
    a = np.full(t.size, -12.0)
    loads, ground = axle_loads(_estimate(t, v, a), VEH)
    c, ae = VEH.chassis, VEH.aero
    drag = drag_force(15.0, ae.air_density_kgpm3, ae.drag_coefficient, ae.frontal_area_m2)
    # eq. 2.13's h/L W/g Dx with the ground braking force m D - drag as W/g Dx
    d_eff = (c.mass_kg * 12.0 - drag) / c.mass_kg
    front, rear = closed_axle_loads(c.mass_kg, c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m, d_eff)
    assert loads[0, 0] == pytest.approx(front)
    assert loads[0, 1] == pytest.approx(rear)
    assert loads[0].sum() == pytest.approx(c.mass_kg * G_MPS2)
    assert ground[0] == pytest.approx(c.mass_kg * 12.0 - drag)


def test_loads_take_the_pitching_moment_of_the_body_from_the_gyro():
    """The whole car's moment balance: a body pitching nose-down at theta'' takes I_yy theta''/L
    off the front axle (and puts it on the rear); a steady pitch rate moves no load; without a
    gyro, or with pitch_loads=False, the loads are eq. 2.13's."""
    t = np.arange(0.0, 0.3, DT)
    n = t.size
    v, a = np.full(n, 15.0), np.full(n, -12.0)
    est = _estimate(t, v, a)
    omega = np.full((n, 4), 15.0 / 0.203)
    thdd = 6.0  # rad/s^2 nose down, over the first half; a steady rate after
    q = np.where(t < 0.15, thdd * t, thdd * 0.15)
    grid = _grid(t, omega, np.full(n, 30e5), np.full(n, 10e5))
    grid.channels["pitch_rate_radps"] = q
    qs, _ = axle_loads(est, VEH)
    shift = VEH.chassis.pitch_inertia_kgm2 * thdd / VEH.chassis.wheelbase_m  # 352 N
    dyn = wheel_estimate(grid, est, VEH, DRY).axle_load_n
    k_acc, k_steady = n // 4, 3 * n // 4
    assert dyn[k_acc, 0] == pytest.approx(qs[k_acc, 0] - shift, rel=1e-6)
    assert dyn[k_acc, 1] == pytest.approx(qs[k_acc, 1] + shift, rel=1e-6)
    assert dyn[k_steady] == pytest.approx(qs[k_steady], rel=1e-9)
    assert np.allclose(dyn.sum(axis=1), qs.sum(axis=1))
    assert np.allclose(wheel_estimate(grid, est, VEH, DRY, pitch_loads=False).axle_load_n, qs)
    del grid.channels["pitch_rate_radps"]
    assert np.allclose(wheel_estimate(grid, est, VEH, DRY).axle_load_n, qs)


def test_transient_slip_settles_on_eq_2_12_and_lags_a_step():
    t = np.arange(0.0, 1.0, DT)
    v = np.full(t.size, 20.0)
    s_kin = np.where(t < 0.5, 0.0, 0.05)
    omega = np.column_stack([v * (1 - s_kin) / VEH.wheels.rolling_radius_front_m] * 4)
    kappa = transient_slip(v, omega, VEH, DRY, DT)
    assert kappa[-1, 0] == pytest.approx(0.05, abs=1e-4)
    step = np.flatnonzero(t >= 0.5)[0]
    # relaxation: sigma / V = 15 ms at low slip, so one step (5 ms) after it the state is well short
    assert 0.005 < kappa[step, 0] < 0.04


def test_held_wheels_take_their_force_from_the_vehicle_balance():
    t = np.arange(0.0, 0.5, DT)
    n = t.size
    omega = np.column_stack([np.zeros(n), np.zeros(n), np.full(n, 70.0), np.full(n, 70.0)])  # fronts held
    v = np.full(n, 15.0)
    a = np.full(n, -14.0)
    we = wheel_estimate(_grid(t, omega, np.full(n, 150e5), np.full(n, 10e5)), _estimate(t, v, a), VEH, DRY)
    assert not we.fx_from_torque[:, :2].any() and we.fx_from_torque[:, 2:].all()
    assert we.locked[:, :2].all() and not we.locked[:, 2:].any()
    k = n // 2
    total = we.total_ground_force_n[k]
    assert we.axle_force_n[k].sum() == pytest.approx(total)
    assert we.fx_n[k, 0] == pytest.approx((total - we.fx_n[k, 2] - we.fx_n[k, 3]) / 2)


def _slip_states_by_call(v, omega, radii, sigma0, c1, c2, c3, dt, substeps):
    """The recursion written with the two physics functions it inlines (the reference)."""
    from brakelab.physics.plain import relaxation_length, slip_state_step

    out = np.zeros((len(v), 4))
    h = dt / substeps
    for i in range(4):
        kap = (v[0] - omega[0, i] * radii[i]) / v[0] if v[0] > 0.1 else 0.0
        out[0, i] = kap
        for k in range(1, len(v)):
            for j in range(substeps):
                f = (j + 1) / substeps
                sig = relaxation_length(kap, sigma0, c1, c2, c3)
                kap = slip_state_step(kap, v[k - 1] + (v[k] - v[k - 1]) * f,
                                      omega[k - 1, i] + (omega[k, i] - omega[k - 1, i]) * f, radii[i], sig, h)
            out[k, i] = kap
    return out


@pytest.mark.parametrize("numba_loaded", [False, True])
def test_inlined_slip_recursion_is_bit_for_bit_the_physics_functions(numba_loaded, monkeypatch):
    """Both paths of the recursion: plain floats (``brakelab analyse``, no numba) and the kernel's
    numba compilation (a process that has numba loaded, as a campaign worker)."""
    import sys

    from brakelab.analysis.wheels import _slip_states

    if numba_loaded:
        import numba  # noqa: F401
    else:
        monkeypatch.delitem(sys.modules, "numba", raising=False)

    rng = np.random.default_rng(7)
    n = 400
    v = np.maximum(0.0, np.linspace(25.0, -1.0, n) + rng.normal(0, 0.3, n))
    radii = np.array([0.203, 0.203, 0.205, 0.205])
    # free rolling, then wheels that lock, spin up and chatter (slips across the whole curve)
    omega = (v[:, None] / radii) * np.clip(1.0 - np.abs(rng.normal(0, 0.4, (n, 4))), -0.2, 1.2)
    omega[n // 2:, 0] = 0.0
    for c in (DRY, Curve(1.1, 25.0, 0.45), Curve(0.9, 8.0, 0.0)):
        got = _slip_states(v, omega, radii, 0.3, c.c1, c.c2, c.c3, 0.002, 4)
        want = _slip_states_by_call(v, omega, radii, 0.3, c.c1, c.c2, c.c3, 0.002, 4)
        assert np.array_equal(got, want, equal_nan=True)



def test_loads_on_a_grade_read_from_the_imu_offset_less_its_declared_bias():
    """The offset b less the declared bias is g sin(grade) (beyond 3 of b's std): the loads are
    eq. 2.13 with W cos(grade) and the ground force m D - drag - m g sin(grade); within 3 std, or
    without a std, the road is level."""
    from dataclasses import replace

    from brakelab.analysis.wheels import road_grade

    t = np.arange(0.0, 0.1, DT)
    n = t.size
    bias = VEH.sensors.imu_accel.bias
    grade = math.atan(0.05)
    est = replace(_estimate(t, np.full(n, 15.0), np.full(n, -12.0)),
                  bias_mps2=np.full(n, bias + G_MPS2 * math.sin(grade)), bias_std_mps2=0.005)
    assert road_grade(est, VEH) == pytest.approx(grade, rel=1e-9)
    loads, ground = axle_loads(est, VEH)
    c, ae = VEH.chassis, VEH.aero
    drag = drag_force(15.0, ae.air_density_kgpm3, ae.drag_coefficient, ae.frontal_area_m2)
    assert ground[0] == pytest.approx(c.mass_kg * 12.0 - drag - c.mass_kg * G_MPS2 * math.sin(grade))
    w = c.mass_kg * G_MPS2 * math.cos(grade)
    lr = c.wheelbase_m - c.cg_to_front_axle_m
    assert loads[0, 0] == pytest.approx((w * lr + c.cg_height_m * ground[0]) / c.wheelbase_m)
    assert loads[0].sum() == pytest.approx(w)
    # an offset within 3 std of the declared bias, or one without a std: level
    assert road_grade(replace(est, bias_mps2=np.full(n, bias + 0.014)), VEH) == 0.0
    assert road_grade(replace(est, bias_std_mps2=float("nan")), VEH) == 0.0
    assert road_grade(replace(est, bias_mps2=np.full(n, bias + 0.016)), VEH) > 0.0


def test_uphill_stop_peak_friction_with_the_grade(tmp_path):
    """A 5 % uphill EBS stop of the simulator (quasi-static loads, its own logs): the peak read
    2.2 % high when the analysis took the road as level (held wheels' forces m g sin(grade) too
    large); with the grade from the offset it is within 1 % of the truth."""
    from brakelab.analysis.pipeline import analyse_log, truth_comparison, validation_vehicle
    from brakelab.api import write_run_log
    from brakelab.io.log_reader import read_log
    from brakelab.simulation.engine import simulate
    from brakelab.simulation.scenario import Scenario

    veh = validation_vehicle(VEH)
    log = read_log(write_run_log(simulate(veh, Scenario(grade_pct=5.0), seed=107), tmp_path / "uphill.mcap"))
    result = analyse_log(log)
    metrics, cmp = result.events[0].metrics, truth_comparison(result, log)[0]
    assert metrics["mu_observable"]
    assert abs(cmp["mu_peak_rel_err"]) < 0.01
    # the axle loads add up to W cos(grade), not W
    s = result.events[0].series
    total = (s["fz_front_n"] + s["fz_rear_n"]).to_numpy()
    assert float(np.median(total)) == pytest.approx(veh.chassis.mass_kg * G_MPS2 * math.cos(math.atan(0.05)), rel=2e-4)
