"""Read MCAP logs into :class:`~brakelab.io.log_data.LogData`: brakelab's own or mapped.

A log is one ``.mcap`` file or a rosbag2 directory (``metadata.yaml`` and the ``.mcap`` files
it lists, or simply the ``.mcap`` files it holds). Without a mapping the built-in mapping of
brakelab's log format is used (:func:`brakelab.io.mapping.builtin_mapping`); a foreign log
needs a :class:`~brakelab.io.mapping.Mapping`. Message encodings: ``json`` and ``cdr`` with
``ros2msg`` schemas (decoded with mcap-ros2-support); channels in other encodings are counted
and reported, not decoded.

The file is read once, record by record, in file order: only the mapped fields of the mapped
topics are decoded (JSON in one ``orjson`` call per channel and chunk, or per channel and run of
clean chunks) and kept in growing numpy buffers, so memory grows with the data kept, not with
the log. Fast paths for brakelab's own chunks (message records only) and flat JSON messages give
the same LogData as the general path, bit for bit, and leave anything else to it
(``_message_chain``, ``_decode_json``, ``_Collector._rows``; tests/test_log_reader_fast.py). Chunks are decompressed
one at a time and their CRC is checked. A damaged file is salvaged and the damage reported in
``LogData.warnings`` (text) and ``LogData.damage`` (:class:`~brakelab.io.log_data.Damage`
records; docs/log-format.md, "Damaged input"): a truncated file (a logger that lost power: no
data end, footer or summary) up to its last complete record; a chunk whose CRC does not match
is skipped; the data-section CRC and the summary CRC are checked when the writer filled them
in (a data-section mismatch flags the metadata record's values). For every channel the
analysis reads, duplicated messages (same log time, sequence number and payload) are dropped,
messages out of log-time order are sorted, and gaps are found from the sequence numbers where
they count up by one, else from the sample period. A file that is not MCAP raises
:class:`~brakelab.errors.BrakelabDataError`.

Sample times [s]: the ``t_s`` field (brakelab logs, seconds from the log epoch), else the
message's log time or ``header.stamp`` (as the mapping says) from the earliest log time in
the log. Truth topics of brakelab logs go to ``LogData.truth`` (key ``"<topic>.<field>"``,
values in the unit of the field, shape (n,) or (n, 4) / (n, 2) for arrays), never to
``signals``.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import re
import struct
import zlib
from collections.abc import Callable
from itertools import chain
from dataclasses import dataclass, field
from operator import attrgetter, itemgetter
from pathlib import Path
from typing import TYPE_CHECKING, Any

import lz4.frame
import numpy as np
import orjson
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Header, Metadata, Schema

from brakelab.errors import BrakelabDataError, BrakelabInputError, did_you_mean
from brakelab.io.log_data import (CHUNK_LOST, CRC, DROPOUT, DUPLICATE, GAP, METADATA, OUT_OF_ORDER,
                                   QUANTITIES, RECORD, SUMMARY, TRUNCATED, Damage, LogData, Signal)
from brakelab.io.log_schema import METADATA_NAME, TRUTH_TOPICS, log_epoch_ns
from brakelab.io.mapping import Mapping, Select, builtin_mapping, format_field_path
from brakelab.lazy import lazy_module
from brakelab.median import median
from brakelab.units import to_si

if TYPE_CHECKING:
    from mcap_ros2.decoder import DecoderFactory

# Off the start-up path of `brakelab analyse` on brakelab's own logs (issue 12): the ROS 2 (CDR)
# decoder is made only for a channel that needs it, and YAML is read only for a rosbag2
# directory's metadata.yaml.
yaml = lazy_module("yaml")
mcap_ros2_decoder = lazy_module("mcap_ros2.decoder")

#: The MCAP magic bytes (the spec's ``0x89 MCAP0 \r\n``; equal to ``mcap.writer.MCAP0_MAGIC``,
#: which a test checks: importing the writer only for this constant cost 3 ms of start-up).
MCAP0_MAGIC = b"\x89MCAP0\r\n"

Progress = Callable[[int, int], None]  # (bytes read, total bytes)

_HEAD = struct.Struct("<BQ")  # record opcode, length
_MESSAGE = struct.Struct("<HIQ")  # channel id, sequence, log time; the payload starts at +22
_MESSAGE_FIXED_BYTES = 22
_FOOTER_BYTES = 9 + 20  # footer record: opcode, length, summary start, summary offset start, crc
_MAX_CHUNK_BYTES = 1 << 30  # an uncompressed chunk claiming more is damaged
_MAX_LOG_TIME_NS = (1 << 63) - 1  # log times are uint64 on disk; beyond int64 they are damage
_FLUSH_MESSAGES = 1 << 16  # unchunked files: decode pending messages this often
_PROGRESS_BYTES = 1 << 20
_RECORD_ERRORS = (McapError, struct.error, UnicodeDecodeError, ValueError, OverflowError)
_LOOKUP_ERRORS = (KeyError, IndexError, TypeError, AttributeError)
_MAX_LISTED_DAMAGE = 10
_KNOWN_OPCODES = {int(op) for op in Opcode}
_DEFER_CHUNKS = True  # clean chunks decoded together (tests compare with chunk by chunk)
_UNHASHED_BYTES = 1 << 18  # per channel: payloads kept for their CRCs until these many bytes (then hashed)
_FAST_ROWS = True  # flat JSON messages converted all fields at once (tests compare with field by field)
_ROW_ERRORS = (KeyError, IndexError, TypeError, ValueError, OverflowError)
# gap detection (docs/log-format.md, "Damaged input"): an interval between two messages of a
# channel longer than GAP_PERIODS sample periods plus JITTER_MADS median absolute deviations of
# its intervals (the jitter allowance) is a gap; where the channel's sequence numbers count up
# by one, only an interval that also skips sequence numbers is
GAP_PERIODS = 3.0
JITTER_MADS = 5.0
_MAX_LISTED_GAPS = 20  # per topic; further gaps are merged into one span


_MESSAGE_RECORD_BYTES = 9 + _MESSAGE_FIXED_BYTES  # opcode, length, channel, sequence, log and publish time
_FAST_CHUNKS = True  # chunks of message records only: located all at once (tests compare with the loop)
_CHAIN_ROUNDS = 8  # candidate record starts dropped in at most this many rounds, else the loop reads the chunk


def _sparse_flatnonzero(mask: np.ndarray) -> np.ndarray:
    """``np.flatnonzero(mask)`` of a long 1-D bool array that is mostly False (a chunk's bytes equal
    to an opcode): the 8-byte words holding a True found first, then the Trues within those words
    only (the same indices in the same order; a quarter of the time on a chunk's 260 kB)."""
    whole = mask.size - mask.size % 8
    words = np.flatnonzero(mask[:whole].view(np.uint64))
    inside = np.flatnonzero(mask[:whole].reshape(-1, 8)[words])
    found = words[inside >> 3] * 8 + (inside & 7)
    if whole == mask.size:
        return found
    return np.concatenate((found, np.flatnonzero(mask[whole:]) + whole))


def _message_chain(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """Where the records of a chunk start and end (byte offsets), when they are all well-formed
    message records (what brakelab's writer puts in a chunk); None otherwise (another record
    type, a message record too short, framing that does not end at the chunk's end: the
    record-by-record loop then reads the chunk, damage and all).

    Every record starts with its opcode, 0x05 for a message, so the record starts are among the
    bytes equal to 5 (the others lie in the records' binary fields). Each candidate's length
    field gives the next start; candidates that no kept candidate points to are dropped (the
    first record, at offset 0, is always kept) until only the records reached from offset 0
    are left, which must then run record after record to the chunk's end: exactly the records
    the loop walks, in the same order.
    """
    end = len(data)
    if end < _MESSAGE_RECORD_BYTES or data[0] != 5:
        return None
    candidates = _sparse_flatnonzero(np.frombuffer(data, np.uint8, end - _MESSAGE_RECORD_BYTES + 1) == 5)
    lengths = np.ndarray((end - 8,), "<u8", data, 1, (1,))[candidates]  # the u64 after each opcode
    nxt = candidates + 9 + np.minimum(lengths, end).astype(np.int64)
    n = candidates.size
    successor = np.searchsorted(candidates, nxt)  # n: at or past the end
    linked = (lengths >= _MESSAGE_FIXED_BYTES) & (nxt <= end)
    linked &= (nxt == end) | (candidates[np.minimum(successor, n - 1)] == nxt)
    keep = np.ones(n, dtype=bool)
    for _ in range(_CHAIN_ROUNDS):
        reached = np.zeros(n + 1, dtype=bool)
        reached[successor[keep & linked]] = True
        reached[0] = True
        kept = keep & reached[:n]
        if np.array_equal(kept, keep):
            break
        keep = kept
    else:
        return None
    starts, ends = candidates[keep], nxt[keep]
    if not linked[keep].all() or ends[-1] != end or not np.array_equal(starts[1:], ends[:-1]):
        return None
    return starts, ends


@functools.cache
def _builtin_mapping() -> Mapping:
    """:func:`~brakelab.io.mapping.builtin_mapping`, made once (a frozen model, validated on each call)."""
    return builtin_mapping()


class _Damage(Exception):
    """Framing broken inside a chunk: the rest of the chunk cannot be read."""


class _Growable:
    """A numpy array that grows by doubling (amortised O(1) appends of blocks)."""

    def __init__(self, dtype, width: int | None = None) -> None:
        self._shape = (width,) if width else ()
        self._data = np.empty((256, *self._shape), dtype=dtype)
        self._n = 0

    def extend(self, values: np.ndarray) -> None:
        need = self._n + len(values)
        if need > len(self._data):
            grown = np.empty((max(need, 2 * len(self._data)), *self._shape), dtype=self._data.dtype)
            grown[: self._n] = self._data[: self._n]
            self._data = grown
        self._data[self._n : need] = values
        self._n = need

    def array(self) -> np.ndarray:
        return self._data[: self._n].copy()


@dataclass
class _Target:
    """One quantity (or truth field) being collected from one topic."""

    key: str
    topic: str
    path: tuple[str | int, ...]
    time: str  # "log" | "header" | "t_s"
    unit: str | None = None  # None: values kept as logged (truth)
    scale: float = 1.0
    offset: float = 0.0
    width: int | None = None  # arrays (truth): 4 wheels or 2 axles
    truth: bool = False
    latency_s: float = 0.0  # the mapping's: the sample is the quantity this long before its stamp
    samples: int = 0
    missing: int = 0
    dropped: int = 0

    def __post_init__(self) -> None:
        self.t = _Growable(np.float64 if self.time == "t_s" else np.int64)
        self.v = _Growable(np.float64, self.width)

    def to_si(self, raw: np.ndarray) -> np.ndarray:
        if self.unit is None:
            return raw
        if self.scale != 1.0 or self.offset != 0.0:
            raw = raw * self.scale + self.offset
        return to_si(raw, self.unit)


@dataclass
class _TopicStats:
    name: str
    schema: str
    schema_encoding: str
    message_encoding: str
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    # messages of a channel the analysis reads, in file order (for duplicates, order and gaps)
    quantities: tuple[str, ...] = ()
    times: _Growable | None = None  # log time [ns]
    seqs: _Growable | None = None  # sequence number
    crcs: _Growable | None = None  # CRC-32 of the payload (of the messages before those in unhashed)
    # payloads whose CRC is not computed yet: the CRCs only serve to find duplicates, which a channel in
    # strict log-time order cannot have; computed once needed, or once these hold _UNHASHED_BYTES
    unhashed: list[list[bytes]] = field(default_factory=list)
    unhashed_bytes: int = 0
    duplicates: int = 0
    out_of_order: int = 0
    gaps: int = 0

    def track(self, quantities: tuple[str, ...]) -> None:
        if self.times is None:
            self.quantities = quantities
            self.times, self.seqs, self.crcs = (_Growable(np.int64) for _ in range(3))

    def record(self, log_times: np.ndarray, seqs: np.ndarray, payloads: list[bytes]) -> None:
        self.times.extend(log_times)
        self.seqs.extend(seqs.astype(np.int64))
        self.unhashed.append(list(payloads))
        self.unhashed_bytes += sum(map(len, payloads))
        if self.unhashed_bytes > _UNHASHED_BYTES:
            self.hash()

    def hash(self) -> None:
        """The CRCs of the payloads not hashed yet."""
        for payloads in self.unhashed:
            self.crcs.extend(np.fromiter(map(zlib.crc32, payloads), dtype=np.int64, count=len(payloads)))
        self.unhashed, self.unhashed_bytes = [], 0


@dataclass
class _TopicIssues:
    """Per topic: messages that could not be decoded (counted, first error kept)."""

    failed: int = 0
    first_error: str = ""

    def fail(self, exc: BaseException) -> None:
        if not self.failed:
            self.first_error = f"{type(exc).__name__}: {exc}"[:200]
        self.failed += 1


@dataclass
class _Channel:
    stats: _TopicStats
    decode: Callable[[list[bytes], list[int] | None], list] | None = None  # None: counted, not decoded
    json: bool = False  # decoded as JSON
    getters: list[tuple[_Target, Callable]] = field(default_factory=list)
    t_getter: Callable | None = None
    stamp_getter: Callable | None = None
    # the fast path of flat JSON messages (all targets plain top-level numbers timed by t_s, as in
    # brakelab's sensor topics): ("t_s", field...) of a message, and how many
    row: Callable | None = None
    row_width: int = 0


def _path_getter(path: tuple[str | int, ...], attributes: bool) -> Callable:
    """Getter of a field path on decoded JSON (dicts, lists) or CDR messages (attributes)."""
    if all(isinstance(p, str) for p in path):
        if attributes:
            return attrgetter(".".join(path))  # type: ignore[arg-type]
        if len(path) == 1:
            return itemgetter(path[0])

    def get(message):
        parent = None
        for part in path:
            if isinstance(part, Select):  # [name=value]: by the sibling list or the elements' field
                message = part.pick(parent, message, attributes)
                continue
            parent = message
            message = getattr(message, part) if attributes and isinstance(part, str) else message[part]
        return message

    return get


def _stamp_getter(attributes: bool) -> Callable:
    """``header.stamp`` as integer nanoseconds."""
    if attributes:
        return lambda m: m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
    return lambda m: m["header"]["stamp"]["sec"] * 1_000_000_000 + m["header"]["stamp"]["nanosec"]


def _take(messages: list, getter: Callable) -> tuple[list, int]:
    """``getter`` over decoded ``messages`` (None: not decodable): values, None where missing.

    Also returns how many decoded messages lack the field.
    """
    try:
        return list(map(getter, messages)), 0
    except _LOOKUP_ERRORS:
        out, missing = [], 0
        for m in messages:
            try:
                out.append(getter(m))
            except _LOOKUP_ERRORS:
                out.append(None)
                missing += m is not None
        return out, missing


def _numbers(values: list, dtype, width: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Values as an array of ``dtype`` and the mask of valid (finite, well-shaped) ones."""
    shape = (len(values), width) if width else (len(values),)
    try:
        arr = np.asarray(values, dtype=dtype)
        if arr.shape != shape:
            raise ValueError("shape")
    except (ValueError, TypeError, OverflowError):
        arr = np.zeros(shape, dtype=dtype)
        valid = np.zeros(len(values), dtype=bool)
        for i, v in enumerate(values):
            try:
                item = np.asarray(v, dtype=dtype)
            except (ValueError, TypeError, OverflowError):
                continue
            if item.shape == shape[1:]:
                arr[i] = item
                valid[i] = True
        if dtype is np.float64:
            valid &= np.isfinite(arr) if width is None else np.isfinite(arr).all(axis=1)
        return arr, valid
    if dtype is not np.float64:
        return arr, np.ones(len(values), dtype=bool)
    return arr, (np.isfinite(arr) if width is None else np.isfinite(arr).all(axis=1))


def _decode_json(issues: _TopicIssues) -> Callable[[list[bytes], list[int] | None], list]:
    """The decoder of a JSON channel: a batch of payloads in one ``orjson`` call (one by one if
    that fails), None for a payload that is not a JSON object (counted in ``issues``).

    ``batches`` (sizes): the payloads are several batches, each of which was decoded on its own
    before; they are decoded at once when that is provably the same, else batch by batch. The
    same: every payload starts with ``{`` and ends with ``}`` (the caller's guarantee) and the
    joined text holds no other brace; then if it decodes to as many objects as payloads, the
    braces pair up payload by payload (strings hold no brace), so each object is exactly one
    payload's text, decoded alone as in its own batch."""

    def decode(payloads: list[bytes], batches: list[int] | None = None) -> list:
        if batches is None:
            return one_batch(payloads)
        joined = b"[" + b",".join(payloads) + b"]"
        n = len(payloads)
        if joined.count(b"{") == n and joined.count(b"}") == n:
            try:
                messages = orjson.loads(joined)
            except orjson.JSONDecodeError:
                messages = None
            if messages is not None and len(messages) == n and set(map(type, messages)) == {dict}:
                return messages
        out, start = [], 0
        for size in batches:
            out += one_batch(payloads[start:start + size])
            start += size
        return out

    def one_batch(payloads: list[bytes]) -> list:
        try:
            messages = orjson.loads(b"[" + b",".join(payloads) + b"]")
            if len(messages) == len(payloads) and set(map(type, messages)) == {dict}:
                return messages
        except orjson.JSONDecodeError:
            pass
        out = []
        for payload in payloads:  # one by one, to find the bad ones
            try:
                message = orjson.loads(payload)
                if type(message) is not dict:
                    raise TypeError(f"a JSON {type(message).__name__}, not an object")
            except (orjson.JSONDecodeError, TypeError) as exc:
                issues.fail(exc)
                message = None
            out.append(message)
        return out

    return decode


def _decode_cdr(decoder: Callable, issues: _TopicIssues) -> Callable[[list[bytes], list[int] | None], list]:
    def decode(payloads: list[bytes], batches: list[int] | None = None) -> list:  # one by one: batches do not matter
        out = []
        for payload in payloads:
            try:
                out.append(decoder(payload))
            except Exception as exc:  # noqa: BLE001 - damaged CDR can fail anywhere in the decoder
                issues.fail(exc)
                out.append(None)
        return out

    return decode


def _truth_targets() -> list[_Target]:
    widths = {"array4": 4, "array2": 2}
    return [
        _Target(
            key=f"{t.name}.{f.name}", topic=t.name, path=(f.name,), time="t_s", width=widths.get(f.kind), truth=True
        )
        for t in TRUTH_TOPICS
        for f in t.fields
        if f.kind in ("number", "array4", "array2")
    ]


def _target_specs(mapping: Mapping) -> list[dict[str, Any]]:
    """What each :class:`_Target` of ``mapping`` is made from (its field paths parsed)."""
    return [
        dict(key=name, topic=s.topic, path=s.path, time=s.time, unit=unit, scale=scale, offset=offset,
             latency_s=s.latency_s)
        for name, s in mapping.quantities.items()
        for unit, scale, offset in [s.linear()]  # a numeric unit folded into scale and offset
    ]


@functools.cache
def _builtin_target_specs() -> tuple[dict[str, Any], ...]:
    """:func:`_target_specs` of the built-in mapping (frozen, made once), parsed once: every
    brakelab log is read with it."""
    return tuple(_target_specs(_builtin_mapping()))


def _mapping_targets(mapping: Mapping) -> list[_Target]:
    specs = _builtin_target_specs() if mapping is _builtin_mapping() else _target_specs(mapping)
    return [_Target(**spec) for spec in specs]


class _Collector:
    """What the files of one log add up to: buffers, topic statistics, issues, warnings."""

    def __init__(self, mapping: Mapping | None, truth: bool = True) -> None:
        self.builtin = mapping is None
        self.mapping = _builtin_mapping() if mapping is None else mapping
        self.targets = _mapping_targets(self.mapping) + (_truth_targets() if truth else [])
        self.by_topic: dict[str, list[_Target]] = {}
        for target in self.targets:
            self.by_topic.setdefault(target.topic, []).append(target)
        self.stats: dict[tuple[str, str, str, str], _TopicStats] = {}
        self.issues: dict[str, _TopicIssues] = {}
        self.warnings: list[str] = []
        self.metadata: dict[str, Any] | None = None
        self.profiles: set[str] = set()
        # file, kind (None: a note), text, lost log-time span [ns] (by a chunk's header), last log time [ns]
        self.damage: list[tuple[str, str | None, str, tuple[int, int] | None, int | None]] = []
        self._warned: set[str] = set()

    def warn_once(self, text: str) -> None:
        if text not in self._warned:
            self._warned.add(text)
            self.warnings.append(text)

    def channel(self, channel: Channel, schema: Schema | None, factory: _Ros2Decoders) -> _Channel:
        """The plan for a channel: which fields to take and how to decode its messages."""
        schema_name = schema.name if schema else ""
        schema_encoding = schema.encoding if schema else ""
        key = (channel.topic, schema_name, schema_encoding, channel.message_encoding)
        stats = self.stats.setdefault(key, _TopicStats(*key))
        plan = _Channel(stats)
        targets = self.by_topic.get(channel.topic)
        if not targets:
            return plan
        names = ", ".join(t.key for t in targets)
        issues = self.issues.setdefault(channel.topic, _TopicIssues())
        encoding = channel.message_encoding
        if encoding == "json":
            plan.decode, attributes = _decode_json(issues), False
            plan.json = True
        elif encoding == "cdr" and schema is not None and schema.encoding == "ros2msg":
            decoder = self._cdr_decoder(channel, schema, factory, names)
            if decoder is None:
                return plan
            plan.decode, attributes = _decode_cdr(decoder, issues), True
        else:
            what = f"message encoding '{encoding}'" + (f" with schema encoding '{schema_encoding}'" if schema else "")
            self.warn_once(
                f"{channel.topic}: {what} not decoded (brakelab decodes json, and cdr with ros2msg schemas): "
                f"{names} not read"
            )
            return plan
        plan.getters = [(t, _path_getter(t.path, attributes)) for t in targets]
        stats.track(tuple(t.key for t in targets if not t.truth))
        plan.t_getter = attrgetter("t_s") if attributes else itemgetter("t_s")
        plan.stamp_getter = _stamp_getter(attributes)
        if not attributes and all(t.time == "t_s" and t.width is None and t.scale == 1.0 and t.offset == 0.0
                                  and len(t.path) == 1 and isinstance(t.path[0], str) for t in targets):
            plan.row = itemgetter("t_s", *(t.path[0] for t in targets))
            plan.row_width = 1 + len(targets)
        return plan

    def _cdr_decoder(self, channel: Channel, schema: Schema, factory: _Ros2Decoders, names: str):
        captured = io.StringIO()
        try:
            with contextlib.redirect_stderr(captured):  # the ros2msg parser prints its complaints
                return factory.decoder_for(channel.message_encoding, schema)
        except Exception as exc:  # noqa: BLE001 - any schema the parser rejects is skipped
            detail = f"{type(exc).__name__}: {exc}".strip().rstrip(":")
            noise = captured.getvalue().strip().splitlines()
            if noise:
                detail += f" ({noise[0].strip()})"
            self.warn_once(
                f"{channel.topic}: schema '{schema.name}' cannot be decoded ({detail[:200]}): {names} not read"
            )
            return None

    def flush(self, plan: _Channel, log_times: np.ndarray, payloads: list[bytes] | None,
              seqs: np.ndarray | None, batches: list[int] | None = None) -> None:
        """Decode one batch of a channel's messages (log times [ns], int64) and append the mapped fields.

        ``batches``: the batch is several, of these sizes, each a chunk's (see ``_decode_json``)."""
        stats = plan.stats
        stats.count += len(log_times)
        lo, hi = int(log_times.min()), int(log_times.max())
        stats.first_ns = lo if stats.first_ns is None else min(stats.first_ns, lo)
        stats.last_ns = hi if stats.last_ns is None else max(stats.last_ns, hi)
        if plan.decode is None or payloads is None:
            return
        if stats.times is not None and seqs is not None:
            stats.record(log_times, seqs, payloads)
        messages = plan.decode(payloads, batches)
        if plan.row is not None and _FAST_ROWS:
            try:
                flat = np.fromiter(chain.from_iterable(map(plan.row, messages)), np.float64,
                                   len(messages) * plan.row_width)
            except _ROW_ERRORS:  # a field missing, a message not decoded, a value not a number: field by field
                pass
            else:
                self._rows(plan, flat.reshape(len(messages), plan.row_width))
                return
        clocks: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for target, getter in plan.getters:
            if target.time not in clocks:
                if target.time == "log":
                    clocks["log"] = (log_times, np.ones(len(log_times), dtype=bool))
                elif target.time == "t_s":
                    clocks["t_s"] = _numbers(_take(messages, plan.t_getter)[0], np.float64)
                else:
                    clocks["header"] = _numbers(_take(messages, plan.stamp_getter)[0], np.int64)
            times, time_ok = clocks[target.time]
            raw, missing = _take(messages, getter)
            if self.builtin:
                missing = 0  # brakelab's format leaves out a number that was not measured: absent = NaN
            values, ok = _numbers(raw, np.float64, target.width)
            ok &= time_ok
            kept = int(ok.sum())
            target.samples += len(raw)
            target.missing += missing
            target.dropped += len(raw) - kept
            if kept == len(raw):
                target.t.extend(times)
                target.v.extend(target.to_si(values))
            elif kept:
                target.t.extend(times[ok])
                target.v.extend(target.to_si(values[ok]))

    def _rows(self, plan: _Channel, table: np.ndarray) -> None:
        """The fast path of :meth:`flush`: every message has every field, each converted to a float
        as the field-by-field path converts it (numpy's float conversion of each value); column 0
        is ``t_s``."""
        n = len(table)
        times = table[:, 0]
        time_ok = np.isfinite(times)
        for j, (target, _getter) in enumerate(plan.getters, start=1):
            values = table[:, j]
            ok = np.isfinite(values) & time_ok
            kept = int(ok.sum())
            target.samples += n
            target.dropped += n - kept
            if kept == n:
                target.t.extend(times)
                target.v.extend(target.to_si(values))
            elif kept:
                target.t.extend(times[ok])
                target.v.extend(target.to_si(values[ok]))

    def origin_ns(self) -> int:
        """Log epoch of relative times: brakelab's fixed epoch, else the earliest log time."""
        if self.metadata is not None:
            return log_epoch_ns(self.metadata.get("format_version"))
        firsts = [s.first_ns for s in self.stats.values() if s.first_ns is not None]
        return min(firsts) if firsts else 0

    def result(self, path: str, sha256: str) -> LogData:
        origin = self.origin_ns()
        signals: dict[str, Signal] = {}
        truth: dict[str, Signal] = {}
        damage: list[Damage] = []
        for label, kind, text, span, last_ns in self.damage:
            t0 = t1 = None
            if span is not None and 0 <= span[0] <= span[1] <= _MAX_LOG_TIME_NS:
                t0, t1 = ((t - origin) / 1e9 for t in span)
                text += f" (by its header, messages from {t0:.3f} s to {t1:.3f} s)"
            if kind == TRUNCATED and last_ns is not None:
                t0 = (last_ns - origin) / 1e9
            self.warnings.append(f"{label}: {text}")
            if kind is not None:
                damage.append(Damage(kind, f"{label}: {text}", t0_s=t0, t1_s=t1))
        for stats in sorted(self.stats.values(), key=lambda s: s.name):
            for item in _channel_damage(stats, origin):
                self.warnings.append(item.message)
                damage.append(item)
        for target in self.targets:
            t = target.t.array()
            if not len(t):
                continue
            t_s = t if target.time == "t_s" else (t - origin) / 1e9
            if target.latency_s:
                t_s = t_s - target.latency_s
            values = target.v.array()
            if (t_s[1:] < t_s[:-1]).any():  # (np.diff(t_s) < 0 element for element, without its wrappers)
                order = np.argsort(t_s, kind="stable")
                t_s, values = t_s[order], values[order]
            t_s, values = _drop_repeats(t_s, values)
            (truth if target.truth else signals)[target.key] = Signal(t_s=t_s, values=values)
        self._report_drops()
        topics = [self._topic_entry(s, origin) for s in sorted(self.stats.values(), key=lambda s: s.name)]
        source = "brakelab" if self.metadata is not None else "mapped"
        if not signals:
            n = sum(s.count for s in self.stats.values())
            self.warnings.append(
                f"nothing to analyse: none of the quantities of the mapping {self.mapping.label} is in this log "
                f"({len(topics)} topics, {n} messages)"
            )
        if self.metadata is None and self.builtin:
            profiles = ", ".join(sorted(p or "(none)" for p in self.profiles)) or "(none)"
            self.warnings.append(
                f"not a brakelab log (no '{METADATA_NAME}' metadata record; profile {profiles}): read with the "
                "built-in brakelab mapping; a foreign log needs a mapping file (e.g. the bundled ros2_driverless)"
            )
        return LogData(
            path=path, sha256=sha256, source=source, metadata=self.metadata or {}, signals=signals, truth=truth,
            warnings=self.warnings, topics=topics, damage=damage,
        )

    def _report_drops(self) -> None:
        for topic, issues in self.issues.items():
            if issues.failed:
                self.warnings.append(f"{topic}: {issues.failed} messages could not be decoded ({issues.first_error})")
        for target in self.targets:
            if target.dropped:
                field_path = format_field_path(target.path)
                selects = [p for p in target.path if isinstance(p, Select)]
                detail = f"{target.missing} without field '{field_path}'" if target.missing else ""
                if target.missing and selects:
                    detail += " (" + "; ".join(p.absent() for p in selects) + " of the message, or lists of unequal length)"
                other = target.dropped - target.missing
                if other:
                    detail += (", " if detail else "") + f"{other} not decodable, not finite or without a valid time"
                self.warnings.append(
                    f"{target.key}: {target.dropped} of {target.samples} samples from {target.topic} dropped ({detail})"
                )

    @staticmethod
    def _topic_entry(s: _TopicStats, origin: int) -> dict[str, Any]:
        first = (s.first_ns - origin) / 1e9 if s.first_ns is not None else None
        last = (s.last_ns - origin) / 1e9 if s.last_ns is not None else None
        span = (last - first) if first is not None and last is not None else 0.0
        count = s.count - s.duplicates
        return {
            "name": s.name, "schema": s.schema, "schema_encoding": s.schema_encoding,
            "message_encoding": s.message_encoding, "count": count,
            "rate_hz": (count - 1) / span if count > 1 and span > 0 else None,
            "first_s": first, "last_s": last, "duplicates": s.duplicates, "out_of_order": s.out_of_order,
            "gaps": s.gaps,
        }


def _drop_repeats(t_s: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted samples without repeats (a sample with the time and value of the one before it:
    a duplicated message). Samples at the same time with different values stay (a step: an
    event topic publishes its state on change next to its periodic sample)."""
    if len(t_s) < 2:
        return t_s, values
    same = t_s[1:] == t_s[:-1]
    if not same.any():
        return t_s, values
    equal = values[1:] == values[:-1]
    if equal.ndim > 1:
        equal = equal.all(axis=1)
    keep = np.concatenate(([True], ~(same & equal)))
    return t_s[keep], values[keep]


def _channel_damage(stats: _TopicStats, origin: int) -> list[Damage]:
    """Duplicated, out-of-order and missing messages of one channel the analysis reads.

    Duplicates: same log time, sequence number and payload (CRC-32). Out of order: a message
    logged before the one preceding it in the file. Gaps: by the sequence numbers where they
    count up by one, else by the sample period (GAP_PERIODS, JITTER_MADS)."""
    if stats.times is None or stats.times._n < 2:
        return []
    times, seqs = stats.times.array(), stats.seqs.array()
    if (times[1:] > times[:-1]).all():  # in strict log-time order (as written): no duplicate, none out of order
        t, q = times, seqs
        dup_sorted = None
        stats.duplicates = stats.out_of_order = 0
    else:
        stats.hash()
        crcs = stats.crcs.array()
        n = len(times)
        order = np.lexsort((np.arange(n), crcs, seqs, times))
        t, q, c = times[order], seqs[order], crcs[order]
        dup_sorted = np.concatenate(([False], (t[1:] == t[:-1]) & (q[1:] == q[:-1]) & (c[1:] == c[:-1])))
        duplicate = np.zeros(n, dtype=bool)
        duplicate[order[dup_sorted]] = True
        stats.duplicates = int(duplicate.sum())
        in_file = times[~duplicate]
        stats.out_of_order = int(np.count_nonzero(np.diff(in_file) < 0))
    out: list[Damage] = []
    topic, quantities = stats.name, stats.quantities
    if not quantities:  # truth (validation only): counted once, not reported
        return out
    if stats.duplicates:
        out.append(Damage(DUPLICATE, f"{topic}: {stats.duplicates} duplicated messages (same log time, sequence "
                                     "number and payload) dropped", topic, quantities=quantities))
    if stats.out_of_order:
        out.append(Damage(OUT_OF_ORDER, f"{topic}: {stats.out_of_order} messages out of log-time order in the file "
                                        "(sorted by log time)", topic, quantities=quantities))
    if dup_sorted is not None:
        t, q = t[~dup_sorted], q[~dup_sorted]
    if len(t) < 3:
        return out
    dt = t[1:] - t[:-1]  # (np.diff's own computation, without its wrapper; as dq below)
    positive = dt[dt > 0]
    if positive.size < 2:
        return out
    period = float(median(positive))
    jitter = float(median(np.abs(positive - period)))
    limit = GAP_PERIODS * period + JITTER_MADS * jitter
    dq = q[1:] - q[:-1]
    # (np.mean(dq == 1) >= 0.5: a count against half the size, exactly, for any size below 2**52)
    by_sequence = bool(median(dq) == 1 and 2 * np.count_nonzero(dq == 1) >= dq.size)
    if by_sequence:
        skipped = dq > 1
        gap = skipped & (dt > limit)
        short = skipped & ~gap
        if short.any():
            out.append(Damage(DROPOUT, f"{topic}: {int((dq[short] - 1).sum())} messages missing by sequence number "
                                       f"in {int(short.sum())} dropouts of at most {GAP_PERIODS:g} sample periods "
                                       "(bridged)", topic, quantities=quantities))
    else:
        gap = dt > limit
    where = np.flatnonzero(gap)
    stats.gaps = len(where)
    for k, i in enumerate(where[:_MAX_LISTED_GAPS]):
        t0, t1 = (t[i] - origin) / 1e9, (t[i + 1] - origin) / 1e9
        if by_sequence:
            missing = f"{int(dq[i]) - 1} messages missing by sequence number"
        else:
            missing = f"about {max(int(round(dt[i] / period)) - 1, 1)} samples missing at its {1e9 / period:.4g} Hz"
        if k == _MAX_LISTED_GAPS - 1 and len(where) > _MAX_LISTED_GAPS:
            t1 = (t[where[-1] + 1] - origin) / 1e9
            text = f"{topic}: {len(where) - k} more gaps from {t0:.3f} s to {t1:.3f} s"
        else:
            text = f"gap of {t1 - t0:.3f} s in {topic} at {t0:.3f}-{t1:.3f} s ({missing})"
        out.append(Damage(GAP, text, topic, t0, t1, quantities))
    return out


class _Ros2Decoders:
    """mcap_ros2's :class:`DecoderFactory`, made (and mcap_ros2 imported) at the first CDR
    channel: a log of brakelab's JSON messages never needs it."""

    def __init__(self) -> None:
        self._factory: DecoderFactory | None = None

    def decoder_for(self, message_encoding: str, schema: Schema | None):
        if self._factory is None:
            self._factory = mcap_ros2_decoder.DecoderFactory()
        return self._factory.decoder_for(message_encoding, schema)


class _Pending:
    """The messages of one channel read since the last flush: log times and sequence numbers
    (appended one by one, or as arrays by the fast path, in file order) and the payloads (None:
    a channel counted, not decoded)."""

    __slots__ = ("times", "seqs", "payloads", "blocks", "batches")

    def __init__(self, decoded: bool) -> None:
        self.times: list[int] = []
        self.seqs: list[int] = []
        self.payloads: list[bytes] | None = [] if decoded else None
        self.blocks: list[tuple[np.ndarray, np.ndarray | None]] = []
        self.batches: list[int] = []  # messages per block (the chunks whose decoding waited)

    def __bool__(self) -> bool:
        return bool(self.times or self.blocks)

    def _close(self) -> None:
        """The messages appended one by one, as a block."""
        if self.times:
            seqs = np.array(self.seqs, dtype=np.uint64) if self.payloads is not None else None
            self.blocks.append((np.array(self.times, dtype=np.uint64), seqs))
            self.times, self.seqs = [], []

    def add(self, log_times: np.ndarray, seqs: np.ndarray | None = None) -> None:
        self._close()
        self.blocks.append((log_times.astype(np.uint64, copy=False), seqs))
        self.batches.append(len(log_times))

    def take(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(log times [ns] as uint64, sequence numbers or None) of the pending messages; cleared."""
        self._close()
        blocks, self.blocks, self.batches = self.blocks, [], []
        if len(blocks) == 1:
            return blocks[0]
        seqs = np.concatenate([b[1] for b in blocks]) if self.payloads is not None else None
        return np.concatenate([b[0] for b in blocks]), seqs


class _FileReader:
    """One MCAP file, record by record (file order), into a :class:`_Collector`."""

    def __init__(self, path: Path, collector: _Collector, label: str, data: bytes | None = None) -> None:
        self.path = path
        self.data = data  # the file's bytes, already in memory (None: read the file)
        self.col = collector
        self.label = label
        self.factory = _Ros2Decoders()  # caches decoders by schema id: one per file
        self.schemas: dict[int, Schema] = {}
        self.plans: dict[int, _Channel] = {}
        self.pending: dict[int, _Pending] = {}
        self.n_pending = 0
        self.clean = True  # every pending message is from a clean chunk (see _records): their decoding may wait
        self.messages = 0
        self.first_ns: int | None = None
        self.last_ns: int | None = None
        self.unknown_channel = 0
        self.unknown_opcodes: dict[int, int] = {}
        self.damage: list[tuple[str, str, tuple[int, int] | None]] = []  # kind, text, log-time span [ns] of lost messages
        self.more_damage = 0
        self.flags: list[tuple[str, str]] = []  # (kind, text): integrity findings, never capped
        self.has_metadata = False  # a metadata record was met in the data section
        self.truncation: tuple[str, int, int] | None = None  # text, bytes recovered, file size

    # -- records ------------------------------------------------------------------------------

    def _schema(self, body: bytes) -> None:
        schema = Schema.read(ReadDataStream(io.BytesIO(body)))
        if schema.id != 0:
            self.schemas[schema.id] = schema

    def _channel(self, body: bytes) -> None:
        channel = Channel.read(ReadDataStream(io.BytesIO(body)))
        if channel.id in self.plans:
            return  # repeated (chunks may repeat their channels)
        schema = self.schemas.get(channel.schema_id) if channel.schema_id else None
        plan = self.col.channel(channel, schema, self.factory)
        self.plans[channel.id] = plan
        self.pending[channel.id] = _Pending(plan.decode is not None)

    def _metadata(self, body: bytes, pos: int) -> None:
        try:
            record = Metadata.read(ReadDataStream(io.BytesIO(body)))
        except _RECORD_ERRORS as exc:
            self.flags.append((METADATA, f"the metadata record at byte {pos} is damaged ({exc}): its values (vehicle, "
                                         "scenario) are not read"))
            raise
        if record.name != METADATA_NAME:
            return
        values: dict[str, Any] = {}
        for key, text in record.metadata.items():
            try:
                values[key] = orjson.loads(text)
            except orjson.JSONDecodeError:
                values[key] = text
        self.col.metadata = (self.col.metadata or {}) | values

    def _records(self, data: bytes) -> None:
        """The records inside a chunk: all at once when they are all message records
        (:func:`_message_chain`, brakelab's chunks), else one by one (:meth:`_record_loop`).

        The messages of a *clean* chunk (message records only, log times within int64, every
        payload of a decoded channel a JSON text of the form ``{...}``) may wait for the next
        chunk's (:meth:`flush`: decoded together); anything else is decoded with the messages
        of its own chunk only, as each chunk's always were."""
        chain = _message_chain(data) if _FAST_CHUNKS else None
        if chain is None:
            if self.clean:
                self.flush()
            self.clean = False
            self._record_loop(data)
            return
        starts, ends = chain
        end = len(data)
        channels = np.ndarray((end - 1,), "<u2", data, 0, (1,))[starts + 9]
        seqs = np.ndarray((end - 3,), "<u4", data, 0, (1,))[starts + 11]
        log_times = np.ndarray((end - 7,), "<u8", data, 0, (1,))[starts + 15]
        pending = self.pending
        single = channels.size and channels.min() == channels.max()
        groups = []
        clean = _DEFER_CHUNKS and int(log_times.max()) <= _MAX_LOG_TIME_NS
        braced = None
        if single or not channels.size:
            spans = [(int(channels[0]), slice(None))] if single else []
        else:  # each channel's messages in file order (a stable sort by channel), the channels by id
            order = np.argsort(channels, kind="stable")
            ordered = channels[order]
            cuts = [0, *(np.flatnonzero(ordered[1:] != ordered[:-1]) + 1).tolist(), len(order)]
            spans = [(cid, order[lo:hi]) for cid, lo, hi in zip(ordered[cuts[:-1]].tolist(), cuts[:-1], cuts[1:])]
        for cid, which in spans:
            p = pending.get(cid)
            groups.append((cid, which, p))
            if clean and p is not None and p.payloads is not None:
                if braced is None:
                    buf = np.frombuffer(data, np.uint8)
                    braced = ((ends - starts > _MESSAGE_RECORD_BYTES) & (buf[starts + _MESSAGE_RECORD_BYTES] == 123)
                              & (buf[ends - 1] == 125))  # "{" ... "}"
                clean = self.plans[cid].json and bool(braced[which].all())
        if not clean:
            if self.clean:
                self.flush()  # the messages waiting: decoded without this chunk's
            self.clean = False
        for cid, which, p in groups:
            if p is None:
                self.unknown_channel += int(channels[which].size)
                continue
            if p.payloads is None:
                p.add(log_times[which])
            else:
                p.add(log_times[which], seqs[which])
                p.payloads.extend([data[a:b] for a, b in zip((starts[which] + _MESSAGE_RECORD_BYTES).tolist(),
                                                             ends[which].tolist())])
        self.n_pending += len(starts)

    def _record_loop(self, data: bytes) -> None:
        """The records inside a chunk, one by one (any record type; damage raises :class:`_Damage`)."""
        pos, end = 0, len(data)
        pending = self.pending
        unpack_head, unpack_message = _HEAD.unpack_from, _MESSAGE.unpack_from
        try:
            while pos < end:
                if pos + 9 > end:
                    raise _Damage(f"a record header is cut at offset {pos}")
                op, length = unpack_head(data, pos)
                body = pos + 9
                nxt = body + length
                if nxt > end:
                    raise _Damage(f"a record at offset {pos} runs past the chunk's end")
                if op == 5:  # Opcode.MESSAGE
                    if length < _MESSAGE_FIXED_BYTES:
                        raise _Damage(f"a message record at offset {pos} is too short")
                    cid, seq, log_time = unpack_message(data, body)
                    p = pending.get(cid)
                    if p is None:
                        self.unknown_channel += 1
                    else:
                        p.times.append(log_time)
                        if p.payloads is not None:
                            p.payloads.append(data[body + _MESSAGE_FIXED_BYTES : nxt])
                            p.seqs.append(seq)
                elif op == Opcode.CHANNEL:
                    self._channel(data[body:nxt])
                elif op == Opcode.SCHEMA:
                    self._schema(data[body:nxt])
                pos = nxt
        except _RECORD_ERRORS as exc:
            raise _Damage(f"a record at offset {pos} is damaged ({exc})") from None

    def _top_message(self, body: bytes) -> None:
        if len(body) < _MESSAGE_FIXED_BYTES:
            raise ValueError("message record too short")
        cid, seq, log_time = _MESSAGE.unpack_from(body, 0)
        p = self.pending.get(cid)
        if p is None:
            self.unknown_channel += 1
            return
        if self.clean:
            self.flush()  # the messages of clean chunks waiting: decoded without this one
            self.clean = False
        p.times.append(log_time)
        if p.payloads is not None:
            p.payloads.append(body[_MESSAGE_FIXED_BYTES:])
            p.seqs.append(seq)
        self.n_pending += 1
        if self.n_pending >= _FLUSH_MESSAGES:
            self.flush()

    def _chunk(self, body: bytes, start: int) -> None:
        try:
            chunk = Chunk.read(ReadDataStream(io.BytesIO(body)))
        except _RECORD_ERRORS as exc:
            self._damaged(f"damaged chunk header at byte {start} ({exc}): chunk skipped", kind=CHUNK_LOST)
            return
        span = (chunk.message_start_time, chunk.message_end_time)
        if chunk.uncompressed_size > _MAX_CHUNK_BYTES:
            self._chunk_lost(start, f"it claims {chunk.uncompressed_size} uncompressed bytes", span)
            return
        try:
            if chunk.compression == "zstd":
                data = zstandard.decompress(chunk.data, chunk.uncompressed_size)
            elif chunk.compression == "lz4":
                data = lz4.frame.decompress(chunk.data)
            elif chunk.compression == "":
                data = chunk.data
            else:
                self._chunk_lost(start, f"compression '{chunk.compression}' is not supported", span)
                return
        except (zstandard.ZstdError, RuntimeError, ValueError) as exc:
            self._chunk_lost(start, f"it does not decompress ({exc})", span)
            return
        if len(data) != chunk.uncompressed_size:
            self._chunk_lost(start, f"{len(data)} bytes instead of {chunk.uncompressed_size} once decompressed", span)
            return
        if chunk.uncompressed_crc:
            crc = zlib.crc32(data)
            if crc != chunk.uncompressed_crc:
                self._chunk_lost(
                    start, f"CRC mismatch: expected 0x{chunk.uncompressed_crc:08x}, computed 0x{crc:08x}", span
                )
                return
        try:
            self._records(data)
        except _Damage as exc:
            self._damaged(f"damaged chunk at byte {start}: {exc}; the rest of the chunk skipped")
        if not self.clean or self.n_pending >= _FLUSH_MESSAGES:
            self.flush()

    def _chunk_lost(self, start: int, why: str, span: tuple[int, int]) -> None:
        self._damaged(f"corrupt chunk at byte {start} ({why}): skipped", span, CHUNK_LOST)

    def _damaged(self, text: str, span: tuple[int, int] | None = None, kind: str = RECORD) -> None:
        """Note damage (the first few in full, then only counted: memory stays bounded)."""
        if len(self.damage) < _MAX_LISTED_DAMAGE:
            self.damage.append((kind, text, span))
        else:
            self.more_damage += 1

    def flush(self) -> None:
        for cid, p in self.pending.items():
            if not p:
                continue
            batches = p.batches if self.clean and len(p.batches) > 1 else None
            log_times, seqs = p.take()
            payloads = p.payloads
            if log_times.max() > _MAX_LOG_TIME_NS:  # log times that do not fit int64 ns: damaged records
                keep = log_times <= _MAX_LOG_TIME_NS
                self._damaged(f"{len(log_times) - int(keep.sum())} messages with an impossible log time skipped")
                log_times = log_times[keep]
                if payloads is not None:
                    payloads[:] = [payloads[i] for i in np.flatnonzero(keep).tolist()]
                    seqs = seqs[keep]
            if len(log_times):
                log_times = log_times.astype(np.int64)
                self.col.flush(self.plans[cid], log_times, payloads, seqs if payloads is not None else None, batches)
                self.messages += len(log_times)
                lo, hi = int(log_times.min()), int(log_times.max())
                self.first_ns = lo if self.first_ns is None else min(self.first_ns, lo)
                self.last_ns = hi if self.last_ns is None else max(self.last_ns, hi)
            if payloads is not None:
                payloads.clear()
        self.n_pending = 0
        self.clean = True

    # -- the file -----------------------------------------------------------------------------

    def read(self, progress: Progress | None, done: int, total: int) -> None:
        size = self.path.stat().st_size if self.data is None else len(self.data)
        with open(self.path, "rb", buffering=_PROGRESS_BYTES) if self.data is None else io.BytesIO(self.data) as f:
            magic = f.read(len(MCAP0_MAGIC))
            _check_magic(self.path, magic, size)
            crc = zlib.crc32(magic)
            pos = len(magic)
            reported = pos
            ended = False  # data end or footer reached
            first = True
            while True:
                head = f.read(9)
                if len(head) < 9:
                    where = "inside a record header" if head else "after a complete record"
                    self._truncated(pos, size, f"the file ends {where} at byte {pos}")
                    break
                op, length = _HEAD.unpack(head)
                if length > size - pos - 9:
                    self._truncated(pos, size, f"the file ends inside the {_op_name(op)} record at byte {pos} "
                                    f"({length} bytes long, {size - pos - 9} left)")
                    break
                body = f.read(length)
                if op == Opcode.DATA_END:
                    self._data_end(body, crc, pos)
                    pos += 9 + length
                    ended = True
                    break
                crc = zlib.crc32(body, zlib.crc32(head, crc))
                if first and op != Opcode.HEADER:
                    self._damaged(f"no header record at the start (found a {_op_name(op)} record)")
                first = False
                try:
                    self._record(op, body, pos)
                except _RECORD_ERRORS as exc:
                    self._damaged(f"damaged {_op_name(op)} record at byte {pos} ({exc}): skipped")
                pos += 9 + length
                if progress and pos - reported >= _PROGRESS_BYTES:
                    progress(done + pos, total)
                    reported = pos
                if op == Opcode.FOOTER:
                    ended = True
                    pos -= 9 + length  # the footer's own start
                    break
            if ended:
                self._check_footer(f, size, pos)
        self.flush()
        if progress:
            progress(done + size, total)
        self._report()

    def _record(self, op: int, body: bytes, pos: int) -> None:
        if op == Opcode.MESSAGE:
            self._top_message(body)
        elif op == Opcode.CHUNK:
            self._chunk(body, pos)
        elif op == Opcode.CHANNEL:
            self._channel(body)
        elif op == Opcode.SCHEMA:
            self._schema(body)
        elif op == Opcode.METADATA:
            self.has_metadata = True
            self._metadata(body, pos)
        elif op == Opcode.HEADER:
            self.col.profiles.add(Header.read(ReadDataStream(io.BytesIO(body))).profile)
        elif op not in _KNOWN_OPCODES and op < 0x80:  # 0x80-0xFF: private records, skipped per the spec
            self.unknown_opcodes[op] = self.unknown_opcodes.get(op, 0) + 1

    def _data_end(self, body: bytes, crc: int, pos: int) -> None:
        """The data-section CRC (when the writer filled it in): all bytes from the magic to the data
        end record. A mismatch means a record was damaged, lost, repeated or moved; the chunks carry
        their own CRC, the metadata record does not, so its values are flagged."""
        if len(body) < 4:
            self.flags.append((CRC, f"damaged data end record at byte {pos}: the data-section CRC cannot be checked"))
            return
        expected = struct.unpack_from("<I", body)[0]
        if expected and expected != crc:
            self.flags.append((CRC, f"data section CRC mismatch (expected 0x{expected:08x}, computed 0x{crc:08x}): "
                                    "a record was damaged, lost, repeated or moved"))
            if self.has_metadata:
                self.flags.append((METADATA, "the metadata record is in a data section that fails its CRC check: "
                                             "the values read from it (vehicle: rolling radius, mass...; scenario) "
                                             "may be wrong"))

    def _check_footer(self, f, size: int, data_end: int) -> None:
        """The footer, and the summary section's CRC when the writer filled it in (the summary, its
        indexes and statistics, is not read: a mismatch is noted, the data are not affected)."""
        if size < data_end + _FOOTER_BYTES + len(MCAP0_MAGIC):
            self.flags.append((SUMMARY, "the file ends after its data section (no valid footer, no summary); the "
                                        "data section is complete"))
            return
        f.seek(size - _FOOTER_BYTES - len(MCAP0_MAGIC))
        tail = f.read(_FOOTER_BYTES + len(MCAP0_MAGIC))
        if tail[0] != Opcode.FOOTER or tail[-len(MCAP0_MAGIC):] != MCAP0_MAGIC:
            self.flags.append((SUMMARY, "the end of the file is damaged (no valid footer); the data section is "
                                        "complete"))
            return
        summary_start, _offsets, summary_crc = struct.unpack_from("<QQI", tail, 9)
        footer_at = size - _FOOTER_BYTES - len(MCAP0_MAGIC)
        if summary_start and not data_end <= summary_start <= footer_at:
            self.flags.append((SUMMARY, f"the footer is damaged (summary start {summary_start} outside the file's "
                                        f"summary section {data_end}-{footer_at}); the data section is complete"))
            return
        if summary_crc:
            f.seek(summary_start or footer_at)
            crc = 0
            left = footer_at + 9 + 16 - (summary_start or footer_at)  # through the footer's summary offset field
            while left > 0 and (block := f.read(min(left, _PROGRESS_BYTES))):
                crc = zlib.crc32(block, crc)
                left -= len(block)
            if crc != summary_crc:
                self.flags.append((SUMMARY, f"summary CRC mismatch (expected 0x{summary_crc:08x}, computed "
                                            f"0x{crc:08x}): the summary section (indexes, statistics) is damaged; "
                                            "brakelab reads the data section, which it does not cover"))

    def _truncated(self, pos: int, size: int, where: str) -> None:
        self.truncation = (
            f"truncated: {where}; no data end, footer or summary (a log cut short, e.g. a logger that lost power)",
            pos, size,
        )

    def _report(self) -> None:
        """Damage of this file into the collector (spans of lost chunks are rendered later)."""
        if self.unknown_channel:
            self._damaged(f"{self.unknown_channel} messages on undeclared channels skipped")
        for op, n in sorted(self.unknown_opcodes.items()):
            self._damaged(f"{n} records of unknown type 0x{op:02x} skipped")
        damage: list[tuple[str | None, str, tuple[int, int] | None]] = list(self.damage)
        if self.more_damage:
            damage.append((RECORD, f"... and {self.more_damage} more damaged records", None))
        damage += [(kind, text, None) for kind, text in self.flags]
        seconds = (self.last_ns - self.first_ns) / 1e9 if self.messages else 0.0
        if self.truncation:
            text, pos, size = self.truncation
            damage.append((TRUNCATED, f"{text}: recovered {self.messages} messages, {seconds:.1f} s, {pos} of {size} "
                                      "bytes", None))
        elif any(kind != SUMMARY for kind, _, _ in damage):
            damage.append((None, f"recovered {self.messages} messages over {seconds:.1f} s", None))
        self.col.damage.extend((self.label, kind, text, span, self.last_ns) for kind, text, span in damage)


def _op_name(op: int) -> str:
    try:
        return Opcode(op).name.lower().replace("_", " ")
    except ValueError:
        return f"unknown (0x{op:02x})"


def _check_magic(path: Path, magic: bytes, size: int) -> None:
    if size == 0:
        raise BrakelabDataError(f"{path}: not an MCAP file (empty file)")
    if magic != MCAP0_MAGIC:
        if size < len(MCAP0_MAGIC):
            why = f"only {size} bytes, shorter than the MCAP magic"
        elif magic.startswith(b"SQLite f"):
            why = "an SQLite database, e.g. a rosbag2 sqlite3 bag: convert it with `ros2 bag convert` to mcap"
        else:
            why = f"bad magic {magic!r}, expected {MCAP0_MAGIC!r}"
        raise BrakelabDataError(f"{path}: not an MCAP file ({why})")


def _natural_key(path: Path) -> list:
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def _mcap_profile(path: Path) -> str | None:
    """The profile in an MCAP file's header record (None if it cannot be read)."""
    try:
        with path.open("rb") as f:
            head = f.read(8 + 1 + 8 + 4 + 256)
    except OSError:
        return None
    if len(head) < 21 or head[:8] != MCAP0_MAGIC or head[8] != 0x01:
        return None
    n = struct.unpack_from("<I", head, 17)[0]
    return head[21:21 + n].decode("utf-8", "replace") if n <= 256 else None


def _is_bag_directory(path: Path) -> bool:
    """A rosbag2 directory: ``metadata.yaml``, or only ROS 2 (profile ``ros2``) MCAP files, no subfolders."""
    if (path / "metadata.yaml").is_file():
        return True
    files = list(path.glob("*.mcap"))
    return bool(files) and not any(p.is_dir() for p in path.iterdir()) and all(
        _mcap_profile(f) == "ros2" for f in files)


def expand_log_paths(paths: list[str | Path]) -> list[Path]:
    """The logs named on a command line: a file or a rosbag2 directory (``metadata.yaml``, or
    ROS 2 MCAP files only) is one log; any other directory is a directory of logs, each
    ``.mcap`` file and each rosbag2 directory below it one log (hidden and temporary files
    skipped), in natural order. A path that does not exist is kept, for :func:`log_files`."""
    out: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if not path.is_dir() or _is_bag_directory(path):
            out.append(path)
            continue
        found: list[Path] = []
        bags: set[Path] = set()
        for sub in sorted(path.rglob("*"), key=lambda p: [int(x) if x.isdigit() else x
                                                          for x in re.split(r"(\d+)", str(p.relative_to(path)))]):
            rel = sub.relative_to(path).parts
            if any(part.startswith(".") for part in rel):
                continue
            if any(path.joinpath(*rel[:k]) in bags for k in range(1, len(rel))):
                continue  # inside a rosbag2 directory: that directory is the log
            if sub.is_dir() and _is_bag_directory(sub):
                bags.add(sub)
                found.append(sub)
            elif sub.is_file() and sub.suffix == ".mcap":
                found.append(sub)
        if not found:
            raise BrakelabInputError("no logs in this directory", file=str(path),
                                     expected=".mcap files or rosbag2 directories (with metadata.yaml)")
        out.extend(found)
    return out


def log_files(path: str | Path) -> tuple[list[Path], list[str]]:
    """The MCAP files of a log (a file, or a rosbag2 directory) in order, and warnings."""
    path = Path(path)
    if not path.exists():
        siblings = [p.name for p in path.parent.iterdir()] if path.parent.is_dir() else []
        raise BrakelabInputError(
            "no such log file or rosbag2 directory", file=str(path), expected="an .mcap file or a rosbag2 directory",
            suggestion=did_you_mean(path.name, siblings),
        )
    if path.is_file():
        return [path], []
    meta = path / "metadata.yaml"
    if not meta.is_file():
        files = sorted(path.glob("*.mcap"), key=_natural_key)
        if files:
            return files, []
        if any(path.glob("*.db3")):
            raise BrakelabDataError(
                f"{path}: a rosbag2 sqlite3 bag: brakelab reads MCAP bags (convert with `ros2 bag convert`)"
            )
        raise BrakelabDataError(f"{path}: not a rosbag2 directory (no metadata.yaml and no .mcap files)")
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise BrakelabDataError(f"{meta}: not a valid rosbag2 metadata file ({exc})") from None
    info = info.get("rosbag2_bagfile_information") if isinstance(info, dict) else None
    if not isinstance(info, dict):
        raise BrakelabDataError(f"{meta}: not a rosbag2 metadata file (no 'rosbag2_bagfile_information' mapping)")
    storage = info.get("storage_identifier")
    if storage != "mcap":
        raise BrakelabDataError(
            f"{path}: rosbag2 storage '{storage}' is not read: brakelab reads MCAP bags "
            "(convert with `ros2 bag convert`)"
        )
    if info.get("compression_mode") == "FILE":
        raise BrakelabDataError(
            f"{path}: the bag's files are compressed as a whole ({info.get('compression_format')}): decompress it "
            "first (`ros2 bag decompress`)"
        )
    names = info.get("relative_file_paths") or []
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise BrakelabDataError(f"{meta}: relative_file_paths is not a list of file names")
    files = [path / name for name in names if (path / name).is_file()]
    missing = [name for name in names if not (path / name).is_file()]
    if not files:
        raise BrakelabDataError(f"{path}: none of the bag's files is there ({', '.join(missing) or 'none listed'})")
    warnings = [f"{path}: files of the bag not found: {', '.join(missing)}"] if missing else []
    return files, warnings


def _sha256(files: list[Path]) -> str:
    digest = hashlib.sha256()
    for file in files:
        with open(file, "rb") as f:
            while block := f.read(_PROGRESS_BYTES):
                digest.update(block)
    return digest.hexdigest()


def read_log(path: str | Path, mapping: Mapping | None = None, progress: Progress | None = None) -> LogData:
    """Read a log (``.mcap`` file or rosbag2 directory) into LogData.

    ``mapping`` says where the quantities are (default: brakelab's own log format);
    ``progress(bytes_read, total_bytes)`` is called as the files are read. Raises
    BrakelabDataError for a file that is not MCAP, BrakelabInputError for a missing path;
    damage is salvaged and reported in ``warnings``.
    """
    files, warnings = log_files(path)
    collector = _Collector(mapping)
    collector.warnings.extend(warnings)
    total = sum(f.stat().st_size for f in files)
    done = 0
    for file in files:
        label = file.name if len(files) > 1 else str(file)
        _FileReader(file, collector, label).read(progress, done, total)
        done += file.stat().st_size
    return collector.result(str(path), _sha256(files))


def read_log_bytes(data: bytes, path: str | Path, *, truth: bool = True, sha256: str | None = None) -> LogData:
    """Read one MCAP log held in memory (``data``, the bytes of the file ``path`` names; the
    path is only its label) as :func:`read_log` reads the file: the same LogData.

    ``truth=False``: the ``/truth/...`` topics are counted, not decoded (``LogData.truth`` is
    empty; the analysis never reads it): for the campaign worker, which has just written the log.
    ``sha256``: the hex digest of ``data`` when the caller has it already (the campaign worker
    hashes the bytes it has written for the manifest), else computed here.
    """
    collector = _Collector(None, truth=truth)
    _FileReader(Path(path), collector, str(path), data).read(None, 0, len(data))
    return collector.result(str(path), hashlib.sha256(data).hexdigest() if sha256 is None else sha256)


def signal_rate_hz(signal: Signal) -> float | None:
    """Mean sample rate of a signal [Hz], None with fewer than two distinct times."""
    span = float(signal.t_s[-1] - signal.t_s[0]) if len(signal) > 1 else 0.0
    return (len(signal) - 1) / span if span > 0 else None


def quantity_status(data: LogData, mapping: Mapping | None = None) -> dict[str, dict[str, Any]]:
    """For each quantity of QUANTITIES: found (samples, rate, source) or missing (reason).

    ``mapping`` must be the one ``data`` was read with (None: the built-in mapping).
    """
    mapping = builtin_mapping() if mapping is None else mapping
    in_log = {t["name"] for t in data.topics}
    out: dict[str, dict[str, Any]] = {}
    for name in QUANTITIES:
        source = mapping.quantities.get(name)
        where = {"topic": source.topic, "field": source.field, "unit": source.unit} if source else {}
        if data.has(name):
            signal = data.signals[name]
            out[name] = {"found": True, "samples": len(signal), "rate_hz": signal_rate_hz(signal), **where}
        elif source is None:
            out[name] = {"found": False, "reason": f"not in the mapping {mapping.label}"}
        elif source.topic not in in_log:
            out[name] = {"found": False, "reason": f"topic {source.topic} not in the log", **where}
        else:
            out[name] = {
                "found": False, "reason": f"no valid sample of {source.field} on {source.topic} (see the warnings)",
                **where,
            }
    return out
