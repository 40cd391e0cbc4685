"""The log stages of a campaign run, CPU per run: sensor sampling, log encoding, log decoding.

The runs are the first ``--runs`` of the issue-13 Monte Carlo campaign (bench_campaign.py),
simulated once; then, ``--repeat`` times and interleaved, each stage over all runs, as the
campaign worker does them (:func:`brakelab.simulation.recording.log_contents`,
:func:`brakelab.io.mcap_log.log_bytes`, :func:`brakelab.io.log_reader.read_log_bytes` with
``truth=False``), and the decoding once more with the reader's fast paths switched off (its
general path: record by record, chunk by chunk, field by field). Prints the median CPU time
(``time.process_time``) per run [ms] of each. To compare with another checkout, run this script
there too (``PYTHONPATH=<checkout>``): the machine is shared, so interleave the two and repeat.

    python benchmarks/bench_log_stages.py [--runs 40] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_campaign import monte_carlo_campaign  # noqa: E402

import brakelab.io.log_reader as log_reader  # noqa: E402
from brakelab.campaign.expand import plan_campaign  # noqa: E402
from brakelab.io.mcap_log import log_bytes  # noqa: E402
from brakelab.simulation.engine import simulate  # noqa: E402
from brakelab.simulation.recording import log_contents  # noqa: E402

FAST_SWITCHES = ("_FAST_CHUNKS", "_DEFER_CHUNKS", "_FAST_ROWS")


def _general(fn):
    def run():
        saved = {name: getattr(log_reader, name) for name in FAST_SWITCHES if hasattr(log_reader, name)}
        for name in saved:
            setattr(log_reader, name, False)
        try:
            fn()
        finally:
            for name, value in saved.items():
                setattr(log_reader, name, value)
    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        campaign = Path(tmp) / "mc.yaml"
        campaign.write_text(monte_carlo_campaign(args.runs))
        runs = plan_campaign(campaign).runs[: args.runs]
    results = [(simulate(r.vehicle, r.scenario, seed=r.seed), r.seed) for r in runs]
    contents = [log_contents(result, seed) for result, seed in results]
    logs = [log_bytes(samples, metadata) for samples, metadata in contents]

    def decode():
        for data in logs:
            log_reader.read_log_bytes(data, "run.mcap", truth=False)

    stages = {
        "sampling (log_contents)": lambda: [log_contents(result, seed) for result, seed in results],
        "encoding (log_bytes)": lambda: [log_bytes(samples, metadata) for samples, metadata in contents],
        "decoding (read_log_bytes)": decode,
    }
    if any(hasattr(log_reader, name) for name in FAST_SWITCHES):
        stages["decoding, general path"] = _general(decode)
    decode()  # warm: numba's cache, lazy imports
    times: dict[str, list[float]] = {name: [] for name in stages}
    for _ in range(args.repeat):
        for name, fn in stages.items():
            start = time.process_time()
            fn()
            times[name].append((time.process_time() - start) * 1000 / len(runs))
    print(f"{len(runs)} runs, {sum(map(len, logs)) / len(logs) / 1024:.0f} KiB per log, median of {args.repeat}:")
    total = 0.0
    for name, values in times.items():
        median = statistics.median(values)
        if name != "decoding, general path":
            total += median
        print(f"  {name:28s} {median:6.2f} ms/run CPU")
    print(f"  {'sampling + encoding + decoding':28s} {total:6.2f} ms/run CPU")


if __name__ == "__main__":
    main()
