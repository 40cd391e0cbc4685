"""Load a campaign's runs for the report: the compact analysis results, or read each log,
analyse it and judge its criteria.

Each run's results are cached in ``DIR/analysis/<run id>.json`` (the campaign's worker writes
them right after the run, :func:`analyse_run` from the log it has just written; see
:mod:`brakelab.io.manifest`). :func:`load_run` takes them when they were made by this brakelab
build (its version and sources, :func:`brakelab.io.build.build_id`: a ``git pull`` that changes
the analysis makes them stale), from the log the manifest records (sha256, checked against the file when it was kept)
and for the run's criteria; otherwise it reads and analyses the log and writes the cache. The
log itself is read again only when a view asks for it (:class:`RunData` loads it lazily).
A run whose log was not kept (``--keep-logs``) is reported from its cached results alone.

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

from brakelab.criteria import Criterion, evaluate_criteria
from brakelab.errors import BrakelabDataError, BrakelabInputError
from brakelab.io.build import build_id
from brakelab.io.log_data import LogData
from brakelab.io.manifest import (MANIFEST_RESULT_KEYS, analysis_build, analysis_record, file_sha256, read_analysis,
                                  write_analysis)
from brakelab.io.manifest_check import log_hash_problem, run_log_path
from brakelab.report.results import CriterionResult, RunResult, plain
from brakelab.vehicle.model import Vehicle

from brakelab.lazy import lazy_module

_pipeline = lazy_module("brakelab.analysis.pipeline")
_log_reader = lazy_module("brakelab.io.log_reader")
_mcap_log = lazy_module("brakelab.io.mcap_log")  # the log writer's module (numba): only its metadata reader

MANIFEST_LABEL = "manifest.json"


@dataclass
class RunData:
    """A run's results with what the run view draws from: the log, the vehicle it records and
    the full analysis. Built by :meth:`lazy` (from cached results), those three are read from
    the log (when it was kept) the first time a view asks for them, so a report of 10,000 runs
    holds only the compact results of each. A dataclass (``dataclasses.replace`` keeps the
    log to read)."""

    result: RunResult
    loaded_log: LogData | None = None
    loaded_vehicle: Vehicle | None = None
    loaded_analysis: _pipeline.AnalysisResult | None = None
    source: tuple[Path, dict[str, Any]] | None = None  # (campaign directory, manifest entry) to load from

    @classmethod
    def lazy(cls, result: RunResult, out_dir: Path, entry: dict[str, Any]) -> "RunData":
        """A run whose log (``entry['log']`` in ``out_dir``) is read only when asked for."""
        return cls(result, source=(Path(out_dir), entry))

    def _load(self) -> None:
        if self.source is None:
            return
        out_dir, entry = self.source
        self.source = None
        full = analyse_run(out_dir, entry)
        self.loaded_log, self.loaded_vehicle, self.loaded_analysis = full.log, full.vehicle, full.analysis

    @property
    def log(self) -> LogData | None:
        self._load()
        return self.loaded_log

    @property
    def vehicle(self) -> Vehicle | None:
        """The vehicle the log records (its metadata record only: the log is not analysed)."""
        if self.loaded_vehicle is None and self.source is not None:
            out_dir, entry = self.source
            try:
                meta = _mcap_log.read_log_metadata(run_log_path(out_dir, str(entry.get("log"))))
                self.loaded_vehicle = _pipeline.vehicle_for(LogData(str(entry.get("log")), "", "brakelab", metadata=meta),
                                                  None)[0]
            except (BrakelabDataError, BrakelabInputError, OSError):
                self._load()
        return self.loaded_vehicle

    @property
    def analysis(self) -> _pipeline.AnalysisResult | None:
        self._load()
        return self.loaded_analysis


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


def _cache_key(entry: dict[str, Any]) -> dict[str, Any]:
    return {"log_sha256": entry.get("log_sha256"), "criteria": entry.get("criteria") or {}, "version": build_id()}


def cache_record(entry: dict[str, Any], result: RunResult) -> bytes:
    """The bytes of ``DIR/analysis/<run id>.json`` for ``result`` of manifest entry ``entry``."""
    key = _cache_key(entry)
    return analysis_record(result.to_json(), key["log_sha256"], key["criteria"], key["version"])


def cached_run(out_dir: Path, entry: dict[str, Any], *, base: str | None = None) -> RunData | None:
    """A manifest entry from its cached results, or None when there are none valid (see the
    module doc); the log, when kept, is read only if a view asks for it. ``base``: ``out_dir``
    resolved (:func:`brakelab.io.manifest_check.resolved_dir`), for a report of many runs."""
    if entry.get("status") != "done" or not entry.get("log_sha256"):
        return None
    out_dir = Path(out_dir)
    run_id = str(entry.get("id"))
    cached = read_analysis(out_dir, run_id, **_cache_key(entry))
    if cached is None:
        return None
    kept = bool(entry.get("log"))
    if kept:
        try:
            path = run_log_path(out_dir, str(entry["log"]), base)
        except BrakelabInputError:  # the full load says why
            return None
        if not path.is_file() or file_sha256(path) != entry["log_sha256"]:
            return None
    base = _entry_result(entry)  # what the manifest says wins over what the cache says (and is not in it)
    result = RunResult.from_json({"case": base.case, "status": base.status} | cached)
    for name in MANIFEST_RESULT_KEYS:
        setattr(result, name, getattr(base, name))
    return RunData.lazy(result, out_dir, entry) if kept else RunData(result)


def load_run(out_dir: Path, entry: dict[str, Any], *, cache: bool = True) -> RunData:
    """One manifest entry: from its cached results when valid (see the module doc), else read
    and analysed (and, with ``cache``, the results cached). The RunData holds the compact
    results; the log and the full analysis are read again if a view asks for them."""
    out_dir = Path(out_dir)
    if cache and (data := cached_run(out_dir, entry)) is not None:
        return data
    if not entry.get("log") and entry.get("status") == "done" and entry.get("log_kept") is False:
        result = _entry_result(entry)
        made_by = analysis_build(out_dir, str(entry.get("id")))
        if made_by is not None and made_by != build_id():
            result.error = (f"the log was not kept (--keep-logs) and its analysis result in analysis/ was made by "
                            f"another brakelab build ({made_by}; this is {build_id()}): run the campaign again, "
                            "or report it with the build that made it")
        else:
            result.error = "the log was not kept (--keep-logs) and no valid analysis result for it is in analysis/"
        return RunData(result)
    data = analyse_run(out_dir, entry)
    r = RunResult.from_json(data.result.to_json())  # the same values as from the cache
    if cache and r.error is None and r.log_sha256 and data.log is not None and data.log.sha256 == r.log_sha256:
        try:
            write_analysis(out_dir, r.id, cache_record(entry, r))
        except OSError:  # a read-only campaign directory: the report goes on without the cache
            pass
    return RunData.lazy(r, out_dir, entry) if data.log is not None else RunData(r)


def analyse_run(out_dir: Path, entry: dict[str, Any], log: LogData | None = None) -> RunData:
    """One manifest entry, its log read and analysed (no cache).

    Messages name the log by its path relative to ``out_dir`` (as the manifest does), so the
    results do not depend on where the campaign directory or a worker's copy of it lies.
    ``log``: the entry's log, already read (the campaign worker reads the bytes it has just
    written, :func:`brakelab.io.log_reader.read_log_bytes`, labelled with the path of the file).
    """
    data = _analyse_run(Path(out_dir), entry, log)
    r = data.result
    if r.log:
        where = str(Path(out_dir) / r.log)
        if r.error:
            r.error = r.error.replace(where, r.log)
        r.warnings = [w.replace(where, r.log) for w in r.warnings]
    return data


def _analyse_run(out_dir: Path, entry: dict[str, Any], given: LogData | None = None) -> RunData:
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
    if given is None and not path.is_file():
        result.error = f"log missing: {result.log}"
        return RunData(result)
    try:
        log = given if given is not None else _log_reader.read_log(path)
    except (BrakelabDataError, BrakelabInputError) as exc:
        result.error = f"log not readable: {exc}"
        return RunData(result)
    if (problem := log_hash_problem(log.sha256, result.log_sha256)) is not None:
        result.error = problem  # another file than the campaign wrote: not judged against this run's criteria
        return RunData(result)
    result.scenario = plain(log.metadata.get("scenario") or {})
    try:
        analysis = _pipeline.analyse_log(log, None, criteria)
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
