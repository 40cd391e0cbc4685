"""``brakelab accumulator validate``: the pack model against a team's own telemetry."""

from __future__ import annotations

import json
import math
from enum import Enum
from pathlib import Path

import typer

from brakelab.cli.common import console, fail, handle_errors, parse_overrides
from brakelab.errors import BrakelabInputError


class OutputFormat(str, Enum):
    table = "table"
    json = "json"


def _offset(text: str) -> str | float:
    low = text.strip().lower()
    if low in ("auto", "none"):
        return low
    try:
        value = float(text)
    except ValueError:
        raise BrakelabInputError("not an offset", field="--offset", expected="auto, none or a number of amperes",
                                 found=text) from None
    if not math.isfinite(value):
        raise BrakelabInputError("not a finite offset", field="--offset", expected="a finite number of amperes",
                                 found=text)
    return value


def _figure(result):
    from brakelab.plotting import new_figure

    fig = new_figure(7.0, 4.6)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    top.plot(result.time_s, result.measured_v, label="measured", color="black", linewidth=1.0)
    top.plot(result.time_s, result.model_v, label="model", color="#d95f02", linewidth=1.0, linestyle="--")
    top.set_ylabel("pack voltage [V]")
    top.legend(loc="best")
    top.set_title(f"pack model vs telemetry: RMS {result.rms_v:.2f} V ({result.rms_pct_nominal:.2f} % of nominal)")
    bottom.plot(result.time_s, result.model_v - result.measured_v, color="#1b9e77", linewidth=0.8)
    bottom.set_ylabel("model - measured [V]")
    bottom.set_xlabel("time [s]")
    return fig


def register(app: typer.Typer) -> None:
    acc_app = typer.Typer(help="Accumulator (pack) model.", no_args_is_help=True)

    @acc_app.command("validate")
    @handle_errors
    def validate(
        current: Path = typer.Option(..., "--current", help="CSV with columns time_s,pack_current_A (positive = discharge)."),
        voltage: Path = typer.Option(..., "--voltage", help="CSV with columns time_s,pack_voltage_V."),
        vehicle: str = typer.Option("fenice", "--vehicle", help="Built-in vehicle name or vehicle YAML file."),
        offset: str = typer.Option("auto", "--offset",
                                   help="Current sensor offset: auto (from rest intervals), none, or amperes."),
        fmt: OutputFormat = typer.Option(OutputFormat.table, "--format", case_sensitive=False, help="Output format."),
        plot: Path | None = typer.Option(None, "--plot", help="Write a PNG or SVG of model and measured voltage."),
        force: bool = typer.Option(False, "--force", help="Replace an existing --plot file."),
        set_: list[str] = typer.Option(None, "--set", help="Override a vehicle value: section.key=value (repeatable)."),
    ) -> None:
        """Drive the pack model with a measured current and compare it with the measured voltage.

        No model parameter is fitted to the run; --offset auto removes the current sensor's
        offset found where the pack rests (a sensor calibration).
        """
        from brakelab.api import validate_accumulator
        from brakelab.io.files import check_writable, write_files

        off = _offset(offset)
        if plot is not None:
            if plot.suffix.lower() not in (".png", ".svg"):
                fail(f"--plot {plot}: expected a .png or .svg file name")
            check_writable(plot.parent, [plot.name], overwrite=force)
        result = validate_accumulator(current, voltage, vehicle=vehicle, offset=off, overrides=parse_overrides(set_))
        if fmt is OutputFormat.json:
            typer.echo(json.dumps(result.to_json(), indent=2, sort_keys=True))
        else:
            from rich.table import Table

            table = Table(title="pack model vs telemetry", box=None)
            table.add_column("quantity")
            table.add_column("value", justify="right")
            table.add_column("unit")
            rows = [
                ("RMS voltage error", f"{result.rms_v:.3f}", "V"),
                ("RMS error, % of nominal", f"{result.rms_pct_nominal:.3f}", f"% of {result.nominal_v:.1f} V"),
                ("max |voltage error|", f"{result.max_abs_v:.3f}", "V"),
                ("mean voltage error", f"{result.mean_v:+.3f}", "V"),
                ("current offset removed", f"{result.offset_a:+.3f}", f"A ({result.offset_mode}, "
                 f"{result.rest_intervals} rest intervals)"),
                ("initial SOC", f"{result.soc0:.4f}", "-"),
                ("final SOC", f"{result.soc_end:.4f}", "-"),
                ("final cell temperature", "-" if math.isnan(result.temperature_end_c)
                 else f"{result.temperature_end_c:.1f}", "degC"),
                ("voltage samples", str(result.samples), ""),
            ]
            for row in rows:
                table.add_row(*row)
            console.print(table)
        if plot is not None:
            from brakelab.plotting import render

            data = render(_figure(result), plot.suffix.lower().lstrip("."))
            for path in write_files(plot.parent, {plot.name: data}, overwrite=force):
                typer.echo(f"wrote {path}", err=True)

    app.add_typer(acc_app, name="accumulator")
