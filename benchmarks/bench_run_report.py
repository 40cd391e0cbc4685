"""Benchmark: the report phase at the end of ``brakelab run --jobs N``, alone.

    python benchmarks/bench_run_report.py CAMPAIGN DIR [--jobs 2] [--repeat K] [--trees A B ...]

DIR: a finished campaign directory of CAMPAIGN (``brakelab run CAMPAIGN --out DIR``, e.g. the
Monte Carlo of ``bench_campaign.py: monte_carlo_campaign(1000)``). Each round copies DIR without
its ``report/`` and runs ``brakelab run CAMPAIGN --out COPY --resume --jobs N --quiet`` in a fresh
process: every run is kept from before (their logs hashed against the manifest), the pool is
started and closed as after the runs, and the report is made as at the end of a campaign. It
prints the wall time, the CPU time (user + sys of the CLI and every process it started) and the
peak of the summed RSS of its process tree (sampled every 50 ms).

``--trees``: source trees to compare (each run with ``cwd`` and ``PYTHONPATH`` at the tree),
interleaved round by round, their order reversed every other round, with the medians; the
report directories of the last round are compared byte for byte. Without it, this process'
own ``brakelab``.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from bench_campaign import _memory_kb, _tree  # noqa: E402


def report_phase(campaign: str, src: Path, copy: Path, jobs: int, tree: str | None) -> tuple[float, float, float]:
    """(wall [s], CPU [s], peak RSS sum [MB]) of one resumed run that only makes the report."""
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(src, copy, ignore=shutil.ignore_patterns("report"))
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = tree
    cmd = [sys.executable, "-c", "from brakelab.cli.main import app; app()", "run", campaign, "--out", str(copy),
           "--jobs", str(jobs), "--resume", "--quiet"]
    peak = [0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=tree, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def sample() -> None:
        while proc.poll() is None:
            peak[0] = max(peak[0], _memory_kb(_tree(proc.pid))[0])
            time.sleep(0.05)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    _, stderr = proc.communicate()
    wall = time.perf_counter() - start
    sampler.join()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode not in (0, 1):
        raise SystemExit(f"brakelab run --resume failed ({proc.returncode}):\n{stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), peak[0] / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("campaign")
    parser.add_argument("dir", type=Path)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--trees", nargs="+", default=None)
    args = parser.parse_args()
    campaign = str(Path(args.campaign).resolve()) if Path(args.campaign).exists() else args.campaign
    trees = [str(Path(t).resolve()) for t in args.trees] if args.trees else [None]
    print(f"report phase of brakelab run --jobs {args.jobs} (--resume of {args.dir}), {args.repeat} rounds, "
          f"load average before: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    figures: dict[str | None, list[tuple[float, float, float]]] = {t: [] for t in trees}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat):
            for i, tree in enumerate(trees if k % 2 == 0 else trees[::-1]):
                copy = Path(tmp) / f"copy{trees.index(tree)}"
                r = report_phase(campaign, args.dir, copy, args.jobs, tree)
                figures[tree].append(r)
                print(f"  round {k + 1} {tree or 'this brakelab'}: wall {r[0]:6.2f} s  CPU {r[1]:6.2f} s  "
                      f"peak RSS sum {r[2]:5.0f} MB  (load {os.getloadavg()[0]:.1f})", flush=True)
        for tree, rs in figures.items():
            print(f"median {tree or 'this brakelab'}: wall {statistics.median(r[0] for r in rs):6.2f} s  "
                  f"CPU {statistics.median(r[1] for r in rs):6.2f} s  RSS {statistics.median(r[2] for r in rs):5.0f} MB")
        if len(trees) > 1:
            first = Path(tmp) / "copy0" / "report"
            for j in range(1, len(trees)):
                same = subprocess.run(["diff", "-r", str(first), str(Path(tmp) / f"copy{j}" / "report")],
                                      capture_output=True).returncode == 0
                print(f"report/ of {trees[0]} and {trees[j]}: {'byte-identical' if same else 'DIFFERENT'}")
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
