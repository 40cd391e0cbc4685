"""Benchmark: reporting a 100-run campaign (target: under 30 s on the 2-core machine).

Simulates (once, not timed as part of the report) a 100-run sweep of demand stops: balance
0.55..0.85 x dry/wet x 5 speeds, with criteria so that some runs fail and get a run view.
Then times ``write_report`` with 2 worker processes and in process, and splits the time into
reading + analysing the logs, the tables (JSON, CSV, Markdown, JUnit) and the HTML figures.

    python benchmarks/bench_report.py [--keep DIR] [--scale 10000]

``--scale N`` also composes the report of N runs made of the campaign's runs (each with its
own id; logs shared) and prints the size of report.html, summary.md and results.csv and the
time it took (the report of a 10,000-run campaign, without simulating 10,000 runs).
"""

from __future__ import annotations

import argparse
import os
import shutil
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
    ap.add_argument("--scale", type=int, default=0, help="also compose the report of this many runs")
    args = ap.parse_args()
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
    if args.scale:
        scale(out, manifest, args.scale)
    if args.keep is None:
        shutil.rmtree(work, ignore_errors=True)


def scale(out: Path, manifest: dict, n: int) -> None:
    """Compose the report of ``n`` runs made of the campaign's analysed runs."""
    from dataclasses import replace

    from brakelab.report.build import compose_report
    from brakelab.report.results import CampaignResults

    loaded = [run_data.load_run(out, e) for e in manifest["runs"]]
    base = [d for d in loaded if d.result.metrics]
    data = []
    for i in range(n):
        d = base[i % len(base)]
        data.append(replace(d, result=replace(d.result, id=f"{i:012x}", parameters={**d.result.parameters, "i": i})))
    results = CampaignResults(manifest["campaign"], "bench", [d.result for d in data])
    with make_backend(2) as backend:
        t0 = time.perf_counter()
        files, md = compose_report(results, data, None, ("html", "md", "csv", "junit"), executor=backend.executor)
        took = time.perf_counter() - t0
    views = files["report.html"].decode().count('<h3 id="run-')
    print(
        f"{n} runs: composed in {took:.1f} s on 2 processes | report.html {len(files['report.html']) / 1e6:.2f} MB, "
        f"{views} run views | summary.md {len(md)} characters | results.csv {len(files['results.csv']) / 1e6:.1f} MB"
    )


if __name__ == "__main__":
    main()
