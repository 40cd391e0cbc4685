"""The CLI's closed choices as enums: typer lists them in --help, completes them, and matches
them case-insensitively. Kept light (no library import); tests/test_cli_habits.py checks each
against the library's own list."""

from __future__ import annotations

from enum import Enum


class Manoeuvre(str, Enum):
    ebs = "ebs"
    demand = "demand"
    pedal = "pedal"
    coast = "coast"


class Strategy(str, Enum):
    friction = "friction"
    parallel = "parallel"
    series = "series"
    one_pedal = "one-pedal"


class Surface(str, Enum):
    dry = "dry"
    wet = "wet"
    fs_dry = "fs_dry"
    fs_wet = "fs_wet"
    asphalt_dry = "asphalt_dry"
    asphalt_wet = "asphalt_wet"
    concrete_dry = "concrete_dry"
    cobblestone_dry = "cobblestone_dry"
    cobblestone_wet = "cobblestone_wet"
    snow = "snow"
    ice = "ice"


class TableOrJson(str, Enum):
    table = "table"
    json = "json"


class TableJsonCsv(str, Enum):
    table = "table"
    json = "json"
    csv = "csv"


def install_choice_suggestions() -> None:
    """Add "did you mean ..." to typer's message for a misspelt choice (typer's own message
    lists the choices only). Typer's private coercion hook is wrapped where it exists; with
    another typer the plain message stays."""
    try:
        from typer import _adapters
    except ImportError:  # pragma: no cover - another typer layout
        return
    original = getattr(_adapters, "coerce_cli_choice", None)
    if original is None or getattr(original, "_brakelab", False):
        return

    def coerce(value, *, choices, case_sensitive, ctx=None):
        try:
            return original(value, choices=choices, case_sensitive=case_sensitive, ctx=ctx)
        except ValueError as exc:
            from brakelab.errors import did_you_mean

            names = [c.value if isinstance(c, Enum) else str(c) for c in choices]
            hint = did_you_mean(str(getattr(value, "value", value)).lower(), names)
            raise ValueError(f"{exc}{'; ' + hint if hint else ''}") from None

    coerce._brakelab = True  # type: ignore[attr-defined]
    _adapters.coerce_cli_choice = coerce
