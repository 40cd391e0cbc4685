"""Benchmark: where the report of a campaign directory spends its time, phase by phase, in process.

    python benchmarks/bench_report_phases.py DIR [--repeat K]

DIR: a campaign output directory with its analysis results (``brakelab run CAMPAIGN --out DIR``,
e.g. the Monte Carlo of ``benchmarks/bench_campaign.py: monte_carlo_campaign(1000)``). Builds
the report as ``brakelab report DIR --jobs 1`` does (nothing written) and prints the CPU time
(``time.process_time``) and wall time of each phase: the runs' results, the answer section
(with the import of what it computes with), the campaign figures, and per run view reading +
analysing its log, building each figure and turning it into the report's PNG (with the
collection of the figure's garbage, as the report collects it).
``--repeat K`` runs it K times in fresh processes and prints the median of each phase.
"""

from __future__ import annotations

import argparse
import inspect
import json
import statistics
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path


class Clock:
    def __init__(self) -> None:
        self.cpu: dict[str, float] = {}
        self.wall: dict[str, float] = {}
        self.rss: dict[str, float] = {}  # RSS at the end of the phase [MB], the largest

    def add(self, name: str, cpu: float, wall: float) -> None:
        self.cpu[name] = self.cpu.get(name, 0.0) + cpu
        self.wall[name] = self.wall.get(name, 0.0) + wall

    def timed(self, name: str, fn, *args, **kwargs):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fn(*args, **kwargs)
        self.add(name, time.process_time() - c0, time.perf_counter() - w0)
        self.rss[name] = max(self.rss.get(name, 0.0), rss_mb())
        return out


def rss_mb() -> float:
    """This process' resident set size now [MB] (Linux)."""
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) / 1024 for line in f if line.startswith("VmRSS:"))


def phases(out: Path) -> dict[str, float]:
    """CPU seconds of each phase of one report of ``out`` (in this process)."""
    clock = Clock()
    c_all, w_all = time.process_time(), time.perf_counter()
    from brakelab.campaign.executors import InProcessExecutor
    from brakelab.io.manifest import read_manifest
    from brakelab.report import build, views
    from brakelab.report.results import CampaignResults

    clock.add("imports", time.process_time() - c_all, time.perf_counter() - w_all)
    manifest = read_manifest(out)
    loaded = clock.timed("results (cached analyses)", build.load_runs, out, manifest["runs"], InProcessExecutor())
    results = CampaignResults(campaign=manifest.get("campaign", {}), brakelab_version="bench",
                              runs=[d.result for d in loaded])
    selected, _ = build._select_views(results, None)
    by_id = {d.result.id: d for d in loaded}
    drawn = [by_id[rid] for rid, _ in selected]
    for d in drawn:  # read and analyse the logs of the drawn runs (else the first figure that needs one does)
        clock.timed("run views: read + analyse logs", lambda d=d: (d.log, d.analysis, d.vehicle))
    questions = clock.timed("answer: import (scipy.stats or not)", __import__, "brakelab.report.questions",
                            fromlist=["answer"])
    answer = clock.timed("answer: compute + figures built", questions.answer, results, loaded)
    # as the report: automatic garbage collection off while figures are drawn, each collected once
    # drawn (a no-op with a brakelab that has no figure_garbage, to measure an older one the same way)
    garbage = getattr(views, "figure_garbage", _no_figure_garbage)
    with garbage() as collect:
        for _caption, _anchor, fig in _timed_iter(clock, views.campaign_figures(results, loaded, answer, drawn),
                                                   "campaign figures: build"):
            clock.timed("campaign figures: PNG", views.report_png, fig)
            del fig
            clock.timed("campaign figures: PNG", collect)
    # the time series on the reused figure, as rendered_run_figures draws them (when it can)
    reuse = {"reuse": True} if "reuse" in inspect.signature(views.run_figures).parameters else {}
    for d in drawn:
        with garbage() as collect:
            kinds = iter(("series", "slip", "energy"))
            for caption, anchor, fig in _timed_iter(clock, views.run_figures(d, **reuse)):  # no zip: it keeps
                kind = next(kinds, "other")                                                # its last item
                width, height, rgba = clock.timed(f"run views: render {kind}", views.render_rgba, fig)
                clock.timed(f"run views: PNG encode {kind}", views.png_of_rgba, width, height, rgba)
                del fig
                clock.timed(f"run views: PNG encode {kind}", collect)
    clock.add("total", time.process_time() - c_all, time.perf_counter() - w_all)
    return (clock.cpu | {"wall: " + k: v for k, v in clock.wall.items() if k == "total"}
            | {"RSS MB after " + k: v for k, v in clock.rss.items()} | {"views": len(drawn)})


def _timed_iter(clock: Clock, it, phase: str | None = None):
    names = iter(("series", "slip", "energy"))
    while True:
        name = phase or f"run views: build {next(names, 'other')}"
        c0, w0 = time.process_time(), time.perf_counter()
        try:
            item = next(it)
        except StopIteration:
            return
        clock.add(name, time.process_time() - c0, time.perf_counter() - w0)
        yield item
        del item  # the figure is the caller's to drop (and to collect)


@contextmanager
def _no_figure_garbage():
    yield lambda: None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--repeat", type=int, default=0, help="fresh processes; medians")
    ap.add_argument("--json", action="store_true", help="(internal) one run, JSON out")
    args = ap.parse_args()
    if args.json or not args.repeat:
        got = phases(args.dir)
        if args.json:
            print(json.dumps(got))
            return
        rows = [got]
    else:
        rows = []
        for _ in range(args.repeat):
            proc = subprocess.run([sys.executable, __file__, str(args.dir), "--json"], capture_output=True, text=True,
                                  check=True)
            rows.append(json.loads(proc.stdout.splitlines()[-1]))
    print(f"report phases of {args.dir} (CPU s unless said, median of {len(rows)}; {rows[0]['views']:.0f} run views)")
    for key in rows[0]:
        if key != "views":
            print(f"  {key:<42} {statistics.median(r[key] for r in rows):7.2f}")


if __name__ == "__main__":
    main()
