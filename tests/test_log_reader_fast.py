"""The log reader's fast paths give the LogData of its general path, bit for bit.

Three fast paths (brakelab/io/log_reader.py): a chunk of message records only is located at once
(``_message_chain``, not record by record), clean chunks are decoded together (``_decode_json``
with batches, not chunk by chunk), and flat JSON messages are converted all fields at once
(``_Collector._rows``, not field by field). Each log here is read with the fast paths and with
all three switched off, and the two LogData compared: every array bit for bit, every warning,
damage record, topic entry and the metadata. The logs: brakelab's own (with and without
truth, from a file and from bytes), each damage type of the fuzz corpus on every base log,
logs re-written by the mcap writer (chunks with channel and schema records, unchunked,
lz4/uncompressed, in shuffled order, with duplicated messages), foreign JSON logs with missing
and odd values, the MCAP conformance files and the rosbag2 bags.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import io
import random
import re
import struct
import sys
from pathlib import Path

import numpy as np
import orjson
import pytest
from mcap.writer import CompressionType, Writer

import brakelab.io.log_reader as lr
from brakelab.errors import BrakelabDataError
from brakelab.io.mapping import load_mapping

_SPEC = importlib.util.spec_from_file_location(
    "fuzz_logs", Path(__file__).resolve().parents[1] / "benchmarks" / "fuzz_logs.py")
fuzz = importlib.util.module_from_spec(_SPEC)
sys.modules.setdefault("fuzz_logs", fuzz)
_SPEC.loader.exec_module(fuzz)

REPO = Path(__file__).resolve().parents[1]
FAST_SWITCHES = ("_FAST_CHUNKS", "_DEFER_CHUNKS", "_FAST_ROWS")


def _canon(log) -> dict:
    out = {}
    for f in dataclasses.fields(log):
        value = getattr(log, f.name)
        if f.name in ("signals", "truth"):
            value = {k: tuple((a.dtype.str, a.shape, a.tobytes()) for a in (s.t_s, s.values))
                     for k, s in value.items()}
        elif f.name == "damage":
            value = [repr(d) for d in value]
        out[f.name] = value
    return out


def _outcome(read):
    try:
        return _canon(read())
    except BrakelabDataError as exc:
        return ("BrakelabDataError", str(exc))


def both(monkeypatch, read):
    """(fast, general) outcome of ``read()``."""
    fast = _outcome(read)
    with monkeypatch.context() as m:
        for name in FAST_SWITCHES:
            m.setattr(lr, name, False)
        general = _outcome(read)
    return fast, general


def assert_same(monkeypatch, read, label):
    fast, general = both(monkeypatch, read)
    if fast != general:
        if isinstance(fast, dict) and isinstance(general, dict):
            fields = [k for k in fast if fast[k] != general[k]]
            raise AssertionError(f"{label}: the fast path differs in {fields}")
        raise AssertionError(f"{label}: {str(fast)[:300]} != {str(general)[:300]}")
    return fast


@pytest.fixture(scope="module")
def bases(tmp_path_factory):
    return fuzz.make_bases(tmp_path_factory.mktemp("bases"), (fuzz.SCENARIOS[1], fuzz.SCENARIOS[2]))


def test_sample_logs(monkeypatch):
    for path in sorted((REPO / "sample_logs").glob("*.mcap")):
        data = path.read_bytes()
        got = assert_same(monkeypatch, lambda: lr.read_log(path), path.name)
        assert got["signals"] and got["truth"] and not got["warnings"]
        for truth in (True, False):
            assert_same(monkeypatch, lambda: lr.read_log_bytes(data, path, truth=truth), f"{path.name} bytes")


def test_the_fast_paths_are_taken_on_brakelab_logs(monkeypatch):
    """Not a test that cannot fail: the fast paths must actually run on brakelab's own logs."""
    calls = {"chain": 0, "located": 0, "batched": 0, "rows": 0}
    chain, rows, decode = lr._message_chain, lr._Collector._rows, lr._decode_json

    def counting_chain(data):
        calls["chain"] += 1
        found = chain(data)
        calls["located"] += found is not None
        return found

    def counting_rows(self, plan, table):
        calls["rows"] += 1
        return rows(self, plan, table)

    def counting_decode(issues):
        inner = decode(issues)

        def run(payloads, batches=None):
            calls["batched"] += batches is not None
            return inner(payloads, batches)
        return run

    monkeypatch.setattr(lr, "_message_chain", counting_chain)
    monkeypatch.setattr(lr._Collector, "_rows", counting_rows)
    monkeypatch.setattr(lr, "_decode_json", counting_decode)
    lr.read_log(REPO / "sample_logs" / "quick_series_regen_60kmh.mcap")
    assert calls["chain"] > 1 and calls["located"] == calls["chain"]
    assert calls["batched"] > 0 and calls["rows"] > 0


def test_every_damage_type(monkeypatch, bases, tmp_path):
    count = 0
    for case, base, kind, what, raw in fuzz.corpus(bases, 2 * len(bases) * 16, 3):
        path = tmp_path / f"case{case}.mcap"
        path.write_bytes(raw)
        assert_same(monkeypatch, lambda: lr.read_log(path), f"case {case} {base.name} {kind} ({what})")
        assert_same(monkeypatch, lambda: lr.read_log_bytes(raw, path, truth=False), f"case {case} bytes")
        count += 1
    assert count == 2 * len(bases) * 16


def _flip_inside_chunks(raw: bytes, rng: random.Random, flips: int) -> bytes:
    out = bytearray(raw)
    for _ in range(flips):
        at = rng.randrange(len(out))
        out[at] ^= 1 << rng.randrange(8)
    return bytes(out)


@pytest.mark.parametrize("compression", [CompressionType.NONE, CompressionType.ZSTD, CompressionType.LZ4])
def test_rewritten_and_damaged(monkeypatch, bases, tmp_path, compression):
    """The mcap writer's chunks hold channel and schema records (the record loop), uncompressed
    chunks let bit flips reach the record framing (lengths, channel ids, log times)."""
    rng = random.Random(str(compression))
    for base in bases:
        for chunk_size in (2048, 1 << 20):
            raw = fuzz.rewrite(base.raw, chunk_size=chunk_size, compression=compression)
            for k in range(3):
                damaged = _flip_inside_chunks(raw, rng, k) if k else raw
                path = tmp_path / "rw.mcap"
                path.write_bytes(damaged)
                assert_same(monkeypatch, lambda: lr.read_log(path), f"{base.name} {chunk_size} {k} flips")


def _framing_flips(raw: bytes, rng: random.Random) -> bytes:
    """brakelab's own log with uncompressed chunks of message records only (fast chain), and
    bits flipped in the message records' framing: lengths, channel ids, sequence numbers, log times."""
    data = bytearray(fuzz.rewrite(raw, chunk_size=100_000, compression=CompressionType.NONE, use_statistics=False,
                                  repeat_channels=False, repeat_schemas=False))
    starts = [m.start() for m in re.finditer(rb"\x05", bytes(data))]
    for _ in range(rng.randint(1, 5)):
        at = rng.choice(starts) + rng.randrange(1, 31)  # inside a (probable) message record header
        if at < len(data):
            data[at] ^= 1 << rng.randrange(8)
    return bytes(data)


def test_message_framing_damage(monkeypatch, bases, tmp_path):
    rng = random.Random(4)
    chain, found = lr._message_chain, []
    monkeypatch.setattr(lr, "_message_chain", lambda data: found.append(chain(data)) or found[-1])
    for base in bases[:2]:
        for k in range(12):
            damaged = _framing_flips(base.raw, rng)
            path = tmp_path / "framing.mcap"
            path.write_bytes(damaged)
            assert_same(monkeypatch, lambda: lr.read_log(path), f"{base.name} framing {k}")
    # most chunks are located at once, the damaged ones by the loop
    assert sum(f is not None for f in found) > len(found) // 2 and any(f is None for f in found)


def test_duplicated_shuffled_and_unchunked(monkeypatch, bases, tmp_path):
    for base in bases:
        def duplicated_and_shuffled(messages, rng=random.Random(base.name)):
            messages = messages + rng.sample(messages, 40)
            rng.shuffle(messages)
            return messages

        for chunked in (True, False):
            raw = fuzz.rewrite(base.raw, duplicated_and_shuffled, chunk_size=30_000, use_chunking=chunked)
            path = tmp_path / "dup.mcap"
            path.write_bytes(raw)
            got = assert_same(monkeypatch, lambda: lr.read_log(path), f"{base.name} chunked={chunked}")
            assert any(t["duplicates"] for t in got["topics"]) and any(t["out_of_order"] for t in got["topics"])


def _json_log(path: Path, payloads: dict[str, list[bytes]], chunk_size: int) -> Path:
    """A brakelab-profile log of raw JSON payloads on brakelab's topics (t_s from the log time)."""
    out = io.BytesIO()
    writer = Writer(out, chunk_size=chunk_size, compression=CompressionType.ZSTD, repeat_channels=False,
                    repeat_schemas=False)
    writer.start(profile="brakelab", library="test")
    ids = {}
    for topic in payloads:
        sid = writer.register_schema("s" + topic, "jsonschema", b"{}")
        ids[topic] = writer.register_channel(topic, "json", sid)
    events = sorted((k, topic) for topic, items in payloads.items() for k in range(len(items)))
    for k, topic in events:
        writer.add_message(ids[topic], 10**9 + k * 10**7, payloads[topic][k], 10**9 + k * 10**7, k)
    writer.finish()
    path.write_bytes(out.getvalue())
    return path


def test_odd_json_values(monkeypatch, tmp_path):
    """Missing fields, null, booleans, numeric strings, lists, nested objects, braces in strings,
    fragments that only parse when joined, keys in another order, huge numbers."""
    rng = random.Random(7)
    odd = [b'"1.5"', b"null", b"true", b"false", b"[1,2]", b'{"x":1}', b"1e999", b"123456789012345678901234567890",
           b'"a{b}"', b"-0", b"0.1"]

    def wheel(k):
        fields = [b'"fl_radps":%d.25' % k, b'"fr_radps":%d.5' % k, b'"rl_radps":1', b'"rr_radps":2']
        roll = rng.random()
        if roll < 0.05:
            fields.pop(rng.randrange(4))
        elif roll < 0.12:
            i = rng.randrange(4)
            fields[i] = fields[i].split(b":")[0] + b":" + rng.choice(odd)
        elif roll < 0.15:
            rng.shuffle(fields)
        text = b'{"t_s":%d.01,' % k + b",".join(fields) + b"}"
        if roll > 0.985:
            text = text[: rng.randrange(1, len(text))]  # a fragment
        return text

    for trial in range(6):
        payloads = {"/sensors/wheel_speed": [wheel(k) for k in range(300)],
                    "/sensors/imu": [b'{"t_s":%d.01,"ax_mps2":-1.5,"az_mps2":9.8,"pitch_rate_radps":0}' % k
                                     for k in range(300)]}
        if trial == 0:  # fragments that join into objects across messages (and chunks)
            payloads["/sensors/wheel_speed"][10:12] = [b'{"t_s":1,"fl_radps":[{}', b'{}],"fr_radps":2}']
            payloads["/sensors/wheel_speed"][20:22] = [b'{"t_s":2,"fl_radps":"', b'"}']
        for chunk_size in (1500, 40_000):
            path = _json_log(tmp_path / f"odd{trial}.mcap", payloads, chunk_size)
            assert_same(monkeypatch, lambda: lr.read_log(path), f"odd values {trial} {chunk_size}")


def test_conformance_and_rosbag2_files(monkeypatch, shared_data):
    ros2 = load_mapping("ros2_driverless")
    files = sorted((shared_data / "mcap-conformance").rglob("*.mcap"))
    bags = sorted((shared_data / "rosbag2").rglob("*.mcap"))
    assert files and bags
    for path in files:
        assert_same(monkeypatch, lambda: lr.read_log(path), path.name)
    for path in bags:
        assert_same(monkeypatch, lambda: lr.read_log(path, ros2), f"{path} ros2")
        assert_same(monkeypatch, lambda: lr.read_log(path), f"{path} builtin")
    for folder in sorted({p.parent for p in bags}):
        assert_same(monkeypatch, lambda: lr.read_log(folder, ros2), f"{folder} as a bag")


# ---------------------------------------------------------------------------- the pieces


def _loop_records(data: bytes) -> list[tuple[int, int]]:
    pos, out = 0, []
    while pos + 9 <= len(data):
        op, length = struct.unpack_from("<BQ", data, pos)
        if op != 5 or length < 22 or pos + 9 + length > len(data):
            return []
        out.append((pos, pos + 9 + length))
        pos += 9 + length
    return out if pos == len(data) else []


def _message(channel: int, seq: int, log_time: int, payload: bytes) -> bytes:
    return struct.pack("<BQHIQQ", 5, 22 + len(payload), channel, seq, log_time, log_time) + payload


def test_message_chain_matches_the_record_loop():
    rng = random.Random(1)
    for trial in range(300):
        records = []
        for k in range(rng.randint(1, 60)):
            # header fields full of 5s (false record starts), payloads too (binary payloads)
            seq = rng.choice([5, 0x0505, 0x05050505, rng.randrange(1 << 32)])
            log_time = rng.choice([0x0505050505050505, 5, rng.randrange(1 << 64)])
            payload = bytes(rng.choice([5, 0, 123, 125, 34]) for _ in range(rng.randrange(0, 40)))
            records.append(_message(rng.choice([1, 5, 0x0505]), seq, log_time, payload))
        data = bytearray(b"".join(records))
        if trial % 3 == 1 and data:
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        if trial % 3 == 2:
            data += bytes([4]) + struct.pack("<Q", 3) + b"abc"  # a channel record (not a message)
        data = bytes(data)
        expected = _loop_records(data)
        got = lr._message_chain(data)
        if expected:
            assert got is not None, trial
            assert list(zip(got[0].tolist(), got[1].tolist())) == expected, trial
        else:
            assert got is None, trial


def test_sparse_flatnonzero_is_flatnonzero():
    """The chain's scan for opcode bytes (by 8-byte words) finds np.flatnonzero's indices, in its
    order and dtype, for any length (a partial last word) and density."""
    rng = np.random.default_rng(7)
    for n in [*range(0, 33), 1001, 4096, 262_177]:
        for density in (0.0, 0.002, 0.2, 1.0):
            mask = rng.random(n) < density
            got, expected = lr._sparse_flatnonzero(mask), np.flatnonzero(mask)
            assert got.dtype == expected.dtype and got.tolist() == expected.tolist(), (n, density)


def test_batched_json_decoding_is_chunk_by_chunk_decoding():
    rng = random.Random(2)
    pieces = [b'{"a":1}', b'{"a":[{}', b'{}]}', b'{"b":"', b'"}', b'{}', b'{"c":"}{"}', b"[1]", b"{", b"}",
              b'{"d":2},{"e":3}', b'{"t_s":0.5,"x":-1e-7}', b"{}garbage", b'{"f":{"g":1}}']
    for trial in range(500):
        batches = [rng.randint(1, 4) for _ in range(rng.randint(2, 4))]
        payloads = [rng.choice(pieces) for _ in range(sum(batches))]
        together, apart = lr._TopicIssues(), lr._TopicIssues()
        got = lr._decode_json(together)(payloads, batches)
        one, expected, start = lr._decode_json(apart), [], 0
        for size in batches:
            expected += one(payloads[start:start + size])
            start += size
        assert orjson.dumps(got) == orjson.dumps(expected), (payloads, batches)
        assert (together.failed, together.first_error) == (apart.failed, apart.first_error)


def test_flat_rows_convert_as_field_by_field():
    values = [1, 1.5, -0.0, True, False, None, "2.5", "nan", "inf", 10**30, "x", [1], {}, 1e308]
    rng = random.Random(3)
    for trial in range(200):
        rows = [(rng.choice(values), rng.choice(values)) for _ in range(rng.randint(1, 6))]
        try:
            table = np.fromiter((v for row in rows for v in row), np.float64, 2 * len(rows)).reshape(-1, 2)
        except lr._ROW_ERRORS:
            continue
        for j in range(2):
            column, ok = lr._numbers([row[j] for row in rows], np.float64)
            assert column.tobytes() == table[:, j].tobytes()
            assert np.array_equal(ok, np.isfinite(table[:, j]))
