"""Log mappings: where a log holds each quantity brakelab analyses, and in which unit.

A mapping file (YAML) names, for each quantity of :data:`brakelab.io.log_data.QUANTITIES`,
the topic, the field inside the message and the unit of the logged value::

    description: IMU and wheel speeds of our ROS 2 stack
    quantities:
      accel_x_mps2: {topic: /imu/data, field: linear_acceleration.x, unit: m/s^2, time: header}
      wheel_speed_fl_radps:
        topic: /joint_states
        field: velocity[name=wheel_front_left_joint]
        unit: rad/s
        time: header
        latency_s: 0.004

``field`` is a dotted path with list indices (``data``, ``twist.linear.x``, ``velocity[2]``)
or selections by name (``velocity[name=fl_joint]``: the entry of ``velocity`` at the index of
``fl_joint`` in the message's ``name`` list, as in ``sensor_msgs/msg/JointState``;
``wheels[id=fl].speed``: the element of ``wheels`` whose ``id`` is ``fl``). ``unit`` is a key
of :data:`brakelab.units.UNIT_TO_SI` or a number, the factor to the quantity's SI unit
(``unit: 1``: already SI; ``unit: 0.01``: hundredths). The value in SI is
``to_si(raw * scale + offset, unit)``. ``time`` says which clock stamps a sample: ``log``
(the MCAP log time, default), ``header`` (the message's ``header.stamp``, on the same clock) or
``t_s`` (a ``t_s`` field in seconds from the log epoch, as in brakelab's own logs).
``latency_s`` (default 0): the sample is the quantity this long before its stamp; for a
mapped log it is the only latency applied (the vehicle file's sensor latencies describe
brakelab's own logs and do not apply, whatever the clock).

:func:`builtin_mapping` is the mapping of brakelab's own logs, built from
:mod:`brakelab.io.log_schema`; bundled example mappings live in ``brakelab/analysis/mappings``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, field_validator, model_validator

from brakelab.errors import BrakelabInputError, did_you_mean
from brakelab.io.log_data import QUANTITIES
from brakelab.io.log_schema import SENSOR_TOPICS
from brakelab.io.validation import raise_for_validation
from brakelab.lazy import lazy_module
from brakelab.units import UNIT_TO_SI

if TYPE_CHECKING:
    from brakelab.io.safe_yaml import YamlSource

# YAML is read only for a mapping file (the built-in mapping of brakelab's logs needs none):
# imported at first use, off the start-up path of `brakelab analyse` (issue 12)
safe_yaml = lazy_module("brakelab.io.safe_yaml")

# The SI unit each unit of UNIT_TO_SI converts to: a quantity accepts the units of its SI unit.
SI_UNIT_OF: dict[str, str] = {
    "m/s": "m/s", "km/h": "m/s", "mph": "m/s",
    "rad/s": "rad/s", "rpm": "rad/s", "deg/s": "rad/s",
    "m/s^2": "m/s^2", "g": "m/s^2",
    "Pa": "Pa", "kPa": "Pa", "bar": "Pa", "psi": "Pa", "MPa": "Pa",
    "N m": "N m", "Nm": "N m",
    "V": "V", "A": "A", "mA": "A", "W": "W", "kW": "W",
    "1": "1", "%": "1",
    "K": "K", "degC": "K",
    "m": "m", "s": "s", "rad": "rad", "deg": "rad",
}

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_INDEX = rf"\[(?:\d+|{_NAME}=[^\]\[]+)\]"  # [2] or [name=front_left_wheel]
_FIELD_PATH = re.compile(rf"{_NAME}({_INDEX})*(\.{_NAME}({_INDEX})*)*")
_STEP = re.compile(rf"({_NAME})|\[(\d+)\]|\[({_NAME})=([^\]\[]+)\]")


_ABSENT = object()


@dataclass(frozen=True)
class Select:
    """A step of a field path that picks a list entry by name: ``[key=value]``.

    On a list of messages (or JSON objects) with a field ``key``: the element whose ``key`` is
    ``value``. On a list of numbers: the entry at the index of ``value`` in the sibling list
    ``key`` of the same message (``velocity[name=fl]`` with JointState's ``name``).
    """

    key: str
    value: str

    def __str__(self) -> str:
        return f"[{self.key}={self.value}]"

    def _field(self, obj: Any, attributes: bool) -> Any:
        if attributes:
            return getattr(obj, self.key, _ABSENT)
        return obj.get(self.key, _ABSENT) if isinstance(obj, dict) else _ABSENT

    def pick(self, parent: Any, items: Any, attributes: bool) -> Any:
        """The selected entry of ``items`` (``parent`` holds the sibling list); KeyError if absent."""
        items = list(items)
        if items and self._field(items[0], attributes) is not _ABSENT:  # a list of named elements
            for item in items:
                if str(self._field(item, attributes)) == self.value:
                    return item
            raise KeyError(self.absent())
        names = self._field(parent, attributes)
        if names is _ABSENT:
            raise KeyError(f"no list '{self.key}' next to the selected field")
        names = [str(n) for n in names]
        if self.value not in names:
            raise KeyError(self.absent())
        return items[names.index(self.value)]  # IndexError when the lists differ in length

    def absent(self) -> str:
        return f"no entry named '{self.value}' in '{self.key}'"


def format_field_path(path: tuple) -> str:
    """``("a", "b", 2, Select("name", "x"))`` -> ``"a.b[2][name=x]"`` (the text of a mapping's field)."""
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        elif isinstance(part, Select):
            text += str(part)
        else:
            text += ("." if text else "") + part
    return text

# (topic, field) of brakelab's own log -> quantity (the log-format contract, log_schema.py)
_BRAKELAB_FIELDS: dict[tuple[str, str], str] = {
    ("/sensors/wheel_speed", "fl_radps"): "wheel_speed_fl_radps",
    ("/sensors/wheel_speed", "fr_radps"): "wheel_speed_fr_radps",
    ("/sensors/wheel_speed", "rl_radps"): "wheel_speed_rl_radps",
    ("/sensors/wheel_speed", "rr_radps"): "wheel_speed_rr_radps",
    ("/sensors/imu", "ax_mps2"): "accel_x_mps2",
    ("/sensors/imu", "az_mps2"): "accel_z_mps2",
    ("/sensors/imu", "pitch_rate_radps"): "pitch_rate_radps",
    ("/sensors/brake_pressure", "front_bar"): "brake_pressure_front_pa",
    ("/sensors/brake_pressure", "rear_bar"): "brake_pressure_rear_pa",
    ("/sensors/motor", "rl_torque_nm"): "motor_torque_rl_nm",
    ("/sensors/motor", "rr_torque_nm"): "motor_torque_rr_nm",
    ("/sensors/motor", "rl_speed_rpm"): "motor_speed_rl_radps",
    ("/sensors/motor", "rr_speed_rpm"): "motor_speed_rr_radps",
    ("/sensors/accumulator", "voltage_v"): "battery_voltage_v",
    ("/sensors/accumulator", "current_a"): "battery_current_a",
    ("/sensors/accumulator", "soc"): "soc",
    ("/sensors/gnss", "speed_mps"): "gnss_speed_mps",
    ("/control/demand", "decel_request_mps2"): "demand_decel_mps2",
    ("/control/demand", "pedal_travel"): "pedal_travel",
    ("/control/ebs", "triggered"): "ebs_triggered",
}


def parse_field_path(path: str) -> tuple[str | int | Select, ...]:
    """``"a.b[2].c[name=x]"`` -> ``("a", "b", 2, "c", Select("name", "x"))``: names are keys or
    attributes, ints indices, Select a pick by name."""
    if not isinstance(path, str) or not _FIELD_PATH.fullmatch(path):
        raise ValueError(f"not a field path like 'data', 'linear_acceleration.x', 'velocity[2]' or "
                         f"'velocity[name=fl_wheel]': {path!r}")
    return tuple(
        Select(key, value.strip()) if key else int(index) if index else name
        for name, index, key, value in _STEP.findall(path)
    )


def quantity_problem(name: str) -> tuple[str, str | None] | None:
    """(message, suggestion) when ``name`` is not a quantity of QUANTITIES, else None."""
    if name in QUANTITIES:
        return None
    return "unknown quantity", did_you_mean(name, QUANTITIES) or "quantities: " + ", ".join(QUANTITIES)


def unit_problem(quantity: str, unit: str) -> tuple[str, str, str | None] | None:
    """(message, expected, suggestion) when ``unit`` is unknown or does not fit ``quantity``."""
    si = QUANTITIES.get(quantity)
    fitting = [u for u, s in SI_UNIT_OF.items() if s == si] if si else list(UNIT_TO_SI)
    if unit not in UNIT_TO_SI:
        same_case = [u for u in UNIT_TO_SI if u.lower() == unit.lower()]
        hint = f"did you mean '{same_case[0]}'?" if same_case else did_you_mean(unit, fitting or UNIT_TO_SI)
        return "unknown unit", "one of " + ", ".join(fitting), hint
    if si is not None and SI_UNIT_OF[unit] != si:
        message = f"unit '{unit}' measures {SI_UNIT_OF[unit]}, but {quantity} is in {si}"
        return message, "one of " + ", ".join(fitting), None
    return None


class Source(BaseModel):
    """Where one quantity is in the log: topic, field path, unit, linear correction, clock."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    topic: str = Field(min_length=1)
    field: str
    unit: str | float = Field(description="a unit of UNIT_TO_SI, or a number: the factor to the quantity's SI unit")
    scale: float = Field(1.0, allow_inf_nan=False, description="raw * scale + offset is the value in `unit`")
    offset: float = Field(0.0, allow_inf_nan=False)
    time: Literal["log", "header", "t_s"] = "log"
    latency_s: float = Field(0.0, ge=0, le=10, allow_inf_nan=False,
                             description="the sample is the quantity this long before its stamp [s]")

    @field_validator("topic")
    @classmethod
    def _check_topic(cls, value: str) -> str:
        if value.startswith("/truth/"):
            raise ValueError("truth topics validate analysis and cannot be its input")
        return value

    @field_validator("field")
    @classmethod
    def _check_field(cls, value: str) -> str:
        parse_field_path(value)
        return value

    @field_validator("unit", mode="before")
    @classmethod
    def _check_unit(cls, value: Any) -> str | float:
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise ValueError(f"a unit is a name (m/s, rpm, bar, ...) or a number (the factor to SI), found {value!r}")
        if isinstance(value, (int, float)):
            if not math.isfinite(value) or value == 0:
                raise ValueError(f"a numeric unit is a finite, non-zero factor to the SI unit, found {value!r}")
            return float(value)
        problem = unit_problem("", value)
        if problem:
            raise ValueError(f"{problem[0]} '{value}'" + (f"; {problem[2]}" if problem[2] else ""))
        return value

    @property
    def path(self) -> tuple[str | int | Select, ...]:
        return parse_field_path(self.field)

    def linear(self) -> tuple[str, float, float]:
        """(unit of UNIT_TO_SI, scale, offset) equivalent to this source (a numeric unit folded
        into scale and offset: ``(raw * scale + offset) * factor`` in SI)."""
        if isinstance(self.unit, float):
            return "1", self.scale * self.unit, self.offset * self.unit
        return self.unit, self.scale, self.offset


class Mapping(BaseModel):
    """The sources of the quantities a log holds (quantities it lacks are simply absent)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    description: str = ""
    quantities: dict[str, Source] = Field(min_length=1)
    _label: str = PrivateAttr("<mapping>")

    @model_validator(mode="after")
    def _check_quantities(self) -> "Mapping":
        for name, source in self.quantities.items():
            problem = quantity_problem(name)
            if problem:
                raise ValueError(f"{problem[0]} '{name}'; {problem[1]}")
            unit = unit_problem(name, source.unit) if isinstance(source.unit, str) else None
            if unit:
                raise ValueError(f"{name}: {unit[0]} (expected {unit[1]})")
        return self

    @property
    def label(self) -> str:
        """Where the mapping comes from, for messages: a file, ``<bundled NAME>`` or ``<built-in brakelab>``."""
        return self._label

    def with_label(self, label: str) -> "Mapping":
        out = self.model_copy()
        out._label = label
        return out


def builtin_mapping() -> Mapping:
    """The mapping of brakelab's own logs (log_schema's sensor topics, times from ``t_s``)."""
    units = {(t.name, f.name): ("1" if f.unit == "bool" else f.unit) for t in SENSOR_TOPICS for f in t.fields}
    quantities = {
        quantity: Source(topic=topic, field=field, unit=units[topic, field], time="t_s")
        for (topic, field), quantity in _BRAKELAB_FIELDS.items()
    }
    return Mapping(description="brakelab's own log format (log_schema.py)", quantities=quantities).with_label(
        "<built-in brakelab>"
    )


def _bundled_dir():
    return resources.files("brakelab").joinpath("analysis", "mappings")


def bundled_mappings() -> list[str]:
    """Names of the bundled example mappings (``ros2_driverless``, ...)."""
    folder = _bundled_dir()
    if not folder.is_dir():
        return []
    return sorted(p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_mapping(name_or_path: str | Path) -> Mapping:
    """Load and validate a mapping: a bundled one by name, or a YAML file by path.

    The file is read by :mod:`brakelab.io.safe_yaml` (YAML 1.2 numbers, finite, no alias bombs);
    errors name ``file:line:column`` and the key path.
    """
    key = str(name_or_path)
    bundled = bundled_mappings()
    if key in bundled:
        source = safe_yaml.parse_yaml_text(_bundled_dir().joinpath(f"{key}.yaml").read_bytes(), f"<bundled {key}>")
    else:
        if not Path(key).is_file():
            raise BrakelabInputError(
                "no such mapping file or bundled mapping", field="mapping", found=key,
                expected="a YAML file or one of " + ", ".join(bundled), suggestion=did_you_mean(key, bundled),
            )
        source = safe_yaml.read_yaml_file(key, "mapping file")
    data, label = source.data, source.label
    if not isinstance(data, dict):
        raise BrakelabInputError(
            "a mapping file must be a mapping with a 'quantities' key", file=label, expected="mapping",
            found=type(data).__name__, line=1, column=1,
        )
    _precheck(data, source)
    try:
        return Mapping.model_validate(data).with_label(label)
    except ValidationError as err:
        raise_for_validation(err, Mapping, file=label, line_of=source.position_of)
        raise  # unreachable


def _at(source: YamlSource, message: str, loc: tuple, **details: Any) -> BrakelabInputError:
    pos = source.position_of(loc)
    return BrakelabInputError(message, file=source.label, field=".".join(str(p) for p in loc),
                              line=pos[0] if pos else None, column=pos[1] if pos else None, **details)


def _unknown_key(keys, model: type[BaseModel], source: YamlSource, prefix: tuple) -> None:
    for key in keys:
        if key not in model.model_fields:
            raise _at(source, "unknown key", prefix + (key,),
                      suggestion=did_you_mean(str(key), model.model_fields)
                      or "valid keys: " + ", ".join(model.model_fields))


def _precheck(data: dict, source: YamlSource) -> None:
    """Keys, quantity names and units, checked before pydantic so that a typo is reported as one
    (with a suggestion) rather than as the key it hides being missing."""
    _unknown_key(data, Mapping, source, ())
    quantities = data.get("quantities")
    if not isinstance(quantities, dict):
        return  # pydantic reports it
    for name, entry in quantities.items():
        problem = quantity_problem(str(name))
        if problem:
            raise _at(source, problem[0], ("quantities", name), suggestion=problem[1])
        if isinstance(entry, dict):
            _unknown_key(entry, Source, source, ("quantities", name))
        unit = entry.get("unit") if isinstance(entry, dict) else None
        if isinstance(unit, str):
            bad = unit_problem(str(name), unit)
            if bad:
                raise _at(source, bad[0], ("quantities", name, "unit"), expected=bad[1], found=unit,
                          suggestion=bad[2])
