"""Start-up cost of the CLI, measured side by side with a bare ``python -c "import numpy"``.

Targets (issue 12): ``brakelab --help`` at most 3x a bare numpy import; ``brakelab analyse`` of
a 3 s log at most 0.6 s wall. Each command runs ``--repeat`` times in fresh processes,
interleaved, after one warm-up (numba's cache and the OS file cache filled); the best and the
median wall time and the median CPU time (user + sys, steadier than wall on a loaded machine)
are printed, and the ratios of the medians. Then the memory (issue 13): the resident set of a
fresh process before and after ``import brakelab.analysis.pipeline``, alone and after importing
the simulator (as a campaign worker does), and the peak RSS of ``brakelab analyse``.

Python writes no bytecode cache when ``PYTHONDONTWRITEBYTECODE`` is set: every brakelab module
is then compiled from source at each start (about 0.1-0.15 s); the script says which case it
measured.

    python benchmarks/bench_startup.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(cmd: list[str]) -> tuple[float, float, int]:
    """(wall [s], CPU user + sys [s], peak RSS [kB]) of one run of ``cmd`` (its own rusage)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, cmd)
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss


RSS_PROBE = """
import json, sys
def rss_mb():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:")) / 1024
import numpy
first = sys.argv[1]
if first:
    __import__(first)
before = rss_mb()
loaded = set(sys.modules)
import brakelab.analysis.pipeline
heavy = [m for m in ("scipy", "numba", "pandas", "matplotlib", "dask") if m in sys.modules and m not in loaded]
print(json.dumps({"before": before, "after": rss_mb(), "heavy": heavy}))
"""


def import_rss(first: str) -> dict:
    """RSS [MB] of a fresh process (numpy and ``first`` imported) before and after importing the pipeline."""
    out = subprocess.run([sys.executable, "-c", RSS_PROBE, first], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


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
        cpus: dict[str, list[float]] = {k: [] for k in commands}
        peak_kb = 0
        for _ in range(args.repeat):
            for name, cmd in commands.items():
                wall, cpu, peak = timed(cmd)
                times[name].append(wall)
                cpus[name].append(cpu)
                if name.startswith("brakelab analyse"):
                    peak_kb = max(peak_kb, peak)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} CPUs; "
          f"bytecode cache {'NOT written (PYTHONDONTWRITEBYTECODE)' if sys.dont_write_bytecode else 'written'}")
    print(f"{'command':32s} {'best [s]':>9s} {'median [s]':>11s} {'CPU median [s]':>15s}")
    for name, ts in times.items():
        print(f"{name:32s} {min(ts):9.3f} {statistics.median(ts):11.3f} {statistics.median(cpus[name]):15.3f}")
    base = statistics.median(times["python -c 'import numpy'"])
    base_cpu = statistics.median(cpus["python -c 'import numpy'"])
    help_ratio = statistics.median(times["brakelab --help"]) / base
    analyse_s = statistics.median(times["brakelab analyse (3 s log)"])
    analyse_cpu = statistics.median(cpus["brakelab analyse (3 s log)"])
    print(f"\n--help / import numpy: {help_ratio:.2f}x wall, "
          f"{statistics.median(cpus['brakelab --help']) / base_cpu:.2f}x CPU (target <= 3)")
    print(f"analyse of a 3 s log: {analyse_s:.3f} s wall (target <= 0.6 s), {analyse_s / base:.2f}x import numpy; "
          f"CPU {analyse_cpu:.3f} s, {analyse_cpu / base_cpu:.2f}x")
    print(f"peak RSS of brakelab analyse: {peak_kb / 1024:.0f} MB")
    for first, label in (("", "fresh process"), ("brakelab.simulation.engine", "after importing the simulator")):
        r = import_rss(first)
        print(f"RSS around import brakelab.analysis.pipeline, {label}: {r['before']:.0f} MB -> {r['after']:.0f} MB "
              f"(+{r['after'] - r['before']:.0f} MB; heavy modules it loaded: {', '.join(r['heavy']) or 'none'})")


if __name__ == "__main__":
    main()
