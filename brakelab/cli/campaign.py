"""``brakelab run CAMPAIGN`` and ``brakelab campaign validate|show FILE``."""

from __future__ import annotations

import contextlib
import json
from enum import Enum
from pathlib import Path

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table
from rich.text import Text

from brakelab.campaign.limits import MAX_RUNS
from brakelab.cli.common import EXIT_FAILED, console, err_console, escape, handle_errors, say

class KeepLogs(str, Enum):
    all = "all"
    failed = "failed"
    none = "none"


campaign_app = typer.Typer(help="Check and list campaign files without running them.", no_args_is_help=True)


@handle_errors
def run_command(
    campaign: Path = typer.Argument(..., help="Campaign file (YAML), or a bundled campaign by name (brakelab campaign list), e.g. quick."),
    out: str = typer.Option(..., "--out", help="Output directory: manifest.json and runs/<run id>.mcap; or a storage "
                                               "URL through fsspec (s3://bucket/prefix, gs://..., file:///path; "
                                               "the backend installed, e.g. s3fs), see docs/clusters.md."),
    jobs: int = typer.Option(None, "--jobs", help="Local worker processes (default: the number of cores; 1 = in this process)."),
    scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler address (tcp://host:8786) instead of local processes."),
    resume: bool = typer.Option(False, "--resume", help="Keep the runs already done in OUT; run the rest."),
    force: bool = typer.Option(False, "--force", help="Replace the campaign outputs in OUT (only files its manifest owns)."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar (CI)."),
    report: bool = typer.Option(True, "--report/--no-report", help="Analyse the logs and write OUT/report/ at the end."),
    ci: bool = typer.Option(False, "--ci", help="CI mode (also when $CI is set): plain output, summary to $GITHUB_STEP_SUMMARY."),
    max_runs: int = typer.Option(MAX_RUNS, "--max-runs", min=1,
                                 help="Refuse a campaign that expands to more runs than this."),
    keep_logs: KeepLogs = typer.Option(
        KeepLogs.all, "--keep-logs", case_sensitive=False,
        help="Logs to keep in OUT/runs/: all; failed (runs failing or unavailable on a criterion, and the runs the "
             "report draws); none. Every run's results stay in OUT/analysis/.",
    ),
) -> None:
    """Expand CAMPAIGN, simulate every run, record its log, analyse and report; exit 1 if a run or a criterion failed."""
    from brakelab.cli.common import is_ci

    ci = ci or is_ci()
    quiet = quiet or ci
    from brakelab.campaign.executors import make_backend
    from brakelab.campaign.expand import plan_campaign
    from brakelab.campaign.runner import run_campaign
    from brakelab.io.storage import check_out, display

    if jobs is not None and scheduler is not None:
        raise typer.BadParameter("give --jobs or --scheduler, not both")
    plan = plan_campaign(campaign, max_runs=max_runs)
    check_out(out, resume=resume, force=force)  # refused before anything is printed or started (a bad URL too)
    bar = None if quiet else Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), console=err_console,
        # redrawn 10 times a second only where someone sees it: into a file or a pipe rich
        # would build the whole bar 10 times a second and print only the last (0.65 s of CPU
        # in a 2-minute campaign); the final state is printed either way
        auto_refresh=err_console.is_terminal,
    )
    with make_backend(jobs, scheduler, plan=plan) as backend, bar or contextlib.nullcontext():
        show = started = report_show = None
        if bar is not None:
            tasks: dict[str, int] = {}

            def started(todo: int) -> None:
                say(f"{plan.campaign.name}: {len(plan.runs)} runs ({todo} to do) on {backend.description}", err_console)
                tasks["runs"] = bar.add_task(escape(plan.campaign.name), total=len(plan.runs), status="")

            def show(p) -> None:
                if "runs" in tasks:
                    bar.update(tasks["runs"], completed=p.done + p.failed,
                               status=f"{p.done} done, {p.failed} failed, {p.remaining} to go")

            def report_show(phase: str, done: int, total: int) -> None:
                label = {"results": "report: run results", "figures": "report: figures", "files": "report: files"}
                if phase not in tasks:
                    for other in [k for k in tasks if k != "runs"]:
                        bar.update(tasks[other], visible=False)
                    tasks[phase] = bar.add_task(label.get(phase, phase), total=total, status="")
                bar.update(tasks[phase], completed=done, total=total)

        outcome = run_campaign(plan, out, executor=backend.executor, max_in_flight=backend.max_in_flight,
                               resume=resume, force=force, progress=show, report=report, ci=ci,
                               keep_logs=keep_logs.value, return_logs=backend.return_logs, started=started,
                               report_progress=report_show)
    counts = outcome.manifest["counts"]
    say(f"{plan.campaign.name}: {counts['done']} done, {counts['failed']} failed "
        f"({outcome.simulated} simulated, {outcome.skipped} kept from before); manifest {display(out, 'manifest.json')}")
    for run in outcome.manifest["runs"]:
        if run["status"] == "failed":
            say(f"failed {run['id']} ({run['case']}): {run['error']}", err_console)
    if report:
        say(f"report {display(out, 'report/report.html')}: {outcome.post.failed_criteria} criteria failed or unavailable")
    if not outcome.ok:
        raise typer.Exit(EXIT_FAILED)


@campaign_app.command("validate")
@handle_errors
def validate_command(
    file: Path = typer.Argument(..., help="Campaign file (YAML), or a bundled campaign's name (campaign list)."),
    max_runs: int = typer.Option(MAX_RUNS, "--max-runs", min=1,
                                 help="Refuse a campaign that expands to more runs than this."),
) -> None:
    """Check FILE (schema, names, every run) without running it; print the run count."""
    from brakelab.campaign.expand import plan_campaign

    plan = plan_campaign(file, max_runs=max_runs)
    per_case: dict[str, int] = {}
    for run in plan.refs:
        per_case[run.case] = per_case.get(run.case, 0) + 1
    say(f"{file}: valid, {len(plan.runs)} runs")
    for case, count in per_case.items():
        say(f"  {case}: {count}")


@campaign_app.command("show")
@handle_errors
def show_command(
    file: Path = typer.Argument(..., help="Campaign file (YAML), or a bundled campaign's name (campaign list)."),
    max_runs: int = typer.Option(MAX_RUNS, "--max-runs", min=1,
                                 help="Refuse a campaign that expands to more runs than this."),
) -> None:
    """List the expanded runs of FILE: id, case, seed, scenario and swept or drawn parameters."""
    from brakelab.campaign.expand import plan_campaign

    plan = plan_campaign(file, max_runs=max_runs)
    table = Table(title=escape(f"{plan.campaign.name}: {len(plan.runs)} runs"))
    table.add_column("run id", no_wrap=True)
    for column in ("case", "seed", "scenario"):
        table.add_column(column)
    table.add_column("parameters", overflow="fold")
    for run in plan.runs:
        s = run.scenario
        scenario = f"{s.manoeuvre} {s.initial_speed_kmh:g} km/h {s.surface} {s.strategy}" + (" abs" if s.abs else "")
        parameters = ", ".join(f"{k}={v if isinstance(v, str) else json.dumps(v)}" for k, v in run.parameters.items())
        table.add_row(*(Text(cell) for cell in (run.id, run.case, str(run.seed), scenario, parameters)))
    console.print(table)


@campaign_app.command("list")
@handle_errors
def list_command() -> None:
    """List the campaigns bundled with brakelab, runnable by name (brakelab run NAME)."""
    from brakelab.cli.common import table_box
    from brakelab.io.bundled_campaigns import bundled_campaigns

    table = Table(title="bundled campaigns (brakelab run NAME --out DIR)", box=table_box())
    table.add_column("name", no_wrap=True)
    table.add_column("what it tests")
    for c in bundled_campaigns():
        table.add_row(Text(c.name), Text(c.description))
    console.print(table)


def register(app: typer.Typer) -> None:
    app.command("run")(run_command)
    app.add_typer(campaign_app, name="campaign")
