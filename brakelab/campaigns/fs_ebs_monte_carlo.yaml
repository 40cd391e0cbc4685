# The FS EBS test under spread pad friction and entry speed: how likely is a failure?
name: fs_ebs_monte_carlo
description: >
  The driverless EBS inspection test (see fs_ebs_test) repeated 500 times on a dry and 500
  times on a wet track, each run with its own pad friction and entry speed: the pad-disc
  friction of FENICE (0.42 nominal) spreads with a standard deviation of 0.04 (pad batch,
  bedding-in, temperature; an assumption), and the car enters the test between 36 and
  46 km/h (the driverless stack's speed control, an assumption). The report gives the
  probability that each criterion fails with its Wilson 95 % interval, the distribution of
  the stopping distance against the 10 m limit, and which spread drives the failures.
  2 x 500 = 1000 runs (about a minute per 100 runs on two cores).
vehicle: fenice
seed: 6
defaults:
  manoeuvre: ebs
  initial_speed_kmh: 40
criteria:
  reaction_time_s: {max: 0.2, source: "FSAE DT.3.2.5"}
  stopping_distance_m: {max: 10, source: "FS EBS inspection: safe state within 10 m"}
report:
  view: monte_carlo
  question: >
    How likely is the EBS test to fail on a dry and on a wet track when the pad friction and
    the entry speed spread, and which of the two drives the stopping distance?
  y: [stopping_distance_m, mean_decel_mps2]
cases:
  - name: dry
    surface: dry
    repeats: 500
    spread:
      brakes.pad_friction: {normal_std: 0.04}
      initial_speed_kmh: {uniform: [36, 46]}
    criteria:
      mean_decel_mps2: {min: 10, source: "FSAE DT.3.2.5 (dry track)"}
  - name: wet
    surface: wet
    repeats: 500
    spread:
      brakes.pad_friction: {normal_std: 0.04}
      initial_speed_kmh: {uniform: [36, 46]}
