"""What a campaign does after its runs: the hook for log analysis and the report.

:func:`post_process` is called once all runs are done (not after an interruption), with the
final manifest and the output directory. It returns the files it wrote (relative to the
output directory: the manifest records them as its own, so ``--force`` clears them) and how
many criteria failed (exit code 1 when any did). Until analysis and report exist it does
nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class PostProcessResult:
    outputs: tuple[str, ...] = ()  # files written, POSIX paths relative to the output directory
    failed_criteria: int = 0


def post_process(manifest: dict[str, Any], out_dir: Path) -> PostProcessResult:
    """Analyse the campaign's logs and write its report (not implemented yet: does nothing)."""
    return PostProcessResult()
