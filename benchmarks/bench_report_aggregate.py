"""Benchmark: the report's aggregate part (no figure) of one campaign directory, two brakelab
checkouts side by side, interleaved.

    python benchmarks/bench_report_aggregate.py DIR --old /work/main --new . [--rounds 5]

Each round runs, for each checkout in turn (the order alternating from round to round),
``brakelab report DIR --jobs 1 --format json,csv,junit,md`` in a fresh process (imports,
manifest, the runs' cached results, the answer, results.json, results.csv, junit.xml,
summary.md: everything but report.html, whose figures are drawn elsewhere) and records its
wall time, its CPU time (user + system, from ``wait4``) and its peak RSS. It then prints the
median of each and checks that the two checkouts wrote the same bytes in every file of
``DIR/report/``. The HTML page's own text (its tables, no figure) is timed in process with
``--html`` (``report_html`` of the page without figures, CPU, best of the rounds).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

CLI = "import sys; checkout = sys.argv.pop(1); import brakelab; from brakelab.cli.main import app; "
CHECK = ("assert brakelab.__file__.startswith(checkout), (brakelab.__file__, checkout); app()")
HTML = r"""
import sys, time, gc
from pathlib import Path
from brakelab import __version__
from brakelab.io.manifest import read_manifest
from brakelab.report import build, questions, views
from brakelab.report.html import ReportPage, report_html
from brakelab.report.markdown import KEY_METRICS
from brakelab.report.results import CampaignResults
out = Path(sys.argv[1])
manifest = read_manifest(out)
loaded = build.load_runs(out, manifest["runs"], build.InProcessExecutor())
results = CampaignResults(campaign=manifest["campaign"], brakelab_version=__version__, runs=[d.result for d in loaded])
answer = questions.answer(results, loaded)
best = []
for _ in range(int(sys.argv[2])):
    c = time.process_time()
    selected, omitted = build._select_views(results, None)
    by_id = {d.result.id: d for d in loaded}
    page = ReportPage(results, None, [], views.repeat_rows(results),
                      [build.RunView(by_id[rid].result, why) for rid, why in selected], omitted, answer=answer)
    report_html(page, KEY_METRICS)
    best.append(time.process_time() - c)
print(min(best))
"""


def digests(report: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(report.iterdir()) if p.is_file()}


def run(checkout: Path, out: Path) -> tuple[float, float, float]:
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    t0 = time.perf_counter()
    # -P and cwd /: the checkout comes from PYTHONPATH only (with -c, the current directory would come first)
    proc = subprocess.Popen([sys.executable, "-P", "-c", CLI + CHECK, str(checkout), "report", str(out), "--jobs", "1",
                             "--format", "json,csv,junit,md"], env=env, cwd="/", stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    if os.waitstatus_to_exitcode(status) not in (0, 1):  # 1: the campaign failed a criterion
        raise SystemExit(f"{checkout}: brakelab report failed: {err[-2000:]}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--old", type=Path, required=True)
    ap.add_argument("--new", type=Path, required=True)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--html", action="store_true", help="also time the HTML page's text (no figure) in process")
    args = ap.parse_args()
    figures: dict[str, list[tuple[float, float, float]]] = {"old": [], "new": []}
    written: dict[str, dict[str, str]] = {}
    for r in range(args.rounds):
        order = ("old", "new") if r % 2 == 0 else ("new", "old")
        for name in order:
            figures[name].append(run(getattr(args, name).resolve(), args.out))
            got = digests(args.out / "report")
            if written.setdefault(name, got) != got:
                raise SystemExit(f"{name}: the report's files changed from one round to the next")
    print(f"{args.out}: brakelab report --jobs 1 --format json,csv,junit,md, median of {args.rounds} "
          f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    print("checkout | wall [s] | CPU [s] | peak RSS [MB] | all rounds CPU")
    for name in ("old", "new"):
        walls, cpus, rss = zip(*figures[name])
        print(f"{name} | {statistics.median(walls):.2f} | {statistics.median(cpus):.2f} | {statistics.median(rss):.0f} | "
              + " ".join(f"{c:.2f}" for c in cpus))
    same = written["old"] == written["new"]
    print("files:", ", ".join(sorted(written["new"])), "| byte-identical old/new:", same)
    if not same:
        for f in sorted(set(written["old"]) | set(written["new"])):
            if written["old"].get(f) != written["new"].get(f):
                print("  differs:", f)
    if args.html:
        for name in ("old", "new"):
            env = {**os.environ, "PYTHONPATH": str(getattr(args, name).resolve())}
            cpu = subprocess.run([sys.executable, "-P", "-c", HTML, str(args.out), str(args.rounds)], env=env, cwd="/",
                                 check=True, capture_output=True, text=True).stdout.strip()
            print(f"{name}: report.html text (no figure), CPU best of {args.rounds}: {float(cpu):.3f} s")


if __name__ == "__main__":
    main()
