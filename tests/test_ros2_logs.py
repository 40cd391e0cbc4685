"""ROS 2 logs: CDR messages with ros2msg schemas through the bundled ``ros2_driverless`` mapping.

The bag is generated here with ``mcap_ros2.writer.Writer`` (real CDR encoding, the ros2msg
schema text of sensor_msgs/msg/Imu with its dependencies), as one ``.mcap`` file and as a
rosbag2 directory (metadata.yaml and two files). Real bags of ros2/rosbag2's test resources
check the decoding against mcap-ros2-support's own reader and the warnings for what cannot be
decoded.
"""

from __future__ import annotations

import hashlib
import json
import math
import sqlite3

import numpy as np
import pytest
import typer
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer
from typer.testing import CliRunner

from brakelab.cli.inspect import register
from brakelab.errors import BrakelabDataError
from brakelab.io.log_data import QUANTITIES
from brakelab.io.log_reader import read_log
from brakelab.io.mapping import Mapping, load_mapping

SEP = "=" * 80 + "\n"
IMU_MSGDEF = (
    "std_msgs/Header header\n"
    "geometry_msgs/Quaternion orientation\n"
    "float64[9] orientation_covariance\n"
    "geometry_msgs/Vector3 angular_velocity\n"
    "float64[9] angular_velocity_covariance\n"
    "geometry_msgs/Vector3 linear_acceleration\n"
    "float64[9] linear_acceleration_covariance\n"
    + SEP + "MSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\n"
    "string frame_id\n"
    + SEP + "MSG: builtin_interfaces/Time\n"
    "int32 sec\n"
    "uint32 nanosec\n"
    + SEP + "MSG: geometry_msgs/Quaternion\n"
    "float64 x 0\n"
    "float64 y 0\n"
    "float64 z 0\n"
    "float64 w 1\n"
    + SEP + "MSG: geometry_msgs/Vector3\n"
    "float64 x\n"
    "float64 y\n"
    "float64 z\n"
)
FLOAT32_MSGDEF = "float32 data\n"
BOOL_MSGDEF = "bool data\n"

START_NS = 1_718_000_000_000_000_000  # wall clock of the car's computer
IMU_LATENCY_NS = 2_000_000
DURATION_S = 2.0
RATES_HZ = {"imu": 200, "wheel": 200, "pressure": 200, "motor": 100, "bms": 50, "gnss": 10, "decel": 100, "ebs": 10}
WHEELS = ("fl", "fr", "rl", "rr")

# std_msgs/msg/Float32 topic -> (rate key, the quantity it feeds)
FLOAT_TOPICS = {
    **{f"/vehicle/wheel_speed/{w}": ("wheel", f"wheel_speed_{w}_radps") for w in WHEELS},
    "/vehicle/brake_pressure/front": ("pressure", "brake_pressure_front_pa"),
    "/vehicle/brake_pressure/rear": ("pressure", "brake_pressure_rear_pa"),
    "/vehicle/motor/rl/torque": ("motor", "motor_torque_rl_nm"),
    "/vehicle/motor/rr/torque": ("motor", "motor_torque_rr_nm"),
    "/vehicle/motor/rl/speed": ("motor", "motor_speed_rl_radps"),
    "/vehicle/motor/rr/speed": ("motor", "motor_speed_rr_radps"),
    "/vehicle/accumulator/voltage": ("bms", "battery_voltage_v"),
    "/vehicle/accumulator/current": ("bms", "battery_current_a"),
    "/vehicle/accumulator/soc": ("bms", "soc"),
    "/gnss/speed": ("gnss", "gnss_speed_mps"),
    "/control/decel_request": ("decel", "demand_decel_mps2"),
}
# value in the logged unit -> SI, written out independently of brakelab.units
RPM = 2 * math.pi / 60
TO_SI = {
    **{f"wheel_speed_{w}_radps": RPM for w in WHEELS}, "motor_speed_rl_radps": RPM, "motor_speed_rr_radps": RPM,
    "brake_pressure_front_pa": 1e5, "brake_pressure_rear_pa": 1e5, "soc": 0.01, "gnss_speed_mps": 1 / 3.6,
}

def _times(rate_hz: int) -> np.ndarray:
    return START_NS + np.rint(np.arange(int(DURATION_S * rate_hz)) * 1e9 / rate_hz).astype(np.int64)


def _stop_values(seed: int = 11) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Logged values [logged unit] of each topic of the ros2_driverless stack, with log times."""
    rng = np.random.default_rng(seed)
    out = {}
    for topic, (rate, _quantity) in FLOAT_TOPICS.items():
        t = _times(RATES_HZ[rate])
        out[topic] = (t, rng.uniform(-50.0, 900.0, len(t)))
    t = _times(RATES_HZ["imu"])
    out["/imu/data"] = (t, rng.normal([-7.5, 0.1, 9.81], [0.3, 0.05, 0.1], (len(t), 3)))
    t = _times(RATES_HZ["ebs"])
    out["/vehicle/ebs/triggered"] = (t, (np.arange(len(t)) >= len(t) // 3).astype(float))
    return out


def _write_bag_file(path, values, keep=lambda t: True) -> None:
    """The messages of ``values`` whose log time passes ``keep``, in global time order."""
    events = []
    for topic, (t, v) in values.items():
        events += [(int(ti), topic, vi) for ti, vi in zip(t, v) if keep(ti)]
    events.sort(key=lambda e: (e[0], e[1]))
    with open(path, "wb") as stream:
        writer = Ros2Writer(stream, chunk_size=16 * 1024)
        imu = writer.register_msgdef("sensor_msgs/msg/Imu", IMU_MSGDEF)
        f32 = writer.register_msgdef("std_msgs/msg/Float32", FLOAT32_MSGDEF)
        boolean = writer.register_msgdef("std_msgs/msg/Bool", BOOL_MSGDEF)
        for seq, (t, topic, v) in enumerate(events):
            if topic == "/imu/data":
                stamp = t - IMU_LATENCY_NS
                msg = {
                    "header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": "imu_link"},
                    "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                    "orientation_covariance": [0.0] * 9,
                    "angular_velocity": {"x": 0.0, "y": float(v[1]) * 0.01, "z": 0.0},
                    "angular_velocity_covariance": [0.0] * 9,
                    "linear_acceleration": {"x": float(v[0]), "y": 0.0, "z": float(v[2])},
                    "linear_acceleration_covariance": [0.0] * 9,
                }
                writer.write_message(topic, imu, msg, log_time=t, publish_time=t, sequence=seq)
            elif topic == "/vehicle/ebs/triggered":
                writer.write_message(topic, boolean, {"data": bool(v)}, log_time=t, publish_time=t, sequence=seq)
            else:
                writer.write_message(topic, f32, {"data": float(v)}, log_time=t, publish_time=t, sequence=seq)
        writer.finish()


def _metadata_yaml(files: list[str], storage: str = "mcap", **extra) -> str:
    info = {
        "version": 5, "storage_identifier": storage,
        "duration": {"nanoseconds": int(DURATION_S * 1e9)}, "starting_time": {"nanoseconds_since_epoch": START_NS},
        "message_count": 0, "topics_with_message_count": [], "compression_format": "", "compression_mode": "",
        "relative_file_paths": files, **extra,
    }
    return yaml.safe_dump({"rosbag2_bagfile_information": info})


@pytest.fixture(scope="module")
def values():
    return _stop_values()


@pytest.fixture(scope="module")
def bag_file(values, tmp_path_factory):
    path = tmp_path_factory.mktemp("ros2") / "stop.mcap"
    _write_bag_file(path, values)
    return path


@pytest.fixture(scope="module")
def bag_dir(values, tmp_path_factory):
    folder = tmp_path_factory.mktemp("bag") / "stop_bag"
    folder.mkdir()
    split = START_NS + int(DURATION_S * 1e9 / 2)
    _write_bag_file(folder / "stop_bag_0.mcap", values, keep=lambda t: t < split)
    _write_bag_file(folder / "stop_bag_1.mcap", values, keep=lambda t: t >= split)
    (folder / "metadata.yaml").write_text(_metadata_yaml(["stop_bag_0.mcap", "stop_bag_1.mcap"]))
    return folder


@pytest.fixture(scope="module")
def mapping():
    return load_mapping("ros2_driverless")


def _expected(values, quantity: str) -> tuple[np.ndarray, np.ndarray]:
    """(t [s from the first message], value [SI]) expected for a Float32 or Bool quantity."""
    topic = next((tp for tp, (_rate, q) in FLOAT_TOPICS.items() if q == quantity), "/vehicle/ebs/triggered")
    t, v = values[topic]
    logged = v.astype(np.float32).astype(float) if topic in FLOAT_TOPICS else v  # Float32 on the wire
    return (t - START_NS) / 1e9, logged * TO_SI.get(quantity, 1.0)


def test_ros2_bag_values_round_trip_with_units(bag_file, values, mapping):
    data = read_log(bag_file, mapping)
    assert data.source == "mapped" and not data.warnings
    assert set(data.signals) == set(mapping.quantities) == set(QUANTITIES) - {"pedal_travel"}
    for quantity in set(mapping.quantities) - {"accel_x_mps2", "accel_z_mps2", "pitch_rate_radps"}:
        t, v = _expected(values, quantity)
        np.testing.assert_allclose(data.signals[quantity].t_s, t, atol=1e-9, err_msg=quantity)
        np.testing.assert_allclose(data.signals[quantity].values, v, rtol=1e-12, err_msg=quantity)
    assert set(np.unique(data.signals["ebs_triggered"].values)) == {0.0, 1.0}


def test_imu_from_sensor_msgs_imu_stamped_by_its_header(bag_file, values, mapping):
    data = read_log(bag_file, mapping)
    t, v = values["/imu/data"]
    for quantity, column, factor in (("accel_x_mps2", 0, 1.0), ("accel_z_mps2", 2, 1.0), ("pitch_rate_radps", 1, 0.01)):
        signal = data.signals[quantity]
        np.testing.assert_allclose(signal.t_s, (t - START_NS - IMU_LATENCY_NS) / 1e9, atol=1e-9)
        np.testing.assert_allclose(signal.values, v[:, column] * factor, rtol=1e-15)
    assert data.signals["accel_x_mps2"].values.mean() < 0  # REP 103: braking reads negative x


def test_topics_of_a_ros2_bag(bag_file, values, mapping):
    data = read_log(bag_file, mapping)
    topics = {t["name"]: t for t in data.topics}
    assert set(topics) == set(values)
    assert topics["/imu/data"]["schema"] == "sensor_msgs/msg/Imu"
    assert topics["/gnss/speed"]["schema"] == "std_msgs/msg/Float32"
    assert topics["/vehicle/ebs/triggered"]["schema"] == "std_msgs/msg/Bool"
    assert all(t["schema_encoding"] == "ros2msg" and t["message_encoding"] == "cdr" for t in topics.values())
    assert topics["/vehicle/motor/rl/speed"]["count"] == len(values["/vehicle/motor/rl/speed"][0])
    assert topics["/vehicle/accumulator/soc"]["rate_hz"] == pytest.approx(RATES_HZ["bms"])


def test_rosbag2_directory_reads_as_the_single_file(bag_dir, bag_file, mapping):
    whole = read_log(bag_file, mapping)
    split = read_log(bag_dir, mapping)
    assert not split.warnings and set(split.signals) == set(whole.signals)
    for name, signal in whole.signals.items():
        np.testing.assert_array_equal(split.signals[name].t_s, signal.t_s, err_msg=name)
        np.testing.assert_array_equal(split.signals[name].values, signal.values, err_msg=name)
    joined = (bag_dir / "stop_bag_0.mcap").read_bytes() + (bag_dir / "stop_bag_1.mcap").read_bytes()
    assert split.sha256 == hashlib.sha256(joined).hexdigest()
    assert {t["name"]: t["count"] for t in split.topics} == {t["name"]: t["count"] for t in whole.topics}


def test_rosbag2_metadata_problems(bag_dir, tmp_path, mapping):
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "a_0.mcap").write_bytes((bag_dir / "stop_bag_0.mcap").read_bytes())
    (partial / "metadata.yaml").write_text(_metadata_yaml(["a_0.mcap", "a_1.mcap"]))
    data = read_log(partial, mapping)
    assert any("files of the bag not found: a_1.mcap" in w for w in data.warnings)
    assert data.has("wheel_speed_fl_radps")

    sqlite_bag = tmp_path / "sqlite_bag"
    sqlite_bag.mkdir()
    with sqlite3.connect(sqlite_bag / "sqlite_bag_0.db3") as db:
        db.execute("CREATE TABLE messages (id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB)")
    (sqlite_bag / "metadata.yaml").write_text(_metadata_yaml(["sqlite_bag_0.db3"], storage="sqlite3"))
    with pytest.raises(BrakelabDataError, match="storage 'sqlite3' is not read"):
        read_log(sqlite_bag)
    (sqlite_bag / "metadata.yaml").unlink()
    with pytest.raises(BrakelabDataError, match="sqlite3 bag"):
        read_log(sqlite_bag)
    with pytest.raises(BrakelabDataError, match="an SQLite database"):
        read_log(sqlite_bag / "sqlite_bag_0.db3")

    compressed = tmp_path / "compressed"
    compressed.mkdir()
    (compressed / "metadata.yaml").write_text(
        _metadata_yaml(["c_0.mcap.zstd"], compression_format="zstd", compression_mode="FILE")
    )
    with pytest.raises(BrakelabDataError, match="compressed as a whole"):
        read_log(compressed)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(BrakelabDataError, match="not a rosbag2 directory"):
        read_log(empty)


# ---------------------------------------------------------------------------- real rosbag2 bags


def _mcap_ros2_values(path, topic, field):
    """(log times [ns], values) decoded by mcap-ros2-support's own reader."""
    out_t, out_v = [], []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, _channel, message, decoded in reader.iter_decoded_messages(topics=[topic]):
            out_t.append(message.log_time)
            value = decoded
            for part in field:
                value = value[part] if isinstance(part, int) else getattr(value, part)
            out_v.append(float(value))
    return np.array(out_t), np.array(out_v)


def test_real_cdr_bag_decodes_as_mcap_ros2_does(shared_data):
    path = shared_data / "rosbag2/rosbag2_tests/resources/mcap/cdr_test/cdr_test_0.mcap"
    mapping = Mapping.model_validate({"quantities": {
        "battery_voltage_v": {"topic": "/test_topic", "field": "int32_value", "unit": "V"},
        "ebs_triggered": {"topic": "/array_topic", "field": "bool_values[2]", "unit": "1"},
        "soc": {"topic": "/array_topic", "field": "bool_values[1]", "unit": "%", "scale": 50.0},
    }})
    data = read_log(path, mapping)
    origin = min(t["first_s"] for t in data.topics)
    assert origin == 0.0 and not data.warnings
    first_ns = min(_mcap_ros2_values(path, "/test_topic", ("int32_value",))[0][0],
                   _mcap_ros2_values(path, "/array_topic", ("bool_values", 0))[0][0])
    for quantity, topic, field in (("battery_voltage_v", "/test_topic", ("int32_value",)),
                                   ("ebs_triggered", "/array_topic", ("bool_values", 2))):
        t_ns, v = _mcap_ros2_values(path, topic, field)
        np.testing.assert_allclose(data.signals[quantity].t_s, (t_ns - first_ns) / 1e9, atol=1e-9)
        np.testing.assert_array_equal(data.signals[quantity].values, v)
    np.testing.assert_array_equal(data.signals["soc"].values, 0.0)  # bool_values[1] is False: 50 * 0 %


def test_unknown_message_encoding_is_reported_not_decoded(shared_data):
    path = shared_data / "rosbag2/rosbag2_tests/resources/mcap/wrong_rmw_test/wrong_rmw_test_0.mcap"
    mapping = Mapping.model_validate({"quantities": {
        "battery_voltage_v": {"topic": "/test_topic", "field": "int32_value", "unit": "V"},
    }})
    data = read_log(path, mapping)
    assert not data.signals
    assert any("/test_topic: message encoding 'wrong_format'" in w and "not decoded" in w and "battery_voltage_v" in w
               for w in data.warnings)
    assert any(w.startswith("nothing to analyse") for w in data.warnings)
    assert {t["name"]: t["count"] for t in data.topics} == {"/test_topic": 3, "/array_topic": 4}


def test_service_event_schema_is_skipped_with_a_warning(shared_data, capfd):
    path = shared_data / "rosbag2/rosbag2_tests/resources/mcap/bag_with_topics_and_service_events/" \
        "bag_with_topics_and_service_events.mcap"
    mapping = Mapping.model_validate({"quantities": {
        "battery_current_a": {"topic": "/test_service1/_service_event", "field": "info.event_type", "unit": "A"},
    }})
    data = read_log(path, mapping)
    assert not data.signals
    warning = next(w for w in data.warnings if w.startswith("/test_service1/_service_event"))
    assert "schema 'test_msgs/srv/BasicTypes_Event' cannot be decoded" in warning and "battery_current_a" in warning
    assert "Error with" not in capfd.readouterr().err  # the parser's own print is folded into the warning


def test_inspect_a_ros2_bag_with_the_bundled_mapping(bag_dir):
    app = typer.Typer()

    @app.callback()
    def _main() -> None:
        """brakelab (test app)."""

    register(app)
    result = CliRunner().invoke(app, ["inspect", "--json", "--mapping", "ros2_driverless", str(bag_dir)])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["mapping"] == "<bundled ros2_driverless>"
    assert summary["quantities"]["found"]["wheel_speed_fl_radps"] == {
        "samples": int(DURATION_S * RATES_HZ["wheel"]), "rate_hz": pytest.approx(RATES_HZ["wheel"]),
        "topic": "/vehicle/wheel_speed/fl", "field": "data", "unit": "rpm",
    }
    assert list(summary["quantities"]["missing"]) == ["pedal_travel"]
    assert summary["duration_s"] == pytest.approx(DURATION_S - 1 / max(RATES_HZ.values()))


# --- foreign-log mappings: JointState wheels by name, numeric units, latency per entry ---------
JOINT_STATE_MSGDEF = (
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
    + SEP + "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
    + SEP + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)
JOINTS = {"fl": "wheel_front_left_joint", "fr": "wheel_front_right_joint", "rl": "wheel_rear_left_joint",
          "rr": "wheel_rear_right_joint"}
JOINT_ORDER = ("rr", "fl", "steering", "rl", "fr")  # not FL FR RL RR, and one joint that is no wheel
WHEEL_RAD_S = {"fl": 10.0, "fr": 20.0, "rl": 30.0, "rr": 40.0}  # distinct, so a swap shows


def _write_joint_bag(path, n: int = 100, rate_hz: float = 200.0, drop_name: str | None = None,
                     pressure_hundredths: float = 5000.0) -> np.ndarray:
    """A bag of sensor_msgs/msg/JointState wheel speeds (joints in JOINT_ORDER, stamped 1 ms
    before their log time) and a Float32 pressure in hundredths of a bar. Returns the stamps [ns]."""
    stamps = START_NS + np.rint(np.arange(n) * 1e9 / rate_hz).astype(np.int64)
    with open(path, "wb") as stream:
        writer = Ros2Writer(stream, chunk_size=16 * 1024)
        joint = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_MSGDEF)
        f32 = writer.register_msgdef("std_msgs/msg/Float32", FLOAT32_MSGDEF)
        for k, stamp in enumerate(stamps):
            order = [j for j in JOINT_ORDER if JOINTS.get(j) != drop_name and j != drop_name]
            names = [JOINTS.get(j, "steering_joint") for j in order]
            speeds = [WHEEL_RAD_S.get(j, -1.0) + 0.01 * k for j in order]
            msg = {"header": {"stamp": {"sec": int(stamp) // 10**9, "nanosec": int(stamp) % 10**9},
                              "frame_id": "base_link"},
                   "name": names, "position": [0.0] * len(names), "velocity": speeds, "effort": [0.0] * len(names)}
            log_time = int(stamp) + 1_000_000
            writer.write_message("/joint_states", joint, msg, log_time=log_time, publish_time=log_time, sequence=k)
            writer.write_message("/brakes/front", f32, {"data": pressure_hundredths}, log_time=log_time,
                                 publish_time=log_time, sequence=k)
        writer.finish()
    return stamps


JOINT_MAPPING = """\
description: JointState wheels by name, in block style (no quoting needed)
quantities:
  wheel_speed_fl_radps:
    topic: /joint_states
    field: velocity[name=wheel_front_left_joint]
    unit: rad/s
    time: header
  wheel_speed_fr_radps:
    topic: /joint_states
    field: velocity[name=wheel_front_right_joint]
    unit: rad/s
    time: header
    latency_s: 0.004
  wheel_speed_rl_radps: {topic: /joint_states, field: "velocity[name=wheel_rear_left_joint]", unit: rad/s, time: header}
  wheel_speed_rr_radps: {topic: /joint_states, field: "velocity[name=wheel_rear_right_joint]", unit: rad/s, time: header}
  brake_pressure_front_pa: {topic: /brakes/front, field: data, unit: 1e3}
"""


def test_joint_state_wheels_are_picked_by_name_not_position(tmp_path):
    path = tmp_path / "joints.mcap"
    stamps = _write_joint_bag(path)
    (tmp_path / "map.yaml").write_text(JOINT_MAPPING)
    data = read_log(path, load_mapping(tmp_path / "map.yaml"))
    t0 = stamps[0]  # the earliest log time is 1 ms after it: times count from there
    for w, base in WHEEL_RAD_S.items():
        sig = data.signals[f"wheel_speed_{w}_radps"]
        np.testing.assert_allclose(sig.values, base + 0.01 * np.arange(len(stamps)))
        latency = 0.004 if w == "fr" else 0.0
        np.testing.assert_allclose(sig.t_s, (stamps - t0 - 1_000_000) / 1e9 - latency, atol=1e-9)
    # unit: 1e3 -> 5000 * 1000 Pa (a number is the factor to the quantity's SI unit)
    np.testing.assert_allclose(data.signals["brake_pressure_front_pa"].values, 5e6)


def test_a_joint_name_absent_from_the_messages_is_said(tmp_path):
    path = tmp_path / "joints.mcap"
    _write_joint_bag(path, drop_name="fl")
    (tmp_path / "map.yaml").write_text(JOINT_MAPPING)
    data = read_log(path, load_mapping(tmp_path / "map.yaml"))
    assert "wheel_speed_fl_radps" not in data.signals
    assert "wheel_speed_fr_radps" in data.signals
    warning = next(w for w in data.warnings if w.startswith("wheel_speed_fl_radps"))
    assert "100 of 100 samples from /joint_states dropped" in warning
    assert "no entry named 'wheel_front_left_joint' in 'name'" in warning


def test_selection_by_a_field_of_the_elements():
    from brakelab.io.log_reader import _path_getter
    from brakelab.io.mapping import parse_field_path

    getter = _path_getter(parse_field_path("wheels[id=rl].speed"), attributes=False)
    message = {"wheels": [{"id": "fl", "speed": 1.0}, {"id": "rl", "speed": 3.0}]}
    assert getter(message) == 3.0
    with pytest.raises(KeyError, match="no entry named 'rl' in 'id'"):
        getter({"wheels": [{"id": "fl", "speed": 1.0}]})


@pytest.mark.parametrize(("unit", "factor"), [(1, 1.0), (0.01, 0.01), ("1e5", 1e5)])
def test_unit_may_be_a_number(tmp_path, unit, factor):
    path = tmp_path / "m.yaml"
    path.write_text(f"quantities:\n  brake_pressure_front_pa: {{topic: /p, field: data, unit: {unit}}}\n")
    source = load_mapping(path).quantities["brake_pressure_front_pa"]
    assert source.unit == factor and source.linear() == ("1", factor, 0.0)


@pytest.mark.parametrize(("text", "words"), [
    ("unit: 0", "finite, non-zero factor"),
    ("unit: true", "a unit is a name"),
    ("unit: rad/s, latency_s: -0.1", "greater than or equal to 0"),
    ("unit: rad/s, latency_s: .inf", "not a finite number"),
])
def test_bad_units_and_latencies(tmp_path, text, words):
    from brakelab.errors import BrakelabInputError

    path = tmp_path / "m.yaml"
    path.write_text(f"quantities:\n  wheel_speed_fl_radps: {{topic: /w, field: data, {text}}}\n")
    with pytest.raises(BrakelabInputError, match=words) as info:
        load_mapping(path)
    assert str(info.value).startswith(f"{path}:2:")


def test_the_docs_examples_are_valid_mappings(tmp_path):
    """Every ```yaml block of docs/mappings.md that has 'quantities:' loads."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "mappings.md").read_text()
    blocks = [b for b in re.findall(r"```yaml\n(.*?)```", text, re.S) if "quantities:" in b]
    assert blocks
    for k, block in enumerate(blocks):
        path = tmp_path / f"doc{k}.yaml"
        path.write_text(block)
        assert load_mapping(path).quantities


def test_analyse_a_bag_with_nothing_mapped_exits_2_and_inspect_says_no_quantity(bag_file, tmp_path):
    from brakelab.cli.main import app as main_app

    (tmp_path / "map.yaml").write_text(JOINT_MAPPING)
    result = CliRunner().invoke(main_app, ["analyse", str(bag_file), "--mapping", str(tmp_path / "map.yaml")])
    assert result.exit_code == 2, result.output
    assert "no quantity found to analyse" in result.output
    assert "wheel_speed_fl_radps (topic /joint_states not in the log)" in result.output
    shown = CliRunner().invoke(main_app, ["inspect", str(bag_file), "--mapping", str(tmp_path / "map.yaml")])
    assert "source: no quantity found" in shown.output and "source: mapped" not in shown.output
