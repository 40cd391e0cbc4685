"""Processes that draw a report's run views while the report's own process makes the rest.

At the end of ``brakelab run --jobs N`` the campaign's workers are closed (they hold the
simulator, numba, and would load the plotting on top of it: 1000 runs with ``--jobs 2`` then
peaked at 967 MB of RSS) and :func:`drawing_pool` starts N - 1 new ones (at most ``MAX_DRAWERS``) that import only what
a run view needs: the log reader, the analysis and the plotting (no simulator, numba, pandas
or CLI). The report hands them its run views (:func:`brakelab.report.views.drawn_run_view`)
and draws those not started once it is done with the rest (see
:func:`brakelab.report.build.compose_report`). This module imports nothing heavy: a drawer
imports it to run :func:`_drawer_init`.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing.context
import os
import signal
import sys
import types
from collections.abc import Iterator

# what a process that draws run views imports (brakelab.report.views.drawn_run_view): the log
# reader, the analysis, the plotting; not the simulator
DRAWER_MODULES = ("brakelab.report.views", "brakelab.report.runs", "brakelab.analysis.pipeline",
                  "brakelab.io.log_reader")


# a report draws at most 20 run views, about 0.75 s each: a drawer more than this would draw one
# or two, for its imports (about 1.2 s) and about 140 MB of memory each (--jobs 16: 2 GB)
MAX_DRAWERS = 4


def _drawer_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's (it cancels and closes the pool)
    import atexit
    import importlib

    atexit.register(_quick_exit)
    for name in DRAWER_MODULES:
        importlib.import_module(name)


def _quick_exit() -> None:
    """A drawer's exit, once its pool has closed it (every result sent): without the interpreter's
    teardown of its modules and figures (half a second, which the pool's shutdown waited for)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def _nothing() -> None:
    return None


class _DrawerProcess(multiprocessing.context.SpawnProcess):
    """A spawned process that does not run this process' main module: it needs only brakelab's
    modules (a script without a ``__name__ == "__main__"`` guard would otherwise run again in
    it, campaign and all; the CLI's script would load the CLI). ``__main__`` is hidden from
    multiprocessing for the moment the child's start-up data is made."""

    def start(self) -> None:
        main = sys.modules.get("__main__")
        sys.modules["__main__"] = types.ModuleType("__main__")
        try:
            super().start()
        finally:
            if main is not None:
                sys.modules["__main__"] = main


class _DrawerContext(multiprocessing.context.SpawnContext):
    Process = _DrawerProcess


@contextlib.contextmanager
def drawing_pool(processes: int = 1) -> Iterator[cf.ProcessPoolExecutor]:
    """``processes`` new processes to draw run views on (see the module doc), at most
    ``MAX_DRAWERS``.

    They start on the first call (:func:`start_workers`: when the report is to be made, so that
    their imports go on while it reads the runs' results); they are spawned, not forked: a
    fork would share, and count in its RSS, this process' simulator and campaign state, which
    a drawer never uses. On leaving (an error or Ctrl-C too) the calls not started are
    cancelled and the pool waits for those running (a run view: about a second)."""
    pool = cf.ProcessPoolExecutor(max_workers=max(1, min(processes, MAX_DRAWERS)), mp_context=_DrawerContext(),
                                  initializer=_drawer_init)
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def start_workers(executor: cf.Executor | None) -> None:
    """Start a process pool's workers now (one call each, which does nothing), not at its first task."""
    if isinstance(executor, cf.ProcessPoolExecutor):
        for _ in range(getattr(executor, "_max_workers", 1)):
            executor.submit(_nothing)
