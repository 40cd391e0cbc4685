"""A second model of a braking car, independent of brakelab's simulator.

It shares no code with ``brakelab.physics``/``brakelab.simulation`` and is built differently
on purpose, so that the analysis is judged against a car it was not written with:

* its own fixed-step integrator: classical RK4 at 50 us (brakelab: 1 ms), with discrete
  wheel lock/unlock (a held brake disc is static friction, the wheel speed exactly 0) and an
  exact standstill event (the zero crossing of the speed inside the step);
* a Pacejka magic-formula tyre on the kinematic slip (no relaxation length; brakelab uses a
  Burckhardt-type curve with a transient slip state), shape fitted to a peak slip and a
  locked/peak ratio; load sensitivity on or off;
* brake torque from the caliper pressure through a first-order hydraulic lag, either per axle
  (both calipers of an axle identical) or per wheel (each caliper its own gain error and lag);
  constant pad friction (no speed or temperature term);
* its own pitch: a sprung body on a pitch spring and damper with anti-dive/anti-lift, the load
  transfer following the body (overshoot and rebound at standstill);
* aero drag and rolling resistance; cruise at constant speed held by the rear motors, an
  optional coast-down (motors off) before the EBS trigger, then the EBS delay, a pressure ramp
  and the hydraulic lag.

Units SI inside; names carry units. Everything is deterministic (no randomness here).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

try:  # numba makes the 20 kHz RK4 loop about 100x faster; the model runs without it too
    from numba import njit
except ImportError:  # pragma: no cover
    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f

# ---------------------------------------------------------------------------------------------
# FENICE (E-Agle Trento Racing Team), numbers copied from /work/shared/reference/fenice.md
# (source: MATLAB/vehicle_data.m of lorecol/Regenerative-Braking-Development). The way they are
# used below (sprung body, magic formula, ...) is this model's own.
MASS_KG = 277.0                 # total, with a 75 kg driver
UNSPRUNG_KG = 4 * 8.0           # 2 x 8 kg front, 2 x 8 kg rear
WHEELBASE_M = 1.53
CG_TO_FRONT_M = 0.857           # Lf
CG_TO_REAR_M = 0.673            # Lr
CG_HEIGHT_M = 0.221             # hG0
PITCH_INERTIA_KGM2 = 89.74      # i_yy
ANTI_DIVE = 0.31
ANTI_LIFT = 0.12
WHEEL_RADIUS_M = 0.203          # rolling radius front and rear
SPIN_INERTIA_FRONT_KGM2 = 0.079
SPIN_INERTIA_REAR_KGM2 = 0.094
ROTOR_INERTIA_KGM2 = 0.0134     # Emrax 188, one per rear wheel
REDUCTION_RATIO = 4.5
FRONTAL_AREA_M2 = 1.034
DRAG_COEFFICIENT = 0.36         # no aero kit
AIR_DENSITY_KGPM3 = 1.2         # the source's 1.034 is a slip (same number as the area)
ROLLING_RESISTANCE = 0.01       # seed: about 0.01 g
CALIPER_PISTON_D_M = 0.026      # 4 pistons, two opposed pairs
PAD_RADIUS_M = 0.0756
PAD_FRICTION = 0.42
MOTOR_TAU_S = 0.024
G_MPS2 = 9.80665

# derived in this model's own way
# opposed 4-piston caliper: each pad is pressed by two pistons, two friction faces
CALIPER_GAIN_NM_PER_BAR = 2.0 * PAD_FRICTION * (2.0 * math.pi * CALIPER_PISTON_D_M**2 / 4.0) * PAD_RADIUS_M * 1e5
SPRUNG_KG = MASS_KG - UNSPRUNG_KG
# sprung CG height so that the whole car's CG stays at hG0 (unsprung masses at the wheel centres)
SPRUNG_CG_HEIGHT_M = (MASS_KG * CG_HEIGHT_M - UNSPRUNG_KG * WHEEL_RADIUS_M) / SPRUNG_KG
NOMINAL_LOAD_N = MASS_KG * G_MPS2 / 4.0  # the tyre's reference load: a static corner
REAR_SPIN_INERTIA_KGM2 = SPIN_INERTIA_REAR_KGM2 + ROTOR_INERTIA_KGM2 * REDUCTION_RATIO**2

DT_S = 5e-5        # integrator step (20 kHz)
RECORD_EVERY = 4   # record every 4th step: truth at 5 kHz
V_LOW_MPS = 1.0    # slip denominator floor of a rolling wheel (a locked wheel's slip is 1)


# ---------------------------------------------------------------------------------------------
# magic formula

def mf_mu(slip, B, C, D, E):
    """Pacejka magic formula: friction coefficient at ``slip`` (odd in slip)."""
    bs = B * np.asarray(slip, dtype=float)
    return D * np.sin(C * np.arctan(bs - E * (bs - np.arctan(bs))))


def _peak_inner(C: float) -> float:
    return math.tan(math.pi / (2.0 * C))


def fit_magic_formula(mu_peak: float, peak_slip: float, locked_ratio: float, E: float = 0.0) -> tuple[float, float, float, float]:
    """(B, C, D, E) of a curve peaking at ``mu_peak`` at ``peak_slip`` with mu(1)/mu_peak =
    ``locked_ratio`` (bisection on C; B puts the peak where asked)."""
    from scipy.optimize import brentq

    def b_of(C):
        inner = _peak_inner(C)
        # solve B s - E (B s - atan(B s)) = inner for x = B s
        x = brentq(lambda x: x - E * (x - math.atan(x)) - inner, 1e-9, 1e7)
        return x / peak_slip

    def ratio(C):
        return float(mf_mu(1.0, b_of(C), C, 1.0, E)) - locked_ratio

    C = brentq(ratio, 1.05, 1.99, xtol=1e-12)
    return b_of(C), C, mu_peak, E


@dataclass(frozen=True)
class TyreCurve:
    """A surface-tyre pair at nominal load: the truth of the mu-slip curve."""

    mu_peak: float = 1.2
    peak_slip: float = 0.12
    locked_ratio: float = 0.75
    E: float = 0.0
    load_sensitivity: float = 0.0   # relative peak loss per relative extra load (0.12: typical slick)

    def coefficients(self) -> tuple[float, float, float, float]:
        return fit_magic_formula(self.mu_peak, self.peak_slip, self.locked_ratio, self.E)

    def mu(self, slip, fz_n=NOMINAL_LOAD_N):
        B, C, D, E = self.coefficients()
        scale = 1.0 - self.load_sensitivity * (np.asarray(fz_n, dtype=float) - NOMINAL_LOAD_N) / NOMINAL_LOAD_N
        return mf_mu(slip, B, C, D, E) * scale


# ---------------------------------------------------------------------------------------------
# the case

@dataclass(frozen=True)
class CaseSpec:
    """One emergency stop of the model (all times from the start of the log)."""

    name: str = "ebs80"
    speed_kmh: float = 80.0
    tyre: TyreCurve = field(default_factory=TyreCurve)
    brake_layout: str = "axle"             # "axle" (identical calipers) or "wheel" (own gain error and lag)
    caliper_gain_error: tuple[float, float, float, float] = (0.03, -0.02, 0.025, -0.03)  # layout "wheel"
    caliper_tau_s: tuple[float, float, float, float] = (0.006, 0.010, 0.012, 0.008)      # layout "wheel"
    front_pressure_bar: float = 90.0       # EBS line pressure targets
    rear_pressure_bar: float = 30.0
    hydraulic_tau_s: float = 0.035         # line pressure lag
    ebs_delay_s: float = 0.10              # trigger to the start of the pressure rise
    ramp_s: float = 0.06                   # pressure command ramp
    cruise_s: float = 2.0                  # constant speed before the coast-down or trigger
    coast_s: float = 0.0                   # motors off before the trigger (coast-down)
    after_stop_s: float = 1.2              # logged standstill after the stop
    pitch_gradient_deg_per_g: float = 1.0  # suspension pitch stiffness, as the steady pitch per g of the sprung body
    pitch_damping_ratio: float = 0.45
    resistance: bool = True                # aero drag and rolling resistance (off: closed-form checks)
    grade_pct: float = 0.0                 # road grade, uphill positive [%]

    @property
    def trigger_s(self) -> float:
        return self.cruise_s + self.coast_s

    def as_dict(self) -> dict:
        return asdict(self)


# parameter vector indices (numba sees them as constants)
(P_V0, P_T_COAST, P_T_TRIG, P_DELAY, P_RAMP, P_PF, P_PR, P_TAU_H, P_K_PITCH, P_C_PITCH, P_LAYOUT, P_T_END, P_AFTER,
 P_RES, P_GRADE) = range(15)
NP = 15
# per-wheel arrays: tyre (B, C, D, E, load sensitivity), gain factor, caliper tau
# record columns
(R_T, R_X, R_V, R_A, R_PITCH, R_PITCH_RATE, R_PITCH_ACC, R_W0, R_W1, R_W2, R_W3, R_S0, R_S1, R_S2, R_S3,
 R_FZ0, R_FZ1, R_FZ2, R_FZ3, R_FX0, R_FX1, R_FX2, R_FX3, R_TB0, R_TB1, R_TB2, R_TB3, R_PF, R_PR, R_TRIG,
 R_MOTOR, R_E_BRAKE, R_E_RES, R_E_SLIP, R_E_MOTOR) = range(35)
NR = 35
COLUMNS = ("t_s", "x_m", "v_mps", "a_mps2", "pitch_rad", "pitch_rate_radps", "pitch_acc_radps2",
           "omega_fl", "omega_fr", "omega_rl", "omega_rr", "slip_fl", "slip_fr", "slip_rl", "slip_rr",
           "fz_fl", "fz_fr", "fz_rl", "fz_rr", "fx_fl", "fx_fr", "fx_rl", "fx_rr",
           "tb_fl", "tb_fr", "tb_rl", "tb_rr", "p_front_bar", "p_rear_bar", "triggered", "motor_torque_wheel_nm",
           "e_brake_j", "e_resistance_j", "e_slip_j", "e_motor_j")

# state: x, v, pitch, pitch rate, omega x4, line pressure f, r, caliper pressure x4, motor torque,
# and the energy accounts (cumulative work [J]: brake discs, drag + rolling, tyre slip, motors)
S_X, S_V, S_TH, S_THD, S_W, S_PF, S_PR, S_PC, S_M = 0, 1, 2, 3, 4, 8, 9, 10, 14
S_EB, S_ER, S_ES, S_EM = 15, 16, 17, 18
NS = 19


@njit(cache=True)
def _resistance(v, on):
    """Aero drag and rolling resistance [N] (``on`` = 0 switches both off, for closed-form checks)."""
    drag = 0.5 * AIR_DENSITY_KGPM3 * DRAG_COEFFICIENT * FRONTAL_AREA_M2 * v * v
    roll = ROLLING_RESISTANCE * MASS_KG * G_MPS2 if v > 0.0 else 0.0
    return on * (drag + roll)


@njit(cache=True)
def _command(t, P):
    """Line pressure commands [bar] of the EBS: zero until the delay after the trigger, then a ramp."""
    t_trig = P[P_T_TRIG]
    if t < t_trig + P[P_DELAY]:
        frac = 0.0
    elif P[P_RAMP] <= 0.0:
        frac = 1.0
    else:
        frac = min(1.0, (t - t_trig - P[P_DELAY]) / P[P_RAMP])
    return frac * P[P_PF], frac * P[P_PR]


@njit(cache=True)
def _deriv(t, s, P, tyre, gain, ctau, locked, stopped, out, aux):
    """State derivative into ``out``; tyre forces etc. into ``aux`` (slip, fz, fx, tb, decel)."""
    v = s[S_V]
    # brake torques from caliper pressures
    pf_cmd, pr_cmd = _command(t, P)
    out[S_PF] = (pf_cmd - s[S_PF]) / P[P_TAU_H]
    out[S_PR] = (pr_cmd - s[S_PR]) / P[P_TAU_H]
    tb = np.empty(4)
    for i in range(4):
        line = s[S_PF] if i < 2 else s[S_PR]
        if P[P_LAYOUT] > 0.5:  # per wheel: own caliper lag and gain
            out[S_PC + i] = (line - s[S_PC + i]) / ctau[i]
            p_cal = s[S_PC + i]
        else:
            out[S_PC + i] = 0.0
            p_cal = line
        tb[i] = max(p_cal, 0.0) * CALIPER_GAIN_NM_PER_BAR * gain[i]
    # motor: holds the cruise speed, off from the coast-down or the trigger
    if t < P[P_T_COAST] and t < P[P_T_TRIG]:
        m_cmd = (_resistance(v, P[P_RES]) + MASS_KG * G_MPS2 * math.sin(P[P_GRADE])) * WHEEL_RADIUS_M / 2.0
    else:
        m_cmd = 0.0
    out[S_M] = (m_cmd - s[S_M]) / MOTOR_TAU_S
    # slips
    slip = np.empty(4)
    for i in range(4):
        if stopped:
            slip[i] = 0.0
        elif locked[i]:
            slip[i] = 1.0
        else:
            slip[i] = (v - s[S_W + i] * WHEEL_RADIUS_M) / max(v, V_LOW_MPS)
    # loads: static + transfer through the anti geometry, the pitch spring/damper and the
    # unsprung masses; the ground force enters through two fixed-point passes
    # on a grade the road carries the weight's normal part; gravity acts at the centre of gravity
    # (no moment about it): the load moves between the axles with the ground forces alone
    fz_static_f = MASS_KG * G_MPS2 * math.cos(P[P_GRADE]) * CG_TO_REAR_M / WHEELBASE_M
    fz_static_r = MASS_KG * G_MPS2 * math.cos(P[P_GRADE]) * CG_TO_FRONT_M / WHEELBASE_M
    spring = P[P_K_PITCH] * s[S_TH] + P[P_C_PITCH] * s[S_THD]
    fx = np.zeros(4)
    fz = np.empty(4)
    fx_f = 0.0
    fx_r = 0.0
    resist = _resistance(v, P[P_RES]) if not stopped else 0.0
    for _ in range(3):
        fx_tot = fx_f + fx_r
        decel = (fx_tot + resist) / MASS_KG
        direct = (ANTI_DIVE * fx_f + ANTI_LIFT * fx_r) * SPRUNG_KG / MASS_KG * SPRUNG_CG_HEIGHT_M
        dfz = (spring + direct + UNSPRUNG_KG * decel * WHEEL_RADIUS_M) / WHEELBASE_M
        fz[0] = fz[1] = max(0.5 * (fz_static_f + dfz), 0.0)
        fz[2] = fz[3] = max(0.5 * (fz_static_r - dfz), 0.0)
        for i in range(4):
            B, C, D, E, ls = tyre[i, 0], tyre[i, 1], tyre[i, 2], tyre[i, 3], tyre[i, 4]
            bs = B * slip[i]
            mu = D * (1.0 - ls * (fz[i] - NOMINAL_LOAD_N) / NOMINAL_LOAD_N) * math.sin(C * math.atan(bs - E * (bs - math.atan(bs))))
            fx[i] = mu * fz[i]
        fx_f = fx[0] + fx[1]
        fx_r = fx[2] + fx[3]
    fx_tot = fx_f + fx_r
    out[S_EB] = 0.0
    out[S_ER] = 0.0
    out[S_ES] = 0.0
    out[S_EM] = 0.0
    if stopped:
        decel = 0.0
        out[S_X] = 0.0
        out[S_V] = 0.0
        for i in range(4):
            out[S_W + i] = 0.0
            fx[i] = 0.0
    else:
        decel = (fx_tot + resist) / MASS_KG
        out[S_X] = v
        out[S_V] = -decel - G_MPS2 * math.sin(P[P_GRADE])  # the ground forces and gravity along the road
        for i in range(4):
            if locked[i]:
                out[S_W + i] = 0.0
            else:
                inertia = SPIN_INERTIA_FRONT_KGM2 if i < 2 else REAR_SPIN_INERTIA_KGM2
                drive = s[S_M] if i >= 2 else 0.0
                out[S_W + i] = (fx[i] * WHEEL_RADIUS_M - tb[i] + drive) / inertia
                out[S_EB] += tb[i] * s[S_W + i]
                out[S_EM] += drive * s[S_W + i]
            out[S_ES] += fx[i] * (v - s[S_W + i] * WHEEL_RADIUS_M)
        out[S_ER] = resist * v
    # pitch of the sprung body: inertial moment of its share of the deceleration about the
    # ground, less what the anti geometry carries, against the spring and damper
    moment = SPRUNG_KG * decel * SPRUNG_CG_HEIGHT_M - (ANTI_DIVE * fx_f + ANTI_LIFT * fx_r) * SPRUNG_KG / MASS_KG * SPRUNG_CG_HEIGHT_M
    out[S_TH] = s[S_THD]
    out[S_THD] = (moment - spring) / PITCH_INERTIA_KGM2
    for i in range(4):
        aux[i] = slip[i]
        aux[4 + i] = fz[i]
        aux[8 + i] = fx[i]
        aux[12 + i] = tb[i]
    aux[16] = decel


@njit(cache=True)
def _run(P, tyre, gain, ctau, s0, dt, record_every):
    n_max = int(P[P_T_END] / dt) + 2
    n_rec = n_max // record_every + 2
    rec = np.zeros((n_rec, NR))
    s = s0.copy()
    locked = np.zeros(4, dtype=np.bool_)
    stopped = False
    events = np.full(4, -1.0)  # standstill time, distance at standstill, end time, -
    k1 = np.empty(NS)
    k2 = np.empty(NS)
    k3 = np.empty(NS)
    k4 = np.empty(NS)
    tmp = np.empty(NS)
    aux = np.empty(17)
    t = 0.0
    step = 0
    r = 0
    t_end = P[P_T_END]
    while True:
        # record the state at t with its derivative
        if step % record_every == 0:
            _deriv(t, s, P, tyre, gain, ctau, locked, stopped, k1, aux)
            row = rec[r]
            row[R_T] = t
            row[R_X] = s[S_X]
            row[R_V] = s[S_V]
            row[R_A] = k1[S_V]
            row[R_PITCH] = s[S_TH]
            row[R_PITCH_RATE] = s[S_THD]
            row[R_PITCH_ACC] = k1[S_THD]
            for i in range(4):
                row[R_W0 + i] = s[S_W + i]
                row[R_S0 + i] = aux[i]
                row[R_FZ0 + i] = aux[4 + i]
                row[R_FX0 + i] = aux[8 + i]
                row[R_TB0 + i] = aux[12 + i]
            row[R_PF] = s[S_PF]
            row[R_PR] = s[S_PR]
            row[R_TRIG] = 1.0 if t >= P[P_T_TRIG] else 0.0
            row[R_MOTOR] = s[S_M]
            row[R_E_BRAKE] = s[S_EB]
            row[R_E_RES] = s[S_ER]
            row[R_E_SLIP] = s[S_ES]
            row[R_E_MOTOR] = s[S_EM]
            r += 1
        if t >= t_end - 0.5 * dt or r >= n_rec:
            break
        if stopped and events[2] < 0.0 and t >= events[0] + P[P_AFTER]:
            break
        # RK4 with the lock flags and standstill fixed over the step
        _deriv(t, s, P, tyre, gain, ctau, locked, stopped, k1, aux)
        for j in range(NS):
            tmp[j] = s[j] + 0.5 * dt * k1[j]
        _deriv(t + 0.5 * dt, tmp, P, tyre, gain, ctau, locked, stopped, k2, aux)
        for j in range(NS):
            tmp[j] = s[j] + 0.5 * dt * k2[j]
        _deriv(t + 0.5 * dt, tmp, P, tyre, gain, ctau, locked, stopped, k3, aux)
        for j in range(NS):
            tmp[j] = s[j] + dt * k3[j]
        _deriv(t + dt, tmp, P, tyre, gain, ctau, locked, stopped, k4, aux)
        v_prev = s[S_V]
        x_prev = s[S_X]
        for j in range(NS):
            s[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        step += 1
        t = step * dt
        if not stopped and s[S_V] <= 0.0:
            # standstill inside the step: the speed's zero crossing (quadratic in the step's
            # mean deceleration; linear interpolation of v is exact to dt^2)
            frac = v_prev / (v_prev - s[S_V])
            events[0] = t - dt + frac * dt
            events[1] = x_prev + 0.5 * v_prev * frac * dt
            s[S_X] = events[1]
            s[S_V] = 0.0
            for i in range(4):
                s[S_W + i] = 0.0
                locked[i] = True
            stopped = True
            continue
        if stopped:
            continue
        # wheel lock: a rolling wheel whose speed reached zero under brake torque is held;
        # a held wheel is released when the tyre's torque exceeds what the brake can hold
        _deriv(t, s, P, tyre, gain, ctau, locked, stopped, k1, aux)
        for i in range(4):
            tb = aux[12 + i]
            if not locked[i] and s[S_W + i] <= 0.0:
                s[S_W + i] = 0.0
                if tb > 0.0:
                    locked[i] = True
            elif locked[i]:
                drive = s[S_M] if i >= 2 else 0.0
                if aux[8 + i] * WHEEL_RADIUS_M + drive > tb:
                    locked[i] = False
    events[2] = t
    return rec[:r], events


@dataclass
class Run:
    """The model's output: recorded truth at 5 kHz, events and truth metrics."""

    case: CaseSpec
    t_s: np.ndarray
    channels: dict[str, np.ndarray]
    trigger_s: float
    standstill_s: float | None
    stop_distance_from_start_m: float | None
    metrics: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]


def _params(case: CaseSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    P = np.zeros(NP)
    P[P_V0] = case.speed_kmh / 3.6
    P[P_T_COAST] = case.cruise_s if case.coast_s > 0 else 1e9
    P[P_T_TRIG] = case.trigger_s
    P[P_DELAY] = case.ebs_delay_s
    P[P_RAMP] = case.ramp_s
    P[P_PF] = case.front_pressure_bar
    P[P_PR] = case.rear_pressure_bar
    P[P_TAU_H] = case.hydraulic_tau_s
    # pitch stiffness from the steady pitch per g of the sprung body (its moment less the anti share)
    theta_per_g = math.radians(case.pitch_gradient_deg_per_g)
    anti = 0.5 * (ANTI_DIVE + ANTI_LIFT)
    k = SPRUNG_KG * G_MPS2 * SPRUNG_CG_HEIGHT_M * (1.0 - anti) / theta_per_g
    P[P_K_PITCH] = k
    P[P_C_PITCH] = 2.0 * case.pitch_damping_ratio * math.sqrt(k * PITCH_INERTIA_KGM2)
    P[P_LAYOUT] = 1.0 if case.brake_layout == "wheel" else 0.0
    if case.brake_layout not in ("axle", "wheel"):
        raise ValueError(f"brake_layout: expected 'axle' or 'wheel', found {case.brake_layout!r}")
    # longest possible run: stop at 3 m/s^2 plus the standstill logged
    P[P_T_END] = case.trigger_s + case.ebs_delay_s + case.ramp_s + P[P_V0] / 3.0 + case.after_stop_s + 1.0
    P[P_AFTER] = case.after_stop_s
    P[P_RES] = 1.0 if case.resistance else 0.0
    P[P_GRADE] = math.atan(case.grade_pct / 100.0)
    B, C, D, E = case.tyre.coefficients()
    tyre = np.array([[B, C, D, E, case.tyre.load_sensitivity]] * 4)
    if case.brake_layout == "wheel":
        gain = 1.0 + np.asarray(case.caliper_gain_error, dtype=float)
        ctau = np.asarray(case.caliper_tau_s, dtype=float)
    else:
        gain = np.ones(4)
        ctau = np.ones(4)
    return P, tyre, gain, ctau


def _initial_state(case: CaseSpec, P: np.ndarray) -> np.ndarray:
    """Steady cruise at the case's speed: the rear tyres at the driving slip that balances drag
    and rolling resistance, the body at the squat of that drive force."""
    from scipy.optimize import brentq

    s0 = np.zeros(NS)
    v0 = P[P_V0]
    resist = (0.5 * AIR_DENSITY_KGPM3 * DRAG_COEFFICIENT * FRONTAL_AREA_M2 * v0**2
              + ROLLING_RESISTANCE * MASS_KG * G_MPS2) * P[P_RES] + MASS_KG * G_MPS2 * math.sin(P[P_GRADE])
    fz_r = 0.5 * MASS_KG * G_MPS2 * CG_TO_FRONT_M / WHEELBASE_M  # squat moves a few N only
    B, C, D, E = case.tyre.coefficients()
    ls = case.tyre.load_sensitivity

    def force(slip):
        return float(mf_mu(slip, B, C, D, E)) * (1.0 - ls * (fz_r - NOMINAL_LOAD_N) / NOMINAL_LOAD_N) * fz_r

    if resist > 0:  # the rear tyres drive against the resistance (and an uphill grade)
        slip_r = brentq(lambda x: force(x) + 0.5 * resist, -case.tyre.peak_slip, 0.0, xtol=1e-15)
    elif resist < 0:  # a downhill grade steeper than the resistance: the motors hold the car back
        slip_r = brentq(lambda x: force(x) + 0.5 * resist, 0.0, case.tyre.peak_slip, xtol=1e-15)
    else:
        slip_r = 0.0
    s0[S_V] = v0
    for i in range(4):
        s0[S_W + i] = v0 * (1.0 - (slip_r if i >= 2 else 0.0)) / WHEEL_RADIUS_M
    s0[S_M] = resist * WHEEL_RADIUS_M / 2.0
    s0[S_TH] = ANTI_LIFT * resist * SPRUNG_KG / MASS_KG * SPRUNG_CG_HEIGHT_M / P[P_K_PITCH]
    return s0


def simulate_case(case: CaseSpec, dt_s: float = DT_S, record_every: int = RECORD_EVERY) -> Run:
    """Run the model for ``case``: truth series (every ``record_every`` steps of ``dt_s``) and
    truth metrics."""
    P, tyre, gain, ctau = _params(case)
    rec, events = _run(P, tyre, gain, ctau, _initial_state(case, P), dt_s, record_every)
    channels = {name: rec[:, j].copy() for j, name in enumerate(COLUMNS)}
    t = channels["t_s"]
    stand = float(events[0]) if events[0] >= 0 else None
    run = Run(case=case, t_s=t, channels=channels, trigger_s=case.trigger_s, standstill_s=stand,
              stop_distance_from_start_m=float(events[1]) if events[1] >= 0 else None, metrics={})
    run.metrics = truth_metrics(run)
    return run


# ---------------------------------------------------------------------------------------------
# truth metrics

# deceleration onset, as docs/metrics.md defines it (`reaction_time_s`): the first time the
# deceleration rises above its level before the trigger (the median over ONSET_BASE_S) by the
# largest of ONSET_PEAK_FRACTION of the rise to the event's peak, ONSET_NOISE_SIGMAS of its
# std before the trigger, and ONSET_RISE_MPS2
ONSET_RISE_MPS2 = 0.3
ONSET_NOISE_SIGMAS = 5.0
ONSET_PEAK_FRACTION = 0.1
ONSET_BASE_S = 0.3


def _cross_time(t: np.ndarray, y: np.ndarray, level: float, k_from: int) -> float | None:
    """First time from index ``k_from`` where ``y`` rises through ``level`` (linear interpolation)."""
    above = np.flatnonzero(y[k_from:] > level)
    if not above.size:
        return None
    k = k_from + int(above[0])
    if k == 0 or y[k - 1] > level:
        return float(t[k])
    return float(t[k - 1] + (level - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]))


def mfdd_un_r13(v0_kmh: float, sb_m: float, se_m: float) -> float:
    """UN R13 mean fully developed deceleration: (vb^2 - ve^2)/(25.92 (se - sb)), vb = 0.8 v0,
    ve = 0.1 v0 in km/h, sb and se the distances travelled to them [m]."""
    vb, ve = 0.8 * v0_kmh, 0.1 * v0_kmh
    return (vb**2 - ve**2) / (25.92 * (se_m - sb_m))


def truth_metrics(run: Run) -> dict:
    t, x, v, a = run.t_s, run["x_m"], run["v_mps"], run["a_mps2"]
    t_trig = run.trigger_s
    k0 = int(np.searchsorted(t, t_trig - 1e-12))
    x_trig = float(np.interp(t_trig, t, x))
    v_trig = float(np.interp(t_trig, t, v))
    decel = -a
    d_trig = float(np.interp(t_trig, t, decel))
    m: dict = {"trigger_s": t_trig, "initial_speed_kmh": v_trig * 3.6, "decel_at_trigger_mps2": d_trig}
    pre = decel[(t >= t_trig - ONSET_BASE_S) & (t < t_trig)]
    base = float(np.median(pre)) if pre.size else d_trig
    noise = float(np.std(pre)) if pre.size > 2 else 0.0
    t_stop_or_end = run.standstill_s if run.standstill_s is not None else float(t[-1])
    peak = float(np.max(decel[(t >= t_trig) & (t <= t_stop_or_end)]))
    level = base + max(ONSET_RISE_MPS2, ONSET_NOISE_SIGMAS * noise, ONSET_PEAK_FRACTION * (peak - base))
    onset = _cross_time(t, decel, level, k0)
    m["decel_onset_s"] = onset
    m["reaction_time_s"] = None if onset is None else onset - t_trig
    m["stopped"] = run.standstill_s is not None
    tc = run.case
    B, C, D, E = tc.tyre.coefficients()
    m.update({"mu_peak": tc.tyre.mu_peak, "mu_locked": float(mf_mu(1.0, B, C, D, E)), "peak_slip": tc.tyre.peak_slip,
              "mf_B": B, "mf_C": C, "mf_D": D, "mf_E": E, "load_sensitivity": tc.tyre.load_sensitivity})
    if run.standstill_s is None:
        return m
    t_stop = run.standstill_s
    m["standstill_s"] = t_stop
    m["stopping_distance_m"] = run.stop_distance_from_start_m - x_trig
    m["time_to_stop_s"] = t_stop - t_trig
    if onset is not None:
        v_on = float(np.interp(onset, t, v))
        m["mean_decel_mps2"] = v_on / (t_stop - onset)
    moving = (t >= t_trig) & (t <= t_stop)
    m["peak_decel_mps2"] = float(np.max(decel[moving]))
    # distances at 0.8 v0 and 0.1 v0 (speed falls monotonically while braking)
    v0 = v_trig
    kk = np.flatnonzero(moving)
    vv, xx = v[kk], x[kk] - x_trig

    def dist_at(level):
        j = int(np.flatnonzero(vv <= level)[0])
        return float(xx[j - 1] + (vv[j - 1] - level) / (vv[j - 1] - vv[j]) * (xx[j] - xx[j - 1]))

    sb, se = dist_at(0.8 * v0), dist_at(0.1 * v0)
    m["mfdd_mps2"] = mfdd_un_r13(v0 * 3.6, sb, se)
    # lock-ups: slip above 0.9 while faster than 1 m/s for 20 ms (as the metrics' definition)
    dt = float(t[1] - t[0])
    first = {}
    for i, w in enumerate(("fl", "fr", "rl", "rr")):
        lk = moving & (run[f"slip_{w}"] > 0.9) & (v > 1.0)
        m[f"locked_{w}"] = bool(lk.sum() * dt >= 0.02)
        if m[f"locked_{w}"]:
            first[w] = float(t[np.flatnonzero(lk)[0]])
    m["all_wheels_locked"] = len(first) == 4
    order = sorted(first, key=first.get)
    m["first_axle_locked"] = "none" if not order else ("front" if order[0] in ("fl", "fr") else "rear")
    return m
