# Energy recovered and stability of the blending strategies.
name: regen_strategies
description: >
  Friction only, parallel, series (regeneration first) and one-pedal on the same planner
  demands (a gentle 3 m/s^2 and a firm 8 m/s^2 stop), from 40 and 80 km/h, with the
  accumulator at 30 % and 97 % SOC (above 95 % the BMS tapers the charge current). The
  regenerated energy and its share of the braking energy compare the strategies; the rear
  wheels, which carry the motors, must never lock (a locked rear axle is unstable).
  4 strategies x 2 demands x 2 speeds x 2 SOC = 32 runs.
vehicle: fenice
seed: 4
defaults:
  manoeuvre: demand
criteria:
  rear_locked: {equals: false, source: "stability: a locked rear axle is unstable"}
report:
  view: comparison
  question: >
    How much energy does each blending strategy recover (kJ, Wh) and what share of the
    braking energy is that, at the deceleration it actually reaches?
  x: strategy
  y: [energy_regen_kj, regen_share]
  group: [initial_speed_kmh]
cases:
  - name: friction
    strategy: friction
    sweep:
      mode: product
      parameters: &grid
        demand_profile:
          - [{t_s: 0, value: 0}, {t_s: 0.3, value: 3}]
          - [{t_s: 0, value: 0}, {t_s: 0.3, value: 8}]
        initial_speed_kmh: [40, 80]
        initial_soc: [0.3, 0.97]
    criteria:
      regen_share: {max: 0}
  - name: parallel
    strategy: parallel
    sweep: {mode: product, parameters: *grid}
    criteria:
      regen_share: {min: 0.1}
  - name: series
    strategy: series
    sweep: {mode: product, parameters: *grid}
    criteria:
      regen_share: {min: 0.1}
  - name: one_pedal
    strategy: one-pedal
    sweep: {mode: product, parameters: *grid}
    criteria:
      regen_share: {min: 0.1}
