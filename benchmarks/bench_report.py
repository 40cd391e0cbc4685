"""Benchmark: the report of a 100-run campaign, and (--runs N) of campaigns of N runs.

Targets: a 100-run report under 30 s on the 2-core machine; for 10,000 runs (issue 13 item 5)
a report.html of at most 5 MB that loads in Chromium in under 2 s, the builder's memory flat
with N.

Default: simulates (once, not timed as part of the report) a 100-run sweep of demand stops:
balance 0.55..0.85 x dry/wet x 5 speeds, with criteria so that some runs fail and get a run
view. Then times ``write_report`` with 2 worker processes and in process, and splits the time
into reading + analysing the logs, the tables (JSON, CSV, Markdown, JUnit) and the HTML figures.

    python benchmarks/bench_report.py [--keep DIR]
    python benchmarks/bench_report.py --runs 10000 [--runs-from 50] [--keep DIR]

``--runs N[,N...]`` instead: simulates a real Monte Carlo campaign of ``--runs-from`` runs once
(the bundled fs_ebs_monte_carlo, its repeats cut), then for each N writes a SYNTHETIC campaign
directory of N runs made from it (benchmarks/synthetic_campaign.py: the campaign's own plan
of N runs with its spread parameters drawn by brakelab's planner; each run's metrics those of
the nearest real run moved along the fitted slopes, the criteria judged again; its log a hard
link to that run's log) and times ``brakelab report DIR --jobs 1`` on it in a fresh process:
wall and CPU time, the builder's peak RSS, the sizes of report.html and results.json, the run
views, and the load of report.html in headless Chromium (navigation to the load event, the
median of 3; needs /usr/bin/chromium).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

from brakelab.campaign.executors import make_backend
from brakelab.campaign.expand import plan_campaign
from brakelab.campaign.runner import run_campaign
from brakelab.io.manifest import read_manifest
from brakelab.report import runs as run_data
from brakelab.report.build import write_report

CAMPAIGN = """\
name: bench_report
vehicle: fenice
vehicle_overrides:
  brakes.prop_valve_enabled: false
seed: 11
defaults:
  manoeuvre: demand
  demand_profile: [{t_s: 0, value: 0}, {t_s: 1.0, value: 20}]
criteria:
  stopping_distance_m: {max: 40, source: "benchmark limit"}
  locked_rl: {equals: false, source: "stability: the rear axle must not lock"}
cases:
  - name: balance
    sweep:
      mode: product
      parameters:
        brakes.balance_front: [0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.5, 0.45]
        surface: [dry, wet]
        initial_speed_kmh: [40, 60, 80, 100, 110]  # FENICE tops out at 110.5 km/h (motor speed limit)
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", type=Path, help="use/keep the campaign in this directory")
    ap.add_argument("--runs", help="report SYNTHETIC campaigns of these many runs (comma list), e.g. 10000")
    ap.add_argument("--runs-from", type=int, default=50, help="real runs the synthetic campaigns are made from")
    args = ap.parse_args()
    if args.runs:
        return scale_main(args)
    work = args.keep or Path(tempfile.mkdtemp(prefix="bench-report-"))
    work.mkdir(parents=True, exist_ok=True)
    out = work / "campaign"
    if not (out / "manifest.json").is_file():
        file = work / "bench_report.yaml"
        file.write_text(CAMPAIGN)
        plan = plan_campaign(file)
        t0 = time.perf_counter()
        with make_backend(2) as backend:
            run_campaign(plan, out, executor=backend.executor, max_in_flight=backend.max_in_flight, force=True)
        print(f"simulated {len(plan.runs)} runs in {time.perf_counter() - t0:.1f} s (not part of the report time)")
    manifest = read_manifest(out)
    print(
        f"campaign: {len(manifest['runs'])} runs in {out}; load average {os.getloadavg()[0]:.1f} "
        f"on {os.cpu_count()} cores (other processes slow the figures below)"
    )

    for jobs in (2, 1):
        with make_backend(jobs) as backend:
            t0 = time.perf_counter()
            list(backend.executor.map(partial(run_data.load_run, out), manifest["runs"]))
            t_analyse = time.perf_counter() - t0
            t0 = time.perf_counter()
            write_report(out, formats="json,csv,md,junit", executor=backend.executor)
            t_tables = time.perf_counter() - t0
            t0 = time.perf_counter()
            outcome = write_report(out, executor=backend.executor)
            t_full = time.perf_counter() - t0
        html = (out / "report" / "report.html").stat().st_size / 1e6
        views = (out / "report" / "report.html").read_text().count('<h3 id="run-')
        print(
            f"--jobs {jobs}: full report {t_full:.1f} s | read + analyse {t_analyse:.1f} s | "
            f"tables only (analysis included) {t_tables:.1f} s | figures and HTML about {t_full - t_tables:.1f} s | "
            f"{views} run views, report.html {html:.1f} MB | failed criteria {outcome.failed_criteria}"
        )
    if args.keep is None:
        shutil.rmtree(work, ignore_errors=True)


MC_CAMPAIGN = Path(__file__).resolve().parents[1] / "brakelab" / "campaigns" / "fs_ebs_monte_carlo.yaml"


def _bench_module(name: str):
    import importlib.util  # noqa: PLC0415

    spec = importlib.util.spec_from_file_location(name, Path(__file__).with_name(f"{name}.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _timed_report(out: Path) -> dict:
    """``brakelab report out --jobs 1`` in a fresh process: wall, CPU (user + sys) and peak RSS."""
    cmd = [sys.executable, "-m", "brakelab.cli.main", "report", str(out), "--jobs", "1"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):  # 1: criteria failed, as a Monte Carlo campaign's do
        raise SystemExit(f"brakelab report failed ({proc.returncode}): {err.decode()[-2000:]}")
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "rss_mb": usage.ru_maxrss / 1024}


def scale_main(args) -> None:
    """The report of SYNTHETIC campaigns of N runs (see the module doc)."""
    import yaml  # noqa: PLC0415

    synthetic = _bench_module("synthetic_campaign")
    chromium = _bench_module("chromium_page")
    sizes = [int(x) for x in str(args.runs).split(",") if x.strip()]
    work = args.keep or Path(tempfile.mkdtemp(prefix="bench-report-scale-"))
    work.mkdir(parents=True, exist_ok=True)
    source = work / "source"
    spec = yaml.safe_load(MC_CAMPAIGN.read_text())
    per_case = max(2, args.runs_from // len(spec["cases"]))
    for case in spec["cases"]:
        case["repeats"] = per_case
    file = work / "fs_ebs_monte_carlo.yaml"
    file.write_text(yaml.safe_dump(spec, sort_keys=False))
    if not (source / "manifest.json").is_file():
        t0 = time.perf_counter()
        with make_backend(2) as backend:
            run_campaign(plan_campaign(file), source, executor=backend.executor, max_in_flight=backend.max_in_flight,
                         force=True, report=True)
        print(f"simulated the real campaign ({per_case * len(spec['cases'])} runs) in {time.perf_counter() - t0:.1f} s "
              "(not part of the figures below)")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (other processes slow the times below; "
          "the sizes do not depend on them)")
    print("runs | make dir | report wall | report CPU | peak RSS | report.html | results.json | run views | "
          "Chromium load")
    for n in sizes:
        out = work / f"synthetic-{n}"
        shutil.rmtree(out, ignore_errors=True)
        t0 = time.perf_counter()
        synthetic.make_synthetic_campaign(source, file, out, n)
        t_make = time.perf_counter() - t0
        took = _timed_report(out)
        html = out / "report" / "report.html"
        views = html.read_text(encoding="utf-8").count('<h3 id="run-')
        loads = []
        if shutil.which("chromium"):
            for _ in range(3):
                problems, facts = chromium.load_in_chromium(html.resolve().as_uri())
                if problems or not all(ok and width > 0 for ok, width in facts["images"]):
                    raise SystemExit(f"{html}: console messages or undecoded images in Chromium: {problems[:3]}")
                loads.append(facts["load_s"])
        load = f"{sorted(loads)[1]:.2f} s (of {', '.join(f'{x:.2f}' for x in loads)})" if loads else "no chromium"
        print(f"{n} | {t_make:.1f} s | {took['wall_s']:.1f} s | {took['cpu_s']:.1f} s | {took['rss_mb']:.0f} MB | "
              f"{html.stat().st_size / 1e6:.2f} MB | {(out / 'report' / 'results.json').stat().st_size / 1e6:.1f} MB | "
              f"{views} | {load}", flush=True)
        if args.keep is None:
            shutil.rmtree(out, ignore_errors=True)
    if args.keep is None:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
