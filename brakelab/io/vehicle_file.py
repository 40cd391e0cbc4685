"""Read vehicle files (YAML): the bundled ones by name, or a user's file by path.

A leaf may be a bare value or ``{value: ..., source: "..."}``; sources are kept for display.
Single values can be overridden with dotted keys (``brakes.balance_front=0.7``).
"""

from __future__ import annotations

import copy
import math
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from brakelab.errors import BrakelabInputError, did_you_mean
from brakelab.io.safe_yaml import finite_problem, parse_yaml_text, read_yaml_file
from brakelab.io.validation import raise_for_validation
from brakelab.vehicle import BUILTIN_VEHICLES
from brakelab.vehicle.model import Vehicle


def _strip_sources(node: Any, prefix: str, sources: dict[str, str]) -> Any:
    if isinstance(node, dict):
        if "value" in node and set(node) <= {"value", "source", "unit"}:
            sources[prefix] = str(node.get("source", ""))
            return node["value"]
        return {k: _strip_sources(v, f"{prefix}.{k}" if prefix else str(k), sources) for k, v in node.items()}
    return node


def read_vehicle_raw(name_or_path: str | Path) -> tuple[dict, dict[str, str], str]:
    """Return (plain dict of values, sources by dotted key, display name of the file)."""
    key = str(name_or_path)
    if key in BUILTIN_VEHICLES:
        label = f"<builtin {key}>"
        source = parse_yaml_text(resources.files("brakelab.vehicle").joinpath("data", f"{key}.yaml").read_bytes(),
                                 label)
    else:
        path = Path(key)
        if not path.exists():
            hint = did_you_mean(key, BUILTIN_VEHICLES)
            raise BrakelabInputError(
                "no such vehicle file or built-in vehicle",
                field="vehicle",
                expected="one of " + ", ".join(BUILTIN_VEHICLES) + " or a YAML file",
                found=key,
                suggestion=hint,
            )
        label = str(path)
        # the guarded reader: file:line:column errors, YAML 1.2 numbers, every number finite
        source = read_yaml_file(path, "vehicle file")
    data = source.data
    if not isinstance(data, dict):
        raise BrakelabInputError("a vehicle file must be a mapping", file=label, expected="mapping")
    sources: dict[str, str] = {}
    values = _strip_sources(data, "", sources)
    return values, sources, label


def _parse_scalar(text: str, field: str = "") -> Any:
    """An override's text as YAML 1.2 (``1e-3`` a number); a non-finite number is refused,
    also as text (``inf``, ``nan``, which pydantic would read as numbers)."""
    try:
        value = parse_yaml_text(text.encode(), "--set").data
    except BrakelabInputError as exc:
        if "finite" in exc.message:
            raise BrakelabInputError("not a finite number", field=field or None, expected="a finite number",
                                     found=text) from None
        return text
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return value
        if not math.isfinite(number):
            raise BrakelabInputError("not a finite number", field=field or None, expected="a finite number",
                                     found=text)
    return value


def apply_overrides(values: dict, overrides: dict[str, Any], label: str) -> dict:
    """Set dotted keys in a copy of ``values``. Unknown paths are rejected with a suggestion."""
    out = copy.deepcopy(values)
    for dotted, raw in overrides.items():
        value = _parse_scalar(raw, dotted) if isinstance(raw, str) else raw
        parts = dotted.split(".")
        node = out
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            if not isinstance(node, dict) or part not in node:
                choices = list(node) if isinstance(node, dict) else []
                raise BrakelabInputError(
                    "unknown vehicle parameter",
                    file=label,
                    field=dotted,
                    suggestion=did_you_mean(part, choices) or ("valid keys: " + ", ".join(choices) if choices else None),
                )
            if last:
                node[part] = value
            else:
                node = node[part]
    return out


def load_vehicle(name_or_path: str | Path = "fenice", overrides: dict[str, Any] | None = None) -> Vehicle:
    """Load and validate a vehicle, with optional dotted-key overrides."""
    values, _sources, label = read_vehicle_raw(name_or_path)
    if overrides:
        values = apply_overrides(values, overrides, label)
    bad = finite_problem(values)  # e.g. --set chassis.mass_kg=inf: said as such, not as a later symptom
    if bad is not None:
        raise BrakelabInputError("not a finite number", file=label, field=bad[0], expected="a finite number",
                                 found=bad[1])
    try:
        return Vehicle.model_validate(values)
    except ValidationError as err:
        raise_for_validation(err, Vehicle, file=label)
        raise  # unreachable


def vehicle_sources(name_or_path: str | Path = "fenice") -> dict[str, str]:
    """Sources by dotted key, for display."""
    return read_vehicle_raw(name_or_path)[1]
