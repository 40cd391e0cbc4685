# Where the braking efficiency peaks against the front brake balance.
name: brake_balance_sweep
description: >
  The planner's deceleration request ramps from 0 to 20 m/s^2 in 1.5 s, more than the
  tyres can give, without ABS: the deceleration rises until the first axle locks. The peak
  deceleration over mu g is the braking efficiency (eq. 2.17) reached with that balance, and
  the axle that locks first says on which side of the ideal balance it is (eq. 2.16: front
  share (a2 + mu h)/L, 0.70 at mu 1.8 and 0.58 at mu 1.09 for FENICE). Expect the peak a
  little rearward of eq. 2.16 in torque share: each rear wheel also spins down its motor
  rotor (0.27 kg m^2 seen at the wheel), which takes part of the rear torque. The proportioning
  valve is disabled so that balance_front is the front share of friction torque at every
  pressure, the quantity eq. 2.16 speaks of. 7 balances x 2 surfaces x 3 speeds = 42 runs.
vehicle: fenice
vehicle_overrides:
  brakes.prop_valve_enabled: false
seed: 3
defaults:
  manoeuvre: demand
  strategy: friction
  demand_profile: [{t_s: 0, value: 0}, {t_s: 1.5, value: 20}]
report:
  view: sweep
  question: >
    Which front brake balance gives the highest braking efficiency (peak deceleration over
    mu g) on each surface, and which axle locks first on either side of it, against the
    design tool's ideal balance (eq. 2.16) and first-axle prediction (eq. 2.17)?
  x: brakes.balance_front
  y: [efficiency_peak, first_axle_locked]
  group: [surface]
cases:
  - name: balance
    sweep:
      mode: product
      parameters:
        brakes.balance_front: [0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.85]
        surface: [dry, wet]
        initial_speed_kmh: [50, 80, 110]
