"""Benchmark: speed of the physics (no log) for an 80 km/h emergency stop, and of log writing.

Run: python benchmarks/bench_simulate.py [--repeats N]

Prints, measured side by side in one run:
- a single run through the public ``simulate()`` (Python set-up, compiled loop, truth metrics);
- a batch of variants (speed, surface, balance, grade) simulated back to back in one process, the
  way a sweep runs on one core: aggregate simulated seconds per wall second;
- log writing (sensor models + MCAP) for the same run, separately.
Real-time factor = simulated time / wall time, on one core.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from brakelab.api import write_run_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import DEFAULT_DT_S, simulate
from brakelab.simulation.scenario import Scenario


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--batch", type=int, default=120)
    args = ap.parse_args()

    vehicle = load_vehicle("fenice")
    scen = Scenario(manoeuvre="ebs", initial_speed_kmh=80, trigger_time_s=0.5, hold_time_s=0.5)
    simulate(vehicle, scen)  # compile / load the numba cache outside the timing

    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        r = simulate(vehicle, scen)
        times.append(time.perf_counter() - t0)
    sim_s = float(r.t_s[-1])
    single = statistics.median(times)
    print(f"physics step {DEFAULT_DT_S * 1e3:.1f} ms, four wheels; run = {sim_s:.2f} s simulated "
          f"(0.5 s cruise, stop in {r.metrics['time_to_stop_s']:.2f} s, 0.5 s held)")
    print(f"single run: median {single * 1e3:.2f} ms (best {min(times) * 1e3:.2f} ms) "
          f"= {sim_s / single:.0f}x real time (target >= 50x)")

    variants = []
    for i in range(args.batch):
        variants.append(Scenario(manoeuvre="ebs", initial_speed_kmh=60 + (i % 5) * 10,
                                 surface=("dry", "wet", "asphalt_dry")[i % 3], grade_pct=(i % 4) - 1.5,
                                 abs=bool(i % 2), trigger_time_s=0.5, hold_time_s=0.5))
    overrides = [{"brakes.balance_front": 0.60 + 0.05 * (i % 6)} for i in range(args.batch)]
    vehicles = [load_vehicle("fenice", o) for o in overrides]
    t0 = time.perf_counter()
    total = 0.0
    for v, s in zip(vehicles, variants):
        total += float(simulate(v, s).t_s[-1])
    wall = time.perf_counter() - t0
    print(f"batch of {args.batch} variants on one core: {wall:.2f} s wall for {total:.0f} s simulated "
          f"= {total / wall:.0f}x real time per core (target >= 500x)")

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.mcap"
        wt = []
        for _ in range(max(3, args.repeats // 3)):
            t0 = time.perf_counter()
            write_run_log(r, path, seed=1)
            wt.append(time.perf_counter() - t0)
        size = os.path.getsize(path)
    print(f"log writing (sensors + MCAP) of the same run: median {statistics.median(wt) * 1e3:.1f} ms, "
          f"{size / 1024:.0f} KiB")


if __name__ == "__main__":
    main()
