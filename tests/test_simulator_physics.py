"""The simulator against the seed's closed forms, conservation of energy and fenice.md's numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics.closed_form import (lockup_decel, stopping_distance_constant_decel, stopping_distance_with_drag,
                                          time_to_stop_constant_decel)
from brakelab.simulation.engine import simulate
from brakelab.vehicle.derived import rear_wheel_inertia
from brakelab.simulation.scenario import Scenario
from brakelab.units import G_MPS2, kmh_to_mps

# The idealisation of eq. 2.2/2.3: no rolling or driveline drag, a near-instant hydraulic lag, an
# ideal Coulomb brake (the 1 rad/s regularised sign stretches the last 0.2 m/s of a stop by ~50 ms).
IDEAL = {
    "aero.drag_coefficient": 0.0, "wheels.rolling_resistance_coefficient": 0.0,
    "motor.driveline_drag_torque_nm": 0.0, "motor.driveline_viscous_nms": 0.0,
    "brakes.actuation_time_constant_s": 1e-4, "brakes.pad_friction_speed_coefficient_spm": 0.0,
    "brakes.regular_sign_scale_radps": 0.01,
}


def effective_mass(vehicle) -> float:
    """M + sum I_w / r^2 (wheels and reflected rotors) [kg]."""
    w = vehicle.wheels
    return (vehicle.chassis.mass_kg + 2 * w.spin_inertia_front_kgm2 / w.rolling_radius_front_m**2
            + 2 * rear_wheel_inertia(vehicle) / w.rolling_radius_rear_m**2)


def demand_stop(vehicle, decel_request, speed_kmh=80.0, **kw):
    """A friction-only stop on a constant deceleration request from t = 0."""
    scenario = Scenario(manoeuvre="demand", initial_speed_kmh=speed_kmh, trigger_time_s=0.0, tractive_system_on=False,
                        demand_profile=[{"t_s": 0.0, "value": decel_request}], hold_time_s=0.2, **kw)
    return simulate(vehicle, scenario)


def test_constant_deceleration_matches_eq_2_2():
    vehicle = load_vehicle("fenice", IDEAL)
    result = demand_stop(vehicle, 6.0)
    v0 = kmh_to_mps(80.0)
    assert result.metrics["stopping_distance_m"] == pytest.approx(stopping_distance_constant_decel(v0, 6.0), rel=0.005)
    assert result.metrics["time_to_stop_s"] == pytest.approx(time_to_stop_constant_decel(v0, 6.0), rel=0.005)


def test_constant_brake_force_with_drag_matches_eq_2_3():
    vehicle = load_vehicle("fenice", IDEAL | {"aero.drag_coefficient": 0.36})
    scen = Scenario(manoeuvre="pedal", initial_speed_kmh=110.0, trigger_time_s=0.0, tractive_system_on=False,
                    pedal_profile=[{"t_s": 0.0, "value": 0.06}], hold_time_s=0.2)
    result = simulate(vehicle, scen)
    torque = result["brake_torque_nm"]
    rolling = result["omega_radps"][:, 0] > 5.0
    brake_force = float(np.median(torque[rolling].sum(axis=1))) / vehicle.wheels.rolling_radius_front_m
    assert np.ptp(torque[rolling][10:].sum(axis=1)) < 1e-6 * brake_force  # a constant brake force
    a = vehicle.aero
    drag_factor = 0.5 * a.air_density_kgpm3 * a.drag_coefficient * a.frontal_area_m2
    # eq. 2.3 with the rotating inertia in the mass: M_eff dv/dt = -(F_b + C v^2)
    expected = stopping_distance_with_drag(effective_mass(vehicle), drag_factor, brake_force, kmh_to_mps(110.0))
    without_drag = stopping_distance_constant_decel(kmh_to_mps(110.0), brake_force / effective_mass(vehicle))
    assert result.metrics["stopping_distance_m"] == pytest.approx(expected, rel=0.01)
    assert expected < 0.97 * without_drag  # drag matters at this speed: the test would see it missing


def _steady_decel(result) -> float:
    t = result.t_s
    a = -result["a_mps2"]
    window = (t > 0.5) & (t < 0.5 + 2.0)
    return float(np.mean(a[window]))


@pytest.mark.parametrize("light_wheels", [True, False])
def test_four_percent_grade_adds_four_hundredths_of_g(light_wheels):
    over = IDEAL | ({"wheels.spin_inertia_front_kgm2": 0.03, "wheels.spin_inertia_rear_kgm2": 0.03,
                     "motor.rotor_inertia_kgm2": 0.0} if light_wheels else {})
    vehicle = load_vehicle("fenice", over)
    flat = _steady_decel(demand_stop(vehicle, 5.0))
    uphill = _steady_decel(demand_stop(vehicle, 5.0, grade_pct=4.0))
    delta_g = (uphill - flat) / G_MPS2
    if light_wheels:  # rotating mass 3 kg of 280
        assert delta_g == pytest.approx(0.04, rel=0.02)  # seed: a 4 % grade is about 0.04 g
    else:  # the grade acts on M, the wheels and rotors resist as extra mass
        exact = math.sin(math.atan(0.04)) * vehicle.chassis.mass_kg / effective_mass(vehicle)
        assert delta_g == pytest.approx(exact, rel=0.01)


ENERGY_CASES = {
    "ebs locked, dry": dict(manoeuvre="ebs", initial_speed_kmh=80),
    "ebs, wet, ABS": dict(manoeuvre="ebs", initial_speed_kmh=60, surface="wet", abs=True),
    "series regen, 4 % downhill": dict(manoeuvre="demand", strategy="series", initial_speed_kmh=70, grade_pct=-4,
                                       demand_profile=[{"t_s": 0, "value": 0}, {"t_s": 0.5, "value": 4.0}]),
    "parallel, aero kit": dict(manoeuvre="demand", strategy="parallel", initial_speed_kmh=90),
    "pedal, wet patch": dict(manoeuvre="pedal", strategy="series", initial_speed_kmh=50,
                             surface_changes=[{"from_x_m": 20.0, "surface": "wet"}]),
    "coast one-pedal": dict(manoeuvre="coast", strategy="one-pedal", initial_speed_kmh=40, max_duration_s=20),
}


@pytest.mark.parametrize("case", list(ENERGY_CASES))
def test_energy_is_conserved(case):
    over = {"aero.aero_kit": True} if "aero" in case else {}
    result = simulate(load_vehicle("fenice", over), Scenario(**ENERGY_CASES[case]))
    e = result.channels
    stored = e["e_kinetic_j"] + e["e_rotational_j"]
    spent = (e["e_friction_j"] + e["e_regen_mech_j"] + e["e_drag_j"] + e["e_rolling_j"] + e["e_grade_j"]
             + e["e_slip_j"] + e["e_driveline_j"] - e["e_drive_j"])
    total = stored + spent
    initial = stored[0] + spent[0]
    assert np.max(np.abs(total - initial)) <= 1e-9 * initial  # mid-step speeds: round-off
    # and the accumulator books: terminal energy = chemical + losses + RC element
    term = e["e_battery_terminal_j"][-1]
    assert term == pytest.approx(e["e_battery_chem_j"][-1] + e["e_battery_loss_j"][-1]
                                 + e["e_battery_polarisation_j"][-1], rel=1e-9, abs=1e-6)


@pytest.mark.parametrize("case", list(ENERGY_CASES))
def test_energy_sinks_of_a_stop_sum_to_100_percent(case):
    from brakelab.simulation.truth_metrics import ENERGY_SINKS

    over = {"aero.aero_kit": True} if "aero" in case else {}
    m = simulate(load_vehicle("fenice", over), Scenario(**ENERGY_CASES[case])).metrics
    shares = {key: m[f"energy_sink_{key}_share"] for key, _ in ENERGY_SINKS}
    assert sum(shares.values()) == pytest.approx(1.0, abs=1e-9)
    assert min(shares.values()) >= -1e-9
    sources = m["energy_absorbed_j"] + m["energy_drive_j"] + m["energy_gravity_j"]
    assert m["energy_sources_j"] == pytest.approx(sources, rel=1e-12)
    if case == "ebs locked, dry":  # locked tyres dissipate most of it, not the brakes
        assert shares["tyre_slip"] > 0.6 and shares["friction"] < 0.35
    if "ABS" in case:  # a tyre held near the peak slips little: the brakes take most
        assert shares["friction"] > 0.7


def test_regenerated_energy_reaches_the_accumulator_after_losses():
    vehicle = load_vehicle("fenice")
    scen = Scenario(manoeuvre="demand", strategy="series", initial_speed_kmh=70, trigger_time_s=0.0,
                    demand_profile=[{"t_s": 0, "value": 3.0}])
    e = simulate(vehicle, scen).channels
    mech = e["e_regen_mech_j"][-1]
    assert mech > 5000.0  # a real regen stop
    eff = vehicle.motor.efficiency * vehicle.motor.gearbox_efficiency
    assert e["e_regen_elec_j"][-1] == pytest.approx(eff * mech, rel=0.005)
    # no cruise: what the motors drew is the tail of the cruise torque at t = 0
    drive = e["e_drive_j"][-1]
    assert drive < 0.002 * mech
    drawn = drive / eff
    assert e["e_battery_terminal_j"][-1] == pytest.approx(e["e_regen_elec_j"][-1] - drawn, rel=0.005)
    assert e["e_battery_chem_j"][-1] > 0.0  # charged
    assert e["soc"][-1] > e["soc"][0]


LIGHT_WHEELS = {"wheels.spin_inertia_front_kgm2": 0.03, "wheels.spin_inertia_rear_kgm2": 0.03,
                "motor.rotor_inertia_kgm2": 0.0}


def _limit_run(balance: float, light_wheels: bool = True):
    """A slow ramp of the braking demand; first record at which each wheel uses its peak friction."""
    over = {"brakes.balance_front": balance, "brakes.prop_valve_enabled": False, "aero.drag_coefficient": 0.0,
            "tyre.load_sensitivity": 0.0} | (LIGHT_WHEELS if light_wheels else {})
    vehicle = load_vehicle("fenice", over)
    scen = Scenario(manoeuvre="demand", initial_speed_kmh=110, trigger_time_s=0.2, tractive_system_on=False,
                    demand_profile=[{"t_s": 0, "value": 0}, {"t_s": 4.0, "value": 22.0}])
    r = simulate(vehicle, scen)
    used = r["fx_n"] / np.maximum(r["fz_n"], 1.0)
    at_limit = used >= 0.995 * r["mu_peak"]
    first = [int(np.argmax(at_limit[:, i])) if at_limit[:, i].any() else None for i in range(4)]
    return vehicle, r, first


def test_fenice_balance_locks_fronts_first_at_16_2():
    # fenice.md: quasi-static load transfer, F = T/r (eq. 2.11: wheel inertia neglected)
    vehicle, r, first = _limit_run(0.74)
    assert first[0] is not None and first[1] is not None
    assert first[2] is None or first[0] < first[2]
    expected, axle = lockup_decel(1.8, 0.74, 1.53, 0.857, 0.221)
    assert axle == "front" and expected == pytest.approx(16.2, abs=0.1)  # fenice.md worked number
    assert -r["a_mps2"][first[0]] == pytest.approx(expected, rel=0.03)


def test_rotor_inertia_shifts_the_effective_balance_forward():
    # eq. 2.10: the rear wheels spend part of their torque stopping the motor rotors (0.27 kg m^2 each),
    # so the ground force share of the fronts is above the 0.74 torque share and they lock earlier
    vehicle, r, first = _limit_run(0.74, light_wheels=False)
    decel = -r["a_mps2"][first[0]]
    wz = vehicle.wheels
    i_r = rear_wheel_inertia(vehicle)
    m = vehicle.chassis.mass_kg
    # at deceleration D the total torque asked is m D r; front force 0.74 m D - 2 I_f D/r^2, rear likewise
    front = 0.74 * m - 2 * wz.spin_inertia_front_kgm2 / wz.rolling_radius_front_m**2
    rear = 0.26 * m - 2 * i_r / wz.rolling_radius_rear_m**2
    share = front / (front + rear)
    expected, _ = lockup_decel(1.8, share, 1.53, 0.857, 0.221)
    assert expected < 15.5
    assert decel == pytest.approx(expected, rel=0.03)


def test_balance_below_ideal_locks_rears_first():
    _, r, first = _limit_run(0.66)
    assert first[2] is not None and (first[0] is None or first[2] < first[0])


def test_wet_patch_changes_friction_along_the_track():
    vehicle = load_vehicle("fenice")
    r = simulate(vehicle, Scenario(manoeuvre="demand", initial_speed_kmh=60, trigger_time_s=0.0,
                                   demand_profile=[{"t_s": 0.0, "value": 3.0}],
                                   surface_changes=[{"from_x_m": 20.0, "surface": "wet"}]))
    x = r["x_m"]
    mu = r["mu_surface_peak"]
    assert np.all(mu[x < 19.9] == pytest.approx(1.80, abs=0.01))
    assert np.all(mu[x > 20.1] == pytest.approx(1.09, abs=0.01))
    # the front axle (Lf ahead of the CoG) reaches the patch first, the rear axle Lr after
    k_front = int(np.argmax(r["mu_peak"][:, 0] < 1.4))
    k_rear = int(np.argmax(r["mu_peak"][:, 2] < 1.4))
    assert x[k_front] == pytest.approx(20.0 - vehicle.chassis.cg_to_front_axle_m, abs=0.05)
    assert x[k_rear] == pytest.approx(20.0 + vehicle.chassis.cg_to_rear_axle_m, abs=0.05)


def test_fsae_brake_test_locks_all_four_wheels_on_dry():
    # IN.14.3: mechanical brakes only, tractive system off
    r = simulate(load_vehicle("fenice"), Scenario(manoeuvre="ebs", initial_speed_kmh=50, tractive_system_on=False))
    assert r.metrics["all_wheels_locked"]
    assert r.metrics["lockup_order"][:2] == ["fl", "fr"]


def test_regen_is_bounded_by_the_accumulator_charge_current():
    vehicle = load_vehicle("fenice")
    scen = Scenario(manoeuvre="demand", strategy="series", initial_speed_kmh=80, trigger_time_s=0.3,
                    demand_profile=[{"t_s": 0, "value": 6.0}])
    r = simulate(vehicle, scen)
    i = r["battery_current_a"]
    assert i.min() >= -24.0 * 1.01  # 6 A per cell, 4 in parallel
    braking = r["phase"] == 1
    v = r["v_mps"]
    near_80 = braking & (v > kmh_to_mps(75)) & (v < kmh_to_mps(79))
    regen_force = r["regen_torque_wheel_nm"][near_80].sum(axis=1) / vehicle.wheels.rolling_radius_rear_m
    # fenice.md: about 10 kW / 22 m/s = 450 N, 1.6 m/s^2 at 80 km/h
    assert np.median(regen_force) == pytest.approx(450.0, rel=0.15)
    # no regeneration below 5 km/h (EV.3.3.3)
    slow = v < kmh_to_mps(5.0)
    assert np.all(r["regen_torque_wheel_nm"][slow & braking] < 1e-6)


def test_series_blending_fades_regen_out_without_a_dip():
    vehicle = load_vehicle("fenice")
    scen = Scenario(manoeuvre="demand", strategy="series", initial_speed_kmh=30, trigger_time_s=0.3,
                    demand_profile=[{"t_s": 0, "value": 0.0}, {"t_s": 0.3, "value": 3.0}])
    r = simulate(vehicle, scen)
    v = r["v_mps"]
    fade = (r["phase"] == 1) & (v > kmh_to_mps(4.0)) & (v < kmh_to_mps(14.0))
    decel = -r["a_mps2"][fade]
    assert r["regen_torque_wheel_nm"][fade].max() > 10.0  # regen was really there and faded out
    assert decel.min() > 0.9 * 3.0  # the planner's request, within 10 % while regen hands over


@pytest.mark.parametrize("surface", ["dry", "wet", "asphalt_wet"])
def test_abs_keeps_wheels_from_locking(surface):
    vehicle = load_vehicle("fenice")
    r_abs = simulate(vehicle, Scenario(manoeuvre="ebs", initial_speed_kmh=80, abs=True, surface=surface))
    r_lock = simulate(vehicle, Scenario(manoeuvre="ebs", initial_speed_kmh=80, surface=surface))
    assert r_abs["abs_active"][:, 0].any() and r_abs["abs_active"][:, 1].any()
    for w in ("fl", "fr", "rl", "rr"):  # locked only below the ABS's 10 km/h hand-over, if at all
        assert r_abs.metrics[f"lockup_duration_s_{w}"] < 0.3 * max(r_lock.metrics[f"lockup_duration_s_{w}"], 0.2)
    # the slip is held below the peak: shorter than locked on every surface (targets: test_simulator_abs)
    assert r_abs.metrics["stopping_distance_m"] < 0.95 * r_lock.metrics["stopping_distance_m"]


def test_repeated_stops_heat_the_discs_and_fade_the_brakes():
    vehicle = load_vehicle("fenice")
    scen = Scenario(manoeuvre="demand", initial_speed_kmh=70, release_speed_kmh=45, stops=30, cool_down_s=3.0,
                    max_duration_s=900, demand_profile=[{"t_s": 0, "value": 0.0}, {"t_s": 0.2, "value": 0.5 * G_MPS2}])
    r = simulate(vehicle, scen)
    stops = r.metrics["stops"]
    assert len(stops) == 30
    temps = np.array([s["max_disc_temp_c"] for s in stops])
    decels = np.array([s["mean_decel_mps2"] for s in stops])
    assert np.all(np.diff(temps) > 0)  # the short cool-downs do not shed a stop's heat
    assert temps[-1] > vehicle.brakes.fade_onset_temperature_c  # it reached fade ...
    hot = temps > vehicle.brakes.fade_onset_temperature_c
    # ... and the same pressure then stops the car less hard
    assert decels[hot][-1] < decels[~hot].mean() - 0.03


def test_same_inputs_give_identical_results():
    vehicle = load_vehicle("fenice")
    scen = Scenario(manoeuvre="ebs", initial_speed_kmh=70, abs=True)
    a = simulate(vehicle, scen)
    b = simulate(vehicle, scen)
    for name in a.channels:
        assert np.array_equal(a.channels[name], b.channels[name]), name
    assert a.metrics == b.metrics


def test_imu_sees_gravity_through_grade_and_pitch():
    vehicle = load_vehicle("fenice")
    r = simulate(vehicle, Scenario(manoeuvre="demand", initial_speed_kmh=60, grade_pct=6.0, trigger_time_s=1.0,
                                   demand_profile=[{"t_s": 0, "value": 8.0}]))
    theta = math.atan(0.06)
    t = r.t_s
    cruise = (t > 0.5) & (t < 0.9)
    # cruising uphill: besides the car's own (small) acceleration the IMU reads the grade, g sin(theta)
    assert np.mean(r["imu_ax_mps2"][cruise] - r["a_mps2"][cruise]) == pytest.approx(G_MPS2 * math.sin(theta), rel=0.02)
    braking = (t > 1.6) & (r["v_mps"] > 3.0)
    pitch = r["pitch_rad"][braking]
    # steady braking: the chassis dives by the pitch gradient, the IMU tilts with it
    expected_pitch = math.radians(vehicle.chassis.pitch_gradient_deg_per_g) * 8.0 / G_MPS2
    assert np.median(pitch) == pytest.approx(expected_pitch, rel=0.1)
    a = r["a_mps2"][braking]
    fx = (a + G_MPS2 * math.sin(theta)) * np.cos(pitch) - G_MPS2 * math.cos(theta) * np.sin(pitch)
    assert np.allclose(r["imu_ax_mps2"][braking], fx)
    assert np.median(r["imu_ax_mps2"][braking] - a) < G_MPS2 * math.sin(theta) - 0.05  # pitch is visible


def test_series_keeps_the_overall_split_at_the_target():
    vehicle = load_vehicle("fenice", {"brakes.prop_valve_enabled": True})
    r = simulate(vehicle, Scenario(manoeuvre="demand", strategy="series", initial_speed_kmh=70,
                                   demand_profile=[{"t_s": 0, "value": 0}, {"t_s": 0.3, "value": 7.0}]))
    v = r["v_mps"]
    steady = (r["phase"] == 1) & (v > kmh_to_mps(20)) & (v < kmh_to_mps(60))
    front = r["brake_torque_nm"][steady][:, :2].sum(axis=1)
    rear = r["brake_torque_nm"][steady][:, 2:].sum(axis=1) + r["regen_torque_wheel_nm"][steady].sum(axis=1)
    assert r["regen_torque_wheel_nm"][steady].sum(axis=1).min() > 20.0  # regen is part of the rear share
    share = front / (front + rear)
    assert np.median(share) == pytest.approx(vehicle.brakes.balance_front, abs=0.01)


@pytest.mark.parametrize("surface", ["dry", "wet"])
def test_a_locked_stop_slides_on_to_standstill(surface):
    """An EBS stop whose wheels lock slides at the locked friction to standstill. The tyre's
    low-speed damper (it keeps a held car still) acted on the sliding patch below Vlow and pulled
    the last 1 m/s (from 0.97-0.98 m/s) up to the peak friction: the dry stop ended at 17.5
    m/s^2 for a sliding 14.9, the wet at 10.7 for 7.5, and the truth's `peak_decel_mps2` read that."""
    result = simulate(load_vehicle("fenice"), Scenario(surface=surface, initial_speed_kmh=40.0), seed=1)
    v = np.asarray(result.channels["v_mps"])
    decel = -np.asarray(result.channels["a_mps2"])
    sliding = decel[int(np.flatnonzero(v <= 2.0)[0])]
    tail = decel[(v > 0.1) & (v < 0.95) & (np.arange(v.size) > int(np.argmax(v <= 2.0)))]
    assert tail.size > 0
    assert np.max(tail) <= 1.01 * sliding
