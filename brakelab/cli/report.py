"""``brakelab report DIR``: analyse a campaign's logs, judge its criteria, compare with a
baseline and write ``DIR/report/`` (HTML, Markdown, JSON, CSV, JUnit).

Exit code 0 when every run ran and passed and nothing regressed, 1 otherwise, 2 for bad input
(including a baseline from another campaign).
"""

from __future__ import annotations

import contextlib
import dataclasses
from pathlib import Path

import typer
from rich.console import Console

from brakelab.cli.common import EXIT_FAILED, console, handle_errors, is_ci

CI_HELP = (
    "CI mode: plain output, and the Markdown summary appended to $GITHUB_STEP_SUMMARY when set (also on with CI=true)."
)


def print_outcome(outcome, out: Console) -> None:
    """A few plain lines (``brakelab.report.text.outcome_lines``): verdict, counts of the four
    statuses, failures with value +- std, unit and reason, runs in error, regressions, files."""
    from brakelab.report.text import outcome_lines

    for line in outcome_lines(outcome):
        out.print(line, highlight=False, soft_wrap=True, markup=False)


@handle_errors
def report_command(
    out_dir: str = typer.Argument(..., help="Campaign output directory (holds manifest.json and runs/), or its "
                                            "storage URL (s3://bucket/prefix, see docs/clusters.md)."),
    baseline: Path = typer.Option(None, "--baseline", help="Baseline: a campaign directory or a results.json."),
    tolerance: Path = typer.Option(None, "--tolerance", help="Tolerance file (YAML) for the baseline comparison."),
    formats: str = typer.Option(
        "html,md,json,csv,junit", "--format", help="Comma-separated: html, md, json, csv, junit."
    ),
    runs: str = typer.Option(None, "--runs", help="Run ids to draw as well (comma-separated), or 'all'."),
    jobs: int = typer.Option(None, "--jobs", help="Processes for analysis and plots (default: the number of cores)."),
    ci: bool = typer.Option(False, "--ci", help=CI_HELP),
) -> None:
    """Write DIR/report/ and exit 1 if a run failed a criterion, did not run, or regressed."""
    from brakelab.campaign.executors import make_backend
    from brakelab.report.baseline import read_tolerances
    from brakelab.report.build import github_summary_path, parse_formats, write_report

    tolerances = read_tolerances(tolerance) if tolerance is not None else None
    fmts = parse_formats(formats)
    summary = github_summary_path(ci)
    from brakelab.io import storage

    store = storage.remote_store(out_dir, option="DIR")
    with make_backend(jobs) as backend, (storage.remote_report_dir(store) if store else contextlib.nullcontext()) as mirror:
        outcome = write_report(
            mirror.local if mirror else storage.local_path(out_dir),
            baseline=baseline,
            tolerances=tolerances,
            formats=fmts,
            runs=runs,
            summary_path=summary,
            executor=backend.executor,
        )
        if mirror is not None:  # the new report (and analysis results) back to the URL
            mirror.push()
            outcome = dataclasses.replace(outcome, out_dir=store.url)
    print_outcome(outcome, Console(color_system=None, highlight=False, emoji=False) if ci or is_ci() else console)
    if outcome.exit_code:
        raise typer.Exit(EXIT_FAILED)


def register(app: typer.Typer) -> None:
    app.command("report")(report_command)
