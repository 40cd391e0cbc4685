"""Flatten a Vehicle and a Scenario into the numeric arrays the compiled engine reads (SI).

This is where the few non-SI vehicle values (rpm, km/h, bar, degC, deg/g) are converted, once.
Index constants name every slot; the engine imports them (numba treats them as constants).
"""

from __future__ import annotations

import math

import numpy as np

from brakelab.errors import BrakelabInputError
from brakelab.physics.brakes import caliper_gain_nm_per_pa
from brakelab.physics.motion import drag_force
from brakelab.physics.motor import tractive_force
from brakelab.physics.tyre import burckhardt_peak, resolve_surface
from brakelab.simulation.scenario import Scenario
from brakelab.units import G_MPS2, bar_to_pa, celsius_to_kelvin, kmh_to_mps, mps_to_kmh, rpm_to_radps
from brakelab.vehicle.derived import rear_wheel_inertia
from brakelab.vehicle.model import Vehicle

MANOEUVRES = {"ebs": 0, "demand": 1, "pedal": 2, "coast": 3}
STRATEGIES = {"friction": 0, "parallel": 1, "series": 2, "one-pedal": 3}
FAILURES = {"none": 0, "front": 1, "rear": 2}

_PARAM_NAMES = (
    "dt", "mass", "m_eff", "g", "grade", "wheelbase", "lf", "h", "rho", "cx", "area", "cz", "down_front",
    "f_r", "r_f", "r_r", "i_f", "i_r", "sigma0", "vlow", "load_sens", "fz_nom", "tyre_zeta",
    "pitch_grad", "pitch_wn", "pitch_zeta",
    "balance", "gain", "p_max", "tmax_f", "tmax_r", "tau_br", "valve_on", "valve_knee", "valve_factor",
    "disc_m_f", "disc_m_r", "disc_c", "heat_share", "cool0", "cool_v", "fade_on", "fade_full",
    "fade_loss", "pad_speed", "pad_radius", "ambient",
    "ratio", "eta_g", "mot_tmax", "mot_cut", "mot_wmax", "mot_pmax", "tau_mot", "eta_m", "regen_cut",
    "regen_fade", "dl_drag", "dl_visc",
    "ns", "np", "cap_ah", "cell_vmax", "cell_chg", "taper", "soc0",
    "ebs_delay", "abs_on", "abs_min_v", "abs_target", "abs_bw", "abs_rel", "abs_reapp", "abs_rel_rate", "abs_reapp_rate", "vref_decel",
    "par_frac", "op_decel", "pedal_regen", "series_ideal",
    "manoeuvre", "strategy", "v0", "trigger_t", "max_t", "hold_t", "release_v", "stops", "cool_down",
    "drive_accel", "failure", "tractive_on", "disc_t0", "record_every",
)
P = {name: i for i, name in enumerate(_PARAM_NAMES)}
N_PARAMS = len(_PARAM_NAMES)

# index constants for the engine (module globals, constants to numba)
globals().update({f"P_{name.upper()}": i for name, i in P.items()})


def surface_tables(scenario: Scenario) -> np.ndarray:
    """Rows (from_x_m, c1, c2, c3, c4, mu_peak) of the surfaces along the track, first from -inf."""
    rows = []
    segments = [(-math.inf, scenario.surface)] + [(c.from_x_m, c.surface) for c in scenario.surface_changes]
    for i, (x0, name) in enumerate(segments):
        try:
            s = resolve_surface(name)
        except BrakelabInputError as exc:
            exc.field = "surface" if i == 0 else f"surface_changes[{i - 1}].surface"
            raise BrakelabInputError(exc.message, field=exc.field, found=name, expected=exc.expected,
                                     suggestion=exc.suggestion) from None
        rows.append((x0, s.c1, s.c2, s.c3, s.c4_spm, burckhardt_peak(s.c1, s.c2, s.c3)[1]))
    return np.array(rows, dtype=np.float64)


def profile_table(scenario: Scenario) -> np.ndarray:
    """Rows (t_s, value) of the demand (decel m/s^2) or pedal (travel) profile."""
    pts = scenario.pedal_profile if scenario.manoeuvre == "pedal" else scenario.demand_profile
    return np.array([(p.t_s, p.value) for p in pts], dtype=np.float64)


def battery_tables(vehicle: Vehicle) -> np.ndarray:
    """Rows soc, ocv, r0_charge, r0_discharge, r1, tau1 (cell level)."""
    ec = vehicle.accumulator.equivalent_circuit
    return np.array([ec.soc, ec.ocv_v, ec.r0_charge_ohm, ec.r0_discharge_ohm, ec.r1_ohm, ec.tau1_s], dtype=np.float64)


def build_params(vehicle: Vehicle, scenario: Scenario, dt_s: float, record_every: int) -> np.ndarray:
    c, w, t, a, b, m, acc, ctl = (vehicle.chassis, vehicle.wheels, vehicle.tyre, vehicle.aero,
                                  vehicle.brakes, vehicle.motor, vehicle.accumulator, vehicle.control)
    p = np.zeros(N_PARAMS, dtype=np.float64)
    mass = c.mass_kg + scenario.payload_kg
    if mass <= 0:
        raise BrakelabInputError("vehicle mass plus payload must be positive", field="payload_kg",
                                 expected=f"> {-c.mass_kg}", found=scenario.payload_kg)
    gain = caliper_gain_nm_per_pa(b.caliper_piston_diameter_m, b.caliper_pistons, b.pad_effective_radius_m, b.pad_friction)
    values = {
        "dt": dt_s, "mass": mass, "g": G_MPS2,
        "m_eff": mass + 2 * w.spin_inertia_front_kgm2 / w.rolling_radius_front_m**2
        + 2 * rear_wheel_inertia(vehicle) / w.rolling_radius_rear_m**2, "grade": math.atan(scenario.grade_pct / 100.0),
        "wheelbase": c.wheelbase_m, "lf": c.cg_to_front_axle_m, "h": c.cg_height_m,
        "rho": a.air_density_kgpm3, "cx": a.drag_coefficient_aero_kit if a.aero_kit else a.drag_coefficient,
        "area": a.frontal_area_m2, "cz": a.downforce_coefficient_aero_kit if a.aero_kit else 0.0,
        "down_front": a.downforce_front_share, "f_r": w.rolling_resistance_coefficient,
        "r_f": w.rolling_radius_front_m, "r_r": w.rolling_radius_rear_m,
        "i_f": w.spin_inertia_front_kgm2, "i_r": rear_wheel_inertia(vehicle),
        "sigma0": t.relaxation_length_m, "vlow": t.low_speed_threshold_mps, "load_sens": t.load_sensitivity,
        "fz_nom": t.nominal_load_n, "tyre_zeta": t.low_speed_damping_ratio,
        "pitch_grad": math.radians(c.pitch_gradient_deg_per_g), "pitch_wn": 2 * math.pi * c.pitch_natural_frequency_hz,
        "pitch_zeta": c.pitch_damping_ratio,
        "balance": b.balance_front, "gain": gain, "p_max": bar_to_pa(b.max_line_pressure_bar),
        "tmax_f": b.max_torque_front_nm, "tmax_r": b.max_torque_rear_nm, "tau_br": b.actuation_time_constant_s,
        "valve_on": 1.0 if b.prop_valve_enabled else 0.0, "valve_knee": b.prop_valve_cut_torque_nm / gain,
        "valve_factor": b.prop_valve_cut_factor,
        "disc_m_f": b.disc_mass_front_kg, "disc_m_r": b.disc_mass_rear_kg, "disc_c": b.disc_specific_heat_jpkgk,
        "heat_share": b.disc_heat_share, "cool0": b.disc_cooling_w_per_k, "cool_v": b.disc_cooling_speed_w_per_k_per_mps,
        "fade_on": celsius_to_kelvin(b.fade_onset_temperature_c), "fade_full": celsius_to_kelvin(b.fade_full_temperature_c),
        "fade_loss": b.fade_friction_loss, "pad_speed": b.pad_friction_speed_coefficient_spm,
        "pad_radius": b.pad_effective_radius_m, "ambient": celsius_to_kelvin(b.ambient_temperature_c),
        "ratio": m.reduction_ratio, "eta_g": m.gearbox_efficiency, "mot_tmax": m.max_torque_nm,
        "mot_cut": rpm_to_radps(m.torque_cut_speed_rpm), "mot_wmax": rpm_to_radps(m.max_speed_rpm),
        "mot_pmax": m.max_power_w, "tau_mot": m.torque_time_constant_s, "eta_m": m.efficiency,
        "regen_cut": kmh_to_mps(m.regen_min_speed_kmh), "regen_fade": kmh_to_mps(ctl.regen_fade_start_kmh),
        "dl_drag": m.driveline_drag_torque_nm, "dl_visc": m.driveline_viscous_nms,
        "ns": acc.cells_series, "np": acc.cells_parallel, "cap_ah": acc.cell_capacity_ah,
        "cell_vmax": acc.cell_max_voltage_v, "cell_chg": acc.cell_charge_current_limit_a,
        "taper": acc.regen_soc_taper_start,
        "soc0": scenario.initial_soc if scenario.initial_soc is not None else acc.initial_soc,
        "ebs_delay": ctl.ebs_reaction_delay_s, "abs_on": 1.0 if scenario.abs else 0.0,
        "abs_rel": ctl.abs_slip_release, "abs_target": ctl.abs_slip_target,
        "abs_bw": 2.0 * math.pi * ctl.abs_bandwidth_hz, "abs_min_v": kmh_to_mps(ctl.abs_min_speed_kmh), "abs_reapp": ctl.abs_slip_reapply,
        "abs_rel_rate": bar_to_pa(ctl.abs_release_rate_bar_per_s), "abs_reapp_rate": bar_to_pa(ctl.abs_reapply_rate_bar_per_s),
        "vref_decel": ctl.reference_speed_max_decel_mps2, "par_frac": ctl.parallel_regen_fraction,
        "op_decel": ctl.one_pedal_decel_mps2, "pedal_regen": ctl.pedal_regen_travel,
        "series_ideal": 1.0 if ctl.series_split == "ideal" else 0.0,
        "manoeuvre": MANOEUVRES[scenario.manoeuvre], "strategy": STRATEGIES[scenario.strategy],
        "v0": kmh_to_mps(scenario.initial_speed_kmh), "trigger_t": scenario.trigger_time_s,
        "max_t": scenario.max_duration_s, "hold_t": scenario.hold_time_s,
        "release_v": kmh_to_mps(scenario.release_speed_kmh), "stops": scenario.stops,
        "cool_down": scenario.cool_down_s, "drive_accel": scenario.drive_accel_mps2,
        "failure": FAILURES[scenario.circuit_failure], "tractive_on": 1.0 if scenario.tractive_system_on else 0.0,
        "disc_t0": celsius_to_kelvin(scenario.initial_disc_temperature_c if scenario.initial_disc_temperature_c is not None
                                     else b.ambient_temperature_c),
        "record_every": record_every,
    }
    for name, value in values.items():
        p[P[name]] = float(value)
    check_step_stability(p, surface_tables(scenario), dt_s)
    check_envelope(p, vehicle, scenario)
    return p


def check_envelope(p: np.ndarray, vehicle: Vehicle, scenario: Scenario) -> None:
    """Reject scenario values the car cannot do (``simulate`` and ``campaign validate`` both come
    through :func:`build_params`):

    - an initial speed above the car's top speed, where the rear motors reach their speed limit
      (``motor.max_speed_rpm`` through ``motor.reduction_ratio`` and the rear rolling radius:
      FENICE 6500 rpm / 4.5 x 0.203 m = 110.5 km/h). On the flat the motors' falling torque holds
      about 108 km/h against drag, so a run started just below the limit slows a little while it
      cruises; the limit itself is the motors' mechanical one (a car can arrive that fast downhill);
    - repeated stops with the tractive system off (nothing drives the car back up to speed);
    - a drive-back acceleration above what the motors give at low speed.
    """
    m = vehicle.motor
    args = (m.count, p[P["ratio"]], p[P["eta_g"]], p[P["r_r"]], p[P["mot_tmax"]], p[P["mot_cut"]], p[P["mot_wmax"]],
            p[P["mot_pmax"]])
    mass, g = p[P["mass"]], p[P["g"]]
    grade = p[P["grade"]]

    def resistance(v: float) -> float:
        return (drag_force(v, p[P["rho"]], p[P["cx"]], p[P["area"]]) + p[P["f_r"]] * mass * g * math.cos(grade)
                + mass * g * math.sin(grade) + m.count * p[P["dl_drag"]] / p[P["r_r"]])

    v_top_kmh = math.floor(mps_to_kmh(p[P["mot_wmax"]] / p[P["ratio"]] * p[P["r_r"]]) * 10.0) / 10.0
    if scenario.initial_speed_kmh > v_top_kmh:
        raise BrakelabInputError(
            f"initial speed above the car's top speed of {v_top_kmh:.1f} km/h (the motors' limit of "
            f"{m.max_speed_rpm:g} rpm through the {m.reduction_ratio:g}:1 reduction, rear wheels of "
            f"{vehicle.wheels.rolling_radius_rear_m:g} m)",
            field="initial_speed_kmh", expected=f"<= {v_top_kmh:.1f} km/h", found=scenario.initial_speed_kmh)
    if scenario.stops > 1 and not scenario.tractive_system_on:
        raise BrakelabInputError("repeated stops need the tractive system on to drive back up to speed",
                                 field="tractive_system_on", expected="true when stops > 1", found=False)
    if scenario.stops > 1:
        a_max = (tractive_force(0.0, *args) - resistance(0.0)) / mass
        if scenario.drive_accel_mps2 > a_max:
            raise BrakelabInputError("drive-back acceleration above what the motors give", field="drive_accel_mps2",
                                     expected=f"<= {a_max:.2f} m/s^2", found=scenario.drive_accel_mps2)


def check_step_stability(p: np.ndarray, surf: np.ndarray, dt_s: float) -> None:
    """Reject wheel inertias too small for the time step (explicit wheel-tyre mode, w dt < 0.8)."""
    stiffest = float(np.max(surf[:, 1] * surf[:, 2] - surf[:, 3]))
    fz = p[P["mass"]] * G_MPS2 / 2.0
    for key, r_key in (("i_f", "r_f"), ("i_r", "r_r")):
        inertia = p[P[key]]
        r = p[P[r_key]]
        omega_n = math.sqrt(stiffest * 1.5 * fz * r * r / (p[P["sigma0"]] * inertia))
        if omega_n * dt_s > 0.8:
            field = "wheels.spin_inertia_front_kgm2" if key == "i_f" else "wheels.spin_inertia_rear_kgm2"
            need = stiffest * 1.5 * fz * r * r / (p[P["sigma0"]] * (0.8 / dt_s) ** 2)
            raise BrakelabInputError("wheel spin inertia too small for the simulation time step", field=field,
                                     expected=f">= {need:.4f} kg m^2 at dt = {dt_s} s", found=round(inertia, 6))
