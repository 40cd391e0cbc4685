"""Peak road friction of a braking event: a Kalman filter (filterpy) over the parameters of a
Burckhardt friction curve, iterated as an extended filter, fed with the friction each wheel used.

Measurement: the friction used mu = Fx/Fz (eq. 2.10, 2.13) scaled to the tyre's nominal load
(load sensitivity), against the wheel's transient slip; model
mu(s) = c1 (1 - exp(-c2 s)) - c3 s (``tyre-friction.md``), state ``[c1, c2, c3]``, constant over
the event (a surface change within one braking gives an average). The curve is linear in c1 and
c3, not in c2: each pass is a linear Kalman filter from the prior with the curve linearised at
the previous pass's estimate (an iterated EKF, i.e. Gauss-Newton), which does not depend on the
order of the samples as a single EKF pass does. The peak and its slip follow in closed form
(:func:`brakelab.physics.tyre.burckhardt_peak`); the peak's standard deviation comes from the
state covariance (delta method), scaled by the fit's reduced chi-square and the correlation of
neighbouring samples.

A sample's variance grows with the wheel's angular acceleration (through a lock-up the inertia
term of eq. 2.10 is as large as the brake torque and the 200 Hz wheel speed cannot follow it)
and with the curve's slope times the slip's own uncertainty (errors in variables: at small slip
a slip error of 0.005 is a large friction error). Samples next to a held wheel (brake in static
friction, torque unknown) are left out; a locked wheel's force comes from the vehicle balance.

The curve is fitted to all the samples, then again to those up to ``LOCAL_FIT_SPAN`` x its peak
slip (the peak is a local property: a tyre of another curve law falls to its slide in its own way).

The peak is *observable* only when the tyre was driven up to it: some wheel reached at least
``OBSERVE_SLIP_FRACTION`` of the estimated peak slip while using at least
``OBSERVE_MU_FRACTION`` of the estimated peak, and the relative standard deviation is below
``OBSERVE_MAX_REL_STD``, and rolling samples lie on both sides of the fitted peak. Otherwise the
answer is a lower bound: the whole car's friction used (:func:`car_friction_bound`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakelab.analysis.kalman import KalmanFilter, inv  # filterpy's, without scipy
from brakelab.analysis.wheels import Curve, WheelEstimate, _load_factor, nominal_friction
from brakelab.physics.plain import burckhardt_peak
from brakelab.vehicle.derived import rear_wheel_inertia
from brakelab.vehicle.model import Vehicle

MIN_SPEED_MPS = 3.0  # slip is ill-defined slower than this
MU_NOISE = 0.02  # friction-used noise floor (pressure, loads) [-]
SLIP_STD = 0.005  # slip uncertainty (speed estimate, transient slip model) [-]
ALPHA_WEIGHT = 0.2  # share of the inertia term I alpha taken as its uncertainty [-]
# the line pressures' timing against the wheel speeds', beyond what the vehicle file declares
# (an undeclared latency of one topic, sample timing): while the pressure ramps the brake torque
# of eq. 2.10 is off by dT/dt times this against the wheel's slip and spin-down (10 ms of wheel
# speeds late against the pressures read the peak 12 % high on the independent bench) [s]
TIMING_STD_S = 0.005
HELD_MARGIN = 2  # samples dropped either side of a held wheel (the derivative's half window)
PRIOR = Curve(1.2, 25.0, 0.5)  # a road tyre on dry asphalt (Burckhardt), as the prior mean
PRIOR_STD = (1.0, 15.0, 0.5)
C1_MIN = 0.02  # c1 kept above this and c2 within C2_RANGE between iterations (a curve that rises)
C2_RANGE = (2.0, 300.0)
ITERATIONS = 3  # Gauss-Newton iterations (relinearisations)
MAX_SAMPLES = 800  # wheel samples used at most (evenly thinned)
CHUNK = 25  # measurements per filter update
LOWER_BOUND_SAMPLES = 5  # samples averaged for the largest friction used
CORRELATED_SAMPLES = 2 * HELD_MARGIN + 1  # samples sharing one derivative window
MIN_PEAK_SLIP = 0.02  # a fitted peak at a smaller slip is not a tyre's
OBSERVE_SLIP_FRACTION = 0.8
OBSERVE_MU_FRACTION = 0.9
OBSERVE_MAX_REL_STD = 0.05
# the peak is seen only with samples on both sides of it: rolling (not locked, force from the
# torque balance) wheel samples with slip in [BELOW x s_peak, s_peak) and in
# (s_peak, max(ABOVE x s_peak, s_peak + ABOVE_MIN)], at least SIDE_SAMPLES each, using at least
# OBSERVE_MU_FRACTION of the peak. A tyre that locks within a few samples crosses that band
# once: its slide (slip near 1) says the curve falls, not where its top is.
OBSERVE_BELOW = 0.5
OBSERVE_ABOVE = 3.0
OBSERVE_ABOVE_MIN = 0.1
OBSERVE_SIDE_SAMPLES = 3
LOCAL_FIT_SPAN = 5.0  # the final fit uses the samples up to this many times the peak slip ...
LOCAL_FIT_MIN_ABOVE = 5  # ... when at least this many of them lie past the peak


@dataclass
class FrictionEstimate:
    mu_peak: float  # peak at nominal load when observable, else the largest friction used [-]
    mu_peak_std: float
    observable: bool
    reason: str  # why it is or is not observable
    slip_peak: float | None  # slip at the peak of the fitted curve [-]
    curve: Curve | None  # fitted curve (nominal load)
    mu_used_max: float  # largest friction used (nominal load, 5-sample mean) [-]
    samples: int  # measurements the filter used
    mu_used_max_std: float = math.nan  # std of mu_used_max


def _peak_with_std(x: np.ndarray, P: np.ndarray) -> tuple[float, float, float]:
    """(peak slip, peak mu, std of peak mu) by the delta method (central differences)."""
    c = x[:, 0]
    s_pk, mu_pk = burckhardt_peak(*c)
    J = np.zeros(3)
    for i in range(3):
        h = 1e-4 * max(abs(c[i]), 1e-2)
        up, dn = c.copy(), c.copy()
        up[i] += h
        dn[i] -= h
        J[i] = (burckhardt_peak(*up)[1] - burckhardt_peak(*dn)[1]) / (2 * h)
    return s_pk, mu_pk, float(math.sqrt(max(J @ P @ J, 0.0)))


def _variance(wheels: WheelEstimate, vehicle: Vehicle, timing_std_s: float = 0.0, dt_s: float = 0.005) -> np.ndarray:
    """(n, 4) variance of the friction used: the noise floor plus a share of the inertia term
    I alpha / (r Fz) and the brake torque's change over the pressures' timing against the wheel
    speeds' (``timing_std_s`` x dT/dt / (r Fz), on the grid step ``dt_s``); a force from the
    vehicle balance (held wheel) gets 1.5 x the floor."""
    radii = np.array([vehicle.wheels.rolling_radius_front_m] * 2 + [vehicle.wheels.rolling_radius_rear_m] * 2)
    inertia = np.array([vehicle.wheels.spin_inertia_front_kgm2] * 2 + [rear_wheel_inertia(vehicle)] * 2)
    fz = np.maximum(wheels.fz_n, 1.0)
    inertia_term = np.abs(inertia * np.nan_to_num(wheels.alpha_radps2)) / radii / fz
    var = MU_NOISE**2 + (ALPHA_WEIGHT * inertia_term) ** 2
    torque = np.nan_to_num(wheels.brake_torque_nm)
    if len(torque) > 1 and timing_std_s > 0:
        timing_term = timing_std_s * np.abs(np.gradient(torque, dt_s, axis=0)) / radii / fz
        var = var + timing_term**2
    return np.where(wheels.fx_from_torque, var, (1.5 * MU_NOISE) ** 2)


def friction_samples(wheels: WheelEstimate, v_mps: np.ndarray, vehicle: Vehicle,
                     with_rolling: bool = False) -> tuple[np.ndarray, ...]:
    """(sample index, slip, nominal-load friction used, variance) of the usable wheel samples,
    in time order (wheels interleaved); with ``with_rolling`` also whether each is a rolling
    wheel's (force from its torque balance, not locked)."""
    return _samples(wheels, v_mps, nominal_friction(wheels.mu_used, wheels.fz_n, vehicle), _variance(wheels, vehicle),
                    with_rolling)


def _samples(wheels: WheelEstimate, v_mps: np.ndarray, mu: np.ndarray, var: np.ndarray,
             with_rolling: bool) -> tuple[np.ndarray, ...]:
    """:func:`friction_samples` from the nominal-load friction used ``mu`` and its variance
    ``var`` (:func:`nominal_friction`, :func:`_variance`), which the caller may have already."""
    near_held = ~wheels.fx_from_torque
    for shift in range(1, HELD_MARGIN + 1):
        near_held[shift:] |= ~wheels.fx_from_torque[:-shift]
        near_held[:-shift] |= ~wheels.fx_from_torque[shift:]
    ok = wheels.fx_from_torque & ~near_held
    ok |= ~wheels.fx_from_torque & wheels.locked  # a locked slide: force from the vehicle balance
    ok &= (v_mps > MIN_SPEED_MPS)[:, None] & np.isfinite(mu) & np.isfinite(wheels.slip)
    ok &= (wheels.slip >= 0.0) & (wheels.slip <= 1.0)
    k_idx, w_idx = np.nonzero(ok)
    order = np.lexsort((w_idx, k_idx))
    k_idx, w_idx = k_idx[order], w_idx[order]
    out = (k_idx, wheels.slip[k_idx, w_idx], mu[k_idx, w_idx], var[k_idx, w_idx])
    if with_rolling:  # the sample's force from the wheel's torque balance, and not locked
        return (*out, wheels.fx_from_torque[k_idx, w_idx] & ~wheels.locked[k_idx, w_idx])
    return out


def _fit(slip: np.ndarray, mu: np.ndarray, var: np.ndarray, x_lin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One Gauss-Newton step as a linear Kalman filter (filterpy) from the prior, with the
    curve linearised at ``x_lin``: z - h(x_lin) + H x_lin = H x + noise. The measurements go
    in blocks of CHUNK (a static state: the same result as one at a time); the last block is
    padded with rows that carry no information (H = 0). Returns (x, P)."""
    c1, c2, c3 = x_lin[:, 0]
    e = np.exp(-c2 * slip)
    H = np.column_stack([1.0 - e, c1 * slip * e, -slip])  # d mu / d (c1, c2, c3)
    h = c1 * (1.0 - e) - c3 * slip
    z = mu - h + H @ x_lin[:, 0]
    # errors in variables: the slip's own uncertainty seen through the curve's slope
    r = var + ((c1 * c2 * e - c3) * SLIP_STD) ** 2
    n = len(slip)
    pad = (-n) % CHUNK
    H = np.vstack([H, np.zeros((pad, 3))])
    z = np.concatenate([z, np.zeros(pad)])[:, None]
    r = np.concatenate([r, np.ones(pad)])
    blocks = (n + pad) // CHUNK
    R = np.zeros((blocks, CHUNK, CHUNK))  # the blocks' diag(r), built at once
    R[:, np.arange(CHUNK), np.arange(CHUNK)] = r.reshape(blocks, CHUNK)
    kf = KalmanFilter(dim_x=3, dim_z=CHUNK)
    kf.inv = inv  # numpy.linalg.inv's result, with less overhead (brakelab.analysis.kalman.inv)
    kf.x = np.array([[PRIOR.c1], [PRIOR.c2], [PRIOR.c3]])
    kf.P = np.diag(np.square(PRIOR_STD))
    for j in range(blocks):
        sl = slice(j * CHUNK, (j + 1) * CHUNK)
        kf.R = R[j]  # the filter's own R: update(z, None, H) uses it as it is (a given R is tested with isscalar)
        kf.update(z[sl], None, H[sl])
    x = kf.x.copy()
    x[0, 0] = max(x[0, 0], C1_MIN)
    x[1, 0] = min(max(x[1, 0], C2_RANGE[0]), C2_RANGE[1])
    x[2, 0] = max(x[2, 0], 0.0)
    return x, kf.P


def _curve(x: np.ndarray, slip: np.ndarray) -> np.ndarray:
    c1, c2, c3 = x[:, 0]
    return c1 * (1.0 - np.exp(-c2 * slip)) - c3 * slip


def estimate_friction(wheels: WheelEstimate, v_mps: np.ndarray, vehicle: Vehicle, *, timing_std_s: float = TIMING_STD_S,
                      dt_s: float = 0.005) -> FrictionEstimate:
    """Iterated Kalman filter over the curve parameters; peak mu with its std and the
    observability flag. ``timing_std_s``: the pressures' timing against the wheel speeds beyond
    the declared latencies (0 for a log whose timing is exact by construction, a simulator's);
    ``dt_s`` the grid step."""
    mu_nom = nominal_friction(wheels.mu_used, wheels.fz_n, vehicle)  # (once)
    var_all = _variance(wheels, vehicle, timing_std_s, dt_s)
    k_idx, slip, mu, var, rolling = _samples(wheels, v_mps, mu_nom, var_all, with_rolling=True)
    used_max, used_std = _largest_used(mu_nom, wheels, v_mps, var_all)
    bound, bound_std = car_friction_bound(wheels, v_mps, vehicle)
    if len(k_idx) < 5:
        return FrictionEstimate(bound, bound_std, False, "too few wheel samples with a known braking force",
                                None, None, used_max, len(k_idx), used_std)
    if len(k_idx) > MAX_SAMPLES:  # evenly thinned: neighbouring samples share the derivative's window
        keep = np.linspace(0, len(k_idx) - 1, MAX_SAMPLES).round().astype(int)
        slip, mu, var, rolling = slip[keep], mu[keep], var[keep], rolling[keep]
    reached = float(np.max(slip))
    x = np.array([[PRIOR.c1], [PRIOR.c2], [PRIOR.c3]])
    for _ in range(ITERATIONS):
        x, P = _fit(slip, mu, var, x)
    # the peak from the samples around it: the curve law's shape far past the peak (the fall to
    # a slide at slip 1) is the tyre's own, and a curve of another law fitted to both pulls the
    # peak towards the slide, whose samples are many (a magic-formula tyre falling 25 % within
    # 5 x its peak slip read 7 % low); the final iterations use the slips up to LOCAL_FIT_SPAN x
    # the first fit's peak slip
    s_pk0 = burckhardt_peak(*x[:, 0])[0]
    if s_pk0 >= MIN_PEAK_SLIP:
        local = slip <= max(LOCAL_FIT_SPAN * s_pk0, s_pk0 + OBSERVE_ABOVE_MIN)
        if np.count_nonzero(local & (slip > s_pk0)) >= LOCAL_FIT_MIN_ABOVE:
            slip, mu, var, rolling = slip[local], mu[local], var[local], rolling[local]
            for _ in range(ITERATIONS):
                x, P = _fit(slip, mu, var, x)
    # the filter's covariance knows only white noise: scale it by the fit's reduced chi-square
    # and by the correlation of neighbouring samples (they share the derivative's window)
    resid = mu - _curve(x, slip)
    c1, c2, c3 = x[:, 0]
    r_eff = var + ((c1 * c2 * np.exp(-c2 * slip) - c3) * SLIP_STD) ** 2
    chi2 = float(np.sum(resid**2 / r_eff)) / max(len(slip) - 3, 1)
    P = P * max(chi2, 1.0) * CORRELATED_SAMPLES
    s_pk, mu_pk, mu_std = _peak_with_std(x, P)
    curve = Curve(*x[:, 0].tolist())
    if not (mu_pk > 0.0 and s_pk >= MIN_PEAK_SLIP):
        return FrictionEstimate(bound, bound_std, False, f"no peak in the fitted curve (peak slip {s_pk:.3f})",
                                None, curve, used_max, len(k_idx), used_std)
    near = slip >= OBSERVE_SLIP_FRACTION * s_pk
    used_near = float(np.max(mu[near])) if near.any() else 0.0
    hi = max(OBSERVE_ABOVE * s_pk, s_pk + OBSERVE_ABOVE_MIN)
    strong = rolling & (mu >= OBSERVE_MU_FRACTION * mu_pk)
    n_below = int(np.count_nonzero(strong & (slip >= OBSERVE_BELOW * s_pk) & (slip < s_pk)))
    n_above = int(np.count_nonzero(strong & (slip > s_pk) & (slip <= hi)))
    if reached < OBSERVE_SLIP_FRACTION * s_pk:
        reason = f"slip reached {reached:.3f}, below {OBSERVE_SLIP_FRACTION} x the peak slip {s_pk:.3f}"
    elif used_near < OBSERVE_MU_FRACTION * mu_pk:
        reason = f"friction used reached {used_near:.3f}, below {OBSERVE_MU_FRACTION} x the fitted peak {mu_pk:.3f}"
    elif min(n_below, n_above) < OBSERVE_SIDE_SAMPLES:
        reason = (f"too few rolling samples either side of the fitted peak slip {s_pk:.3f} ({n_below} below, "
                  f"{n_above} above, at least {OBSERVE_SIDE_SAMPLES} each within {OBSERVE_MU_FRACTION:.0%} of the "
                  f"peak): the tyre passed the peak too fast (a sudden lock-up) to see it")
    elif mu_std > OBSERVE_MAX_REL_STD * mu_pk:
        reason = f"peak uncertain: std {mu_std:.3f} above {OBSERVE_MAX_REL_STD:.0%} of the fitted {mu_pk:.3f}"
    else:
        return FrictionEstimate(mu_pk, mu_std, True, f"tyre driven to slip {reached:.3f} past the peak slip {s_pk:.3f} "
                                f"({n_below} rolling samples below it, {n_above} above)",
                                s_pk, curve, used_max, len(k_idx), used_std)
    return FrictionEstimate(bound, bound_std, False, reason, s_pk, curve, used_max, len(k_idx), used_std)


def car_friction_bound(wheels: WheelEstimate, v_mps: np.ndarray, vehicle: Vehicle) -> tuple[float, float]:
    """A lower bound of the nominal-load peak friction from the whole car: the largest (5-sample
    mean) ``sum Fx / sum(lf(Fz_i) Fz_i)``, the tyres' braking force from the vehicle balance
    (eq. 2.1: m D - drag - rolling) over the normal loads weighted by the load sensitivity
    ``lf``. No tyre uses more than its peak, so their sum cannot either; and it needs no share of
    the force or the load transfer between the wheels (a pitching body moves load between the
    axles that the quasi-static eq. 2.13 puts elsewhere, which makes one wheel's friction used
    read high). Its std: the noise floor over the mean, and the IMU's (a scale error)."""
    t = vehicle.tyre
    fz = np.nan_to_num(wheels.fz_n)
    weighted = np.sum(fz * _load_factor(np.maximum(fz, 1.0), t.nominal_load_n, t.load_sensitivity), axis=1)
    mu = np.where((v_mps > MIN_SPEED_MPS) & (weighted > 0), wheels.total_ground_force_n / np.maximum(weighted, 1.0), np.nan)
    if len(mu) >= LOWER_BOUND_SAMPLES:
        mu = np.convolve(mu, np.ones(LOWER_BOUND_SAMPLES) / LOWER_BOUND_SAMPLES, "valid")
    if not np.isfinite(mu).any():
        return math.nan, math.nan
    return float(np.nanmax(mu)), MU_NOISE / math.sqrt(LOWER_BOUND_SAMPLES)


def _largest_used(mu_nom: np.ndarray, wheels: WheelEstimate, v_mps: np.ndarray, var: np.ndarray) -> tuple[float, float]:
    """Largest nominal-load friction used, over well-measured samples only (a rolling wheel with
    a small inertia term, or a locked wheel whose force comes from the vehicle balance), as a
    5-sample mean; and its std."""
    known = wheels.fx_from_torque | wheels.locked
    ok = known & (v_mps > MIN_SPEED_MPS)[:, None] & np.isfinite(mu_nom) & (var <= (2 * MU_NOISE) ** 2)
    vals = np.where(ok, mu_nom, np.nan)
    if len(vals) >= LOWER_BOUND_SAMPLES:
        kernel = np.ones(LOWER_BOUND_SAMPLES) / LOWER_BOUND_SAMPLES
        vals = np.column_stack([np.convolve(vals[:, i], kernel, "valid") for i in range(vals.shape[1])])
    if not np.isfinite(vals).any():
        return math.nan, math.nan
    return float(np.nanmax(vals)), MU_NOISE / math.sqrt(LOWER_BOUND_SAMPLES)
