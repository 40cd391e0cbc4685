"""Where runs execute: in this process, in a local process pool, or on a Dask cluster.

Anything with the ``concurrent.futures.Executor`` interface will do (``submit`` returning a
``concurrent.futures.Future``); a Dask client is used through ``Client.get_executor``. The
work of one run, :func:`execute_run`, simulates, encodes the log and analyses it in the worker,
from the bytes in memory, and returns compact results with the outcome; only a kept log is
written. Workers without the campaign's disk (a cluster) write nothing and send the bytes of
a kept log back with the outcome (``RunTask.return_log``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import hashlib
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel

from brakelab.errors import BrakelabInputError
from brakelab.io.manifest import is_out_dir_error, log_relpath
from brakelab.io.mcap_log import log_bytes, write_log_bytes
from brakelab.io.storage import write_url
from brakelab.simulation.engine import simulate
from brakelab.simulation.recording import log_contents
from brakelab.simulation.scenario import Scenario
from brakelab.vehicle.model import Vehicle


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run.

    ``out_dir``: the campaign directory, absolute (the log goes to ``runs/<id>.mcap`` in it);
    ``entry``: the run's manifest entry (id, case, parameters, seed, criteria), to analyse the
    log right after writing it (None: no analysis); ``keep_log``: ``all``, ``failed`` (only a
    run that fails or is unavailable on a criterion, or could not be analysed) or ``none``;
    ``return_log``: write nothing and return the bytes of a kept log (a worker that does not
    share the campaign's disk); ``store_url``: with ``return_log``, write a kept log to this
    storage URL instead of returning its bytes; ``plan_index``: the run's index in the plan a
    forked worker inherited (:func:`make_backend` with ``plan``), which builds the vehicle and
    scenario itself (``vehicle`` and ``scenario`` are then None: a task of a few hundred bytes,
    not 9 kB of pickled models).
    """

    id: str
    vehicle: Vehicle | None
    scenario: Scenario | None
    seed: int
    out_dir: str
    entry: dict[str, Any] | None = None
    keep_log: str = "all"
    return_log: bool = False
    store_url: str | None = None  # with return_log: write a kept log to this storage URL, not back
    plan_index: int | None = None

    @property
    def log_path(self) -> str:
        return str(Path(self.out_dir) / log_relpath(self.id))

    def __reduce__(self):
        """Pickled with the parts of its vehicle and scenario (their sections, the scenario's
        profiles) as their own pickles, made once per part in the client and loaded once per
        distinct pickle in a worker (:class:`_Part`): a campaign's runs share all parts but the
        ones their overrides and drawn values touch (issue 13). The task loaded is the one a
        plain pickle gives (``tests/test_campaign_task_pickle.py``)."""
        values = [getattr(self, f.name) for f in fields(self)]
        values[1], values[2] = _ModelParcel.of(self.vehicle), _ModelParcel.of(self.scenario)
        return (_run_task, tuple(values))


def _run_task(*values: Any) -> RunTask:
    return RunTask(*values)


# A task's pickle (issue 13): pickling a Vehicle pickles its nine sections (some 50 models), and a
# Scenario its profiles, about 0.1 ms in the client and 0.3 ms in the worker a task, for parts
# most runs share. The client keeps each part object's pickle (and the object, so that its id
# names it while kept), the worker each pickle's part (frozen models and tuples of them: sharing
# one between tasks changes nothing), both bounded.
_CACHED_PARTS = 64
_PART_PICKLES: dict[int, tuple[Any, bytes]] = {}  # client: id(part) -> (part, its pickle)
_PARTS: dict[bytes, Any] = {}  # worker: a part's pickle -> the part loaded from it


_PARTS_LOCK = threading.Lock()  # (a pool pickles its tasks in a feeder thread)


def _part_pickle(part: Any) -> bytes:
    with _PARTS_LOCK:
        hit = _PART_PICKLES.get(id(part))
        if hit is not None and hit[0] is part:
            return hit[1]
    data = pickle.dumps(part, protocol=pickle.HIGHEST_PROTOCOL)
    with _PARTS_LOCK:
        if len(_PART_PICKLES) >= _CACHED_PARTS:
            del _PART_PICKLES[next(iter(_PART_PICKLES))]
        _PART_PICKLES[id(part)] = (part, data)
    return data


def _part(data: bytes) -> Any:
    with _PARTS_LOCK:
        part = _PARTS.get(data)
    if part is None:
        part = pickle.loads(data)
        with _PARTS_LOCK:
            if len(_PARTS) >= _CACHED_PARTS:
                del _PARTS[next(iter(_PARTS))]
            _PARTS[data] = part
    return part


class _Part:
    """A part of a model in a task's pickle: the bytes of its own pickle, loaded by :func:`_part`."""

    __slots__ = ("data",)

    def __init__(self, data: bytes) -> None:
        self.data = data

    def __reduce__(self):
        return (_part, (self.data,))


def _is_part(value: Any) -> bool:
    """A model, or a non-empty tuple of models (a scenario's profiles)."""
    if isinstance(value, BaseModel):
        return True
    return type(value) is tuple and bool(value) and all(isinstance(v, BaseModel) for v in value)


class _ModelParcel:
    """A Vehicle or Scenario in a task's pickle: pickled as pickle pickles a model (its class,
    then its ``__setstate__`` with its ``__getstate__``), the parts in its state as :class:`_Part`."""

    __slots__ = ("model",)

    def __init__(self, model: BaseModel) -> None:
        self.model = model

    @staticmethod
    def of(model: Any) -> Any:
        return _ModelParcel(model) if type(model) in (Vehicle, Scenario) else model

    def __reduce__(self):
        state = self.model.__getstate__()
        values = {name: _Part(_part_pickle(value)) if _is_part(value) else value
                  for name, value in state["__dict__"].items()}
        return (_model, (type(self.model), {**state, "__dict__": values}))


def _model(cls: type, state: dict[str, Any]) -> Any:
    """What unpickling does with a model's class and state (``copyreg.__newobj__``, then
    ``__setstate__``)."""
    model = cls.__new__(cls)
    model.__setstate__(state)
    return model


@dataclass(frozen=True)
class RunOutcome:
    """What a run gave. ``analysis``: the bytes of its ``analysis/<id>.json`` (None when not
    analysed); ``log_kept``: the log stays (in ``runs/``, or in ``log_bytes`` for the client
    to write); ``fatal``: the error is the output directory's (disk full, read-only), not the
    run's: the campaign stops."""

    id: str
    status: Literal["done", "failed"]
    error: str | None = None
    log_sha256: str | None = None
    analysis: bytes | None = None
    passed: bool | None = None
    log_kept: bool = True
    log_bytes: bytes | None = None
    fatal: bool = False
    os_errno: int | None = None


def _keep(policy: str, passed: bool | None) -> bool:
    if policy == "all":
        return True
    if policy == "none":
        return False
    return passed is not True  # failed, unavailable, in error, or not analysed


def _truth_finite(samples) -> bool:
    """Every ground-truth sample finite: the reader would drop (and warn about) none of them."""
    return all(np.isfinite(values).all() for topic, data in samples.items() if topic.startswith("/truth/")
               for values in data.values())


def execute_run(task: RunTask) -> RunOutcome:
    """Simulate one run, encode its log, analyse it from the bytes in memory, then write the
    log (temporary name, then renamed) when it is kept, or send its bytes back
    (``return_log``). Errors are returned, never raised.

    The bytes are decoded once, by the reader every log goes through
    (:func:`brakelab.io.log_reader.read_log_bytes`, the same LogData as reading the file), without
    the ground-truth topics, which the analysis never reads (unless a truth sample is not
    finite: its reader warning is then part of the results, as for a log read from disk).
    """
    out_dir = Path(task.out_dir)
    rel = log_relpath(task.id)
    try:
        vehicle, scenario = task.vehicle, task.scenario
        if task.plan_index is not None:  # built here from the plan this worker inherited
            vehicle, scenario = _inherited_run(task)
        result = simulate(vehicle, scenario, seed=task.seed)
        samples, metadata = log_contents(result, task.seed)
        data = log_bytes(samples, metadata)
        del result
        sha = hashlib.sha256(data).hexdigest()
        analysis = passed = None
        if task.entry is not None:
            from brakelab.io.log_reader import read_log_bytes
            from brakelab.io.manifest_check import run_log_path
            from brakelab.report.runs import analyse_run, cache_record  # the report's own analysis of a run

            entry = {**task.entry, "status": "done", "error": None, "log": rel, "log_sha256": sha}
            log = read_log_bytes(data, run_log_path(out_dir, rel), truth=not _truth_finite(samples), sha256=sha)
            run = analyse_run(out_dir, entry, log).result
            analysis, passed = cache_record(entry, run), run.passed
        kept = _keep(task.keep_log, passed)
        send = kept and task.return_log
        if send and task.store_url:
            try:
                write_url(task.store_url, rel, data)
            except BrakelabInputError as exc:  # the store's error, not the run's: the campaign stops
                return RunOutcome(task.id, "failed", error=str(exc), fatal=True)
            send = False
        if kept and not task.return_log:
            write_log_bytes(out_dir / rel, data)
        return RunOutcome(task.id, "done", log_sha256=sha, analysis=analysis, passed=passed, log_kept=kept,
                          log_bytes=data if send else None)
    except Exception as exc:  # a failed run is recorded, the campaign goes on
        return RunOutcome(task.id, "failed", error=f"{type(exc).__name__}: {exc}", fatal=is_out_dir_error(exc),
                          os_errno=getattr(exc, "errno", None))


# The plan of the campaign a local pool was forked for (make_backend's ``plan``): the parent
# holds it by pool, a forked worker the copy it inherited. The runner then sends a run's index,
# not its vehicle and scenario: building them again in the worker (about 60 us) costs what
# unpickling them did, and the client neither builds nor pickles them (issue 13).
_FORKED_PLAN: list[Any] = [None]  # in the parent while forking, then in each worker: the plan
_POOL_PLANS: dict[int, tuple[cf.Executor, Any]] = {}  # id(pool) -> (pool, the plan its workers hold)


def plan_in_workers(executor: cf.Executor) -> Any:
    """The plan ``executor``'s workers inherited when forked (None: none, send whole runs)."""
    held = _POOL_PLANS.get(id(executor))
    return held[1] if held is not None and held[0] is executor else None


def _inherited_run(task: RunTask) -> tuple[Vehicle, Scenario]:
    plan = _FORKED_PLAN[0]
    if plan is None:
        raise RuntimeError("a run sent by its index to a worker that holds no plan")
    run = plan.runs[task.plan_index]
    if run.id != task.id or run.seed != task.seed:
        raise RuntimeError(f"run {task.plan_index} of the inherited plan is {run.id}, not {task.id}")
    return run.vehicle, run.scenario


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


WORKER_MODULES = ("brakelab.io.log_reader", "brakelab.analysis.pipeline", "brakelab.report.runs")


def import_worker_modules() -> None:
    """Import what :func:`execute_run` analyses with (the log reader, the analysis, the report's
    run results; no plotting, no report pages, no Dask)."""
    import importlib

    for name in WORKER_MODULES:
        importlib.import_module(name)
    from brakelab.io.build import build_id

    build_id()  # the cache key of the results, read once here: forked workers inherit it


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
    return_logs: bool = False  # the workers do not share the client's disk: logs come back with the outcome


@contextlib.contextmanager
def make_backend(jobs: int | None = None, scheduler: str | None = None, plan: Any = None) -> Iterator[Backend]:
    """The executor of ``--jobs N`` (1: in this process) or ``--scheduler ADDRESS`` (Dask).

    Pool workers are started once, before anything else runs, and reused for every run.
    ``plan``: the campaign plan the pool will run; forked workers inherit it, and the runner
    then sends them each run's index in it (:func:`plan_in_workers`).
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
                yield Backend(executor, 2 * threads, f"dask scheduler {scheduler} ({threads} worker threads)",
                              return_logs=True)
            finally:
                executor.shutdown(wait=True)  # every future settled before the client closes
        return
    jobs = (os.cpu_count() or 1) if jobs is None else jobs
    if jobs < 1:
        raise BrakelabInputError("the number of jobs must be at least 1", field="--jobs", found=jobs)
    if jobs == 1:
        yield Backend(InProcessExecutor(), 1, "1 job, in process")
        return
    # on Linux the workers are forked: they inherit the imported (and compiled) simulator, and
    # the modules a worker analyses with, imported once here and shared, not once per worker
    context = multiprocessing.get_context("fork") if sys.platform == "linux" else None
    if context is not None:
        import_worker_modules()
    inherit = context is not None and plan is not None
    with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=context, initializer=_worker_init) as pool:
        _FORKED_PLAN[0] = plan if inherit else None
        try:
            pool.submit(_ready).result()  # start (fork) every worker now, before the caller starts threads
        finally:
            _FORKED_PLAN[0] = None
        if inherit:
            _POOL_PLANS[id(pool)] = (pool, plan)
        try:
            yield Backend(pool, 2 * jobs, f"{jobs} local processes")
        finally:
            _POOL_PLANS.pop(id(pool), None)
            pool.shutdown(wait=True, cancel_futures=True)
