"""What the CLI's own process costs in a campaign (issue 13), apart from its workers.

Default: the Monte Carlo of issue 13 (``bench_campaign.monte_carlo_campaign(N)``) planned
(``plan_campaign``: every run built and validated) and every run built again as the runner
submits it (``plan.runs[k]``), CPU per run, best of ``--rounds``.

``--report-dir DIR``: the report's aggregate part on a campaign directory already run (no
figures): manifest read, report inputs key, runs loaded from their analysis results, the
Monte Carlo answer, results.json, results.csv, junit.xml and summary.md built in memory; CPU of
each, best of ``--rounds``.

``--end-to-end N``: ``brakelab run CAMPAIGN --out TMP --jobs 2 --keep-logs failed`` in this
process; prints the wall time, this process's CPU (``RUSAGE_SELF``: the CLI, its progress bar
and the pool's threads) and its workers' (``RUSAGE_CHILDREN``).

    python benchmarks/bench_main_process.py [--runs 3000] [--rounds 3]
    python benchmarks/bench_main_process.py --report-dir DIR [--rounds 5]
    python benchmarks/bench_main_process.py --end-to-end 1000
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from bench_campaign import monte_carlo_campaign  # noqa: E402


def best(rounds: int, fn):
    times, value = [], None
    for _ in range(rounds):
        start = time.process_time()
        value = fn()
        times.append(time.process_time() - start)
    return min(times), value


def plan_figures(runs: int, rounds: int) -> None:
    from brakelab.campaign.expand import plan_campaign

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mc.yaml"
        path.write_text(monte_carlo_campaign(runs))
        plan_campaign(path)  # imports and first-use costs out of the figures
        planned, plan = best(rounds, lambda: plan_campaign(path))
        built, _ = best(rounds, lambda: [plan.runs[k] for k in range(len(plan.runs))])
    print(f"{len(plan.runs)} runs: plan_campaign {1000 * planned / len(plan.runs):.3f} ms/run, "
          f"runs built again {1000 * built / len(plan.runs):.3f} ms/run (CPU, best of {rounds})")


def report_figures(out: Path, rounds: int) -> None:
    from brakelab import __version__
    from brakelab.campaign.executors import InProcessExecutor
    from brakelab.campaign.postprocess import report_inputs_key
    from brakelab.io.manifest import read_manifest
    from brakelab.report import build, questions, views
    from brakelab.report.junit import junit_xml
    from brakelab.report.results import CampaignResults, results_csv, results_json

    cpu: dict[str, float] = {}
    cpu["read_manifest"], manifest = best(rounds, lambda: read_manifest(out))
    cpu["inputs_key"], _ = best(rounds, lambda: report_inputs_key(manifest, out))
    cpu["load_runs"], loaded = best(rounds, lambda: build.load_runs(out, manifest["runs"], InProcessExecutor()))
    results = CampaignResults(campaign=manifest["campaign"], brakelab_version=__version__,
                              runs=[d.result for d in loaded])
    cpu["answer"], answer = best(rounds, lambda: questions.answer(results, loaded))
    extra = {"answer": answer.to_json() if answer else None, "repeats": views.repeat_rows(results), "baseline": None}
    cpu["results_json"], _ = best(rounds, lambda: results_json(results, extra))
    cpu["results_csv"], _ = best(rounds, lambda: results_csv(results))
    cpu["junit_xml"], _ = best(rounds, lambda: junit_xml(results, None))
    cpu["summary_md"], _ = best(rounds, lambda: build.summary_markdown(results, None,
                                                                        answer.markdown() if answer else None))
    print(f"{len(results.runs)} runs: {sum(cpu.values()):.3f} s CPU in all (best of {rounds} each): "
          + ", ".join(f"{k} {v:.3f}" for k, v in cpu.items()))


def end_to_end(runs: int) -> None:
    from brakelab.cli.main import app

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mc.yaml"
        path.write_text(monte_carlo_campaign(runs))
        sys.argv = ["brakelab", "run", str(path), "--out", str(Path(tmp) / "out"), "--jobs", "2",
                    "--keep-logs", "failed"]
        start = time.perf_counter()
        try:
            app()
        except SystemExit:
            pass
        wall = time.perf_counter() - start
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    print(f"{runs} runs: wall {wall:.1f} s, CLI process CPU {own.ru_utime + own.ru_stime:.2f} s, "
          f"workers CPU {children.ru_utime + children.ru_stime:.1f} s (load {os.getloadavg()[0]:.2f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--report-dir", type=Path)
    parser.add_argument("--end-to-end", type=int, metavar="N")
    args = parser.parse_args()
    if args.end_to_end:
        end_to_end(args.end_to_end)
    elif args.report_dir:
        report_figures(args.report_dir, args.rounds)
    else:
        plan_figures(args.runs, args.rounds)


if __name__ == "__main__":
    main()
