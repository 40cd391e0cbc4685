"""Run a campaign: expand it, simulate every run on an executor, keep the manifest current.

The manifest (``DIR/manifest.json``) lists every planned run in plan order with its status
(pending, done, failed); it is rewritten atomically after each completed run, so a killed
campaign loses no finished run. With ``resume``, a run whose log is still the complete file
the manifest recorded (same sha256, readable MCAP summary) is not run again.
"""

from __future__ import annotations

import concurrent.futures as cf
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from brakelab import __version__
from brakelab.campaign.executors import InProcessExecutor, RunOutcome, RunTask, execute_run
from brakelab.campaign.expand import CampaignPlan, RunSpec, plan_campaign
from brakelab.campaign.postprocess import PostProcessResult, post_process
from brakelab.errors import BrakelabInputError
from brakelab.io.manifest import (MANIFEST_FORMAT, MANIFEST_FORMAT_VERSION, file_sha256, log_is_complete, log_relpath,
                                  open_out_dir, remove_run_logs, remove_temporaries, write_manifest)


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
    out_dir: Path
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


def _entry(run: RunSpec) -> dict[str, Any]:
    return {
        "id": run.id,
        "case": run.case,
        "parameters": run.parameters,
        "seed": run.seed,
        "status": "pending",
        "error": None,
        "log": None,
        "log_sha256": None,
        "criteria": {name: c.model_dump(exclude_defaults=True) for name, c in run.criteria.items()},
    }


def _still_valid(entry: dict[str, Any], out_dir: Path) -> bool:
    """A done entry whose log is the file it recorded, complete."""
    if entry.get("status") != "done" or not entry.get("log") or not entry.get("log_sha256"):
        return False
    log = out_dir / entry["log"]
    return log.is_file() and file_sha256(log) == entry["log_sha256"] and log_is_complete(log)


def _manifest(plan: CampaignPlan, entries: dict[str, dict[str, Any]], outputs: tuple[str, ...]) -> dict[str, Any]:
    runs = [entries[run.id] for run in plan.runs]
    counts = {status: sum(r["status"] == status for r in runs) for status in ("done", "failed", "pending")}
    return {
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
        "counts": {"runs": len(runs), **counts},
        "runs": runs,
        "outputs": list(outputs),
    }


def _record(entry: dict[str, Any], run_id: str, outcome: RunOutcome) -> None:
    entry["status"] = outcome.status
    entry["error"] = outcome.error
    entry["log"] = log_relpath(run_id) if outcome.status == "done" else None
    entry["log_sha256"] = outcome.log_sha256


def _outcome(future: cf.Future, run_id: str) -> RunOutcome:
    """The run's outcome; a worker that died or could not take the task fails the run."""
    try:
        return future.result()
    except Exception as exc:
        return RunOutcome(run_id, "failed", error=f"{type(exc).__name__}: {exc}")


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
) -> CampaignOutcome:
    """Run every run of ``campaign`` (a file or a plan) into ``out_dir``; see the module doc.

    ``executor``: any ``concurrent.futures.Executor`` (default: this process);
    ``max_in_flight``: runs submitted ahead (default 1 in process, else 8). A run that raises
    is recorded as failed and the others go on. On KeyboardInterrupt the runs not started are
    cancelled, those running are awaited and recorded, the manifest is written and the
    interrupt re-raised.
    """
    plan = campaign if isinstance(campaign, CampaignPlan) else plan_campaign(campaign)
    out = Path(out_dir)
    executor = executor or InProcessExecutor()
    window = max_in_flight or (1 if isinstance(executor, InProcessExecutor) else 8)

    old = open_out_dir(out, resume=resume, force=force)
    entries = {run.id: _entry(run) for run in plan.runs}
    outputs: tuple[str, ...] = ()
    skipped = 0
    if old is not None:
        if old.get("campaign", {}).get("name") != plan.campaign.name:
            raise BrakelabInputError(
                f"the output directory holds campaign '{old.get('campaign', {}).get('name')}', "
                f"not '{plan.campaign.name}'; nothing was changed",
                file=str(out),
                suggestion="use another --out, or --force to replace it",
            )
        for previous in old.get("runs", []):
            if previous.get("id") in entries and _still_valid(previous, out):
                entries[previous["id"]].update(
                    {key: previous[key] for key in ("status", "error", "log", "log_sha256")}
                )
                skipped += 1
        remove_run_logs(out, [r for r in old.get("runs", []) if r.get("id") not in entries])
        remove_temporaries(out, list(entries))  # half-written logs of the killed campaign
        outputs = tuple(old.get("outputs", ()))

    def save() -> dict[str, Any]:
        manifest = _manifest(plan, entries, outputs)
        write_manifest(out, manifest)
        return manifest

    def notify() -> None:
        if progress is not None:
            values = list(entries.values())
            progress(RunProgress(
                total=len(values),
                done=sum(e["status"] == "done" for e in values),
                failed=sum(e["status"] == "failed" for e in values),
                skipped=skipped,
            ))

    save()
    notify()
    todo = iter([
        RunTask(run.id, run.vehicle, run.scenario, run.seed, str((out / log_relpath(run.id)).resolve()))
        for run in plan.runs
        if entries[run.id]["status"] != "done"
    ])
    in_flight: dict[cf.Future, str] = {}  # submitted and not yet recorded

    def collect(futures) -> None:
        for future in futures:  # recorded before it leaves in_flight: an interrupt cannot lose it
            run_id = in_flight[future]
            _record(entries[run_id], run_id, _outcome(future, run_id))
            del in_flight[future]
        save()
        notify()

    try:
        while True:
            while len(in_flight) < window and (task := next(todo, None)) is not None:
                in_flight[executor.submit(execute_run, task)] = task.id
            if not in_flight:
                break
            done, _ = cf.wait(in_flight, return_when=cf.FIRST_COMPLETED)
            collect(done)
    except KeyboardInterrupt:
        for future in in_flight:
            future.cancel()
        try:
            cf.wait(in_flight)  # runs already started finish; a second Ctrl-C stops waiting
        except KeyboardInterrupt:
            pass
        collect([f for f in list(in_flight) if f.done() and not f.cancelled()])
        raise

    manifest = save()
    post = post_process(manifest, out, report=report, ci=ci, executor=executor)
    if set(post.outputs) - set(outputs):
        outputs = tuple(sorted(set(outputs) | set(post.outputs)))
        manifest = save()
    simulated = sum(e["status"] != "pending" for e in entries.values()) - skipped
    return CampaignOutcome(manifest=manifest, out_dir=out, simulated=simulated, skipped=skipped, post=post)
