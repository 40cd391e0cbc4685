"""What a campaign does after its runs: the hook for log analysis and the report.

:func:`post_process` is called once all runs are done (not after an interruption), with the
final manifest and the output directory. It returns the files it wrote (relative to the
output directory: the manifest records them as its own, so ``--force`` clears them) and how
many criteria failed (exit code 1 when any did): it writes the report from the runs' analysis results
(:func:`brakelab.report.build.write_report`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class PostProcessResult:
    outputs: tuple[str, ...] = ()  # files written, POSIX paths relative to the output directory
    failed_criteria: int = 0
    inputs_key: str | None = None  # what the report was made from (report_inputs_key)
    reused: bool = False  # the report of the same inputs was there already: nothing was written


def report_inputs_key(manifest: dict[str, Any], out_dir: Path) -> str:
    """sha256 of everything the campaign's report is made from: the brakelab build (version and
    sources, :func:`brakelab.io.build.build_id`), each run's id, status, error, log sha256 and
    criteria, and the bytes of its analysis results."""
    import hashlib
    import json

    from brakelab.io.build import build_id
    from brakelab.io.manifest import analysis_relpath

    digest = hashlib.sha256(build_id().encode())
    for run in manifest.get("runs", []):
        fields = {k: run.get(k) for k in ("id", "status", "error", "log_sha256", "criteria")}
        digest.update(json.dumps(fields, sort_keys=True).encode())
        try:
            digest.update(hashlib.sha256((out_dir / analysis_relpath(str(run.get("id")))).read_bytes()).digest())
        except OSError:
            digest.update(b"-")
    return digest.hexdigest()


def post_process(manifest: dict[str, Any], out_dir: Path, *, report: bool = True, ci: bool = False,
                 executor: Any = None, regenerate: Callable[[list[dict]], list[dict]] | None = None,
                 progress: Callable[[str, int, int], None] | None = None,
                 previous_key: str | None = None) -> PostProcessResult:
    """Write ``out_dir/report/`` from the runs' analysis results (skipped when ``report`` is false).

    ``executor``: a ``concurrent.futures`` executor to analyse logs without results and draw
    the run views in parallel (None: in process); ``ci``: also write the Markdown summary to
    ``$GITHUB_STEP_SUMMARY`` when set; ``regenerate``: makes the logs of runs the report draws
    that were not kept (see :func:`brakelab.report.build.write_report`); ``progress``: the
    report's phases; ``previous_key``: the :func:`report_inputs_key` of the report in
    ``out_dir`` (from the manifest): when it is this one and the report's files are there, the
    report is not made again (a ``--resume`` with nothing new does no work); its verdicts are
    counted from the runs' results.
    """
    if not report:
        return PostProcessResult()
    import concurrent.futures as cf

    from brakelab.report.build import MARKDOWN_NAME, github_summary_path, load_runs, write_report
    from brakelab.report.baseline import REPORT_DIR

    key = report_inputs_key(manifest, out_dir)
    outputs = tuple(manifest.get("outputs") or ())
    summary_path = github_summary_path(ci)
    if key == previous_key and outputs and all((out_dir / rel).is_file() for rel in outputs):
        runs = [d.result for d in load_runs(out_dir, manifest.get("runs", []), cf_in_process())]
        failed = sum(len(r.failed_criteria) for r in runs) + sum(r.in_error for r in runs)
        summary = out_dir / REPORT_DIR / MARKDOWN_NAME
        if summary_path and summary.is_file():
            with open(summary_path, "a", encoding="utf-8") as stream:
                stream.write(summary.read_text(encoding="utf-8") + "\n")
        return PostProcessResult(outputs=outputs, failed_criteria=failed, inputs_key=key, reused=True)
    from brakelab.report.drawers import start_workers

    start_workers(executor)  # a pool's processes start (import) while the results are read
    outcome = write_report(out_dir, executor=executor if isinstance(executor, cf.Executor) else None,
                           summary_path=summary_path, regenerate=regenerate, progress=progress)
    return PostProcessResult(outputs=tuple(outcome.outputs),
                             failed_criteria=outcome.failed_criteria + outcome.runs_in_error, inputs_key=key)


def cf_in_process():
    from brakelab.campaign.executors import InProcessExecutor

    return InProcessExecutor()
