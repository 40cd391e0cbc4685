"""Load a campaign's runs for the report: read each log, analyse it, judge its criteria.

The analysis is :func:`brakelab.analysis.pipeline.analyse_log` with the run's criteria from
the manifest (judged per braking event by :func:`brakelab.criteria.evaluate_criteria`;
with no event every criterion is unavailable). The vehicle is the one the log records. The
run-level metrics are those of the run's first braking event; ``events`` holds them all.

A log that is missing or cannot be read or analysed (or on which the analysis raises) gives
a run in error, never an exception: the report still gets written, and says so.
A log whose sha256 differs from the manifest's is a run in error (not the log of this run),
and a log path outside DIR is refused (:mod:`brakelab.io.manifest_check`). A log with
integrity damage (a CRC mismatch, lost chunks or unreadable records, or a gap or the end of
the data inside a braking event: ``AnalysisResult.integrity``) gives a run in error, with the
reason, so that it never passes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from brakelab.analysis.pipeline import AnalysisResult, analyse_log
from brakelab.criteria import Criterion, evaluate_criteria
from brakelab.errors import BrakelabDataError, BrakelabInputError
from brakelab.io.log_data import LogData
from brakelab.io.log_reader import read_log
from brakelab.io.manifest_check import log_hash_problem, run_log_path
from brakelab.report.results import CriterionResult, RunResult, plain
from brakelab.vehicle.model import Vehicle

MANIFEST_LABEL = "manifest.json"


@dataclass
class RunData:
    """A run's results with what the run view draws from."""

    result: RunResult
    log: LogData | None = None
    vehicle: Vehicle | None = None
    analysis: AnalysisResult | None = None


def _entry_result(entry: dict[str, Any]) -> RunResult:
    return RunResult(
        id=str(entry.get("id")),
        case=str(entry.get("case")),
        parameters=entry.get("parameters") or {},
        seed=entry.get("seed"),
        status=str(entry.get("status")),
        error=entry.get("error"),
        log=entry.get("log"),
        log_sha256=entry.get("log_sha256"),
    )


def _criteria(entry: dict[str, Any]) -> dict[str, Criterion]:
    try:
        return {name: Criterion.model_validate(spec) for name, spec in (entry.get("criteria") or {}).items()}
    except ValidationError as err:
        raise BrakelabInputError(
            f"run {entry.get('id')}: criteria in the manifest do not validate ({err.errors()[0]['msg']})",
            file=MANIFEST_LABEL,
        ) from None


def load_run(out_dir: Path, entry: dict[str, Any]) -> RunData:
    """One manifest entry, read and analysed."""
    result = _entry_result(entry)
    criteria = _criteria(entry)
    if result.status != "done":
        result.error = result.error or f"run {result.status}"
        return RunData(result)
    if not result.log:
        result.error = "the manifest records no log for this run"
        return RunData(result)
    try:  # a relative path inside DIR (brakelab.io.manifest_check)
        path = run_log_path(out_dir, result.log)
    except BrakelabInputError as exc:
        result.error = f"log path refused: {exc}"
        return RunData(result)
    if not path.is_file():
        result.error = f"log missing: {result.log}"
        return RunData(result)
    try:
        log = read_log(path)
    except (BrakelabDataError, BrakelabInputError) as exc:
        result.error = f"log not readable: {exc}"
        return RunData(result)
    if (problem := log_hash_problem(log.sha256, result.log_sha256)) is not None:
        result.error = problem  # another file than the campaign wrote: not judged against this run's criteria
        return RunData(result)
    result.scenario = plain(log.metadata.get("scenario") or {})
    try:
        analysis = analyse_log(log, None, criteria)
    except (BrakelabDataError, BrakelabInputError) as exc:
        result.error = f"log not analysable: {exc}"
        return RunData(result, log)
    except Exception as exc:  # a fault of the analysis on this log: report it, go on with the others
        result.error = f"analysis failed: {type(exc).__name__}: {exc}"
        return RunData(result, log)
    events = analysis.events
    result.events = [plain(e.metrics) for e in events]
    result.metrics = dict(result.events[0]) if events else {}
    result.warnings.extend(analysis.warnings)
    result.warnings.extend(f"braking rejected at {ev.t_start_s:.2f} s: {ev.reason}" for ev in analysis.rejected)
    for k, e in enumerate(events):
        result.warnings.extend(f"event {k}: {note}" for note in e.notes)
    tagged = [(k if len(events) > 1 else None, v) for k, e in enumerate(events) for v in e.verdicts]
    if criteria and not events:  # nothing measured: every criterion is unavailable
        tagged = [(None, v) for v in evaluate_criteria(criteria, {})]
    result.verdicts = [
        CriterionResult(v.metric, v.criterion.describe(), v.criterion.source, plain(v.value), v.status, v.message, k,
                        v.std, v.reason, v.criterion.marginal)
        for k, v in tagged
    ]
    if analysis.integrity:  # a damaged log: the run is in error, whatever its verdicts
        shown = "; ".join(analysis.integrity[:3]) + (f"; and {len(analysis.integrity) - 3} more"
                                                     if len(analysis.integrity) > 3 else "")
        result.error = result.error or f"damaged log: {shown}"
    return RunData(result, log, analysis.vehicle, analysis)
