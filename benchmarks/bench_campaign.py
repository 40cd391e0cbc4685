"""Campaign throughput.

Default: a 100-run sweep of 80 km/h stops, physics and logs (no analysis), with ``--jobs 1``
(in process) and ``--jobs 2`` (two worker processes, started once and reused), side by side
and interleaved; prints the wall times, the best of each and their ratio. Other load on the
machine spoils the ratio: the plain-Python scaling printed first says how much of the second
core was free. Target (issue 3): under 20 s with 2 jobs, and at least 1.7x faster than 1 job.

``--end-to-end --runs N [N ...]``: the Monte Carlo of issue 13 (FS EBS stop, pad friction and
entry speed spread, dry and wet, stopping distance <= 10 m), run as a user runs it:
``brakelab run CAMPAIGN --out DIR --jobs J`` in a subprocess, from a clean out dir: simulate,
log, analyse, report. Prints the wall time, the CPU time (user + sys of the CLI and its
workers), the peak memory of the whole process tree
(sampled every 50 ms: the sum of RSS over the CLI and its workers, and the sum of PSS, which
counts pages the forked workers share with the parent once) and the disk used. Targets
(issue 13): 1000 runs with ``--jobs 2`` <= 30 s and <= 600 MB; 10,000 runs <= 5 min and
<= 1 GB; with ``--keep-logs failed``, 10,000 runs under 200 MB on disk.

    python benchmarks/bench_campaign.py [--jobs N ...] [--rounds K]
    python benchmarks/bench_campaign.py --end-to-end --runs 100 1000 [--jobs 2] [--keep-logs failed]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import textwrap
import threading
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


def monte_carlo_campaign(runs: int) -> str:
    """The issue-13 Monte Carlo with ``runs`` runs: dry and wet cases of at most 1000 repeats."""
    cases = max(2, 2 * math.ceil(runs / 2000))
    lines = [
        "name: monte_carlo_ebs",
        "seed: 13",
        "defaults: {manoeuvre: ebs}",
        "criteria:",
        '  stopping_distance_m: {max: 10, source: "FS EBS inspection: safe state within 10 m"}',
        "cases:",
    ]
    for k in range(cases):
        surface = "dry" if k % 2 == 0 else "wet"
        repeats = runs // cases + (1 if k < runs % cases else 0)
        speeds = "[38, 42]" if surface == "dry" else "[38, 44]"
        lines += [
            f"  - name: {surface}_{k // 2}",
            f"    surface: {surface}",
            f"    repeats: {repeats}",
            "    spread:",
            "      brakes.pad_friction: {normal_std: 0.02}",
            f"      initial_speed_kmh: {{uniform: {speeds}}}",
        ]
    return "\n".join(lines) + "\n"


def _tree(pid: int) -> list[int]:
    """``pid`` and all its descendants (from /proc)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo.extend(children.get(p, []))
    return out


def _memory_kb(pids: list[int]) -> tuple[int, int]:
    """(sum of RSS, sum of PSS) of ``pids`` [kB]."""
    rss = pss = 0
    for p in pids:
        try:
            with open(f"/proc/{p}/smaps_rollup") as f:
                for line in f:
                    if line.startswith("Rss:"):
                        rss += int(line.split()[1])
                    elif line.startswith("Pss:"):
                        pss += int(line.split()[1])
        except OSError:
            continue
    return rss, pss


def end_to_end(runs: int, jobs: int, keep_logs: str, tmp: Path) -> dict[str, float]:
    """One ``brakelab run`` of the Monte Carlo from a clean out dir: time, peak memory, disk."""
    campaign = tmp / f"monte_carlo_{runs}.yaml"
    campaign.write_text(monte_carlo_campaign(runs))
    out = tmp / f"out_{runs}"
    shutil.rmtree(out, ignore_errors=True)
    cmd = [sys.executable, "-c", "from brakelab.cli.main import app; app()", "run", str(campaign), "--out", str(out),
           "--jobs", str(jobs), "--quiet", "--keep-logs", keep_logs]
    peak = [0, 0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def sample() -> None:
        while proc.poll() is None:
            rss, pss = _memory_kb(_tree(proc.pid))
            peak[0], peak[1] = max(peak[0], rss), max(peak[1], pss)
            time.sleep(0.05)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    stdout, stderr = proc.communicate()
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    sampler.join()
    if proc.returncode not in (0, 1):
        raise SystemExit(f"brakelab run failed ({proc.returncode}):\n{stdout}\n{stderr}")
    warned = [line for line in stderr.splitlines() if "Warning" in line]  # issue 13 item 7: none may leak
    if warned:
        print(f"  {len(warned)} warning lines on stderr, e.g.: {warned[0][:200]}", flush=True)
    disk = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    analysis = sum(p.stat().st_size for p in (out / "analysis").iterdir())
    manifest = (out / "manifest.json").stat().st_size
    logs = sum(p.stat().st_size for p in (out / "runs").iterdir())
    html = (out / "report" / "report.html").stat().st_size
    results = (out / "report" / "results.json").stat().st_size
    kept = len(list((out / "runs").iterdir()))
    shutil.rmtree(out)
    return {"wall_s": wall, "cpu_s": cpu, "rss_mb": peak[0] / 1024, "pss_mb": peak[1] / 1024, "disk_mb": disk / 1e6,
            "logs_mb": logs / 1e6, "kept": kept, "html_mb": html / 1e6, "results_mb": results / 1e6,
            "analysis_mb": analysis / 1e6, "manifest_mb": manifest / 1e6, "warnings": len(warned)}


TARGETS = {1000: (30.0, 600.0), 10000: (300.0, 1000.0)}  # runs: (wall time [s], peak memory [MB])


def main_end_to_end(args) -> None:
    jobs = args.jobs[0] if args.jobs != [1, 2] else 2
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"end to end: brakelab run --jobs {jobs} --keep-logs {args.keep_logs} on {os.cpu_count()} cores "
          f"(load average before: {load})")
    with tempfile.TemporaryDirectory() as tmp:
        # warm-up: numba compiles (or loads its cache) once, outside the timings
        end_to_end(2, 1, "all", Path(tmp))
        print(f"{'runs':>6} {'wall s':>8} {'ms/run':>7} {'CPU s':>7} {'RSS MB':>7} {'PSS MB':>7} {'disk MB':>8} {'logs MB':>8} "
              f"{'kept':>5} {'html MB':>8} {'json MB':>8} {'anal. MB':>8} {'manif. MB':>9}  target")
        for runs in args.runs:
            r = end_to_end(runs, jobs, args.keep_logs, Path(tmp))
            target = TARGETS.get(runs)
            verdict = ""
            if target:
                ok = r["wall_s"] <= target[0] and r["pss_mb"] <= target[1]
                verdict = f"<= {target[0]:g} s, <= {target[1]:g} MB: {'met' if ok else 'NOT met'}"
            print(f"{runs:>6} {r['wall_s']:>8.1f} {r['wall_s'] / runs * 1e3:>7.1f} {r['cpu_s']:>7.1f} {r['rss_mb']:>7.0f} "
                  f"{r['pss_mb']:>7.0f} {r['disk_mb']:>8.1f} {r['logs_mb']:>8.1f} {r['kept']:>5} {r['html_mb']:>8.2f} "
                  f"{r['results_mb']:>8.2f} {r['analysis_mb']:>8.2f} {r['manifest_mb']:>9.2f}  {verdict}", flush=True)
        print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
        print("CPU s: user + sys of the CLI and its workers; on a busy machine the wall time overstates what the "
              f"campaign needs, and CPU s / {jobs} is the wall time on {jobs} free cores")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--rounds", type=int, default=2, help="timings per setting; the best is compared")
    parser.add_argument("--end-to-end", action="store_true", help="time brakelab run (simulate, analyse, report)")
    parser.add_argument("--runs", type=int, nargs="+", default=[100, 1000], help="campaign sizes (--end-to-end)")
    parser.add_argument("--keep-logs", default="all", choices=("all", "failed", "none"), help="(--end-to-end)")
    args = parser.parse_args()
    if args.end_to_end:
        main_end_to_end(args)
        return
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
