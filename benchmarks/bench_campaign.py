"""Campaign throughput: a 100-run sweep of 80 km/h stops, physics and logs (no analysis).

Runs the same campaign with ``--jobs 1`` (in process) and ``--jobs 2`` (two worker processes,
started once and reused), side by side and interleaved, and prints the wall times, the best
of each and their ratio. Other load on the machine spoils the ratio: the plain-Python
scaling printed first says how much of the second core was free.
Target (issue 3): under 20 s with 2 jobs, and at least 1.7x faster than 1 job.

    python benchmarks/bench_campaign.py [--jobs N ...] [--rounds K]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import tempfile
import textwrap
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from brakelab.campaign.executors import make_backend
from brakelab.campaign.expand import plan_campaign
from brakelab.campaign.runner import run_campaign

CAMPAIGN = """\
    name: bench_80kmh
    seed: 1
    defaults: {manoeuvre: ebs, initial_speed_kmh: 80}
    cases:
      - name: stops
        sweep:
          mode: product
          parameters:
            brakes.balance_front: [0.60, 0.62, 0.64, 0.66, 0.68, 0.70, 0.72, 0.74, 0.76, 0.78]
            surface: [dry, wet]
        repeats: 5
    """


def _spin(n: int) -> int:
    total = 0
    for i in range(n):
        total += i * i % 7
    return total


def cpu_scaling(jobs: int, n: int = 2_000_000) -> float:
    """Speed-up of ``jobs`` processes on plain Python work right now: what the machine can give."""
    start = time.perf_counter()
    for _ in range(2 * jobs):
        _spin(n)
    serial = time.perf_counter() - start
    with ProcessPoolExecutor(jobs) as pool:
        list(pool.map(_spin, [1] * jobs))
        start = time.perf_counter()
        list(pool.map(_spin, [n] * (2 * jobs)))
        parallel = time.perf_counter() - start
    return serial / parallel


def timed_run(plan, out: Path, jobs: int) -> float:
    """Wall time of one campaign run [s], worker start-up included."""
    start = time.perf_counter()
    with make_backend(jobs) as backend:
        outcome = run_campaign(plan, out, executor=backend.executor, max_in_flight=backend.max_in_flight,
                               report=False)
    elapsed = time.perf_counter() - start
    assert outcome.ok and outcome.simulated == len(plan.runs), outcome.manifest["counts"]
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--rounds", type=int, default=2, help="timings per setting; the best is compared")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(textwrap.dedent(CAMPAIGN))
        plan = plan_campaign(path)
        # warm-up: numba compiles (or loads its cache) once, outside the timings
        run_campaign(dataclasses.replace(plan, runs=plan.runs[:1]), Path(tmp) / "warm", report=False)

        runs = len(plan.runs)
        load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
        print(f"{runs} runs of 80 km/h emergency stops on {os.cpu_count()} cores (load average before: {load})")
        print(f"plain-Python scaling of 2 processes on this machine now: {cpu_scaling(2):.2f}x (ideal 2)")
        times: dict[int, list[float]] = {jobs: [] for jobs in args.jobs}
        for round_ in range(args.rounds):  # interleaved, so that other load hits both alike
            for jobs in args.jobs:
                out = Path(tmp) / f"jobs{jobs}-{round_}"
                times[jobs].append(timed_run(plan, out, jobs))
                size = sum(p.stat().st_size for p in (out / "runs").iterdir())
                shutil.rmtree(out)
                print(f"--jobs {jobs}: {times[jobs][-1]:6.2f} s wall, {times[jobs][-1] / runs * 1e3:6.1f} ms per run, "
                      f"logs {size / 1e6:.1f} MB")
        best = {jobs: min(t) for jobs, t in times.items()}
        print(f"best of {args.rounds}: " + ", ".join(f"--jobs {j} {t:.2f} s" for j, t in best.items()))
        if 1 in best:
            for jobs in best:
                if jobs != 1:
                    print(f"speed-up --jobs {jobs} vs --jobs 1: {best[1] / best[jobs]:.2f}x")
        if 2 in best:
            ok = best[2] < 20.0 and (1 not in best or best[1] / best[2] >= 1.7)
            print(f"target (< 20 s with 2 jobs, >= 1.7x): {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
