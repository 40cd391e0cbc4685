"""Benchmark: ABS stopping distances against locked wheels and the ideal stop at peak friction.

Run: python benchmarks/bench_abs.py [--speeds 40 60 80 100]

For each surface (dry, wet) and initial speed, an 80 km/h-style EBS stop of FENICE three ways:
locked wheels (no ABS), with ABS, and the ideal stop at peak friction
(:mod:`brakelab.simulation.ideal`: the same reaction delay, hydraulic lag and caliper capacity,
then every wheel at its peak mu at its load). Targets (issue 11): dry ABS <= 0.95 x locked, wet
ABS <= 0.92 x locked, both within 8 % of the ideal. Also printed: the median slip of each axle
while the car is faster than the ABS hand-over speed, the share of that time between 0.08 and
0.30 slip, the slip at the curve's peak, and the ABS cycles (physics.abs_cycle).
Exit status 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics.tyre import burckhardt_peak, resolve_surface
from brakelab.simulation.engine import simulate
from brakelab.simulation.ideal import ideal_stop
from brakelab.simulation.scenario import Scenario
from brakelab.units import kmh_to_mps

TARGET_VS_LOCKED = {"dry": 0.95, "wet": 0.92}
TARGET_VS_IDEAL = 1.08


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speeds", type=float, nargs="+", default=[40.0, 60.0, 80.0, 100.0])
    args = ap.parse_args()
    vehicle = load_vehicle("fenice")
    handover = kmh_to_mps(vehicle.control.abs_min_speed_kmh)
    ok = True
    print(f"{'surface':7} {'km/h':>5} {'locked m':>9} {'ABS m':>8} {'ideal m':>8} {'ABS/locked':>10} {'ABS/ideal':>9} "
          f"{'slip F':>7} {'slip R':>7} {'in band':>7} {'peak slip':>9} {'cycles F/R':>10}  verdict")
    for surface in ("dry", "wet"):
        sf = resolve_surface(surface)
        peak_slip = burckhardt_peak(sf.c1, sf.c2, sf.c3)[0]
        for speed in args.speeds:
            base = dict(manoeuvre="ebs", initial_speed_kmh=speed, surface=surface)
            locked = simulate(vehicle, Scenario(**base)).metrics["stopping_distance_m"]
            run = simulate(vehicle, Scenario(**base, abs=True))
            dist = run.metrics["stopping_distance_m"]
            ideal = ideal_stop(vehicle, Scenario(**base, abs=True)).distance_m
            moving = (run["v_mps"] > handover) & (run["phase"] == 1) & (run["line_pressure_pa"][:, 0] > 1e5)
            slip = run["slip"][moving]
            band = float(np.mean((slip > 0.08) & (slip < 0.30)))
            r_locked, r_ideal = dist / locked, dist / ideal
            good = r_locked <= TARGET_VS_LOCKED[surface] and r_ideal <= TARGET_VS_IDEAL
            ok &= good
            print(f"{surface:7} {speed:5.0f} {locked:9.2f} {dist:8.2f} {ideal:8.2f} {r_locked:10.3f} {r_ideal:9.3f} "
                  f"{np.median(slip[:, :2]):7.3f} {np.median(slip[:, 2:]):7.3f} {band:7.2f} {peak_slip:9.3f} "
                  f"{run.metrics['abs_cycles_front']:>5}/{run.metrics['abs_cycles_rear']:<4}  "
                  f"{'ok' if good else 'MISSED'}")
    print(f"targets: ABS/locked <= {TARGET_VS_LOCKED['dry']} dry, <= {TARGET_VS_LOCKED['wet']} wet; "
          f"ABS/ideal <= {TARGET_VS_IDEAL}: {'all met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
