# Technical inspection brake test (FSAE IN.14.3).
name: fs_brake_test
description: >
  FSAE IN.14.3 brake test of an EV: tractive system off, so mechanical brakes only; the
  driver stamps on the pedal at 40 km/h and all four wheels must lock (T.3.1.2). On dry and
  wet, with the 75 kg driver of the vehicle file and without (the driverless configuration).
vehicle: fenice
seed: 2
defaults:
  manoeuvre: pedal
  strategy: friction
  tractive_system_on: false
  initial_speed_kmh: 40
criteria:
  all_wheels_locked: {equals: true, source: "FSAE IN.14.3"}
report:
  view: rule_check
  question: Do all four wheels lock at the inspection brake test (FSAE IN.14.3), with and without the driver?
cases:
  - name: with_driver
    sweep:
      mode: product
      parameters:
        surface: [dry, wet]
  - name: driverless
    payload_kg: -75
    sweep:
      mode: product
      parameters:
        surface: [dry, wet]
