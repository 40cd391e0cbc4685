"""Where runs execute: in this process, in a local process pool, or on a Dask cluster.

Anything with the ``concurrent.futures.Executor`` interface will do (``submit`` returning a
``concurrent.futures.Future``); a Dask client is used through ``Client.get_executor``. The
work of one run, :func:`execute_run`, simulates and writes the log in the worker.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Literal

from brakelab.api import write_run_log
from brakelab.errors import BrakelabInputError
from brakelab.io.manifest import file_sha256
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario
from brakelab.vehicle.model import Vehicle


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run; ``log_path`` is absolute."""

    id: str
    vehicle: Vehicle
    scenario: Scenario
    seed: int
    log_path: str


@dataclass(frozen=True)
class RunOutcome:
    id: str
    status: Literal["done", "failed"]
    error: str | None = None
    log_sha256: str | None = None


def execute_run(task: RunTask) -> RunOutcome:
    """Simulate one run and write its log (temporary name, then renamed). Errors are returned."""
    try:
        result = simulate(task.vehicle, task.scenario, seed=task.seed)
        path = write_run_log(result, task.log_path, seed=task.seed)
        return RunOutcome(task.id, "done", log_sha256=file_sha256(path))
    except Exception as exc:  # a failed run is recorded, the campaign goes on
        return RunOutcome(task.id, "failed", error=f"{type(exc).__name__}: {exc}")


class InProcessExecutor(cf.Executor):
    """Runs each submitted call at once in this process (``--jobs 1``).

    Exceptions go into the future; KeyboardInterrupt propagates so Ctrl-C stops at once.
    """

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        future: cf.Future = cf.Future()
        future.set_running_or_notify_cancel()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:
            future.set_exception(exc)
        return future


def _worker_init() -> None:
    """Pool workers leave Ctrl-C to the parent, which stops submitting and keeps what is done."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _ready() -> int:
    return os.getpid()


@dataclass(frozen=True)
class Backend:
    """An executor and how many runs to keep submitted at once."""

    executor: cf.Executor
    max_in_flight: int
    description: str


@contextlib.contextmanager
def make_backend(jobs: int | None = None, scheduler: str | None = None) -> Iterator[Backend]:
    """The executor of ``--jobs N`` (1: in this process) or ``--scheduler ADDRESS`` (Dask).

    Pool workers are started once, before anything else runs, and reused for every run.
    """
    if scheduler is not None:
        from distributed import Client

        try:
            client = Client(scheduler, set_as_default=False, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise BrakelabInputError(
                f"cannot reach the Dask scheduler ({exc})", field="--scheduler", found=scheduler,
                expected="the address of a running scheduler, e.g. tcp://host:8786",
            ) from None
        with client:
            threads = max(1, sum(client.nthreads().values()))
            executor = client.get_executor(pure=False)
            try:
                yield Backend(executor, 2 * threads, f"dask scheduler {scheduler} ({threads} worker threads)")
            finally:
                executor.shutdown(wait=False)
        return
    jobs = (os.cpu_count() or 1) if jobs is None else jobs
    if jobs < 1:
        raise BrakelabInputError("the number of jobs must be at least 1", field="--jobs", found=jobs)
    if jobs == 1:
        yield Backend(InProcessExecutor(), 1, "1 job, in process")
        return
    # on Linux the workers are forked: they inherit the imported (and compiled) simulator
    context = multiprocessing.get_context("fork") if sys.platform == "linux" else None
    with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=context, initializer=_worker_init) as pool:
        pool.submit(_ready).result()  # start every worker now, before the caller starts threads
        try:
            yield Backend(pool, 2 * jobs, f"{jobs} local processes")
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
