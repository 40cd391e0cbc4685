"""The ABS of the car's computer: a speed reference from the wheels and the accelerometer, and a
slip-target pressure controller per axle (pure functions; the engine keeps their state).

What the ECU knows: the four wheel speeds, the IMU's longitudinal specific force, the line
pressure of each circuit (its transducers) and the car's own constants (wheel inertias, radii,
caliper gain, pitch gradient). It never reads the true vehicle speed. It reads the sensors' true
values (the noise, bias and quantisation of ``simulation/sensors.py`` are applied to the log only):
the accelerometer's own bias would be learnt into the offset like the grade.

Speed reference (:func:`reference_speed_step`)
    The accelerometer reads a + g sin(grade) - g sin(pitch) (nose-down pitch adds to the reading;
    with the static pitch gradient k [rad per g], pitch = k (-a)/g, so the reading is about
    a (1 + k) + g sin(grade)). The grade-and-bias offset is learnt while the wheels are reliable
    (not braking) from the reading minus (1 + k) x the fastest front wheel's acceleration, low-passed
    over ``OFFSET_TAU_S``. While braking the reference is integrated from the offset-corrected
    reading, slope-limited to ``max_decel``, and never below the fastest wheel (no wheel is faster
    than the car when all four brake); when the fastest wheel is within ``TRUST_SLIP`` of it
    (rolling freely) it pulls the reference towards it with the rate ``PULL_RATE_PER_S``. Outside
    braking the reference is the fastest front (undriven) wheel.

Slip-target controller (:func:`abs_limit_step`)
    Each circuit's modulator sets a pressure limit (at the caliper side) that the line pressure
    then follows through the hydraulic lag. The axle's slip is that of its more slipping wheel
    (select-low), measured against the reference. ABS takes over an axle when that slip exceeds
    the target: the limit starts at the measured line pressure and moves by a PI law in velocity
    form, dp = Kp (e - e_prev) + Ki e dt with e = target - slip, the gains scaled with the
    reference speed so that the loop's crossover stays at ``bandwidth`` for the axle's inertia
    (slip rate per torque error is r / (I v)): Kp = bandwidth I v / (gain r), Ki = Kp x bandwidth / 4.
    The change per step is limited by the modulator's dump and reapply rates, and above the
    release slip the modulator dumps at its full rate (the wheel is past the peak). The limit stays
    between zero and the pressure that saturates the caliper (anti-windup). The axle is handed back
    when the driver asks less than the limit and the slip is below the reapply slip.
"""

from __future__ import annotations

from numba import njit

OFFSET_TAU_S = 0.2  # low-pass of the accelerometer offset learnt while not braking [s]
TRUST_SLIP = 0.02  # a wheel this close to the reference rolls freely: the reference follows it ...
PULL_RATE_PER_S = 5.0  # ... at this rate [1/s]
RISE_MPS2 = 1.0  # while braking the reference rises at most this much faster than integrated [m/s^2]
INTEGRAL_RATIO = 0.25  # integral corner / crossover of the slip loop [-]


@njit(cache=True)
def reference_speed_step(vref: float, offset: float, wheel_max: float, front_max: float, front_prev: float,
                         accel_reading: float, pitch_gain: float, braking: bool, max_decel: float,
                         dt: float) -> tuple[float, float]:
    """One step of the ECU's speed reference; returns (vref [m/s], accelerometer offset [m/s^2]).

    ``wheel_max``: fastest wheel surface speed omega r [m/s]; ``front_max``/``front_prev``: fastest
    front wheel now and one step ago [m/s]; ``accel_reading``: the IMU's x specific force of the
    last step [m/s^2]; ``pitch_gain``: static pitch per g of deceleration [rad]."""
    if not braking:
        a_wheel = (front_max - front_prev) / dt
        alpha = dt / (OFFSET_TAU_S + dt)
        offset += alpha * ((accel_reading - (1.0 + pitch_gain) * a_wheel) - offset)
        return front_max, offset
    a_est = (accel_reading - offset) / (1.0 + pitch_gain)
    a_est = max(a_est, -max_decel)
    v = vref + a_est * dt
    # a wheel spinning back up after a dump overshoots the car (the tyre's carcass spring): the
    # reference follows a faster wheel at most RISE_MPS2 faster than the accelerometer says
    w = min(wheel_max, v + RISE_MPS2 * dt)
    if w >= v * (1.0 - TRUST_SLIP):
        v += min(PULL_RATE_PER_S * dt, 1.0) * (w - v)
    return max(v, w), offset


@njit(cache=True)
def axle_gains(vref: float, inertia_kgm2: float, radius_m: float, gain_nm_per_pa: float,
               natural_radps: float, tau_s: float) -> tuple[float, float]:
    """(Kp [Pa per unit slip], Kd [Pa per unit slip per second]) of one axle's slip loop at ``vref``.

    Near the friction peak a pressure error x moves the slip at ds/dt = c x, c = r gain / (I v).
    With the limit set to p_line + Kp e - Kd ds/dt and the line following its command through
    the lag tau, dp/dt = (Kp e - Kd ds/dt) / tau exactly, so the slip error obeys
    y'' + (c Kd / tau) y' + (c Kp / tau) y = 0: Kd = 1/c (damping 1/(2 tau wn)) and
    Kp = wn^2 tau / c place it at the natural frequency wn."""
    c_inv = inertia_kgm2 * max(vref, 1.0) / (gain_nm_per_pa * radius_m)
    return natural_radps * natural_radps * tau_s * c_inv, c_inv


@njit(cache=True)
def abs_limit_step(active: bool, slip: float, slip_prev: float, line_pa: float, command_pa: float,
                   saturation_pa: float, target: float, release_slip: float, reapply_slip: float,
                   kp: float, kd: float, dump_rate: float, reapply_rate: float, tau_s: float,
                   dt: float) -> tuple[bool, float]:
    """One step of an axle's modulator; returns (active, pressure limit [Pa]).

    ``command_pa``: what the driver/EBS asks at the caliper side; ``line_pa``: the measured line
    pressure; ``saturation_pa``: the pressure at the caliper's torque limit. The limit is
    p_line + Kp e - Kd ds/dt (e = target - slip), within what the modulator's dump and reapply
    rates let the line move through the lag tau; above the release slip it dumps at its full rate."""
    if not active:
        if slip > target:
            active = True
            slip_prev = slip
        else:
            return False, saturation_pa
    lo = max(line_pa - dump_rate * tau_s, 0.0)
    if slip > release_slip:
        limit = lo
    else:
        e = target - slip
        limit = line_pa + kp * e - kd * (slip - slip_prev) / dt
        if e > 0.0:  # well below the target the tyre is stiff: reapply faster, up to the full rate at zero slip
            limit += reapply_rate * tau_s * (e / target) ** 2
        limit = min(max(limit, lo), line_pa + reapply_rate * tau_s, saturation_pa)
    if command_pa < limit and slip < reapply_slip:
        active = False
    return active, limit
