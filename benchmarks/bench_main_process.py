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
and the pool's threads) and its workers' (``RUSAGE_CHILDREN``), then this process's CPU by
phase (start: imports, plan, pool; runs: first run submitted to the report's start; report)
and by thread at the end of the runs (the main thread, the pool's feeder thread that pickles
tasks, its manager thread that unpickles outcomes).

``--run-phase N``: the same command with ``--no-report`` and the workers' runs canned (each
worker runs its first run for real, then returns that outcome under each task's id after
10 ms of sleep): the CLI's CPU from the first run submitted to the last recorded, per run, at
a scale (10,000 runs) too slow to simulate often.

    python benchmarks/bench_main_process.py [--runs 3000] [--rounds 3]
    python benchmarks/bench_main_process.py --report-dir DIR [--rounds 5]
    python benchmarks/bench_main_process.py --end-to-end 1000
    python benchmarks/bench_main_process.py --run-phase 10000 [--profile FILE]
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


def _thread_cpu() -> dict[str, float]:
    """CPU seconds of each live thread of this process, by Python thread name (Linux)."""
    import threading

    tick = os.sysconf("SC_CLK_TCK")
    cpu: dict[str, float] = {}
    for thread in threading.enumerate():
        try:
            with open(f"/proc/self/task/{thread.native_id}/stat") as stream:
                fields = stream.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        name = type(thread).__name__ if type(thread) is not threading.Thread else thread.name.split("-")[0]
        cpu[name] = cpu.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / tick
    return cpu


def end_to_end(runs: int) -> None:
    import concurrent.futures as cf

    from brakelab.campaign import runner
    from brakelab.cli.main import app

    marks: dict[str, float] = {}
    threads: dict[str, float] = {}
    run_campaign, post_process, shutdown = runner.run_campaign, runner.post_process, cf.ProcessPoolExecutor.shutdown

    def timed_run_campaign(*args, started=None, **kwargs):
        def timed_started(todo: int) -> None:
            marks["started"] = time.process_time()
            if started is not None:
                started(todo)
        return run_campaign(*args, started=timed_started, **kwargs)

    def timed_post_process(*args, **kwargs):
        marks["report"] = time.process_time()
        return post_process(*args, **kwargs)

    def timed_shutdown(self, *args, **kwargs):
        if not threads:  # the campaign's pool, at the end of the run phase: its threads still live
            threads.update(_thread_cpu())
        return shutdown(self, *args, **kwargs)

    runner.run_campaign, runner.post_process, cf.ProcessPoolExecutor.shutdown = (
        timed_run_campaign, timed_post_process, timed_shutdown)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mc.yaml"
        path.write_text(monte_carlo_campaign(runs))
        sys.argv = ["brakelab", "run", str(path), "--out", str(Path(tmp) / "out"), "--jobs", "2",
                    "--keep-logs", "failed"]
        start, cpu0 = time.perf_counter(), time.process_time()
        try:
            app()
        except SystemExit:
            pass
        wall, cpu1 = time.perf_counter() - start, time.process_time()
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    print(f"{runs} runs: wall {wall:.1f} s, CLI process CPU {own.ru_utime + own.ru_stime:.2f} s, "
          f"workers CPU {children.ru_utime + children.ru_stime:.1f} s (load {os.getloadavg()[0]:.2f})")
    if "started" in marks and "report" in marks:
        run_phase = marks["report"] - marks["started"]
        print(f"  CLI CPU by phase: start {marks['started'] - cpu0:.2f} s, runs {run_phase:.2f} s "
              f"({1000 * run_phase / runs:.2f} ms/run), report {cpu1 - marks['report']:.2f} s; "
              "threads at the end of the runs: " + ", ".join(f"{k} {v:.2f} s" for k, v in threads.items()))


_CANNED: dict[str, object] = {}  # a worker's first real outcome, and its run id


def canned_run(task):
    """A worker's run in ``--run-phase``: the first task of each worker is run for real
    (simulated, analysed), the others return its outcome under their own id after
    ``CANNED_SLEEP_S`` of sleep (no CPU): the CLI's side of a run at full scale, cheaply."""
    import dataclasses

    from brakelab.campaign.executors import execute_run

    if "outcome" not in _CANNED:
        _CANNED["outcome"], _CANNED["id"] = execute_run(task), task.id
    time.sleep(CANNED_SLEEP_S)
    outcome, old = _CANNED["outcome"], _CANNED["id"]
    analysis = outcome.analysis
    if analysis is not None:
        analysis = analysis.replace(f'"id":"{old}"'.encode(), f'"id":"{task.id}"'.encode())
    return dataclasses.replace(outcome, id=task.id, analysis=analysis)


CANNED_SLEEP_S = 0.01


def run_phase(runs: int, profile: Path | None) -> None:
    """``brakelab run CAMPAIGN --out TMP --jobs 2 --keep-logs failed --no-report`` in this
    process with the workers' runs canned (:func:`canned_run`): the CLI's CPU per run."""
    import cProfile

    from brakelab.campaign import runner
    from brakelab.cli.main import app

    marks: dict[str, float] = {}
    run_campaign = runner.run_campaign

    def timed_run_campaign(*args, started=None, **kwargs):
        def timed_started(todo: int) -> None:
            marks["started"] = time.process_time()
            if started is not None:
                started(todo)
        try:
            return run_campaign(*args, started=timed_started, **kwargs)
        finally:
            marks["end"] = time.process_time()

    import concurrent.futures as cf

    threads: dict[str, float] = {}
    shutdown = cf.ProcessPoolExecutor.shutdown

    def timed_shutdown(self, *args, **kwargs):
        if not threads:  # the campaign's pool, at the end of the run phase: its threads still live
            threads.update(_thread_cpu())
            usage = resource.getrusage(resource.RUSAGE_SELF)
            threads["(user)"], threads["(sys)"] = usage.ru_utime, usage.ru_stime
        return shutdown(self, *args, **kwargs)

    cf.ProcessPoolExecutor.shutdown = timed_shutdown
    runner.run_campaign, runner.execute_run = timed_run_campaign, canned_run
    prof = cProfile.Profile(time.thread_time) if profile else None
    if prof is not None:
        os.register_at_fork(after_in_child=lambda: sys.setprofile(None))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mc.yaml"
        path.write_text(monte_carlo_campaign(runs))
        sys.argv = ["brakelab", "run", str(path), "--out", str(Path(tmp) / "out"), "--jobs", "2",
                    "--keep-logs", "failed", "--no-report"]
        start, cpu0 = time.perf_counter(), time.process_time()
        if prof is not None:
            prof.enable()
        try:
            app()
        except SystemExit:
            pass
        if prof is not None:
            prof.disable()
            prof.dump_stats(profile)
        wall = time.perf_counter() - start
    cpu = marks["end"] - marks["started"]
    print(f"{runs} runs canned ({CANNED_SLEEP_S * 1000:g} ms each): wall {wall:.1f} s, CLI CPU start "
          f"{marks['started'] - cpu0:.2f} s, runs {cpu:.2f} s ({1000 * cpu / runs:.3f} ms/run) "
          f"(load {os.getloadavg()[0]:.2f}); threads at the end (CPU s, since the start): "
          + ", ".join(f"{k} {v:.2f}" for k, v in threads.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--report-dir", type=Path)
    parser.add_argument("--end-to-end", type=int, metavar="N")
    parser.add_argument("--run-phase", type=int, metavar="N")
    parser.add_argument("--profile", type=Path, help="with --run-phase: the main thread's cProfile stats")
    args = parser.parse_args()
    if args.run_phase:
        run_phase(args.run_phase, args.profile)
    elif args.end_to_end:
        end_to_end(args.end_to_end)
    elif args.report_dir:
        report_figures(args.report_dir, args.rounds)
    else:
        plan_figures(args.runs, args.rounds)


if __name__ == "__main__":
    main()
