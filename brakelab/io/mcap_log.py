"""Write a brakelab MCAP log from logged samples, and read its metadata record.

The format is the contract of :mod:`brakelab.io.log_schema` and ``docs/log-format.md``:
profile ``brakelab``, one channel per topic, JSON messages (compact, deterministic) described by
JSON Schema with one type per field, a number that was not measured (NaN) left out of its
message, log time = publish time = ``LOG_EPOCH_NS + round(t_s * 1e9)``, messages in global
time order (equal times in topic order), zstd chunks of at most ``CHUNK_SIZE_BYTES`` (a chunk
is closed once it holds more), message indexes, a summary, and both CRCs filled in: each
chunk's, the data section's (Data End record) and the summary's (Footer record).

This module only writes what it is given: the caller samples the sensors (the simulation's
:mod:`brakelab.simulation.recording`, or a converter) and hands over ``samples`` (topic ->
``{"t_s": times [s], field: values}``, fields of :data:`~brakelab.io.log_schema.ALL_TOPICS`)
and the metadata record (string values).

Speed: the JSON of all messages is printed by one compiled pass over the rows (numbers with 12
significant digits, identical to ``"%.12g" % x``, 9 in the ``/truth/...`` topics, ``"%.9g" % x``:
digits are computed in floating point and the few values too close to a rounding tie for that to
be exact are printed by Python), and the
MCAP records are laid out with numpy, not one ``Writer.add_message`` call per message.
"""

from __future__ import annotations

import functools
import json
import math
import os
import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import (
    Channel, ChunkIndex, DataEnd, Footer, Header, Metadata, MetadataIndex, Schema, Statistics, SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

from brakelab import __version__
from brakelab.errors import BrakelabDataError, BrakelabInputError
from brakelab.io.log_schema import ALL_TOPICS, LOG_EPOCH_NS, METADATA_NAME, PROFILE, Topic, json_schema

CHUNK_SIZE_BYTES = 256 * 1024  # uncompressed; a chunk is closed as soon as it holds more
ZSTD_LEVEL = 1  # measured by benchmarks/bench_log_write.py: see docs/log-format.md
MESSAGE_ENCODING = "json"
SCHEMA_ENCODING = "jsonschema"
SIGNIFICANT_DIGITS = 12  # numbers in sensor and control messages: "%.12g"
TRUTH_SIGNIFICANT_DIGITS = 9  # numbers in /truth/... messages: "%.9g" (validation only; see docs/log-format.md)
_MAX_T_S = 1e9  # sample times [s from the epoch]: log times stay far inside int64 / uint64 ns

# metadata values that are JSON documents, and those that are integers / floats
_JSON_KEYS = ("vehicle", "scenario", "events", "truth_metrics")
_INT_KEYS = ("seed", "simulation_seed")
_FLOAT_KEYS = ("record_dt_s",)

Samples = Mapping[str, Mapping[str, np.ndarray]]


def schema_name(topic: Topic) -> str:
    """Schema name of a topic: ``/sensors/imu`` -> ``brakelab.sensors.imu``."""
    return "brakelab" + topic.name.replace("/", ".")


# ---------------------------------------------------------------------------- JSON of the rows

_P10 = np.array([10.0**k for k in range(23)])  # exact in binary64
_TENS = np.arange(100, dtype=np.int64) // 10  # digit pairs 00..99
_UNITS = np.arange(100, dtype=np.int64) % 10
_KIND_NUMBER, _KIND_ARRAY, _KIND_TOKEN = 0, 1, 2


@numba.njit(cache=True)
def _decimal(values, p10, digits):  # pragma: no cover - compiled
    """``digits`` significant decimal digits of each value: mantissa m in [10^(digits-1), 10^digits)
    and exponent.

    m = -1 for NaN, m = 0 for zero. ``exact`` is False where the product of the value and a
    power of ten lies within 1e-3 of a rounding tie (or out of the handled range): there the
    float product might round the other way than the exact decimal value, and the caller
    formats the value with Python.
    """
    n = values.size
    m = np.zeros(n, np.int64)
    e = np.zeros(n, np.int64)
    exact = np.ones(n, np.bool_)
    lo = np.int64(1)
    for _ in range(digits - 1):
        lo *= 10
    hi = lo * 10
    for i in range(n):
        v = values[i]
        if v != v:
            m[i] = -1
            continue
        a = abs(v)
        if a == 0.0:
            continue
        if a < 1e-30 or a > 1e30:
            exact[i] = False
            continue
        x = int(math.floor((math.frexp(a)[1] - 1) * 0.3010299956639812))  # log10(a), maybe 1 low
        done = False
        for _ in range(5):
            s = digits - 1 - x
            if s >= 0:
                p = a * p10[s] if s <= 22 else (a * p10[22]) * p10[s - 22]
            else:
                p = a / p10[-s]
            frac = p - math.floor(p)
            if abs(frac - 0.5) < 1e-3:
                break
            r = int(math.floor(p + 0.5))
            if r >= hi:
                x += 1
            elif r < lo:
                x -= 1
            else:
                m[i] = r
                e[i] = x
                done = True
                break
        if not done:
            exact[i] = False
    return m, e, exact


@numba.njit(cache=True)
def _put_digits(out, pos, value, scratch):  # pragma: no cover - compiled
    """Decimal digits of a non-negative integer (divisions by the constant 10 only)."""
    nd = 0
    while True:
        scratch[nd] = value % 10
        value //= 10
        nd += 1
        if value == 0:
            break
    for k in range(nd - 1, -1, -1):
        out[pos] = 48 + scratch[k]
        pos += 1
    return pos


@numba.njit(cache=True)
def _put_number(out, pos, neg, m, e, scratch, prec):  # pragma: no cover - compiled
    """``"%.<prec>g"`` of the value with decimal exponent ``e`` and mantissa ``m``: ``prec``
    significant digits scaled to 12 (``m`` in [1e11, 1e12), its last ``12 - prec`` digits 0)."""
    if m == 0:
        out[pos] = 48  # "0"
        return pos + 1
    if neg:
        out[pos] = 45  # "-"
        pos += 1
    u = np.uint64(m)  # unsigned: division without the sign corrections of Python's floor division
    hundred = np.uint64(100)
    for k in range(10, -1, -2):  # 12 digits, two at a time; scratch[0] the leading digit
        q = u % hundred
        u //= hundred
        scratch[k] = _TENS[q]
        scratch[k + 1] = _UNITS[q]
    nd = 12
    while scratch[nd - 1] == 0:
        nd -= 1
    if e < -4 or e >= prec:  # d.ddde+XX
        out[pos] = 48 + scratch[0]
        pos += 1
        if nd > 1:
            out[pos] = 46
            pos += 1
            for k in range(1, nd):
                out[pos] = 48 + scratch[k]
                pos += 1
        out[pos] = 101  # "e"
        out[pos + 1] = 45 if e < 0 else 43
        pos += 2
        x = -e if e < 0 else e
        if x < 10:
            out[pos] = 48
            pos += 1
        return _put_digits(out, pos, x, scratch)
    if e >= 0:  # integer part: e + 1 digits
        for k in range(e + 1):
            out[pos] = 48 + scratch[k] if k < nd else 48
            pos += 1
        if nd > e + 1:
            out[pos] = 46
            pos += 1
            for k in range(e + 1, nd):
                out[pos] = 48 + scratch[k]
                pos += 1
        return pos
    out[pos] = 48  # 0.000ddd
    out[pos + 1] = 46
    pos += 2
    for _ in range(-e - 1):
        out[pos] = 48
        pos += 1
    for k in range(nd):
        out[pos] = 48 + scratch[k]
        pos += 1
    return pos


@numba.njit(cache=True)
def _encode(msg_topic, msg_row, header, epoch, t_ns, t_base, neg, mant, expo, num_base, num_cols, precision, tokens,
            tok_base, tok_cols, kinds, cols, widths, f_start, keys, key_off, toks, tok_off, bound):  # pragma: no cover
    """Messages ``(msg_topic[k], msg_row[k])`` back to back: their JSON, each behind an MCAP
    Message record header (opcode 0x05, length, channel = topic + 1, sequence = row, log time =
    publish time = ``epoch + t_ns``) if ``header``; and the start of each (``starts[n]`` = end).

    Per topic p: row i's values are at ``num_base[p] + i * num_cols[p] + col`` of ``neg`` /
    ``mant`` / ``expo`` (mantissa -1: NaN, the field is left out, an array with any NaN
    element too), printed with ``precision[p]`` significant digits, and ``tok_base[p] + i *
    tok_cols[p] + col`` of ``tokens`` (indexes into the
    ``toks`` table); its fields are ``f_start[p]`` .. ``f_start[p + 1]``, each with its key
    ``,"<name>":`` in ``keys``.
    """
    n = msg_topic.size
    out = np.empty(bound, np.uint8)
    starts = np.empty(n + 1, np.int64)
    scratch = np.empty(24, np.int64)
    any_nan = False
    for j in range(mant.size):
        if mant[j] < 0:
            any_nan = True
            break
    pos = 0
    for k in range(n):
        p, i = msg_topic[k], msg_row[k]
        prec = precision[p]
        starts[k] = pos
        begin = pos
        if header:
            pos += 31
        body = pos
        for b, byte in enumerate((123, 34, 116, 95, 115, 34, 58)):  # {"t_s":
            out[pos + b] = byte
        pos += 7
        t = t_ns[t_base[p] + i]
        if t < 0:
            out[pos] = 45
            pos += 1
            t = -t
        pos = _put_digits(out, pos, t // 1_000_000_000, scratch)
        frac = t % 1_000_000_000
        if frac:
            out[pos] = 46
            pos += 1
            nd = 9
            while frac % 10 == 0:
                frac //= 10
                nd -= 1
            for d in range(nd - 1, -1, -1):
                scratch[d] = frac % 10
                frac //= 10
            for d in range(nd):
                out[pos] = 48 + scratch[d]
                pos += 1
        row = num_base[p] + i * num_cols[p]
        trow = tok_base[p] + i * tok_cols[p]
        for f in range(f_start[p], f_start[p + 1]):
            kind, c, w = kinds[f], cols[f], widths[f]
            if kind != 2 and any_nan:
                skip = False
                for j in range(row + c, row + c + w):
                    if mant[j] < 0:
                        skip = True
                if skip:
                    continue
            a, b = key_off[f], key_off[f + 1]
            out[pos:pos + b - a] = keys[a:b]
            pos += b - a
            if kind == 2:
                tk = tokens[trow + c]
                for b in range(tok_off[tk], tok_off[tk + 1]):
                    out[pos] = toks[b]
                    pos += 1
            elif kind == 0:
                j = row + c
                pos = _put_number(out, pos, neg[j], mant[j], expo[j], scratch, prec)
            else:
                out[pos] = 91  # "["
                pos += 1
                for j in range(row + c, row + c + w):
                    if j > row + c:
                        out[pos] = 44
                        pos += 1
                    pos = _put_number(out, pos, neg[j], mant[j], expo[j], scratch, prec)
                out[pos] = 93
                pos += 1
        out[pos] = 125  # "}"
        pos += 1
        if header:
            out[begin] = 5
            length = pos - body + 22
            for b in range(8):
                out[begin + 1 + b] = (length >> (8 * b)) & 0xFF
            ch = p + 1
            out[begin + 9] = ch & 0xFF
            out[begin + 10] = (ch >> 8) & 0xFF
            for b in range(4):
                out[begin + 11 + b] = (i >> (8 * b)) & 0xFF
            lt = epoch + t_ns[t_base[p] + i]
            for b in range(8):
                byte = (lt >> (8 * b)) & 0xFF
                out[begin + 15 + b] = byte  # log time
                out[begin + 23 + b] = byte  # publish time
    starts[n] = pos
    return out[:pos], starts


def _digits(values: np.ndarray, digits: int = SIGNIFICANT_DIGITS) -> tuple[np.ndarray, np.ndarray]:
    """(mantissa, exponent) of ``digits`` significant digits of each value, exactly as
    ``"%.<digits>g"`` rounds; the mantissa scaled to 12 digits (what :func:`_put_number` prints)."""
    m, e, exact = _decimal(values, _P10, digits)
    for i in np.flatnonzero(~exact).tolist():  # near a rounding tie: Python's correctly rounded printf
        mantissa, _, exponent = f"{abs(values[i]):.{digits - 1}e}".partition("e")
        m[i], e[i] = int(mantissa.replace(".", "")), int(exponent)
    if digits < 12:
        m = np.where(m > 0, m * 10 ** (12 - digits), m)
    return m, e


def significant_digits(topic: Topic) -> int:
    """Significant digits of the numbers of a topic's messages: 12 for sensor and control
    topics, :data:`TRUTH_SIGNIFICANT_DIGITS` for the ``/truth/...`` topics."""
    return TRUTH_SIGNIFICANT_DIGITS if topic.truth else SIGNIFICANT_DIGITS


_WIDTH = {"number": 1, "array4": 4, "array2": 2}


@dataclass(frozen=True)
class _Layout:
    """What :func:`_encode` needs of a topic that does not depend on the data."""

    keys: tuple[bytes, ...]  # ,"<field>": per field
    kinds: tuple[int, ...]
    cols: tuple[int, ...]  # first column in the topic's numbers or tokens
    widths: tuple[int, ...]
    numeric: tuple[tuple[str, int, int], ...]  # (field, first column, width)
    tokens: tuple[tuple[str, str], ...]  # (field, kind)
    columns: int  # numeric columns


@functools.lru_cache(maxsize=None)
def _layout(topic: Topic) -> _Layout:
    keys, kinds, cols, widths, numeric, tokens = [], [], [], [], [], []
    columns = 0
    for f in topic.fields:
        keys.append(b"," + json.dumps(f.name).encode() + b":")
        if f.kind in ("boolean", "string"):
            kinds.append(_KIND_TOKEN)
            cols.append(len(tokens))
            widths.append(1)
            tokens.append((f.name, f.kind))
        else:
            width = _WIDTH[f.kind]
            kinds.append(_KIND_NUMBER if f.kind == "number" else _KIND_ARRAY)
            cols.append(columns)
            widths.append(width)
            numeric.append((f.name, columns, width))
            columns += width
    return _Layout(tuple(keys), tuple(kinds), tuple(cols), tuple(widths), tuple(numeric), tuple(tokens), columns)


class _Rows:
    """The rows of several topics, flattened for :func:`_encode`."""

    def __init__(self, topics: list[Topic], samples: Samples) -> None:
        layouts = [_layout(t) for t in topics]
        self.counts = []
        for topic in topics:
            data = samples[topic.name]
            missing = [f.name for f in topic.fields if f.name not in data]
            if missing:
                raise ValueError(f"{topic.name}.{missing[0]}: missing from the samples")
            self.counts.append(len(data["t_s"]))
        num_base = np.cumsum([0] + [n * lay.columns for n, lay in zip(self.counts, layouts)])
        values = np.empty(int(num_base[-1]))
        t_parts, tok_parts, token_table = [], [], []
        bound = 0
        for topic, lay, n, base in zip(topics, layouts, self.counts, num_base.tolist()):
            data = samples[topic.name]
            t_s = np.asarray(data["t_s"], dtype=np.float64)
            if t_s.ndim != 1 or not np.isfinite(t_s).all() or (n and np.abs(t_s).max() > _MAX_T_S):
                raise ValueError(f"{topic.name}.t_s: sample times must be finite, within {_MAX_T_S:g} s of the "
                                 "epoch, one per sample")
            t_parts.append(np.rint(t_s * 1e9).astype(np.int64))
            matrix = values[base:base + n * lay.columns].reshape(n, lay.columns)
            for name, col, width in lay.numeric:
                column = np.asarray(data[name])
                if column.shape != ((n,) if width == 1 else (n, width)):
                    raise ValueError(f"{topic.name}.{name}: shape {column.shape} for {n} sample times")
                matrix[:, col:col + width] = column.reshape(n, width)
            if not np.isfinite(matrix).all() and np.isinf(matrix).any():
                name = next(name for name, col, width in lay.numeric if np.isinf(matrix[:, col:col + width]).any())
                raise ValueError(f"{topic.name}.{name}: infinite value, a log cannot hold it")
            tok = np.empty((n, len(lay.tokens)), np.int64)
            longest = 0
            for j, (name, kind) in enumerate(lay.tokens):
                column = np.asarray(data[name])
                if column.shape != (n,):
                    raise ValueError(f"{topic.name}.{name}: shape {column.shape} for {n} sample times")
                if kind == "boolean":
                    texts, index = ["false", "true"], column.astype(bool)
                else:
                    unique, index = np.unique(column.astype(str), return_inverse=True)
                    texts = [json.dumps(u) for u in unique.tolist()]
                tok[:, j] = index.reshape(n) + len(token_table)
                token_table.extend(t.encode() for t in texts)
                longest += max(map(len, texts), default=0)
            tok_parts.append(tok.reshape(-1))
            bound += n * (31 + 8 + 30 + sum(map(len, lay.keys)) + 26 * lay.columns + 2 * len(lay.keys) + longest)
        self.mant = np.empty(values.size, np.int64)
        self.expo = np.empty(values.size, np.int64)
        self.precision = np.array([significant_digits(t) for t in topics], np.int64)
        bounds = num_base.tolist()
        groups: list[list[int]] = []  # [start, end, digits] of consecutive topics with the same precision
        for base, end, digits in zip(bounds[:-1], bounds[1:], self.precision.tolist()):
            if groups and groups[-1][2] == digits and groups[-1][1] == base:
                groups[-1][1] = end
            else:
                groups.append([base, end, digits])
        for base, end, digits in groups:  # value by value: the same digits as topic by topic
            self.mant[base:end], self.expo[base:end] = _digits(values[base:end], digits)
        self.neg = values < 0
        self.t_ns = np.concatenate(t_parts) if t_parts else np.zeros(0, np.int64)
        self.t_base = np.cumsum([0] + self.counts).astype(np.int64)
        self.num_base = num_base[:-1].astype(np.int64)
        self.num_cols = np.array([lay.columns for lay in layouts], np.int64)
        self.tokens = np.concatenate(tok_parts) if tok_parts else np.zeros(0, np.int64)
        self.tok_base = np.cumsum([0] + [len(t) for t in tok_parts])[:-1].astype(np.int64)
        self.tok_cols = np.array([len(lay.tokens) for lay in layouts], np.int64)
        self.kinds = np.array([k for lay in layouts for k in lay.kinds], np.int64)
        self.cols = np.array([c for lay in layouts for c in lay.cols], np.int64)
        self.widths = np.array([w for lay in layouts for w in lay.widths], np.int64)
        self.f_start = np.cumsum([0] + [len(lay.kinds) for lay in layouts]).astype(np.int64)
        keys = [k for lay in layouts for k in lay.keys]
        self.keys = np.frombuffer(b"".join(keys) or b"\0", np.uint8)
        self.key_off = np.cumsum([0] + [len(k) for k in keys]).astype(np.int64)
        self.toks = np.frombuffer(b"".join(token_table) or b"\0", np.uint8)
        self.tok_off = np.cumsum([0] + [len(t) for t in token_table]).astype(np.int64)
        self.bound = max(bound, 1)

    def encode(self, msg_topic: np.ndarray, msg_row: np.ndarray, header: bool) -> tuple[np.ndarray, np.ndarray]:
        return _encode(
            msg_topic, msg_row, header, LOG_EPOCH_NS, self.t_ns, self.t_base, self.neg, self.mant, self.expo,
            self.num_base, self.num_cols, self.precision, self.tokens, self.tok_base, self.tok_cols, self.kinds,
            self.cols, self.widths, self.f_start, self.keys, self.key_off, self.toks, self.tok_off, self.bound,
        )


def encode_topic(topic: Topic, data: Mapping[str, np.ndarray]) -> list[bytes]:
    """The JSON messages of one topic, one per sample, keys in schema order.

    Compact JSON (no spaces); numbers as ``"%.12g"`` (``"%.9g"`` in a truth topic,
    :func:`significant_digits`); ``t_s`` as the log time to the
    nanosecond; a NaN number left out (an array with a NaN element left out as a whole);
    booleans and strings as JSON. Infinite values raise ValueError.
    """
    rows = _Rows([topic], {topic.name: data})
    n = rows.counts[0]
    text, starts = rows.encode(np.zeros(n, np.int64), np.arange(n, dtype=np.int64), False)
    raw = text.tobytes()
    bounds = starts.tolist()
    return [raw[a:b] for a, b in zip(bounds[:-1], bounds[1:])]


# ---------------------------------------------------------------------------- MCAP records


def _record(record) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


@functools.lru_cache(maxsize=None)
def _schema_record(topic: Topic, schema_id: int) -> bytes:
    data = json.dumps(json_schema(topic), separators=(",", ":"), allow_nan=False).encode()
    return _record(Schema(id=schema_id, name=schema_name(topic), encoding=SCHEMA_ENCODING, data=data))


@functools.lru_cache(maxsize=None)
def _channel_record(topic: Topic, channel_id: int) -> bytes:
    return _record(Channel(id=channel_id, topic=topic.name, message_encoding=MESSAGE_ENCODING, schema_id=channel_id,
                           metadata={}))


def _message_indexes(channels: np.ndarray, times: np.ndarray, offsets: np.ndarray) -> list[tuple[int, bytes]]:
    """MessageIndex records of one chunk (by channel id): (log time, offset in the chunk) pairs."""
    order = np.argsort(channels, kind="stable")
    ids = channels[order]
    pairs = np.empty((len(order), 2), dtype="<u8")
    pairs[:, 0] = times[order]
    pairs[:, 1] = offsets[order]
    body = pairs.tobytes()
    edges = [0, *(np.flatnonzero(np.diff(ids)) + 1).tolist(), len(ids)]
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        cid, part = int(ids[a]), body[16 * a:16 * b]
        out.append((cid, struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 2 + 4 + len(part), cid, len(part)) + part))
    return out


def log_bytes(samples: Samples, metadata: Mapping[str, str]) -> bytes:
    """The complete MCAP file of a brakelab log, as bytes.

    ``samples``: topic -> {"t_s": times [s], field: values}, for topics of ``ALL_TOPICS``
    (written in that order; missing topics are left out); ``metadata``: the ``brakelab``
    metadata record (string values). Raises ValueError for an unknown topic, a missing field,
    columns of different lengths or an infinite value.
    """
    known = {t.name for t in ALL_TOPICS}
    unknown = sorted(set(samples) - known)
    if unknown:
        raise ValueError(f"not topics of the brakelab log format: {', '.join(unknown)}")
    topics = [t for t in ALL_TOPICS if t.name in samples]
    parts: list[bytes] = [MCAP0_MAGIC, _record(Header(profile=PROFILE, library=f"brakelab/{__version__}"))]
    schemas = [_schema_record(topic, i) for i, topic in enumerate(topics, start=1)]
    channels = [_channel_record(topic, i) for i, topic in enumerate(topics, start=1)]
    parts += schemas + channels
    offset = sum(map(len, parts))
    meta = _record(Metadata(name=METADATA_NAME, metadata={str(k): str(v) for k, v in metadata.items()}))
    metadata_index = MetadataIndex(offset=offset, length=len(meta), name=METADATA_NAME)
    parts.append(meta)
    offset += len(meta)

    # all messages in one global time order (equal times in topic order), as Message records
    rows = _Rows(topics, samples)
    n = len(rows.t_ns)
    times = LOG_EPOCH_NS + rows.t_ns
    msg_topic = np.repeat(np.arange(len(topics), dtype=np.int64), rows.counts)
    order = np.argsort(times, kind="stable")  # topics are concatenated in topic order
    msg_row = np.arange(n, dtype=np.int64) - rows.t_base[msg_topic]
    records, record_off = rows.encode(msg_topic[order], msg_row[order], True)
    ordered_times, ordered_channels = times[order], msg_topic[order] + 1
    counts = rows.counts

    chunk_indexes = []
    compressor = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
    raw = memoryview(records)
    a = 0
    while a < n:
        b = min(int(np.searchsorted(record_off, record_off[a] + CHUNK_SIZE_BYTES, side="right")), n)
        chunk = raw[record_off[a]:record_off[b]]
        compressed = compressor.compress(chunk)
        t0, t1 = int(ordered_times[a:b].min()), int(ordered_times[a:b].max())
        head = struct.pack("<BQQQQI", Opcode.CHUNK, 8 + 8 + 8 + 4 + 4 + 4 + 8 + len(compressed), t0, t1,
                           len(chunk), zlib.crc32(chunk))
        head += struct.pack("<I", 4) + b"zstd" + struct.pack("<Q", len(compressed))
        chunk_start = offset
        parts += [head, compressed]
        offset += len(head) + len(compressed)
        index_offsets = {}
        index_start = offset
        for cid, index in _message_indexes(ordered_channels[a:b], ordered_times[a:b],
                                           record_off[a:b] - record_off[a]):
            index_offsets[cid] = offset
            parts.append(index)
            offset += len(index)
        chunk_indexes.append(ChunkIndex(
            message_start_time=t0, message_end_time=t1, chunk_start_offset=chunk_start,
            chunk_length=len(head) + len(compressed), message_index_offsets=index_offsets,
            message_index_length=offset - index_start, compression="zstd", compressed_size=len(compressed),
            uncompressed_size=len(chunk),
        ))
        a = b

    data_crc = 0
    for part in parts:
        data_crc = zlib.crc32(part, data_crc)
    parts.append(_record(DataEnd(data_section_crc=data_crc)))
    summary_start = offset + len(parts[-1])

    statistics = Statistics(
        message_count=n, schema_count=len(topics), channel_count=len(topics), attachment_count=0,
        metadata_count=1, chunk_count=len(chunk_indexes),
        message_start_time=int(times.min()) if n else 0, message_end_time=int(times.max()) if n else 0,
        channel_message_counts={i: c for i, c in enumerate(counts, start=1) if c},
    )
    groups = [
        (Opcode.SCHEMA, schemas),
        (Opcode.CHANNEL, channels),
        (Opcode.STATISTICS, [_record(statistics)]),
        (Opcode.CHUNK_INDEX, [_record(r) for r in chunk_indexes]),
        (Opcode.METADATA_INDEX, [_record(metadata_index)]),
    ]
    summary: list[bytes] = []
    position = summary_start
    offsets = []
    for opcode, group in groups:
        length = sum(map(len, group))
        offsets.append(SummaryOffset(group_opcode=opcode, group_start=position, group_length=length))
        summary += group
        position += length
    summary_offset_start = position
    summary += [_record(r) for r in offsets]
    summary_crc = 0
    for part in summary:
        summary_crc = zlib.crc32(part, summary_crc)
    summary_crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start), summary_crc)
    footer = Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=summary_crc)
    return b"".join(parts + summary + [_record(footer), MCAP0_MAGIC])


def write_log(path: str | Path, samples: Samples, metadata: Mapping[str, str]) -> Path:
    """Write the log of ``samples`` and ``metadata`` (see :func:`log_bytes`) at ``path``.

    The file is written to ``.<name>.tmp-<pid>`` beside ``path`` and renamed over it only after
    a complete write, so a failure leaves any earlier file at ``path`` untouched (the temporary
    file is removed). Returns the path.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise BrakelabInputError(
            "the log's directory does not exist", file=str(path), expected="an existing directory",
            found=str(path.parent),
        )
    return write_log_bytes(path, log_bytes(samples, metadata))


def write_log_bytes(path: str | Path, data: bytes) -> Path:
    """Write the bytes of a log (:func:`log_bytes`) at ``path`` as :func:`write_log` does
    (temporary file beside it, renamed over it once complete). Returns the path."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as stream:
            stream.write(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_log_metadata(path: str | Path) -> dict[str, Any]:
    """The brakelab metadata record of a log, decoded; {} for an MCAP log without one.

    JSON values (vehicle, scenario, events, truth_metrics) come back as Python data, seeds as
    int, ``record_dt_s`` as float, other keys as strings.
    """
    path = Path(path)
    if not path.is_file():
        raise BrakelabInputError("no such log file", file=str(path), expected="an MCAP file")
    try:
        with open(path, "rb") as stream:
            raw = next((dict(m.metadata) for m in make_reader(stream).iter_metadata() if m.name == METADATA_NAME), None)
    except (McapError, struct.error, EOFError, ValueError) as exc:
        raise BrakelabDataError(f"{path}: not a readable MCAP log ({exc})") from None
    if raw is None:
        return {}
    out: dict[str, Any] = dict(raw)
    try:
        for key in _JSON_KEYS:
            if key in raw:
                out[key] = json.loads(raw[key])
        for key in _INT_KEYS:
            if key in raw:
                out[key] = int(raw[key])
        for key in _FLOAT_KEYS:
            if key in raw:
                out[key] = float(raw[key])
    except ValueError as exc:
        raise BrakelabDataError(f"{path}: metadata record '{METADATA_NAME}' is damaged ({exc})") from None
    return out
