"""Reading logs: brakelab's own MCAP logs without configuration, foreign JSON logs through a
mapping file, mapping-file errors, memory, and ``brakelab inspect``.

brakelab logs are written by the real writer (:func:`brakelab.api.write_run_log`) from the
closed-form stop of ``test_sensors.analytic_stop``; the expected values are the writer's sensor
samples (:func:`sample_sensors`) converted to SI with the constants of ``brakelab.units``.
"""

from __future__ import annotations

import hashlib
import json
import math
import tracemalloc
from pathlib import Path

import numpy as np
import orjson
import pytest
import typer
from mcap.writer import CompressionType, Writer
from test_sensors import analytic_stop
from typer.testing import CliRunner

from brakelab.api import write_run_log
from brakelab.cli.inspect import register
from brakelab.errors import BrakelabInputError
from brakelab.io.log_data import QUANTITIES
from brakelab.io.log_reader import quantity_status, read_log
from brakelab.io.log_schema import SENSOR_TOPICS, TRUTH_TOPICS
from brakelab.io.mapping import SI_UNIT_OF, Mapping, builtin_mapping, bundled_mappings, load_mapping
from brakelab.io.mcap_log import read_log_metadata
from brakelab.simulation.scenario import Scenario
from brakelab.simulation.sensors import sample_sensors, sample_truth
from brakelab.units import PA_PER_BAR, RADPS_PER_RPM, UNIT_TO_SI

SEED = 7
LOG_SI_FACTOR = {"bar": PA_PER_BAR, "rpm": RADPS_PER_RPM}  # log units of the contract that are not SI


@pytest.fixture(scope="module")
def stop():
    return analytic_stop(scenario=Scenario(gnss=True), duration_s=22.0, seed=3)


@pytest.fixture(scope="module")
def log(stop, tmp_path_factory):
    return write_run_log(stop, tmp_path_factory.mktemp("log") / "stop.mcap", seed=SEED)


@pytest.fixture(scope="module")
def data(log):
    return read_log(log)


# ---------------------------------------------------------------------------- brakelab's own logs


def test_every_quantity_of_a_brakelab_log_without_configuration(stop, data):
    expected = sample_sensors(stop, SEED)
    assert data.source == "brakelab"
    assert set(data.signals) == set(QUANTITIES)
    for name, source in builtin_mapping().quantities.items():
        sample = expected[source.topic]
        signal = data.signals[name]
        np.testing.assert_array_equal(signal.t_s, sample["t_s"], err_msg=name)
        want = np.asarray(sample[source.field], dtype=float) * LOG_SI_FACTOR.get(source.unit, 1.0)
        np.testing.assert_allclose(signal.values, want, rtol=1e-15, atol=0, err_msg=name)
    assert not data.warnings


def test_the_names_of_the_contract(stop, data):
    s = sample_sensors(stop, SEED)
    np.testing.assert_array_equal(data.signals["wheel_speed_fl_radps"].values, s["/sensors/wheel_speed"]["fl_radps"])
    np.testing.assert_allclose(
        data.signals["brake_pressure_front_pa"].values, s["/sensors/brake_pressure"]["front_bar"] * 1e5
    )
    np.testing.assert_allclose(
        data.signals["motor_speed_rl_radps"].values, s["/sensors/motor"]["rl_speed_rpm"] * 2 * math.pi / 60, rtol=1e-14
    )
    np.testing.assert_array_equal(data.signals["accel_x_mps2"].values, s["/sensors/imu"]["ax_mps2"])
    np.testing.assert_array_equal(data.signals["demand_decel_mps2"].values, s["/control/demand"]["decel_request_mps2"])
    ebs = data.signals["ebs_triggered"].values
    np.testing.assert_array_equal(ebs, s["/control/ebs"]["triggered"].astype(float))
    assert 0 < ebs.sum() < len(ebs)  # the stop triggers the EBS part-way


def test_truth_is_kept_apart_and_arrays_keep_their_wheels(stop, data):
    truth = sample_truth(stop)
    assert all(not name.startswith("/truth") for name in data.signals)
    expected_keys = {f"{t.name}.{f.name}" for t in TRUTH_TOPICS for f in t.fields}
    assert set(data.truth) == expected_keys
    for topic in TRUTH_TOPICS:
        for f in topic.fields:
            got = data.truth[f"{topic.name}.{f.name}"]
            np.testing.assert_array_equal(got.t_s, truth[topic.name]["t_s"])
            np.testing.assert_allclose(got.values, truth[topic.name][f.name], rtol=1e-8, atol=1e-12)  # 9 digits
    assert data.truth["/truth/wheels.slip"].values.shape == (len(truth["/truth/wheels"]["t_s"]), 4)
    assert data.truth["/truth/powertrain.line_pressure_bar"].values.shape[1] == 2


def test_metadata_and_hash(log, data):
    written = read_log_metadata(log)
    for key in ("vehicle", "scenario", "events", "truth_metrics", "seed", "record_dt_s", "brakelab_version"):
        assert data.metadata[key] == written[key], key
    assert data.sha256 == hashlib.sha256(log.read_bytes()).hexdigest()


def test_topics_for_inspect(stop, data):
    by_name = {t["name"]: t for t in data.topics}
    expected = sample_sensors(stop, SEED) | sample_truth(stop)
    assert set(by_name) == set(expected)
    for name, sample in expected.items():
        entry = by_name[name]
        assert entry["count"] == len(sample["t_s"])
        assert entry["message_encoding"] == "json" and entry["schema_encoding"] == "jsonschema"
        assert entry["first_s"] == pytest.approx(sample["t_s"][0])
        assert entry["last_s"] == pytest.approx(sample["t_s"][-1])
    rate = stop.vehicle.sensors.wheel_speed.rate_hz
    assert by_name["/sensors/wheel_speed"]["rate_hz"] == pytest.approx(rate, rel=1e-9)


def test_builtin_mapping_follows_the_log_contract():
    fields = {(t.name, f.name): f for t in SENSOR_TOPICS for f in t.fields}
    mapping = builtin_mapping()
    assert set(mapping.quantities) == set(QUANTITIES)
    for name, source in mapping.quantities.items():
        assert (source.topic, source.field) in fields, name
        assert SI_UNIT_OF[source.unit] == QUANTITIES[name], name
        assert source.time == "t_s"


def test_progress_reports_bytes_up_to_the_total(tmp_path):
    log = write_run_log(analytic_stop(scenario=Scenario(gnss=True), duration_s=40.0), tmp_path / "long.mcap")
    calls = []
    read_log(log, progress=lambda done, total: calls.append((done, total)))
    size = log.stat().st_size
    assert size > 2**20 and len(calls) >= 2
    assert all(total == size for _, total in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls) and calls[-1][0] == size


def test_gnss_absent_is_simply_missing(tmp_path):
    data = read_log(write_run_log(analytic_stop(scenario=Scenario(gnss=False), duration_s=2.0), tmp_path / "a.mcap"))
    assert not data.has("gnss_speed_mps") and data.has("wheel_speed_fl_radps")
    status = quantity_status(data)
    assert status["gnss_speed_mps"] == {
        "found": False, "reason": "topic /sensors/gnss not in the log", "topic": "/sensors/gnss", "field": "speed_mps",
        "unit": "m/s",
    }
    assert status["accel_x_mps2"]["found"] and status["accel_x_mps2"]["samples"] == len(data.signals["accel_x_mps2"])


# ---------------------------------------------------------------------------- foreign JSON logs


WALL_EPOCH_NS = 1_700_000_000_123_456_789
LATENCY_NS = 4_000_000


def _foreign_json_log(path, n=400, rate_hz=100.0, chunked=True, shuffle=False, seed=0):
    """A logger of another team: its own topics, nested fields, non-SI units, wall-clock times."""
    rng = np.random.default_rng(seed)
    v_kmh = 60.0 - 20.0 * np.arange(n) / n + rng.normal(0, 0.1, n)
    rpm = rng.uniform(0, 900, (n, 4))
    ax_g = rng.normal(-0.5, 0.05, n)
    volts = rng.uniform(0.5, 4.5, n)  # pressure transducer output: psi = 500 V - 250
    log_ns = WALL_EPOCH_NS + np.rint(np.arange(n) * 1e9 / rate_hz).astype(np.int64)
    order = rng.permutation(n) if shuffle else np.arange(n)
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=4096 if chunked else 1 << 20, compression=CompressionType.LZ4,
                        use_chunking=chunked)
        writer.start(profile="", library="other-team-logger")
        can = writer.register_channel("/can/vehicle", "json", 0)
        imu = writer.register_channel("/imu", "json", 0)
        for i in order:
            stamp = int(log_ns[i]) - LATENCY_NS
            writer.add_message(can, int(log_ns[i]), orjson.dumps({
                "wheels": {"rpm": rpm[i].tolist()}, "gnss": {"v": [0.0, float(v_kmh[i])]},
                "brake": {"v": float(volts[i])},
            }), int(log_ns[i]))
            writer.add_message(imu, int(log_ns[i]), orjson.dumps({
                "header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": "imu"},
                "linear_acceleration": {"x": float(ax_g[i]), "y": 0.0, "z": 1.0},
            }), int(log_ns[i]))
        writer.finish()
    return {"t_s": (log_ns - log_ns[0]) / 1e9, "v_kmh": v_kmh, "rpm": rpm, "ax_g": ax_g, "volts": volts}


FOREIGN_MAPPING = {
    "quantities": {
        "wheel_speed_rl_radps": {"topic": "/can/vehicle", "field": "wheels.rpm[2]", "unit": "rpm"},
        "gnss_speed_mps": {"topic": "/can/vehicle", "field": "gnss.v[1]", "unit": "km/h"},
        "brake_pressure_front_pa": {"topic": "/can/vehicle", "field": "brake.v", "unit": "psi", "scale": 500.0,
                                    "offset": -250.0},
        "accel_x_mps2": {"topic": "/imu", "field": "linear_acceleration.x", "unit": "g", "scale": -1.0,
                         "time": "header"},
    }
}


@pytest.mark.parametrize("chunked", [True, False])
def test_foreign_json_log_through_a_mapping(tmp_path, chunked):
    truth = _foreign_json_log(tmp_path / "f.mcap", chunked=chunked)
    data = read_log(tmp_path / "f.mcap", Mapping.model_validate(FOREIGN_MAPPING))
    assert data.source == "mapped" and set(data.signals) == set(FOREIGN_MAPPING["quantities"])
    np.testing.assert_allclose(data.signals["wheel_speed_rl_radps"].values, truth["rpm"][:, 2] * 2 * math.pi / 60)
    np.testing.assert_allclose(data.signals["gnss_speed_mps"].values, truth["v_kmh"] / 3.6)
    np.testing.assert_allclose(data.signals["brake_pressure_front_pa"].values,
                               (truth["volts"] * 500 - 250) * 6894.757293168)
    np.testing.assert_allclose(data.signals["accel_x_mps2"].values, -truth["ax_g"] * 9.80665)
    # log times from the first message; header stamps on the same clock, LATENCY earlier
    np.testing.assert_allclose(data.signals["gnss_speed_mps"].t_s, truth["t_s"], atol=1e-9)
    np.testing.assert_allclose(data.signals["accel_x_mps2"].t_s, truth["t_s"] - LATENCY_NS / 1e9, atol=1e-9)
    assert not data.warnings


def test_messages_out_of_time_order_come_out_sorted(tmp_path):
    truth = _foreign_json_log(tmp_path / "f.mcap", shuffle=True, seed=5)
    data = read_log(tmp_path / "f.mcap", Mapping.model_validate(FOREIGN_MAPPING))
    np.testing.assert_allclose(data.signals["gnss_speed_mps"].t_s, truth["t_s"], atol=1e-9)
    np.testing.assert_allclose(data.signals["gnss_speed_mps"].values, truth["v_kmh"] / 3.6)


def test_missing_fields_and_bad_values_are_dropped_and_counted(tmp_path):
    path = tmp_path / "bad.mcap"
    payloads = [b'{"v": 1.5}', b'{"w": 2.0}', b'{"v": "fast"}', b'{"v": null}', b"not json", b"[1, 2]", b'{"v": 3.0}']
    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start()
        channel = writer.register_channel("/speed", "json", 0)
        for i, payload in enumerate(payloads):
            writer.add_message(channel, 10**9 + i * 10**8, payload, 0)
        writer.finish()
    data = read_log(path, Mapping.model_validate(
        {"quantities": {"gnss_speed_mps": {"topic": "/speed", "field": "v", "unit": "m/s"}}}
    ))
    np.testing.assert_array_equal(data.signals["gnss_speed_mps"].values, [1.5, 3.0])
    np.testing.assert_allclose(data.signals["gnss_speed_mps"].t_s, [0.0, 0.6])
    text = "\n".join(data.warnings)
    assert "/speed: 2 messages could not be decoded" in text
    assert "gnss_speed_mps: 5 of 7 samples from /speed dropped (1 without field 'v', 4 not decodable" in text


# ---------------------------------------------------------------------------- mapping files


def _write(tmp_path, text):
    path = tmp_path / "map.yaml"
    path.write_text(text)
    return path


GOOD_ENTRY = "{topic: /imu, field: linear_acceleration.x, unit: m/s^2}"


@pytest.mark.parametrize(
    "text, field, words",
    [
        ("quantities:\n  accel_x_mps: " + GOOD_ENTRY, "quantities.accel_x_mps",
         ["unknown quantity", "did you mean 'accel_x_mps2'"]),
        ("quantities:\n  wheel_speed_fl_radps: {topic: /w, field: data, unit: rmp}",
         "quantities.wheel_speed_fl_radps.unit", ["unknown unit", "did you mean 'rpm'", "found 'rmp'"]),
        ("quantities:\n  gnss_speed_mps: {topic: /g, field: data, unit: KM/H}", "quantities.gnss_speed_mps.unit",
         ["did you mean 'km/h'"]),
        ("quantities:\n  wheel_speed_fl_radps: {topic: /w, field: data, unit: km/h}",
         "quantities.wheel_speed_fl_radps.unit", ["measures m/s", "is in rad/s", "expected one of rad/s, rpm, deg/s"]),
        ("quantities:\n  accel_x_mps2: {topik: /imu, field: x, unit: g}", "quantities.accel_x_mps2.topik",
         ["unknown key", "did you mean 'topic'"]),
        ("quantites:\n  accel_x_mps2: " + GOOD_ENTRY, "quantites", ["unknown key", "did you mean 'quantities'"]),
        ("quantities:\n  accel_x_mps2: {topic: /imu, field: 'linear..x', unit: g}", "quantities.accel_x_mps2.field",
         ["not a field path"]),
        ("quantities:\n  accel_x_mps2: {topic: /imu, field: x, unit: g, time: stamp}", "quantities.accel_x_mps2.time",
         ["'log', 'header' or 't_s'"]),
        ("quantities:\n  accel_x_mps2: {field: x, unit: g}", "quantities.accel_x_mps2.topic",
         ["required key is missing"]),
        ("quantities:\n  accel_x_mps2: {topic: /i, field: x, unit: g, scale: .nan}", "quantities.accel_x_mps2.scale",
         ["finite"]),
        ("quantities:\n  gnss_speed_mps: {topic: /truth/vehicle, field: v_mps, unit: m/s}",
         "quantities.gnss_speed_mps.topic", ["truth topics validate analysis and cannot be its input"]),
    ],
)
def test_mapping_file_errors_name_file_field_and_fix(tmp_path, text, field, words):
    path = _write(tmp_path, text)
    with pytest.raises(BrakelabInputError) as info:
        load_mapping(path)
    err = info.value
    assert err.file == str(path) and err.field == field
    for word in words:
        assert word in str(err)


def test_mapping_file_that_is_not_a_mapping(tmp_path):
    with pytest.raises(BrakelabInputError, match="must be a mapping"):
        load_mapping(_write(tmp_path, "- a\n- b\n"))
    with pytest.raises(BrakelabInputError, match="not valid YAML"):
        load_mapping(_write(tmp_path, "quantities: {a: [\n"))
    with pytest.raises(BrakelabInputError, match="did you mean 'ros2_driverless'"):
        load_mapping("ros2_driverles")


def test_every_unit_has_its_si_unit():
    assert set(SI_UNIT_OF) == set(UNIT_TO_SI)
    assert set(QUANTITIES.values()) <= set(SI_UNIT_OF.values())


def test_docs_list_every_quantity_and_bundled_mapping():
    text = (Path(__file__).resolve().parents[1] / "docs" / "mappings.md").read_text()
    for name in [*QUANTITIES, *bundled_mappings()]:
        assert f"`{name}`" in text, name
    for unit, si in SI_UNIT_OF.items():
        if si in QUANTITIES.values():
            assert f"`{unit}`" in text, unit


def test_bundled_mappings_load():
    assert "ros2_driverless" in bundled_mappings()
    for name in bundled_mappings():
        mapping = load_mapping(name)
        assert mapping.label == f"<bundled {name}>" and mapping.quantities


# ---------------------------------------------------------------------------- memory


def _heavy_log(path, n_heavy):
    """A mapped 50 Hz speed next to an unmapped 2 kB 'camera' topic: the bulk is never kept."""
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        writer.start()
        speed = writer.register_channel("/speed", "json", 0)
        camera = writer.register_channel("/camera", "json", 0)
        blob = orjson.dumps({"pixels": "x" * 2000})
        for i in range(n_heavy):
            t = 10**9 + i * 5_000_000
            writer.add_message(camera, t, blob, t)
            if i % 4 == 0:
                writer.add_message(speed, t, orjson.dumps({"v": i * 1e-3}), t)
        writer.finish()


def test_memory_does_not_grow_with_the_log_beyond_the_data_kept(tmp_path):
    mapping = Mapping.model_validate(
        {"quantities": {"gnss_speed_mps": {"topic": "/speed", "field": "v", "unit": "m/s"}}}
    )
    peaks = {}
    for n in (4000, 16000):
        path = tmp_path / f"{n}.mcap"
        _heavy_log(path, n)
        tracemalloc.start()
        data = read_log(path, mapping)
        peaks[n] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert len(data.signals["gnss_speed_mps"]) == n // 4
    payload_growth = (16000 - 4000) * 2000  # bytes of payload more in the longer log (24 MB)
    assert peaks[16000] - peaks[4000] < 0.05 * payload_growth, peaks


# ---------------------------------------------------------------------------- brakelab inspect


@pytest.fixture(scope="module")
def cli():
    app = typer.Typer()

    @app.callback()
    def _main() -> None:
        """brakelab (test app)."""

    register(app)
    return app


def test_inspect_plain_output(cli, log):
    result = CliRunner().invoke(cli, ["inspect", str(log)])
    assert result.exit_code == 0, result.output
    out = result.output
    assert "source: brakelab" in out and "/sensors/wheel_speed" in out and "brakelab.sensors.imu" in out
    assert "quantities for analysis (20 found" in out
    assert "\x1b[" not in out  # no terminal codes when not a TTY


def test_inspect_json(cli, log, data):
    result = CliRunner().invoke(cli, ["inspect", "--json", str(log)])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["log"] == {"path": str(log), "sha256": data.sha256, "source": "brakelab"}
    assert summary["topics"] == data.topics
    assert set(summary["quantities"]["found"]) == set(QUANTITIES) and summary["quantities"]["missing"] == {}
    assert summary["duration_s"] == pytest.approx(22.0)
    assert summary["messages"] == sum(t["count"] for t in data.topics)


def test_inspect_bad_inputs_exit_2_without_traceback(cli, log, tmp_path):
    not_mcap = tmp_path / "notes.mcap"
    not_mcap.write_text("hello")
    result = CliRunner().invoke(cli, ["inspect", str(not_mcap), str(log)])
    assert result.exit_code == 2
    assert "not an MCAP file" in result.output and "Traceback" not in result.output
    assert "/sensors/wheel_speed" in result.output  # the good log is still inspected
    result = CliRunner().invoke(cli, ["inspect", "--mapping", str(tmp_path / "none.yaml"), str(log)])
    assert result.exit_code == 2 and "no such mapping file" in result.output


def test_inspect_foreign_log_lists_what_is_missing(cli, tmp_path):
    _foreign_json_log(tmp_path / "f.mcap")
    mapping = tmp_path / "m.yaml"
    mapping.write_text(json.dumps(FOREIGN_MAPPING))  # JSON is YAML
    result = CliRunner().invoke(cli, ["inspect", "--json", "--mapping", str(mapping), str(tmp_path / "f.mcap")])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["mapping"] == str(mapping)
    assert set(summary["quantities"]["found"]) == set(FOREIGN_MAPPING["quantities"])
    assert summary["quantities"]["missing"]["soc"] == f"not in the mapping {mapping}"
    assert summary["quantities"]["found"]["gnss_speed_mps"]["rate_hz"] == pytest.approx(100.0)
    assert {t["name"]: t["count"] for t in summary["topics"]} == {"/can/vehicle": 400, "/imu": 400}



def test_the_reader_magic_is_the_mcap_library_s():
    """The reader keeps its own copy of the MCAP magic (importing mcap.writer for it cost start-up)."""
    from mcap.writer import MCAP0_MAGIC

    from brakelab.io import log_reader

    assert log_reader.MCAP0_MAGIC == MCAP0_MAGIC
