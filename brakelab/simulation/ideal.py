"""The ideal stop at peak friction of a vehicle and scenario: what a perfect ABS could do.

Definition (used by ``benchmarks/bench_abs.py`` and the ABS tests): after the same reaction
delay as the simulated stop (EBS: ``control.ebs_reaction_delay_s``; other manoeuvres: none), the
brakes build up through the same hydraulic lag (``brakes.actuation_time_constant_s``) towards the
same full caliper capacity (EBS master pressure through the balance bar and proportioning valve,
each wheel's torque limit), and from the instant that reaches the tyres' limit the car brakes at
peak friction on every wheel: each wheel's peak mu at its quasi-static load (load transfer and
load sensitivity, :func:`brakelab.physics.closed_form.peak_friction_force`). Drag and rolling
resistance act as in the simulator. The wheels' spin inertia only slows the build-up (the
capacity is divided by the effective mass); at the limit the tyre forces are what matter.
"""

from __future__ import annotations

from dataclasses import dataclass

from brakelab.physics.brakes import caliper_gain_nm_per_pa, proportioning_valve
from brakelab.physics.closed_form import ideal_stop_distance, peak_friction_force
from brakelab.physics.tyre import burckhardt_peak, resolve_surface
from brakelab.simulation.scenario import Scenario
from brakelab.units import G_MPS2, bar_to_pa, kmh_to_mps
from brakelab.vehicle.derived import rear_wheel_inertia
from brakelab.vehicle.model import Vehicle


@dataclass(frozen=True)
class IdealStop:
    distance_m: float
    peak_decel_mps2: float  # tyre forces at peak friction / M (without drag and rolling)
    capacity_decel_mps2: float  # full caliper capacity / effective mass
    delay_s: float
    mu_peak_nominal: float


def ideal_stop(vehicle: Vehicle, scenario: Scenario) -> IdealStop:
    """The ideal stop at peak friction for this car and scenario (flat road, the scenario's surface)."""
    c, w, b = vehicle.chassis, vehicle.wheels, vehicle.brakes
    mass = c.mass_kg + scenario.payload_kg
    sf = resolve_surface(scenario.surface)
    mu0 = burckhardt_peak(sf.c1, sf.c2, sf.c3)[1]
    rolling = w.rolling_resistance_coefficient * mass * G_MPS2
    force, _, _ = peak_friction_force(mu0, mass, c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m,
                                      vehicle.tyre.load_sensitivity, vehicle.tyre.nominal_load_n, rolling)
    gain = caliper_gain_nm_per_pa(b.caliper_piston_diameter_m, b.caliper_pistons, b.pad_effective_radius_m,
                                  b.pad_friction)
    p_max = bar_to_pa(b.max_line_pressure_bar)
    phi = b.balance_front
    p_f, p_r = (p_max, p_max * (1 - phi) / phi) if phi >= 0.5 else (p_max * phi / (1 - phi), p_max)
    if b.prop_valve_enabled:
        p_r = proportioning_valve(p_r, b.prop_valve_cut_torque_nm / gain, b.prop_valve_cut_factor)
    t_f = min(p_f * gain, b.max_torque_front_nm)
    t_r = min(p_r * gain, b.max_torque_rear_nm)
    m_eff = (mass + 2 * w.spin_inertia_front_kgm2 / w.rolling_radius_front_m**2
             + 2 * rear_wheel_inertia(vehicle) / w.rolling_radius_rear_m**2)
    cap = (2 * t_f / w.rolling_radius_front_m + 2 * t_r / w.rolling_radius_rear_m) / m_eff
    a = vehicle.aero
    cx = a.drag_coefficient_aero_kit if a.aero_kit else a.drag_coefficient
    drag = 0.5 * a.air_density_kgpm3 * cx * a.frontal_area_m2 / mass
    delay = vehicle.control.ebs_reaction_delay_s if scenario.manoeuvre == "ebs" else 0.0
    dist = ideal_stop_distance(kmh_to_mps(scenario.initial_speed_kmh), delay, b.actuation_time_constant_s, cap,
                               force / mass, drag, rolling / mass)
    return IdealStop(distance_m=dist, peak_decel_mps2=force / mass, capacity_decel_mps2=cap, delay_s=delay,
                     mu_peak_nominal=mu0)
