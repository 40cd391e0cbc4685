# The Formula Student EBS inspection test and the DT.3.2.5 requirements on the EBS.
name: fs_ebs_test
description: >
  Driverless EBS test at inspection: the car drives at 40 km/h, the remote emergency stop
  opens the shutdown circuit, the EBS applies full pneumatic pressure after its reaction
  delay and the car must reach the safe state within 10 m. FSAE DT.3.2.5: reaction time
  <= 200 ms, mean deceleration > 10 m/s^2 on a dry track, at least half of that with a
  single failure (one hydraulic circuit lost). The dry case is repeated with independent
  sensor noise (the physics is the same; the measured metrics spread).
vehicle: fenice
seed: 1
defaults:
  manoeuvre: ebs
  initial_speed_kmh: 40
criteria:
  reaction_time_s: {max: 0.2, source: "FSAE DT.3.2.5"}
report:
  view: rule_check
  question: >
    Does the EBS meet every clause of FSAE DT.3.2.5 and the 10 m inspection limit, and with
    what margin?
cases:
  - name: dry
    surface: dry
    repeats: 3
    criteria:
      mean_decel_mps2: {min: 10, source: "FSAE DT.3.2.5 (dry track)"}
      stopping_distance_m: {max: 10, source: "FS EBS inspection: safe state within 10 m"}
  - name: wet
    surface: wet
    criteria:
      # the officials scale the distance by the friction on a wet track; 10 m is the dry limit
      stopping_distance_m: {max: 10, source: "FS EBS inspection: safe state within 10 m"}
  - name: single_failure
    surface: dry
    sweep:
      mode: zip
      parameters:
        circuit_failure: [front, rear]
    criteria:
      mean_decel_mps2: {min: 5, source: "FSAE DT.3.2.5: single failure, at least half of 10 m/s^2"}
