"""The log-format contract: topics, fields and units of a brakelab MCAP log.

This module is the single source of truth for ``docs/log-format.md``, the writer
(:mod:`brakelab.io.mcap_log`) and the reader's built-in mapping. Messages are JSON, one per
sample, each with ``t_s`` (the time the sample was logged, seconds from the log's fixed epoch; a
sensor's value is the quantity at ``t_s`` minus its latency) next to the fields below. A
number that could not be measured (NaN) is left out of that message: every schema field has
one JSON type (no ``["number", "null"]`` unions), so Foxglove and Lichtblick can plot the logs.
Sensor topics hold what a real car's logger records; ``/truth/...`` topics are ground truth for
validation only.
"""

from __future__ import annotations

from dataclasses import dataclass

# Log times count from one fixed, documented epoch: 2026-01-01T00:00:00Z in Unix nanoseconds, so
# that viewers show a meaningful date while the data hold no wall clock (byte-deterministic logs).
LOG_EPOCH_NS = 1_767_225_600_000_000_000
LOG_EPOCH_ISO = "2026-01-01T00:00:00Z"
PROFILE = "brakelab"
METADATA_NAME = "brakelab"
FORMAT_VERSION = "2"
_EPOCH_BY_FORMAT_VERSION = {"1": 0}  # format version 1 counted log times from 0 (1970-01-01)


def log_epoch_ns(format_version: str | None) -> int:
    """The log epoch [Unix ns] of a brakelab log of ``format_version`` (this version's if unknown)."""
    return _EPOCH_BY_FORMAT_VERSION.get(str(format_version), LOG_EPOCH_NS)


@dataclass(frozen=True)
class Field:
    name: str
    unit: str  # a key of brakelab.units.UNIT_TO_SI, or "bool"/"str"/"1"
    description: str
    kind: str = "number"  # number | boolean | string | array4 (4 wheels FL,FR,RL,RR) | array2


@dataclass(frozen=True)
class Topic:
    name: str
    description: str
    fields: tuple[Field, ...]
    truth: bool = False


def _f(name, unit, desc, kind="number"):
    return Field(name, unit, desc, kind)


SENSOR_TOPICS: tuple[Topic, ...] = (
    Topic("/sensors/wheel_speed", "wheel speed sensors (hall), one message with all four wheels", (
        _f("fl_radps", "rad/s", "front left wheel spin speed"),
        _f("fr_radps", "rad/s", "front right wheel spin speed"),
        _f("rl_radps", "rad/s", "rear left wheel spin speed"),
        _f("rr_radps", "rad/s", "rear right wheel spin speed"),
    )),
    Topic("/sensors/imu", "IMU fixed to the chassis (specific force: sees gravity through pitch and grade)", (
        _f("ax_mps2", "m/s^2", "longitudinal specific force, forward positive (braking reads negative)"),
        _f("az_mps2", "m/s^2", "vertical specific force, up positive (about +9.81 at rest)"),
        _f("pitch_rate_radps", "rad/s", "pitch rate, nose down positive"),
    )),
    Topic("/sensors/brake_pressure", "brake line pressure transducers", (
        _f("front_bar", "bar", "front circuit line pressure"),
        _f("rear_bar", "bar", "rear circuit line pressure, after the proportioning valve"),
    )),
    Topic("/sensors/motor", "inverters of the two rear motors", (
        _f("rl_torque_nm", "N m", "rear left motor shaft torque, negative = regenerating"),
        _f("rr_torque_nm", "N m", "rear right motor shaft torque, negative = regenerating"),
        _f("rl_speed_rpm", "rpm", "rear left motor speed"),
        _f("rr_speed_rpm", "rpm", "rear right motor speed"),
    )),
    Topic("/sensors/accumulator", "battery management system", (
        _f("voltage_v", "V", "pack terminal voltage"),
        _f("current_a", "A", "pack current, positive = discharge"),
        _f("soc", "1", "state of charge as the BMS reports it"),
    )),
    Topic("/sensors/gnss", "GNSS Doppler speed (only when the run has GNSS)", (
        _f("speed_mps", "m/s", "ground speed"),
    )),
    Topic("/control/demand", "what the control computer commands", (
        _f("decel_request_mps2", "m/s^2", "requested deceleration (planner, pedal map or one-pedal)"),
        _f("pedal_travel", "1", "brake pedal travel 0..1 (pedal manoeuvre)"),
        _f("friction_torque_request_nm", "N m", "total friction brake torque requested, four wheels"),
        _f("regen_torque_request_nm", "N m", "total regenerative torque requested at the wheels"),
        _f("strategy", "str", "blending strategy", "string"),
    )),
    Topic("/control/ebs", "emergency brake system state", (
        _f("triggered", "bool", "shutdown circuit opened (remote emergency stop)", "boolean"),
    )),
)

TRUTH_TOPICS: tuple[Topic, ...] = (
    Topic("/truth/vehicle", "ground truth of the vehicle body", (
        _f("x_m", "m", "distance travelled"),
        _f("v_mps", "m/s", "speed"),
        _f("a_mps2", "m/s^2", "acceleration dv/dt, negative braking"),
        _f("pitch_rad", "rad", "pitch, nose down positive"),
        _f("mu_surface_peak", "1", "peak friction of the surface under the car at nominal load"),
    ), truth=True),
    Topic("/truth/wheels", "ground truth per wheel, arrays in the order FL, FR, RL, RR", (
        _f("slip", "1", "tyre slip state (transient, relaxation length), at the instant of omega_radps", "array4"),
        _f("omega_radps", "rad/s", "spin speed", "array4"),
        _f("fz_n", "N", "normal load", "array4"),
        _f("fx_n", "N", "braking force, positive retarding", "array4"),
        _f("mu_peak", "1", "peak friction available (surface and load)", "array4"),
        _f("brake_torque_nm", "N m", "friction brake torque applied", "array4"),
        _f("disc_temp_c", "degC", "brake disc temperature", "array4"),
    ), truth=True),
    Topic("/truth/powertrain", "ground truth of motors and accumulator", (
        _f("regen_torque_wheel_nm", "N m", "regen torque at RL, RR wheels, positive retarding", "array2"),
        _f("line_pressure_bar", "bar", "front, rear caliper pressure", "array2"),
        _f("battery_current_a", "A", "pack current, positive discharge"),
        _f("battery_voltage_v", "V", "pack terminal voltage"),
        _f("soc", "1", "state of charge"),
    ), truth=True),
    Topic("/truth/energy", "cumulative energy accounts from t = 0", (
        _f("kinetic_j", "J", "translational kinetic energy (stored)"),
        _f("rotational_j", "J", "wheel and rotor spin energy (stored)"),
        _f("friction_j", "J", "friction brake heat"),
        _f("regen_mech_j", "J", "mechanical energy into the motors while regenerating"),
        _f("regen_elec_j", "J", "electrical energy to the pack terminals while regenerating"),
        _f("drive_j", "J", "mechanical work of the motors driving"),
        _f("drag_j", "J", "aerodynamic drag"),
        _f("rolling_j", "J", "rolling resistance"),
        _f("grade_j", "J", "work against gravity (grade)"),
        _f("slip_j", "J", "tyre slip losses"),
        _f("driveline_j", "J", "driveline drag"),
        _f("battery_chem_j", "J", "chemical energy stored in the pack (positive charged)"),
        _f("battery_loss_j", "J", "heat in the pack's R0 and R1"),
        _f("battery_terminal_j", "J", "energy into the pack terminals (= chem + loss + polarisation)"),
        _f("battery_polarisation_j", "J", "energy held by the pack's RC element"),
    ), truth=True),
)

ALL_TOPICS = SENSOR_TOPICS + TRUTH_TOPICS


def json_schema(topic: Topic) -> dict:
    """JSON Schema (draft 2020-12) of one topic's messages.

    One JSON type per field, as Foxglove's and Lichtblick's ``parseJsonSchema`` require: numbers
    ``number``, arrays of ``number``. A number that was not measured is absent from that message
    (an array with a missing element is absent as a whole), so only ``t_s`` and the boolean and
    string fields are required.
    """
    props: dict = {"t_s": {"type": "number", "description": "time of validity from the log epoch [s]"}}
    required = ["t_s"]
    for f in topic.fields:
        desc = f"{f.description} [{f.unit}]"
        if f.kind == "number":
            props[f.name] = {"type": "number", "description": desc}
        elif f.kind == "boolean":
            props[f.name] = {"type": "boolean", "description": f.description}
            required.append(f.name)
        elif f.kind == "string":
            props[f.name] = {"type": "string", "description": f.description}
            required.append(f.name)
        else:
            n = 4 if f.kind == "array4" else 2
            props[f.name] = {
                "type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n, "description": desc,
            }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": topic.name,
        "description": f"{topic.description} (a number that was not measured is absent from that message)",
        "type": "object",
        "properties": props,
        "required": required,
        "additionalProperties": False,
    }
