"""Assemble a campaign report: read the manifest and each run's results, judge, compare, write.

Each run's results come from ``DIR/analysis/<run id>.json`` when valid (written by the
campaign's workers, or by an earlier report), else from reading and analysing its log (then
cached); see :mod:`brakelab.report.runs`. Logs are read again only for the run views.

:func:`write_report` is the library entry point (``brakelab report`` and the end of
``brakelab run`` call it). Everything written depends only on the manifest, the logs, the
baseline and the options, so the same inputs give the same bytes.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import gc
import os
import threading
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from brakelab import __version__
from brakelab.campaign.executors import InProcessExecutor
from brakelab.errors import BrakelabInputError, did_you_mean
from brakelab.io.manifest import MANIFEST_NAME, read_manifest
from brakelab.io.manifest_check import resolved_dir
from brakelab.report import runs as run_data
from brakelab.report import questions, views
from brakelab.report.runs import RunData
from brakelab.report.baseline import REPORT_DIR, RESULTS_NAME, Comparison, Tolerances, compare, read_baseline
from brakelab.io.files import write_files
from brakelab.report.html import FigureEntry, ReportPage, RunView, report_html
from brakelab.report.junit import junit_xml
from brakelab.report.markdown import KEY_METRICS, summary_markdown
from brakelab.report.results import CampaignResults, results_csv, results_json, results_json_chunks

FORMATS = ("html", "md", "json", "csv", "junit")
FILE_NAMES = {
    "html": "report.html",
    "md": "summary.md",
    "json": RESULTS_NAME,
    "csv": "results.csv",
    "junit": "junit.xml",
}
MARKDOWN_NAME = FILE_NAMES["md"]
MAX_DEFAULT_RUN_VIEWS = 6  # failing runs drawn without --runs (each view costs about 1.5 s)
MAX_RUN_VIEWS = 20  # run views in all: asked for, failing, extreme (the page stays small at 10,000 runs)


def github_summary_path(ci: bool = False) -> str | None:
    """``$GITHUB_STEP_SUMMARY`` in CI mode (``ci``, or a true ``CI`` environment variable), when set."""
    on = ci or os.environ.get("CI", "").lower() not in ("", "0", "false", "no")
    return (os.environ.get("GITHUB_STEP_SUMMARY") or None) if on else None


def parse_formats(text: str | Iterable[str]) -> tuple[str, ...]:
    """'html,md' -> ('html', 'md'); unknown names are a usage error with a suggestion."""
    items = [t.strip() for t in (text.split(",") if isinstance(text, str) else text) if t.strip()]
    for item in items:
        if item not in FORMATS:
            raise BrakelabInputError(
                "unknown report format",
                field="--format",
                expected=", ".join(FORMATS),
                found=item,
                suggestion=did_you_mean(item, FORMATS),
            )
    if not items:
        raise BrakelabInputError("no report format given", field="--format", expected=", ".join(FORMATS))
    return tuple(dict.fromkeys(items))


@dataclass(frozen=True)
class ReportOutcome:
    """What :func:`write_report` did and found."""

    out_dir: Path  # the campaign directory
    outputs: tuple[str, ...]  # files written, POSIX paths relative to the campaign directory
    results: CampaignResults
    comparison: Comparison | None
    runs_in_error: int  # not simulated, or the log could not be read or analysed
    failed_criteria: int  # criteria that failed or were unavailable
    regressions: int
    summary_markdown: str = field(repr=False, default="")

    @property
    def exit_code(self) -> int:
        """0 when everything ran and passed and nothing regressed, else 1."""
        return 1 if (self.runs_in_error or self.failed_criteria or self.regressions) else 0


def _select_views(results: CampaignResults, runs: str | Iterable[str] | None) -> tuple[list[tuple[str, str]], int]:
    """(run id, why) to draw, at most :data:`MAX_RUN_VIEWS`: the runs asked for, then the
    failing ones (at most :data:`MAX_DEFAULT_RUN_VIEWS` of them), then the extreme ones; and
    how many failing or asked-for runs were left out."""
    ids = [r.id for r in results.runs]
    asked: list[str] = []
    if runs == "all" or (not isinstance(runs, str) and runs is not None and list(runs) == ["all"]):
        asked = ids
    elif runs:
        asked = [x.strip() for x in (runs.split(",") if isinstance(runs, str) else runs) if x.strip()]
        for rid in asked:
            if rid not in ids:
                raise BrakelabInputError(
                    "no such run in this campaign",
                    field="--runs",
                    found=rid,
                    suggestion=did_you_mean(rid, ids) or "run ids are listed in results.csv",
                )
    chosen: dict[str, list[str]] = {}
    for rid in asked:
        chosen.setdefault(rid, ["asked for (--runs)"])
    failing = [r.id for r in results.runs if not r.passed]
    for rid in failing[:MAX_DEFAULT_RUN_VIEWS]:
        chosen.setdefault(rid, []).insert(0, "failed a criterion or in error")
    for rid, why in views.extreme_runs(results):
        if rid in chosen or len(chosen) < MAX_RUN_VIEWS:
            chosen.setdefault(rid, []).append(why)
    left_out = len({*asked, *failing} - set(list(chosen)[:MAX_RUN_VIEWS]))
    order = {rid: i for i, rid in enumerate(ids)}
    picked = sorted(list(chosen.items())[:MAX_RUN_VIEWS], key=lambda kv: order[kv[0]])
    return [(rid, "; ".join(why)) for rid, why in picked], left_out


def compose_report(
    results: CampaignResults,
    loaded: list[RunData],
    comparison: Comparison | None,
    formats: tuple[str, ...] = FORMATS,
    runs: str | Iterable[str] | None = None,
    executor: cf.Executor | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    stream: bool = False,
) -> tuple[dict[str, bytes | Iterator[bytes]], str]:
    """The report's files (name -> bytes) and the Markdown summary, from the results.

    With ``stream``, ``results.json`` is an iterator of its pieces, one run at a time
    (:func:`~brakelab.report.results.results_json_chunks`), to be written as it goes: the
    text of 10,000 runs' results (about 90 MB) is never held at once.

    ``loaded`` holds the runs with what their views draw from (log, vehicle, analysis); it may
    hold only some runs (e.g. those whose log was kept): a run without one gets no overlay line
    and its run view says what it has. Only the selected run views (at most
    :data:`MAX_RUN_VIEWS`) need a log, read where the view is drawn (:class:`_RunViews`: on
    ``executor``'s processes while this one makes the rest, and here). ``progress(phase, done,
    total)``: the ``figures`` phase.
    """
    executor = executor or InProcessExecutor()
    tell = progress or (lambda phase, done, total: None)
    selected, omitted = _select_views(results, runs)
    by_id = {r.id: RunData(r) for r in results.runs}
    by_id.update({d.result.id: d for d in loaded})

    files: dict[str, bytes] = {}
    answer = questions.answer(results, loaded)
    md = summary_markdown(results, comparison, answer.markdown() if answer else None)
    repeats = views.repeat_rows(results)
    if "json" in formats:
        extra = {
            "answer": answer.to_json() if answer else None,
            "repeats": repeats,
            "baseline": comparison.to_json() if comparison else None,
        }
        files[FILE_NAMES["json"]] = results_json_chunks(results, extra) if stream else results_json(results, extra)
    if "csv" in formats:
        files[FILE_NAMES["csv"]] = results_csv(results)
    if "md" in formats:
        files[FILE_NAMES["md"]] = md.encode()
    if "junit" in formats:
        files[FILE_NAMES["junit"]] = junit_xml(results, comparison)
    if "html" in formats:
        drawable = [rid for rid, _ in selected if by_id[rid].result.log]  # a log not kept has nothing to draw
        tell("figures", 0, len(selected) + 1)
        # the run views are drawn on the executor while this process draws the campaign figures
        # (the overlay last: it is made of the drawn runs' lines, which come with their views)
        drawing = _RunViews(executor, [by_id[rid] for rid in drawable])
        try:
            answer_figs, check_figs = [], []
            with views.figure_garbage() as collect:
                for target, figs in ((answer_figs, answer.figures if answer else ()),
                                     (check_figs, views.check_figures(results, loaded, answer))):
                    for caption, anchor, fig in figs:
                        target.append((caption, anchor, views.report_png(fig)))
                        del fig
                        collect()
            tell("figures", 1, len(selected) + 1)
            drawn = dict(zip(drawable, drawing.results(lambda k: tell("figures", 1 + k, len(selected) + 1))))
            traces = [drawn[rid].overlay if rid in drawn else views.overlay_trace(by_id[rid]) for rid, _ in selected]
            overlay_figs = []
            with views.figure_garbage() as collect:
                for caption, anchor, fig in questions.overlay_traces_figure(traces):
                    overlay_figs.append((caption, anchor, views.report_png(fig)))
                    del fig
                    collect()
        except BaseException:
            drawing.cancel()
            raise
        number = 0
        campaign_figs = []
        for caption, anchor, png in answer_figs + overlay_figs + check_figs:
            number += 1
            campaign_figs.append(FigureEntry(number, caption, png, anchor))
        run_views = []
        for rid, why in selected:
            figures = drawn[rid].figures if rid in drawn else []
            if rid not in drawn and by_id[rid].result.status == "done":
                why += "; its log was not kept (--keep-logs), so there is nothing to draw"
            view = RunView(by_id[rid].result, why)
            for caption, anchor, png in figures:
                number += 1
                view.figures.append(FigureEntry(number, caption, png, anchor))
            run_views.append(view)
        tell("figures", len(selected) + 1, len(selected) + 1)
        page = ReportPage(results, comparison, campaign_figs, repeats, run_views, omitted, answer=answer)
        files[FILE_NAMES["html"]] = report_html(page, KEY_METRICS)

    return files, md


class _RunViews:
    """The run views of ``runs`` (:func:`~brakelab.report.views.drawn_run_view`), drawn on
    ``executor`` while this process makes the rest of the report, then here too.

    In process (:class:`InProcessExecutor`) they are drawn when :meth:`results` asks. On a
    process pool, a thread per worker hands the views to it one at a time, from the first one
    up, as soon as this object is made; :meth:`results` then draws the views left here, from
    the last one down, until the two meet: the work is shared whatever the speed of each
    process (a pool holds several calls queued, which could not be taken back). A forking pool
    (the campaign's local workers, ``brakelab report --jobs N``) gets every view once this
    process has drawn the rest, and draws them alone (see ``__init__``). On another executor
    (Dask) every view is submitted at once. The same bytes whoever draws a view."""

    def __init__(self, executor: cf.Executor, runs: list[RunData]) -> None:
        self.runs = runs
        self.out: list[views.DrawnRunView | None] = [None] * len(runs)
        self.lock = threading.Lock()
        self.front, self.back = 0, len(runs)  # the views not taken: [front, back)
        self.errors: list[BaseException] = []
        self.here = isinstance(executor, InProcessExecutor)
        self.futures: list[cf.Future] = []
        self.feeders: list[threading.Thread] = []
        self.deferred: cf.Executor | None = None
        if isinstance(executor, cf.ProcessPoolExecutor) and _forks(executor):
            # a forked worker inherits this process' open font files, one file offset shared by
            # both: drawing here while it draws, the two read each other's glyph data ("invalid
            # outline", "raster overflow"). Its views are submitted when this process is done
            # drawing (results()), and it draws them alone
            self.deferred = executor
        elif isinstance(executor, cf.ProcessPoolExecutor):
            for _ in range(min(getattr(executor, "_max_workers", 1), len(runs))):
                feeder = threading.Thread(target=self._feed, args=(executor,), name="brakelab-run-views", daemon=True)
                feeder.start()
                self.feeders.append(feeder)
        elif not self.here:
            self.futures = [executor.submit(views.drawn_run_view, d) for d in runs]

    def _take(self, first: bool) -> int | None:
        with self.lock:
            if self.front >= self.back:
                return None
            if first:
                self.front += 1
                return self.front - 1
            self.back -= 1
            return self.back

    def _feed(self, pool: cf.ProcessPoolExecutor) -> None:
        try:
            while (k := self._take(first=True)) is not None:
                self.out[k] = pool.submit(views.drawn_run_view, self.runs[k]).result()
        except BaseException as exc:  # raised by results(), in the report's thread
            self.errors.append(exc)
            self.cancel()

    def results(self, done: Callable[[int], None]) -> list[views.DrawnRunView]:
        """Every run's view, in order (``done(n)``: n views drawn)."""
        if self.deferred is not None and self.runs:
            self.futures = [self.deferred.submit(views.drawn_run_view, d) for d in self.runs]
            self.deferred = None
        if self.futures:
            for k, future in enumerate(self.futures):
                self.out[k] = future.result()
                done(k + 1)
            return self.out  # type: ignore[return-value]
        while (k := self._take(first=self.here)) is not None:
            self.out[k] = views.drawn_run_view(self.runs[k])
            done(sum(v is not None for v in self.out))
        for feeder in self.feeders:
            while feeder.is_alive():
                feeder.join(0.25)
                done(sum(v is not None for v in self.out))
        if self.errors:
            raise self.errors[0]
        return self.out  # type: ignore[return-value]

    def cancel(self) -> None:
        """No more views are started (an error or Ctrl-C): those being drawn are left to finish."""
        with self.lock:
            self.back = self.front
        for future in self.futures:
            future.cancel()


def _forks(pool: cf.ProcessPoolExecutor) -> bool:
    """Whether the pool's processes are forked from this one (the campaign's local workers on
    Linux; :mod:`brakelab.report.drawers`' are spawned)."""
    context = getattr(pool, "_mp_context", None)
    return context is not None and context.get_start_method() == "fork"


class _AutomaticGcOff:
    """Automatic garbage collection off in this context (restored after), and back on in its
    :meth:`resumed` contexts (for work that makes garbage: analysing or simulating runs here).
    Loading 10,000 runs' cached results makes some 3 million objects, none in a cycle: each
    automatic full collection traversed every one made so far (7 of them while loading), and
    the answer's and the tables' allocations triggered more over the whole results. Here they
    are traversed once, by the full collection at the end. The figures collect their own
    garbage meanwhile (:func:`brakelab.plotting.figure_garbage`)."""

    def __enter__(self) -> "_AutomaticGcOff":
        self.enabled = gc.isenabled()
        gc.disable()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.enabled:  # one full collection: what was made here is left in the oldest generation, where
            gc.collect()  # automatic collections seldom traverse it (left in the youngest, the next ones would)
            gc.enable()

    @contextlib.contextmanager
    def resumed(self) -> Iterator[None]:
        """(Resuming costs a traversal of all made here: the first collection finds it young.)"""
        if self.enabled:
            gc.enable()
        try:
            yield
        finally:
            gc.disable()


def _cached_runs(out: Path, entries: list[dict],
                 progress: Callable[[int], None] | None = None) -> tuple[list[run_data.RunData | None], list[int]]:
    """Every manifest entry from its cached results (None without valid ones), and the indices
    of those without."""
    loaded: list[run_data.RunData | None] = []
    missing: list[int] = []
    base = resolved_dir(out)  # once, not once a run
    for k, entry in enumerate(entries):
        data = run_data.cached_run(out, entry, base=base)
        loaded.append(data)
        if data is None:
            missing.append(k)
        elif progress is not None and k % 50 == 0:
            progress(k + 1 - len(missing))
    return loaded, missing


def _analyse_missing(out: Path, entries: list[dict], loaded: list[run_data.RunData | None], missing: list[int],
                     executor: cf.Executor, progress: Callable[[int], None] | None = None) -> list[run_data.RunData]:
    """``loaded`` with the runs of ``missing`` read and analysed on ``executor`` (and cached)."""
    futures = [executor.submit(run_data.load_run, out, entries[k]) for k in missing]
    for n, (k, future) in enumerate(zip(missing, futures)):
        loaded[k] = future.result()
        if progress is not None:
            progress(len(entries) - len(missing) + n + 1)
    if progress is not None:
        progress(len(entries))
    return loaded  # type: ignore[return-value]


def _load_runs(out: Path, entries: list[dict], executor: cf.Executor, progress: Callable[[int], None] | None,
               automatic_gc: _AutomaticGcOff) -> list[run_data.RunData]:
    loaded, missing = _cached_runs(out, entries, progress)
    with automatic_gc.resumed() if missing else contextlib.nullcontext():
        return _analyse_missing(out, entries, loaded, missing, executor, progress)


def load_runs(out: Path, entries: list[dict], executor: cf.Executor,
              progress: Callable[[int], None] | None = None) -> list[run_data.RunData]:
    """Every manifest entry as RunData, in order: from the cached results in this process (with
    automatic garbage collection off, see :class:`_AutomaticGcOff`); the runs without valid
    ones are read and analysed on ``executor`` (and cached)."""
    with _AutomaticGcOff() as automatic_gc:
        return _load_runs(out, entries, executor, progress, automatic_gc)


def write_report(
    out_dir: str | Path,
    baseline: str | Path | CampaignResults | None = None,
    tolerances: Tolerances | None = None,
    formats: str | Iterable[str] = FORMATS,
    runs: str | Iterable[str] | None = None,
    summary_path: str | Path | None = None,
    executor: cf.Executor | None = None,
    regenerate: Callable[[list[dict]], list[dict]] | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> ReportOutcome:
    """Analyse the campaign in ``out_dir`` and write ``out_dir/report/`` (see the module doc).

    ``baseline``: an earlier campaign directory, report directory or ``results.json`` (or its
    results); ``runs``: run ids to draw as well (``"all"`` for every run); ``summary_path``:
    a file the Markdown summary is appended to (``$GITHUB_STEP_SUMMARY``); ``executor``:
    where the logs are analysed and the run views drawn (default: this process; the campaign
    runner passes its own). The results do not depend on it. ``regenerate(entries)``: makes
    the logs of runs to draw whose log was not kept and returns their updated manifest
    entries (the campaign runner re-simulates them); ``progress(phase, done, total)``: called
    as the phases go (``results``: runs loaded; ``figures``: figures drawn; ``files``).
    """
    executor = executor or InProcessExecutor()
    out = Path(out_dir)
    fmts = parse_formats(formats)
    manifest = read_manifest(out)
    if manifest is None:
        raise BrakelabInputError(
            f"not a campaign output directory: no {MANIFEST_NAME}",
            file=str(out),
            suggestion="run 'brakelab run CAMPAIGN --out DIR' first",
        )
    base = read_baseline(baseline) if isinstance(baseline, (str, Path)) else baseline
    tell = progress or (lambda phase, done, total: None)
    entries = manifest.get("runs", [])
    with _AutomaticGcOff() as automatic_gc:
        loaded = _load_runs(out, entries, executor, lambda done: tell("results", done, len(entries)), automatic_gc)
        results = CampaignResults(
            campaign=manifest.get("campaign", {}), brakelab_version=__version__, runs=[d.result for d in loaded]
        )
        comparison = compare(results, base, tolerances) if base is not None else None
        if regenerate is not None and "html" in fmts:  # the logs of the runs to draw, when not kept
            selected = dict(_select_views(results, runs)[0])
            wanted = [e for e in entries if e.get("id") in selected and e.get("status") == "done" and not e.get("log")]
            with automatic_gc.resumed() if wanted else contextlib.nullcontext():
                fresh = {e["id"]: e for e in (regenerate(wanted) if wanted else [])}
            for k, d in enumerate(loaded):
                if d.result.id in fresh:
                    d.result.log = fresh[d.result.id].get("log")
                    loaded[k] = run_data.RunData.lazy(d.result, out, fresh[d.result.id])
        files, md = compose_report(results, loaded, comparison, fmts, runs, executor, progress, stream=True)
        tell("files", 0, len(files))
        written = write_files(out / REPORT_DIR, files, overwrite=True)
        tell("files", len(files), len(files))
    if summary_path:
        with open(summary_path, "a", encoding="utf-8") as stream:
            stream.write(md + "\n")
    failed = sum(len(r.failed_criteria) for r in results.runs)
    return ReportOutcome(
        out_dir=out,
        outputs=tuple(p.relative_to(out).as_posix() for p in written),
        results=results,
        comparison=comparison,
        runs_in_error=sum(r.in_error for r in results.runs),
        failed_criteria=failed,
        regressions=len(comparison.regressions) if comparison else 0,
        summary_markdown=md,
    )
