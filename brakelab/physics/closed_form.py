"""Closed-form braking relations of the seed (chapter 2), used by design, analysis and tests.

All SI: speeds [m/s], decelerations [m/s^2] (positive = slowing down), forces [N], lengths [m].
References: seed = shared/seed (braking performance notes), equation numbers as there.
"""

from __future__ import annotations

import math

from brakelab.units import G_MPS2


def stopping_distance_constant_decel(v0_mps: float, decel_mps2: float) -> float:
    """Seed eq. 2.2: SD = V0^2 / (2 Dx) [m]."""
    return v0_mps**2 / (2.0 * decel_mps2)


def time_to_stop_constant_decel(v0_mps: float, decel_mps2: float) -> float:
    """Seed eq. 2.2: ts = V0 / Dx [s]."""
    return v0_mps / decel_mps2


def stopping_distance_with_drag(mass_kg: float, drag_factor_c: float, brake_force_n: float, v0_mps: float) -> float:
    """Seed eq. 2.3: SD = M/(2C) ln((Fb + C V0^2)/Fb), drag D_A = C V^2 [m].

    ``drag_factor_c`` = 0.5 rho Cx A [kg/m]; ``brake_force_n`` is the constant total retarding
    force other than drag (brakes, and rolling resistance if it is included by the caller).
    """
    if drag_factor_c <= 0.0:
        return mass_kg * v0_mps**2 / (2.0 * brake_force_n)
    return mass_kg / (2.0 * drag_factor_c) * math.log((brake_force_n + drag_factor_c * v0_mps**2) / brake_force_n)


def time_to_stop_with_drag(mass_kg: float, drag_factor_c: float, brake_force_n: float, v0_mps: float) -> float:
    """Time to stop under constant Fb plus drag C V^2 (integral of M dv / (Fb + C v^2)) [s]."""
    if drag_factor_c <= 0.0:
        return mass_kg * v0_mps / brake_force_n
    k = math.sqrt(drag_factor_c / brake_force_n)
    return mass_kg / math.sqrt(brake_force_n * drag_factor_c) * math.atan(k * v0_mps)


def braking_energy(mass_kg: float, v0_mps: float, vf_mps: float = 0.0) -> float:
    """Seed eq. 2.4: E = M/2 (V0^2 - Vf^2) [J]."""
    return 0.5 * mass_kg * (v0_mps**2 - vf_mps**2)


def mean_braking_power(mass_kg: float, v0_mps: float, time_to_stop_s: float) -> float:
    """Seed eq. 2.5: P = M/2 V0^2 / ts [W]."""
    return 0.5 * mass_kg * v0_mps**2 / time_to_stop_s


def grade_force(weight_n: float, grade_fraction: float, small_angle: bool = False) -> float:
    """Seed eq. 2.7 (Rg = W sin(theta)) or 2.8 (Rg = W theta), grade = rise/run [N]."""
    theta = math.atan(grade_fraction)
    return weight_n * (theta if small_angle else math.sin(theta))


def rolling_resistance_force(f_r: float, weight_n: float) -> float:
    """Seed eq. 2.6: Rx = f_r W [N]."""
    return f_r * weight_n


def axle_loads(mass_kg: float, wheelbase_m: float, cg_to_front_m: float, cg_height_m: float, decel_mps2: float) -> tuple[float, float]:
    """Dynamic axle loads (front, rear) under deceleration Dx: Wfs + h/L W/g Dx, Wrs - ... [N]."""
    w = mass_kg * G_MPS2
    lr = wheelbase_m - cg_to_front_m
    wfs = w * lr / wheelbase_m
    wrs = w * cg_to_front_m / wheelbase_m
    wd = cg_height_m / wheelbase_m * mass_kg * decel_mps2
    return wfs + wd, wrs - wd


def max_axle_brake_forces(mu_peak: float, mass_kg: float, wheelbase_m: float, cg_to_front_m: float, cg_height_m: float, decel_mps2: float) -> tuple[float, float]:
    """Seed eq. 2.13: the maximum brake force of each axle at deceleration Dx (Fig. 2.2) [N]."""
    wf, wr = axle_loads(mass_kg, wheelbase_m, cg_to_front_m, cg_height_m, decel_mps2)
    return mu_peak * wf, mu_peak * max(wr, 0.0)


def front_limit_given_rear(mu_peak: float, mass_kg: float, wheelbase_m: float, cg_to_front_m: float, cg_height_m: float, rear_force_n: float) -> float:
    """Seed eq. 2.14 (front): Fxmf = mu (Wfs + h/L Fxr) / (1 - mu h/L) [N]."""
    w = mass_kg * G_MPS2
    wfs = w * (wheelbase_m - cg_to_front_m) / wheelbase_m
    k = cg_height_m / wheelbase_m
    return mu_peak * (wfs + k * rear_force_n) / (1.0 - mu_peak * k)


def rear_limit_given_front(mu_peak: float, mass_kg: float, wheelbase_m: float, cg_to_front_m: float, cg_height_m: float, front_force_n: float) -> float:
    """Seed eq. 2.14 (rear): Fxmr = mu (Wrs - h/L Fxf) / (1 + mu h/L) [N]."""
    w = mass_kg * G_MPS2
    wrs = w * cg_to_front_m / wheelbase_m
    k = cg_height_m / wheelbase_m
    return mu_peak * (wrs - k * front_force_n) / (1.0 + mu_peak * k)


def ideal_brake_ratio(mu: float, wheelbase_m: float, cg_to_front_m: float, cg_height_m: float) -> float:
    """Seed eq. 2.16: beta_p = (a2 + mu h)/(a1 - mu h), front/rear force ratio [-]."""
    a1 = cg_to_front_m
    a2 = wheelbase_m - cg_to_front_m
    return (a2 + mu * cg_height_m) / (a1 - mu * cg_height_m)


def ideal_front_share(mu: float, wheelbase_m: float, cg_to_front_m: float, cg_height_m: float) -> float:
    """Front share of braking force that locks both axles together: beta/(1+beta) = (a2 + mu h)/L [-]."""
    return (wheelbase_m - cg_to_front_m + mu * cg_height_m) / wheelbase_m


def lockup_decel(mu: float, balance_front: float, wheelbase_m: float, cg_to_front_m: float, cg_height_m: float) -> tuple[float, str]:
    """Deceleration at which the first axle reaches its limit for a fixed front share (no aero,
    quasi-static load transfer), and which axle it is ('front' or 'rear') [m/s^2].

    Front: D = mu g (Lr/L) / (phi - mu h/L); rear: D = mu g (Lf/L) / (1 - phi + mu h/L).
    """
    L = wheelbase_m
    lr = L - cg_to_front_m
    k = cg_height_m / L
    d_front = mu * G_MPS2 * (lr / L) / (balance_front - mu * k) if balance_front - mu * k > 0 else math.inf
    d_rear = mu * G_MPS2 * (cg_to_front_m / L) / (1.0 - balance_front + mu * k)
    return (d_front, "front") if d_front <= d_rear else (d_rear, "rear")


def braking_efficiency(decel_mps2: float, mu_peak: float) -> float:
    """Seed eq. 2.17: eta_b = D_act / (mu_p g) [-]."""
    return decel_mps2 / (mu_peak * G_MPS2)


def mfdd(v0_kmh: float, s_b_m: float, s_e_m: float) -> float:
    """UN ECE R13 mean fully developed deceleration:
    d_m = (v_b^2 - v_e^2) / (25.92 (s_e - s_b)), v_b = 0.8 v0, v_e = 0.1 v0, speeds km/h [m/s^2]."""
    vb = 0.8 * v0_kmh
    ve = 0.1 * v0_kmh
    return (vb**2 - ve**2) / (25.92 * (s_e_m - s_b_m))


def peak_friction_force(mu_nominal: float, mass_kg: float, wheelbase_m: float, cg_to_front_m: float,
                        cg_height_m: float, load_sensitivity: float, nominal_load_n: float,
                        rolling_n: float = 0.0, g_mps2: float = G_MPS2) -> tuple[float, float, float]:
    """Largest tyre braking force with every wheel at its peak friction [N], and the axle loads.

    Each wheel's peak is mu_nominal x the load factor of its load (1 - k (Fz/Fz0 - 1), clamped to
    0.5..1.5, physics.tyre.load_factor); the loads follow the quasi-static transfer of the ground
    force (tyre forces plus ``rolling_n``, eq. 2.13). Solved by fixed-point iteration.
    Returns (tyre force, front axle load, rear axle load)."""
    from brakelab.physics.tyre import load_factor

    w = mass_kg * g_mps2
    lr = wheelbase_m - cg_to_front_m
    force = mu_nominal * w
    for _ in range(200):
        fz_f = (w * lr + cg_height_m * (force + rolling_n)) / wheelbase_m
        fz_f = min(max(fz_f, 0.0), w)
        fz_r = w - fz_f
        new = mu_nominal * (load_factor(fz_f / 2.0, nominal_load_n, load_sensitivity) * fz_f
                            + load_factor(fz_r / 2.0, nominal_load_n, load_sensitivity) * fz_r)
        if abs(new - force) < 1e-9 * w:
            force = new
            break
        force = new
    return force, fz_f, fz_r


def ideal_stop_distance(v0_mps: float, delay_s: float, tau_s: float, capacity_decel_mps2: float,
                        peak_decel_mps2: float, drag_per_mass_per_v2: float = 0.0, rolling_decel_mps2: float = 0.0,
                        dt_s: float = 1e-4) -> float:
    """Stopping distance of the ideal stop at peak friction [m].

    The car rolls at ``v0_mps`` for ``delay_s`` (the reaction delay: no brake yet), then the brakes
    build up through the hydraulic first-order lag ``tau_s`` towards their full capacity
    (``capacity_decel_mps2`` = sum of caliper torque / r over the effective mass), and the tyres
    give at most their peak friction: braking deceleration min(peak, capacity (1 - e^(-t/tau))),
    plus drag C v^2 / M and rolling resistance. Integrated with the midpoint rule, step ``dt_s``."""
    x = v0_mps * delay_s
    v = v0_mps
    t = 0.0
    while v > 0.0:
        tm = t + 0.5 * dt_s
        a = min(peak_decel_mps2, capacity_decel_mps2 * (1.0 - math.exp(-tm / tau_s)))
        vm = max(v - 0.5 * dt_s * (a + drag_per_mass_per_v2 * v * v + rolling_decel_mps2), 0.0)
        a += drag_per_mass_per_v2 * vm * vm + rolling_decel_mps2
        step = min(dt_s, v / a) if a > 0.0 else dt_s
        x += (v - 0.5 * a * step) * step
        v -= a * step
        t += step
        if step < dt_s:
            break
    return x
