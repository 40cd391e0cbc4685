"""Time sensor sampling and MCAP log writing for one simulated FENICE stop.

Prints, per stage, the best and median time of ``--repeat`` runs [ms], the message count,
messages/s of the whole write and the projection for a 100-run campaign. Target: log
writing well under ~50 ms for a 4 s run (~10k messages).

    python benchmarks/bench_log_write.py [--repeat 20] [--speed-kmh 80] [--gnss]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from brakelab.io.log_schema import ALL_TOPICS
from brakelab.io.mcap_log import encode_topic, write_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario
from brakelab.simulation.sensors import sample_sensors, sample_truth


def timed(fn, repeat: int) -> tuple[float, float, object]:
    """(best, median) wall time of ``fn()`` over ``repeat`` calls [ms], and its last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return min(times), statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--speed-kmh", type=float, default=80.0)
    ap.add_argument("--gnss", action="store_true")
    args = ap.parse_args()

    result = simulate(load_vehicle("fenice"), Scenario(initial_speed_kmh=args.speed_kmh, gnss=args.gnss), seed=0)
    duration = float(result.t_s[-1])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        rows = {
            "sample_sensors": timed(lambda: sample_sensors(result, 0), args.repeat),
            "sample_truth": timed(lambda: sample_truth(result), args.repeat),
        }
        samples = rows["sample_sensors"][2] | rows["sample_truth"][2]
        topics = [t for t in ALL_TOPICS if t.name in samples]
        rows["encode (JSON)"] = timed(lambda: [encode_topic(t, samples[t.name]) for t in topics], args.repeat)
        rows["write_log (all)"] = timed(lambda: write_log(result, path), args.repeat)
        size = path.stat().st_size
    messages = sum(len(d["t_s"]) for d in samples.values())
    print(f"FENICE stop from {args.speed_kmh:g} km/h: {duration:.3f} s simulated, {len(topics)} topics, "
          f"{messages} messages, {size / 1024:.0f} KiB")
    print(f"{'stage':<18}{'best ms':>10}{'median ms':>11}")
    for name, (best, median, _out) in rows.items():
        print(f"{name:<18}{best:>10.1f}{median:>11.1f}")
    best, median, _ = rows["write_log (all)"]
    print(f"write_log: {messages / best * 1e3:,.0f} messages/s (best), {median / duration:.1f} ms per simulated s, "
          f"100-run campaign {median * 100 / 1e3:.1f} s (median)")


if __name__ == "__main__":
    main()
