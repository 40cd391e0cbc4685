# Repeated stops: disc temperature and the loss of deceleration when the pads fade.
name: brake_fade
description: >
  Repeated stops with friction brakes only: brake at a constant demand down to a release
  speed, drive back up, cruise for the cool-down, again. The issue's duty (70 -> 45 km/h at
  0.5 g, 5 s cool-downs, 30 stops), the same without cool-downs (40 stops), and a hard duty
  (100 -> 40 km/h at 1 g, no cool-down, 30 stops). Each stop is one braking event; its mean
  deceleration must stay at 80 % or more of the first, cold stop (team target, an
  assumption): 0.8 x 4.65 = 3.72 m/s^2 for the 0.5 g demand, 0.8 x 9.23 = 7.38 m/s^2 for
  the 1 g demand (cold values of the simulated first stop, below the demand because of the
  0.2 s ramp). Watch the disc temperatures (/truth/wheels) against the pad's fade onset
  (brakes.fade_onset_temperature_c, 450 degC): with 5 s cool-downs FENICE's small discs
  level off below it and the stops keep their deceleration (pass); without cool-downs they
  pass it after about a dozen stops (0.5 g) or three (1 g), the pads fade and the later
  stops lose 20-30 % of their deceleration (fail).
vehicle: fenice
seed: 5
defaults:
  manoeuvre: demand
  strategy: friction
  max_duration_s: 1200
report:
  view: fade
  question: >
    Does each stop keep 80 % of the cold stop's deceleration, when do the pads start to fade,
    and how hot do the discs get?
  y: [mean_decel_mps2]
  limit_c: 800  # assumption: a steel FS disc is not meant for more than about 800 degC
cases:
  - name: half_g_cool_5s
    initial_speed_kmh: 70
    release_speed_kmh: 45
    demand_profile: [{t_s: 0, value: 0}, {t_s: 0.2, value: 4.9}]
    stops: 30
    cool_down_s: 5
    criteria:
      mean_decel_mps2: {min: 3.72, source: "team target (assumption): at most 20 % loss when hot"}
  - name: half_g_no_cool
    initial_speed_kmh: 70
    release_speed_kmh: 45
    demand_profile: [{t_s: 0, value: 0}, {t_s: 0.2, value: 4.9}]
    stops: 40
    cool_down_s: 0
    drive_accel_mps2: 6
    criteria:
      mean_decel_mps2: {min: 3.72, source: "team target (assumption): at most 20 % loss when hot"}
  - name: one_g_no_cool
    initial_speed_kmh: 100
    release_speed_kmh: 40
    demand_profile: [{t_s: 0, value: 0}, {t_s: 0.2, value: 9.81}]
    stops: 30
    cool_down_s: 0
    drive_accel_mps2: 8
    criteria:
      mean_decel_mps2: {min: 7.38, source: "team target (assumption): at most 20 % loss when hot"}
