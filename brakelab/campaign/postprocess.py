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


def post_process(manifest: dict[str, Any], out_dir: Path, *, report: bool = True, ci: bool = False,
                 executor: Any = None, regenerate: Callable[[list[dict]], list[dict]] | None = None,
                 progress: Callable[[str, int, int], None] | None = None) -> PostProcessResult:
    """Write ``out_dir/report/`` from the runs' analysis results (skipped when ``report`` is false).

    ``executor``: a ``concurrent.futures`` executor to analyse logs without results and draw
    the run views in parallel (None: in process); ``ci``: also write the Markdown summary to
    ``$GITHUB_STEP_SUMMARY`` when set; ``regenerate``: makes the logs of runs the report draws
    that were not kept (see :func:`brakelab.report.build.write_report`); ``progress``: the
    report's phases.
    """
    if not report:
        return PostProcessResult()
    import concurrent.futures as cf

    from brakelab.report.build import github_summary_path, write_report

    outcome = write_report(out_dir, executor=executor if isinstance(executor, cf.Executor) else None,
                           summary_path=github_summary_path(ci), regenerate=regenerate, progress=progress)
    return PostProcessResult(outputs=tuple(outcome.outputs),
                             failed_criteria=outcome.failed_criteria + outcome.runs_in_error)
