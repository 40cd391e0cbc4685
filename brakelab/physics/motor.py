"""The two rear motors (Emrax 188) as generators and drives: torque envelope, lag, efficiency.

Envelope per motor: max torque up to the cut speed, falling linearly to zero at the max speed,
and never above max power / speed. Regeneration is forbidden below 5 km/h (FSAE EV.3.3.3); the
engine fades it out above that speed so the deceleration does not dip.

Gearbox efficiency, one convention (:func:`wheel_torque`, :func:`motor_torque`): the gearbox
loses on the side the power leaves. Driving, the power flows motor -> wheel and the wheel gets
motor torque x ratio x efficiency; regenerating, it flows wheel -> motor and the motor gets the
wheel's power x efficiency, so the wheel gives motor torque x ratio / efficiency (a regen torque
at the wheel is larger than the motor's, reflected). Electrical power likewise: drawn = shaft
power / motor efficiency, regenerated = shaft power x motor efficiency (:func:`electrical_power`).
The simulator, the design tool and the analysis use this.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def torque_envelope(speed_radps: float, max_torque_nm: float, cut_speed_radps: float,
                    max_speed_radps: float, max_power_w: float) -> float:
    """Largest torque magnitude the motor gives at this shaft speed [N m]."""
    w = abs(speed_radps)
    if w >= max_speed_radps:
        return 0.0
    t = max_torque_nm
    if w > cut_speed_radps:
        t = max_torque_nm * (max_speed_radps - w) / (max_speed_radps - cut_speed_radps)
    if w > 1e-6:
        t = min(t, max_power_w / w)
    return t


@njit(cache=True)
def wheel_torque(motor_torque_nm: float, ratio: float, gearbox_efficiency: float) -> float:
    """Torque at the wheel of a motor torque (positive driving, negative regenerating) [N m]."""
    if motor_torque_nm > 0.0:
        return motor_torque_nm * ratio * gearbox_efficiency
    return motor_torque_nm * ratio / gearbox_efficiency


@njit(cache=True)
def motor_torque(wheel_torque_nm: float, ratio: float, gearbox_efficiency: float) -> float:
    """Motor torque that gives this wheel torque (inverse of :func:`wheel_torque`) [N m]."""
    if wheel_torque_nm > 0.0:
        return wheel_torque_nm / (ratio * gearbox_efficiency)
    return wheel_torque_nm * gearbox_efficiency / ratio


@njit(cache=True)
def electrical_power(shaft_torque_nm: float, shaft_speed_radps: float, efficiency: float) -> float:
    """Electrical power drawn by one motor+inverter, negative when regenerating [W]."""
    p = shaft_torque_nm * shaft_speed_radps
    return p / efficiency if p > 0.0 else p * efficiency


@njit(cache=True)
def regen_speed_factor(speed_mps: float, cutoff_mps: float, fade_start_mps: float) -> float:
    """1 above the fade start, 0 below the cut-off (EV.3.3.3), linear in between [-]."""
    if speed_mps <= cutoff_mps:
        return 0.0
    if speed_mps >= fade_start_mps or fade_start_mps <= cutoff_mps:
        return 1.0
    return (speed_mps - cutoff_mps) / (fade_start_mps - cutoff_mps)


def tractive_force(speed_mps: float, motors: int, ratio: float, gearbox_efficiency: float, radius_m: float,
                   max_torque_nm: float, cut_speed_radps: float, max_speed_radps: float, max_power_w: float) -> float:
    """Largest driving force of the motors at the road at this speed: the envelope torque through
    the gearbox (:func:`wheel_torque`, driving) over the radius [N]."""
    w = abs(speed_mps) / radius_m * ratio
    tau = torque_envelope(w, max_torque_nm, cut_speed_radps, max_speed_radps, max_power_w)
    return motors * wheel_torque(tau, ratio, gearbox_efficiency) / radius_m

