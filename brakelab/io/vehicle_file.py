"""Read vehicle files (YAML): the bundled ones by name, or a user's file by path.

A leaf may be a bare value or ``{value: ..., source: "..."}``; sources are kept for display.
Single values can be overridden with dotted keys (``brakes.balance_front=0.7``).
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from brakelab.errors import BrakelabInputError, did_you_mean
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
    text: str
    label: str
    key = str(name_or_path)
    if key in BUILTIN_VEHICLES:
        text = resources.files("brakelab.vehicle").joinpath("data", f"{key}.yaml").read_text()
        label = f"<builtin {key}>"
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
        text = path.read_text()
        label = str(path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise BrakelabInputError(f"not valid YAML: {exc}", file=label) from None
    if not isinstance(data, dict):
        raise BrakelabInputError("a vehicle file must be a mapping", file=label, expected="mapping")
    sources: dict[str, str] = {}
    values = _strip_sources(data, "", sources)
    return values, sources, label


def _parse_scalar(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(values: dict, overrides: dict[str, Any], label: str) -> dict:
    """Set dotted keys in a copy of ``values``. Unknown paths are rejected with a suggestion."""
    out = copy.deepcopy(values)
    for dotted, raw in overrides.items():
        value = _parse_scalar(raw) if isinstance(raw, str) else raw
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
    try:
        return Vehicle.model_validate(values)
    except ValidationError as err:
        raise_for_validation(err, Vehicle, file=label)
        raise  # unreachable


def vehicle_sources(name_or_path: str | Path = "fenice") -> dict[str, str]:
    """Sources by dotted key, for display."""
    return read_vehicle_raw(name_or_path)[1]
