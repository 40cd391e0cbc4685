"""Start-up cost of the CLI, measured side by side with a bare ``python -c "import numpy"``.

Targets (issue 12): ``brakelab --help`` at most 3x a bare numpy import; ``brakelab analyse`` of
a 3 s log at most 0.6 s wall. Each command runs ``--repeat`` times in fresh processes,
interleaved, after one warm-up (numba's cache and the OS file cache filled); the best and the
median are printed, and the ratios of the medians.

    python benchmarks/bench_startup.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    brakelab = [sys.executable, "-m", "brakelab.cli.main"]
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "stop.mcap"
        subprocess.run([*brakelab, "simulate", "--speed-kmh", "40", "--manoeuvre", "ebs", "--seed", "1",
                        "--out", str(log)], check=True, stdout=subprocess.DEVNULL)
        commands = {
            "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
            "brakelab --help": [*brakelab, "--help"],
            "brakelab analyse (3 s log)": [*brakelab, "analyse", str(log)],
        }
        for cmd in commands.values():  # warm-up
            subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times: dict[str, list[float]] = {k: [] for k in commands}
        for _ in range(args.repeat):
            for name, cmd in commands.items():
                times[name].append(timed(cmd))
    print(f"{'command':32s} {'best [s]':>9s} {'median [s]':>11s}")
    for name, ts in times.items():
        print(f"{name:32s} {min(ts):9.3f} {statistics.median(ts):11.3f}")
    base = statistics.median(times["python -c 'import numpy'"])
    help_ratio = statistics.median(times["brakelab --help"]) / base
    analyse_s = statistics.median(times["brakelab analyse (3 s log)"])
    print(f"\n--help / import numpy: {help_ratio:.2f}x (target <= 3)")
    print(f"analyse of a 3 s log: {analyse_s:.3f} s wall (target <= 0.6 s), {analyse_s / base:.2f}x import numpy")


if __name__ == "__main__":
    main()
