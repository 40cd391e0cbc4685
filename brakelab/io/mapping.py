"""Log mappings: where a log holds each quantity brakelab analyses, and in which unit.

A mapping file (YAML) names, for each quantity of :data:`brakelab.io.log_data.QUANTITIES`,
the topic, the field inside the message and the unit of the logged value::

    description: IMU and wheel speeds of our ROS 2 stack
    quantities:
      accel_x_mps2: {topic: /imu/data, field: linear_acceleration.x, unit: m/s^2, time: header}
      wheel_speed_fl_radps: {topic: /vehicle/wheel_speed/fl, field: data, unit: rpm}

``field`` is a dotted path with list indices (``data``, ``twist.linear.x``, ``velocity[2]``);
``unit`` is a key of :data:`brakelab.units.UNIT_TO_SI`; the value in SI is
``to_si(raw * scale + offset, unit)``. ``time`` says which clock stamps a sample: ``log``
(the MCAP log time, default), ``header`` (the message's ``header.stamp``, on the same clock) or
``t_s`` (a ``t_s`` field in seconds from the log epoch, as in brakelab's own logs).

:func:`builtin_mapping` is the mapping of brakelab's own logs, built from
:mod:`brakelab.io.log_schema`; bundled example mappings live in ``brakelab/analysis/mappings``.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, field_validator, model_validator

from brakelab.errors import BrakelabInputError, did_you_mean
from brakelab.io.log_data import QUANTITIES
from brakelab.io.log_schema import SENSOR_TOPICS
from brakelab.io.validation import raise_for_validation
from brakelab.units import UNIT_TO_SI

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
_FIELD_PATH = re.compile(rf"{_NAME}(\[\d+\])*(\.{_NAME}(\[\d+\])*)*")
_STEP = re.compile(rf"({_NAME})|\[(\d+)\]")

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


def parse_field_path(path: str) -> tuple[str | int, ...]:
    """``"a.b[2].c"`` -> ``("a", "b", 2, "c")``: names are keys or attributes, ints indices."""
    if not _FIELD_PATH.fullmatch(path):
        raise ValueError(f"not a field path like 'data', 'linear_acceleration.x' or 'velocity[2]': {path!r}")
    return tuple(int(index) if index else name for name, index in _STEP.findall(path))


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
    unit: str
    scale: float = Field(1.0, allow_inf_nan=False, description="raw * scale + offset is the value in `unit`")
    offset: float = Field(0.0, allow_inf_nan=False)
    time: Literal["log", "header", "t_s"] = "log"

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

    @field_validator("unit")
    @classmethod
    def _check_unit(cls, value: str) -> str:
        problem = unit_problem("", value)
        if problem:
            raise ValueError(f"{problem[0]} '{value}'" + (f"; {problem[2]}" if problem[2] else ""))
        return value

    @property
    def path(self) -> tuple[str | int, ...]:
        return parse_field_path(self.field)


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
            unit = unit_problem(name, source.unit)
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
    """Load and validate a mapping: a bundled one by name, or a YAML file by path."""
    key = str(name_or_path)
    bundled = bundled_mappings()
    if key in bundled:
        text = _bundled_dir().joinpath(f"{key}.yaml").read_text(encoding="utf-8")
        label = f"<bundled {key}>"
    else:
        path = Path(key)
        if not path.is_file():
            raise BrakelabInputError(
                "no such mapping file or bundled mapping", field="mapping", found=key,
                expected="a YAML file or one of " + ", ".join(bundled), suggestion=did_you_mean(key, bundled),
            )
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise BrakelabInputError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", file=key) from None
        label = key
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise BrakelabInputError(f"not valid YAML: {exc}", file=label) from None
    if not isinstance(data, dict):
        raise BrakelabInputError(
            "a mapping file must be a mapping with a 'quantities' key", file=label, expected="mapping",
            found=type(data).__name__,
        )
    _precheck(data, label)
    try:
        return Mapping.model_validate(data).with_label(label)
    except ValidationError as err:
        raise_for_validation(err, Mapping, file=label)
        raise  # unreachable


def _unknown_key(keys, model: type[BaseModel], label: str, prefix: str) -> None:
    for key in keys:
        if key not in model.model_fields:
            raise BrakelabInputError(
                "unknown key", file=label, field=prefix + str(key),
                suggestion=did_you_mean(str(key), model.model_fields) or "valid keys: " + ", ".join(model.model_fields),
            )


def _precheck(data: dict, label: str) -> None:
    """Keys, quantity names and units, checked before pydantic so that a typo is reported as one
    (with a suggestion) rather than as the key it hides being missing."""
    _unknown_key(data, Mapping, label, "")
    quantities = data.get("quantities")
    if not isinstance(quantities, dict):
        return  # pydantic reports it
    for name, source in quantities.items():
        problem = quantity_problem(str(name))
        if problem:
            raise BrakelabInputError(problem[0], file=label, field=f"quantities.{name}", suggestion=problem[1])
        if isinstance(source, dict):
            _unknown_key(source, Source, label, f"quantities.{name}.")
        unit = source.get("unit") if isinstance(source, dict) else None
        if isinstance(unit, str):
            bad = unit_problem(str(name), unit)
            if bad:
                raise BrakelabInputError(
                    bad[0], file=label, field=f"quantities.{name}.unit", expected=bad[1], found=unit, suggestion=bad[2]
                )
