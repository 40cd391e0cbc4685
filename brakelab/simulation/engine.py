"""The simulation engine: FENICE straight-line braking, stepped at ``dt_s`` (default 1 ms).

One compiled loop (:func:`_run`) advances the state and records ground truth every
``record_every`` steps. Each step, in order:

1. controller (what the car's computer knows: wheel speeds -> speed reference; manoeuvre phase;
   demand -> blending -> pressure and motor torque commands; ABS);
2. actuators (hydraulic lag and proportioning valve; motor torque lag and envelope);
3. accumulator (pack current from the motors' electrical power);
4. tyres and wheels (load transfer, tyre forces from the slip state, eq. 2.10 with a holding
   brake);
5. vehicle (eq. 2.1), then the transient slip states advanced with the new wheel and vehicle
   speeds (so the state recorded at t belongs to the speeds recorded at t), pitch, IMU, brake
   disc temperatures, energy accounts.

Energy accounts use mid-step speeds, so the discrete balance closes to round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from brakelab.physics import accumulator as acc
from brakelab.physics.abs_control import abs_limit_step, axle_gains, reference_speed_step
from brakelab.physics.brakes import (brake_capacity, disc_temperature_step, lag_step, pad_friction_factor,
                                     proportioning_valve, proportioning_valve_inverse)
from brakelab.physics.load_transfer import axle_normal_loads, imu_specific_force, pitch_step
from brakelab.physics.motion import drag_force, downforce, grade_force, regularised_sign, rolling_resistance
from brakelab.physics.motor import electrical_power, motor_torque, regen_speed_factor, torque_envelope, wheel_torque
from brakelab.physics.tyre import (initial_slope, load_factor, low_speed_damping, peak_slip, relaxation_length, slip_state_step,
                                   tyre_force)
from brakelab.simulation.params import (P_M_EFF, P_ABS_BW, P_ABS_MIN_V, P_ABS_ON, P_ABS_TARGET, P_ABS_REAPP, P_ABS_REAPP_RATE, P_ABS_REL, P_ABS_REL_RATE, P_AMBIENT,
                                        P_AREA, P_BALANCE, P_CAP_AH, P_CELL_CHG, P_CELL_VMAX, P_COOL0, P_COOL_DOWN,
                                        P_COOL_V, P_CX, P_CZ, P_DISC_C, P_DISC_M_F, P_DISC_M_R, P_DISC_T0, P_DL_DRAG,
                                        P_DL_VISC, P_DOWN_FRONT, P_DRIVE_ACCEL, P_DT, P_EBS_DELAY, P_ETA_G, P_ETA_M,
                                        P_F_R, P_FADE_FULL, P_FADE_LOSS, P_FADE_ON, P_FAILURE, P_FZ_NOM, P_G, P_GAIN,
                                        P_GRADE, P_H, P_HEAT_SHARE, P_HOLD_T, P_I_F, P_I_R, P_LF, P_LOAD_SENS, P_MANOEUVRE,
                                        P_MASS, P_MAX_T, P_MOT_CUT, P_MOT_PMAX, P_MOT_TMAX, P_MOT_WMAX, P_NP, P_NS,
                                        P_OP_DECEL, P_P_MAX, P_PAD_RADIUS, P_PAD_SPEED, P_PAR_FRAC, P_PEDAL_REGEN,
                                        P_PITCH_GRAD, P_PITCH_WN, P_PITCH_ZETA, P_R_F, P_R_R, P_RATIO, P_RECORD_EVERY,
                                        P_REGEN_CUT, P_REGEN_FADE, P_RELEASE_V, P_RHO, P_SERIES_IDEAL, P_SIGMA0,
                                        P_SOC0, P_STOPS, P_STRATEGY, P_TAPER, P_TAU_BR, P_TAU_MOT,
                                        P_TMAX_F, P_TMAX_R, P_TRACTIVE_ON, P_TRIGGER_T, P_TYRE_ZETA, P_V0, P_VALVE_FACTOR,
                                        P_VALVE_KNEE, P_VALVE_ON, P_VLOW, P_VREF_DECEL, P_WHEELBASE)
from brakelab.physics.wheel import wheel_step

# ---- recorded columns ------------------------------------------------------------------
COLUMNS: tuple[tuple[str, int], ...] = (
    ("t_s", 1), ("x_m", 1), ("v_mps", 1), ("a_mps2", 1), ("pitch_rad", 1), ("pitch_rate_radps", 1),
    ("imu_ax_mps2", 1), ("imu_az_mps2", 1), ("omega_radps", 4), ("slip", 4), ("fz_n", 4), ("fx_n", 4),
    ("mu_peak", 4), ("brake_torque_nm", 4), ("brake_capacity_nm", 4), ("disc_temp_k", 4),
    ("line_pressure_pa", 2), ("motor_torque_nm", 2), ("motor_speed_radps", 2), ("regen_torque_wheel_nm", 2),
    ("battery_current_a", 1), ("battery_voltage_v", 1), ("soc", 1), ("demand_decel_mps2", 1),
    ("pedal_travel", 1), ("friction_torque_request_nm", 1), ("regen_torque_request_nm", 1),
    ("ebs_triggered", 1), ("abs_active", 2), ("mu_surface_peak", 1),
    ("e_kinetic_j", 1), ("e_rotational_j", 1), ("e_friction_j", 1), ("e_regen_mech_j", 1), ("e_regen_elec_j", 1),
    ("e_drive_j", 1), ("e_drag_j", 1), ("e_rolling_j", 1), ("e_grade_j", 1), ("e_slip_j", 1),
    ("e_driveline_j", 1), ("e_battery_chem_j", 1), ("e_battery_loss_j", 1), ("e_battery_terminal_j", 1),
    ("e_battery_polarisation_j", 1), ("phase", 1),
)
COL: dict[str, int] = {}
_i = 0
for _name, _w in COLUMNS:
    COL[_name] = _i
    _i += _w
N_COLS = _i

# ---- state slots -----------------------------------------------------------------------
S_T, S_X, S_V, S_A, S_PITCH, S_PITCH_RATE, S_FGROUND = 0, 1, 2, 3, 4, 5, 6
S_OMEGA = 7          # 4
S_KAPPA = 11         # 4
S_PLINE = 15         # 2 (front, rear)
S_TDISC = 17         # 4
S_TAU_M = 21         # 2
S_SOC, S_V1, S_VREF = 23, 24, 25
S_ABS_MODE = 26      # 2: 1 while ABS controls that axle
S_ABS_LIMIT = 28     # 2: the modulator's pressure limit [Pa]
S_AX_MEAS, S_AX_OFF = 30, 31  # the accelerometer's last reading, its learnt offset [m/s^2]
S_PHASE, S_PHASE_T0, S_STOPS_DONE, S_EBS_T, S_STANDSTILL_T, S_END_T, S_DONE = 32, 33, 34, 35, 36, 37, 38
S_E = 39             # N_E energy accounts, same order as the e_* columns
N_E = 15
S_STEP = S_E + N_E
S_IBAT, S_VBAT = S_STEP + 1, S_STEP + 2
S_DEMAND, S_PEDAL, S_FRIC_REQ, S_REGEN_REQ = S_STEP + 3, S_STEP + 4, S_STEP + 5, S_STEP + 6
S_BRAKE_T0 = S_STEP + 7
S_FRONT_PREV = S_STEP + 8  # the fastest front wheel's surface speed one step ago [m/s]
S_ABS_SLIP_PREV = S_STEP + 10  # 2: the controller's axle slip of the last step
N_STATE = S_STEP + 12

PH_CRUISE, PH_BRAKE, PH_DRIVE, PH_END = 0, 1, 2, 3
E_KIN, E_ROT, E_FRIC, E_REGEN_MECH, E_REGEN_ELEC, E_DRIVE, E_DRAG, E_ROLL, E_GRADE, E_SLIP, E_DL, E_CHEM, E_LOSS, E_TERM, E_POL = range(15)


@njit(cache=True)
def _interp(t, table):
    n = table.shape[0]
    if t <= table[0, 0]:
        return table[0, 1]
    for k in range(1, n):
        if t <= table[k, 0]:
            t0 = table[k - 1, 0]
            t1 = table[k, 0]
            if t1 <= t0:
                return table[k, 1]
            return table[k - 1, 1] + (table[k, 1] - table[k - 1, 1]) * (t - t0) / (t1 - t0)
    return table[n - 1, 1]


@njit(cache=True)
def _cruise_resistance(p, speed_mps):
    """What the motors must give to hold a speed: drag, rolling, grade and driveline drag [N]."""
    return (drag_force(speed_mps, p[P_RHO], p[P_CX], p[P_AREA]) + p[P_F_R] * p[P_MASS] * p[P_G]
            + grade_force(p[P_MASS], p[P_G], p[P_GRADE]) + 2.0 * p[P_DL_DRAG] / p[P_R_R])


@njit(cache=True)
def _balance_bar(p_master, balance):
    """Balance bar: the circuit of the larger share gets the master pressure, the other its ratio (equal calipers)."""
    if balance >= 0.5:
        return p_master, p_master * (1.0 - balance) / balance
    return p_master * balance / (1.0 - balance), p_master


@njit(cache=True)
def _surface_row(x, surf):
    row = 0
    for k in range(1, surf.shape[0]):
        if x >= surf[k, 0]:
            row = k
    return row


@njit(cache=True)
def initial_state(p, bat):
    s = np.zeros(N_STATE)
    v0 = p[P_V0]
    s[S_V] = v0
    s[S_VREF] = v0
    for i in range(4):
        r = p[P_R_F] if i < 2 else p[P_R_R]
        s[S_OMEGA + i] = v0 / r
        s[S_TDISC + i] = p[P_DISC_T0]
        # the slip state of rolling at omega = v0 / r, as one step of its equation gives it (zero,
        # or a rounding error of v0 - (v0 / r) r: the same as the first step always had)
        s[S_KAPPA + i] = slip_state_step(0.0, v0, s[S_OMEGA + i], r, p[P_SIGMA0], p[P_DT])
    s[S_SOC] = p[P_SOC0]
    s[S_ABS_LIMIT] = p[P_P_MAX]
    s[S_ABS_LIMIT + 1] = p[P_P_MAX]
    s[S_FRONT_PREV] = v0
    # the ECU has been cruising: its accelerometer reads the grade, the offset it learnt too
    s[S_AX_MEAS] = imu_specific_force(0.0, p[P_G], p[P_GRADE], 0.0)[0]
    s[S_AX_OFF] = s[S_AX_MEAS]
    s[S_EBS_T] = -1.0
    s[S_STANDSTILL_T] = -1.0
    s[S_END_T] = -1.0
    s[S_BRAKE_T0] = -1.0
    ocv = acc.lookup(s[S_SOC], bat[0], bat[1])
    s[S_VBAT] = p[P_NS] * ocv
    s[S_E + E_KIN] = 0.5 * p[P_MASS] * v0 * v0
    rot = 0.0
    for i in range(4):
        inertia = p[P_I_F] if i < 2 else p[P_I_R]
        rot += 0.5 * inertia * s[S_OMEGA + i] ** 2
    s[S_E + E_ROT] = rot
    # motors start at the torque that holds the cruise speed (drag, rolling, grade, driveline)
    if p[P_TRACTIVE_ON] > 0.5:
        resist = _cruise_resistance(p, v0)
        tau = motor_torque(resist * p[P_R_R] / 2.0, p[P_RATIO], p[P_ETA_G])
        s[S_TAU_M] = tau
        s[S_TAU_M + 1] = tau
    return s


@njit(cache=True)
def _record(rec, k, s, p, fz, fx, mu_pk, tb, tcap, tau_m, w_m, t_regen, imu_ax, imu_az, abs_act, mu_surf):
    rec[k, 0] = s[S_T]
    rec[k, 1] = s[S_X]
    rec[k, 2] = s[S_V]
    rec[k, 3] = s[S_A]
    rec[k, 4] = s[S_PITCH]
    rec[k, 5] = s[S_PITCH_RATE]
    rec[k, 6] = imu_ax
    rec[k, 7] = imu_az
    for i in range(4):
        rec[k, 8 + i] = s[S_OMEGA + i]
        rec[k, 12 + i] = s[S_KAPPA + i]
        rec[k, 16 + i] = fz[i]
        rec[k, 20 + i] = fx[i]
        rec[k, 24 + i] = mu_pk[i]
        rec[k, 28 + i] = tb[i]
        rec[k, 32 + i] = tcap[i]
        rec[k, 36 + i] = s[S_TDISC + i]
    for j in range(2):
        rec[k, 40 + j] = s[S_PLINE + j]
        rec[k, 42 + j] = tau_m[j]
        rec[k, 44 + j] = w_m[j]
        rec[k, 46 + j] = t_regen[j]
        rec[k, 56 + j] = abs_act[j]
    rec[k, 48] = s[S_IBAT]
    rec[k, 49] = s[S_VBAT]
    rec[k, 50] = s[S_SOC]
    rec[k, 51] = s[S_DEMAND]
    rec[k, 52] = s[S_PEDAL]
    rec[k, 53] = s[S_FRIC_REQ]
    rec[k, 54] = s[S_REGEN_REQ]
    rec[k, 55] = 1.0 if (s[S_EBS_T] >= 0.0 and s[S_T] >= s[S_EBS_T]) else 0.0
    rec[k, 58] = mu_surf
    for e in range(N_E):
        rec[k, 59 + e] = s[S_E + e]
    rec[k, 59 + N_E] = s[S_PHASE]


@njit(cache=True)
def _run(s, p, bat, surf, prof, rec):
    """Advance ``s`` in place until the run ends or ``rec`` is full; return rows recorded."""
    dt = p[P_DT]
    mass = p[P_MASS]
    g = p[P_G]
    grade = p[P_GRADE]
    every = int(p[P_RECORD_EVERY])
    n_rec = rec.shape[0]
    k = 0
    fz = np.zeros(4)
    fx = np.zeros(4)
    mu_pk = np.zeros(4)
    tb = np.zeros(4)
    tcap = np.zeros(4)
    tau_m = np.zeros(2)
    w_m = np.zeros(2)
    t_regen = np.zeros(2)
    abs_act = np.zeros(2)
    omega_new = np.zeros(4)
    balance = p[P_BALANCE]
    man = int(p[P_MANOEUVRE])
    strat = int(p[P_STRATEGY])
    tractive = p[P_TRACTIVE_ON] > 0.5
    decay_br = math.exp(-dt / p[P_TAU_BR])
    decay_mot = math.exp(-dt / p[P_TAU_MOT])
    while k < n_rec and s[S_DONE] < 0.5:
        t = s[S_T]
        v = s[S_V]
        # ---------------- controller -------------------------------------------------
        # speed reference from the wheels and the accelerometer (never the true speed)
        wheel_v = 0.0
        front_v = 0.0
        for i in range(4):
            r = p[P_R_F] if i < 2 else p[P_R_R]
            wheel_v = max(wheel_v, s[S_OMEGA + i] * r)
            if i < 2:
                front_v = max(front_v, s[S_OMEGA + i] * r)
        vref, s[S_AX_OFF] = reference_speed_step(s[S_VREF], s[S_AX_OFF], wheel_v, front_v, s[S_FRONT_PREV],
                                                 s[S_AX_MEAS], p[P_PITCH_GRAD], int(s[S_PHASE]) == PH_BRAKE,
                                                 p[P_VREF_DECEL], dt)
        s[S_FRONT_PREV] = front_v
        s[S_VREF] = vref
        phase = int(s[S_PHASE])
        if phase == PH_CRUISE:
            wait = p[P_TRIGGER_T] if s[S_STOPS_DONE] == 0 else p[P_COOL_DOWN]
            if t - s[S_PHASE_T0] >= wait - 1e-12:
                phase = PH_BRAKE
                s[S_PHASE_T0] = t
                s[S_BRAKE_T0] = t
                if man == 0:
                    s[S_EBS_T] = t
        elif phase == PH_BRAKE:
            released = False
            if p[P_RELEASE_V] > 0.0 and vref < p[P_RELEASE_V]:
                released = True
            if man == 3 and vref < p[P_REGEN_CUT]:
                released = True
            if released:
                s[S_STOPS_DONE] += 1
                s[S_PHASE_T0] = t
                if s[S_STOPS_DONE] < p[P_STOPS]:
                    phase = PH_DRIVE
                else:
                    phase = PH_END
                    s[S_END_T] = t + 0.5
        elif phase == PH_DRIVE:
            if vref >= p[P_V0]:
                phase = PH_CRUISE
                s[S_PHASE_T0] = t
        s[S_PHASE] = phase
        ebs_on = s[S_EBS_T] >= 0.0
        ts_on = tractive and not ebs_on

        # regen available at the wheels [N at the ground] (motors, accumulator, speed)
        w_rear = 0.5 * (s[S_OMEGA + 2] + s[S_OMEGA + 3])
        w_mot = abs(w_rear) * p[P_RATIO]
        soc_now = s[S_SOC]
        ocv = acc.lookup(soc_now, bat[0], bat[1])
        r0c = acc.lookup(soc_now, bat[0], bat[2])
        i_chg = acc.max_charge_current_pack(s[S_SOC], s[S_V1], ocv, r0c, p[P_NS], p[P_NP], p[P_CELL_VMAX],
                                            p[P_CELL_CHG], p[P_TAPER])
        v_chg = p[P_NS] * (ocv + r0c * i_chg / p[P_NP] - s[S_V1])
        tau_env = torque_envelope(w_mot, p[P_MOT_TMAX], p[P_MOT_CUT], p[P_MOT_WMAX], p[P_MOT_PMAX])
        if w_mot > 1e-3:
            tau_bat = v_chg * i_chg / (2.0 * p[P_ETA_M] * w_mot)
            tau_avail = min(tau_env, tau_bat)
        else:
            tau_avail = 0.0
        # the command fades to zero 10 % above the EV.3.3.3 cut-off, so the lagging torque is gone by then
        tau_avail *= regen_speed_factor(vref, 1.1 * p[P_REGEN_CUT], p[P_REGEN_FADE])
        if not ts_on:
            tau_avail = 0.0
        f_regen_avail = -2.0 * wheel_torque(-tau_avail, p[P_RATIO], p[P_ETA_G]) / p[P_R_R]

        f_req = 0.0        # braking force demanded [N]
        f_regen = 0.0      # regen force asked [N]
        f_drive = 0.0      # drive force asked [N]
        p_cmd_f = 0.0
        p_cmd_r = 0.0
        pedal = 0.0
        bywire = False
        f_fric_f = 0.0
        f_fric_r = 0.0
        resist = _cruise_resistance(p, vref)
        if phase == PH_CRUISE or phase == PH_DRIVE:
            acc_target = p[P_DRIVE_ACCEL] if phase == PH_DRIVE else 0.0
            f_drive = resist + mass * acc_target
            if phase == PH_CRUISE:
                f_drive += mass * 2.0 * (p[P_V0] - vref)
            if not ts_on:
                f_drive = 0.0
        elif phase == PH_BRAKE:
            tb0 = t - s[S_BRAKE_T0]
            if man == 0:      # EBS: full pneumatic pressure after the reaction delay, mechanical only
                if t >= s[S_EBS_T] + p[P_EBS_DELAY] - 1e-12:
                    p_cmd_f, p_cmd_r = _balance_bar(p[P_P_MAX], balance)
            elif man == 1:    # deceleration request from the planner: the brakes give what drag and
                # rolling resistance do not, for the car's mass and its spinning wheels and rotors
                d_req = _interp(tb0, prof)
                f_req = p[P_M_EFF] * d_req - drag_force(vref, p[P_RHO], p[P_CX], p[P_AREA]) - p[P_F_R] * mass * g
                f_req = max(f_req, 0.0) if d_req > 0.0 else 0.0
            elif man == 2:    # pedal
                pedal = _interp(tb0, prof)
            else:             # coast: Category A regen on lift-off
                f_regen = min(f_regen_avail, mass * p[P_OP_DECEL])
            if man == 1:
                if strat == 0:
                    f_fric_f = balance * f_req
                    f_fric_r = (1.0 - balance) * f_req
                elif strat == 1:
                    f_regen = min(f_regen_avail, p[P_PAR_FRAC] * f_req)
                    f_fric_f = balance * f_req
                    f_fric_r = (1.0 - balance) * f_req
                elif strat == 2:
                    phi = balance
                    if p[P_SERIES_IDEAL] > 0.5:
                        zd = f_req / (mass * g)
                        phi = (p[P_WHEELBASE] - p[P_LF] + zd * p[P_H]) / p[P_WHEELBASE]
                    f_regen = min(f_regen_avail, (1.0 - phi) * f_req)
                    f_fric_f = phi * f_req
                    f_fric_r = (1.0 - phi) * f_req - f_regen
                    bywire = True
                else:
                    f_regen = min(f_regen_avail, mass * p[P_OP_DECEL], f_req)
                    f_fric_f = balance * f_req
                    f_fric_r = (1.0 - balance) * f_req
                if bywire:
                    p_cmd_f = f_fric_f * p[P_R_F] / (2.0 * p[P_GAIN])
                    p_rear_caliper = f_fric_r * p[P_R_R] / (2.0 * p[P_GAIN])
                    if p[P_VALVE_ON] > 0.5:
                        p_cmd_r = proportioning_valve_inverse(p_rear_caliper, p[P_VALVE_KNEE], p[P_VALVE_FACTOR])
                    else:
                        p_cmd_r = p_rear_caliper
                else:
                    f_fric = f_fric_f + f_fric_r
                    # balance bar: front per wheel torque = balance x total / 2, rear circuit follows
                    p_cmd_f = balance * f_fric * p[P_R_F] / (2.0 * p[P_GAIN])
                    p_cmd_r = (1.0 - balance) * f_fric * p[P_R_R] / (2.0 * p[P_GAIN])
            elif man == 2:
                if strat == 0:
                    hyd = pedal
                else:
                    tr = p[P_PEDAL_REGEN]
                    hyd = min(max((pedal - tr) / (1.0 - tr), 0.0), 1.0)
                    f_regen = f_regen_avail * min(pedal / tr, 1.0) if tr > 0.0 else f_regen_avail
                p_cmd_f, p_cmd_r = _balance_bar(p[P_P_MAX] * hyd, balance)
        # pressures: limits, failure, ABS
        p_cmd_f = min(max(p_cmd_f, 0.0), p[P_P_MAX])
        p_cmd_r = min(max(p_cmd_r, 0.0), p[P_P_MAX] * 4.0)
        fail = int(p[P_FAILURE])
        if fail == 1:
            p_cmd_f = 0.0
        elif fail == 2:
            p_cmd_r = 0.0
        p_cal_r = proportioning_valve(p_cmd_r, p[P_VALVE_KNEE], p[P_VALVE_FACTOR]) if p[P_VALVE_ON] > 0.5 else p_cmd_r
        p_cmd_r_limit = p[P_P_MAX] * 4.0
        if p[P_ABS_ON] > 0.5 and phase == PH_BRAKE and vref > p[P_ABS_MIN_V]:
            for ax in range(2):
                r = p[P_R_F] if ax == 0 else p[P_R_R]
                slip_c = 0.0
                for i in range(2 * ax, 2 * ax + 2):
                    slip_c = max(slip_c, (vref - s[S_OMEGA + i] * r) / vref)
                cmd = p_cmd_f if ax == 0 else p_cal_r
                kp, kd = axle_gains(vref, p[P_I_F] if ax == 0 else p[P_I_R], r, p[P_GAIN], p[P_ABS_BW], p[P_TAU_BR])
                active, limit = abs_limit_step(s[S_ABS_MODE + ax] > 0.5, slip_c, s[S_ABS_SLIP_PREV + ax],
                                               s[S_PLINE + ax], cmd, (p[P_TMAX_F] if ax == 0 else p[P_TMAX_R]) / p[P_GAIN],
                                               p[P_ABS_TARGET], p[P_ABS_REL], p[P_ABS_REAPP], kp, kd,
                                               p[P_ABS_REL_RATE], p[P_ABS_REAPP_RATE], p[P_TAU_BR], dt)
                s[S_ABS_MODE + ax] = 1.0 if active else 0.0
                s[S_ABS_LIMIT + ax] = limit
                s[S_ABS_SLIP_PREV + ax] = slip_c
                abs_act[ax] = 1.0 if (active and limit < cmd) else 0.0
                if active:
                    if ax == 0:
                        p_cmd_f = min(p_cmd_f, limit)
                    else:
                        p_cmd_r_limit = limit
        else:
            abs_act[0] = 0.0
            abs_act[1] = 0.0
            s[S_ABS_MODE] = 0.0
            s[S_ABS_MODE + 1] = 0.0
        # ---------------- actuators --------------------------------------------------
        p_in_r = min(p_cal_r, p_cmd_r_limit)  # ABS acts at the caliper side of the rear circuit
        s[S_PLINE] = lag_step(s[S_PLINE], p_cmd_f, decay_br)
        s[S_PLINE + 1] = lag_step(s[S_PLINE + 1], p_in_r, decay_br)
        # motors: shaft torque commands (negative = regen)
        if f_regen > 0.0:
            tau_cmd = motor_torque(-f_regen * p[P_R_R] / 2.0, p[P_RATIO], p[P_ETA_G])
        elif f_drive > 0.0:
            tau_cmd = motor_torque(f_drive * p[P_R_R] / 2.0, p[P_RATIO], p[P_ETA_G])
        else:
            tau_cmd = 0.0
        tau_lim = torque_envelope(w_mot, p[P_MOT_TMAX], p[P_MOT_CUT], p[P_MOT_WMAX], p[P_MOT_PMAX])
        tau_cmd = min(max(tau_cmd, -tau_lim), tau_lim)
        if not ts_on:
            tau_cmd = 0.0
        p_elec = 0.0
        for j in range(2):
            s[S_TAU_M + j] = lag_step(s[S_TAU_M + j], tau_cmd, decay_mot)
            if not ts_on or (vref < p[P_REGEN_CUT] and s[S_TAU_M + j] < 0.0):
                s[S_TAU_M + j] = 0.0  # no regeneration below 5 km/h (FSAE EV.3.3.3), enforced by the inverter
            w_m[j] = s[S_OMEGA + 2 + j] * p[P_RATIO]
            tau_m[j] = s[S_TAU_M + j]
            p_elec += electrical_power(tau_m[j], w_m[j], p[P_ETA_M])
        if phase != PH_BRAKE or man == 0 or man == 2:
            s[S_DEMAND] = 0.0
        elif man == 1:
            s[S_DEMAND] = _interp(t - s[S_BRAKE_T0], prof)
        else:
            s[S_DEMAND] = p[P_OP_DECEL]
        s[S_PEDAL] = pedal
        s[S_FRIC_REQ] = 2.0 * p[P_GAIN] * (p_cmd_f + p_cal_r)
        s[S_REGEN_REQ] = f_regen * p[P_R_R]
        # ---------------- accumulator ------------------------------------------------
        ocv_d = ocv
        r0_d = acc.lookup(soc_now, bat[0], bat[3])
        r1_d = acc.lookup(soc_now, bat[0], bat[4])
        tau1_d = acc.lookup(soc_now, bat[0], bat[5])
        ns = p[P_NS]
        npar = p[P_NP]
        e_src = ns * (ocv_d - s[S_V1])
        r_d = ns * r0_d / npar
        r_c = ns * r0c / npar
        r_pack = r_d if p_elec >= 0.0 else r_c
        disc = e_src * e_src - 4.0 * r_pack * p_elec
        i_pack = (e_src - math.sqrt(max(disc, 0.0))) / (2.0 * r_pack)
        i_cell = i_pack / npar
        r0_used = r0_d if i_cell >= 0.0 else r0c
        term, chem, loss, stored = acc.pack_energy_terms(s[S_SOC], s[S_V1], i_cell, dt, r0_used, r1_d, tau1_d,
                                                         p[P_CAP_AH], bat[0], bat[1], ns, npar)
        s[S_IBAT] = i_pack
        s[S_VBAT] = acc.pack_terminal_voltage(ocv_d, s[S_V1], r0_used, i_cell, ns)
        s[S_V1] = acc.rc_step(s[S_V1], i_cell, r1_d, tau1_d, dt)
        s[S_SOC] = acc.soc_step(s[S_SOC], i_cell, p[P_CAP_AH], dt)
        s[S_E + E_CHEM] -= chem
        s[S_E + E_LOSS] += loss
        s[S_E + E_TERM] -= term
        s[S_E + E_POL] += stored
        if p_elec < 0.0:
            s[S_E + E_REGEN_ELEC] += -p_elec * dt
        # ---------------- tyres and wheels ---------------------------------------------
        down = downforce(v, p[P_RHO], p[P_CZ], p[P_AREA])
        fz_f, fz_r = axle_normal_loads(mass, g, grade, p[P_WHEELBASE], p[P_LF], p[P_H], s[S_FGROUND], down,
                                       p[P_DOWN_FRONT])
        x_front = s[S_X] + p[P_LF]
        x_rear = s[S_X] - (p[P_WHEELBASE] - p[P_LF])
        row_f = _surface_row(x_front, surf)
        row_r = _surface_row(x_rear, surf)
        f_sum = 0.0
        p_fric = 0.0
        p_slip = 0.0
        p_dl = 0.0
        p_mot = 0.0
        rot_new = 0.0
        for i in range(4):
            front = i < 2
            r = p[P_R_F] if front else p[P_R_R]
            inertia = p[P_I_F] if front else p[P_I_R]
            row = row_f if front else row_r
            c1 = surf[row, 1]
            c2 = surf[row, 2]
            c3 = surf[row, 3]
            c4 = surf[row, 4]
            fz[i] = 0.5 * (fz_f if front else fz_r)
            lf = load_factor(fz[i], p[P_FZ_NOM], p[P_LOAD_SENS])
            mu_pk[i] = surf[row, 5] * lf
            w = s[S_OMEGA + i]
            kap = s[S_KAPPA + i]  # the slip state at this step's start (advanced at its end, below)
            f_slip = tyre_force(kap, fz[i], lf, c1, c2, c3, c4, v)
            k_x = initial_slope(c1, c2, c3) * lf * fz[i] / p[P_SIGMA0]
            c_d = 2.0 * p[P_TYRE_ZETA] * math.sqrt(k_x * mass / 4.0)
            damp = low_speed_damping(v, p[P_VLOW], c_d)
            if abs(kap) > peak_slip(c1, c2, c3):
                damp = 0.0  # a sliding patch: the carcass' damper carries no force (a locked wheel slides on)
            # the damper works on the carcass, not on a sliding patch: the total stays within the peak
            slip_v = abs(v - w * r)
            if damp > 0.0 and slip_v > 1e-9:
                damp = min(damp, max(mu_pk[i] * fz[i] - abs(f_slip), 0.0) / slip_v)
            # brake capacity at this pressure, pad friction from disc temperature and rubbing speed
            ff = pad_friction_factor(s[S_TDISC + i], abs(w) * p[P_PAD_RADIUS], p[P_FADE_ON], p[P_FADE_FULL],
                                     p[P_FADE_LOSS], p[P_PAD_SPEED])
            pl = s[S_PLINE] if front else s[S_PLINE + 1]
            tcap[i] = brake_capacity(pl, p[P_GAIN], ff, p[P_TMAX_F] if front else p[P_TMAX_R])
            other = 0.0
            t_dl = 0.0
            t_mw = 0.0
            if not front:
                j = i - 2
                tau = s[S_TAU_M + j]
                t_mw = wheel_torque(tau, p[P_RATIO], p[P_ETA_G])
                t_dl = p[P_DL_DRAG] * regularised_sign(w, 1.0) + p[P_DL_VISC] * w
                other = t_mw - t_dl
                t_regen[j] = -t_mw if t_mw < 0.0 else 0.0
            wn, brake, force = wheel_step(w, inertia, r, f_slip, damp, v, other, tcap[i], dt)
            if wn == 0.0 and abs(v) < 0.05 and abs(kap) > 0.0:
                # a patch that stops sliding keeps the elastic deflection of the force it carries (once:
                # in the near-linear range the state is left alone, so a held car cannot creep)
                kap_elastic = abs(f_slip) / (initial_slope(c1, c2, c3) * lf * fz[i])
                if kap_elastic < 0.8 * abs(kap):
                    s[S_KAPPA + i] = math.copysign(kap_elastic, kap)
            omega_new[i] = wn
            tb[i] = brake
            fx[i] = force
            f_sum += force
            w_mid = 0.5 * (w + wn)
            p_fric += brake * w_mid
            p_dl += t_dl * w_mid
            p_mot += t_mw * w_mid
            rot_new += 0.5 * inertia * wn * wn
        # ---------------- vehicle ---------------------------------------------------------
        f_drag = drag_force(v, p[P_RHO], p[P_CX], p[P_AREA])
        f_roll = rolling_resistance(p[P_F_R], fz_f + fz_r, v)
        f_grade = grade_force(mass, g, grade)
        a = -(f_sum + f_drag + f_roll + f_grade) / mass
        v_new = v + a * dt
        v_mid = 0.5 * (v + v_new)
        for i in range(4):
            r = p[P_R_F] if i < 2 else p[P_R_R]
            p_slip += fx[i] * (v_mid - 0.5 * (s[S_OMEGA + i] + omega_new[i]) * r)
            s[S_OMEGA + i] = omega_new[i]
        s[S_X] += v_mid * dt
        s[S_V] = v_new
        # slip states to the end of the step, with the new speeds: the state recorded at t is the
        # one of the wheel and vehicle speeds recorded at t (the force of the next step uses it)
        row_f = _surface_row(s[S_X] + p[P_LF], surf)
        row_r = _surface_row(s[S_X] - (p[P_WHEELBASE] - p[P_LF]), surf)
        for i in range(4):
            row = row_f if i < 2 else row_r
            sig = relaxation_length(s[S_KAPPA + i], p[P_SIGMA0], surf[row, 1], surf[row, 2], surf[row, 3])
            s[S_KAPPA + i] = slip_state_step(s[S_KAPPA + i], v_new, s[S_OMEGA + i], p[P_R_F] if i < 2 else p[P_R_R],
                                             sig, dt)
        s[S_A] = a
        s[S_FGROUND] = f_sum + f_roll
        s[S_PITCH], s[S_PITCH_RATE] = pitch_step(s[S_PITCH], s[S_PITCH_RATE], -a, g, p[P_PITCH_GRAD],
                                                 p[P_PITCH_WN], p[P_PITCH_ZETA], dt)
        imu_ax, imu_az = imu_specific_force(a, g, grade, s[S_PITCH])
        s[S_AX_MEAS] = imu_ax
        # discs
        for i in range(4):
            front = i < 2
            heat = p[P_HEAT_SHARE] * max(tb[i] * s[S_OMEGA + i], 0.0)
            cond = p[P_COOL0] + p[P_COOL_V] * abs(v_new)
            s[S_TDISC + i] = disc_temperature_step(s[S_TDISC + i], heat, p[P_DISC_M_F] if front else p[P_DISC_M_R],
                                                   p[P_DISC_C], cond, p[P_AMBIENT], dt)
        # energy accounts
        s[S_E + E_KIN] = 0.5 * mass * v_new * v_new
        s[S_E + E_ROT] = rot_new
        s[S_E + E_FRIC] += p_fric * dt
        if p_mot < 0.0:
            s[S_E + E_REGEN_MECH] += -p_mot * dt
        else:
            s[S_E + E_DRIVE] += p_mot * dt
        s[S_E + E_DRAG] += f_drag * v_mid * dt
        s[S_E + E_ROLL] += f_roll * v_mid * dt
        s[S_E + E_GRADE] += f_grade * v_mid * dt
        s[S_E + E_SLIP] += p_slip * dt
        s[S_E + E_DL] += p_dl * dt
        # ---------------- time, end of run -------------------------------------------------
        s[S_STEP] += 1.0
        s[S_T] = s[S_STEP] * dt
        t = s[S_T]
        if s[S_STANDSTILL_T] < 0.0 and phase == PH_BRAKE and s[S_V] < 0.01:
            s[S_STANDSTILL_T] = t
            s[S_END_T] = t + p[P_HOLD_T]
        if (s[S_END_T] >= 0.0 and t >= s[S_END_T] - 1e-12) or t >= p[P_MAX_T] - 1e-12:
            s[S_DONE] = 1.0
        if int(s[S_STEP]) % every == 0 or s[S_DONE] > 0.5:
            mu_surf = surf[_surface_row(s[S_X], surf), 5]
            _record(rec, k, s, p, fz, fx, mu_pk, tb, tcap, tau_m, w_m, t_regen, imu_ax, imu_az, abs_act, mu_surf)
            k += 1
    return k


# ---- Python API ---------------------------------------------------------------------------
DEFAULT_DT_S = 0.001
DEFAULT_RECORD_DT_S = 0.001


def simulate(vehicle, scenario, seed: int = 0, dt_s: float = DEFAULT_DT_S, record_dt_s: float | None = None):
    """Simulate one run and return its :class:`~brakelab.simulation.result.SimResult` (ground truth).

    ``seed`` does not affect the physics (which is deterministic); it is carried to the sensor
    models and the log. ``record_dt_s`` defaults to 1 ms, 5 ms for runs with repeated stops.
    """
    from brakelab.simulation.params import battery_tables, build_params, profile_table, surface_tables
    from brakelab.simulation.result import SimResult
    from brakelab.simulation.truth_metrics import compute_events_and_metrics

    if record_dt_s is None:
        record_dt_s = DEFAULT_RECORD_DT_S if scenario.stops == 1 else 0.005
    every = max(1, int(round(record_dt_s / dt_s)))
    params = build_params(vehicle, scenario, dt_s, every)
    bat = battery_tables(vehicle)
    surf = surface_tables(scenario)
    prof = profile_table(scenario)
    state = initial_state(params, bat)
    chunks = []
    chunk_rows = int(min(scenario.max_duration_s, 20.0) / (every * dt_s)) + 2
    while state[S_DONE] < 0.5:
        rec = np.empty((chunk_rows, N_COLS))
        n = _run(state, params, bat, surf, prof, rec)
        chunks.append(rec[:n])
    data = np.concatenate(chunks) if len(chunks) > 1 else chunks[0]
    channels = {}
    for name, width in COLUMNS:
        c = COL[name]
        channels[name] = data[:, c] if width == 1 else data[:, c:c + width]
    t = channels.pop("t_s")
    result = SimResult(vehicle=vehicle, scenario=scenario, seed=seed, dt_s=dt_s, record_dt_s=every * dt_s,
                       t_s=t, channels=channels)
    result.events, result.metrics = compute_events_and_metrics(result, state)
    return result
