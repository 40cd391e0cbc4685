"""``brakelab vehicle show``: the parameters of a vehicle with units and sources."""

from __future__ import annotations

import typer
from rich.table import Table
from rich.text import Text

from brakelab.cli.common import table_box, console, escape, handle_errors, parse_overrides

_UNIT_SUFFIXES = (
    ("_kgm2", "kg m^2"), ("_kgpm3", "kg/m^3"), ("_m2", "m^2"), ("_kg", "kg"), ("_m", "m"), ("_s", "s"),
    ("_nm", "N m"), ("_nms", "N m s/rad"), ("_n", "N"), ("_w", "W"), ("_v", "V"), ("_a", "A"), ("_ah", "Ah"),
    ("_ohm", "ohm"), ("_rpm", "rpm"), ("_radps", "rad/s"), ("_kmh", "km/h"), ("_mps", "m/s"), ("_mps2", "m/s^2"),
    ("_bar", "bar"), ("_bar_per_s", "bar/s"), ("_c", "degC"), ("_hz", "Hz"), ("_deg_per_g", "deg/g"),
    ("_jpkgk", "J/(kg K)"), ("_w_per_k", "W/K"), ("_w_per_k_per_mps", "W/(K m/s)"), ("_spm", "s/m"),
    ("_nm_per_a", "N m/A"), ("_k", "K"),
)


def unit_of(key: str) -> str:
    """Unit from a field name's suffix (longest match), '-' when dimensionless."""
    best = ""
    unit = "-"
    for suffix, u in _UNIT_SUFFIXES:
        if key.endswith(suffix) and len(suffix) > len(best):
            best, unit = suffix, u
    return unit


def _rows(prefix: str, data: dict):
    for key, value in data.items():
        dotted = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and key != "equivalent_circuit" and not (prefix == "sensors"):
            yield from _rows(dotted, value)
        else:
            yield dotted, key, value


def register(app: typer.Typer) -> None:
    vehicle_app = typer.Typer(help="Vehicle data.", no_args_is_help=True)

    @vehicle_app.command("show")
    @handle_errors
    def show(
        name: str = typer.Argument("fenice", help="Built-in vehicle name or vehicle YAML file."),
        set_: list[str] = typer.Option(None, "--set", help="Override a value: section.key=value (repeatable)."),
    ) -> None:
        """Print a vehicle's parameters with units and sources."""
        from brakelab.io.vehicle_file import load_vehicle, vehicle_sources

        overrides = parse_overrides(set_)
        vehicle = load_vehicle(name, overrides)
        sources = vehicle_sources(name)
        for key, value in overrides.items():  # an overridden value is the user's, not the file's source
            for dotted in list(sources) + [key]:
                if dotted == key or dotted.startswith(key + "."):
                    sources[dotted] = f"--set {key}={value}"
        table = Table(title=escape(f"vehicle {vehicle.name}: {vehicle.description}"), box=table_box())
        # the parameter names are the keys --set takes: never cut
        table.add_column("parameter", no_wrap=True, overflow="ignore", min_width=max(len(k) for k in sources) if sources else None)
        table.add_column("value", justify="right")
        table.add_column("unit", no_wrap=True)
        table.add_column("source")
        data = vehicle.model_dump(mode="json", exclude={"name", "description"})
        for dotted, key, value in _rows("", data):
            if key == "equivalent_circuit":
                text = f"{len(value['soc'])}-point 1RC table (cell)"
                unit = "-"
            elif isinstance(value, dict):
                text = ", ".join(f"{k}={v}" for k, v in value.items())
                unit = "-"
            else:
                text = str(value)
                unit = unit_of(key)
            table.add_row(*(Text(cell) for cell in (dotted, text, unit, sources.get(dotted, ""))))
        console.print(table)

    app.add_typer(vehicle_app, name="vehicle")
