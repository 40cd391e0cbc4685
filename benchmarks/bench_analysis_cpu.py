"""CPU time of the analysis of one campaign run, as the campaign worker does it (issue 13).

The runs of the issue's Monte Carlo (``bench_campaign.monte_carlo_campaign``: EBS stops from
38-44 km/h, dry and wet, pad friction and speed spread) are simulated and their logs encoded and
decoded once, as the worker does (:func:`brakelab.campaign.executors.execute_run`); then the
analysis of each (:func:`brakelab.report.runs.analyse_run`, the report's own, with the run's
criteria) is timed with ``time.process_time`` over ``--repeat`` passes, and the median pass is
printed in ms per run, with its main parts:

* ``speed filter``: :func:`~brakelab.analysis.estimation.estimate_speed`, and in it filterpy's
  own ``KalmanFilter.predict`` / ``update`` and ``rts_smoother``;
* ``friction``: :func:`~brakelab.analysis.friction.estimate_friction` (filterpy's ``update`` in
  blocks of 25 measurements), ``wheels``, ``resample`` and the rest.

Two processes: the campaign worker's analysis (``analyse_run``) with numba loaded (the
simulator's; the slip state then runs as its numba compilation, as in a campaign worker), and
``brakelab analyse``'s (``analyse_log``) in a process without numba (the plain-float path). The
parts are timed by wrapping those functions, which adds a little.

    python benchmarks/bench_analysis_cpu.py [--runs 40] [--repeat 5]

Compare branches by running it on each, interleaved (the machine's load moves the figures).
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import json
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def make_logs(runs: int, folder: Path) -> Path:
    """Simulate the Monte Carlo's first ``runs`` runs and keep (entry, log bytes) of each."""
    sys.path.insert(0, str(HERE))
    from bench_campaign import monte_carlo_campaign

    import brakelab.campaign.runner as runner
    from brakelab.campaign.expand import plan_campaign
    from brakelab.io.mcap_log import log_bytes
    from brakelab.simulation.engine import simulate
    from brakelab.simulation.recording import log_contents

    spec = folder / "mc.yaml"
    spec.write_text(monte_carlo_campaign(runs))
    items = []
    for run in plan_campaign(spec).runs[:runs]:
        e = runner._entry(run)
        meta = {k: e[k] for k in ("id", "case", "parameters", "seed", "criteria")}
        samples, metadata = log_contents(simulate(run.vehicle, run.scenario, seed=run.seed), run.seed)
        items.append((run.id, meta, log_bytes(samples, metadata)))
    out = folder / "logs.pkl"
    out.write_bytes(pickle.dumps(items))
    return out


def measure(logs_file: Path, repeat: int, worker: bool) -> dict[str, float]:
    """ms per run of the analysis and its parts (median pass of ``repeat``): the worker's
    (``analyse_run``, the report's, with the run's criteria), or ``brakelab analyse``'s
    (``analyse_log``, the CLI's; the report's modules load numba through the log writer)."""
    import brakelab.analysis.estimation as estimation
    import brakelab.analysis.kalman as kalman
    import brakelab.analysis.pipeline as pipeline
    from brakelab.io.log_reader import read_log_bytes
    from brakelab.io.manifest_check import run_log_path

    if worker:
        from brakelab.report.runs import analyse_run
    else:
        def analyse_run(out_dir, entry, log):
            return pipeline.analyse_log(log)

    out_dir = logs_file.parent
    logs = []
    for run_id, meta, data in pickle.loads(logs_file.read_bytes()):
        rel = f"runs/{run_id}.mcap"
        entry = {**meta, "status": "done", "error": None, "log": rel, "log_sha256": hashlib.sha256(data).hexdigest()}
        logs.append((entry, read_log_bytes(data, run_log_path(out_dir, rel), truth=False)))

    spent: dict[str, float] = collections.defaultdict(float)

    def timed(owner, name: str, part: str) -> None:
        fn = getattr(owner, name)

        def wrapper(*args, **kwargs):
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[part] += time.process_time() - t0
        setattr(owner, name, wrapper)

    timed(pipeline, "estimate_speed", "speed filter")
    timed(kalman.KalmanFilter, "predict", "  filterpy predict")
    timed(kalman.KalmanFilter, "update", "  filterpy update (both filters)")
    timed(kalman.KalmanFilter, "rts_smoother", "  filterpy rts_smoother")
    if hasattr(estimation, "rts_smoother"):  # (a branch that calls the module's function)
        timed(estimation, "rts_smoother", "  filterpy rts_smoother")
    timed(pipeline, "estimate_friction", "friction")
    timed(pipeline, "wheel_estimate", "wheels")
    timed(pipeline, "resample", "resample")

    analyse_run(out_dir, *logs[0])  # first-call costs (numba's cache load) out of the timing
    passes = []
    for _ in range(repeat):
        spent.clear()
        t0 = time.process_time()
        for entry, log in logs:
            analyse_run(out_dir, entry, log)
        total = time.process_time() - t0
        passes.append((total, {k: 1000.0 * v / len(logs) for k, v in spent.items()}))
    passes.sort(key=lambda p: p[0])
    total, parts = passes[len(passes) // 2]
    return {"analysis": 1000.0 * total / len(logs), **parts}


def _print(label: str, figures: dict[str, float]) -> None:
    print(f"{label}: analysis {figures['analysis']:.1f} ms CPU per run")
    shown = 0.0
    for name in ("speed filter", "  filterpy predict", "  filterpy update (both filters)", "  filterpy rts_smoother",
                 "friction", "wheels", "resample"):
        if name in figures:
            print(f"  {name:34s} {figures[name]:6.1f}")
            shown += figures[name] if not name.startswith("  ") else 0.0
    print(f"  {'rest':34s} {figures['analysis'] - shown:6.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--measure", help=argparse.SUPPRESS)  # (the child process: a logs file)
    args = ap.parse_args()
    if args.measure:
        figures = measure(Path(args.measure), args.repeat, worker=False)
        print(json.dumps({**figures, "numba loaded": "numba" in sys.modules}))
        return
    with tempfile.TemporaryDirectory() as tmp:
        logs = make_logs(args.runs, Path(tmp))  # (imports numba: the simulator)
        print(f"{args.runs} runs of the issue-13 Monte Carlo, median of {args.repeat} passes")
        _print("campaign worker (analyse_run, numba loaded)", measure(logs, args.repeat, worker=True))
        child = subprocess.run([sys.executable, __file__, "--measure", str(logs), "--repeat", str(args.repeat)],
                               capture_output=True, text=True, check=True)
        figures = json.loads(child.stdout.strip().splitlines()[-1])
        _print("brakelab analyse (analyse_log, " + ("numba loaded!)" if figures.pop("numba loaded") else "numba not loaded)"),
               figures)


if __name__ == "__main__":
    main()
