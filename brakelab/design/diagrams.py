"""Brake design diagrams of the seed (chapter 2) computed for a vehicle: numbers only, no plotting.

All quasi-static, flat road, no aerodynamic load (the seed's assumptions for Fig. 2.2-2.4).
Forces are axle forces at the road [N], positive retarding; decelerations [m/s^2] positive
when slowing down; balance = front share of friction brake force [-].

- :func:`axle_force_limits`: maximum axle braking forces against deceleration (Fig. 2.2, eq. 2.13).
- :func:`installed_distribution`: the car's friction brake distribution: balance, proportioning
  valve knee and the torque limits per wheel (eq. 2.11, F = T / r).
- :func:`regen_force_limit`: the largest regenerative braking force of the two rear motors at a
  speed (motor envelope or accumulator charge limit).
- :func:`force_diagram`: front-vs-rear braking force diagram (Fig. 2.3, eq. 2.14).
- :func:`balance_diagram`: ideal balance (eq. 2.16) and braking efficiency (eq. 2.17) against mu.
- :func:`slip_curves`: friction against slip of the surfaces (Fig. 2.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import minimize_scalar

from brakelab.errors import BrakelabInputError
from brakelab.physics import brakes, motor, tyre
from brakelab.physics import closed_form as cf
from brakelab.physics.accumulator import PackParams, cell_parameters, max_charge_current_pack
from brakelab.units import G_MPS2, kmh_to_mps, radps_to_rpm, rpm_to_radps
from brakelab.vehicle.derived import rear_wheel_inertia
from brakelab.vehicle.model import Vehicle

if TYPE_CHECKING:  # pandas (0.4 s, 40 MB) is imported by the tables, not by the diagrams the report draws
    import pandas as pd


def _geometry(vehicle: Vehicle) -> tuple[float, float, float, float]:
    c = vehicle.chassis
    return c.mass_kg, c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m


def _check_mu(mu: float, vehicle: Vehicle, field: str = "mu") -> None:
    """mu must be positive and leave the front axle below the tipping point (mu h < a1)."""
    m, L, a1, h = _geometry(vehicle)
    if not (mu > 0.0 and math.isfinite(mu)):
        raise BrakelabInputError("friction coefficient must be positive", field=field, expected="> 0", found=mu)
    if mu * h >= a1:
        raise BrakelabInputError(
            "friction so high that the car would tip over the front axle (mu h >= a1, eq. 2.16)",
            field=field,
            expected=f"< {a1 / h:.2f}",
            found=mu,
        )


# --- Fig. 2.2 -----------------------------------------------------------------------------


@dataclass(frozen=True)
class AxleForceLimits:
    """Fig. 2.2: maximum axle brake forces against deceleration, and the installed balance."""

    mu: float
    balance_front: float
    decel_mps2: np.ndarray
    front_max_n: np.ndarray  # eq. 2.13, front
    rear_max_n: np.ndarray  # eq. 2.13, rear (clipped at zero)
    front_installed_n: np.ndarray  # balance x M Dx
    rear_installed_n: np.ndarray
    lockup_decel_mps2: float  # first axle at its limit with the installed balance
    lockup_axle: str
    lockup_force_n: float  # installed force of that axle at lock-up
    efficiency: float  # eq. 2.17 at that deceleration

    def table(self, step_mps2: float = 2.0) -> pd.DataFrame:
        """Values every ``step_mps2`` and at the lock-up deceleration (the lines are straight)."""
        d = np.append(np.arange(0.0, self.decel_mps2[-1] + 1e-9, step_mps2), self.lockup_decel_mps2)
        d = np.unique(d[d <= self.decel_mps2[-1]])
        at = lambda y: np.interp(d, self.decel_mps2, y)  # noqa: E731
        import pandas as pd

        return pd.DataFrame(
            {
                "decel [m/s^2]": d,
                "front max [N]": at(self.front_max_n),
                "rear max [N]": at(self.rear_max_n),
                "front installed [N]": at(self.front_installed_n),
                "rear installed [N]": at(self.rear_installed_n),
            }
        )


def axle_force_limits(vehicle: Vehicle, mu: float, points: int = 201) -> AxleForceLimits:
    """Maximum axle braking forces for decelerations 0 .. mu g (seed eq. 2.13, Fig. 2.2)."""
    _check_mu(mu, vehicle)
    m, L, a1, h = _geometry(vehicle)
    phi = vehicle.brakes.balance_front
    decel = np.linspace(0.0, mu * G_MPS2, points)
    limits = np.array([cf.max_axle_brake_forces(mu, m, L, a1, h, d) for d in decel])
    d_lock, axle = cf.lockup_decel(mu, phi, L, a1, h)
    return AxleForceLimits(
        mu=mu,
        balance_front=phi,
        decel_mps2=decel,
        front_max_n=limits[:, 0],
        rear_max_n=limits[:, 1],
        front_installed_n=phi * m * decel,
        rear_installed_n=(1.0 - phi) * m * decel,
        lockup_decel_mps2=d_lock,
        lockup_axle=axle,
        lockup_force_n=(phi if axle == "front" else 1.0 - phi) * m * d_lock,
        efficiency=cf.braking_efficiency(d_lock, mu),
    )


# --- installed friction distribution ---------------------------------------------------------


@dataclass(frozen=True)
class InstalledDistribution:
    """Friction brake forces of the car against the total torque request (four wheels)."""

    torque_request_nm: np.ndarray
    front_torque_wheel_nm: np.ndarray
    rear_torque_wheel_nm: np.ndarray
    front_force_n: np.ndarray  # axle, 2 T_f / r_f (eq. 2.11)
    rear_force_n: np.ndarray
    knee_request_nm: float | None  # request at the proportioning valve knee (None: no valve)

    def decel(self, mass_kg: float) -> np.ndarray:
        """(Ff + Fr) / M [m/s^2]."""
        return (self.front_force_n + self.rear_force_n) / mass_kg


def rear_wheel_torque(nominal_nm: np.ndarray, vehicle: Vehicle) -> np.ndarray:
    """Rear torque per wheel after the proportioning valve (:func:`brakes.proportioning_valve`
    applied to torque, which is proportional to pressure): above ``prop_valve_cut_torque_nm``
    it rises ``1 / prop_valve_cut_factor`` as fast [N m] (limits not applied)."""
    b = vehicle.brakes
    nominal = np.asarray(nominal_nm, dtype=float)
    if not b.prop_valve_enabled:
        return nominal
    return np.array(
        [brakes.proportioning_valve(x, b.prop_valve_cut_torque_nm, b.prop_valve_cut_factor) for x in nominal]
    )


def installed_distribution(vehicle: Vehicle, points: int = 801) -> InstalledDistribution:
    """The installed split: request x balance per axle, halved per wheel, the rear through the
    proportioning valve, each wheel clamped at its torque limit, forces F = T / r (eq. 2.11).

    The request runs from zero to the point where both axles sit at their limits.
    """
    b = vehicle.brakes
    w = vehicle.wheels
    phi = b.balance_front
    # nominal rear torque per wheel at which the valve output reaches the rear limit
    rear_sat_nominal = b.max_torque_rear_nm
    if b.prop_valve_enabled:
        rear_sat_nominal = brakes.proportioning_valve_inverse(
            b.max_torque_rear_nm, b.prop_valve_cut_torque_nm, b.prop_valve_cut_factor
        )
    ends = []
    if phi > 0.0:
        ends.append(2.0 * b.max_torque_front_nm / phi)
    if phi < 1.0:
        ends.append(2.0 * rear_sat_nominal / (1.0 - phi))
    request = np.linspace(0.0, 1.05 * max(ends), points)
    front_nominal = 0.5 * phi * request
    rear_nominal = 0.5 * (1.0 - phi) * request
    front = np.minimum(front_nominal, b.max_torque_front_nm)
    rear = np.minimum(rear_wheel_torque(rear_nominal, vehicle), b.max_torque_rear_nm)
    knee = None
    if b.prop_valve_enabled and phi < 1.0:
        knee = 2.0 * b.prop_valve_cut_torque_nm / (1.0 - phi)
    return InstalledDistribution(
        torque_request_nm=request,
        front_torque_wheel_nm=front,
        rear_torque_wheel_nm=rear,
        front_force_n=2.0 * front / w.rolling_radius_front_m,
        rear_force_n=2.0 * rear / w.rolling_radius_rear_m,
        knee_request_nm=knee,
    )


@dataclass(frozen=True)
class Lockup:
    """Where a brake distribution first reaches a limit on a surface of friction ``mu``."""

    mu: float
    decel_mps2: float
    front_force_n: float
    rear_force_n: float
    limited_by: str  # "front", "rear" (that axle reaches mu x its load) or "torque" (both clamped)

    @property
    def efficiency(self) -> float:
        """Seed eq. 2.17 [-]."""
        return cf.braking_efficiency(self.decel_mps2, self.mu)


def first_lockup(vehicle: Vehicle, mu: float, front_force_n: np.ndarray, rear_force_n: np.ndarray) -> Lockup:
    """Walk a distribution (increasing forces) until an axle reaches its adhesion limit of
    eq. 2.13 at the deceleration the forces give; linear interpolation between points."""
    _check_mu(mu, vehicle)
    m, L, a1, h = _geometry(vehicle)
    front = np.asarray(front_force_n, dtype=float)
    rear = np.asarray(rear_force_n, dtype=float)
    decel = (front + rear) / m
    wf, wr = cf.axle_loads(m, L, a1, h, decel)
    margin_f = front - mu * wf
    margin_r = rear - mu * np.maximum(wr, 0.0)
    margin = np.maximum(margin_f, margin_r)
    over = np.flatnonzero(margin >= 0.0)
    if over.size == 0:
        return Lockup(mu, float(decel[-1]), float(front[-1]), float(rear[-1]), "torque")
    k = int(over[0])
    axle = "front" if margin_f[k] >= margin_r[k] else "rear"
    if k == 0:
        return Lockup(mu, float(decel[0]), float(front[0]), float(rear[0]), axle)
    g = margin_f if axle == "front" else margin_r
    s = g[k - 1] / (g[k - 1] - g[k])
    lerp = lambda x: float(x[k - 1] + s * (x[k] - x[k - 1]))  # noqa: E731
    return Lockup(mu, lerp(decel), lerp(front), lerp(rear), axle)


# --- effective limits: load sensitivity and spin inertia ------------------------------------


@dataclass(frozen=True)
class EffectiveLockup:
    """Where the installed distribution first locks an axle with the tyres' load sensitivity and
    the wheels' and motor rotors' spin inertia (what the simulator does), next to eq. 2.13-2.17."""

    mu: float  # nominal peak friction (at the tyre's nominal load)
    decel_mps2: float  # vehicle deceleration at the first lock-up
    axle: str  # "front", "rear" or "torque" (both clamped before either locks)
    front_force_n: float  # ground forces at that point
    rear_force_n: float
    torque_request_nm: float  # total friction torque asked (four wheels)
    mu_front: float  # peak friction of a front tyre at its load there
    mu_rear: float
    attainable_decel_mps2: float  # every wheel at its peak at its load (the most the car can do)

    @property
    def ground_balance(self) -> float:
        """Front share of the ground braking force at the lock-up (the effective balance) [-]."""
        return self.front_force_n / (self.front_force_n + self.rear_force_n)

    @property
    def efficiency(self) -> float:
        """eq. 2.17 with the effective deceleration: D / (mu g) [-]."""
        return cf.braking_efficiency(self.decel_mps2, self.mu)

    @property
    def efficiency_attainable(self) -> float:
        """D over the attainable deceleration with load sensitivity [-]."""
        return self.decel_mps2 / self.attainable_decel_mps2


def effective_lockup(vehicle: Vehicle, mu: float, points: int = 4001) -> EffectiveLockup:
    """First lock-up of the installed distribution (balance, valve, torque limits) on a flat road
    without drag, with what eq. 2.13-2.17 leave out:

    - each wheel's spin inertia, the rears' including their motor rotor (``rear_wheel_inertia``):
      at deceleration D a wheel's ground force is T / r - I D / r^2 (eq. 2.10), so part of the
      rear torque stops the rotors and the ground balance moves forward;
    - load sensitivity: a tyre's peak is mu x (1 - k (Fz/Fz0 - 1)) (``physics.tyre.load_factor``),
      so the more loaded fronts have less;
    - rolling resistance, which decelerates the car and transfers load like a brake force.

    The car's deceleration is (sum T / r + rolling) / M_eff with M_eff = M + sum I / r^2; the loads
    follow the ground force (tyres plus rolling, as in the simulator). Walks the torque request up
    to the first axle at its peak, interpolating between points."""
    _check_mu(mu, vehicle)
    m, L, a1, h = _geometry(vehicle)
    w, t = vehicle.wheels, vehicle.tyre
    i_f, i_r = w.spin_inertia_front_kgm2, rear_wheel_inertia(vehicle)
    r_f, r_r = w.rolling_radius_front_m, w.rolling_radius_rear_m
    weight = m * G_MPS2
    rolling = w.rolling_resistance_coefficient * weight
    m_eff = m + 2 * i_f / r_f**2 + 2 * i_r / r_r**2
    inst = installed_distribution(vehicle, points)
    decel = (2 * inst.front_torque_wheel_nm / r_f + 2 * inst.rear_torque_wheel_nm / r_r + rolling) / m_eff
    front = 2 * inst.front_torque_wheel_nm / r_f - 2 * i_f * decel / r_f**2
    rear = 2 * inst.rear_torque_wheel_nm / r_r - 2 * i_r * decel / r_r**2
    fz_f = np.clip((weight * (L - a1) + h * (front + rear + rolling)) / L, 0.0, weight)
    fz_r = weight - fz_f
    mu_f = mu * np.array([tyre.load_factor(x / 2.0, t.nominal_load_n, t.load_sensitivity) for x in fz_f.tolist()])
    mu_r = mu * np.array([tyre.load_factor(x / 2.0, t.nominal_load_n, t.load_sensitivity) for x in fz_r.tolist()])
    margin_f = front - mu_f * fz_f
    margin_r = rear - mu_r * fz_r
    attainable = cf.peak_friction_force(mu, m, L, a1, h, t.load_sensitivity, t.nominal_load_n, rolling)[0] / m
    over = np.flatnonzero(np.maximum(margin_f, margin_r) >= 0.0)
    if over.size == 0:
        k, s, axle = len(decel) - 1, 0.0, "torque"
        lerp = lambda x: float(x[-1])  # noqa: E731
    else:
        k = int(over[0])
        axle = "front" if margin_f[k] >= margin_r[k] else "rear"
        g = margin_f if axle == "front" else margin_r
        s = g[k - 1] / (g[k - 1] - g[k]) if k > 0 else 1.0
        lerp = lambda x: float(x[max(k - 1, 0)] + s * (x[k] - x[max(k - 1, 0)]))  # noqa: E731
    return EffectiveLockup(mu=mu, decel_mps2=lerp(decel), axle=axle, front_force_n=lerp(front), rear_force_n=lerp(rear),
                           torque_request_nm=lerp(inst.torque_request_nm), mu_front=lerp(mu_f), mu_rear=lerp(mu_r),
                           attainable_decel_mps2=attainable)


# --- regeneration -----------------------------------------------------------------------------


@dataclass(frozen=True)
class RegenLimit:
    """Largest regenerative braking force of the two rear motors at one speed."""

    speed_mps: float
    soc: float
    motor_speed_rpm: float
    motor_torque_nm: float  # per motor, envelope
    motor_force_n: float  # both rear wheels, motor envelope x ratio / gearbox efficiency / r
    charge_current_a: float  # largest pack charge current
    pack_voltage_v: float  # terminal voltage while charging at that current
    charge_power_w: float
    charge_force_n: float  # charge power / (motor eff. x gearbox eff. x speed)
    force_n: float
    limited_by: str  # "motor", "charge" or "cut-off" (below regen_min_speed_kmh)
    mass_kg: float

    @property
    def decel_mps2(self) -> float:
        """Deceleration from regeneration alone, F / M [m/s^2]."""
        return self.force_n / self.mass_kg

    @property
    def power_w(self) -> float:
        """Braking power at the wheels, F v [W]."""
        return self.force_n * self.speed_mps


def regen_force_limit(vehicle: Vehicle, speed_mps: float, soc: float | None = None) -> RegenLimit:
    """Smallest of the motor envelope (two motors, torque x ratio / gearbox efficiency at the wheel:
    in regen the power flows wheel -> motor, :func:`brakelab.physics.motor.wheel_torque`) and the
    accumulator charge limit (max charge current x terminal voltage, divided by the motor and
    gearbox efficiencies to get back to the wheel, over v); zero below the FSAE EV.3.3.3 speed.

    ``soc`` defaults to ``accumulator.initial_soc``.
    """
    if not speed_mps > 0.0:
        raise BrakelabInputError("speed must be positive", field="speed", expected="> 0", found=speed_mps)
    soc = vehicle.accumulator.initial_soc if soc is None else soc
    if not 0.0 <= soc <= 1.0:
        raise BrakelabInputError("state of charge out of range", field="soc", expected="0 to 1", found=soc)
    mo = vehicle.motor
    r = vehicle.wheels.rolling_radius_rear_m
    motor_w = speed_mps / r * mo.reduction_ratio
    torque = motor.torque_envelope(
        motor_w, mo.max_torque_nm, rpm_to_radps(mo.torque_cut_speed_rpm), rpm_to_radps(mo.max_speed_rpm), mo.max_power_w
    )
    # regenerating, the power flows wheel -> motor: the wheel gives torque x ratio / efficiency
    # (physics.motor.wheel_torque, the simulator's convention)
    motor_force = -mo.count * motor.wheel_torque(-torque, mo.reduction_ratio, mo.gearbox_efficiency) / r

    pack = PackParams.from_vehicle(vehicle.accumulator)
    ocv, r0_charge, _r1, _tau = cell_parameters(soc, -1.0, *pack.tables)
    current = max_charge_current_pack(
        soc,
        0.0,
        ocv,
        r0_charge,
        pack.cells_series,
        pack.cells_parallel,
        pack.cell_max_voltage_v,
        pack.cell_charge_limit_a,
        pack.taper_start_soc,
    )
    voltage = pack.cells_series * (ocv + r0_charge * current / pack.cells_parallel)
    power = current * voltage
    # the pack takes the wheel's braking power after the gearbox and the motor: P_wheel eta_g eta_m
    charge_force = power / (mo.efficiency * mo.gearbox_efficiency * speed_mps)

    if speed_mps < kmh_to_mps(mo.regen_min_speed_kmh):
        force, limited = 0.0, "cut-off"
    elif motor_force <= charge_force:
        force, limited = motor_force, "motor"
    else:
        force, limited = charge_force, "charge"
    return RegenLimit(
        speed_mps=speed_mps,
        soc=soc,
        motor_speed_rpm=radps_to_rpm(motor_w),
        motor_torque_nm=torque,
        motor_force_n=motor_force,
        charge_current_a=current,
        pack_voltage_v=voltage,
        charge_power_w=power,
        charge_force_n=charge_force,
        force_n=force,
        limited_by=limited,
        mass_kg=vehicle.chassis.mass_kg,
    )


# --- Fig. 2.3 -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Boundary:
    """Lock-up boundaries for one mu (eq. 2.14) and where they cross (the I-curve point)."""

    mu: float
    front_line_rear_n: np.ndarray  # front boundary: Fxmf as a function of Fxr
    front_line_front_n: np.ndarray
    rear_line_front_n: np.ndarray  # rear boundary: Fxmr as a function of Fxf
    rear_line_rear_n: np.ndarray
    ideal_front_n: float
    ideal_rear_n: float
    installed: Lockup  # where the installed distribution meets a boundary
    installed_with_regen: Lockup


@dataclass(frozen=True)
class ForceDiagram:
    """Fig. 2.3: front-vs-rear braking forces."""

    vehicle_name: str
    mass_kg: float
    balance_front: float
    boundaries: tuple[Boundary, ...]
    decel_lines_mps2: tuple[float, ...]  # lines Ff + Fr = M D
    ideal_mu: np.ndarray  # I-curve parameter
    ideal_front_n: np.ndarray
    ideal_rear_n: np.ndarray
    installed: InstalledDistribution
    regen: RegenLimit  # added to the rear friction force for the "with regen" curve

    def table(self) -> pd.DataFrame:
        rows = []
        for b in self.boundaries:
            for label, lock in (("friction", b.installed), ("+regen", b.installed_with_regen)):
                rows.append(
                    {
                        "mu": b.mu,
                        "brakes": label,
                        "ideal Ff [N]": b.ideal_front_n,
                        "ideal Fr [N]": b.ideal_rear_n,
                        "Ff at limit [N]": lock.front_force_n,
                        "Fr at limit [N]": lock.rear_force_n,
                        "decel [m/s^2]": lock.decel_mps2,
                        "limit": lock.limited_by,
                        "efficiency": lock.efficiency,
                    }
                )
        import pandas as pd

        return pd.DataFrame(rows)


def force_diagram(
    vehicle: Vehicle,
    mus: tuple[float, ...] = (1.8,),
    speed_mps: float = kmh_to_mps(80.0),
    soc: float | None = None,
    points: int = 101,
) -> ForceDiagram:
    """Lock-up boundaries for each mu (eq. 2.14), lines of constant deceleration, the ideal
    distribution (I-curve, both axles at the limit: eq. 2.13 at Dx = mu g) and the installed
    distribution, alone and with the full regen force at ``speed_mps`` added on the rear."""
    m, L, a1, h = _geometry(vehicle)
    for mu in mus:
        _check_mu(mu, vehicle)
    inst = installed_distribution(vehicle)
    regen = regen_force_limit(vehicle, speed_mps, soc)
    w = m * G_MPS2
    wrs = w * a1 / L
    boundaries = []
    rear_top = max(cf.max_axle_brake_forces(mu, m, L, a1, h, mu * G_MPS2)[1] for mu in mus)
    rear_axis = np.linspace(0.0, 1.6 * max(rear_top, 1.0), points)
    for mu in sorted(mus):
        f_ideal, r_ideal = cf.max_axle_brake_forces(mu, m, L, a1, h, mu * G_MPS2)
        front_line = np.array([cf.front_limit_given_rear(mu, m, L, a1, h, x) for x in rear_axis])
        front_axis = np.linspace(0.0, wrs * L / h, points)  # rear boundary reaches zero at Ff = Wrs L/h
        rear_line = np.array([cf.rear_limit_given_front(mu, m, L, a1, h, x) for x in front_axis])
        boundaries.append(
            Boundary(
                mu=mu,
                front_line_rear_n=rear_axis,
                front_line_front_n=front_line,
                rear_line_front_n=front_axis,
                rear_line_rear_n=rear_line,
                ideal_front_n=f_ideal,
                ideal_rear_n=r_ideal,
                installed=first_lockup(vehicle, mu, inst.front_force_n, inst.rear_force_n),
                installed_with_regen=first_lockup(vehicle, mu, inst.front_force_n, inst.rear_force_n + regen.force_n),
            )
        )
    mu_max = 0.999 * a1 / h
    ideal_mu = np.linspace(0.0, min(max(max(mus) * 1.15, 1.0), mu_max), points)
    ideal = np.array([cf.max_axle_brake_forces(u, m, L, a1, h, u * G_MPS2) for u in ideal_mu])
    top_g = math.ceil(max(mus) * 1.2 * 5) / 5
    decel_lines = tuple(round(x * G_MPS2, 6) for x in np.arange(0.2, top_g + 1e-9, 0.2))
    return ForceDiagram(
        vehicle_name=vehicle.name,
        mass_kg=m,
        balance_front=vehicle.brakes.balance_front,
        boundaries=tuple(boundaries),
        decel_lines_mps2=decel_lines,
        ideal_mu=ideal_mu,
        ideal_front_n=ideal[:, 0],
        ideal_rear_n=ideal[:, 1],
        installed=inst,
        regen=regen,
    )


# --- balance and efficiency against mu ----------------------------------------------------------


def linear_balance_efficiency(vehicle: Vehicle, mu: float, balance_front: float) -> tuple[float, str]:
    """Braking efficiency (eq. 2.17) of a fixed balance at first-axle lock-up, and that axle."""
    _m, L, a1, h = _geometry(vehicle)
    d, axle = cf.lockup_decel(mu, balance_front, L, a1, h)
    return cf.braking_efficiency(d, mu), axle


@dataclass(frozen=True)
class BalanceDiagram:
    """Ideal balance (eq. 2.16) and braking efficiency (eq. 2.17) against mu."""

    balance_front: float  # installed
    mu: np.ndarray
    ideal_ratio: np.ndarray  # beta_p, front/rear
    ideal_share: np.ndarray  # beta/(1+beta)
    efficiency_linear: np.ndarray  # installed balance as a straight line
    first_axle_linear: tuple[str, ...]
    efficiency_installed: np.ndarray  # installed distribution: valve knee and torque limits
    limited_by_installed: tuple[str, ...]
    best_balance: float  # maximises the worst efficiency over the mu range (straight line)
    efficiency_best: np.ndarray  # of that balance
    best_worst_efficiency: float
    installed_worst_efficiency: float  # of the straight installed balance over the range
    efficiency_effective: np.ndarray  # installed distribution with load sensitivity and spin inertia
    first_axle_effective: tuple[str, ...]

    def table(self, rows: int = 13) -> pd.DataFrame:
        idx = np.unique(np.linspace(0, len(self.mu) - 1, rows).round().astype(int))
        import pandas as pd

        return pd.DataFrame(
            {
                "mu": self.mu[idx],
                "ideal beta": self.ideal_ratio[idx],
                "ideal share": self.ideal_share[idx],
                "eff. balance": self.efficiency_linear[idx],
                "first axle": [self.first_axle_linear[i] for i in idx],
                "eff. installed": self.efficiency_installed[idx],
                "limit": [self.limited_by_installed[i] for i in idx],
                "eff. effective": self.efficiency_effective[idx],
                "first axle (eff.)": [self.first_axle_effective[i] for i in idx],
            }
        )


def best_balance(vehicle: Vehicle, mu_min: float, mu_max: float, points: int = 61) -> tuple[float, float]:
    """Front share that maximises the worst braking efficiency over ``mu_min..mu_max`` (straight
    distribution, first-axle lock-up), and that worst efficiency."""
    mus = np.linspace(mu_min, mu_max, points)

    def worst(phi: float) -> float:
        return min(linear_balance_efficiency(vehicle, u, phi)[0] for u in mus)

    res = minimize_scalar(lambda phi: -worst(phi), bounds=(0.01, 0.99), method="bounded", options={"xatol": 1e-7})
    return float(res.x), worst(float(res.x))


def balance_diagram(vehicle: Vehicle, mu_min: float = 0.6, mu_max: float = 1.8, points: int = 61) -> BalanceDiagram:
    """Ideal balance and efficiencies over ``mu_min..mu_max``."""
    if not mu_max > mu_min:
        raise BrakelabInputError("the mu range must increase", field="mu-range", expected=f"> {mu_min}", found=mu_max)
    _check_mu(mu_min, vehicle, "mu-range")
    _check_mu(mu_max, vehicle, "mu-range")
    _m, L, a1, h = _geometry(vehicle)
    phi = vehicle.brakes.balance_front
    mus = np.linspace(mu_min, mu_max, points)
    inst = installed_distribution(vehicle)
    lin = [linear_balance_efficiency(vehicle, u, phi) for u in mus]
    locks = [first_lockup(vehicle, u, inst.front_force_n, inst.rear_force_n) for u in mus]
    best, best_eta = best_balance(vehicle, mu_min, mu_max, points)
    eff = [effective_lockup(vehicle, u, 1001) for u in mus]
    return BalanceDiagram(
        balance_front=phi,
        mu=mus,
        ideal_ratio=np.array([cf.ideal_brake_ratio(u, L, a1, h) for u in mus]),
        ideal_share=np.array([cf.ideal_front_share(u, L, a1, h) for u in mus]),
        efficiency_linear=np.array([e for e, _ in lin]),
        first_axle_linear=tuple(a for _, a in lin),
        efficiency_installed=np.array([lk.efficiency for lk in locks]),
        limited_by_installed=tuple(lk.limited_by for lk in locks),
        best_balance=best,
        efficiency_best=np.array([linear_balance_efficiency(vehicle, u, best)[0] for u in mus]),
        best_worst_efficiency=best_eta,
        installed_worst_efficiency=min(e for e, _ in lin),
        efficiency_effective=np.array([e.efficiency for e in eff]),
        first_axle_effective=tuple(e.axle for e in eff),
    )


# --- Fig. 2.1 -----------------------------------------------------------------------------


@dataclass(frozen=True)
class SlipCurves:
    """Fig. 2.1: friction coefficient against braking slip per surface (nominal load)."""

    slip: np.ndarray
    mu: dict[str, np.ndarray]
    peak_mu: dict[str, float]
    peak_slip: dict[str, float]

    def table(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame(
            [
                {
                    "surface": s,
                    "peak mu": self.peak_mu[s],
                    "slip at peak": self.peak_slip[s],
                    "mu locked (slip 1)": float(mu[-1]),
                }
                for s, mu in self.mu.items()
            ]
        )


def slip_curves(surfaces: tuple[str, ...] | None = None, points: int = 501) -> SlipCurves:
    """Friction against slip 0..1 (Burckhardt, nominal load, speed term off) for the surfaces
    of :data:`brakelab.physics.tyre.SURFACES` (all when ``surfaces`` is empty); peaks in closed form."""
    chosen = [tyre.resolve_surface(n) for n in surfaces] if surfaces else list(tyre.SURFACES.values())
    slip = np.linspace(0.0, 1.0, points)
    mu, peak_mu, peak_slip = {}, {}, {}
    for sf in chosen:
        mu[sf.name] = np.array([tyre.burckhardt_mu(x, sf.c1, sf.c2, sf.c3, sf.c4_spm, 0.0) for x in slip])
        peak_slip[sf.name], peak_mu[sf.name] = tyre.burckhardt_peak(sf.c1, sf.c2, sf.c3)
    return SlipCurves(slip=slip, mu=mu, peak_mu=peak_mu, peak_slip=peak_slip)
