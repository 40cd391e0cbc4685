"""The vehicle's parameters as a validated schema (pydantic).

Field names carry their unit (``mass_kg``, ``torque_cut_speed_rpm``). Values are the ones a
vehicle file gives; :mod:`brakelab.simulation.params` converts the few non-SI ones (rpm,
km/h, bar, degC) to SI once, when a simulation is set up. Unknown keys are rejected.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


class Chassis(_Strict):
    mass_kg: float = Field(gt=0, description="total mass including driver/payload [kg]")
    wheelbase_m: float = Field(gt=0, description="wheelbase L [m]")
    cg_to_front_axle_m: float = Field(gt=0, description="CoG to front axle, a1 = Lf [m]")
    cg_height_m: float = Field(gt=0, description="CoG height h [m]")
    track_front_m: float = Field(gt=0)
    track_rear_m: float = Field(gt=0)
    pitch_inertia_kgm2: float = Field(gt=0)
    pitch_gradient_deg_per_g: float = Field(ge=0, description="static dive per g of deceleration [deg/g]")
    pitch_natural_frequency_hz: float = Field(gt=0)
    pitch_damping_ratio: float = Field(gt=0)
    anti_dive: float = Field(ge=0, le=1)
    anti_lift: float = Field(ge=0, le=1)

    @model_validator(mode="after")
    def _cg_inside_wheelbase(self) -> "Chassis":
        if not self.cg_to_front_axle_m < self.wheelbase_m:
            raise ValueError(
                f"cg_to_front_axle_m ({self.cg_to_front_axle_m}) must be less than wheelbase_m ({self.wheelbase_m})"
            )
        return self

    @property
    def cg_to_rear_axle_m(self) -> float:
        """a2 = Lr = L - Lf [m]."""
        return self.wheelbase_m - self.cg_to_front_axle_m


class Wheels(_Strict):
    rolling_radius_front_m: float = Field(gt=0)
    rolling_radius_rear_m: float = Field(gt=0)
    spin_inertia_front_kgm2: float = Field(gt=0, description="per wheel, hub and brake disc included [kg m^2]")
    spin_inertia_rear_kgm2: float = Field(gt=0, description="per wheel, without the motor [kg m^2]")
    rolling_resistance_coefficient: float = Field(ge=0, le=0.1, description="f_r of eq. 2.6 [-]")


class Tyre(_Strict):
    name: str
    relaxation_length_m: float = Field(gt=0)
    low_speed_threshold_mps: float = Field(gt=0, description="Vlow for slip near standstill [m/s]")
    load_sensitivity: float = Field(ge=0, lt=1, description="mu drop per unit of Fz/Fz_nominal - 1 [-]")
    nominal_load_n: float = Field(gt=0, description="Fz at which the surface curves hold [N]")
    low_speed_damping_ratio: float = Field(ge=0, description="tyre damping at standstill (keeps a held car still) [-]")


class Aero(_Strict):
    frontal_area_m2: float = Field(gt=0)
    drag_coefficient: float = Field(ge=0, description="Cx without the aero kit [-]")
    drag_coefficient_aero_kit: float = Field(ge=0)
    downforce_coefficient_aero_kit: float = Field(ge=0, description="Cz with the aero kit [-]")
    downforce_front_share: float = Field(ge=0, le=1)
    air_density_kgpm3: float = Field(gt=0)
    aero_kit: bool = False


class Brakes(_Strict):
    balance_front: float = Field(ge=0, le=1, description="front share of friction brake torque [-]")
    caliper_piston_diameter_m: float = Field(gt=0)
    caliper_pistons: int = Field(gt=0, description="pistons per caliper (opposed pairs)")
    pad_effective_radius_m: float = Field(gt=0)
    pad_friction: float = Field(gt=0, lt=1.5, description="cold pad-disc friction [-]")
    pad_friction_speed_coefficient_spm: float = Field(ge=0, description="pad friction loss per m/s of rubbing speed [s/m]")
    max_line_pressure_bar: float = Field(gt=0, description="full pressure of the EBS actuator / pedal [bar]")
    max_torque_front_nm: float = Field(gt=0, description="per front wheel [N m]")
    max_torque_rear_nm: float = Field(gt=0, description="per rear wheel [N m]")
    actuation_time_constant_s: float = Field(gt=0)
    prop_valve_enabled: bool = True
    prop_valve_cut_torque_nm: float = Field(gt=0, description="rear wheel torque at the valve knee [N m]")
    prop_valve_cut_factor: float = Field(ge=1, description="slope above the knee is divided by this [-]")
    regular_sign_scale_radps: float = Field(gt=0)
    disc_mass_front_kg: float = Field(gt=0)
    disc_mass_rear_kg: float = Field(gt=0)
    disc_specific_heat_jpkgk: float = Field(gt=0)
    disc_heat_share: float = Field(gt=0, le=1, description="share of friction heat into the disc [-]")
    disc_cooling_w_per_k: float = Field(ge=0, description="convective conductance at standstill [W/K]")
    disc_cooling_speed_w_per_k_per_mps: float = Field(ge=0, description="added conductance per m/s [W/(K m/s)]")
    fade_onset_temperature_c: float
    fade_full_temperature_c: float
    fade_friction_loss: float = Field(ge=0, lt=1, description="fraction of pad friction lost at full fade [-]")
    ambient_temperature_c: float = 25.0

    @model_validator(mode="after")
    def _fade_order(self) -> "Brakes":
        if not self.fade_full_temperature_c > self.fade_onset_temperature_c:
            raise ValueError("fade_full_temperature_c must be above fade_onset_temperature_c")
        return self


class Motor(_Strict):
    count: Literal[2] = 2
    reduction_ratio: float = Field(gt=0)
    gearbox_efficiency: float = Field(gt=0, le=1)
    max_torque_nm: float = Field(gt=0, description="per motor [N m]")
    torque_cut_speed_rpm: float = Field(gt=0)
    max_speed_rpm: float = Field(gt=0)
    max_power_w: float = Field(gt=0, description="per motor [W]")
    torque_constant_nm_per_a: float = Field(gt=0)
    max_current_a: float = Field(gt=0)
    torque_time_constant_s: float = Field(gt=0)
    rotor_inertia_kgm2: float = Field(ge=0)
    efficiency: float = Field(gt=0, le=1, description="motor + inverter, both directions [-]")
    regen_min_speed_kmh: float = Field(ge=0, description="no regeneration below this (FSAE EV.3.3.3) [km/h]")
    driveline_drag_torque_nm: float = Field(ge=0, description="bearing/gear drag per rear wheel [N m]")
    driveline_viscous_nms: float = Field(ge=0, description="viscous drag per rear wheel [N m s/rad]")

    @model_validator(mode="after")
    def _speeds(self) -> "Motor":
        if not self.max_speed_rpm > self.torque_cut_speed_rpm:
            raise ValueError("max_speed_rpm must be above torque_cut_speed_rpm")
        return self


class EquivalentCircuit(_Strict):
    """One-RC cell model tables against SOC (cell level)."""

    source: str = ""
    soc: list[float]
    ocv_v: list[float]
    r0_charge_ohm: list[float]
    r0_discharge_ohm: list[float]
    r1_ohm: list[float]
    tau1_s: list[float]

    @model_validator(mode="after")
    def _tables(self) -> "EquivalentCircuit":
        n = len(self.soc)
        if n < 2:
            raise ValueError("soc needs at least two points")
        for name in ("ocv_v", "r0_charge_ohm", "r0_discharge_ohm", "r1_ohm", "tau1_s"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} has {len(getattr(self, name))} values, soc has {n}")
        if any(b <= a for a, b in zip(self.soc, self.soc[1:])):
            raise ValueError("soc must be strictly increasing")
        if any(r <= 0 for r in self.r0_charge_ohm + self.r0_discharge_ohm + self.r1_ohm + self.tau1_s):
            raise ValueError("resistances and time constants must be positive")
        return self


class AccumulatorThermal(_Strict):
    """Lumped thermal model of a cell (every cell alike): heat from the R0 and R1 losses, a
    heat capacity and a cooling conductance to ambient; R0 follows Arrhenius in temperature."""

    cell_mass_kg: float = Field(gt=0)
    cell_specific_heat_jpkgk: float = Field(gt=0)
    cell_cooling_w_per_k: float = Field(ge=0, description="conductance cell -> ambient [W/K]")
    ambient_temperature_c: float = Field(gt=-60, lt=80)
    r0_reference_temperature_c: float = Field(gt=-60, lt=80, description="temperature of the R0 tables [degC]")
    r0_activation_temperature_k: float = Field(ge=0, description="Ea/R of R0: R0(T) = R0_ref exp(E (1/T - 1/T_ref)) [K]")


class Accumulator(_Strict):
    cells_series: int = Field(gt=0)
    cells_parallel: int = Field(gt=0)
    cell_capacity_ah: float = Field(gt=0)
    cell_max_voltage_v: float = Field(gt=0)
    cell_min_voltage_v: float = Field(gt=0)
    cell_nominal_voltage_v: float | None = Field(None, gt=0, description="datasheet nominal; None: OCV at SOC 0.5")
    cell_charge_current_limit_a: float = Field(gt=0)
    cell_discharge_current_limit_a: float = Field(gt=0)
    pack_power_limit_w: float = Field(gt=0)
    regen_soc_taper_start: float = Field(ge=0, le=1, description="regen tapers linearly to zero at SOC 1 [-]")
    initial_soc: float = Field(ge=0, le=1)
    equivalent_circuit: EquivalentCircuit
    thermal: AccumulatorThermal | None = None


class Control(_Strict):
    """What the car's computer does: EBS, ABS, blending settings."""

    ebs_reaction_delay_s: float = Field(ge=0, description="shutdown circuit open -> EBS valve [s]")
    abs_slip_target: float = Field(0.12, gt=0, lt=1, description="slip the ABS holds each axle at [-]")
    abs_bandwidth_hz: float = Field(3.8, gt=0, description="crossover of the ABS slip loop [Hz]")
    abs_slip_release: float = Field(gt=0, lt=1, description="slip above which the ABS dumps at its full rate [-]")
    abs_slip_reapply: float = Field(gt=0, lt=1, description="slip below which the ABS hands an axle back when the driver asks less than its limit [-]")
    abs_min_speed_kmh: float = Field(ge=0, description="ABS is off below this speed [km/h]")
    abs_release_rate_bar_per_s: float = Field(gt=0)
    abs_reapply_rate_bar_per_s: float = Field(gt=0)
    reference_speed_max_decel_mps2: float = Field(gt=0, description="slope limit of the controller's speed reference [m/s^2]")
    regen_fade_start_kmh: float = Field(ge=0, description="regen fades out linearly from here down to the cut-off [km/h]")
    parallel_regen_fraction: float = Field(ge=0, le=1, description="parallel: regen torque as a share of the demand [-]")
    one_pedal_decel_mps2: float = Field(ge=0, description="Category A regen deceleration on lift-off [m/s^2]")
    pedal_regen_travel: float = Field(ge=0, le=0.9, description="pedal travel share that may command regen only (FSAE T.3.3) [-]")
    series_split: Literal["target", "ideal"] = "target"


class SensorSpec(_Strict):
    rate_hz: float = Field(gt=0)
    noise_std: float = Field(ge=0, description="in the unit of the logged field")
    bias: float = Field(0.0, description="offset, in the unit of the logged field")
    bias_drift_per_s: float = Field(0.0, description="linear drift of the offset from t = 0 [unit/s]")
    quantum: float = Field(ge=0, description="resolution, 0 = none")
    latency_s: float = Field(ge=0)


class Sensors(_Strict):
    wheel_speed: SensorSpec
    imu_accel: SensorSpec
    imu_gyro: SensorSpec
    brake_pressure: SensorSpec
    motor_torque: SensorSpec
    motor_speed: SensorSpec
    accumulator_voltage: SensorSpec
    accumulator_current: SensorSpec
    gnss_speed: SensorSpec
    demand: SensorSpec
    truth_rate_hz: float = Field(gt=0)


class Vehicle(_Strict):
    name: str
    description: str = ""
    chassis: Chassis
    wheels: Wheels
    tyre: Tyre
    aero: Aero
    brakes: Brakes
    motor: Motor
    accumulator: Accumulator
    control: Control
    sensors: Sensors
