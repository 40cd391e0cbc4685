"""CPU per campaign run of each stage of the worker (issue 13), robust to a busy machine.

The stages of :func:`brakelab.campaign.executors.execute_run` on the issue's Monte Carlo
(``bench_campaign.monte_carlo_campaign``): ``simulate``, ``sample`` (sensor and truth sampling
and the metadata, ``log_contents``), ``encode`` (``log_bytes``), ``hash`` (the sha256 of the log
for the manifest), ``decode`` (``read_log_bytes`` of those bytes, as the worker calls it),
``analyse`` (the report's ``analyse_run``) and ``cache`` (``cache_record``), and the pickling of
the task and of the outcome (``pickle task``: dump in the parent plus load in the worker;
``pickle outcome``: the other way).

Each stage of each run is repeated ``--repeat`` times and the least CPU time
(``time.process_time``) of those is kept: on a machine shared with other work, interference only
ever adds time, so the minimum of a few repeats is close to the stage's own cost, where one pass
or a mean moves with the load. Printed: the sum over the runs of those minima, in ms per run.

    python benchmarks/bench_worker_stages.py [--runs 40] [--repeat 5]

Compare branches by running it from each tree, alternately.
"""

from __future__ import annotations

import argparse
import hashlib
import inspect
import pickle
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _least(fn, repeat: int):
    """(least CPU time of ``repeat`` calls of ``fn`` [s], its last result)."""
    best, result = float("inf"), None
    for _ in range(repeat):
        t0 = time.process_time()
        result = fn()
        best = min(best, time.process_time() - t0)
    return best, result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    sys.path.insert(0, str(HERE))
    from bench_campaign import monte_carlo_campaign

    import brakelab.campaign.executors as ex
    import brakelab.campaign.runner as runner
    from brakelab.campaign.expand import plan_campaign
    from brakelab.io.log_reader import read_log_bytes
    from brakelab.io.manifest import log_relpath
    from brakelab.io.manifest_check import run_log_path
    from brakelab.io.mcap_log import log_bytes
    from brakelab.report.runs import analyse_run, cache_record
    from brakelab.simulation.engine import simulate
    from brakelab.simulation.recording import log_contents

    ex.import_worker_modules()
    # the worker's call of the reader (a branch whose reader takes the digest it has: given it)
    takes_digest = "sha256" in inspect.signature(read_log_bytes).parameters
    spent: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = Path(tmp)
        spec = out_dir / "mc.yaml"
        spec.write_text(monte_carlo_campaign(args.runs + 1))
        tasks = []
        for run in plan_campaign(spec).runs[:args.runs + 1]:
            e = runner._entry(run)
            meta = {k: e[k] for k in ("id", "case", "parameters", "seed", "criteria")}
            tasks.append(ex.RunTask(run.id, run.vehicle, run.scenario, run.seed, str(out_dir), meta, "none"))
        ex.execute_run(tasks[0])  # first-call costs (numba's cache) out of the figures
        for task in tasks[1:]:
            def add(stage: str, fn):
                t, result = _least(fn, args.repeat)
                spent[stage] = spent.get(stage, 0.0) + t
                return result

            blob = add("pickle task", lambda: pickle.loads(pickle.dumps(task, protocol=pickle.HIGHEST_PROTOCOL)))
            result = add("simulate", lambda: simulate(blob.vehicle, blob.scenario, seed=blob.seed))
            samples, metadata = add("sample", lambda: log_contents(result, blob.seed))
            data = add("encode", lambda: log_bytes(samples, metadata))
            sha = add("hash", lambda: hashlib.sha256(data).hexdigest())
            rel = log_relpath(blob.id)
            entry = {**blob.entry, "status": "done", "error": None, "log": rel, "log_sha256": sha}
            path = run_log_path(out_dir, rel)
            extra = {"sha256": sha} if takes_digest else {}
            log = add("decode", lambda: read_log_bytes(data, path, truth=not ex._truth_finite(samples), **extra))
            run = add("analyse", lambda: analyse_run(out_dir, entry, log).result)
            record = add("cache", lambda: cache_record(entry, run))
            outcome = ex.RunOutcome(blob.id, "done", log_sha256=sha, analysis=record, passed=run.passed, log_kept=False)
            add("pickle outcome", lambda: pickle.loads(pickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL)))
    n = len(tasks) - 1
    print(f"{n} runs of the issue-13 Monte Carlo, least CPU of {args.repeat} repeats per run and stage (ms per run)")
    for stage, seconds in spent.items():
        print(f"  {stage:16s} {1000.0 * seconds / n:7.2f}")
    print(f"  {'total':16s} {1000.0 * sum(spent.values()) / n:7.2f}")


if __name__ == "__main__":
    main()
