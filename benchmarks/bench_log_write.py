"""Log writing, old and new side by side: one simulated FENICE stop written as an MCAP log.

"old" is a frozen copy (below) of the writer as it was before the speed-up: the printf
encoder and one ``mcap.Writer.add_message`` call per message (zstd level 3, 256 KiB chunks).
"new" is :func:`brakelab.api.write_run_log` (sensor sampling + :func:`brakelab.io.mcap_log.write_log`).
Both run in the same process, interleaved, on the same run; both include sensor sampling, as
the old ``write_log`` did. Prints the best and median of ``--repeat`` runs [ms], the ratio
old/new (target >= 3), messages/s, bytes per log and the projection for a 100-run campaign;
also the writer alone (samples given) and the new writer's stages.

    python benchmarks/bench_log_write.py [--repeat 20] [--speed-kmh 80] [--gnss]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from itertools import chain
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from brakelab import __version__
from brakelab.api import write_run_log
from brakelab.io import mcap_log
from brakelab.io.log_schema import ALL_TOPICS, METADATA_NAME, PROFILE, Topic
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.recording import log_contents, log_metadata
from brakelab.simulation.scenario import Scenario

# ---------------------------------------------------------------------------- frozen old writer
# A copy of brakelab/io/mcap_log.py's encoder and writer before the speed-up (format version 1:
# nulls for NaN, ["number", "null"] schemas, epoch 0). Not maintained: it is the baseline.

_OLD_CHUNK_SIZE_BYTES = 256 * 1024
_OLD_NUMBER_FORMAT = "%.12g"
_OLD_TIME_FORMAT = "%.15g"


def _old_dumps(obj) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def _old_json_schema(topic: Topic) -> dict:
    props: dict = {"t_s": {"type": "number", "description": "time of validity from the log epoch [s]"}}
    for f in topic.fields:
        desc = f"{f.description} [{f.unit}]"
        if f.kind == "number":
            props[f.name] = {"type": ["number", "null"], "description": desc}
        elif f.kind == "boolean":
            props[f.name] = {"type": "boolean", "description": f.description}
        elif f.kind == "string":
            props[f.name] = {"type": "string", "description": f.description}
        else:
            n = 4 if f.kind == "array4" else 2
            props[f.name] = {
                "type": "array", "items": {"type": ["number", "null"]}, "minItems": n, "maxItems": n, "description": desc,
            }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema", "title": topic.name,
        "description": topic.description, "type": "object", "properties": props, "required": list(props),
        "additionalProperties": False,
    }


def _old_numbers(values: np.ndarray, where: str) -> tuple[list, str]:
    values = np.asarray(values, dtype=float) + 0.0  # -0.0 -> 0.0
    if np.isinf(values).any():
        raise ValueError(f"{where}: infinite value, a log cannot hold it")
    if np.isnan(values).any():
        return ["null" if v != v else _OLD_NUMBER_FORMAT % v for v in values.tolist()], "%s"
    return values.tolist(), _OLD_NUMBER_FORMAT


def old_encode_topic(topic: Topic, data: dict[str, np.ndarray]) -> list[bytes]:
    columns = [np.asarray(data["t_s"], dtype=float).tolist()]
    parts = [f'{json.dumps("t_s")}:{_OLD_TIME_FORMAT}']
    for f in topic.fields:
        where = f"{topic.name}.{f.name}"
        values = data[f.name]
        key = json.dumps(f.name)
        if f.kind == "number":
            column, slot = _old_numbers(values, where)
            columns.append(column)
            parts.append(f"{key}:{slot}")
        elif f.kind == "boolean":
            columns.append(["true" if v else "false" for v in np.asarray(values, dtype=bool).tolist()])
            parts.append(f"{key}:%s")
        elif f.kind == "string":
            columns.append(list(map(json.dumps, np.asarray(values, dtype=str).tolist())))
            parts.append(f"{key}:%s")
        else:
            slots = []
            for j in range(values.shape[1]):
                column, slot = _old_numbers(values[:, j], where)
                columns.append(column)
                slots.append(slot)
            parts.append(f"{key}:[{','.join(slots)}]")
    rows = list(zip(*columns))
    text = "\n".join(["{" + ",".join(parts) + "}"] * len(rows)) % tuple(chain.from_iterable(rows))
    return text.encode().split(b"\n") if rows else []


def old_write(stream, samples, metadata) -> None:
    topics = [t for t in ALL_TOPICS if t.name in samples]
    writer = Writer(stream, chunk_size=_OLD_CHUNK_SIZE_BYTES, compression=CompressionType.ZSTD)
    writer.start(profile=PROFILE, library=f"brakelab/{__version__}")
    channel_ids = []
    for topic in topics:
        schema_id = writer.register_schema(
            name=mcap_log.schema_name(topic), encoding="jsonschema", data=_old_dumps(_old_json_schema(topic)).encode()
        )
        channel_ids.append(writer.register_channel(topic.name, "json", schema_id))
    writer.add_metadata(METADATA_NAME, metadata)

    payloads = [old_encode_topic(topic, samples[topic.name]) for topic in topics]
    times = [0 + np.rint(samples[topic.name]["t_s"] * 1e9).astype(np.int64) for topic in topics]
    all_times = np.concatenate(times)
    which = np.concatenate([np.full(len(t), i) for i, t in enumerate(times)])
    index = np.concatenate([np.arange(len(t)) for t in times])
    order = np.argsort(all_times, kind="stable")
    add = writer.add_message
    for t_ns, i, k in zip(all_times[order].tolist(), which[order].tolist(), index[order].tolist()):
        add(channel_ids[i], t_ns, payloads[i][k], t_ns, k)
    writer.finish()


def old_write_log(result, path: Path, seed: int) -> Path:
    """The old ``write_log(result, path, seed)``: sensor sampling, encoding, mcap.Writer."""
    samples, _meta = log_contents(result, seed)
    with open(path, "wb") as stream:
        old_write(stream, samples, log_metadata(result, seed))
    return path


# ---------------------------------------------------------------------------- timing


def timed(cases: dict, repeat: int) -> dict[str, tuple[float, float, float]]:
    """(best, median) wall time and best CPU time of this process [ms] of each case, the cases
    interleaved round by round (the CPU time is the steadier figure on a shared machine)."""
    wall: dict[str, list[float]] = {name: [] for name in cases}
    cpu: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(repeat):
        for name, fn in cases.items():
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            cpu[name].append((time.process_time() - c0) * 1e3)
            wall[name].append((time.perf_counter() - t0) * 1e3)
    return {name: (min(wall[name]), statistics.median(wall[name]), min(cpu[name])) for name in cases}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--speed-kmh", type=float, default=80.0)
    ap.add_argument("--gnss", action="store_true")
    args = ap.parse_args()

    result = simulate(load_vehicle("fenice"), Scenario(initial_speed_kmh=args.speed_kmh, gnss=args.gnss), seed=0)
    duration = float(result.t_s[-1])
    samples, metadata = log_contents(result, 0)
    topics = [t for t in ALL_TOPICS if t.name in samples]
    messages = sum(len(d["t_s"]) for d in samples.values())
    with tempfile.TemporaryDirectory() as tmp:
        old_path, new_path = Path(tmp) / "old.mcap", Path(tmp) / "new.mcap"
        write_run_log(result, new_path, seed=0)  # compile / warm up
        old_write_log(result, old_path, seed=0)
        whole = timed({
            "old write_log": lambda: old_write_log(result, old_path, 0),
            "new write_run_log": lambda: write_run_log(result, new_path, 0),
        }, args.repeat)
        writer_only = timed({
            "old writer (samples given)": lambda: old_write(open(old_path, "wb"), samples, metadata),
            "new write_log (samples given)": lambda: mcap_log.write_log(new_path, samples, metadata),
        }, args.repeat)
        stages = timed({
            "  sample sensors+truth": lambda: log_contents(result, 0),
            "  encode JSON": lambda: [mcap_log.encode_topic(t, samples[t.name]) for t in topics],
            "  log_bytes (all)": lambda: mcap_log.log_bytes(samples, metadata),
        }, args.repeat)
        old_size, new_size = old_path.stat().st_size, new_path.stat().st_size

    print(f"FENICE stop from {args.speed_kmh:g} km/h: {duration:.3f} s simulated, {len(topics)} topics, "
          f"{messages} messages; zstd level {mcap_log.ZSTD_LEVEL}, {mcap_log.CHUNK_SIZE_BYTES // 1024} KiB chunks")
    print(f"{'stage':<32}{'best ms':>10}{'median ms':>11}{'best CPU ms':>13}")
    for rows in (whole, writer_only, stages):
        for name, (best, median, cpu) in rows.items():
            print(f"{name:<32}{best:>10.1f}{median:>11.1f}{cpu:>13.1f}")
    (ob, om, oc), (nb, nm, nc) = whole.values()
    (wob, wom, woc), (wnb, wnm, wnc) = writer_only.values()
    print(f"speed-up old/new, with sampling: {ob / nb:.1f}x (best wall), {om / nm:.1f}x (median wall), "
          f"{oc / nc:.1f}x (best CPU); writer alone: {wob / wnb:.1f}x, {wom / wnm:.1f}x, {woc / wnc:.1f}x  "
          "[target >= 3x]")
    print(f"bytes per log: old {old_size:,} ({old_size / 1024:.0f} KiB), new {new_size:,} ({new_size / 1024:.0f} KiB)")
    print(f"new: {messages / nb * 1e3:,.0f} messages/s (best), {nm / duration:.1f} ms per simulated s, "
          f"100-run campaign {nm * 100 / 1e3:.2f} s (old {om * 100 / 1e3:.2f} s, median)")


if __name__ == "__main__":
    main()
