"""Braking metrics of one event from its estimates (names are an interface: reports and
criteria use them; ``docs/metrics.md`` defines each one with its unit and source).

Every function returns the metrics it could compute and, for each one it could not, the
reason (a missing channel, a car that did not stop, a friction peak not observed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brakelab.analysis.estimation import WHEELS, Grid, SpeedEstimate
from brakelab.analysis.pack_current import CurrentOffset, regen_energy
from brakelab.analysis.friction import MU_NOISE, FrictionEstimate
from brakelab.analysis.wheels import WheelEstimate
from brakelab.criteria import KNOWN_METRICS
from brakelab.median import median
from brakelab.physics.abs_cycle import count_abs_cycles
from brakelab.physics.closed_form import (braking_energy, ideal_front_share, mean_braking_power, mfdd,
                                          stopping_distance_with_drag)
from brakelab.vehicle.derived import rear_wheel_inertia
from brakelab.units import G_MPS2, KMH_PER_MPS
from brakelab.vehicle.model import Vehicle

# deceleration onset: first time the deceleration rises above its level before the actuation
# by ONSET_PEAK_FRACTION of the event's rise to its peak, or by ONSET_NOISE_SIGMAS of the
# estimate's noise before the actuation, or by ONSET_RISE_MPS2, whichever is largest. Relative,
# not a fixed 1 m/s^2: a car coasting at 120 km/h decelerates by 0.9 m/s^2 on drag alone, and
# one whose drive torque is cut at the trigger by some 0.6 m/s^2 before its brakes bite.
ONSET_RISE_MPS2 = 0.3
ONSET_NOISE_SIGMAS = 5.0
ONSET_PEAK_FRACTION = 0.1
ONSET_BASE_S = 0.3  # the level before the actuation: the median over this long
ADHESION_MIN_SPEED_MPS = 1.0  # adhesion utilisation is taken while faster than this
ADHESION_SMOOTHING = 5  # samples of the moving mean before the maximum (25 ms at 200 Hz)

# The metric names are an interface (criteria, reports): one list, kept with the criteria.
METRIC_NAMES: tuple[str, ...] = KNOWN_METRICS


@dataclass
class EventWindow:
    """Indices on the grid: actuation start, deceleration onset, end (standstill or release)."""

    k_start: int
    k_end: int
    t_start_s: float
    t_end_s: float
    t_control_s: float | None
    stopped: bool
    t_start_std_s: float = 0.0  # standard uncertainty of the actuation instant (sample timing) [s]
    t_end_std_s: float = 0.0  # ... of the standstill (or release) instant [s]


@dataclass
class MetricSet:
    values: dict[str, Any] = field(default_factory=dict)
    unavailable: dict[str, str] = field(default_factory=dict)

    def put(self, name: str, value: Any) -> None:
        """Store a value as a plain Python number, bool, str or list (numpy scalars converted)."""
        if isinstance(value, np.generic):
            value = value.item()
        elif isinstance(value, list):
            value = [v.item() if isinstance(v, np.generic) else v for v in value]
        self.values[name] = value

    def miss(self, reason: str, *names: str) -> None:
        for name in names:
            self.values[name] = None
            self.unavailable[name] = reason


def _at(t: np.ndarray, y: np.ndarray, t_q: float) -> float:
    return float(np.interp(t_q, t, y))


def _first_crossing(t: np.ndarray, y: np.ndarray, level: float, k0: int, k1: int) -> float | None:
    """First time in [k0, k1] where ``y`` rises to ``level`` (linear between samples)."""
    seg = y[k0:k1 + 1]
    idx = np.flatnonzero(seg >= level)
    if not idx.size:
        return None
    j = k0 + int(idx[0])
    if j == k0:
        return float(t[j])
    y0, y1 = y[j - 1], y[j]
    return float(t[j - 1] + (level - y0) / (y1 - y0) * (t[j] - t[j - 1])) if y1 != y0 else float(t[j])


def _distance(t: np.ndarray, v: np.ndarray, t0: float, t1: float) -> float:
    """Integral of v over [t0, t1] (trapezoid, end samples interpolated) [m]."""
    inside = (t > t0) & (t < t1)
    tt = np.concatenate(([t0], t[inside], [t1]))
    vv = np.concatenate(([_at(t, v, t0)], v[inside], [_at(t, v, t1)]))
    return float(np.trapezoid(vv, tt))


def _integral(t: np.ndarray, y: np.ndarray, k0: int, k1: int) -> float:
    seg = np.nan_to_num(y[k0:k1 + 1])
    return float(np.trapezoid(seg, t[k0:k1 + 1])) if k1 > k0 else 0.0


def _moving_mean(y: np.ndarray, n: int) -> np.ndarray:
    """Mean of each run of ``n`` samples; NaN where the run holds a NaN."""
    if len(y) < n:
        return np.full(1, np.nan) if len(y) == 0 else np.array([np.mean(y)])
    return np.convolve(y, np.ones(n) / n, mode="valid")


def _std(*terms: float) -> float:
    """Root sum of squares of independent standard uncertainties."""
    return float(math.sqrt(sum(x * x for x in terms)))


def onset_level(est: SpeedEstimate, w: EventWindow) -> tuple[float, float]:
    """(deceleration level of the onset [m/s^2], the level before the actuation [m/s^2]): the
    median deceleration over ONSET_BASE_S before the actuation plus the rise (module header)."""
    t, a = est.t_s, est.a_mps2
    k_base = max(int(np.searchsorted(t, w.t_start_s - ONSET_BASE_S)), 0)
    pre = -a[k_base:w.k_start]
    pre = pre[np.isfinite(pre)]
    base = float(median(pre)) if pre.size else 0.0
    noise = float(np.std(pre)) if pre.size > 2 else 0.0
    peak = float(np.max(-a[w.k_start:w.k_end + 1])) if w.k_end >= w.k_start else base
    return base + max(ONSET_RISE_MPS2, ONSET_NOISE_SIGMAS * noise, ONSET_PEAK_FRACTION * (peak - base)), base


def _crossing_std(t: np.ndarray, y: np.ndarray, y_std: np.ndarray, t_q: float, dt: float) -> float:
    """Standard uncertainty of the time a curve crosses a level at ``t_q``: its own std over its
    slope there, and the grid's sample period (uniform: dt / sqrt 12) [s]."""
    k = int(np.clip(np.searchsorted(t, t_q), 1, len(t) - 1))
    slope = abs(float(y[k] - y[k - 1])) / max(float(t[k] - t[k - 1]), 1e-9)
    sd = float(np.interp(t_q, t, y_std))
    return _std(sd / max(slope, 1e-6) if sd > 0 else 0.0, dt / math.sqrt(12.0))


def motion_metrics(w: EventWindow, est: SpeedEstimate, vehicle: Vehicle, out: MetricSet) -> dict[str, float | None]:
    """Speeds, distances, times, decelerations, MFDD, kinetic energy and eq. 2.2 / 2.3, each
    with its standard uncertainty (``<metric>_std``).

    Uncertainties: speeds from the filter's (smoothed) covariance, which holds the IMU scale
    and rolling-radius states; a distance from the integrated speed std (taken fully
    correlated: the scale errors move every speed together) and the speed at each uncertain
    end instant; times from the actuation's and the standstill's instant uncertainties and, for
    the onset, the deceleration's std over its slope and the grid's sample period.

    Returns the intermediate values other groups need (onset time, MFDD)."""
    t, v, a, v_std, a_std = est.t_s, est.v_mps, est.a_mps2, est.v_std_mps, est.a_std_mps2
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    mass = vehicle.chassis.mass_kg
    v0 = _at(t, v, w.t_start_s)
    v0_std = _std(_at(t, v_std, w.t_start_s), abs(_at(t, a, w.t_start_s)) * w.t_start_std_s)
    ve = 0.0 if w.stopped else _at(t, v, w.t_end_s)
    ve_std = 0.0 if w.stopped else _at(t, v_std, w.t_end_s)  # a stop's final speed is 0 by its definition
    out.put("initial_speed_kmh", v0 * KMH_PER_MPS)
    out.put("initial_speed_kmh_std", v0_std * KMH_PER_MPS)
    out.put("final_speed_kmh", ve * KMH_PER_MPS)
    out.put("final_speed_kmh_std", ve_std * KMH_PER_MPS)
    out.put("stopped", w.stopped)
    dist = _distance(t, v, w.t_start_s, w.t_end_s)
    dist_std = _std(_distance(t, v_std, w.t_start_s, w.t_end_s), v0 * w.t_start_std_s, ve * w.t_end_std_s)
    duration = w.t_end_s - w.t_start_s
    duration_std = _std(w.t_start_std_s, w.t_end_std_s)
    out.put("stopping_distance_m", dist)
    out.put("stopping_distance_m_std", dist_std)
    out.put("time_to_stop_s", duration)
    out.put("time_to_stop_s_std", duration_std)
    level, _ = onset_level(est, w)
    t_on = _first_crossing(t, -a, level, w.k_start, w.k_end)
    on_std = _crossing_std(t, -a, a_std, t_on, dt) if t_on is not None else 0.0
    if w.t_control_s is None:
        out.miss("no EBS trigger, demand or pedal channel: the control's actuation time is unknown", "reaction_time_s",
                 "reaction_time_s_std")
    elif t_on is None:
        out.miss(f"the deceleration never exceeded the onset level {level:.2f} m/s^2", "reaction_time_s",
                 "reaction_time_s_std")
    else:
        out.put("reaction_time_s", t_on - w.t_control_s)
        out.put("reaction_time_s_std", _std(w.t_start_std_s, on_std))
    k_pk = w.k_start + int(np.argmax(-a[w.k_start:w.k_end + 1]))
    out.put("peak_decel_mps2", float(-a[k_pk]))
    out.put("peak_decel_mps2_std", float(a_std[k_pk]))
    e_kin = braking_energy(mass, v0, ve)
    e_kin_std = mass * _std(v0 * v0_std, ve * ve_std)
    out.put("energy_kinetic_j", e_kin)
    out.put("energy_kinetic_j_std", e_kin_std)
    if duration > 0:
        power = mean_braking_power(mass, math.sqrt(max(v0**2 - ve**2, 0.0)), duration)
        out.put("mean_brake_power_w", power)
        out.put("mean_brake_power_w_std", _std(e_kin_std / duration, power * duration_std / duration))
    else:
        out.put("mean_brake_power_w", None)
    res: dict[str, float | None] = {"t_onset": t_on, "mfdd": None, "t_b": None, "t_e": None}
    if t_on is None or w.t_end_s <= t_on:
        out.miss(f"the deceleration never exceeded the onset level {level:.2f} m/s^2", "mean_decel_mps2",
                 "stopping_distance_eq22_m", "stopping_distance_eq23_m", "mean_decel_mps2_std",
                 "stopping_distance_eq22_m_std", "stopping_distance_eq23_m_std")
    else:
        v_on = _at(t, v, t_on)
        v_on_std = _at(t, v_std, t_on)
        span = w.t_end_s - t_on
        d_mean = (v_on - ve) / span
        d_std = _std(_std(v_on_std, ve_std) / span, d_mean * _std(on_std, w.t_end_std_s) / span)
        out.put("mean_decel_mps2", d_mean)
        out.put("mean_decel_mps2_std", d_std)
        s_on = _distance(t, v, w.t_start_s, t_on)
        s_on_std = _std(_distance(t, v_std, w.t_start_s, t_on), v0 * w.t_start_std_s)
        # eq. 2.2 from the measured mean deceleration, after the distance run before the onset
        eq22 = s_on + (v_on**2 - ve**2) / (2.0 * d_mean)
        eq_rel = _std(2.0 * v_on_std / max(v_on, 1e-6), d_std / d_mean)  # relative std of v^2 / D
        out.put("stopping_distance_eq22_m", eq22)
        out.put("stopping_distance_eq22_m_std", _std(s_on_std, (eq22 - s_on) * eq_rel))
        ae = vehicle.aero
        cx = ae.drag_coefficient_aero_kit if ae.aero_kit else ae.drag_coefficient
        c_drag = 0.5 * ae.air_density_kgpm3 * cx * ae.frontal_area_m2
        k_on = int(np.searchsorted(t, t_on))
        mean_drag = c_drag * float(np.mean(v[k_on:w.k_end + 1] ** 2)) if w.k_end >= k_on else 0.0
        f_b = mass * d_mean - mean_drag  # eq. 2.3's brake force: the mean deceleration less the drag
        if f_b > 0:
            sd = stopping_distance_with_drag(mass, c_drag, f_b, v_on) - stopping_distance_with_drag(mass, c_drag, f_b, ve)
            out.put("stopping_distance_eq23_m", s_on + sd)
            out.put("stopping_distance_eq23_m_std", _std(s_on_std, sd * eq_rel))
        else:
            out.miss("the drag alone explains the deceleration", "stopping_distance_eq23_m", "stopping_distance_eq23_m_std")
    # UN R13 MFDD: distances from v0 to 0.8 v0 and to 0.1 v0
    t_b = _first_crossing(t, -v, -0.8 * v0, w.k_start, w.k_end)
    t_e = _first_crossing(t, -v, -0.1 * v0, w.k_start, w.k_end)
    if t_b is None or t_e is None or t_e <= t_b:
        out.miss(f"the speed did not fall to 0.1 v0 ({0.1 * v0 * KMH_PER_MPS:.1f} km/h) within the event", "mfdd_mps2",
                 "mfdd_mps2_std")
    else:
        s_b, s_e = _distance(t, v, w.t_start_s, t_b), _distance(t, v, w.t_start_s, t_e)
        res["mfdd"] = mfdd(v0 * KMH_PER_MPS, s_b, s_e)
        res["t_b"], res["t_e"] = t_b, t_e
        # a speed scale error (the filter's scale states, most of the speed's std) moves MFDD
        # in proportion: v^2 over a distance
        rel = _at(t, v_std, t_b) / max(_at(t, v, t_b), 1e-6)
        out.put("mfdd_mps2", res["mfdd"])
        out.put("mfdd_mps2_std", abs(res["mfdd"]) * rel)
    res["mfdd_std"] = out.values.get("mfdd_mps2_std")
    return res


def friction_metrics(w: EventWindow, fr: FrictionEstimate | None, mfdd_mps2: float | None, has_pressure: bool,
                     vehicle: Vehicle, out: MetricSet) -> None:
    """Peak mu (with std and observability), braking efficiency (eq. 2.17), ideal balance (eq. 2.16)."""
    names = ("mu_peak_est", "mu_peak_std", "mu_peak_est_std", "mu_observable", "mu_used_max", "mu_used_max_std")
    if not has_pressure or fr is None:
        out.miss("no brake line pressure channel: the braking force of a wheel (eq. 2.10) is unknown", *names,
                 "braking_efficiency", "ideal_brake_balance_front", "braking_efficiency_std",
                 "ideal_brake_balance_front_std")
        return
    if not math.isfinite(fr.mu_used_max):
        out.miss(f"no usable wheel samples ({fr.reason})", *names, "braking_efficiency", "ideal_brake_balance_front",
                 "braking_efficiency_std", "ideal_brake_balance_front_std")
        return
    out.put("mu_peak_est", fr.mu_peak)
    out.put("mu_peak_std", fr.mu_peak_std)
    out.put("mu_peak_est_std", fr.mu_peak_std)  # the same, under the name criteria look for
    out.put("mu_observable", fr.observable)
    out.put("mu_used_max", fr.mu_used_max)
    out.put("mu_used_max_std", fr.mu_used_max_std)
    if not fr.observable:
        why = f"peak friction not observable ({fr.reason}); mu_peak_est is a lower bound"
        out.miss(why, "braking_efficiency", "ideal_brake_balance_front", "braking_efficiency_std",
                 "ideal_brake_balance_front_std")
        return
    c = vehicle.chassis
    out.put("ideal_brake_balance_front", ideal_front_share(fr.mu_peak, c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m))
    out.put("ideal_brake_balance_front_std", c.cg_height_m / c.wheelbase_m * fr.mu_peak_std)  # d/dmu (a2 + mu h)/L
    if mfdd_mps2 is None:
        out.miss("MFDD unavailable", "braking_efficiency", "braking_efficiency_std")
    else:
        eff = mfdd_mps2 / (fr.mu_peak * G_MPS2)  # eq. 2.17 with D_act = MFDD
        out.put("braking_efficiency", eff)
        mfdd_std = out.values.get("mfdd_mps2_std") or 0.0
        out.put("braking_efficiency_std", eff * _std(mfdd_std / mfdd_mps2, fr.mu_peak_std / fr.mu_peak))


def force_metrics(w: EventWindow, est: SpeedEstimate, wh: WheelEstimate | None, mot: dict, has_pressure: bool,
                  out: MetricSet) -> None:
    """Achieved front share of braking force and adhesion utilisation f = F/N of each axle."""
    names = ("brake_balance_front", "adhesion_utilisation_front", "adhesion_utilisation_rear", "brake_balance_front_std",
             "adhesion_utilisation_front_std", "adhesion_utilisation_rear_std")
    if not has_pressure or wh is None:
        out.miss("no brake line pressure channel: axle braking forces (eq. 2.10) are unknown", *names)
        return
    t = est.t_s
    if mot["t_b"] is not None:
        k0, k1 = int(np.searchsorted(t, mot["t_b"])), int(np.searchsorted(t, mot["t_e"]))
    else:
        k0 = int(np.searchsorted(t, mot["t_onset"])) if mot["t_onset"] is not None else w.k_start
        k1 = w.k_end
    ff = _integral(t, wh.axle_force_n[:, 0], k0, k1)
    fr = _integral(t, wh.axle_force_n[:, 1], k0, k1)
    out.put("brake_balance_front", ff / (ff + fr) if ff + fr > 0 else None)
    if ff + fr > 0:
        # the standard error of the mean of the sample-by-sample share (neighbours correlated
        # over the derivative's window): what the measurement noise leaves in the ratio
        seg = wh.axle_force_n[k0:k1 + 1]
        tot = seg.sum(axis=1)
        share = np.where(tot > 0, seg[:, 0] / np.where(tot > 0, tot, 1.0), np.nan)
        share = share[np.isfinite(share)]
        n_eff = max(share.size / ADHESION_SMOOTHING, 1.0)
        out.put("brake_balance_front_std", float(np.std(share)) / math.sqrt(n_eff) if share.size > 1 else None)
    else:
        out.put("brake_balance_front_std", None)
    fast = est.v_mps > ADHESION_MIN_SPEED_MPS
    for ax, name in ((0, "adhesion_utilisation_front"), (1, "adhesion_utilisation_rear")):
        f = wh.axle_force_n[w.k_start:w.k_end + 1, ax] / np.maximum(wh.axle_load_n[w.k_start:w.k_end + 1, ax], 1.0)
        f = np.where(fast[w.k_start:w.k_end + 1], f, np.nan)
        sm = _moving_mean(f, ADHESION_SMOOTHING)
        sm = sm[np.isfinite(sm)]
        if sm.size:
            out.put(name, float(np.max(sm)))
            # the friction-used noise floor (analysis.friction) over the mean's samples
            out.put(f"{name}_std", MU_NOISE / math.sqrt(ADHESION_SMOOTHING))
        else:
            out.miss(f"the car was never faster than {ADHESION_MIN_SPEED_MPS} m/s", name, f"{name}_std")


def lockup_metrics(w: EventWindow, wh: WheelEstimate | None, dt: float, out: MetricSet) -> None:
    """Lock-up flags, durations and order (physics.abs_cycle.wheel_locked for at least 20 ms)."""
    names = [f"locked_{x}" for x in WHEELS] + [f"lockup_duration_s_{x}" for x in WHEELS] + [
        f"lockup_duration_s_{x}_std" for x in WHEELS] + [
        "all_wheels_locked", "front_locked", "rear_locked", "first_axle_locked", "lockup_order"]
    if wh is None or not np.isfinite(wh.slip[w.k_start:w.k_end + 1]).all(axis=0).any():
        out.miss("no wheel speed channel", *names)
        return
    seg = wh.locked[w.k_start:w.k_end + 1]
    logged = np.isfinite(wh.omega_radps[w.k_start:w.k_end + 1]).any(axis=0)
    onset = []
    for i, x in enumerate(WHEELS):
        if not logged[i]:
            out.miss(f"no wheel speed channel for {x}", f"locked_{x}", f"lockup_duration_s_{x}", f"lockup_duration_s_{x}_std")
            continue
        locked = bool(seg[:, i].any())
        out.put(f"locked_{x}", locked)
        out.put(f"lockup_duration_s_{x}", float(seg[:, i].sum() * dt))
        # each locked run's two ends fall anywhere within a sample period
        runs = int(np.count_nonzero(np.diff(np.concatenate(([0], seg[:, i].astype(int), [0]))) == 1))
        out.put(f"lockup_duration_s_{x}_std", dt * math.sqrt(2.0 * runs / 12.0))
        if locked:
            onset.append((int(np.argmax(seg[:, i])), i))
    flags = [bool(seg[:, i].any()) for i in range(4)]
    out.put("all_wheels_locked", bool(all(flags) and logged.all()))
    out.put("front_locked", flags[0] or flags[1])
    out.put("rear_locked", flags[2] or flags[3])
    order = [WHEELS[i] for _, i in sorted(onset)]
    out.put("lockup_order", order)
    out.put("first_axle_locked", ("front" if order[0] in ("fl", "fr") else "rear") if order else "none")


def abs_metrics(w: EventWindow, grid: Grid, out: MetricSet) -> None:
    """ABS cycles of each circuit from its line pressure (and their sum): one dump-and-reapply with
    hysteresis, :func:`brakelab.physics.abs_cycle.count_abs_cycles`, the definition the
    simulator's ground truth uses too."""
    total = 0
    for ax, name in (("front", "abs_cycles_front"), ("rear", "abs_cycles_rear")):
        p = grid.get(f"brake_pressure_{ax}_pa")
        if p is None:
            out.miss(f"no {ax} brake line pressure channel", name, "abs_cycles")
            continue
        n = count_abs_cycles(grid.t_s[w.k_start:w.k_end + 1], p[w.k_start:w.k_end + 1])
        out.put(name, n)
        total += n
    if "abs_cycles" not in out.unavailable:
        out.put("abs_cycles", total)


def energy_metrics(w: EventWindow, grid: Grid, est: SpeedEstimate, wh: WheelEstimate | None, vehicle: Vehicle,
                   has_pressure: bool, out: MetricSet, current_offset: CurrentOffset | None = None) -> None:
    """Friction brake heat, regenerated energy at the accumulator, absorbed energy, regen share."""
    t = est.t_s
    k0, k1 = w.k_start, w.k_end
    e_kin = out.values.get("energy_kinetic_j") or 0.0
    radii_inertia = np.array([vehicle.wheels.spin_inertia_front_kgm2] * 2 + [rear_wheel_inertia(vehicle)] * 2)
    if wh is not None and np.isfinite(wh.omega_radps[[k0, k1]]).all():
        om0, om1 = wh.omega_radps[k0], (wh.omega_radps[k1] if not w.stopped else np.zeros(4))
        e_rot = 0.5 * float(np.sum(radii_inertia * (om0**2 - om1**2)))
    else:
        e_rot = 0.0
    absorbed = e_kin + e_rot
    out.put("energy_absorbed_j", absorbed)
    e_kin_std = out.values.get("energy_kinetic_j_std") or 0.0
    out.put("energy_absorbed_j_std", e_kin_std * (absorbed / e_kin) if e_kin > 0 else e_kin_std)
    if has_pressure and wh is not None:
        power = np.nansum(np.nan_to_num(wh.brake_torque_nm) * np.nan_to_num(wh.omega_radps), axis=1)
        out.put("energy_friction_j", _integral(t, power, k0, k1))
    else:
        out.miss("no brake line pressure channel", "energy_friction_j")
    u, i = grid.get("battery_voltage_v"), grid.get("battery_current_a")
    if u is None or i is None:
        out.miss("no accumulator voltage and current channels", "energy_regen_j", "regen_share", "energy_regen_j_std",
                 "regen_share_std", "pack_current_offset_a", "pack_current_offset_a_std")
        return
    # current positive = discharge; the sensor's offset (found where the motors give no torque)
    # removed, and its uncertainty carried (issue 9 item 5)
    sl = slice(k0, k1 + 1)
    reg = regen_energy(t[sl], u[sl], i[sl], current_offset,
                       current_noise_std_a=vehicle.sensors.accumulator_current.noise_std)
    out.put("energy_regen_j", reg.energy_j)
    out.put("energy_regen_j_std", reg.std_j)
    out.put("pack_current_offset_a", reg.offset_a)
    out.put("pack_current_offset_a_std", reg.offset_std_a)
    out.put("regen_share", reg.energy_j / absorbed if absorbed > 0 else None)
    out.put("regen_share_std", reg.std_j / absorbed if absorbed > 0 else None)
