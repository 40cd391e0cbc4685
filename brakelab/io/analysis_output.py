"""Write the results of ``brakelab analyse``: metrics as JSON and CSV, per-event time series as
CSV, into an output directory.

Every metric with a standard uncertainty has it as ``<metric>_std`` right after it (JSON keys and
CSV columns alike). One log gives ``<name>.analysis.json`` (the document of :func:`analysis_document`),
``<name>.metrics.csv`` (one row per event), ``<name>.event<k>.csv`` (estimates next to the
measurements on the wheel-speed grid, one row per grid point) and, for an event with an IMU
channel, ``<name>.event<k>.speed.csv`` (the speed filter's series on its own grid, the IMU
samples). Numbers are written with 10
significant digits (JSON) or ``%.9g`` (CSV), NaN as null / empty: the same inputs give the
same bytes. Files are written atomically and never over an existing file unless asked.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from brakelab.analysis.metrics import METRIC_NAMES
from brakelab.analysis.pipeline import AnalysisResult, EventResult
from brakelab.io.files import plain, write_files

CSV_FLOAT_FORMAT = "%.9g"
EVENT_COLUMNS = ("event", "t_start_s", "t_end_s", "trigger")


def _output_order(names: tuple[str, ...]) -> tuple[str, ...]:
    """The metric names with each ``<metric>_std`` right after its metric (``mu_peak_est_std``
    after ``mu_peak_est``); the vocabulary's own order otherwise."""
    stds = {n for n in names if n.endswith("_std") and n[:-4] in names}
    out: list[str] = []
    for n in names:
        if n in stds:
            continue
        out.append(n)
        if f"{n}_std" in stds:
            out.append(f"{n}_std")
    return tuple(out)


OUTPUT_METRICS = _output_order(METRIC_NAMES)


def event_record(index: int, ev: EventResult) -> dict[str, Any]:
    """One event of the JSON document: its metrics, then where and why."""
    rec: dict[str, Any] = {"event": index, "t_start_s": ev.event.t_start_s, "t_end_s": ev.t_end_s,
                           "trigger": ev.event.trigger}
    rec.update({name: ev.metrics.get(name) for name in OUTPUT_METRICS})
    rec["unavailable"] = dict(ev.unavailable)
    rec["notes"] = list(ev.notes)
    if ev.verdicts:
        rec["criteria"] = [{"metric": v.metric, "limit": v.criterion.describe(), "source": v.criterion.source,
                            "value": v.value, "std": v.std, "status": v.status, "message": v.message,
                            "reason": v.reason} for v in ev.verdicts]
    return plain(rec)


def analysis_document(result: AnalysisResult) -> dict[str, Any]:
    """The JSON object of one log: ``{"brakelab_version", "log": {"path", "sha256"},
    "events": [{metric: value, ...}], ...}`` with the vehicle used, rejected events, warnings
    and, when criteria were given, whether they all passed."""
    doc: dict[str, Any] = {
        "brakelab_version": result.brakelab_version,
        "log": {"path": result.path, "sha256": result.sha256},
        "vehicle": {"name": result.vehicle.name, "source": result.vehicle_source},
        "events": [event_record(k, e) for k, e in enumerate(result.events)],
        "rejected_events": [{"t_start_s": e.t_start_s, "trigger": e.trigger, "reason": e.reason} for e in result.rejected],
        "warnings": list(result.warnings),
    }
    if result.verdicts:
        doc["criteria_passed"] = result.passed
    return plain(doc)


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, (list, tuple)):
        return ",".join(str(v) for v in value)
    if isinstance(value, float):
        return CSV_FLOAT_FORMAT % value if math.isfinite(value) else ""
    return str(value)


def metrics_csv(results: Iterable[AnalysisResult]) -> str:
    """One CSV row per event of each log: log path, sha256, event, times, trigger, metrics."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(("log", "sha256", *EVENT_COLUMNS, *OUTPUT_METRICS))
    for result in results:
        for k, ev in enumerate(result.events):
            rec = event_record(k, ev)
            writer.writerow([result.path, result.sha256] + [_cell(rec[c]) for c in EVENT_COLUMNS + OUTPUT_METRICS])
    return buf.getvalue()


def series_csv(ev: EventResult, which: str = "series") -> str:
    """The event's time series (``series``, on the wheel-speed samples, or ``speed_series``, the
    speed filter's on the IMU samples) as CSV (booleans as 0/1, NaN empty)."""
    df = getattr(ev, which).copy()
    for col in df.columns:
        if df[col].dtype == bool:
            df[col] = df[col].astype(int)
    return df.to_csv(index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")


def output_stem(path: str) -> str:
    """File name stem for a log: ``runs/r1.mcap`` -> ``r1``, ``bags/bag1/`` -> ``bag1``."""
    p = Path(path.rstrip("/\\"))
    return p.stem if p.suffix == ".mcap" else p.name


def analysis_files(result: AnalysisResult, stem: str) -> dict[str, bytes]:
    """File name -> content of one log's outputs."""
    files = {
        f"{stem}.analysis.json": (json.dumps(analysis_document(result), indent=2, allow_nan=False) + "\n").encode(),
        f"{stem}.metrics.csv": metrics_csv([result]).encode(),
    }
    for k, ev in enumerate(result.events):
        files[f"{stem}.event{k}.csv"] = series_csv(ev).encode()
        if ev.speed_series is not None:
            files[f"{stem}.event{k}.speed.csv"] = series_csv(ev, "speed_series").encode()
    return files


def unique_stems(results: list[AnalysisResult]) -> list[str]:
    """Output stems of several logs; logs whose names clash get the first 8 hex of their hash."""
    stems = [output_stem(r.path) for r in results]
    return [f"{s}-{r.sha256[:8]}" if stems.count(s) > 1 else s for s, r in zip(stems, results)]


def write_analysis(results: list[AnalysisResult], out_dir: str | Path, *, overwrite: bool = False) -> list[Path]:
    """Write every log's outputs into ``out_dir``. Nothing is written when any target exists
    already (unless ``overwrite``)."""
    files: dict[str, bytes] = {}
    for result, stem in zip(results, unique_stems(results)):
        files.update(analysis_files(result, stem))
    return write_files(out_dir, files, overwrite=overwrite)
