# Example mapping for a typical ROS 2 driverless stack (rosbag2 in MCAP, CDR messages).
# Copy it and change topics, fields and units to those of your car:
#   brakelab inspect my_bag/ --mapping my_mapping.yaml
# Axes follow REP 103 (x forward, y left, z up): braking reads a negative linear_acceleration.x,
# a nose-down pitch a positive angular_velocity.y, and at rest linear_acceleration.z is about +9.81.
description: >-
  Typical ROS 2 driverless stack: sensor_msgs/msg/Imu on /imu/data, wheel speeds in rpm and brake
  pressures in bar on std_msgs/msg/Float32 topics, inverter and BMS values on std_msgs/msg/Float32,
  GNSS ground speed in km/h, EBS state on std_msgs/msg/Bool.
quantities:
  # IMU (sensor_msgs/msg/Imu), stamped at the time of measurement
  accel_x_mps2: {topic: /imu/data, field: linear_acceleration.x, unit: m/s^2, time: header}
  accel_z_mps2: {topic: /imu/data, field: linear_acceleration.z, unit: m/s^2, time: header}
  pitch_rate_radps: {topic: /imu/data, field: angular_velocity.y, unit: rad/s, time: header}
  # wheel speed sensors (std_msgs/msg/Float32, wheel spin speed in rpm)
  wheel_speed_fl_radps: {topic: /vehicle/wheel_speed/fl, field: data, unit: rpm}
  wheel_speed_fr_radps: {topic: /vehicle/wheel_speed/fr, field: data, unit: rpm}
  wheel_speed_rl_radps: {topic: /vehicle/wheel_speed/rl, field: data, unit: rpm}
  wheel_speed_rr_radps: {topic: /vehicle/wheel_speed/rr, field: data, unit: rpm}
  # brake line pressure transducers (std_msgs/msg/Float32)
  brake_pressure_front_pa: {topic: /vehicle/brake_pressure/front, field: data, unit: bar}
  brake_pressure_rear_pa: {topic: /vehicle/brake_pressure/rear, field: data, unit: bar}
  # inverters of the two rear motors (std_msgs/msg/Float32; torque negative when regenerating)
  motor_torque_rl_nm: {topic: /vehicle/motor/rl/torque, field: data, unit: N m}
  motor_torque_rr_nm: {topic: /vehicle/motor/rr/torque, field: data, unit: N m}
  motor_speed_rl_radps: {topic: /vehicle/motor/rl/speed, field: data, unit: rpm}
  motor_speed_rr_radps: {topic: /vehicle/motor/rr/speed, field: data, unit: rpm}
  # accumulator, from the BMS (std_msgs/msg/Float32; current positive when discharging)
  battery_voltage_v: {topic: /vehicle/accumulator/voltage, field: data, unit: V}
  battery_current_a: {topic: /vehicle/accumulator/current, field: data, unit: A}
  soc: {topic: /vehicle/accumulator/soc, field: data, unit: "%"}
  # GNSS ground speed (std_msgs/msg/Float32)
  gnss_speed_mps: {topic: /gnss/speed, field: data, unit: km/h}
  # control computer: requested deceleration (positive) and EBS state (std_msgs/msg/Bool)
  demand_decel_mps2: {topic: /control/decel_request, field: data, unit: m/s^2}
  ebs_triggered: {topic: /vehicle/ebs/triggered, field: data, unit: "1"}
