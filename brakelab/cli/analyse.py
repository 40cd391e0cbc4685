"""``brakelab analyse LOG...``: braking events, estimates and metrics of each log, with criteria.

Exit codes: 0 done (and every criterion passed), 1 a criterion failed or was unavailable,
2 bad input (a log that cannot be read, a bad mapping, vehicle or criteria file).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer
from rich.table import Table

from brakelab.cli.choices import TableJsonCsv
from brakelab.cli.common import (table_box, EXIT_BAD_INPUT, EXIT_FAILED, console, err_console, escape, handle_errors,
                                 print_error, print_warning, say)
from brakelab.cli.inspect import _progress
from brakelab.errors import BrakelabDataError, BrakelabInputError, did_you_mean

from brakelab.lazy import lazy_module

_pydantic = lazy_module("pydantic")

_criteria = lazy_module("brakelab.criteria")

_metrics = lazy_module("brakelab.analysis.metrics")
_pipeline = lazy_module("brakelab.analysis.pipeline")
_output = lazy_module("brakelab.io.analysis_output")
_campaign_file = lazy_module("brakelab.io.campaign_file")
_log_reader = lazy_module("brakelab.io.log_reader")
_mapping = lazy_module("brakelab.io.mapping")
_validation = lazy_module("brakelab.io.validation")
_vehicle_file = lazy_module("brakelab.io.vehicle_file")

FORMATS = ("table", "json", "csv")


def load_criteria(path: str | Path) -> dict[str, _criteria.Criterion]:
    """Criteria from a YAML file: ``{metric: {max: x, min: y, equals: v, source: "..."}}``, at
    the top level or under a ``criteria:`` key (the form of a campaign's criteria)."""
    source = _campaign_file.read_campaign_file(path, "criteria file")
    data = source.data
    prefix: tuple = ()
    if isinstance(data, dict) and set(data) == {"criteria"}:
        data, prefix = data["criteria"], ("criteria",)
    if not isinstance(data, dict) or not data:
        raise BrakelabInputError("a criteria file is a mapping of metric names to limits", file=source.label,
                                 expected="{metric: {max: ..., min: ..., equals: ..., source: ...}}")
    out: dict[str, _criteria.Criterion] = {}
    for name, spec in data.items():
        loc = prefix + (name,)
        if name not in _metrics.METRIC_NAMES:
            raise source.error("unknown metric", loc,
                               suggestion=did_you_mean(str(name), _metrics.METRIC_NAMES) or "metrics: " + ", ".join(_metrics.METRIC_NAMES))
        try:
            out[name] = _criteria.Criterion.model_validate(spec)
        except _pydantic.ValidationError as err:
            try:
                _validation.raise_for_validation(err, _criteria.Criterion, file=source.label,
                                     line_of=lambda sub, loc=loc: source.line_of(loc + tuple(sub)))
            except BrakelabInputError as exc:  # name the metric in the field
                field = ".".join(str(p) for p in loc) + (f".{exc.field}" if exc.field != "(top level)" else "")
                raise BrakelabInputError(exc.message, file=exc.file, field=field, expected=exc.expected,
                                         found=exc.found, suggestion=exc.suggestion, line=exc.line) from None
    return out


def nothing_found(log, mapping: _mapping.Mapping | None) -> str:
    """Why a log without any quantity cannot be analysed: what its mapping looked for and why
    each was not found."""
    status = _log_reader.quantity_status(log, mapping)
    mapped = [f"{name} ({s['reason']})" for name, s in status.items() if not s["found"] and s.get("topic")]
    unmapped = [name for name, s in status.items() if not s["found"] and not s.get("topic")]
    label = (mapping or _mapping.builtin_mapping()).label
    text = f"{log.path}: no quantity found to analyse with the mapping {label}"
    if mapped:
        text += "; missing: " + ", ".join(mapped)
    if unmapped and not mapped:
        text += "; the mapping names none of " + ", ".join(unmapped)
    topics = ", ".join(t["name"] for t in log.topics[:12]) + (", ..." if len(log.topics) > 12 else "")
    return text + f"; the log's topics: {topics or '(none)'} (see brakelab inspect; give --mapping FILE)"


def _fmt(value: Any) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return ",".join(map(str, value)) or "none"
    return str(value)


def _print_table(result: _pipeline.AnalysisResult) -> None:
    say(f"log: {result.path}  sha256: {result.sha256[:16]}...  vehicle: {result.vehicle.name} "
        f"({result.vehicle_source})")
    for warning in result.warnings:
        print_warning(warning)
    for ev in result.rejected:
        console.print(f"[yellow]rejected[/yellow] {escape(f'braking at {ev.t_start_s:.3f} s ({ev.trigger}): {ev.reason}')}",
                      highlight=False, soft_wrap=True)
    if not result.events:
        return
    records = [_output.event_record(k, e) for k, e in enumerate(result.events)]
    table = Table(title="braking events", title_justify="left", box=table_box())
    table.add_column("metric", no_wrap=True)
    table.add_column("unit", no_wrap=True)
    for rec in records:
        table.add_column(f"event {rec['event']} ({rec['trigger']}, {rec['t_start_s']:.2f} s)", justify="right")
    for name in _metrics.METRIC_NAMES:
        if name.endswith("_std") and name[:-4] in _metrics.METRIC_NAMES:
            continue  # shown as +- beside its metric
        cells = []
        for rec in records:
            std = rec.get(f"{name}_std")
            cells.append(_fmt(rec[name]) + (f" +- {_fmt(std)}" if isinstance(std, (int, float)) and std and
                                              rec[name] is not None else ""))
        table.add_row(name, _criteria.metric_unit(name) or "-", *cells)
    console.print(table)
    for rec in records:
        for note in rec["notes"]:
            say(f"event {rec['event']}: {note}")
        for v in rec.get("criteria", []):
            colour = "green" if v["status"] == "pass" else "red"
            src = f" ({v['source']})" if v["source"] else ""
            console.print(f"event {rec['event']}: [{colour}]{v['status']}[/{colour}] "
                          + escape(f"{v['metric']} {v['limit']}{src}: {v['message']}"), highlight=False, soft_wrap=True)


def register(app: typer.Typer) -> None:
    @app.command("analyse")
    @handle_errors
    def analyse_cmd(
        logs: list[Path] = typer.Argument(..., help="MCAP files or rosbag2 directories.", show_default=False),
        mapping: str = typer.Option(None, "--mapping", "-m",
                                    help="Mapping file or bundled mapping name (default: brakelab's own logs)."),
        vehicle: str = typer.Option(None, "--vehicle",
                                    help="Built-in vehicle or vehicle YAML file, for logs without brakelab metadata "
                                         "[default: fenice]."),
        out: Path = typer.Option(None, "--out", help="Write JSON, CSV and per-event time series here."),
        fmt: TableJsonCsv = typer.Option(TableJsonCsv.table, "--format", case_sensitive=False,
                                         help="table, json (one object per log) or csv."),
        criteria_file: Path = typer.Option(None, "--criteria", help="YAML file of criteria on the metrics."),
        force: bool = typer.Option(False, "--force", help="Replace existing output files."),
    ) -> None:
        """Find braking events, estimate speed, slip and friction, and measure each event."""
        fmt = fmt.value
        chosen = _mapping.load_mapping(mapping) if mapping else None
        given = _vehicle_file.load_vehicle(vehicle) if vehicle else None
        fallback = None  # the default vehicle, read only for a log that records none (0.1 s)
        criteria = load_criteria(criteria_file) if criteria_file else None
        results: list[_pipeline.AnalysisResult] = []
        bad = False
        for path in _log_reader.expand_log_paths(logs):  # a directory of logs is many logs
            try:
                with _progress(path, fmt == "table" and err_console.is_terminal) as progress:
                    log = _log_reader.read_log(path, chosen, progress=progress)
                if not log.signals:  # nothing mapped is in it: exit 2, not an empty pass
                    raise BrakelabDataError(nothing_found(log, chosen))
                # a brakelab log records its vehicle: the default is only for logs that do not
                if given is not None or log.metadata.get("vehicle"):
                    veh = given
                else:
                    fallback = fallback or _vehicle_file.load_vehicle("fenice")
                    veh = fallback
                result = _pipeline.analyse_log(log, veh, criteria)
            except (BrakelabDataError, BrakelabInputError) as exc:
                print_error(exc)
                bad = True
                continue
            results.append(result)
            if fmt == "json":
                typer.echo(json.dumps(_output.analysis_document(result), allow_nan=False))
            elif fmt == "table":
                _print_table(result)
        if fmt == "csv":
            typer.echo(_output.metrics_csv(results), nl=False)
        if out is not None and results:
            for written in _output.write_analysis(results, out, overwrite=force):
                say(f"wrote {written}", err_console)
        if bad:
            raise typer.Exit(EXIT_BAD_INPUT)
        if criteria and not all(r.passed and r.events for r in results):
            raise typer.Exit(EXIT_FAILED)
