"""The MCAP log writer against the contract: read back with the plain mcap reader."""

from __future__ import annotations

import ast
import io
import datetime
import json
import math
import re
import struct
import zlib
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import zstandard
from mcap.reader import make_reader
from mcap.stream_reader import CRCValidationError, StreamReader
from test_sensors import analytic_stop, exact_vehicle

import brakelab
from brakelab.api import write_run_log
from brakelab.errors import BrakelabDataError, BrakelabInputError
from brakelab.io import mcap_log
from brakelab.io.log_reader import read_log
from brakelab.io.log_schema import (ALL_TOPICS, FORMAT_VERSION, LOG_EPOCH_ISO, LOG_EPOCH_NS, METADATA_NAME, PROFILE,
                                    SENSOR_TOPICS, TRUTH_TOPICS, Field, Topic, json_schema, log_epoch_ns)
from brakelab.io.mcap_log import encode_topic, log_bytes, read_log_metadata, write_log
from brakelab.simulation.recording import log_contents, log_metadata
from brakelab.simulation.scenario import Scenario
from brakelab.simulation.sensors import sample_sensors, sample_truth
from brakelab.vehicle.model import Vehicle

TOPIC_ORDER = {t.name: i for i, t in enumerate(ALL_TOPICS)}


def read_all(path):
    """(header, summary, [(topic, schema, channel, message)]) with the plain mcap reader."""
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        header, summary = reader.get_header(), reader.get_summary()
        messages = list(reader.iter_messages(log_time_order=False))
    return header, summary, messages


def decoded(messages) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for _schema, channel, message in messages:
        out.setdefault(channel.topic, []).append(json.loads(message.data))
    return out


@pytest.fixture(scope="module")
def stop():
    return analytic_stop(scenario=Scenario(gnss=True), seed=4)


@pytest.fixture(scope="module")
def log(stop, tmp_path_factory):
    path = write_run_log(stop, tmp_path_factory.mktemp("log") / "stop.mcap")
    return path, *read_all(path)


def test_header_channels_and_schemas(log):
    path, header, summary, _messages = log
    assert header.profile == PROFILE
    assert sorted(c.topic for c in summary.channels.values()) == sorted(TOPIC_ORDER)
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == "json"
        assert schema.encoding == "jsonschema"
        topic = next(t for t in ALL_TOPICS if t.name == channel.topic)
        assert json.loads(schema.data) == json_schema(topic)
    assert not list(path.parent.glob(".*tmp*"))


def test_every_message_validates_against_its_schema(log):
    _path, _header, summary, messages = log
    validators = {
        cid: jsonschema.Draft202012Validator(json.loads(summary.schemas[c.schema_id].data))
        for cid, c in summary.channels.items()
    }
    for _schema, channel, message in messages:
        validators[channel.id].validate(json.loads(message.data))


def test_counts_times_sequence_and_global_order(log, stop):
    _path, _header, summary, messages = log
    samples = sample_sensors(stop, stop.seed) | sample_truth(stop)
    stats = summary.statistics
    assert stats.message_count == len(messages) == sum(len(d["t_s"]) for d in samples.values())
    by_topic = {c.topic: n for c, n in ((summary.channels[cid], n) for cid, n in stats.channel_message_counts.items())}
    assert by_topic == {topic: len(d["t_s"]) for topic, d in samples.items()}
    seen: dict[str, int] = {}
    previous = (-1, -1)
    for _schema, channel, message in messages:
        body = json.loads(message.data)
        assert message.log_time == message.publish_time == LOG_EPOCH_NS + round(body["t_s"] * 1e9)
        assert message.sequence == seen.get(channel.topic, 0)
        seen[channel.topic] = message.sequence + 1
        key = (message.log_time, TOPIC_ORDER[channel.topic])
        assert key > previous  # time order, equal times in topic order
        previous = key
    assert stats.message_start_time == LOG_EPOCH_NS
    assert stats.message_end_time == LOG_EPOCH_NS + math.floor(stop.t_s[-1] * 200) * 5_000_000  # last 200 Hz sample


def test_log_epoch_is_2026_01_01_utc(log):
    _path, _header, summary, _messages = log
    start = datetime.datetime.fromtimestamp(summary.statistics.message_start_time / 1e9, datetime.timezone.utc)
    assert start == datetime.datetime(2026, 1, 1, tzinfo=datetime.timezone.utc)
    assert LOG_EPOCH_ISO == "2026-01-01T00:00:00Z"
    assert log_epoch_ns(FORMAT_VERSION) == LOG_EPOCH_NS and log_epoch_ns("1") == 0  # format 1 counted from 0


def test_values_read_back(log, stop):
    _path, _header, _summary, messages = log
    samples = sample_sensors(stop, stop.seed) | sample_truth(stop)
    got = decoded(messages)
    for topic in ALL_TOPICS:
        rows = got[topic.name]
        np.testing.assert_allclose([r["t_s"] for r in rows], samples[topic.name]["t_s"], rtol=0, atol=1e-12)
        rtol = 10.0 ** (1 - mcap_log.significant_digits(topic))  # 12 digits; 9 in the truth topics
        for f in topic.fields:
            values = [r[f.name] for r in rows]
            if f.kind in ("boolean", "string"):
                assert values == samples[topic.name][f.name].tolist()
            else:
                np.testing.assert_allclose(values, samples[topic.name][f.name], rtol=rtol, atol=1e-12)


def test_messages_are_compact_canonical_json(log):
    _path, _header, _summary, messages = log
    for _schema, _channel, message in messages:
        assert message.data == json.dumps(json.loads(message.data), separators=(",", ":"), allow_nan=False).encode()


def test_quantised_sensor_values_print_short(log):
    _path, _header, _summary, messages = log
    wheel = [json.loads(m.data) for _s, c, m in messages if c.topic == "/sensors/wheel_speed"]
    for body in wheel:  # quantum 0.01 rad/s: at most two decimals in the text
        for name in ("fl_radps", "fr_radps", "rl_radps", "rr_radps"):
            text = repr(body[name])
            assert "e" not in text and len(text.partition(".")[2]) <= 2, text


def test_chunked_and_compressed(stop, tmp_path):
    long_run = analytic_stop(scenario=Scenario(initial_speed_kmh=30.0), decel_mps2=0.0, duration_s=20.0)
    path = write_run_log(long_run, tmp_path / "long.mcap")
    _header, summary, _messages = read_all(path)
    assert len(summary.chunk_indexes) > 3
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    sizes = [c.uncompressed_size for c in summary.chunk_indexes]
    # a chunk is closed by the first message that takes it past the chunk size (as mcap's Writer)
    assert all(mcap_log.CHUNK_SIZE_BYTES < size <= mcap_log.CHUNK_SIZE_BYTES + 4096 for size in sizes[:-1])
    assert sizes[-1] <= mcap_log.CHUNK_SIZE_BYTES + 4096
    assert all(c.compressed_size < c.uncompressed_size / 3 for c in summary.chunk_indexes)


def test_metadata_record(log, stop):
    path = log[0]
    meta = read_log_metadata(path)
    assert meta["brakelab_version"] == brakelab.__version__
    assert meta["format_version"] == FORMAT_VERSION
    assert Vehicle.model_validate(meta["vehicle"]) == stop.vehicle
    assert Scenario.model_validate(meta["scenario"]) == stop.scenario
    assert meta["seed"] == meta["simulation_seed"] == 4
    assert meta["record_dt_s"] == stop.record_dt_s
    assert meta["events"] == {"trigger_s": 0.5, "stop_s": pytest.approx(stop.events["stop_s"], rel=1e-11)}
    assert meta["truth_metrics"]["stopping_distance_m"] == pytest.approx(stop.metrics["stopping_distance_m"], rel=1e-11)
    with open(path, "rb") as stream:
        records = [m for m in make_reader(stream).iter_metadata() if m.name == METADATA_NAME]
    assert len(records) == 1
    assert all(isinstance(v, str) for v in records[0].metadata.values())


def test_metrics_are_rounded_to_a_stable_repr(tmp_path):
    result = analytic_stop(duration_s=1.0)
    result.metrics = {
        "a": 0.1 + 0.2, "n": np.int64(3), "nan": float("nan"), "list": [np.float64(1 / 3)], "ok": np.bool_(True),
    }
    meta = read_log_metadata(write_run_log(result, tmp_path / "m.mcap"))
    assert meta["truth_metrics"] == {"a": 0.3, "n": 3, "nan": None, "list": [0.333333333333], "ok": True}


def test_seed_argument_seeds_the_sensor_noise(stop, tmp_path):
    meta = read_log_metadata(write_run_log(stop, tmp_path / "s.mcap", seed=123))
    assert (meta["seed"], meta["simulation_seed"]) == (123, 4)


# ---------------------------------------------------------------------------- determinism


def test_same_inputs_and_seed_give_byte_identical_files(stop, tmp_path):
    a = write_run_log(stop, tmp_path / "a.mcap", seed=8)
    b = write_run_log(analytic_stop(scenario=Scenario(gnss=True), seed=4), tmp_path / "b.mcap", seed=8)
    assert a.read_bytes() == b.read_bytes()


def test_different_seed_changes_sensor_noise_not_truth(stop, tmp_path):
    a = decoded(read_all(write_run_log(stop, tmp_path / "a.mcap", seed=1))[2])
    b = decoded(read_all(write_run_log(stop, tmp_path / "b.mcap", seed=2))[2])
    for topic in ALL_TOPICS:
        if topic.truth or topic.name.startswith("/control/"):
            assert a[topic.name] == b[topic.name], topic.name
        else:
            assert a[topic.name] != b[topic.name], topic.name


# ---------------------------------------------------------------------------- options and encoding


def test_gnss_channel_only_when_asked(tmp_path):
    for gnss in (False, True):
        path = write_run_log(analytic_stop(scenario=Scenario(gnss=gnss), duration_s=1.0), tmp_path / f"g{gnss}.mcap")
        topics = {c.topic for c in read_all(path)[1].channels.values()}
        assert ("/sensors/gnss" in topics) is gnss
        assert topics >= {t.name for t in SENSOR_TOPICS if t.name != "/sensors/gnss"}


def test_nan_leaves_the_field_out(tmp_path):
    result = analytic_stop(exact_vehicle(), duration_s=1.0)
    result.channels["slip"] = result.channels["slip"].copy()
    result.channels["slip"][:, 1] = np.nan  # one wheel: the whole array is left out
    result.channels["v_mps"] = result.channels["v_mps"].copy()
    result.channels["v_mps"][result.t_s > 0.5] = np.nan
    _header, summary, messages = read_all(write_run_log(result, tmp_path / "nan.mcap"))
    assert b"null" not in b"".join(m.data for _s, _c, m in messages)
    wheels = [json.loads(m.data) for _s, c, m in messages if c.topic == "/truth/wheels"]
    assert wheels and all("slip" not in body and len(body["omega_radps"]) == 4 for body in wheels)
    vehicle = [json.loads(m.data) for _s, c, m in messages if c.topic == "/truth/vehicle"]
    assert all(("v_mps" in body) == (body["t_s"] <= 0.5) for body in vehicle)
    assert all("x_m" in body for body in vehicle)
    validators = {cid: jsonschema.Draft202012Validator(json.loads(summary.schemas[c.schema_id].data))
                  for cid, c in summary.channels.items()}
    for _schema, channel, message in messages:
        validators[channel.id].validate(json.loads(message.data))


def test_reader_takes_an_absent_number_as_nan(tmp_path):
    result = analytic_stop(exact_vehicle(), duration_s=1.0)
    result.channels["v_mps"] = result.channels["v_mps"].copy()
    result.channels["v_mps"][result.t_s > 0.5] = np.nan
    log = read_log(write_run_log(result, tmp_path / "nan.mcap"))
    speed = log.truth["/truth/vehicle.v_mps"]
    assert speed.t_s.max() == pytest.approx(0.5) and np.isfinite(speed.values).all()
    assert len(log.truth["/truth/vehicle.x_m"]) == 201  # the other fields of the same messages are all there
    drops = [w for w in log.warnings if "/truth/vehicle.v_mps" in w]
    assert len(drops) == 1 and "100 of 201 samples" in drops[0] and "without field" not in drops[0]


def test_schemas_have_one_type_per_field_and_refuse_null():
    """A missing number is left out (docs/log-format.md): a message without it validates, null does not."""
    for topic in ALL_TOPICS:
        schema = json_schema(topic)
        for name, prop in schema["properties"].items():
            assert isinstance(prop["type"], str), (topic.name, name)
            if prop["type"] == "array":
                assert isinstance(prop["items"]["type"], str), (topic.name, name)
        body = {"t_s": 0.0}
        for f in topic.fields:
            if f.kind in ("boolean", "string"):
                body[f.name] = {"boolean": True, "string": "x"}[f.kind]
        jsonschema.validate(body, schema)  # every number absent
        for f in topic.fields:
            if f.kind not in ("boolean", "string"):
                null = None if f.kind == "number" else [None] * (4 if f.kind == "array4" else 2)
                with pytest.raises(jsonschema.ValidationError):
                    jsonschema.validate(body | {f.name: null}, schema)


def test_encode_topic_matches_json_dumps_on_edge_values():
    topic = next(t for t in ALL_TOPICS if t.name == "/sensors/imu")
    data = {
        "t_s": np.array([0.0, 0.005, 1234.565]),
        "ax_mps2": np.array([-0.0, 1e-7, -123456.5]),
        "az_mps2": np.array([9.81, 0.1 + 0.2, 2.0]),
        "pitch_rate_radps": np.array([np.nan, 1.0, -1.5]),
    }
    rows = [json.loads(m) for m in encode_topic(topic, data)]
    assert rows[0] == {"t_s": 0, "ax_mps2": 0, "az_mps2": 9.81}  # NaN left out
    assert rows[1] == {"t_s": 0.005, "ax_mps2": 1e-7, "az_mps2": 0.3, "pitch_rate_radps": 1}
    assert rows[2] == {"t_s": 1234.565, "ax_mps2": -123456.5, "az_mps2": 2, "pitch_rate_radps": -1.5}
    assert encode_topic(topic, {k: v[:0] for k, v in data.items()}) == []


def test_infinite_value_is_an_error(tmp_path):
    result = analytic_stop(duration_s=1.0)
    result.channels["v_mps"] = np.full_like(result.channels["v_mps"], np.inf)
    with pytest.raises(ValueError, match="/truth/vehicle.v_mps: infinite"):
        write_run_log(result, tmp_path / "inf.mcap")


def _edge_values(rng: np.random.Generator, n: int) -> np.ndarray:
    """Values across magnitudes, with the cases %g treats specially and values near rounding ties."""
    magnitudes = 10.0 ** rng.uniform(-29, 29, n) * rng.choice([-1.0, 1.0], n)
    quantised = np.round(rng.normal(0, 300, n) / 0.01) * 0.01
    ties = (np.floor(rng.uniform(1e11, 1e12, n)) + 0.5) * 10.0 ** rng.integers(-20, 8, n).astype(float)
    special = np.array([
        0.0, -0.0, 1.0, -1.0, 0.1, 0.1 + 0.2, 1e-4, 9.99999999999e-5, 1e-5, 0.00012345678901234, 123456789012.0,
        999999999999.0, 999999999999.5, 1e12, 9.9999999999995, 9.9999999999994, 0.5, 2.5, 1e-7, 1e16, 1.5e-300,
        5e-324, 1.7976931348623157e308, 100.0, 1234.565, 109.44, -123456.5, 2.0 ** -30, 3.0e15, 7e-30, 4.2e30,
    ])
    return np.concatenate([magnitudes, quantised, ties, np.nextafter(ties, np.inf), special])


def test_numbers_print_exactly_as_printf_g12():
    """The compiled printer gives the bytes of Python's correctly rounded ``"%.12g"`` for every value."""
    rng = np.random.default_rng(20260101)
    values = _edge_values(rng, 4000)
    topic = Topic("/t", "test", tuple(Field(f"v{j}", "1", "value") for j in range(4)))
    rows = values[: len(values) // 4 * 4].reshape(-1, 4)
    t_s = np.arange(len(rows)) / 200
    data = {"t_s": t_s} | {f"v{j}": rows[:, j] for j in range(4)}
    got = encode_topic(topic, data)
    for k, (message, row) in enumerate(zip(got, rows)):
        t_text = "%.15g" % t_s[k]
        expected = "{" + f'"t_s":{t_text}' + "".join(f',"v{j}":' + "%.12g" % (v + 0.0) for j, v in enumerate(row)) + "}"
        assert message == expected.encode(), (k, row.tolist())


def test_truth_numbers_print_exactly_as_printf_g9():
    """Truth topics carry 9 significant digits: the bytes of Python's correctly rounded ``"%.9g"``,
    ties at the 9th digit included; the sensor topic of the same values keeps ``"%.12g"``."""
    rng = np.random.default_rng(20261220)
    ties9 = (np.floor(rng.uniform(1e8, 1e9, 1000)) + 0.5) * 10.0 ** rng.integers(-20, 8, 1000).astype(float)
    values = np.concatenate([_edge_values(rng, 2000), ties9, np.nextafter(ties9, -np.inf), [999999999.5, 1e9, 1.5e9]])
    rows = values[: len(values) // 4 * 4].reshape(-1, 4)
    t_s = np.arange(len(rows)) / 200
    data = {"t_s": t_s} | {f"v{j}": rows[:, j] for j in range(4)}
    fields = tuple(Field(f"v{j}", "1", "value") for j in range(4))
    for truth, fmt in ((True, "%.9g"), (False, "%.12g")):
        topic = Topic("/truth/t" if truth else "/t", "test", fields, truth=truth)
        assert mcap_log.significant_digits(topic) == (9 if truth else 12)
        for k, (message, row) in enumerate(zip(encode_topic(topic, data), rows)):
            numbers = "".join(f',"v{j}":' + fmt % (v + 0.0) for j, v in enumerate(row))
            assert message == ("{" + f'"t_s":{"%.15g" % t_s[k]}' + numbers + "}").encode(), (truth, k, row.tolist())


def test_sample_times_are_the_log_time_in_seconds():
    topic = next(t for t in SENSOR_TOPICS if t.name == "/sensors/gnss")
    t_s = np.array([0.0, 1e-9, 0.1234567894, 2.5, 1234.000000001, 86400.25])
    rows = [json.loads(m) for m in encode_topic(topic, {"t_s": t_s, "speed_mps": np.ones(6)})]
    assert [r["t_s"] for r in rows] == [0, 1e-9, 0.123456789, 2.5, 1234.000000001, 86400.25]


def test_writer_refuses_malformed_samples(tmp_path):
    samples, metadata = log_contents(analytic_stop(duration_s=0.5), 0)
    with pytest.raises(ValueError, match="not topics of the brakelab log format: /other"):
        log_bytes(samples | {"/other": {"t_s": np.zeros(1)}}, metadata)
    imu = dict(samples["/sensors/imu"])
    del imu["az_mps2"]
    with pytest.raises(ValueError, match="/sensors/imu.az_mps2: missing"):
        log_bytes(samples | {"/sensors/imu": imu}, metadata)
    imu = dict(samples["/sensors/imu"]) | {"ax_mps2": np.zeros(3)}
    with pytest.raises(ValueError, match=r"/sensors/imu.ax_mps2: shape \(3,\) for \d+ sample times"):
        log_bytes(samples | {"/sensors/imu": imu}, metadata)
    for bad in (np.nan, 2e9):
        imu = dict(samples["/sensors/imu"])
        imu["t_s"] = np.where(np.arange(len(imu["t_s"])) == 3, bad, imu["t_s"])
        with pytest.raises(ValueError, match="/sensors/imu.t_s: sample times must be finite, within 1e"):
            log_bytes(samples | {"/sensors/imu": imu}, metadata)
    path = write_log(tmp_path / "a.mcap", samples, metadata)
    assert path.read_bytes() == log_bytes(samples, metadata)


def test_only_the_given_topics_are_written(tmp_path):
    samples, metadata = log_contents(analytic_stop(duration_s=0.5), 0)
    path = write_log(tmp_path / "truth.mcap", {t.name: samples[t.name] for t in TRUTH_TOPICS}, metadata)
    _header, summary, messages = read_all(path)
    assert sorted(c.topic for c in summary.channels.values()) == sorted(t.name for t in TRUTH_TOPICS)
    assert len(messages) == sum(len(samples[t.name]["t_s"]) for t in TRUTH_TOPICS)


def test_io_does_not_call_the_sensor_models():
    """Sensor sampling belongs to the simulation: the log writer only writes what it is handed."""
    source = Path(mcap_log.__file__).read_text()
    imported = {node.module for node in ast.walk(ast.parse(source)) if isinstance(node, ast.ImportFrom)}
    imported |= {a.name for node in ast.walk(ast.parse(source)) if isinstance(node, ast.Import) for a in node.names}
    assert not [m for m in imported if m and m.startswith("brakelab.simulation")]


# ---------------------------------------------------------------------------- integrity


def _records(data: bytes, start: int, stop: int):
    """(opcode, record start, body) of the records in ``data[start:stop]``, parsed from scratch."""
    pos = start
    while pos < stop:
        op, length = struct.unpack_from("<BQ", data, pos)
        yield op, pos, data[pos + 9: pos + 9 + length]
        pos += 9 + length


def test_data_section_and_summary_crcs_are_filled_and_correct(log):
    data = log[0].read_bytes()
    assert data[:8] == data[-8:] == b"\x89MCAP0\r\n"
    footer_at = len(data) - 8 - 29
    op, length, summary_start, summary_offset_start, summary_crc = struct.unpack_from("<BQQQI", data, footer_at)
    assert (op, length) == (0x02, 20) and summary_start > 0 and summary_offset_start > summary_start
    records = list(_records(data, 8, footer_at))
    data_end = [(pos, body) for op, pos, body in records if op == 0x0F]
    assert len(data_end) == 1
    data_end_at, body = data_end[0]
    assert data_end_at + 9 + len(body) == summary_start
    data_crc = struct.unpack("<I", body)[0]
    assert data_crc != 0 and data_crc == zlib.crc32(data[:data_end_at])  # magic through the last data record
    assert summary_crc != 0 and summary_crc == zlib.crc32(data[summary_start:footer_at + 1 + 8 + 8 + 8])
    chunks = [body for op, _pos, body in records if op == 0x06]
    assert chunks
    for chunk in chunks:  # chunk CRCs: of the uncompressed records
        _t0, _t1, size, crc, n = struct.unpack_from("<QQQII", chunk)
        assert chunk[32:32 + n] == b"zstd"
        raw = zstandard.ZstdDecompressor().decompress(chunk[32 + n + 8:], max_output_size=size)
        assert len(raw) == size and crc == zlib.crc32(raw) != 0


def test_mcap_reader_checks_the_crcs_and_sees_damage(log, tmp_path):
    data = log[0].read_bytes()
    with open(log[0], "rb") as stream:
        assert sum(1 for _ in StreamReader(stream, validate_crcs=True).records) > 10
    at = data.index(b"rolling_radius")  # the vehicle, in the metadata record (outside the chunks)
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(data[:at] + b"R" + data[at + 1:])
    with open(damaged, "rb") as stream, pytest.raises(CRCValidationError):
        for _record in StreamReader(stream, validate_crcs=True).records:
            pass


# ---------------------------------------------------------------------------- files


def test_failed_write_leaves_an_earlier_log_untouched(tmp_path):
    path = write_run_log(analytic_stop(duration_s=1.0), tmp_path / "run.mcap")
    before = path.read_bytes()
    broken = analytic_stop(duration_s=1.5)
    broken.channels["soc"] = np.full_like(broken.channels["soc"], -np.inf)
    with pytest.raises(ValueError, match="infinite"):
        write_run_log(broken, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]  # no temporary file left


def test_successful_write_replaces_the_file_atomically(tmp_path):
    path = tmp_path / "run.mcap"
    path.write_bytes(b"old")
    write_run_log(analytic_stop(duration_s=1.0), path)
    assert path.read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


def test_missing_directory_is_a_clear_input_error(tmp_path):
    with pytest.raises(BrakelabInputError, match="directory does not exist"):
        write_run_log(analytic_stop(duration_s=0.5), tmp_path / "nope" / "run.mcap")


def test_read_metadata_errors(tmp_path):
    with pytest.raises(BrakelabInputError, match="no such log file"):
        read_log_metadata(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_text("not an mcap file at all")
    with pytest.raises(BrakelabDataError, match="not a readable MCAP log"):
        read_log_metadata(junk)


def test_foreign_mcap_has_no_brakelab_metadata(shared_data):
    paths = sorted((shared_data / "mcap-conformance").glob("One*/*-st-sum.mcap"))
    assert paths
    for path in paths:
        assert read_log_metadata(path) == {}, path.name


# ---------------------------------------------------------------------------- docs/log-format.md

DOC = Path(__file__).resolve().parents[1] / "docs" / "log-format.md"
KIND_LABEL = {
    "number": "number", "boolean": "boolean", "string": "string", "array4": "array[4] FL,FR,RL,RR", "array2": "array[2]",
}


def doc_section(text: str, heading: str) -> str:
    """The text from ``heading`` to the next heading."""
    start = text.index(heading)
    end = text.find("\n#", start + 1)
    return text[start: end if end > 0 else len(text)]


def test_docs_list_every_topic_and_field():
    text = DOC.read_text()
    for topic in ALL_TOPICS:
        heading = f"### `{topic.name}`" + (" (validation only)" if topic.truth else "")
        assert heading + "\n" in text, heading
        section = doc_section(text, heading)
        assert "| `t_s` | number | s |" in section
        for f in topic.fields:
            row = f"| `{f.name}` | {KIND_LABEL[f.kind]} | {f.unit} | {f.description} |"
            assert row in section, (topic.name, row)
        rows = [line for line in section.splitlines() if line.startswith("| `")]
        assert len(rows) == len(topic.fields) + 1, topic.name  # no field the contract does not have


def test_docs_rates_are_the_fenice_defaults():
    text = DOC.read_text()
    result = analytic_stop(scenario=Scenario(gnss=True), duration_s=1.0)  # FENICE
    counts = {t: len(d["t_s"]) - 1 for t, d in (sample_sensors(result, 0) | sample_truth(result)).items()}
    for topic, per_second in counts.items():
        label = "/truth/..." if topic.startswith("/truth/") else topic
        assert f"| `{label}` | {per_second} |" in text, topic


def test_docs_list_every_metadata_key(stop):
    text = doc_section(DOC.read_text(), "## Metadata record")
    for key in log_metadata(stop, 0):
        assert f"| `{key}` |" in text, key


# ---------------------------------------------------------------------------- a real simulated run


def test_real_run_log_validates_and_is_reproducible(tmp_path):
    from brakelab.io.vehicle_file import load_vehicle
    from brakelab.simulation.engine import simulate

    scenario = Scenario(gnss=True, strategy="series", initial_speed_kmh=60.0)
    run_a = simulate(load_vehicle("fenice"), scenario, seed=3)
    run_b = simulate(load_vehicle("fenice"), scenario, seed=3)
    a, b = write_run_log(run_a, tmp_path / "a.mcap"), write_run_log(run_b, tmp_path / "b.mcap")
    assert a.read_bytes() == b.read_bytes()
    _header, summary, messages = read_all(a)
    validators = {cid: jsonschema.Draft202012Validator(json.loads(summary.schemas[c.schema_id].data))
                  for cid, c in summary.channels.items()}
    for _schema, channel, message in messages:
        validators[channel.id].validate(json.loads(message.data))
    samples = sample_sensors(run_a, 3) | sample_truth(run_a)
    assert summary.statistics.message_count == sum(len(d["t_s"]) for d in samples.values())
    meta = read_log_metadata(a)
    assert meta["events"].keys() == run_a.events.keys()
    distance = run_a.metrics["stopping_distance_m"]
    assert meta["truth_metrics"]["stopping_distance_m"] == pytest.approx(distance, rel=1e-11)
    assert Scenario.model_validate(meta["scenario"]) == scenario
    demand = decoded(messages)["/control/demand"]
    assert {row["strategy"] for row in demand} == {"series"}


def test_monte_carlo_stop_reads_everywhere_and_stays_small():
    """The issue-13 Monte Carlo's stop (FENICE EBS at 43 km/h on a wet track): its bytes are
    deterministic, so the size bound holds exactly; mcap's reader reads it in full, by topic and
    by time range; every chunk keeps its message indexes (Foxglove's and Lichtblick's
    ``@mcap/core`` reader refuses a chunk without them) and is zstd; truth numbers have at most
    9 significant digits, sensor numbers keep theirs."""
    from brakelab.io.vehicle_file import load_vehicle
    from brakelab.simulation.engine import simulate

    vehicle = load_vehicle("fenice")
    vehicle = vehicle.model_copy(update={"brakes": vehicle.brakes.model_copy(update={"pad_friction": 0.42})})
    run = simulate(vehicle, Scenario(manoeuvre="ebs", initial_speed_kmh=43.0, surface="wet"), seed=13)
    data = log_bytes(*log_contents(run, 13))
    assert 200_000 < len(data) <= 258_000  # 256,444 bytes (253,816 before a locked stop slid on); 281,134 with the truth at 12 digits
    reader = make_reader(io.BytesIO(data), validate_crcs=True)
    summary = reader.get_summary()
    everything = list(reader.iter_messages())
    assert len(everything) == summary.statistics.message_count == 5531  # 5472 before a locked stop slid on
    times = [m.log_time for _s, _c, m in everything]
    assert times == sorted(times)
    by_topic = {}
    for _s, channel, message in everything:
        by_topic.setdefault(channel.topic, []).append(message)
    wheels = list(reader.iter_messages(topics=["/truth/wheels", "/sensors/imu"]))
    assert len(wheels) == len(by_topic["/truth/wheels"]) + len(by_topic["/sensors/imu"])
    start, end = times[0] + 1_000_000_000, times[0] + 2_000_000_000
    window = list(reader.iter_messages(starting_at=start, ending_before=end))
    assert window and len(window) == sum(start <= t < end for t in times)
    for index in summary.chunk_indexes:
        assert index.compression == "zstd" and index.message_index_offsets and index.message_index_length > 0
    assert sum(len(i.message_index_offsets) for i in summary.chunk_indexes) >= len(summary.channels)
    def significant(token: bytes) -> int:
        return len(token.partition(b"e")[0].replace(b".", b"").lstrip(b"-0").rstrip(b"0"))

    most = {}
    for _s, channel, message in everything:
        tokens = re.findall(rb"-?\d[\d.]*(?:e[-+]\d+)?", message.data.partition(b",")[2])  # after t_s
        key = channel.topic.startswith("/truth/")
        most[key] = max([most.get(key, 0)] + [significant(t) for t in tokens])
    assert most == {True: 9, False: 12}  # "%.9g" in /truth/..., "%.12g" elsewhere (the exact demand values)
