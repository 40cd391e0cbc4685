"""Damaged and foreign files: every conformance and rosbag2 file opens, truncated logs are
salvaged to their last complete chunk, corrupt chunks are reported and skipped, files that
are not MCAP get a clear error, and random damage (seeded and hypothesis) never raises
anything but BrakelabDataError.

Expected message counts come from the conformance files' ``.json`` record listings and, for
brakelab logs, from the mcap library's own chunk parser (``breakup_chunk``).
"""

from __future__ import annotations

import io
import json
import random
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk
from mcap.writer import CompressionType, Writer
from test_sensors import analytic_stop

from brakelab.api import write_run_log
from brakelab.errors import BrakelabDataError
from brakelab.io.log_data import QUANTITIES
from brakelab.io.log_reader import read_log
from brakelab.io.mapping import Mapping, load_mapping
from brakelab.simulation.scenario import Scenario

# ---------------------------------------------------------------------------- shared data


def _conformance_expectation(json_path: Path) -> dict[str, tuple[int, int | None, int | None]]:
    """topic -> (messages, first log time, last log time) from the conformance record listing."""
    records = json.loads(json_path.read_text())["records"]
    topics = {}
    for record in records:
        fields = dict(record["fields"])
        if record["type"] == "Channel":
            topics[int(fields["id"])] = fields["topic"]
    out = {topic: (0, None, None) for topic in topics.values()}
    for record in records:
        if record["type"] == "Message":
            fields = dict(record["fields"])
            topic = topics[int(fields["channel_id"])]
            n, lo, hi = out[topic]
            t = int(fields["log_time"])
            out[topic] = (n + 1, t if lo is None else min(lo, t), t if hi is None else max(hi, t))
    return out


def test_every_conformance_file_opens_with_nothing_to_analyse(shared_data):
    files = sorted((shared_data / "mcap-conformance").rglob("*.mcap"))
    assert len(files) == 416
    problems = []
    for path in files:
        data = read_log(path)
        expected = _conformance_expectation(path.with_suffix(".json"))
        origin = min((lo for _, lo, _ in expected.values() if lo is not None), default=0)
        got = {t["name"]: (t["count"], t["first_s"], t["last_s"]) for t in data.topics}
        want = {
            name: (n, None if lo is None else (lo - origin) / 1e9, None if hi is None else (hi - origin) / 1e9)
            for name, (n, lo, hi) in expected.items()
        }
        if got != want:
            problems.append(f"{path.name}: topics {got} != {want}")
        if data.signals or not any(w.startswith("nothing to analyse") for w in data.warnings):
            problems.append(f"{path.name}: {sorted(data.signals)} {data.warnings}")
        damage = [w for w in data.warnings if not w.startswith(("nothing to analyse", "not a brakelab log"))]
        if damage:
            problems.append(f"{path.name}: unexpected warnings {damage}")
    assert not problems, "\n".join(problems[:10])


def test_every_rosbag2_file_and_directory_opens(shared_data):
    root = shared_data / "rosbag2"
    files = sorted(root.rglob("*.mcap"))
    folders = sorted({f.parent for f in files})
    assert len(files) == 20 and len(folders) == 12
    mapping = load_mapping("ros2_driverless")
    counts = {}
    for path in files + folders:
        for chosen in (None, mapping):
            data = read_log(path, chosen)
            assert not data.signals, path
            assert any(w.startswith("nothing to analyse") for w in data.warnings), (path, data.warnings)
            counts[path] = sum(t["count"] for t in data.topics)
    for folder in folders:  # a directory is the sum of its files
        assert counts[folder] == sum(counts[f] for f in files if f.parent == folder), folder
    for path in files:  # and each file holds what the mcap library sees
        with open(path, "rb") as f:
            n = sum(1 for _ in make_reader(f).iter_messages(log_time_order=False))
        assert counts[path] == n, path


# ---------------------------------------------------------------------------- not MCAP


@pytest.mark.parametrize(
    "content, why",
    [
        (b"", "empty file"),
        (b"\x89MC", "only 3 bytes"),
        (b"time,speed\n0,1\n", "bad magic"),
        (b"PK\x03\x04" + bytes(60), "bad magic"),
        (b"SQLite format 3\x00" + bytes(100), "an SQLite database"),
    ],
)
def test_a_file_that_is_not_mcap_gets_a_clear_error(tmp_path, content, why):
    path = tmp_path / "log.mcap"
    path.write_bytes(content)
    with pytest.raises(BrakelabDataError) as info:
        read_log(path)
    assert str(info.value).startswith(f"{path}: not an MCAP file (") and why in str(info.value)


# ---------------------------------------------------------------------------- brakelab logs, damaged


@pytest.fixture(scope="module")
def original(tmp_path_factory):
    """A brakelab log of several chunks, from the real writer."""
    result = analytic_stop(scenario=Scenario(gnss=True), duration_s=8.0)
    return write_run_log(result, tmp_path_factory.mktemp("d") / "a.mcap")


def _chunks(path: Path) -> list[tuple[int, int, int]]:
    """(start offset, length, messages) of each chunk, by the mcap library."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        out = []
        for index in summary.chunk_indexes:
            f.seek(index.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(f))
            n = sum(isinstance(r, Message) for r in breakup_chunk(chunk, validate_crc=True))
            out.append((index.chunk_start_offset, index.chunk_length, n))
    return out


def _copy(src: Path, dst: Path, **writer_options) -> Path:
    """The same log re-written with other chunking / compression (schemas, channels, metadata kept)."""
    with open(src, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        metadata = list(reader.iter_metadata())
        messages = list(reader.iter_messages(log_time_order=False))
    with open(dst, "wb") as out:
        writer = Writer(out, **writer_options)
        writer.start(profile="brakelab", library="copy")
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
    return dst


def _cut(src: Path, dst: Path, size: int) -> Path:
    dst.write_bytes(src.read_bytes()[:size])
    return dst


def _total(data) -> int:
    return sum(t["count"] for t in data.topics)


def test_a_truncated_log_is_salvaged_up_to_its_last_complete_chunk(original, tmp_path):
    full = read_log(original)
    chunks = _chunks(original)
    assert len(chunks) >= 3 and _total(full) == sum(n for *_, n in chunks)
    for i, (start, length, _n) in enumerate(chunks[:-1]):
        next_start = chunks[i + 1][0]
        for cut in (start + 9 + length, next_start + 1, next_start + chunks[i + 1][1] // 2):
            data = read_log(_cut(original, tmp_path / "cut.mcap", cut))
            expected = sum(n for *_, n in chunks[: i + 1])
            assert _total(data) == expected, (i, cut)
            warning = next(w for w in data.warnings if "truncated" in w)
            assert f"recovered {expected} messages" in warning and f"of {cut} bytes" in warning
            assert "lost power" in warning
            for name, signal in data.signals.items():  # a prefix of the intact log
                n = len(signal)
                np.testing.assert_array_equal(signal.t_s, full.signals[name].t_s[:n])
                np.testing.assert_array_equal(signal.values, full.signals[name].values[:n])


def test_a_log_cut_at_the_data_end_misses_only_its_summary(original, tmp_path):
    full = read_log(original)
    with open(original, "rb") as f:
        f.seek(-8 - 29 + 9, io.SEEK_END)  # the footer's summary_start field
        summary_start = int.from_bytes(f.read(8), "little")
    data = read_log(_cut(original, tmp_path / "cut.mcap", summary_start))
    assert _total(data) == _total(full)
    assert any("no valid footer" in w and "data section is complete" in w for w in data.warnings)


@pytest.mark.parametrize("compression", [CompressionType.ZSTD, CompressionType.NONE])
def test_a_corrupt_chunk_is_reported_and_skipped(original, tmp_path, compression):
    log = _copy(original, tmp_path / "copy.mcap", chunk_size=64 * 1024, compression=compression)
    full = read_log(log)
    chunks = _chunks(log)
    start, length, lost = chunks[len(chunks) // 2]
    raw = bytearray(log.read_bytes())
    raw[start + length - 100] ^= 0x20  # inside the chunk's records
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(raw))
    data = read_log(damaged)
    warning = next(w for w in data.warnings if "corrupt chunk" in w)
    assert f"corrupt chunk at byte {start}" in warning and "skipped" in warning
    if compression == CompressionType.NONE:
        assert "CRC mismatch" in warning
    assert _total(data) == _total(full) - lost
    assert any(f"recovered {_total(full) - lost} messages" in w for w in data.warnings)
    for name in QUANTITIES:  # the rest is salvaged, up to the end of the log
        assert data.signals[name].t_s[-1] == full.signals[name].t_s[-1]
        assert len(data.signals[name]) < len(full.signals[name])


def test_damage_outside_chunks_is_caught_by_the_data_section_crc(original, tmp_path):
    log = _copy(original, tmp_path / "flat.mcap", use_chunking=False, enable_data_crcs=True)
    raw = bytearray(log.read_bytes())
    at = re.search(rb'"fl_radps":[0-9]', raw).end() - 1  # a digit of the first wheel speed message
    raw[at] = ord("7") if raw[at] != ord("7") else ord("3")
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(raw))
    data = read_log(damaged)
    assert any("data section CRC mismatch" in w for w in data.warnings), data.warnings
    assert _total(data) == _total(read_log(log))


def test_messages_with_impossible_log_times_are_skipped(tmp_path):
    path = tmp_path / "t.mcap"
    with open(path, "wb") as stream:
        writer = Writer(stream, use_chunking=False)
        writer.start()
        channel = writer.register_channel("/soc", "json", 0)
        for log_time, value in ((5, 0.5), (2**64 - 1, 0.6), (2**63, 0.7), (9, 0.8)):  # uint64 on disk
            writer.add_message(channel, log_time, json.dumps({"v": value}).encode(), 0)
        writer.finish()
    data = read_log(path, Mapping.model_validate({"quantities": {"soc": {"topic": "/soc", "field": "v", "unit": "1"}}}))
    np.testing.assert_array_equal(data.signals["soc"].values, [0.5, 0.8])
    np.testing.assert_allclose(data.signals["soc"].t_s, [0.0, 4e-9])
    assert any("2 messages with an impossible log time skipped" in w for w in data.warnings)


# ---------------------------------------------------------------------------- fuzz


@pytest.fixture(scope="module")
def variants(tmp_path_factory):
    """A short brakelab log as written, in small lz4 chunks, and unchunked."""
    folder = tmp_path_factory.mktemp("fuzz")
    result = analytic_stop(scenario=Scenario(gnss=True, initial_speed_kmh=30), duration_s=1.5)
    base = write_run_log(result, folder / "a.mcap")
    small = _copy(base, folder / "b.mcap", chunk_size=8 * 1024, compression=CompressionType.LZ4)
    flat = _copy(base, folder / "c.mcap", use_chunking=False)
    return [p.read_bytes() for p in (base, small, flat)]


def _damage(raw: bytes, cut: int | None, flips: list[tuple[int, int]]) -> bytes:
    out = bytearray(raw if cut is None else raw[:cut])
    for at, bit in flips:
        if out:
            out[at % len(out)] ^= 1 << bit
    return bytes(out)


def _check_damaged(raw: bytes, path: Path) -> None:
    """read_log raises only BrakelabDataError, and what it returns is sane."""
    path.write_bytes(raw)
    try:
        data = read_log(path)
    except BrakelabDataError as exc:
        assert str(exc).startswith(str(path))
        return
    for name, signal in data.signals.items():
        assert signal.t_s.shape == signal.values.shape[:1], name
        assert np.isfinite(signal.t_s).all() and np.isfinite(signal.values).all(), name
        assert np.all(np.diff(signal.t_s) >= 0), name
    assert set(data.signals) <= set(QUANTITIES)


def test_seeded_random_truncations_and_byte_flips(variants, tmp_path):
    rng = random.Random(20240601)
    for case in range(300):
        raw = variants[case % len(variants)]
        kind = rng.choice(("cut", "flip", "both"))
        cut = rng.randrange(len(raw)) if kind != "flip" else None
        n_flips = rng.randint(1, 12) if kind != "cut" else 0
        flips = [(rng.randrange(len(raw)), rng.randrange(8)) for _ in range(n_flips)]
        _check_damaged(_damage(raw, cut, flips), tmp_path / f"case{case % 7}.mcap")


@settings(
    max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    which=st.integers(0, 2),
    cut=st.one_of(st.none(), st.integers(0, 1 << 20)),
    flips=st.lists(st.tuples(st.integers(0, 1 << 20), st.integers(0, 7)), max_size=8),
)
def test_hypothesis_damage_never_raises_anything_else(variants, tmp_path, which, cut, flips):
    raw = variants[which]
    _check_damaged(_damage(raw, None if cut is None else cut % (len(raw) + 1), flips), tmp_path / "h.mcap")


# ---------------------------------------------------------------------------- damage and the analysis
# (issue 10: a cut log passed, a missing chunk gave wrong metrics silently, a repeated chunk gave a
# traceback, a changed metadata digit went unnoticed)

from brakelab.analysis.pipeline import analyse_log  # noqa: E402
from brakelab.cli.inspect import inspect_summary  # noqa: E402
from brakelab.criteria import Criterion  # noqa: E402
from brakelab.io.log_data import CRC, DUPLICATE, GAP, METADATA, OUT_OF_ORDER, SUMMARY, TRUNCATED  # noqa: E402
from brakelab.io.log_schema import LOG_EPOCH_NS  # noqa: E402
from brakelab.io.vehicle_file import load_vehicle  # noqa: E402
from brakelab.report.runs import load_run  # noqa: E402
from brakelab.simulation.engine import simulate  # noqa: E402

LIMIT = {"stopping_distance_m": Criterion(max=10.0)}  # the full 80 km/h EBS stop fails it (about 18.4 m)


@pytest.fixture(scope="module")
def ebs(tmp_path_factory):
    """An 80 km/h EBS stop as brakelab writes it, re-written without a data-section CRC in 32 KiB
    chunks (the damage in the data section must then be caught by the chunk CRCs and the gaps)."""
    folder = tmp_path_factory.mktemp("ebs")
    written = write_run_log(simulate(load_vehicle("fenice"), Scenario(initial_speed_kmh=80.0), seed=3), folder / "w.mcap")
    return _copy(written, folder / "ebs.mcap", chunk_size=32 * 1024)


@pytest.fixture(scope="module")
def ebs_full(ebs):
    result = analyse_log(read_log(ebs), None, LIMIT)
    (event,) = result.events
    assert event.metrics["stopped"] and event.metrics["stopping_distance_m"] > 15
    assert event.verdicts[0].status == "fail" and not result.integrity and not event.damage
    return result


def _groups(path: Path) -> list[tuple[int, int, int, int]]:
    """(start, end, first log time, last log time) of each chunk with its message indexes."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return [(c.chunk_start_offset, c.chunk_start_offset + c.chunk_length + c.message_index_length,
             c.message_start_time, c.message_end_time) for c in summary.chunk_indexes]


def _during_stop(path: Path, event) -> list[int]:
    """Indices of the chunks wholly inside the braking."""
    t0, t1 = LOG_EPOCH_NS + event.event.t_start_s * 1e9, LOG_EPOCH_NS + event.t_end_s * 1e9
    return [i for i, (_, _, a, b) in enumerate(_groups(path)) if t0 < a and b < t1]


def test_a_log_cut_inside_the_stop_never_passes(ebs, ebs_full, tmp_path):
    raw = ebs.read_bytes()
    inside = _during_stop(ebs, ebs_full.events[0])
    assert len(inside) >= 2
    (tmp_path / "runs").mkdir()
    judged = 0
    for i in inside:
        start, end, _, _ = _groups(ebs)[i]
        cut = _cut(ebs, tmp_path / "runs" / "cut.mcap", (start + end) // 2)
        log = read_log(cut)
        assert log.damaged(TRUNCATED)
        result = analyse_log(log, None, LIMIT)
        if not result.events:  # cut within 0.2 s of the trigger: too short to be an event, and it says why
            (rejected,) = result.rejected
            assert rejected.reason.startswith("the log ends ") and "while still braking" in rejected.reason
            continue
        judged += 1
        (event,) = result.events
        (verdict,) = event.verdicts
        assert verdict.status == "unavailable" and not result.passed
        assert verdict.reason.startswith("the log ends at ") and "while the car still brakes" in verdict.reason
        assert "(the file is truncated)" in verdict.reason
        assert event.metrics["stopping_distance_m"] is None and event.metrics["stopped"] is None
        assert not any("released" in note for note in event.notes)
        assert any(note.startswith("the log ends at") for note in event.notes)
        # the speed estimate is smoothed over the whole event: even its entry speed goes
        assert all(value is None for value in event.metrics.values())
        # a campaign run of it is in error, with the reason
        run = load_run(tmp_path, {"id": "r1", "case": "c", "status": "done", "log": "runs/cut.mcap",
                                  "criteria": {"stopping_distance_m": {"max": 10.0}}}).result
        assert run.in_error and run.error.startswith("damaged log: event 0: the log ends at")
        assert [v.status for v in run.verdicts] == ["unavailable"]
    assert judged >= 10


def test_a_log_cut_after_the_stop_keeps_its_metrics(ebs, ebs_full, tmp_path):
    start, end, a, _ = next(g for g in _groups(ebs) if g[2] > LOG_EPOCH_NS + (ebs_full.events[0].t_end_s + 0.6) * 1e9)
    result = analyse_log(read_log(_cut(ebs, tmp_path / "cut.mcap", start + 20)), None, LIMIT)
    (event,) = result.events
    assert event.verdicts[0].status == "fail" and not event.damage and not result.integrity
    for name, value in ebs_full.events[0].metrics.items():  # (the filter sees less standstill)
        assert event.metrics[name] == (pytest.approx(value, rel=1e-3) if isinstance(value, float) else value), name
    assert any("truncated" in w for w in result.warnings)


@pytest.mark.parametrize("how", ["dropped", "corrupt"])
def test_a_chunk_missing_inside_the_stop_makes_its_metrics_unavailable(ebs, ebs_full, tmp_path, how):
    raw = ebs.read_bytes()
    inside = _during_stop(ebs, ebs_full.events[0])
    i = inside[len(inside) // 2]  # about 0.8 s into the stop
    start, end, _, _ = _groups(ebs)[i]
    if how == "dropped":
        damaged = raw[:start] + raw[end:]
    else:
        damaged = bytearray(raw)
        damaged[(start + end) // 2] ^= 0x10
        damaged = bytes(damaged)
    path = tmp_path / "d.mcap"
    path.write_bytes(damaged)
    log = read_log(path)
    gaps = log.damaged(GAP)
    assert {g.topic for g in gaps} >= {"/sensors/imu", "/sensors/wheel_speed", "/control/ebs"}
    assert all("messages missing by sequence number" in g.message for g in gaps)
    result = analyse_log(log, None, LIMIT)
    (event,) = result.events
    for name in ("stopping_distance_m", "time_to_stop_s", "mean_decel_mps2", "mfdd_mps2", "energy_absorbed_j",
                 "stopped"):
        assert event.metrics[name] is None and event.unavailable[name].startswith("gap of "), name
        assert "inside the event" in event.unavailable[name]
    assert event.verdicts[0].status == "unavailable" and event.verdicts[0].reason.startswith("gap of ")
    # the speed estimate is smoothed over the whole event: even its entry speed goes
    assert all(value is None for value in event.metrics.values())
    assert result.integrity  # a run of it is in error
    summary = inspect_summary(log, None)
    assert any(t["gaps"] for t in summary["topics"]) and any(d["kind"] == GAP for d in summary["damage"])


def test_gaps_by_sample_period_without_sequence_numbers(ebs, ebs_full, tmp_path):
    """A logger that writes no sequence numbers: the gap is found from the sample period."""
    with open(ebs, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        metadata = list(reader.iter_metadata())
        messages = list(reader.iter_messages(log_time_order=False))
    t0, t1 = ebs_full.events[0].event.t_start_s + 0.4, ebs_full.events[0].event.t_start_s + 0.55
    path = tmp_path / "noseq.mcap"
    with open(path, "wb") as out:
        writer = Writer(out, chunk_size=32 * 1024)
        writer.start(profile="brakelab", library="test")
        ids = {}
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            sid = writer.register_schema(schema.name, schema.encoding, schema.data)
            ids[channel.id] = writer.register_channel(channel.topic, channel.message_encoding, sid)
        for record in metadata:
            writer.add_metadata(record.name, record.metadata)
        for _schema, channel, m in messages:
            if not (channel.topic == "/sensors/imu" and LOG_EPOCH_NS + t0 * 1e9 < m.log_time < LOG_EPOCH_NS + t1 * 1e9):
                writer.add_message(ids[channel.id], m.log_time, m.data, m.publish_time, 0)
        writer.finish()
    log = read_log(path)
    (gap,) = log.damaged(GAP)
    assert gap.topic == "/sensors/imu" and "samples missing at its 200 Hz" in gap.message
    assert gap.t0_s == pytest.approx(t0, abs=0.006) and gap.t1_s == pytest.approx(t1, abs=0.006)
    assert gap.quantities == ("accel_x_mps2", "accel_z_mps2", "pitch_rate_radps")
    (event,) = analyse_log(log, None, LIMIT).events
    assert event.metrics["stopping_distance_m"] is None
    assert event.unavailable["stopping_distance_m"].startswith("gap of 0.15 s in /sensors/imu at ")


@pytest.mark.parametrize("how", ["repeated", "repeated at the end", "swapped"])
def test_repeated_or_swapped_chunks_give_the_same_metrics_with_a_warning(ebs, ebs_full, tmp_path, how):
    raw = ebs.read_bytes()
    groups = _groups(ebs)
    i = _during_stop(ebs, ebs_full.events[0])[0]
    (a, b, _, _), (c, d, _, _) = groups[i], groups[i + 1]
    if how == "repeated":
        damaged = raw[:b] + raw[a:b] + raw[b:]
    elif how == "repeated at the end":
        end = groups[-1][1]
        damaged = raw[:end] + raw[a:d] + raw[end:]
    else:
        damaged = raw[:a] + raw[c:d] + raw[a:b] + raw[d:]
    path = tmp_path / "d.mcap"
    path.write_bytes(damaged)
    log = read_log(path)
    kind = OUT_OF_ORDER if how == "swapped" else DUPLICATE
    assert {d.topic for d in log.damaged(kind)} >= {"/sensors/imu", "/sensors/wheel_speed"}
    assert not log.damaged(GAP)
    full = read_log(ebs)
    assert [t["count"] for t in log.topics] == [t["count"] for t in full.topics]  # inspect counts each once
    for name, signal in full.signals.items():
        np.testing.assert_array_equal(log.signals[name].t_s, signal.t_s)
        np.testing.assert_array_equal(log.signals[name].values, signal.values)
    result = analyse_log(log, None, LIMIT)
    assert result.events[0].metrics == ebs_full.events[0].metrics and result.events[0].verdicts[0].status == "fail"
    assert any("duplicated messages" in w or "out of log-time order" in w for w in result.warnings)


def _with_data_crc(src: Path, dst: Path) -> Path:
    return _copy(src, dst, chunk_size=32 * 1024, enable_data_crcs=True)


def test_a_changed_metadata_digit_is_caught_by_the_data_section_crc(ebs, ebs_full, tmp_path):
    log_path = _with_data_crc(ebs, tmp_path / "crc.mcap")
    assert not read_log(log_path).damage
    raw = log_path.read_bytes()
    key = b'\\"rolling_radius_front_m\\":' if b'\\"rolling_radius_front_m\\"' in raw else b'"rolling_radius_front_m":'
    at = raw.index(key) + len(key)
    assert raw[at:at + 5] == b"0.203"
    damaged = tmp_path / "meta.mcap"
    damaged.write_bytes(raw[:at] + b"0.253" + raw[at + 5:])  # 99 km/h instead of 80 km/h, by the wheels
    log = read_log(damaged)
    assert log.metadata["vehicle"]["wheels"]["rolling_radius_front_m"] == 0.253
    assert log.damaged(CRC) and "data section CRC mismatch" in log.damaged(CRC)[0].message
    assert log.metadata_suspect and "rolling radius" in log.metadata_suspect
    result = analyse_log(log, None, LIMIT)
    (event,) = result.events
    assert all(v is None for v in event.metrics.values())
    assert event.verdicts[0].status == "unavailable" and "CRC" in event.verdicts[0].reason
    assert "--vehicle" in event.verdicts[0].reason and result.integrity
    # with the vehicle given, the log is analysed with it
    given = analyse_log(log, load_vehicle("fenice"), LIMIT)
    assert given.vehicle_source == "given" and any("cannot be trusted" in w for w in given.warnings)
    assert given.events[0].metrics["stopping_distance_m"] == pytest.approx(
        ebs_full.events[0].metrics["stopping_distance_m"], rel=1e-9)


def test_a_damaged_summary_is_noted_and_changes_nothing(ebs, ebs_full, tmp_path):
    raw = bytearray(ebs.read_bytes())
    with open(ebs, "rb") as f:
        f.seek(-8 - 29 + 9, io.SEEK_END)
        summary_start = int.from_bytes(f.read(8), "little")
    raw[summary_start + 30] ^= 0x01
    path = tmp_path / "s.mcap"
    path.write_bytes(bytes(raw))
    log = read_log(path)
    (damage,) = log.damage
    assert damage.kind == SUMMARY and "summary CRC mismatch" in damage.message
    result = analyse_log(log, None, LIMIT)
    assert result.events[0].metrics == ebs_full.events[0].metrics and not result.integrity


def test_garbage_appended_is_noted_and_changes_nothing(ebs, ebs_full, tmp_path):
    path = tmp_path / "g.mcap"
    path.write_bytes(ebs.read_bytes() + random.Random(1).randbytes(300))
    log = read_log(path)
    assert [d.kind for d in log.damage] == [SUMMARY]
    assert analyse_log(log, None, LIMIT).events[0].metrics == ebs_full.events[0].metrics


def test_metadata_record_damaged_is_flagged(ebs, tmp_path):
    log_path = _with_data_crc(ebs, tmp_path / "crc.mcap")
    raw = bytearray(log_path.read_bytes())
    at = raw.index(b'"vehicle"') if b'"vehicle"' in raw else raw.index(b"vehicle")
    raw[at - 6] ^= 0xFF  # a length field of the metadata's map: the record no longer parses
    path = tmp_path / "m.mcap"
    path.write_bytes(bytes(raw))
    log = read_log(path)
    assert log.damaged(METADATA)
    result = analyse_log(log, load_vehicle("fenice"), LIMIT)  # what `brakelab analyse` falls back to
    assert all(v.status == "unavailable" for e in result.events for v in e.verdicts)


def test_a_ros2_bag_goes_through_the_same_gap_logic(tmp_path):
    """A foreign log (CDR, ros2_driverless mapping, one sequence counter for all topics: gaps by
    the sample period): 0.3 s missing from every topic is a gap in each analysed one."""
    from test_ros2_logs import START_NS, _stop_values, _write_bag_file

    lo, hi = START_NS + 800_000_000, START_NS + 1_100_000_000
    path = tmp_path / "bag.mcap"
    _write_bag_file(path, _stop_values(), keep=lambda t: not lo <= t < hi)
    log = read_log(path, load_mapping("ros2_driverless"))
    gaps = {d.topic: d for d in log.damaged(GAP)}
    assert "/imu/data" in gaps and "/vehicle/wheel_speed/fl" in gaps
    for topic, gap in gaps.items():
        assert gap.t0_s < 0.8 and gap.t1_s >= 1.1 and "samples missing at its" in gap.message, topic
    assert gaps["/vehicle/wheel_speed/fl"].quantities == ("wheel_speed_fl_radps",)
    summary = inspect_summary(log, load_mapping("ros2_driverless"))
    assert all(t["gaps"] == 1 for t in summary["topics"] if t["name"] in gaps)


def test_brakelab_analyse_and_inspect_report_a_cut_log(ebs, ebs_full, tmp_path):
    import typer
    from typer.testing import CliRunner

    from brakelab.cli import analyse, inspect

    app = typer.Typer()

    @app.callback()
    def _main() -> None:
        """brakelab (test app)."""

    analyse.register(app)
    inspect.register(app)
    i = _during_stop(ebs, ebs_full.events[0])[-3]
    start, end, _, _ = _groups(ebs)[i]
    cut = _cut(ebs, tmp_path / "cut.mcap", (start + end) // 2)
    criteria = tmp_path / "c.yaml"
    criteria.write_text("stopping_distance_m: {max: 10}\n")
    result = CliRunner().invoke(app, ["analyse", str(cut), "--criteria", str(criteria)])
    assert result.exit_code == 1, result.output
    text = " ".join(result.output.split())
    assert "unavailable stopping_distance_m" in text and "while the car still brakes" in text
    assert "released" not in text
    result = CliRunner().invoke(app, ["inspect", str(cut)])
    assert result.exit_code == 0, result.output
    assert "damage:" in result.output and "truncated: 1:" in result.output
    result = CliRunner().invoke(app, ["inspect", str(ebs)])
    assert "damage: none found" in result.output
