"""Record a case's samples (a) as a ROS 2 bag in MCAP (CDR, ros2msg schemas) with a mapping
file, and (b) in brakelab's own log format, written directly with the ``mcap`` library from
``docs/log-format.md`` (JSON messages, jsonschema schemas, profile ``brakelab``, a ``brakelab``
metadata record with the vehicle description). No brakelab code is used to write either.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import yaml
from mcap.writer import CompressionType, Writer

from . import model
from .faults import WHEELS, FaultSpec, Samples

REPO = Path(__file__).resolve().parents[2]
FENICE_YAML = REPO / "brakelab" / "vehicle" / "data" / "fenice.yaml"  # data, read as YAML
ROS_START_NS = 1_700_000_000_000_000_000  # wall clock of the car's computer at model t = 0
# docs/log-format.md, format version 2: log times from 2026-01-01T00:00:00Z, t_s from that epoch
BL_FORMAT_VERSION = "2"
BL_EPOCH_NS = 1_767_225_600_000_000_000
WRITER = "brakelab-independent-bench/1"

# ---------------------------------------------------------------------------------------------
# vehicle description: what the team knows of its car


def vehicle_description(spec: model.CaseSpec, faults: FaultSpec, declared_latency_s: dict[str, float] | None = None) -> dict:
    """FENICE's vehicle file ({value, source} form) describing the model's car: the measurable
    car data as the model has them (mass, geometry, inertias, caliper, constant pad friction),
    the tyre left at the file's defaults (a team does not know its mu-slip curve), sensor rates
    of the logs and the latencies the team declares (default 0: every latency is unknown)."""
    data = yaml.safe_load(FENICE_YAML.read_text())
    declared = {"imu": 0.0, "wheel": 0.0, "pressure": 0.0} | (declared_latency_s or {})

    def put(section: str, key: str, value, source: str) -> None:
        data[section][key] = {"value": value, "source": source}

    src = "independent bench model (tests/independent/model.py)"
    put("chassis", "mass_kg", model.MASS_KG, src)
    put("chassis", "wheelbase_m", model.WHEELBASE_M, src)
    put("chassis", "cg_to_front_axle_m", model.CG_TO_FRONT_M, src)
    put("chassis", "cg_height_m", model.CG_HEIGHT_M, src)
    put("chassis", "pitch_inertia_kgm2", model.PITCH_INERTIA_KGM2, src)
    put("chassis", "pitch_gradient_deg_per_g", spec.pitch_gradient_deg_per_g, src + ": measured pitch per g")
    put("wheels", "rolling_radius_front_m", model.WHEEL_RADIUS_M, src + " (nominal; the faults may make the true radius differ)")
    put("wheels", "rolling_radius_rear_m", model.WHEEL_RADIUS_M, src + " (nominal)")
    put("wheels", "spin_inertia_front_kgm2", model.SPIN_INERTIA_FRONT_KGM2, src)
    put("wheels", "spin_inertia_rear_kgm2", model.SPIN_INERTIA_REAR_KGM2, src)
    put("wheels", "rolling_resistance_coefficient", model.ROLLING_RESISTANCE, src)
    put("brakes", "pad_friction", model.PAD_FRICTION, src)
    put("brakes", "pad_friction_speed_coefficient_spm", 0.0, src + ": constant pad friction")
    put("motor", "rotor_inertia_kgm2", model.ROTOR_INERTIA_KGM2, src)
    put("motor", "reduction_ratio", model.REDUCTION_RATIO, src)
    sensors = data["sensors"]
    for key, channel, timing in (("imu_accel", "imu", faults.imu), ("imu_gyro", "imu", faults.imu),
                                 ("wheel_speed", "wheel", faults.wheel), ("brake_pressure", "pressure", faults.pressure)):
        spec_v = dict(sensors[key]["value"])
        spec_v["rate_hz"] = float(timing.rate_hz)
        spec_v["latency_s"] = float(declared[channel])
        spec_v["bias"] = 0.0
        sensors[key] = {"value": spec_v, "source": src + ": rate of the log, latency as declared"}
    data["name"] = "fenice-bench"
    data["description"] = "FENICE as modelled by brakelab's independent test bench"
    return data


def vehicle_values(description: dict) -> dict:
    """The plain values of a {value, source} vehicle description (the metadata's JSON form)."""
    def strip(node):
        if isinstance(node, dict):
            if set(node) == {"value", "source"}:
                return strip(node["value"])
            return {k: strip(v) for k, v in node.items()}
        return copy.deepcopy(node)
    return strip(description)


# ---------------------------------------------------------------------------------------------
# brakelab's own format (docs/log-format.md), written with the mcap library


def _num(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        raise ValueError("a missing number is left out of the message (format 2), not written")
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    x = float(x)
    if math.isinf(x):
        raise ValueError("infinite value")
    return "%.12g" % x


def _t(x: float) -> str:
    return "%.15g" % x


# topic -> [(field, unit, description)]; the schema of docs/log-format.md
BL_TOPICS = {
    "/sensors/wheel_speed": ("wheel speed sensors (hall), one message with all four wheels",
                             [(f"{w}_radps", "rad/s", f"{w} wheel spin speed", "number") for w in WHEELS]),
    "/sensors/imu": ("IMU fixed to the chassis", [("ax_mps2", "m/s^2", "longitudinal specific force", "number"),
                                                   ("az_mps2", "m/s^2", "vertical specific force", "number"),
                                                   ("pitch_rate_radps", "rad/s", "pitch rate, nose down positive", "number")]),
    "/sensors/brake_pressure": ("brake line pressure transducers", [("front_bar", "bar", "front circuit line pressure", "number"),
                                                                   ("rear_bar", "bar", "rear circuit line pressure", "number")]),
    "/control/ebs": ("emergency brake system state", [("triggered", "bool", "shutdown circuit opened", "boolean")]),
    "/truth/vehicle": ("ground truth of the vehicle body", [("x_m", "m", "distance travelled", "number"),
                                                            ("v_mps", "m/s", "speed", "number"),
                                                            ("a_mps2", "m/s^2", "acceleration", "number"),
                                                            ("pitch_rad", "rad", "pitch, nose down positive", "number"),
                                                            ("mu_surface_peak", "1", "peak friction at nominal load", "number")]),
}
BL_ORDER = ("/sensors/wheel_speed", "/sensors/imu", "/sensors/brake_pressure", "/control/ebs", "/truth/vehicle")


def _json_schema(topic: str) -> bytes:
    desc, fields = BL_TOPICS[topic]
    props: dict = {"t_s": {"type": "number", "description": "time of validity from the log epoch [s]"}}
    for name, unit, d, kind in fields:
        props[name] = {"type": "boolean", "description": d} if kind == "boolean" else \
            {"type": "number", "description": f"{d} [{unit}]"}
    # format 2: one type per field; a number that could not be measured is left out (only t_s
    # and booleans are required)
    required = ["t_s"] + [name for name, _u, _d, kind in fields if kind == "boolean"]
    schema = {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": topic, "description": desc,
              "type": "object", "properties": props, "required": required, "additionalProperties": False}
    return json.dumps(schema, separators=(",", ":")).encode()


def write_brakelab_log(path: Path, samples: dict[str, Samples], run: model.Run, vehicle: dict, seed: int,
                       truth_rate_hz: float = 1000.0, truth: bool = True) -> Path:
    """A brakelab log of ``samples`` (stamps on the log epoch = model t 0; samples stamped
    before it are dropped); ``truth``: also the ``/truth/vehicle`` topic, validation only."""
    rows: list[tuple[float, int, str, str]] = []  # (t_s, topic order, topic, json)
    order = {tp: k for k, tp in enumerate(BL_ORDER)}

    def add(topic: str, t: np.ndarray, cols: list[tuple[str, np.ndarray]]) -> None:
        for k in range(len(t)):
            if t[k] < 0:
                continue
            body = ",".join(f'"{name}":{_num(vals[k])}' for name, vals in cols
                            if not (isinstance(vals[k], float) and math.isnan(vals[k])))  # NaN: left out
            rows.append((float(t[k]), order[topic], topic, f'{{"t_s":{_t(t[k])}' + (f",{body}}}" if body else "}")))

    s = samples
    add("/sensors/wheel_speed", s["wheel"].t_s, [(f"{w}_radps", s["wheel"].values[w]) for w in WHEELS])
    add("/sensors/imu", s["imu"].t_s, [("ax_mps2", s["imu"].values["ax"]), ("az_mps2", s["imu"].values["az"]),
                                       ("pitch_rate_radps", s["imu"].values["pitch_rate"])])
    add("/sensors/brake_pressure", s["pressure"].t_s, [("front_bar", s["pressure"].values["front"]),
                                                       ("rear_bar", s["pressure"].values["rear"])])
    add("/control/ebs", s["ebs"].t_s, [("triggered", s["ebs"].values["triggered"])])
    if truth:
        t_tr = np.arange(0.0, float(run.t_s[-1]) + 1e-9, 1.0 / truth_rate_hz)
        add("/truth/vehicle", t_tr, [(c, np.interp(t_tr, run.t_s, run[c])) for c in ("x_m", "v_mps", "a_mps2", "pitch_rad")]
            + [("mu_surface_peak", np.full(len(t_tr), run.case.tyre.mu_peak))])
    rows.sort(key=lambda r: (round(r[0] * 1e9), r[1]))  # t_s written to 15 digits: the ns
    path = Path(path)
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        w.start(profile="brakelab", library=WRITER)
        channels, seq = {}, {}
        for topic in BL_ORDER:
            if topic == "/truth/vehicle" and not truth:
                continue
            sid = w.register_schema(name="brakelab" + topic.replace("/", "."), encoding="jsonschema", data=_json_schema(topic))
            channels[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
            seq[topic] = 0
        for t, _o, topic, body in rows:
            ns = BL_EPOCH_NS + round(t * 1e9)
            w.add_message(channel_id=channels[topic], log_time=ns, publish_time=ns, data=body.encode(), sequence=seq[topic])
            seq[topic] += 1
        tm = run.metrics
        truth_metrics = {k: tm.get(k) for k in ("initial_speed_kmh", "stopping_distance_m", "time_to_stop_s", "mfdd_mps2",
                                                  "mean_decel_mps2", "reaction_time_s", "peak_decel_mps2")}
        w.add_metadata("brakelab", {
            "format_version": BL_FORMAT_VERSION,
            "writer": WRITER,
            "vehicle": json.dumps(vehicle, separators=(",", ":")),
            "seed": str(int(seed)),
            "events": json.dumps({"ebs_trigger_s": run.trigger_s, "standstill_s": run.standstill_s}),
            "truth_metrics": json.dumps({k: (None if v is None else float("%.12g" % v)) for k, v in truth_metrics.items()},
                                        separators=(",", ":")),
        })
        w.finish()
    return path


# ---------------------------------------------------------------------------------------------
# ROS 2 bag (MCAP, CDR) and its mapping

SEP = "=" * 80 + "\n"
HEADER_DEF = ("MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
              + SEP + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n")
IMU_MSGDEF = ("std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
              "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
              "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n"
              + SEP + HEADER_DEF + SEP + "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
              + SEP + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n")
JOINT_STATE_MSGDEF = ("std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
                      + SEP + HEADER_DEF)
FLOAT32_MSGDEF = "float32 data\n"
BOOL_MSGDEF = "bool data\n"
ROS_TOPICS = {"imu": "/imu/data", "wheel": "/vehicle/joint_states", "front": "/vehicle/brake_pressure/front",
              "rear": "/vehicle/brake_pressure/rear", "ebs": "/vehicle/ebs/triggered"}
JOINT_NAMES = {"fl": "wheel_front_left_joint", "fr": "wheel_front_right_joint", "rl": "wheel_rear_left_joint",
               "rr": "wheel_rear_right_joint"}


def _stamp(ns: int) -> dict:
    return {"sec": ns // 10**9, "nanosec": ns % 10**9}


def write_ros2_bag(path: Path, samples: dict[str, Samples], faults: FaultSpec, transport_s: float = 0.0005) -> Path:
    """A ROS 2 bag (one MCAP file): ``sensor_msgs/msg/Imu`` on /imu/data and
    ``sensor_msgs/msg/JointState`` wheel speeds (rad/s, in ``faults.joint_order``) stamped by
    their headers, ``std_msgs/msg/Float32`` pressures [bar] and ``std_msgs/msg/Bool`` EBS state
    stamped by the log time; log time = stamp + ``transport_s``."""
    events: list[tuple[int, int, str, dict]] = []
    s = samples

    def ns_of(t: float) -> int:
        return ROS_START_NS + round(t * 1e9)

    tr = round(transport_s * 1e9)
    imu = s["imu"]
    for k, t in enumerate(imu.t_s):
        st = ns_of(t)
        events.append((st + tr, 0, "imu", {
            "header": {"stamp": _stamp(st), "frame_id": "imu_link"},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}, "orientation_covariance": [0.0] * 9,
            "angular_velocity": {"x": 0.0, "y": float(imu.values["pitch_rate"][k]), "z": 0.0},
            "angular_velocity_covariance": [0.0] * 9,
            "linear_acceleration": {"x": float(imu.values["ax"][k]), "y": 0.0, "z": float(imu.values["az"][k])},
            "linear_acceleration_covariance": [0.0] * 9}))
    wh = s["wheel"]
    names = [JOINT_NAMES[w] for w in faults.joint_order]
    for k, t in enumerate(wh.t_s):
        st = ns_of(t)
        events.append((st + tr, 1, "wheel", {"header": {"stamp": _stamp(st), "frame_id": "base_link"}, "name": names,
                                             "position": [], "velocity": [float(wh.values[w][k]) for w in faults.joint_order],
                                             "effort": []}))
    pr = s["pressure"]
    for k, t in enumerate(pr.t_s):
        for j, side in enumerate(("front", "rear")):
            events.append((ns_of(t) + tr, 2 + j, side, {"data": float(pr.values[side][k])}))
    eb = s["ebs"]
    for k, t in enumerate(eb.t_s):
        events.append((ns_of(t) + tr, 4, "ebs", {"data": bool(eb.values["triggered"][k])}))
    events.sort(key=lambda e: (e[0], e[1]))
    from mcap_ros2.writer import Writer as Ros2Writer

    path = Path(path)
    with open(path, "wb") as f:
        w = Ros2Writer(f, chunk_size=256 * 1024)
        schemas = {"imu": w.register_msgdef("sensor_msgs/msg/Imu", IMU_MSGDEF),
                   "wheel": w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_MSGDEF)}
        f32 = w.register_msgdef("std_msgs/msg/Float32", FLOAT32_MSGDEF)
        schemas["front"] = schemas["rear"] = f32
        schemas["ebs"] = w.register_msgdef("std_msgs/msg/Bool", BOOL_MSGDEF)
        seq = {k: 0 for k in ROS_TOPICS}
        for log_ns, _o, key, msg in events:
            w.write_message(ROS_TOPICS[key], schemas[key], msg, log_time=log_ns, publish_time=log_ns, sequence=seq[key])
            seq[key] += 1
        w.finish()
    return path


def ros2_mapping(faults: FaultSpec, by_name: bool = True, declared_latency_s: dict[str, float] | None = None) -> dict:
    """The mapping (docs/mappings.md) of :func:`write_ros2_bag`'s bag: the wheels selected by
    joint name (``by_name``; else by their index in ``faults.joint_order``), each entry with the
    latency the team declares (``declared_latency_s`` by channel imu/wheel/pressure/ebs;
    default 0: every latency of the faults is unknown to the analysis)."""
    lat = {"imu": 0.0, "wheel": 0.0, "pressure": 0.0, "ebs": 0.0} | (declared_latency_s or {})
    q = {
        "accel_x_mps2": {"topic": ROS_TOPICS["imu"], "field": "linear_acceleration.x", "unit": "m/s^2", "time": "header",
                         "latency_s": lat["imu"]},
        "accel_z_mps2": {"topic": ROS_TOPICS["imu"], "field": "linear_acceleration.z", "unit": "m/s^2", "time": "header",
                         "latency_s": lat["imu"]},
        "pitch_rate_radps": {"topic": ROS_TOPICS["imu"], "field": "angular_velocity.y", "unit": "rad/s", "time": "header",
                             "latency_s": lat["imu"]},
    }
    for w in WHEELS:
        field_ = f"velocity[name={JOINT_NAMES[w]}]" if by_name else f"velocity[{faults.joint_order.index(w)}]"
        q[f"wheel_speed_{w}_radps"] = {"topic": ROS_TOPICS["wheel"], "field": field_, "unit": "rad/s", "time": "header",
                                       "latency_s": lat["wheel"]}
    q["brake_pressure_front_pa"] = {"topic": ROS_TOPICS["front"], "field": "data", "unit": "bar", "latency_s": lat["pressure"]}
    q["brake_pressure_rear_pa"] = {"topic": ROS_TOPICS["rear"], "field": "data", "unit": "bar", "latency_s": lat["pressure"]}
    q["ebs_triggered"] = {"topic": ROS_TOPICS["ebs"], "field": "data", "unit": "1", "latency_s": lat["ebs"]}
    return {"description": "independent bench: FENICE model, ROS 2 stack", "quantities": q}


def write_mapping(path: Path, faults: FaultSpec, by_name: bool = True) -> Path:
    """The mapping in block style (brackets need no quotes there)."""
    Path(path).write_text(yaml.safe_dump(ros2_mapping(faults, by_name), sort_keys=False, default_flow_style=False))
    return Path(path)


def write_vehicle_file(path: Path, description: dict) -> Path:
    Path(path).write_text(yaml.safe_dump(description, sort_keys=False))
    return Path(path)
