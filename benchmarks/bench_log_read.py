"""Reading a 10-minute brakelab log: ``read_log`` next to a bare mcap iteration, same file.

The log is simulated (repeated FENICE stops, GNSS on, sensors at the vehicle's rates: 200 Hz
wheels, IMU and pressures, 100 Hz motors and demand, 50 Hz BMS, truth at 200 Hz) and written
by brakelab's writer. Prints the wall time of ``for _ in make_reader(f).iter_messages(): pass``
and of ``read_log`` (best of ``--repeat``), their ratio, and messages/s. Target (issue 4): the
whole analysis at most 1.5x the bare iteration, so reading must be well under that.

    python benchmarks/bench_log_read.py [--minutes 10] [--repeat 1] [--log PATH]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from brakelab.api import write_run_log
from brakelab.io.log_reader import read_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario


def make_log(path: Path, minutes: float) -> Path:
    """Repeated stops 60 -> 20 km/h for ``minutes``, recorded as a brakelab log."""
    scenario = Scenario(
        initial_speed_kmh=60.0, release_speed_kmh=20.0, stops=500, cool_down_s=10.0, gnss=True,
        max_duration_s=60.0 * minutes,
    )
    return write_run_log(simulate(load_vehicle("fenice"), scenario, seed=1), path, seed=1)


def bare_iteration(path: Path) -> int:
    n = 0
    with open(path, "rb") as f:
        for _ in make_reader(f).iter_messages():
            n += 1
    return n


def best_time(fn, repeat: int):
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="length of the generated log [min]")
    parser.add_argument("--repeat", type=int, default=1, help="runs of each reader (the best is kept)")
    parser.add_argument("--log", type=Path, help="an existing log to read instead of generating one")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        if args.log:
            path = args.log
        else:
            start = time.perf_counter()
            path = make_log(Path(tmp) / "bench.mcap", args.minutes)
            print(f"generated {path.name}: {time.perf_counter() - start:.1f} s to simulate and write")
        size_mb = path.stat().st_size / 1e6
        t_bare, n_messages = best_time(lambda: bare_iteration(path), args.repeat)
        t_read, data = best_time(lambda: read_log(path), args.repeat)
        duration = max(t["last_s"] for t in data.topics) - min(t["first_s"] for t in data.topics)
        samples = sum(len(s) for s in data.signals.values()) + sum(len(s) for s in data.truth.values())
        print(f"log: {duration:.0f} s recorded, {n_messages} messages, {size_mb:.1f} MB, "
              f"{len(data.signals)} quantities")
        print(f"bare mcap iter_messages : {t_bare:8.2f} s  ({n_messages / t_bare / 1e3:7.1f} k messages/s)")
        print(f"brakelab read_log       : {t_read:8.2f} s  ({n_messages / t_read / 1e3:7.1f} k messages/s, "
              f"{samples / 1e6:.1f} M samples kept)")
        print(f"ratio read_log / bare   : {t_read / t_bare:8.2f}   (analysis target: <= 1.5)")
        if data.warnings:
            print("warnings:", *data.warnings, sep="\n  ")


if __name__ == "__main__":
    main()
