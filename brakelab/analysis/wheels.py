"""Per-wheel quantities of a braking event: slip, brake and regen torque, wheel angular
acceleration, braking force Fx (seed eq. 2.10), normal load Fz (eq. 2.13) and friction used.

* Slip: seed eq. 2.12, (V - omega r)/V with the denominator kept above Vlow, and the tyre's
  transient slip state (relaxation length, ``brakelab.physics.tyre``) which is what the force
  follows during fast changes (lock-up, ABS cycles), integrated in 1 ms sub-steps. The
  relaxation length shrinks as the force saturates; that needs a friction curve, given by the
  caller (the pipeline gives the prior curve of :mod:`brakelab.analysis.friction`: the ratio
  changes little between surfaces).
* Brake torque from line pressure: caliper gain (2 mu_pad (pistons/2 pi d^2/4) r_pad per Pa),
  pad friction's speed term (eq. 2.9, cold discs: no fade) and the wheel's torque limit; the
  rear pressure is measured after the proportioning valve. Pressures under 0.5 bar count as
  zero (the transducer's noise around zero would otherwise add a torque on every free wheel).
  A held (stopped) wheel's brake torque is static friction, not the capacity: its Fx comes from
  the vehicle balance instead.
* Regen torque: motor shaft torque x reduction ratio, through the gearbox efficiency, plus the
  driveline drag; the rotor inertia is reflected onto the rear wheels (I = I_w + I_rotor n^2).
* Fz: static loads plus load transfer from the ground braking force m D - drag - m g sin(grade)
  (eq. 2.13; the grade from the IMU offset less its declared bias, :func:`road_grade`), less
  the body's pitching moment I_yy theta'' / L when a pitch-rate gyro is logged (the moment balance
  of the whole car: a body that pitches on its suspension takes load off the front while it
  accelerates nose-down and puts it back as it rebounds, whatever its anti-dive geometry).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from brakelab.analysis.estimation import WHEELS, Grid, SpeedEstimate
from brakelab.analysis.numerics import savgol_filter
from brakelab.median import median
from brakelab.physics import plain
from brakelab.physics.abs_cycle import wheel_locked
from brakelab.physics.plain import caliper_gain_nm_per_pa
from brakelab.vehicle.derived import rear_wheel_inertia
from brakelab.units import G_MPS2, celsius_to_kelvin
from brakelab.vehicle.model import Vehicle

LOCK_MIN_DURATION_S = 0.02  # a wheel locked (physics.abs_cycle.wheel_locked) at least this long counts
HELD_OMEGA_RADPS = 0.5  # below this the brake may be holding the wheel (static friction)
PRESSURE_DEADBAND_PA = 0.5e5  # line pressure below this is noise around zero: no brake torque
SLIP_SUBSTEPS = 5  # integration sub-steps of the slip state per grid step



# the physics kernels over arrays (brakelab.physics.plain: the simulator's njit kernels' formulas
# without numba, which the analysis does not import)
_steady_slip = plain.steady_slip
_regularised_sign = plain.regularised_sign
_load_factor = plain.load_factor


@dataclass(frozen=True)
class Curve:
    """Burckhardt friction curve mu(s) = c1 (1 - exp(-c2 s)) - c3 s at nominal load."""

    c1: float
    c2: float
    c3: float

    def mu(self, slip: np.ndarray) -> np.ndarray:
        """Friction at ``slip`` [-] (arrays welcome)."""
        return self.c1 * (1.0 - np.exp(-self.c2 * slip)) - self.c3 * slip


@dataclass
class WheelEstimate:
    """Per-wheel series on the grid, columns FL, FR, RL, RR; axles (front, rear)."""

    omega_radps: np.ndarray  # wheel speed on the grid
    alpha_radps2: np.ndarray  # wheel angular acceleration
    slip_kinematic: np.ndarray  # eq. 2.12
    slip: np.ndarray  # transient slip state
    brake_torque_nm: np.ndarray  # friction torque from line pressure (NaN if no pressure)
    regen_torque_nm: np.ndarray  # regen + driveline torque at the wheel, positive retarding
    fx_n: np.ndarray  # braking force, positive retarding (eq. 2.10 or vehicle balance if held)
    fx_from_torque: np.ndarray  # bool: fx from eq. 2.10 (the wheel was turning)
    fz_n: np.ndarray  # normal load
    mu_used: np.ndarray  # fx / fz
    locked: np.ndarray  # bool
    axle_force_n: np.ndarray  # (n, 2)
    axle_load_n: np.ndarray  # (n, 2)
    total_ground_force_n: np.ndarray  # (n,) sum of tyre braking forces from the vehicle balance


def _slip_states(v, omega, radii, sigma0, c1, c2, c3, dt, substeps):
    """The slip state's recursion in time, per wheel (sequential: :func:`brakelab.physics.plain.
    slip_state_series`, which inlines :func:`~brakelab.physics.plain.relaxation_length` and
    :func:`~brakelab.physics.plain.slip_state_step` bit for bit; ``tests/test_analysis_wheels.py``
    checks it against the two functions).

    In plain floats (lists), unless the process has numba loaded already: a campaign worker
    (it simulates) then runs the kernel's numba compilation, ``tyre.slip_state_series``, on
    the arrays, with the same result bit for bit (``tests/test_physics_plain.py``). The
    analysis itself never imports numba (``brakelab analyse``'s start-up)."""
    n = v.shape[0]
    out = np.zeros((n, 4))
    compiled = n > 0 and "numba" in sys.modules
    if compiled:
        from brakelab.physics.tyre import slip_state_series as kernel
        vs = np.ascontiguousarray(v, dtype=np.float64)
    else:
        kernel = plain.slip_state_series
        vs = v.tolist()
    for i in range(4):
        ws = np.ascontiguousarray(omega[:, i], dtype=np.float64) if compiled else omega[:, i].tolist()
        out[:, i] = kernel(vs, ws, float(radii[i]), sigma0, c1, c2, c3, dt, substeps)
    return out


def rolling_radii(vehicle: Vehicle, radius_scale: float = 0.0) -> np.ndarray:
    """Rolling radii FL FR RL RR [m]: the vehicle's, corrected by the speed filter's radius error
    ``radius_scale`` (a free wheel reads ``omega r = (1 + rho) v``: its true radius is
    ``r / (1 + rho)``), so that a free-rolling wheel has no slip."""
    nominal = np.array([vehicle.wheels.rolling_radius_front_m] * 2 + [vehicle.wheels.rolling_radius_rear_m] * 2)
    return nominal / (1.0 + radius_scale)


def transient_slip(v_mps: np.ndarray, omega_radps: np.ndarray, vehicle: Vehicle, curve: Curve, dt_s: float,
                   radius_scale: float = 0.0) -> np.ndarray:
    """(n, 4) slip state: sigma d(kappa)/dt = (V - omega r) - |V| kappa, sigma from the curve [-]."""
    radii = rolling_radii(vehicle, radius_scale)
    om = np.nan_to_num(omega_radps, nan=0.0)
    return _slip_states(np.ascontiguousarray(v_mps, dtype=np.float64), np.ascontiguousarray(om, dtype=np.float64),
                        radii, vehicle.tyre.relaxation_length_m, curve.c1, curve.c2, curve.c3, dt_s, SLIP_SUBSTEPS)


def _brake_torques(p_axle, omega, gain, t_max_f, t_max_r, ambient_k, onset_k, full_k, loss, speed_coef, pad_r, sign_scale):
    p = p_axle[:, [0, 0, 1, 1]]
    ff = plain.pad_friction_factor(ambient_k, np.abs(omega) * pad_r, onset_k, full_k, loss, speed_coef)
    cap = plain.brake_capacity(p, gain, ff, np.array([t_max_f, t_max_f, t_max_r, t_max_r]))
    out = cap * plain.regularised_sign(omega, sign_scale)
    return np.where(np.isnan(p) | np.isnan(omega), np.nan, out)


GRADE_SIGMAS = 3.0  # a grade is read from the IMU offset only beyond this many of its std


def _loads(a, v, mass, wheelbase, lf, h, rho, cx, cz, area, front_share, grade=0.0):
    ground = -mass * a - plain.drag_force(v, rho, cx, area) - mass * G_MPS2 * math.sin(grade)
    fz_f, fz_r = plain.axle_normal_loads(mass, G_MPS2, grade, wheelbase, lf, h, ground,
                                         plain.downforce(v, rho, cz, area), front_share)
    return np.column_stack([fz_f, fz_r]), ground


def road_grade(est: SpeedEstimate, vehicle: Vehicle, sigmas: float = GRADE_SIGMAS) -> float:
    """The road's grade [rad, uphill positive] from the speed filter's IMU offset: at a steady
    speed the accelerometer reads ``g sin(grade)`` plus its bias, so the offset (its median over
    the window) less the vehicle file's declared bias (``sensors.imu_accel.bias``), over the
    IMU's scale. Level (0) when that difference is within ``sigmas`` of the offset's std (the
    data do not tell such a grade from none) or the estimate has no std. An undeclared bias or mounting pitch of the IMU
    reads as grade (0.1 m/s^2: 1 %)."""
    b = est.bias_mps2[np.isfinite(est.bias_mps2)]
    if not b.size or not np.isfinite(est.bias_std_mps2):
        return 0.0
    d = float(median(b)) - vehicle.sensors.imu_accel.bias
    if abs(d) <= sigmas * est.bias_std_mps2:
        return 0.0
    return math.asin(min(max(d / (G_MPS2 * (1.0 + est.imu_scale)), -0.5), 0.5))


def axle_loads(est: SpeedEstimate, vehicle: Vehicle,
               pitch_acc_radps2: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """((n, 2) axle normal loads front, rear [N], (n,) ground braking force m D - drag - m g sin(grade) [N]).

    Eq. 2.13 with the estimated deceleration, on the grade of :func:`road_grade`. With
    the body's pitch acceleration (nose down positive), the moment balance of the whole car about
    its centre of gravity also holds the body's pitching moment: the front axle carries
    I_yy theta'' / L less (the rear as much more), so the loads follow a body that pitches on its
    suspension (lag and overshoot) instead of the deceleration itself."""
    c, ae = vehicle.chassis, vehicle.aero
    cx = ae.drag_coefficient_aero_kit if ae.aero_kit else ae.drag_coefficient
    cz = ae.downforce_coefficient_aero_kit if ae.aero_kit else 0.0
    loads, ground = _loads(np.ascontiguousarray(est.a_mps2), np.ascontiguousarray(est.v_mps), c.mass_kg, c.wheelbase_m,
                           c.cg_to_front_axle_m, c.cg_height_m, ae.air_density_kgpm3, cx, cz, ae.frontal_area_m2,
                           ae.downforce_front_share, road_grade(est, vehicle))
    if pitch_acc_radps2 is not None:
        shift = c.pitch_inertia_kgm2 * np.nan_to_num(pitch_acc_radps2) / c.wheelbase_m
        total = loads.sum(axis=1)
        front = np.clip(loads[:, 0] - shift, 0.0, total)
        loads = np.column_stack([front, total - front])
    return loads, ground


def pitch_acceleration(grid: Grid) -> np.ndarray | None:
    """The body's pitch acceleration from the pitch-rate gyro (Savitzky-Golay derivative, 5
    points, quadratic, as the wheel speeds'), nose down positive [rad/s^2]; None without a gyro
    (or with one mostly missing). A dropout is bridged linearly."""
    q = grid.get("pitch_rate_radps")
    if q is None or len(q) < 5 or np.isfinite(q).mean() <= 0.9:
        return None
    ok = np.isfinite(q)
    qq = q if ok.all() else np.interp(np.arange(len(q)), np.flatnonzero(ok), q[ok])
    return savgol_filter(qq, 5, 2, deriv=1, delta=grid.dt_s)


def _wheel_speeds(grid: Grid, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Wheel speeds on the grid and their derivative (Savitzky-Golay, 5 points, quadratic).

    The slip uses the speeds themselves: smoothing would smear the onset of a lock-up, and the
    slip state filters the noise anyway."""
    n = len(grid)
    omega = np.full((n, 4), np.nan)
    alpha = np.full((n, 4), np.nan)
    for i, w in enumerate(WHEELS):
        y = grid.get(f"wheel_speed_{w}_radps")
        if y is None:
            continue
        omega[:, i] = y
        ok = np.isfinite(y)
        if n < 5 or not ok.any():
            continue
        yy = np.interp(np.arange(n), np.flatnonzero(ok), y[ok]) if not ok.all() else y
        alpha[:, i] = np.where(ok, savgol_filter(yy, 5, 2, deriv=1, delta=dt), np.nan)
    return omega, alpha


def _mark_locked(omega: np.ndarray, radii: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
    """Locked wheels by the one definition of :func:`brakelab.physics.abs_cycle.wheel_locked` (the
    wheel near standstill while the car moves, as the simulator's truth counts it), for at least
    :data:`LOCK_MIN_DURATION_S`."""
    locked = wheel_locked(v[:, None], omega * radii[None, :])
    out = np.zeros_like(locked)
    n_min = max(int(round(LOCK_MIN_DURATION_S / dt)), 1)
    for i in range(4):
        m = np.concatenate(([False], locked[:, i], [False]))
        d = np.flatnonzero(m[1:] != m[:-1])
        for a, b in zip(d[::2], d[1::2]):
            if b - a >= n_min:
                out[a:b, i] = True
    return out


def wheel_estimate(grid: Grid, est: SpeedEstimate, vehicle: Vehicle, curve: Curve,
                   pitch_loads: bool = True) -> WheelEstimate:
    """Slip, torques, forces, loads and friction used of each wheel over the event grid.
    ``pitch_loads``: the loads take the body's pitching moment from the gyro (:func:`axle_loads`);
    False for a car whose loads are quasi-static (brakelab's own simulator, eq. 2.13)."""
    dt = grid.dt_s
    n = len(grid)
    w, b, m = vehicle.wheels, vehicle.brakes, vehicle.motor
    radii = rolling_radii(vehicle, est.radius_scale)
    inertia = np.array([w.spin_inertia_front_kgm2] * 2 + [rear_wheel_inertia(vehicle)] * 2)
    omega, alpha = _wheel_speeds(grid, dt)
    v = est.v_mps
    vlow = vehicle.tyre.low_speed_threshold_mps
    slip_kin = _steady_slip(v[:, None], omega, radii[None, :], vlow)
    slip = transient_slip(v, omega, vehicle, curve, dt, est.radius_scale)
    slip[np.isnan(omega)] = np.nan

    pf, pr = grid.get("brake_pressure_front_pa"), grid.get("brake_pressure_rear_pa")
    p_axle = np.column_stack([pf if pf is not None else np.full(n, np.nan), pr if pr is not None else np.full(n, np.nan)])
    p_axle = np.where(p_axle < PRESSURE_DEADBAND_PA, 0.0, p_axle)  # NaN stays NaN
    gain = caliper_gain_nm_per_pa(b.caliper_piston_diameter_m, b.caliper_pistons, b.pad_effective_radius_m, b.pad_friction)
    t_brake = _brake_torques(np.ascontiguousarray(p_axle), np.ascontiguousarray(omega), gain, b.max_torque_front_nm,
                             b.max_torque_rear_nm, celsius_to_kelvin(b.ambient_temperature_c),
                             celsius_to_kelvin(b.fade_onset_temperature_c), celsius_to_kelvin(b.fade_full_temperature_c),
                             b.fade_friction_loss, b.pad_friction_speed_coefficient_spm, b.pad_effective_radius_m,
                             b.regular_sign_scale_radps)
    t_other = np.zeros((n, 4))  # regen and driveline drag, positive retarding
    for j, wheel in ((2, "rl"), (3, "rr")):
        tau = grid.get(f"motor_torque_{wheel}_nm")
        tau = np.zeros(n) if tau is None else np.nan_to_num(tau)
        t_mw = np.where(tau > 0.0, tau * m.reduction_ratio * m.gearbox_efficiency,
                        tau * m.reduction_ratio / m.gearbox_efficiency)  # the gearbox loses on both ways
        wj = np.nan_to_num(omega[:, j])
        t_dl = m.driveline_drag_torque_nm * _regularised_sign(wj, 1.0) + m.driveline_viscous_nms * wj
        t_other[:, j] = -t_mw + t_dl

    fz_axle, ground = axle_loads(est, vehicle, pitch_acceleration(grid) if pitch_loads else None)
    fz = np.column_stack([fz_axle[:, 0] / 2, fz_axle[:, 0] / 2, fz_axle[:, 1] / 2, fz_axle[:, 1] / 2])
    fx_torque = (t_brake + t_other + inertia * alpha) / radii  # eq. 2.10
    from_torque = np.isfinite(fx_torque) & (np.abs(omega) > HELD_OMEGA_RADPS)
    # tyre braking forces sum to the ground force less rolling resistance (eq. 2.1, 2.6)
    tyre_total = ground - w.rolling_resistance_coefficient * (fz_axle[:, 0] + fz_axle[:, 1])
    axle_force = np.full((n, 2), np.nan)
    fx = np.where(from_torque, fx_torque, np.nan)
    known = np.column_stack([from_torque[:, 0] & from_torque[:, 1], from_torque[:, 2] & from_torque[:, 3]])
    for ax in range(2):
        axle_force[known[:, ax], ax] = fx[known[:, ax], 2 * ax] + fx[known[:, ax], 2 * ax + 1]
    # an axle whose force is unknown (a held wheel): the vehicle balance less the other axle,
    # or, both unknown, the total shared by normal load
    for ax in range(2):
        other = 1 - ax
        fill = ~known[:, ax] & known[:, other]
        axle_force[fill, ax] = tyre_total[fill] - axle_force[fill, other]
    both = ~known[:, 0] & ~known[:, 1]
    share = fz_axle[both] / np.maximum(fz_axle[both].sum(axis=1, keepdims=True), 1e-9)
    axle_force[both] = tyre_total[both, None] * share
    for i in range(4):
        ax = i // 2
        partner = 2 * ax + (1 - i % 2)
        unknown = ~from_torque[:, i]
        # half the axle, or the axle less the partner wheel when that one is known
        fx[unknown, i] = np.where(from_torque[unknown, partner], axle_force[unknown, ax] - fx[unknown, partner],
                                  axle_force[unknown, ax] / 2)
    mu_used = fx / np.maximum(fz, 1.0)
    locked = _mark_locked(omega, radii, v, dt)
    return WheelEstimate(omega_radps=omega, alpha_radps2=alpha, slip_kinematic=slip_kin, slip=slip,
                         brake_torque_nm=t_brake, regen_torque_nm=t_other, fx_n=fx, fx_from_torque=from_torque,
                         fz_n=fz, mu_used=mu_used, locked=locked, axle_force_n=axle_force, axle_load_n=fz_axle,
                         total_ground_force_n=tyre_total)


def nominal_friction(mu_used: np.ndarray, fz_n: np.ndarray, vehicle: Vehicle) -> np.ndarray:
    """Friction used scaled to the tyre's nominal load (load sensitivity, brakelab.physics.tyre) [-]."""
    t = vehicle.tyre
    return mu_used / _load_factor(fz_n, t.nominal_load_n, t.load_sensitivity)

