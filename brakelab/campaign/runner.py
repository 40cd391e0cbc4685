"""Run a campaign: expand it, simulate and analyse every run on an executor, keep the manifest
current.

The manifest (``DIR/manifest.json``) lists every planned run in plan order with its status
(pending, done, failed). It is rewritten atomically as runs complete: after the first, then at
most about once a second (and at the end, on Ctrl-C and on a disk error), so a killed campaign loses at most the
last second of runs. Each run is analysed by its worker right after its log is written; the
compact results go to ``DIR/analysis/<run id>.json`` and the report builds from them.
``keep_logs`` (``all``, ``failed``, ``none``) says which logs stay; the runs the report
draws get their log back (re-simulated: a run's log is a function of its inputs).
With ``resume``, a run is not run again when its log is still the complete file the manifest
recorded (same sha256, readable MCAP summary), or, for a log not kept, when its analysis
results are valid for that sha256.

The output directory is locked while the campaign runs (:func:`brakelab.io.manifest.lock_out_dir`);
a full disk or a read-only directory stops the campaign with a BrakelabInputError (exit 2)
and leaves the last manifest written, which is consistent with the files.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from brakelab import __version__
from brakelab.campaign.executors import InProcessExecutor, RunOutcome, RunTask, execute_run, plan_in_workers
from brakelab.campaign.expand import CampaignPlan, RunRef, RunSpec, plan_campaign
from brakelab.campaign.postprocess import PostProcessResult, post_process
from brakelab.errors import BrakelabInputError
from brakelab.io import storage
from brakelab.io.build import build_id
from brakelab.report.drawers import drawing_pool
from brakelab.io.manifest import (KEEP_LOGS, MANIFEST_FORMAT, MANIFEST_FORMAT_VERSION, file_sha256, is_out_dir_error,
                                  MANIFEST_NAME, RUN_INDENT, lock_out_dir, log_is_complete, log_relpath, manifest_dumps, manifest_text,
                                  open_out_dir, out_dir_error, read_analysis, remove_run_logs, remove_temporaries,
                                  write_analysis, write_manifest_text)

SAVE_INTERVAL_S = 1.0  # the manifest is rewritten at most this often while runs complete


@dataclass(frozen=True)
class RunProgress:
    """Counts after each completed run (``skipped``: already done, from a resumed manifest)."""

    total: int
    done: int
    failed: int
    skipped: int

    @property
    def remaining(self) -> int:
        return self.total - self.done - self.failed


@dataclass(frozen=True)
class CampaignOutcome:
    manifest: dict[str, Any]
    out_dir: Path | str  # a storage URL for a remote campaign directory
    simulated: int  # runs executed this time
    skipped: int  # runs kept from a resumed manifest
    post: PostProcessResult

    @property
    def failed(self) -> int:
        return sum(run["status"] == "failed" for run in self.manifest["runs"])

    @property
    def ok(self) -> bool:
        """No run failed and no criterion failed."""
        return self.failed == 0 and self.post.failed_criteria == 0


def _criteria_json(criteria: dict[str, Any]) -> dict[str, Any]:
    return {name: c.model_dump(exclude_defaults=True) for name, c in criteria.items()}


def _entry(run: RunRef | RunSpec, criteria: dict[str, Any] | None = None) -> dict[str, Any]:
    """The manifest entry of a planned run (``criteria``: its criteria as JSON, when known:
    the runs of a case share one dict)."""
    return {
        "id": run.id,
        "case": run.case,
        "parameters": run.parameters,
        "seed": run.seed,
        "status": "pending",
        "error": None,
        "log": None,
        "log_sha256": None,
        "log_kept": False,
        "criteria": criteria if criteria is not None else _criteria_json(run.criteria),
    }


def _still_valid(entry: dict[str, Any], out_dir: Path) -> bool:
    """A done entry whose log is the file it recorded, complete; or whose log was not kept and
    whose analysis results are valid for the log it recorded."""
    if entry.get("status") != "done" or not entry.get("log_sha256"):
        return False
    if not entry.get("log"):
        return entry.get("log_kept") is False and read_analysis(
            out_dir, entry["id"], log_sha256=entry["log_sha256"], criteria=entry.get("criteria") or {},
            version=build_id()) is not None  # (made by this build: else the run is made again)
    log = out_dir / entry["log"]
    return log.is_file() and file_sha256(log) == entry["log_sha256"] and log_is_complete(log)


def _manifest_head(plan: CampaignPlan, counts: dict[str, int], keep_logs: str, outputs: tuple[str, ...],
                   report_key: str | None = None) -> dict[str, Any]:
    head = {
        "format": MANIFEST_FORMAT,
        "format_version": MANIFEST_FORMAT_VERSION,
        "brakelab_version": __version__,
        "campaign": {
            "name": plan.campaign.name,
            "file": plan.source.path.name,
            "sha256": plan.source.sha256,
            "vehicle": plan.campaign.vehicle,
            "seed": plan.campaign.seed,
            **({"report": plan.campaign.report.model_dump(exclude_defaults=True)} if plan.campaign.report else {}),
        },
        "counts": {"runs": len(plan.runs), **counts},
        "keep_logs": keep_logs,
        "runs": None,  # placeholder: filled by _Entries.manifest (keeps the key order)
        "outputs": list(outputs),
    }
    if report_key:
        head["report_inputs_sha256"] = report_key
    return head


class _Entries:
    """The manifest's runs, with their encoded lines and counts kept current as runs complete
    (a rewrite of the manifest joins lines; a progress update reads counters)."""

    def __init__(self, plan: CampaignPlan) -> None:
        self.plan = plan
        shared: dict[int, tuple[Any, dict[str, Any]]] = {}  # criteria JSON by id() of the plan's criteria
        self.by_id = {}
        for run in plan.refs:
            key = id(run.criteria)
            if key not in shared or shared[key][0] is not run.criteria:
                shared[key] = (run.criteria, _criteria_json(run.criteria))
            self.by_id[run.id] = _entry(run, shared[key][1])
        self.order = [run.id for run in plan.refs]
        self.position = {rid: k for k, rid in enumerate(self.order)}
        # each run's line of the manifest, indented, in plan order (a rewrite joins them)
        self.lines = [RUN_INDENT + manifest_dumps(self.by_id[rid]) for rid in self.order]
        self.counts = {"done": 0, "failed": 0, "pending": len(self.order)}

    def update(self, run_id: str, values: dict[str, Any]) -> None:
        entry = self.by_id[run_id]
        self.counts[entry["status"]] -= 1
        entry.update(values)
        self.counts[entry["status"]] += 1
        self.lines[self.position[run_id]] = RUN_INDENT + manifest_dumps(entry)

    def manifest(self, keep_logs: str, outputs: tuple[str, ...], report_key: str | None = None
                 ) -> tuple[dict[str, Any], list[str]]:
        """The manifest and its runs' lines (indented, see :func:`manifest_text`)."""
        head = _manifest_head(self.plan, dict(self.counts), keep_logs, outputs, report_key)
        head["runs"] = [self.by_id[rid] for rid in self.order]
        return head, self.lines


def _record(run_id: str, outcome: RunOutcome) -> dict[str, Any]:
    done = outcome.status == "done"
    return {
        "status": outcome.status,
        "error": outcome.error,
        "log": log_relpath(run_id) if done and outcome.log_kept else None,
        "log_sha256": outcome.log_sha256,
        "log_kept": done and outcome.log_kept,
    }


def _outcome(future: cf.Future, run_id: str) -> RunOutcome:
    """The run's outcome; a worker that died or could not take the task fails the run."""
    try:
        return future.result()
    except Exception as exc:
        return RunOutcome(run_id, "failed", error=f"{type(exc).__name__}: {exc}")


def _os_error(outcome: RunOutcome) -> OSError:
    """The OSError a worker met writing into the output directory (it sends its text)."""
    code = outcome.os_errno
    return OSError(code, os.strerror(code)) if code else OSError(outcome.error)


class _OutDirFailed(Exception):
    """The output directory cannot take more (disk full, read-only): stop the campaign."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


def run_campaign(
    campaign: str | Path | CampaignPlan,
    out_dir: str | Path,
    *,
    executor: cf.Executor | None = None,
    max_in_flight: int | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[RunProgress], None] | None = None,
    report: bool = True,
    ci: bool = False,
    keep_logs: str = "all",
    return_logs: bool = False,
    started: Callable[[int], None] | None = None,
    report_progress: Callable[[str, int, int], None] | None = None,
) -> CampaignOutcome:
    """Run every run of ``campaign`` (a file or a plan) into ``out_dir``; see the module doc.

    ``executor``: any ``concurrent.futures.Executor`` (default: this process);
    ``max_in_flight``: runs submitted ahead (default 1 in process, else 8). A run that raises
    is recorded as failed and the others go on. On KeyboardInterrupt the runs not started are
    cancelled, those running are awaited and recorded, the manifest is written and the
    interrupt re-raised. ``keep_logs``: ``all``, ``failed`` or ``none`` (see the module doc);
    ``return_logs``: the workers do not share the output directory's disk and send the logs
    back (a cluster); ``started(runs to do)``: called once the output directory is locked and
    ready, before the first run; ``report_progress(phase, done, total)``: the report's phases.
    """
    plan = campaign if isinstance(campaign, CampaignPlan) else plan_campaign(campaign)
    if keep_logs not in KEEP_LOGS:
        raise BrakelabInputError("unknown --keep-logs value", field="--keep-logs", expected=", ".join(KEEP_LOGS),
                                 found=keep_logs)
    executor = executor or InProcessExecutor()
    window = max_in_flight or (1 if isinstance(executor, InProcessExecutor) else 8)
    options = dict(resume=resume, force=force, progress=progress, report=report, ci=ci, keep_logs=keep_logs,
                   return_logs=return_logs, started=started, report_progress=report_progress)
    store = storage.remote_store(out_dir)
    if store is not None:  # a storage URL: the campaign runs in a local copy, pushed as it goes
        with storage.remote_out_dir(store, resume=resume, force=force) as mirror, lock_out_dir(mirror.local):
            outcome = _run_locked(plan, mirror.local, executor, window, mirror=mirror, **options)
            return dataclasses.replace(outcome, out_dir=store.url)
    out = storage.local_path(out_dir)
    with lock_out_dir(out):
        return _run_locked(plan, out, executor, window, **options)


def _run_locked(plan: CampaignPlan, out: Path, executor: cf.Executor, window: int, *, resume: bool, force: bool,
                progress, report: bool, ci: bool, keep_logs: str, return_logs: bool, started, report_progress,
                mirror: storage.Mirror | None = None) -> CampaignOutcome:
    old = open_out_dir(out, resume=resume, force=force)
    entries = _Entries(plan)
    outputs: tuple[str, ...] = ()
    skipped = 0
    report_key: list[str | None] = [None]  # what the report in DIR was made from
    if old is not None:
        if old.get("campaign", {}).get("name") != plan.campaign.name:
            raise BrakelabInputError(
                f"the output directory holds campaign '{old.get('campaign', {}).get('name')}', "
                f"not '{plan.campaign.name}'; nothing was changed",
                file=str(out),
                suggestion="use another --out, or --force to replace it",
            )
        for previous in old.get("runs", []):
            if previous.get("id") in entries.by_id and _still_valid(previous, out):
                kept = {key: previous.get(key) for key in ("status", "error", "log", "log_sha256")}
                entries.update(previous["id"], {**kept, "log_kept": bool(previous.get("log"))})
                skipped += 1
        try:
            remove_run_logs(out, [r for r in old.get("runs", []) if r.get("id") not in entries.by_id])
            remove_temporaries(out, entries.order)  # half-written logs of the killed campaign
        except OSError as exc:
            if is_out_dir_error(exc):
                raise out_dir_error(exc, out) from None
            raise
        outputs = tuple(old.get("outputs", ()))
        if isinstance(old.get("report_inputs_sha256"), str):
            report_key[0] = old["report_inputs_sha256"]

    last_save = [0.0, 0.0]  # time of the last save, its duration
    try:
        last_text = [(out / MANIFEST_NAME).read_text(encoding="utf-8") if old is not None else None]
    except (OSError, UnicodeDecodeError):
        last_text = [None]

    def save() -> dict[str, Any]:
        t0 = time.perf_counter()
        manifest, lines = entries.manifest(keep_logs, outputs, report_key[0])
        text = manifest_text(manifest, lines, indented=True)
        try:
            if text != last_text[0]:  # an unchanged manifest is not rewritten (a resume with nothing new)
                write_manifest_text(out, text)
                last_text[0] = text
            if mirror is not None:  # a storage URL: the new files, then the manifest
                mirror.push()
        except OSError as exc:
            if is_out_dir_error(exc):
                raise _OutDirFailed(exc) from None
            raise
        last_save[:] = [time.perf_counter(), time.perf_counter() - t0]
        return manifest

    first = [True]  # the first run finished is saved at once (the manifest shows progress early)

    def save_soon() -> None:
        if first[0] or time.perf_counter() - last_save[0] >= max(SAVE_INTERVAL_S, 10 * last_save[1]):
            first[0] = False
            save()

    def notify() -> None:
        if progress is not None:
            c = entries.counts
            progress(RunProgress(total=len(entries.order), done=c["done"], failed=c["failed"], skipped=skipped))

    analyse = report or keep_logs != "all"
    base = str(out.resolve())
    # workers without the client's disk write the logs they keep to a store they can reach themselves
    store_url = mirror.store.url if mirror is not None and return_logs and mirror.store.workers_can_reach else None

    def task(run: RunSpec | RunRef, keep: str = keep_logs, analysed: bool = analyse,
             plan_index: int | None = None) -> RunTask:
        """The task of ``run``; with ``plan_index`` (a RunRef) the worker builds the run itself."""
        entry = entries.by_id[run.id]
        meta = {key: entry[key] for key in ("id", "case", "parameters", "seed", "criteria")}
        vehicle, scenario = (None, None) if plan_index is not None else (run.vehicle, run.scenario)
        return RunTask(run.id, vehicle, scenario, run.seed, base, meta if analysed else None, keep,
                       return_logs, store_url, plan_index=plan_index)

    # forked workers that hold this plan get each run's index in it, not its vehicle and scenario
    by_index = plan_in_workers(executor) is plan

    def store(outcome: RunOutcome) -> None:
        """Write what the worker sent back (a log, its analysis) into the output directory."""
        try:
            if outcome.log_bytes is not None:
                storage.write_local(out, log_relpath(outcome.id), outcome.log_bytes)
            if outcome.analysis is not None:
                write_analysis(out, outcome.id, outcome.analysis)
        except OSError as exc:
            if is_out_dir_error(exc):
                raise _OutDirFailed(exc) from None
            raise

    try:
        save()
        notify()
        # runs are built from the plan as they are submitted (a RunList holds only their refs)
        todo_runs = [k for k, ref in enumerate(plan.refs) if entries.by_id[ref.id]["status"] != "done"]
        if started is not None:
            started(len(todo_runs))
        todo = (task(plan.refs[k], plan_index=k) if by_index else task(plan.runs[k]) for k in todo_runs)
        in_flight: dict[cf.Future, str] = {}  # submitted and not yet recorded
        stop: list[OSError] = []  # the output directory failed: submit no more

        def collect(futures) -> None:
            for future in futures:  # recorded before it leaves in_flight: an interrupt cannot lose it
                run_id = in_flight.pop(future)
                outcome = _outcome(future, run_id)
                if outcome.fatal:
                    stop.append(_os_error(outcome))
                    continue
                try:
                    store(outcome)
                except _OutDirFailed as exc:
                    stop.append(exc.error)
                    continue
                entries.update(run_id, _record(run_id, outcome))
            notify()

        try:
            while True:
                while not stop and len(in_flight) < window and (run_task := next(todo, None)) is not None:
                    in_flight[executor.submit(execute_run, run_task)] = run_task.id
                if not in_flight:
                    break
                done, _ = cf.wait(in_flight, return_when=cf.FIRST_COMPLETED)
                collect(done)
                if not stop:
                    save_soon()
        except KeyboardInterrupt:
            for future in in_flight:
                future.cancel()
            try:
                cf.wait(in_flight)  # runs already started finish; a second Ctrl-C stops waiting
            except KeyboardInterrupt:
                pass
            collect([f for f in list(in_flight) if f.done() and not f.cancelled()])
            save()
            raise
        manifest = save()
        if stop:
            raise _OutDirFailed(stop[0])

        def regenerate(wanted: list[dict[str, Any]]) -> list[dict[str, Any]]:
            """The logs of runs the report draws that were not kept, made again (same bytes)."""
            position = {ref.id: k for k, ref in enumerate(plan.refs)}
            fresh = []
            for entry in wanted:
                k = position.get(entry.get("id"))
                if k is None or entry.get("status") != "done" or entry.get("log"):
                    continue
                run = plan.runs[k]
                outcome = execute_run(dataclasses.replace(task(run, "all", False), store_url=None))  # here: drawn
                if outcome.fatal:
                    raise _OutDirFailed(_os_error(outcome))
                store(outcome)
                if outcome.status == "done" and outcome.log_sha256 == entry["log_sha256"]:
                    entries.update(run.id, {"log": log_relpath(run.id), "log_kept": True})
                    fresh.append(entries.by_id[run.id])
                else:  # not the log the analysis was made from: do not keep it
                    storage.remove_local(out, log_relpath(run.id))
            if fresh:
                save()
            return fresh

        if mirror is not None and report:
            mirror.fetch_logs(manifest["runs"])  # the logs the workers wrote to the store, for the report
        # workers without the campaign's disk cannot read its logs: the report is made here
        figures = None if return_logs else executor
        with contextlib.ExitStack() as drawers:
            if report and isinstance(figures, cf.ProcessPoolExecutor):
                # the local workers hold the simulator (numba) and would each load the report's
                # plotting on top of it (issue 13: 1000 runs with --jobs 2 peaked at 967 MB of RSS
                # with the workers drawing): they are closed, and the run views are drawn by
                # N - 1 new processes (at most drawers.MAX_DRAWERS) without the simulator while this one makes the rest
                jobs = getattr(figures, "_max_workers", 2)
                figures.shutdown(wait=True)
                figures = drawers.enter_context(drawing_pool(jobs - 1)) if jobs > 1 else None
            post = post_process(manifest, out, report=report, ci=ci, executor=figures,
                                regenerate=regenerate if keep_logs == "failed" else None, progress=report_progress,
                                previous_key=report_key[0])
        if set(post.outputs) - set(outputs):
            outputs = tuple(sorted(set(outputs) | set(post.outputs)))
        report_key[0] = post.inputs_key if report else None
        manifest = save()
    except _OutDirFailed as exc:
        raise out_dir_error(exc.error, mirror.store.url if mirror is not None else out) from None
    simulated = sum(entries.by_id[rid]["status"] != "pending" for rid in entries.order) - skipped
    return CampaignOutcome(manifest=manifest, out_dir=out, simulated=simulated, skipped=skipped, post=post)
