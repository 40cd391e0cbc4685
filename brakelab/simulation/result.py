"""The result of one simulated run: ground-truth time series, events and truth metrics.

Channels (all SI, recorded every ``record_dt_s``). Shapes: (n,) or (n, 4) for wheels in the
order FL, FR, RL, RR, or (n, 2) for axles (front, rear) / motors (RL, RR).

=========================  =======  ====================================================
name                       shape    meaning [unit]
=========================  =======  ====================================================
x_m                        (n,)     distance travelled [m]
v_mps                      (n,)     vehicle speed [m/s]
a_mps2                     (n,)     vehicle acceleration dv/dt (negative braking) [m/s^2]
pitch_rad                  (n,)     chassis pitch, nose down positive [rad]
pitch_rate_radps           (n,)     d(pitch)/dt [rad/s]
imu_ax_mps2                (n,)     specific force along the chassis x axis (true) [m/s^2]
imu_az_mps2                (n,)     specific force along the chassis z axis (up, true) [m/s^2]
omega_radps                (n, 4)   wheel spin speed [rad/s]
slip                       (n, 4)   longitudinal braking slip (relaxation state, eq. 2.12) [-]
fz_n                       (n, 4)   normal load [N]
fx_n                       (n, 4)   tyre braking force on the road, positive retarding [N]
mu_peak                    (n, 4)   peak friction available at that wheel (surface x load) [-]
brake_torque_nm            (n, 4)   friction brake torque applied, positive retarding [N m]
brake_capacity_nm          (n, 4)   friction torque the caliper can give at its pressure [N m]
disc_temp_k                (n, 4)   brake disc temperature [K]
line_pressure_pa           (n, 2)   caliper line pressure front, rear (after the valve) [Pa]
motor_torque_nm            (n, 2)   motor shaft torque, negative = regenerating [N m]
motor_speed_radps          (n, 2)   motor shaft speed [rad/s]
regen_torque_wheel_nm      (n, 2)   regen torque at the rear wheels, positive retarding [N m]
battery_current_a          (n,)     pack current, positive = discharge [A]
battery_voltage_v          (n,)     pack terminal voltage [V]
soc                        (n,)     state of charge [-]
demand_decel_mps2          (n,)     deceleration the control asks for [m/s^2]
pedal_travel               (n,)     pedal travel [0..1]
friction_torque_request_nm (n,)     total friction torque asked (all four wheels) [N m]
regen_torque_request_nm    (n,)     total regen torque asked at the wheels [N m]
ebs_triggered              (n,)     1 once the emergency stop was triggered [-]
abs_active                 (n, 2)   1 while ABS modulates that axle [-]
mu_surface_peak            (n,)     peak friction of the surface under the car (nominal load) [-]
e_kinetic_j ... e_*_j      (n,)     energy accounts, see ENERGY_ACCOUNTS
=========================  =======  ====================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brakelab.simulation.scenario import Scenario
from brakelab.vehicle.model import Vehicle

# Energy accounts [J], cumulative from t = 0. Stored energies: kinetic, rotational.
# Work done by/into: friction (brake heat), regen_mech (mechanical power into the motors while
# regenerating), regen_elec (electrical energy delivered to the pack terminals while
# regenerating), drive (mechanical work the motors put into the wheels), drag, rolling,
# grade (work against gravity), slip (tyre slip and damping losses), driveline (bearing
# and gear drag), battery_chem (chemical energy stored, positive = charged), battery_loss
# (heat in R0 and R1), battery_terminal (energy into the pack terminals), battery_polarisation
# (energy held by the RC element): terminal = chem + loss + polarisation.
ENERGY_ACCOUNTS = (
    "e_kinetic_j",
    "e_rotational_j",
    "e_friction_j",
    "e_regen_mech_j",
    "e_regen_elec_j",
    "e_drive_j",
    "e_drag_j",
    "e_rolling_j",
    "e_grade_j",
    "e_slip_j",
    "e_driveline_j",
    "e_battery_chem_j",
    "e_battery_loss_j",
    "e_battery_terminal_j",
    "e_battery_polarisation_j",
)

WHEELS = ("fl", "fr", "rl", "rr")
AXLES = ("front", "rear")
MOTORS = ("rl", "rr")


@dataclass
class SimResult:
    vehicle: Vehicle
    scenario: Scenario
    seed: int
    dt_s: float
    record_dt_s: float
    t_s: np.ndarray
    channels: dict[str, np.ndarray]
    events: dict[str, float | None] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]
