"""The MCAP log writer against the contract: read back with the plain mcap reader."""

from __future__ import annotations

import json
import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from test_sensors import analytic_stop, exact_vehicle

import brakelab
from brakelab.errors import BrakelabDataError, BrakelabInputError
from brakelab.io.log_schema import ALL_TOPICS, FORMAT_VERSION, METADATA_NAME, PROFILE, SENSOR_TOPICS, json_schema
from brakelab.io.mcap_log import encode_topic, log_metadata, read_log_metadata, write_log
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
    path = write_log(stop, tmp_path_factory.mktemp("log") / "stop.mcap")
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
        assert message.log_time == message.publish_time == round(body["t_s"] * 1e9)
        assert message.sequence == seen.get(channel.topic, 0)
        seen[channel.topic] = message.sequence + 1
        key = (message.log_time, TOPIC_ORDER[channel.topic])
        assert key > previous  # time order, equal times in topic order
        previous = key
    assert stats.message_start_time == 0
    assert stats.message_end_time == math.floor(stop.t_s[-1] * 200) * 5_000_000  # last 200 Hz sample


def test_values_read_back(log, stop):
    _path, _header, _summary, messages = log
    samples = sample_sensors(stop, stop.seed) | sample_truth(stop)
    got = decoded(messages)
    for topic in ALL_TOPICS:
        rows = got[topic.name]
        np.testing.assert_allclose([r["t_s"] for r in rows], samples[topic.name]["t_s"], rtol=0, atol=1e-12)
        for f in topic.fields:
            values = [r[f.name] for r in rows]
            if f.kind in ("boolean", "string"):
                assert values == samples[topic.name][f.name].tolist()
            else:
                np.testing.assert_allclose(values, samples[topic.name][f.name], rtol=1e-11, atol=1e-12)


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
    path = write_log(long_run, tmp_path / "long.mcap")
    _header, summary, _messages = read_all(path)
    assert len(summary.chunk_indexes) > 3
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    assert all(c.uncompressed_size <= 256 * 1024 + 4096 for c in summary.chunk_indexes)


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
    meta = read_log_metadata(write_log(result, tmp_path / "m.mcap"))
    assert meta["truth_metrics"] == {"a": 0.3, "n": 3, "nan": None, "list": [0.333333333333], "ok": True}


def test_seed_argument_seeds_the_sensor_noise(stop, tmp_path):
    meta = read_log_metadata(write_log(stop, tmp_path / "s.mcap", seed=123))
    assert (meta["seed"], meta["simulation_seed"]) == (123, 4)


# ---------------------------------------------------------------------------- determinism


def test_same_inputs_and_seed_give_byte_identical_files(stop, tmp_path):
    a = write_log(stop, tmp_path / "a.mcap", seed=8)
    b = write_log(analytic_stop(scenario=Scenario(gnss=True), seed=4), tmp_path / "b.mcap", seed=8)
    assert a.read_bytes() == b.read_bytes()


def test_different_seed_changes_sensor_noise_not_truth(stop, tmp_path):
    a = decoded(read_all(write_log(stop, tmp_path / "a.mcap", seed=1))[2])
    b = decoded(read_all(write_log(stop, tmp_path / "b.mcap", seed=2))[2])
    for topic in ALL_TOPICS:
        if topic.truth or topic.name.startswith("/control/"):
            assert a[topic.name] == b[topic.name], topic.name
        else:
            assert a[topic.name] != b[topic.name], topic.name


# ---------------------------------------------------------------------------- options and encoding


def test_gnss_channel_only_when_asked(tmp_path):
    for gnss in (False, True):
        path = write_log(analytic_stop(scenario=Scenario(gnss=gnss), duration_s=1.0), tmp_path / f"g{gnss}.mcap")
        topics = {c.topic for c in read_all(path)[1].channels.values()}
        assert ("/sensors/gnss" in topics) is gnss
        assert topics >= {t.name for t in SENSOR_TOPICS if t.name != "/sensors/gnss"}


def test_nan_is_written_as_null(tmp_path):
    result = analytic_stop(exact_vehicle(), duration_s=1.0)
    result.channels["slip"] = result.channels["slip"].copy()
    result.channels["slip"][:, 1] = np.nan
    _header, _summary, messages = read_all(write_log(result, tmp_path / "nan.mcap"))
    wheels = [json.loads(m.data) for _s, c, m in messages if c.topic == "/truth/wheels"]
    assert all(body["slip"][1] is None and body["slip"][0] == 0 for body in wheels)


def test_schemas_allow_null_for_every_number():
    """NaN is written as null (docs/log-format.md), so a message with null numbers must validate."""
    for topic in ALL_TOPICS:
        body = {"t_s": 0.0}
        for f in topic.fields:
            body[f.name] = {"boolean": True, "string": "x", "array4": [None] * 4, "array2": [None] * 2}.get(f.kind)
        jsonschema.validate(body, json_schema(topic))


def test_encode_topic_matches_json_dumps_on_edge_values():
    topic = next(t for t in ALL_TOPICS if t.name == "/sensors/imu")
    data = {
        "t_s": np.array([0.0, 0.005, 1234.565]),
        "ax_mps2": np.array([-0.0, 1e-7, -123456.5]),
        "az_mps2": np.array([9.81, 0.1 + 0.2, 2.0]),
        "pitch_rate_radps": np.array([np.nan, 1.0, -1.5]),
    }
    rows = [json.loads(m) for m in encode_topic(topic, data)]
    assert rows[0] == {"t_s": 0, "ax_mps2": 0, "az_mps2": 9.81, "pitch_rate_radps": None}
    assert rows[1] == {"t_s": 0.005, "ax_mps2": 1e-7, "az_mps2": 0.3, "pitch_rate_radps": 1}
    assert rows[2] == {"t_s": 1234.565, "ax_mps2": -123456.5, "az_mps2": 2, "pitch_rate_radps": -1.5}
    assert encode_topic(topic, {k: v[:0] for k, v in data.items()}) == []


def test_infinite_value_is_an_error(tmp_path):
    result = analytic_stop(duration_s=1.0)
    result.channels["v_mps"] = np.full_like(result.channels["v_mps"], np.inf)
    with pytest.raises(ValueError, match="/truth/vehicle.v_mps: infinite"):
        write_log(result, tmp_path / "inf.mcap")


# ---------------------------------------------------------------------------- files


def test_failed_write_leaves_an_earlier_log_untouched(tmp_path):
    path = write_log(analytic_stop(duration_s=1.0), tmp_path / "run.mcap")
    before = path.read_bytes()
    broken = analytic_stop(duration_s=1.5)
    broken.channels["soc"] = np.full_like(broken.channels["soc"], -np.inf)
    with pytest.raises(ValueError, match="infinite"):
        write_log(broken, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]  # no temporary file left


def test_successful_write_replaces_the_file_atomically(tmp_path):
    path = tmp_path / "run.mcap"
    path.write_bytes(b"old")
    write_log(analytic_stop(duration_s=1.0), path)
    assert path.read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


def test_missing_directory_is_a_clear_input_error(tmp_path):
    with pytest.raises(BrakelabInputError, match="directory does not exist"):
        write_log(analytic_stop(duration_s=0.5), tmp_path / "nope" / "run.mcap")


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
    a, b = write_log(run_a, tmp_path / "a.mcap"), write_log(run_b, tmp_path / "b.mcap")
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
