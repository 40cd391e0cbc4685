# FENICE, the Formula SAE electric car of E-Agle Trento Racing Team (University of Trento).
# Every value: {value, source}. "assumption" marks a value that no public source gives.
# Source "vdm" = MATLAB/vehicle_data.m on branch developer of lorecol/Regenerative-Braking-Development
# (summarised in shared/reference/fenice.md); "seed" = the braking notes (shared/seed).
#
# Brake torque limits are read PER WHEEL (one caliper each): 750 N m front, 260 N m rear.
# This is the reading that lets the default car lock all four wheels in the IN.14.3 brake
# test on a dry track (read per axle, the rears' 260 N m could not lock a mu 1.8 tyre), and it
# matches the caliper gain: 2 x 0.42 x (2 x pi x 0.013^2 m^2) x 0.0756 m = 6.74 N m/bar per caliper.
name: fenice
description: "FENICE (E-Agle Trento Racing Team), FSAE EV, with 75 kg driver"
chassis:
  mass_kg: {value: 277.0, source: "vdm m (includes 75 kg driver)"}
  wheelbase_m: {value: 1.53, source: "vdm L"}
  cg_to_front_axle_m: {value: 0.857, source: "vdm Lf (static front share Lr/L = 0.44)"}
  cg_height_m: {value: 0.221, source: "vdm hG0"}
  track_front_m: {value: 1.27, source: "vdm"}
  track_rear_m: {value: 1.21, source: "vdm"}
  pitch_inertia_kgm2: {value: 89.74, source: "vdm i_yy"}
  pitch_gradient_deg_per_g: {value: 0.8, source: "assumption: stiff FS suspension, under 1 deg/g"}
  pitch_natural_frequency_hz: {value: 2.5, source: "assumption: typical FS pitch mode"}
  pitch_damping_ratio: {value: 0.7, source: "assumption"}
  anti_dive: {value: 0.31, source: "vdm"}
  anti_lift: {value: 0.12, source: "vdm"}
wheels:
  rolling_radius_front_m: {value: 0.203, source: "vdm"}
  rolling_radius_rear_m: {value: 0.203, source: "vdm"}
  spin_inertia_front_kgm2: {value: 0.079, source: "vdm iwa (front)"}
  spin_inertia_rear_kgm2: {value: 0.094, source: "vdm iwa (rear); the motor rotor is added from motor.rotor_inertia_kgm2 x ratio^2"}
  rolling_resistance_coefficient: {value: 0.01, source: "seed: rolling resistance about 0.01 g"}
tyre:
  name: {value: "Hoosier 18x6.0-10 slick", source: "vdm"}
  relaxation_length_m: {value: 0.3, source: "vdm (longitudinal and lateral)"}
  low_speed_threshold_mps: {value: 1.0, source: "vdm Vlow"}
  load_sensitivity: {value: 0.1, source: "assumption: 10 % mu loss per 100 % extra load, typical slick"}
  nominal_load_n: {value: 680.0, source: "static corner load m g / 4"}
  low_speed_damping_ratio: {value: 1.0, source: "assumption: numerical damping of the tyre at standstill"}
aero:
  frontal_area_m2: {value: 1.034, source: "vdm"}
  drag_coefficient: {value: 0.36, source: "vdm (no aero kit)"}
  drag_coefficient_aero_kit: {value: 1.1517, source: "vdm comments"}
  downforce_coefficient_aero_kit: {value: 1.6761, source: "vdm comments"}
  downforce_front_share: {value: 0.4, source: "assumption"}
  air_density_kgpm3: {value: 1.2, source: "vdm says 1.034 (a slip, same number as the area); ISA sea level"}
  aero_kit: {value: false, source: "driverless configuration without wings"}
brakes:
  balance_front: {value: 0.74, source: "vdm brakeRatio; seed table 1.1"}
  caliper_piston_diameter_m: {value: 0.026, source: "vdm"}
  caliper_pistons: {value: 4, source: "vdm (two opposed pairs)"}
  pad_effective_radius_m: {value: 0.0756, source: "vdm"}
  pad_friction: {value: 0.42, source: "vdm"}
  pad_friction_speed_coefficient_spm: {value: 0.002, source: "assumption: eq. 2.9 speed term, -2 % per 10 m/s rubbing speed"}
  max_line_pressure_bar: {value: 200.0, source: "assumption: full master-cylinder pressure of the EBS actuator or a hard pedal. The fronts saturate at their 750 N m limit (111 bar); the rear circuit gets 200 x 0.26/0.74 = 70 bar, 32 bar (215 N m) after the valve: enough to lock the rears on a dry track (IN.14.3) although each rear wheel must also stop its motor rotor (0.27 kg m^2 reflected)"}
  max_torque_front_nm: {value: 750.0, source: "vdm max_brake_torque_front, per wheel"}
  max_torque_rear_nm: {value: 260.0, source: "vdm max_brake_torque_rear = 260 (seed table shows 750, an OCR slip), per wheel"}
  actuation_time_constant_s: {value: 0.03, source: "vdm tau_br; seed table 1.1"}
  prop_valve_enabled: {value: true, source: "vdm"}
  prop_valve_cut_torque_nm: {value: 130.0, source: "vdm prop_valve_cut_torque, per rear wheel"}
  prop_valve_cut_factor: {value: 4.0, source: "vdm prop_valve_cut_factor"}
  regular_sign_scale_radps: {value: 1.0, source: "vdm regularSignScale"}
  disc_mass_front_kg: {value: 0.45, source: "assumption: FS steel disc"}
  disc_mass_rear_kg: {value: 0.35, source: "assumption: FS steel disc"}
  disc_specific_heat_jpkgk: {value: 460.0, source: "steel"}
  disc_heat_share: {value: 0.9, source: "assumption: 90 % of friction heat into the disc"}
  disc_cooling_w_per_k: {value: 0.5, source: "assumption: natural convection and radiation of a small disc"}
  disc_cooling_speed_w_per_k_per_mps: {value: 0.15, source: "assumption: h of about 50 W/(m^2 K) on 0.05 m^2 at 15 m/s"}
  fade_onset_temperature_c: {value: 450.0, source: "assumption: typical race pad"}
  fade_full_temperature_c: {value: 700.0, source: "assumption"}
  fade_friction_loss: {value: 0.35, source: "assumption"}
  ambient_temperature_c: {value: 25.0, source: "assumption"}
motor:
  count: {value: 2, source: "vdm: two Emrax 188, rear left and rear right"}
  reduction_ratio: {value: 4.5, source: "vdm"}
  gearbox_efficiency: {value: 0.989, source: "vdm"}
  max_torque_nm: {value: 55.0, source: "vdm maxTorque; seed table 1.2"}
  torque_cut_speed_rpm: {value: 5000.0, source: "vdm speedForTorqueCut"}
  max_speed_rpm: {value: 6500.0, source: "vdm maxRotSpeed"}
  max_power_w: {value: 52000.0, source: "vdm maxMotPower"}
  torque_constant_nm_per_a: {value: 0.39, source: "vdm k_torque"}
  max_current_a: {value: 150.0, source: "vdm I_max"}
  torque_time_constant_s: {value: 0.024, source: "vdm tau_mot"}
  rotor_inertia_kgm2: {value: 0.0134, source: "vdm; seen by a rear wheel as 0.0134 x 4.5^2 = 0.27 kg m^2"}
  efficiency: {value: 0.95, source: "assumption inside the datasheet's 92-98 %"}
  regen_min_speed_kmh: {value: 5.0, source: "FSAE EV.3.3.3"}
  driveline_drag_torque_nm: {value: 0.3, source: "assumption: bearings and gears"}
  driveline_viscous_nms: {value: 0.005, source: "assumption"}
accumulator:
  cells_series: {value: 108, source: "vdm: 108s4p Samsung INR21700-40T"}
  cells_parallel: {value: 4, source: "vdm"}
  cell_capacity_ah: {value: 4.0, source: "INR21700-40T nominal"}
  cell_max_voltage_v: {value: 4.2, source: "INR21700-40T"}
  cell_min_voltage_v: {value: 2.5, source: "INR21700-40T"}
  cell_nominal_voltage_v: {value: 3.6, source: "INR21700-40T datasheet"}
  cell_charge_current_limit_a: {value: 6.0, source: "INR21700-40T 1.5 C; 24 A for the pack"}
  cell_discharge_current_limit_a: {value: 35.0, source: "INR21700-40T continuous"}
  pack_power_limit_w: {value: 80000.0, source: "FSAE EV.3.3 power limit"}
  regen_soc_taper_start: {value: 0.95, source: "assumption: BMS tapers charge current above 95 % SOC"}
  initial_soc: {value: 0.8, source: "assumption"}
  equivalent_circuit:
    source: {value: "shared/data/fenice/ecm_batt_new_1s1p_1RC_20231026_1804.csv (cell, R0 corrected for the fixture)", source: "lorecol/Regenerative-Braking-Development"}
    soc: {value: [-0.08, -0.065, -0.05, -0.03, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0], source: "ecm_batt_new_1s1p_1RC SOC; below SOC 0: extension (see ocv_v)"}
    ocv_v: {value: [2.70, 3.00, 3.20, 3.30, 3.41774, 3.47195, 3.56009, 3.66905, 3.74826, 3.82252, 3.89017, 3.98495, 4.06505, 4.0845, 4.19842], source: "ecm_batt_new_1s1p_1RC V0; below SOC 0 (-0.03 ... -0.08 of 4.0 Ah) an assumed steep tail: 3.30 V where the FENICE pack rests nearly empty (3.30 V per cell at the end of a 30-minute endurance run, E-Agle telemetry), down to 2.70 V at rest near the 2.5 V loaded cut-off of the INR21700-40T datasheet; the shape of the low-SOC OCV of 21700 NMC cells, not a measurement of this cell"}
    r0_charge_ohm: {value: [0.0138572, 0.0138572, 0.0138572, 0.0138572, 0.0138572, 0.0137741, 0.0136691, 0.0136883, 0.0136211, 0.0137908, 0.0136741, 0.0137404, 0.0138616, 0.013672, 0.0139452], source: "ecm_batt_new_1s1p_1RC R0_charge; held at the SOC 0 value below it (assumption)"}
    r0_discharge_ohm: {value: [0.0135397, 0.0135397, 0.0135397, 0.0135397, 0.0135397, 0.0133285, 0.0131721, 0.0136183, 0.0136694, 0.01379, 0.0135103, 0.0133257, 0.0136441, 0.0138881, 0.0141519], source: "ecm_batt_new_1s1p_1RC R0_discharge; held at the SOC 0 value below it (assumption)"}
    r1_ohm: {value: [0.00766457, 0.00766457, 0.00766457, 0.00766457, 0.00766457, 0.00703445, 0.00634896, 0.00629796, 0.00668546, 0.00632193, 0.00622559, 0.00783262, 0.00730331, 0.00661089, 0.00711303], source: "ecm_batt_new_1s1p_1RC R1; held at the SOC 0 value below it (assumption)"}
    tau1_s: {value: [14.5507, 14.5507, 14.5507, 14.5507, 14.5507, 13.8746, 12.5313, 11.0634, 11.6422, 12.807, 11.4263, 12.3015, 12.0859, 9.78095, 8.78487], source: "ecm_batt_new_1s1p_1RC Tau1; held at the SOC 0 value below it (assumption)"}
  thermal:
    cell_mass_kg: {value: 0.0666, source: "INR21700-40T: 70 g max (datasheet), 66.6 g weighed in a public capacity test"}
    cell_specific_heat_jpkgk: {value: 1000.0, source: "assumption: typical of cylindrical NMC Li-ion cells (about 0.9-1.1 kJ/(kg K))"}
    cell_cooling_w_per_k: {value: 0.05, source: "assumption: air-cooled pack, about 10 W/(m^2 K) over the cell's 0.005 m^2 can"}
    ambient_temperature_c: {value: 25.0, source: "assumption: the pack starts at ambient"}
    r0_reference_temperature_c: {value: 25.0, source: "assumption: the ECM tables were fitted at room temperature"}
    r0_activation_temperature_k: {value: 2000.0, source: "assumption: Ea/R of the ohmic resistance, about 17 kJ/mol, within the 15-30 kJ/mol usual for NMC cells"}
control:
  ebs_reaction_delay_s: {value: 0.1, source: "assumption: shutdown circuit to EBS valve; DT.3.2.5 allows 0.2 s"}
  abs_slip_target: {value: 0.12, source: "assumption: below the peak slip of every bundled surface (0.13-0.17) and within 1.2 % of each peak mu, so an error of a few % in the speed reference stays on the flat top of the curve"}
  abs_bandwidth_hz: {value: 3.8, source: "assumption: natural frequency of the slip loop, 24 rad/s, damping 1/(2 x 0.03 s x 24 rad/s) = 0.7 with the 30 ms hydraulic lag"}
  abs_slip_release: {value: 0.25, source: "assumption: past the dry slick's peak slip (0.17) the modulator dumps at its full rate"}
  abs_slip_reapply: {value: 0.05, source: "assumption: ABS hands an axle back when its slip is below this and the driver asks less than the limit"}
  abs_min_speed_kmh: {value: 10.0, source: "assumption: ABS hands over to the plain brake below 10 km/h, where the tyre's relaxation makes wheel slip unreliable"}
  abs_release_rate_bar_per_s: {value: 3000.0, source: "assumption: pressure dump rate of the modulator"}
  abs_reapply_rate_bar_per_s: {value: 1000.0, source: "assumption"}
  reference_speed_max_decel_mps2: {value: 20.0, source: "assumption: above the 1.8 g the tyres allow"}
  regen_fade_start_kmh: {value: 12.0, source: "assumption: fade from 12 km/h to the 5 km/h cut-off"}
  parallel_regen_fraction: {value: 0.3, source: "assumption"}
  one_pedal_decel_mps2: {value: 2.0, source: "assumption: Category A lift-off regeneration"}
  pedal_regen_travel: {value: 0.3, source: "assumption; FSAE T.3.3 allows up to 0.9"}
  series_split: {value: target, source: "keep the installed balance"}
sensors:
  wheel_speed: {value: {rate_hz: 200, noise_std: 0.05, bias: 0.0, quantum: 0.01, latency_s: 0.004}, source: "assumption: hall sensor, rad/s"}
  imu_accel: {value: {rate_hz: 200, noise_std: 0.05, bias: 0.08, quantum: 0.002, latency_s: 0.002}, source: "assumption: MEMS IMU, m/s^2"}
  imu_gyro: {value: {rate_hz: 200, noise_std: 0.002, bias: 0.001, quantum: 0.0005, latency_s: 0.002}, source: "assumption: MEMS IMU, rad/s"}
  brake_pressure: {value: {rate_hz: 200, noise_std: 0.3, bias: 0.0, quantum: 0.1, latency_s: 0.003}, source: "assumption: 0-200 bar transducer, bar"}
  motor_torque: {value: {rate_hz: 100, noise_std: 0.3, bias: 0.0, quantum: 0.1, latency_s: 0.005}, source: "assumption: inverter CAN, N m"}
  motor_speed: {value: {rate_hz: 100, noise_std: 2.0, bias: 0.0, quantum: 1.0, latency_s: 0.005}, source: "assumption: inverter CAN, rpm"}
  accumulator_voltage: {value: {rate_hz: 50, noise_std: 0.2, bias: 0.0, quantum: 0.1, latency_s: 0.01}, source: "assumption: BMS, V"}
  accumulator_current: {value: {rate_hz: 50, noise_std: 0.2, bias: 0.0, quantum: 0.1, latency_s: 0.01}, source: "assumption: BMS, A"}
  gnss_speed: {value: {rate_hz: 10, noise_std: 0.05, bias: 0.0, quantum: 0.01, latency_s: 0.1}, source: "assumption: RTK-less GNSS Doppler speed, m/s"}
  demand: {value: {rate_hz: 100, noise_std: 0.0, bias: 0.0, quantum: 0.0, latency_s: 0.0}, source: "control computer"}
  truth_rate_hz: {value: 200, source: "ground truth sampling for validation"}
