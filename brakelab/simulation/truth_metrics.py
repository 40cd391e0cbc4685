"""Events and metrics of a simulated run computed from ground truth (for the simulate table,
the log's metadata and validation of the analysis; the analysis never reads them)."""

from __future__ import annotations

import numpy as np

from brakelab.physics.abs_cycle import count_abs_cycles, wheel_locked
from brakelab.physics.closed_form import mfdd
from brakelab.units import kelvin_to_celsius, mps_to_kmh

LOCK_MIN_DURATION = 0.02  # a wheel counts as locked (physics.abs_cycle.wheel_locked) for at least this long [s]
# deceleration onset, by the definition of docs/metrics.md (`reaction_time_s`) that the analysis
# applies to its estimate (brakelab.analysis.metrics; a test holds the two equal): the first
# time the deceleration rises above its level before the actuation (the median over
# ONSET_BASE_S) by the largest of ONSET_PEAK_FRACTION of the rise to the braking's peak,
# ONSET_NOISE_SIGMAS of its std before the actuation and ONSET_RISE_MPS2 [m/s^2]
ONSET_RISE_MPS2 = 0.3
ONSET_NOISE_SIGMAS = 5.0
ONSET_PEAK_FRACTION = 0.1
ONSET_BASE_S = 0.3

# Where the energy given up in a braking goes: (metric suffix, label). The sources are the kinetic
# energy of the car and the spin of its wheels and motor rotors given up, the motors' drive work
# and, downhill, gravity's; every sink is listed, so the shares sum to 100 % of the sources (to
# round-off: the accounts close, see the engine docstring).
ENERGY_SINKS = (
    ("friction", "friction brakes (heat)"),
    ("regen", "regen, electrical (to the accumulator)"),
    ("motor_gearbox_loss", "motor and gearbox losses in regen"),
    ("tyre_slip", "tyre slip and damping"),
    ("drag", "aerodynamic drag"),
    ("rolling", "rolling resistance"),
    ("driveline", "driveline drag"),
    ("grade", "climbing (grade)"),
)


def _first(mask: np.ndarray) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else None


def _lockups(t, omega, radii, v):
    dt = t[1] - t[0] if len(t) > 1 else 0.0
    out = []
    for i, name in enumerate(("fl", "fr", "rl", "rr")):
        locked = wheel_locked(v, omega[:, i] * radii[i])
        dur = float(locked.sum() * dt)
        k = _first(locked)
        out.append((name, dur >= LOCK_MIN_DURATION, float(t[k]) if k is not None and dur >= LOCK_MIN_DURATION else None, dur))
    return out


def onset_level(t: np.ndarray, decel: np.ndarray, k0: int, k1: int) -> float:
    """The deceleration onset's level [m/s^2] of a braking from index k0 (actuation) to k1."""
    pre = decel[max(int(np.searchsorted(t, t[k0] - ONSET_BASE_S)), 0):k0]
    base = float(np.median(pre)) if pre.size else float(decel[k0])
    noise = float(np.std(pre)) if pre.size > 2 else 0.0
    peak = float(np.max(decel[k0:k1 + 1]))
    return base + max(ONSET_RISE_MPS2, ONSET_NOISE_SIGMAS * noise, ONSET_PEAK_FRACTION * (peak - base))


def _braking_window_metrics(t, ch, k0, k1, mass_kg):
    """Metrics of one braking from index k0 (actuation) to k1 (stop or release)."""
    v = ch["v_mps"]
    x = ch["x_m"]
    a = ch["a_mps2"]
    m: dict = {}
    v0 = float(v[k0])
    m["initial_speed_kmh"] = mps_to_kmh(v0)
    m["final_speed_kmh"] = mps_to_kmh(float(v[k1]))
    onset = _first(-a[k0:k1 + 1] > onset_level(t, -a, k0, k1))
    m["stopping_distance_m"] = float(x[k1] - x[k0])
    m["time_to_stop_s"] = float(t[k1] - t[k0])
    if onset is not None:
        ko = k0 + onset
        m["decel_onset_s"] = float(t[ko])
        m["reaction_time_s"] = float(t[ko] - t[k0])
        span = t[k1] - t[ko]
        m["mean_decel_mps2"] = float((v[ko] - v[k1]) / span) if span > 0 else None
    else:
        m["decel_onset_s"] = m["reaction_time_s"] = m["mean_decel_mps2"] = None
    m["peak_decel_mps2"] = float(np.max(-a[k0:k1 + 1]))
    # UN R13 MFDD from the distance at 0.8 v0 and 0.1 v0
    vv = v[k0:k1 + 1]
    xx = x[k0:k1 + 1] - x[k0]
    kb = _first(vv <= 0.8 * v0)
    ke = _first(vv <= 0.1 * v0)
    m["mfdd_mps2"] = float(mfdd(mps_to_kmh(v0), float(xx[kb]), float(xx[ke]))) if kb is not None and ke is not None and ke > kb else None
    e = lambda name: float(ch[name][k1] - ch[name][k0])  # noqa: E731
    absorbed = -(e("e_kinetic_j") + e("e_rotational_j"))
    m["energy_kinetic_j"] = 0.5 * mass_kg * v0**2
    m["energy_absorbed_j"] = absorbed
    m["energy_friction_j"] = e("e_friction_j")
    m["energy_regen_mech_j"] = e("e_regen_mech_j")
    m["energy_regen_j"] = e("e_regen_elec_j")
    m["energy_drag_j"] = e("e_drag_j")
    m["energy_rolling_j"] = e("e_rolling_j")
    m["regen_share"] = m["energy_regen_j"] / absorbed if absorbed > 0 else None
    # the budget: sources (kinetic and rotational given up, drive work) = sinks, each as a share
    sinks = {
        "friction": e("e_friction_j"),
        "regen": e("e_regen_elec_j"),
        "motor_gearbox_loss": e("e_regen_mech_j") - e("e_regen_elec_j"),
        "tyre_slip": e("e_slip_j"),
        "drag": e("e_drag_j"),
        "rolling": e("e_rolling_j"),
        "driveline": e("e_driveline_j"),
        "grade": max(e("e_grade_j"), 0.0),
    }
    m["energy_drive_j"] = e("e_drive_j")
    m["energy_gravity_j"] = max(-e("e_grade_j"), 0.0)  # downhill, gravity is a source
    m["energy_rotational_released_j"] = -e("e_rotational_j")
    sources = absorbed + m["energy_drive_j"] + m["energy_gravity_j"]
    m["energy_sources_j"] = sources
    for key, value in sinks.items():
        m[f"energy_sink_{key}_j"] = value
        m[f"energy_sink_{key}_share"] = value / sources if sources > 0 else None
    m["max_disc_temp_c"] = float(kelvin_to_celsius(np.max(ch["disc_temp_k"][k0:k1 + 1])))
    return m


def compute_events_and_metrics(result, state) -> tuple[dict, dict]:
    from brakelab.simulation.engine import PH_BRAKE, S_EBS_T, S_STANDSTILL_T

    t = result.t_s
    ch = result.channels
    mass = result.vehicle.chassis.mass_kg + result.scenario.payload_kg
    braking = ch["phase"] == PH_BRAKE
    starts = np.flatnonzero(braking & ~np.r_[False, braking[:-1]])
    ends = np.flatnonzero(braking & ~np.r_[braking[1:], False])
    ebs_t = float(state[S_EBS_T]) if state[S_EBS_T] >= 0 else None
    stand_t = float(state[S_STANDSTILL_T]) if state[S_STANDSTILL_T] >= 0 else None
    events = {
        "ebs_trigger_s": ebs_t,
        "brake_start_s": float(t[starts[0]] - result.record_dt_s) if starts.size else None,
        "standstill_s": stand_t,
        "end_s": float(t[-1]),
    }
    metrics: dict = {"abs_cycles_front": 0, "abs_cycles_rear": 0}
    if not starts.size:
        return events, metrics
    # first (or only) braking: from actuation to standstill (or release)
    k0 = max(int(starts[0]) - 1, 0)
    k1 = int(np.searchsorted(t, stand_t - 1e-9)) if stand_t is not None else int(ends[0])
    k1 = min(k1, len(t) - 1)
    metrics.update(_braking_window_metrics(t, ch, k0, k1, mass))
    metrics["stopped"] = stand_t is not None
    # ABS cycles of the first braking, counted on the line pressures (physics.abs_cycle: the
    # definition the analysis of a log uses)
    for j, ax in enumerate(("front", "rear")):
        metrics[f"abs_cycles_{ax}"] = count_abs_cycles(t[k0:k1 + 1], ch["line_pressure_pa"][k0:k1 + 1, j])
    w = result.vehicle.wheels
    radii = (w.rolling_radius_front_m, w.rolling_radius_front_m, w.rolling_radius_rear_m, w.rolling_radius_rear_m)
    locks = _lockups(t[k0:k1 + 1], ch["omega_radps"][k0:k1 + 1], radii, ch["v_mps"][k0:k1 + 1])
    for name, locked, t_lock, dur in locks:
        metrics[f"locked_{name}"] = bool(locked)
        metrics[f"lockup_duration_s_{name}"] = dur
    metrics["all_wheels_locked"] = all(lk for _, lk, _, _ in locks)
    order = sorted((tl, n) for n, lk, tl, _ in locks if lk)
    metrics["lockup_order"] = [n for _, n in order]
    if len(starts) > 1:
        stops = []
        for s0, s1 in zip(starts, ends):
            w = _braking_window_metrics(t, ch, max(int(s0) - 1, 0), int(s1), mass)
            stops.append({k: w[k] for k in ("initial_speed_kmh", "final_speed_kmh", "mean_decel_mps2",
                                            "peak_decel_mps2", "energy_friction_j", "max_disc_temp_c")}
                         | {"start_s": float(t[s0])})
        metrics["stops"] = stops
    return events, metrics
