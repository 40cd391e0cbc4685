"""``brakelab inspect LOG...``: what a log holds, and which quantities analysis will find in it."""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
from typing import Any

import typer
from rich.markup import escape
from rich.table import Table
from rich.text import Text

from brakelab import __version__
from brakelab.cli.choices import TableOrJson
from brakelab.cli.common import EXIT_BAD_INPUT, console, err_console, handle_errors, print_warning
from brakelab.errors import BrakelabDataError, BrakelabInputError

from brakelab.lazy import lazy_module

_log_data = lazy_module("brakelab.io.log_data")
_log_reader = lazy_module("brakelab.io.log_reader")
_mapping = lazy_module("brakelab.io.mapping")

PROGRESS_MIN_BYTES = 16 * 2**20  # show a progress bar for logs larger than this
_NUMERIC_COLUMNS = {"messages", "rate Hz", "first s", "last s", "samples"}


def inspect_summary(data: _log_data.LogData, mapping: _mapping.Mapping | None) -> dict[str, Any]:
    """The JSON-ready description of a log read with ``mapping`` (None: built-in)."""
    status = _log_reader.quantity_status(data, mapping)
    firsts = [t["first_s"] for t in data.topics if t["first_s"] is not None]
    lasts = [t["last_s"] for t in data.topics if t["last_s"] is not None]
    return {
        "brakelab_version": __version__,
        "log": {"path": data.path, "sha256": data.sha256, "source": data.source},
        "mapping": (mapping or _mapping.builtin_mapping()).label,
        "duration_s": max(lasts) - min(firsts) if firsts else None,
        "messages": sum(t["count"] for t in data.topics),
        "topics": data.topics,
        "quantities": {
            "found": {k: {f: v for f, v in s.items() if f != "found"} for k, s in status.items() if s["found"]},
            "missing": {k: s["reason"] for k, s in status.items() if not s["found"]},
        },
        "metadata": data.metadata,
        "damage": [d.as_dict() for d in data.damage],
        "warnings": data.warnings,
    }


def _num(value, fmt: str = "{:.6g}") -> str:
    return "-" if value is None else fmt.format(value)


def _tables(summary: dict[str, Any]) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, headers, rows) of the topic and quantity tables."""
    topics = [
        [t["name"], t["schema"] or "-", t["schema_encoding"] or "-", t["message_encoding"], str(t["count"]),
         _num(t["rate_hz"], "{:.4g}"), _num(t["first_s"]), _num(t["last_s"]), _topic_damage(t)]
        for t in summary["topics"]
    ]
    found = summary["quantities"]["found"]
    quantities = [
        [name, "found", str(q["samples"]), _num(q["rate_hz"], "{:.4g}"), f"{q['topic']} {q['field']} [{q['unit']}]"]
        for name, q in found.items()
    ] + [[name, "missing", "-", "-", reason] for name, reason in summary["quantities"]["missing"].items()]
    return [
        ("topics", ["topic", "schema", "schema enc.", "message enc.", "messages", "rate Hz", "first s", "last s",
                    "damage"], topics),
        (f"quantities for analysis ({len(found)} found, mapping {summary['mapping']})",
         ["quantity", "status", "samples", "rate Hz", "source / reason"], quantities),
    ]


def _topic_damage(topic: dict[str, Any]) -> str:
    """A topic's damage in short: gaps, duplicated and out-of-order messages ("-" for none)."""
    parts = [f"{topic[key]} {label}" for key, label in (("gaps", "gaps"), ("duplicates", "duplicates"),
                                                       ("out_of_order", "out of order")) if topic.get(key)]
    return ", ".join(parts) or "-"


def _damage_lines(summary: dict[str, Any]) -> list[str]:
    """The damage found, one line per kind: how many, and the first."""
    by_kind: dict[str, list[dict[str, Any]]] = {}
    for d in summary["damage"]:
        by_kind.setdefault(d["kind"], []).append(d)
    lines = []
    for kind, items in by_kind.items():
        more = f" (and {len(items) - 1} more)" if len(items) > 1 else ""
        lines.append(f"{kind.replace('_', ' ')}: {len(items)}: {items[0]['message']}{more}")
    return lines


def _heading(summary: dict[str, Any]) -> list[str]:
    log = summary["log"]
    lines = [
        f"log: {log['path']}",
        f"sha256: {log['sha256']}",
        f"source: {log['source'] if summary['quantities']['found'] else 'no quantity found'}   "
        f"duration: {_num(summary['duration_s'])} s   messages: {summary['messages']}",
    ]
    meta = {k: v for k, v in summary["metadata"].items() if isinstance(v, (str, int, float))}
    if meta:
        lines.append("metadata: " + ", ".join(f"{k}={v}" for k, v in meta.items()))
    return lines


def _print_plain(summary: dict[str, Any]) -> None:
    lines = _heading(summary)
    for title, headers, rows in _tables(summary):
        widths = [max(len(str(c)) for c in column) for column in zip(headers, *rows)]
        lines.append(f"{title}:")
        for row in [headers, *rows]:
            lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip())
    damage = _damage_lines(summary)
    lines.append("damage:" + ("" if damage else " none found"))
    lines += [f"  - {line}" for line in damage]
    if summary["warnings"]:
        lines += ["warnings:"] + [f"  - {w}" for w in summary["warnings"]]
    typer.echo("\n".join(lines))


def _print_rich(summary: dict[str, Any]) -> None:
    for line in _heading(summary):
        console.print(line, highlight=False, markup=False)
    for title, headers, rows in _tables(summary):
        table = Table(title=escape(title), title_justify="left")
        for header in headers:
            table.add_column(header, justify="right" if header in _NUMERIC_COLUMNS else "left")
        for row in rows:
            style = {"found": "green", "missing": "red"}.get(row[1], "")
            table.add_row(*(Text(cell) for cell in row), style=style)
        console.print(table)
    damage = _damage_lines(summary)
    if not damage:
        console.print("damage: none found", highlight=False, markup=False)
    for line in damage:
        console.print(f"[bold red]damage:[/bold red] {escape(line)}", highlight=False, soft_wrap=True)
    for warning in summary["warnings"]:
        print_warning(warning)


@contextlib.contextmanager
def _progress(path: Path, enabled: bool):
    """A progress callback for read_log: a transient bar on a terminal for long logs."""
    if not enabled or sum(f.stat().st_size for f in _log_reader.log_files(path)[0]) < PROGRESS_MIN_BYTES:
        yield None
        return
    from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn, TimeRemainingColumn  # long logs only

    with Progress(
        TextColumn("{task.description}"), BarColumn(), DownloadColumn(), TimeRemainingColumn(),
        console=err_console, transient=True,
    ) as bar:
        task = bar.add_task(f"reading {path.name}", total=None)
        yield lambda done, total: bar.update(task, completed=done, total=total)


def register(app: typer.Typer) -> None:
    @app.command("inspect")
    @handle_errors
    def inspect_cmd(
        logs: list[Path] = typer.Argument(..., help="MCAP files or rosbag2 directories.", show_default=False),
        mapping: str = typer.Option(
            None, "--mapping", "-m", help="Mapping file, or a bundled mapping name (default: brakelab's own logs)."
        ),
        fmt: TableOrJson = typer.Option(TableOrJson.table, "--format", case_sensitive=False,
                                        help="table, or json (one JSON object per log)."),
        as_json: bool = typer.Option(False, "--json", hidden=True, help="Same as --format json."),
    ) -> None:
        """List a log's topics (schemas, encodings, counts, rates) and the quantities analysis finds."""
        as_json = as_json or fmt is TableOrJson.json
        chosen = _mapping.load_mapping(mapping) if mapping else None
        failed = False
        for path in _log_reader.expand_log_paths(logs):  # a directory of logs is many logs
            try:
                with _progress(path, not as_json and err_console.is_terminal) as progress:
                    data = _log_reader.read_log(path, chosen, progress=progress)
            except (BrakelabDataError, BrakelabInputError) as exc:
                err_console.print(f"[bold red]error:[/bold red] {escape(str(exc))}", highlight=False, soft_wrap=True)
                failed = True
                continue
            summary = inspect_summary(data, chosen)
            if as_json:
                typer.echo(json.dumps(summary, allow_nan=False))
            elif console.is_terminal:
                _print_rich(summary)
            else:
                _print_plain(summary)
        if failed:
            raise typer.Exit(EXIT_BAD_INPUT)
