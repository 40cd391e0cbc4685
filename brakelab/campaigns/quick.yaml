# A handful of short runs: the README's main command and CI (a few seconds).
name: quick
description: >
  Four short stops of FENICE: the FS EBS test at 40 km/h on a dry and a wet track, a 60 km/h
  stop on a 6 m/s^2 planner demand with series regeneration, and a 60 km/h stop on a wet
  track with ABS on a 15 m/s^2 demand (more than the tyres can give, so ABS must act).
vehicle: fenice
seed: 1
report:
  view: rule_check
  question: Do the four short stops meet their criteria, and by what margin?
cases:
  - name: ebs_dry
    manoeuvre: ebs
    initial_speed_kmh: 40
    surface: dry
    criteria:
      reaction_time_s: {max: 0.2, source: "FSAE DT.3.2.5"}
      mean_decel_mps2: {min: 10, source: "FSAE DT.3.2.5 (dry track)"}
      stopping_distance_m: {max: 10, source: "FS EBS inspection: safe state within 10 m"}
  - name: ebs_wet
    manoeuvre: ebs
    initial_speed_kmh: 40
    surface: wet
    criteria:
      reaction_time_s: {max: 0.2, source: "FSAE DT.3.2.5"}
      stopping_distance_m: {max: 10, source: "FS EBS inspection: safe state within 10 m"}
  - name: series_regen
    manoeuvre: demand
    strategy: series
    initial_speed_kmh: 60
    demand_profile: [{t_s: 0, value: 0}, {t_s: 0.3, value: 6}]
    criteria:
      regen_share: {min: 0.1}
      rear_locked: false
  - name: abs_wet
    manoeuvre: demand
    abs: true
    initial_speed_kmh: 60
    surface: wet
    demand_profile: [{t_s: 0, value: 0}, {t_s: 0.2, value: 15}]
    criteria:
      abs_cycles_front: {min: 3, source: "ABS modulates the front axle"}
      lockup_duration_s_fl: {max: 0.3, source: "locked only below the ABS hand-over at 10 km/h"}
      rear_locked: false
