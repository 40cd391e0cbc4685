"""Damaged logs: a seeded corpus of damage types, each log read and analysed, outcomes counted.

The rule (docs/metrics.md, "Verdicts"; docs/log-format.md, "Damaged input"): a damaged log
gives exit 2 with a message (a ``BrakelabDataError``/``BrakelabInputError`` naming the file),
or a result that warns about the damage and is never ``pass`` where the undamaged log fails.

Base logs are simulated (EBS from 80 km/h, EBS from 60 km/h with GNSS, a demand stop from
50 km/h) and written by brakelab's writer, each in two forms: as written, with the data-section
CRC (filled in here if the writer left it at 0: the issue-10 writer fills it), and re-written
in 32 KiB chunks without it (an older writer or a foreign logger: damage in the data section
must be caught by the chunks' CRCs and the gap logic alone). Damage types:

- ``cut:<record>``: truncation inside a record of each kind (header, schema, channel,
  metadata, chunk, message index, data end, summary records, footer);
- ``chunk:drop|dup|swap``: a chunk (with its message indexes) dropped, repeated, or two swapped;
- ``flip:<region>``: 1-4 bit flips in the magic, header, schema, channel, metadata, a chunk's
  header or its data, the data end, the summary (indexes, statistics) or the footer;
- ``metadata:digit``: one digit of a number in the metadata record changed (valid JSON: the
  dangerous case, a rolling radius 0.203 -> 0.253 m);
- ``garbage``: random bytes appended.

Damage outside the chunks (``flip`` of header/schema/channel/metadata/data end, and
``metadata:digit``) is applied only to the logs with a data-section CRC: without it, nothing in
an MCAP file can tell a changed metadata digit or topic name from the original.

Criteria: for each judged metric of the undamaged log, ``max`` at 1 % below and ``min`` at 1 %
above its value (both fail on the undamaged log). Outcomes per damaged log:

- ``traceback``: an exception other than a brakelab input/data error;
- ``wrong pass``: a criterion that passes where the undamaged log fails it;
- ``silent wrong``: a metric more than 1 % off the undamaged value with no warning at all;
- ``exit 2``: a brakelab input/data error with a message naming the file;
- ``warned``: a result with warnings (metrics off by more than 1 % are then all flagged
  unavailable, or warned about);
- ``unaffected``: no warning, every metric within 1 % (damage that changes nothing read).

    python benchmarks/fuzz_logs.py [--count 1000] [--seed 10] [--show 5]
"""

from __future__ import annotations

import argparse
import io
import math
import random
import struct
import sys
import tempfile
import time
import zlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from brakelab.analysis.pipeline import AnalysisResult, analyse_log
from brakelab.criteria import Criterion
from brakelab.errors import BrakelabDataError, BrakelabInputError
from brakelab.io.log_reader import read_log
from brakelab.api import write_run_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario

MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")
JUDGED = ("initial_speed_kmh", "stopping_distance_m", "time_to_stop_s", "mean_decel_mps2", "mfdd_mps2",
          "peak_decel_mps2", "energy_absorbed_j", "reaction_time_s")
OFF = 0.01  # a metric more than 1 % off is wrong
SCENARIOS = (
    {"initial_speed_kmh": 80.0},
    {"initial_speed_kmh": 60.0, "gnss": True},
    {"manoeuvre": "demand", "initial_speed_kmh": 50.0},
)
FALLBACK_VEHICLE = load_vehicle("fenice")  # `brakelab analyse`'s default for logs without a vehicle
OUTCOMES = ("traceback", "wrong pass", "silent wrong", "exit 2", "warned", "unaffected")


# ---------------------------------------------------------------------------- base logs


def records(raw: bytes) -> list[tuple[int, int, int]]:
    """(opcode, start, length with its 9-byte head) of each top-level record of an intact log."""
    out, pos = [], len(MAGIC)
    while pos + 9 <= len(raw) - len(MAGIC):
        op, length = _HEAD.unpack_from(raw, pos)
        out.append((op, pos, 9 + length))
        pos += 9 + length
    return out


def with_data_crc(raw: bytes) -> bytes:
    """The log with its data-section CRC filled in (unchanged when the writer filled it)."""
    end = next(start for op, start, _ in records(raw) if op == Opcode.DATA_END)
    crc = zlib.crc32(raw[:end])
    written = struct.unpack_from("<I", raw, end + 9)[0]
    if written:
        assert written == crc, "the writer's data-section CRC does not match the data section"
        return raw
    return raw[: end + 9] + struct.pack("<I", crc) + raw[end + 13:]


def rewrite(raw: bytes, messages=None, **writer_options) -> bytes:
    """The same log re-written with other writer options (schemas, channels, metadata kept).
    ``messages``: a function of the log's ``(schema, channel, message)`` list, in file order,
    giving the list to write (e.g. shuffled, or with duplicates)."""
    reader = make_reader(io.BytesIO(raw))
    summary = reader.get_summary()
    metadata = list(reader.iter_metadata())
    found = list(reader.iter_messages(log_time_order=False))
    messages = found if messages is None else messages(found)
    out = io.BytesIO()
    writer = Writer(out, **writer_options)
    header = reader.get_header()
    writer.start(profile=header.profile, library=header.library)
    ids = {}
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        sid = writer.register_schema(schema.name, schema.encoding, schema.data)
        ids[channel.id] = writer.register_channel(channel.topic, channel.message_encoding, sid)
    for record in metadata:
        writer.add_metadata(record.name, record.metadata)
    for _schema, channel, message in messages:
        writer.add_message(ids[channel.id], message.log_time, message.data, message.publish_time, message.sequence)
    writer.finish()
    return out.getvalue()


@dataclass
class Base:
    name: str
    raw: bytes
    data_crc: bool
    reference: AnalysisResult
    criteria: dict[str, Criterion] = field(default_factory=dict)
    failing: set[str] = field(default_factory=set)  # criteria (by key) the undamaged log does not pass


def _criteria(result: AnalysisResult) -> dict[str, Criterion]:
    out = {}
    metrics = result.events[0].metrics
    for name in JUDGED:
        value = metrics.get(name)
        if isinstance(value, float) and math.isfinite(value) and value > 0:
            out[f"{name}<="] = (name, Criterion(max=value * (1 - OFF)))
            out[f"{name}>="] = (name, Criterion(min=value * (1 + OFF)))
    return out


def judge_criteria(result: AnalysisResult, criteria) -> dict[str, bool]:
    """Whether each criterion (key -> (metric, criterion)) passes on the first event."""
    from brakelab.criteria import evaluate_criteria

    if not result.events:
        return {key: False for key in criteria}
    ev = result.events[0]
    out = {}
    for key, (name, crit) in criteria.items():
        (verdict,) = evaluate_criteria({name: crit}, ev.metrics, ev.unavailable)
        out[key] = verdict.passed
    return out


def make_bases(folder: Path, scenarios=SCENARIOS) -> list[Base]:
    vehicle = load_vehicle("fenice")
    bases = []
    for k, values in enumerate(scenarios):
        path = write_run_log(simulate(vehicle, Scenario(**values), seed=k), folder / f"base{k}.mcap", seed=k)
        written = path.read_bytes()
        for data_crc, raw in ((True, with_data_crc(written)),
                              (False, rewrite(written, chunk_size=32 * 1024, compression=CompressionType.ZSTD))):
            name = f"base{k}{'' if data_crc else '-nocrc'}"
            p = folder / f"{name}.mcap"
            p.write_bytes(raw)
            log = read_log(p)
            assert not log.warnings, (name, log.warnings)
            reference = analyse_log(log)
            assert len(reference.events) == 1 and not reference.warnings, (name, reference.warnings)
            assert not reference.integrity, (name, reference.integrity)
            base = Base(name, raw, data_crc, reference)
            base.criteria = _criteria(reference)
            base.failing = {key for key, ok in judge_criteria(reference, base.criteria).items() if not ok}
            bases.append(base)
    return bases


# ---------------------------------------------------------------------------- damage


def _flip(raw: bytearray, start: int, length: int, rng: random.Random) -> None:
    for _ in range(rng.randint(1, 4)):
        at = start + rng.randrange(max(length, 1))
        raw[at] ^= 1 << rng.randrange(8)


def _groups(recs) -> list[tuple[int, int]]:
    """(start, end) of each chunk with its message index records."""
    out = []
    for i, (op, start, length) in enumerate(recs):
        if op == Opcode.CHUNK:
            end = start + length
            j = i + 1
            while j < len(recs) and recs[j][0] == Opcode.MESSAGE_INDEX:
                end = recs[j][1] + recs[j][2]
                j += 1
            out.append((start, end))
    return out


_DATA_KINDS = ("cut", "chunk:drop", "chunk:dup", "chunk:swap", "flip:chunk-data", "flip:chunk-header",
               "flip:summary", "flip:footer", "flip:magic", "garbage")
_OUTSIDE_KINDS = ("flip:header", "flip:schema", "flip:channel", "flip:metadata", "flip:data-end", "metadata:digit")


def damage(raw: bytes, kind: str, rng: random.Random) -> tuple[bytes, str]:
    """``raw`` with one damage of ``kind``: (bytes, what was done)."""
    recs = records(raw)
    out = bytearray(raw)
    by_op: dict[int, list[tuple[int, int, int]]] = {}
    for rec in recs:
        by_op.setdefault(rec[0], []).append(rec)
    if kind == "cut":
        op = rng.choice(sorted(by_op))
        _, start, length = rng.choice(by_op[op])
        at = start + rng.randrange(length)
        return raw[:at], f"cut inside a {Opcode(op).name.lower()} record at byte {at}"
    if kind.startswith("chunk:"):
        groups = _groups(recs)
        i = rng.randrange(len(groups))
        a, b = groups[i]
        if kind == "chunk:drop":
            return raw[:a] + raw[b:], f"chunk {i} of {len(groups)} dropped"
        if kind == "chunk:dup":
            j = rng.randrange(i, len(groups))
            at = groups[j][1]
            return raw[:at] + raw[a:b] + raw[at:], f"chunk {i} of {len(groups)} repeated after chunk {j}"
        j = rng.choice([k for k in range(len(groups)) if k != i])
        (a, b), (c, d) = sorted((groups[i], groups[j]))
        return raw[:a] + raw[c:d] + raw[b:c] + raw[a:b] + raw[d:], f"chunks {i} and {j} swapped"
    if kind == "garbage":
        n = rng.randint(1, 4096)
        return raw + rng.randbytes(n), f"{n} random bytes appended"
    if kind == "metadata:digit":
        _, start, length = by_op[Opcode.METADATA][0]
        body = raw[start:start + length]
        digits = [k for k in range(len(body) - 1) if chr(body[k]).isdigit() and body[k - 1:k] in b".0123456789"]
        at = start + rng.choice(digits)
        new = rng.choice([d for d in b"0123456789" if d != raw[at]])
        out[at] = new
        return bytes(out), f"metadata digit at byte {at} {chr(raw[at])} -> {chr(new)}"
    region = kind.split(":", 1)[1]
    if region == "magic":
        start, length = rng.choice(((0, len(MAGIC)), (len(raw) - len(MAGIC), len(MAGIC))))
    elif region in ("chunk-data", "chunk-header"):
        _, start, length = rng.choice(by_op[Opcode.CHUNK])
        # head, start/end time, uncompressed size and CRC, compression (string), records length
        fields = 9 + 28 + 4 + struct.unpack_from("<I", raw, start + 9 + 28)[0] + 8
        start, length = (start + fields, length - fields) if region == "chunk-data" else (start, fields)
    elif region == "summary":
        data_end = by_op[Opcode.DATA_END][0]
        start = data_end[1] + data_end[2]
        length = by_op[Opcode.FOOTER][0][1] - start
    else:
        op = {"header": Opcode.HEADER, "schema": Opcode.SCHEMA, "channel": Opcode.CHANNEL,
              "metadata": Opcode.METADATA, "data-end": Opcode.DATA_END, "footer": Opcode.FOOTER}[region]
        _, start, length = rng.choice(by_op[op])
    _flip(out, start, length, rng)
    return bytes(out), f"bits flipped in the {region} (bytes {start}-{start + length})"


def corpus(bases: list[Base], count: int, seed: int):
    """``count`` damaged logs: (case, base, kind, what, bytes), deterministic for a seed."""
    for case in range(count):
        rng = random.Random(f"{seed}:{case}")
        base = bases[case % len(bases)]
        kinds = _DATA_KINDS + (_OUTSIDE_KINDS if base.data_crc else ())
        kind = kinds[case // len(bases) % len(kinds)] if case < len(bases) * len(kinds) else rng.choice(kinds)
        raw, what = damage(base.raw, kind, rng)
        yield case, base, kind, what, raw


# ---------------------------------------------------------------------------- judging


@dataclass
class Outcome:
    case: int
    base: str
    kind: str
    what: str
    outcome: str
    detail: str = ""
    off: list[str] = field(default_factory=list)  # metrics still given but more than 1 % off (warned or not)


def judge(base: Base, raw: bytes, path: Path, case: int, kind: str, what: str) -> Outcome:
    path.write_bytes(raw)
    out = Outcome(case, base.name, kind, what, "")
    try:
        log = read_log(path)
        # as `brakelab analyse` does: the log's own vehicle, else the default one
        result = analyse_log(log, None if log.metadata.get("vehicle") else FALLBACK_VEHICLE)
    except (BrakelabDataError, BrakelabInputError) as exc:
        text = str(exc)
        out.outcome, out.detail = ("exit 2", text) if text and str(path) in text else ("traceback", f"bad message: {text}")
        return out
    except Exception as exc:  # noqa: BLE001 - what the benchmark counts
        out.outcome, out.detail = "traceback", f"{type(exc).__name__}: {exc}"
        return out
    passed = judge_criteria(result, base.criteria)
    wrong = sorted(key for key in base.failing if passed[key])
    warned = bool(result.warnings) or any(getattr(e, "damage", None) or e.notes != base.reference.events[0].notes
                                          for e in result.events)
    off = []
    if result.events:
        ref, got = base.reference.events[0].metrics, result.events[0].metrics
        for name in JUDGED:
            a, b = ref.get(name), got.get(name)
            if isinstance(a, float) and isinstance(b, float) and abs(b - a) > OFF * abs(a):
                off.append(f"{name} {b:.4g} (undamaged {a:.4g})")
    out.off = off
    if wrong:
        out.outcome, out.detail = "wrong pass", ", ".join(wrong) + "; " + ", ".join(off)
    elif off and not warned:
        out.outcome, out.detail = "silent wrong", ", ".join(off)
    elif warned:
        out.outcome, out.detail = "warned", (result.warnings or [""])[0][:160]
    else:
        out.outcome = "unaffected"
    return out


def run(count: int, seed: int, folder: Path, scenarios=SCENARIOS) -> tuple[list[Base], list[Outcome]]:
    bases = make_bases(folder, scenarios)
    outcomes = [judge(base, raw, folder / f"case{case % 4}.mcap", case, kind, what)
                for case, base, kind, what, raw in corpus(bases, count, seed)]
    return bases, outcomes


def table(outcomes: list[Outcome]) -> str:
    kinds = sorted({o.kind.split(":")[0] if o.kind.startswith("cut") else o.kind for o in outcomes})
    counts = Counter((o.kind, o.outcome) for o in outcomes)
    width = max(len(k) for k in kinds + ["damage"])
    lines = ["damage".ljust(width) + "".join(f"{c:>14}" for c in OUTCOMES)]
    for k in kinds:
        lines.append(k.ljust(width) + "".join(f"{counts[(k, c)]:>14}" for c in OUTCOMES))
    total = Counter(o.outcome for o in outcomes)
    lines.append("total".ljust(width) + "".join(f"{total[c]:>14}" for c in OUTCOMES))
    warned_off = sum(1 for o in outcomes if o.outcome == "warned" and o.off)
    lines.append(f"warned with a metric still given more than 1 % off: {warned_off} "
                 f"(the other warned results flag every such metric unavailable)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=1000, help="damaged logs")
    ap.add_argument("--seed", type=int, default=10)
    ap.add_argument("--show", type=int, default=5, help="list this many cases of each bad outcome")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        bases, outcomes = run(args.count, args.seed, Path(tmp))
    print(f"{len(outcomes)} damaged logs from {len(bases)} base logs (seed {args.seed}), "
          f"{time.perf_counter() - t0:.0f} s")
    print(table(outcomes))
    bad = [o for o in outcomes if o.outcome in ("traceback", "wrong pass", "silent wrong")]
    for name in ("traceback", "wrong pass", "silent wrong"):
        for o in [o for o in bad if o.outcome == name][: args.show]:
            print(f"{name}: case {o.case} {o.base} {o.kind} ({o.what}): {o.detail}")
    for o in [o for o in outcomes if o.outcome == "warned" and o.off][: args.show]:
        print(f"warned, off: case {o.case} {o.base} {o.kind} ({o.what}): {', '.join(o.off)}; {o.detail}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
