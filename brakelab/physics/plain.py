"""The physics the analysis shares with the simulator, without numba (issue 12: start-up).

The simulator's kernels (``tyre``, ``brakes``, ``motion``, ``load_transfer``) are scalar functions
compiled with numba's ``@njit``: the simulation's time loop calls them millions of times. The
analysis of a log calls the same formulas over whole arrays at once, and must not import numba
(0.8 s and about 60 MB before anything runs). So here are the same formulas for numpy arrays
(and, for the transient slip's sequential loop, as plain-float Python), written term for term as
the kernels are, so that they agree to the last bit on finite input;
``tests/test_physics_plain.py`` checks each against its kernel on random inputs. A change to a
kernel must be made here too (that test fails otherwise).
"""

from __future__ import annotations

import math
from math import exp

import numpy as np


def burckhardt_peak(c1: float, c2: float, c3: float) -> tuple[float, float]:
    """(slip at the peak, peak mu) of the Burckhardt curve, closed form (dmu/ds = 0)."""
    if c3 <= 0.0:
        return 1.0, c1 * (1.0 - math.exp(-c2))
    s = math.log(c1 * c2 / c3) / c2
    s = min(max(s, 0.0), 1.0)
    return s, c1 * (1.0 - math.exp(-c2 * s)) - c3 * s


# --- tyre (brakelab.physics.tyre) ---------------------------------------------------------------

def steady_slip(speed_mps, omega_radps, radius_m, low_speed_mps) -> np.ndarray:
    """tyre.steady_slip over arrays: (V - omega r) / max(|V|, Vlow) [-]."""
    v = np.asarray(speed_mps, dtype=float)
    return (v - omega_radps * radius_m) / np.maximum(np.abs(v), low_speed_mps)


def load_factor(fz_n, nominal_load_n: float, sensitivity: float) -> np.ndarray:
    """tyre.load_factor over arrays: 1 - k (Fz/Fz0 - 1) within [0.5, 1.5] [-]."""
    f = 1.0 - sensitivity * (np.asarray(fz_n, dtype=float) / nominal_load_n - 1.0)
    return np.minimum(np.maximum(f, 0.5), 1.5)


def relaxation_length(slip: float, sigma0_m: float, c1: float, c2: float, c3: float) -> float:
    """Effective relaxation length: sigma0 x (secant / initial slope) of the curve, >= 2 % of sigma0 [m].
    The simulator's kernel ``tyre.relaxation_length`` is this function compiled by numba."""
    s = abs(slip)
    if s < 1e-4:
        return sigma0_m
    s_curve = min(s, 1.0)
    secant = (c1 * (1.0 - math.exp(-c2 * s_curve)) - c3 * s_curve) / s
    ratio = secant / (c1 * c2 - c3)  # tyre.initial_slope
    return sigma0_m * max(ratio, 0.02)


def slip_state_step(slip: float, speed_mps: float, omega_radps: float, radius_m: float,
                    sigma_eff_m: float, dt_s: float) -> float:
    """One step of sigma d(kappa)/dt = (V - omega r) - |V| kappa, implicit in the |V| kappa term [-].
    The simulator's kernel ``tyre.slip_state_step`` is this function compiled by numba."""
    return (slip + dt_s * (speed_mps - omega_radps * radius_m) / sigma_eff_m) / (1.0 + dt_s * abs(speed_mps) / sigma_eff_m)


def slip_state_series(v_mps, omega_radps, radius_m: float, sigma0_m: float, c1: float, c2: float, c3: float,
                      dt_s: float, substeps: int) -> np.ndarray:
    """The slip state of one wheel over a series of samples (``v_mps``, ``omega_radps``: indexable,
    at least one sample, a step ``dt_s`` apart) [-]: from the kinematic slip of the first sample
    (0 at 0.1 m/s or less), :func:`relaxation_length` then :func:`slip_state_step` in ``substeps``
    sub-steps a step, the speeds interpolated linearly to the end of each sub-step (as the
    simulator's step takes them).

    The two functions are written out inline, with the same operations in the same order (two
    calls per sub-step were half of a campaign run's analysis): bit for bit the same result.
    Sequential, in plain floats: the analysis runs it on lists; a process that has numba loaded
    anyway (a campaign worker, which simulates) runs ``tyre.slip_state_series``, this function
    compiled, on arrays (``tests/test_physics_plain.py`` checks the two agree bit for bit)."""
    n = len(v_mps)
    out = np.zeros(n)
    h = dt_s / substeps
    slope = c1 * c2 - c3  # tyre.initial_slope
    fractions = [(j + 1) / substeps for j in range(substeps)]
    kap = 0.0
    if v_mps[0] > 0.1:
        kap = (v_mps[0] - omega_radps[0] * radius_m) / v_mps[0]
    out[0] = kap
    for k in range(1, n):
        v0, w0 = v_mps[k - 1], omega_radps[k - 1]
        dv, dw = v_mps[k] - v0, omega_radps[k] - w0
        for f in fractions:
            s = abs(kap)
            if s < 1e-4:
                sig = sigma0_m
            else:
                s_curve = 1.0 if 1.0 < s else s  # min(s, 1.0)
                ratio = (c1 * (1.0 - exp(-c2 * s_curve)) - c3 * s_curve) / s / slope
                sig = sigma0_m * (0.02 if 0.02 > ratio else ratio)  # max(ratio, 0.02)
            vv = v0 + dv * f
            kap = (kap + h * (vv - (w0 + dw * f) * radius_m) / sig) / (1.0 + h * abs(vv) / sig)
        out[k] = kap
    return out


# --- motion (brakelab.physics.motion) -----------------------------------------------------------

def drag_force(speed_mps, rho_kgpm3: float, cx: float, area_m2: float) -> np.ndarray:
    """motion.drag_force over arrays [N]."""
    v = np.asarray(speed_mps, dtype=float)
    return 0.5 * rho_kgpm3 * cx * area_m2 * v * np.abs(v)


def downforce(speed_mps, rho_kgpm3: float, cz: float, area_m2: float) -> np.ndarray:
    """motion.downforce over arrays [N]."""
    v = np.asarray(speed_mps, dtype=float)
    return 0.5 * rho_kgpm3 * cz * area_m2 * v * v


def regularised_sign(x, scale: float) -> np.ndarray:
    """motion.regularised_sign over arrays: x / sqrt(x^2 + scale^2) [-]."""
    x = np.asarray(x, dtype=float)
    return x / np.sqrt(x * x + scale * scale)


# --- brakes (brakelab.physics.brakes) -----------------------------------------------------------

def caliper_gain_nm_per_pa(piston_diameter_m: float, pistons: int, pad_radius_m: float, pad_friction: float) -> float:
    """Brake torque per unit line pressure of one caliper [N m/Pa].

    Opposed pistons: the clamp force on each pad is p times the area of pistons/2 pistons; two
    friction faces: T = 2 mu_pad (pistons/2 pi d^2/4) p r_eff  (FENICE: 6.74 N m/bar).
    """
    area_one_side = pistons / 2 * math.pi * piston_diameter_m**2 / 4.0
    return 2.0 * pad_friction * area_one_side * pad_radius_m


def pad_friction_factor(disc_temp_k, rubbing_speed_mps, onset_k: float, full_k: float,
                        fade_loss: float, speed_coefficient_spm: float) -> np.ndarray:
    """brakes.pad_friction_factor over arrays [-]."""
    x = (np.asarray(disc_temp_k, dtype=float) - onset_k) / (full_k - onset_k)
    x = np.minimum(np.maximum(x, 0.0), 1.0)
    return (1.0 - fade_loss * x) * np.maximum(1.0 - speed_coefficient_spm * np.asarray(rubbing_speed_mps), 0.5)


def brake_capacity(line_pressure_pa, gain_nm_per_pa: float, friction_factor, max_torque_nm) -> np.ndarray:
    """brakes.brake_capacity over arrays [N m]."""
    return np.minimum(np.maximum(np.asarray(line_pressure_pa, dtype=float), 0.0) * gain_nm_per_pa * friction_factor,
                      max_torque_nm)


# --- load transfer (brakelab.physics.load_transfer) ---------------------------------------------

def axle_normal_loads(mass_kg: float, g_mps2: float, grade_angle_rad: float, wheelbase_m: float,
                      cg_to_front_m: float, cg_height_m: float, ground_braking_force_n, downforce_n,
                      downforce_front_share: float) -> tuple[np.ndarray, np.ndarray]:
    """load_transfer.axle_normal_loads over arrays: (front, rear) axle normal loads [N]."""
    w_normal = mass_kg * g_mps2 * math.cos(grade_angle_rad)
    lr = wheelbase_m - cg_to_front_m
    fz_f = (w_normal * lr + cg_height_m * np.asarray(ground_braking_force_n, dtype=float)) / wheelbase_m \
        + downforce_front_share * downforce_n
    fz_r = w_normal + downforce_n - fz_f
    return np.maximum(fz_f, 0.0), np.maximum(fz_r, 0.0)
