"""Where the bytes of a brakelab log go: per record type, per topic, and per truth precision.

One run of the issue-13 Monte Carlo (FS EBS stop of FENICE on a wet track at 43 km/h, pad
friction 0.42), simulated and written by :func:`brakelab.io.mcap_log.log_bytes`. Prints the bytes
of each MCAP record type in the file, the JSON of each topic (raw and zstd-1 compressed on its
own, which roughly apportions the chunks), the log's size with the ``/truth/...`` numbers at 6
to 12 significant digits (sensor and control topics stay at 12), and the projection for the
kept logs of a 10,000-run campaign with ``--keep-logs failed`` (1,813 logs kept).
Sizes are deterministic: no timing, no load dependence.

    python benchmarks/bench_log_size.py [--speed-kmh 43] [--surface wet]
"""

from __future__ import annotations

import argparse
import collections
import io
import struct
from unittest import mock

import zstandard
from mcap.reader import make_reader

from brakelab.io import mcap_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.recording import log_contents
from brakelab.simulation.scenario import Scenario

OPCODES = {1: "header", 2: "footer", 3: "schema", 4: "channel", 6: "chunk", 7: "message index", 8: "chunk index",
           11: "statistics", 12: "metadata", 13: "metadata index", 14: "summary offset", 15: "data end"}
KEPT_AT_10K = 1813  # logs kept by the 10,000-run Monte Carlo with --keep-logs failed


def records(data: bytes) -> tuple[collections.Counter, collections.Counter]:
    """Bytes and count of each record type of an MCAP file (its top level; chunks whole)."""
    size, count = collections.Counter(), collections.Counter()
    pos = 8
    while pos < len(data) - 8:
        opcode, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        size[OPCODES.get(opcode, str(opcode))] += 9 + length
        count[OPCODES.get(opcode, str(opcode))] += 1
        pos += 9 + length
    return size, count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed-kmh", type=float, default=43.0)
    parser.add_argument("--surface", default="wet")
    args = parser.parse_args()
    vehicle = load_vehicle("fenice")
    vehicle = vehicle.model_copy(update={"brakes": vehicle.brakes.model_copy(update={"pad_friction": 0.42})})
    result = simulate(vehicle, Scenario(manoeuvre="ebs", initial_speed_kmh=args.speed_kmh, surface=args.surface), seed=13)
    samples, metadata = log_contents(result, 13)
    data = mcap_log.log_bytes(samples, metadata)
    size, count = records(data)
    print(f"one log: FENICE EBS stop at {args.speed_kmh:g} km/h on {args.surface}, {len(data)} bytes "
          f"(truth at {mcap_log.TRUTH_SIGNIFICANT_DIGITS} significant digits)")
    for name, n in size.most_common():
        print(f"  {name:16s} {count[name]:5d} records {n:9d} B {100 * n / len(data):5.1f} %")
    per_topic = collections.defaultdict(list)
    for _schema, channel, message in make_reader(io.BytesIO(data)).iter_messages():
        per_topic[channel.topic].append(message.data)
    print(f"  {'topic':24s} {'messages':>8s} {'JSON B':>9s} {'zstd-1 B':>9s}")
    for topic, messages in per_topic.items():
        raw = b"".join(messages)
        print(f"  {topic:24s} {len(messages):8d} {len(raw):9d} {len(zstandard.ZstdCompressor(level=1).compress(raw)):9d}")
    print("truth precision (sensor and control topics at 12 digits):")
    print(f"  {'digits':>6s} {'log B':>9s} {'chunks B':>9s} {'10k kept MB':>11s}")
    for digits in (12, 10, 9, 8, 7, 6):
        with mock.patch.object(mcap_log, "TRUTH_SIGNIFICANT_DIGITS", digits):
            other = mcap_log.log_bytes(samples, metadata)
        print(f"  {digits:6d} {len(other):9d} {records(other)[0]['chunk']:9d} {KEPT_AT_10K * len(other) / 1e6:11.1f}")


if __name__ == "__main__":
    main()
