"""The results of a campaign as the report holds them: runs, their metrics and verdicts.

Plain data (JSON-ready values) so the same object gives ``results.json``, ``results.csv``,
the Markdown summary, the JUnit file and the HTML tables, and a baseline is simply an earlier
``results.json``. Floats are rounded to :data:`DIGITS` significant digits so that the files
do not change with the last bit of a float; NaN and infinities become null.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import orjson

from brakelab.criteria import STATUSES, metric_unit
from brakelab.io import files

RESULTS_FORMAT = "brakelab-report-results"
RESULTS_FORMAT_VERSION = 1
DIGITS = 10


def plain(obj: Any) -> Any:
    """JSON-ready copy of report data (floats at DIGITS significant digits)."""
    return files.plain(obj, DIGITS)


@dataclass(frozen=True)
class CriterionResult:
    """One criterion judged on one run (``brakelab.criteria.Verdict``, flattened)."""

    metric: str
    limit: str  # '<= 10', '>= 5', 'in [5, 8]', '== True'
    source: str  # the rule it comes from, e.g. 'FSAE DT.3.2.5'
    value: Any
    status: str  # pass | fail | marginal | unavailable (brakelab.criteria.STATUSES)
    message: str
    event: int | None = None  # braking event index when the run has several
    std: float | None = None  # standard uncertainty of the value, in the metric's unit
    reason: str = ""  # why the verdict is unavailable or marginal
    marginal_counts_as: str = "fail"  # the criterion's ``marginal: pass|fail``

    @property
    def passed(self) -> bool:
        return self.status == "pass" or (self.status == "marginal" and self.marginal_counts_as == "pass")

    @property
    def name(self) -> str:
        """'stopping_distance_m', or 'event 3: stopping_distance_m' in a run of several stops."""
        return self.metric if self.event is None else f"event {self.event}: {self.metric}"

    @property
    def unit(self) -> str:
        return metric_unit(self.metric)

    @property
    def limit_text(self) -> str:
        """The limit with the metric's unit: '<= 10 m'."""
        u = self.unit
        if not u or self.limit.startswith("==") or self.limit.endswith(u):
            return self.limit
        return f"{self.limit} {u}"

    @property
    def value_text(self) -> str:
        """The judged value with its uncertainty and unit: '4.75 +- 0.03 m'; 'unavailable' without one."""
        if self.value is None:
            return "unavailable"
        pm = f" +- {fmt_value(self.std, 2)}" if self.std else ""
        u = f" {self.unit}" if self.unit and not isinstance(self.value, bool) else ""
        return f"{fmt_value(self.value)}{pm}{u}"

    @property
    def status_text(self) -> str:
        """'pass', 'FAIL', 'marginal (counts as pass)', 'unavailable', with the reason if any."""
        word = {"pass": "pass", "fail": "FAIL", "marginal": "MARGINAL", "unavailable": "UNAVAILABLE"}[self.status]
        if self.status == "marginal":
            word += f" (counts as {'pass' if self.passed else 'fail'})"
        return f"{word}: {self.reason}" if self.reason else word

    def to_json(self) -> dict[str, Any]:
        return plain(self._fields())

    def _fields(self) -> dict[str, Any]:
        """:meth:`to_json` before :func:`plain` (a run's JSON converts its verdicts with the rest)."""
        return (
            {
                "metric": self.metric,
                "unit": self.unit,
                "passed": self.passed,
                "event": self.event,
                "limit": self.limit,
                "source": self.source,
                "value": self.value,
                "status": self.status,
                "message": self.message,
                "std": self.std,
                "reason": self.reason,
                "marginal_counts_as": self.marginal_counts_as,
            }
        )


@dataclass
class RunResult:
    """One run of the campaign: what the manifest says, and what the analysis found."""

    id: str
    case: str
    parameters: dict[str, Any]
    seed: int | None
    status: str  # manifest status: done | failed | pending
    error: str | None
    log: str | None
    log_sha256: str | None
    scenario: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)  # run-level metrics (the ones criteria judge)
    events: list[dict[str, Any]] = field(default_factory=list)  # per braking event
    verdicts: list[CriterionResult] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def failed_criteria(self) -> list[CriterionResult]:
        return [v for v in self.verdicts if not v.passed]

    @property
    def in_error(self) -> bool:
        """Not simulated, or its log could not be read or analysed."""
        return self.status != "done" or self.error is not None

    @property
    def passed(self) -> bool:
        """Simulated, analysed, and every criterion passed."""
        return not self.in_error and not self.failed_criteria

    @property
    def status_word(self) -> str:
        """'pass', 'FAIL', 'ERROR' (not run, log damaged or not analysable) or 'no criteria'."""
        if self.in_error:
            return "ERROR"
        if not self.verdicts:
            return "no criteria"
        return "pass" if self.passed else "FAIL"

    @property
    def key(self) -> str:
        """What identifies the run across reruns of a changed campaign: case and parameters."""
        return json.dumps({"case": self.case, "parameters": plain(self.parameters)}, sort_keys=True)

    def label(self) -> str:
        """'case (param=value, ...)' for tables."""
        if not self.parameters:
            return self.case
        inner = ", ".join(f"{k}={param_text(v)}" for k, v in self.parameters.items())
        return f"{self.case} ({inner})"

    def to_json(self) -> dict[str, Any]:
        """The run as plain JSON values (each field through :func:`plain`). The run-level
        metrics, when they are the first event's dict itself (:meth:`from_json` shares them),
        are converted once: the two keys then hold the same dict (the same values)."""
        events = plain(self.events)
        shared = bool(self.events) and self.metrics is self.events[0] and type(events) is list
        return {
            "id": plain(self.id),
            "case": plain(self.case),
            "parameters": plain(self.parameters),
            "seed": plain(self.seed),
            "status": plain(self.status),
            "error": plain(self.error),
            "log": plain(self.log),
            "log_sha256": plain(self.log_sha256),
            "scenario": plain(self.scenario),
            "passed": self.passed,
            "metrics": events[0] if shared else plain(self.metrics),
            "events": events,
            "verdicts": plain([v._fields() for v in self.verdicts]),
            "warnings": plain(self.warnings),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "RunResult":
        """The run from its JSON, held compactly: metric names interned (shared by every run)
        and the run-level metrics shared with the first event's when they are the same, so
        that a report of 10,000 runs holds each name once and each value once."""
        raw = data.get("events") or []
        events = [_compact(e) for e in raw]
        metrics = data.get("metrics") or {}
        # the same values as the first event's (the analysis copies them): that dict, shared
        metrics = events[0] if events and metrics == raw[0] else _compact(metrics)
        return cls(
            id=data["id"],
            case=data["case"],
            parameters=data.get("parameters") or {},
            seed=data.get("seed"),
            status=data["status"],
            error=data.get("error"),
            log=data.get("log"),
            log_sha256=data.get("log_sha256"),
            scenario=data.get("scenario") or {},
            metrics=metrics,
            events=events,
            verdicts=[
                CriterionResult(**{k: v for k, v in c.items() if k in CriterionResult.__dataclass_fields__})
                for c in data.get("verdicts") or []
            ],
            warnings=data.get("warnings") or [],
        )


def _compact(values: dict[str, Any]) -> dict[str, Any]:
    """A metric dict with interned names (JSON decoding makes new strings for every record)."""
    try:  # JSON's keys: all text
        return dict(zip(map(sys.intern, values), values.values()))
    except TypeError:
        return {sys.intern(k) if isinstance(k, str) else k: v for k, v in values.items()}


@dataclass
class CampaignResults:
    """Every run of a campaign, in plan order."""

    campaign: dict[str, Any]  # name, file, sha256, vehicle, seed (from the manifest)
    brakelab_version: str
    runs: list[RunResult]

    @property
    def name(self) -> str:
        return str(self.campaign.get("name", ""))

    @property
    def verdict_counts(self) -> dict[str, int]:
        counts = dict.fromkeys(STATUSES, 0)
        for run in self.runs:
            for v in run.verdicts:
                counts[v.status] += 1
        return counts

    @property
    def failed_runs(self) -> list[RunResult]:
        """Runs that did not simulate or analyse, or failed a criterion."""
        return [r for r in self.runs if not r.passed]

    @property
    def has_criteria(self) -> bool:
        return any(r.verdicts for r in self.runs)

    @property
    def overall(self) -> str:
        """'PASS', 'FAIL', 'ERROR' (a run in error) or 'NO CRITERIA' (nothing judged, nothing in error).
        Regressions against a baseline are the caller's to add."""
        if any(r.in_error for r in self.runs):
            return "ERROR"
        if not self.has_criteria:
            return "NO CRITERIA"
        return "FAIL" if self.failed_runs else "PASS"

    def to_json(self) -> dict[str, Any]:
        return {**self.head_json(), "runs": [r.to_json() for r in self.runs]}

    def head_json(self) -> dict[str, Any]:
        """:meth:`to_json` without the runs (what :func:`results_json_chunks` writes before them)."""
        return {
            "format": RESULTS_FORMAT,
            "format_version": RESULTS_FORMAT_VERSION,
            "brakelab_version": self.brakelab_version,
            "campaign": plain(self.campaign),
            "summary": {
                "runs": len(self.runs),
                "runs_in_error": sum(r.in_error for r in self.runs),
                "runs_passed": sum(r.passed for r in self.runs),
                "overall": self.overall,
                "criteria": self.verdict_counts,
            },
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "CampaignResults":
        return cls(
            campaign=data["campaign"],
            brakelab_version=data.get("brakelab_version", ""),
            runs=[RunResult.from_json(r) for r in data["runs"]],
        )


def worst(verdicts: list[CriterionResult]) -> CriterionResult:
    """The verdict furthest on the wrong side of its limit (unavailable first, then fail,
    then marginal; among numbers the largest excess)."""
    rank = {"unavailable": 0, "fail": 1, "marginal": 2, "pass": 3}

    def excess(v: CriterionResult) -> float:
        if not isinstance(v.value, (int, float)) or isinstance(v.value, bool):
            return 0.0
        try:
            op, num = v.limit.split()[0], float(v.limit.split()[1])
        except (IndexError, ValueError):
            return 0.0
        return float(v.value) - num if op == "<=" else num - float(v.value) if op == ">=" else 0.0

    return min(verdicts, key=lambda v: (rank[v.status], -excess(v)))


def criterion_groups(run: RunResult) -> list[list[CriterionResult]]:
    """The run's verdicts grouped per criterion (all events of a metric together), in order."""
    groups: dict[tuple[str, str], list[CriterionResult]] = {}
    for v in run.verdicts:
        groups.setdefault((v.metric, v.limit), []).append(v)
    return list(groups.values())


def event_metric_names(runs: list[RunResult]) -> list[str]:
    """Names of the scalar event metrics of the runs (lists such as the lock-up order left
    out), in first-seen order."""
    scalar = (bool, int, float, str, type(None))
    names: dict[str, None] = {}
    other: set[str] = set()  # a value that is not a scalar in some event (one pass over the events)
    for run in runs:
        for event in run.events:
            for k, v in event.items():
                if k not in names:
                    names[k] = None
                if not isinstance(v, scalar):
                    other.add(k)
    return [n for n in names if n not in other]


def results_csv(results: CampaignResults) -> bytes:
    """One row per run and braking event: run columns, parameters, the verdict of each
    criterion (``status:<metric>`` pass/fail/marginal/unavailable, ``reason:<metric>``), then
    the event metrics (``<metric>_std`` beside a metric when the analysis gives one)."""
    params = list(dict.fromkeys(k for r in results.runs for k in r.parameters))
    metrics = event_metric_names(results.runs)
    judged = list(dict.fromkeys(v.metric for r in results.runs for v in r.verdicts))
    head = ["run_id", "case", *[f"param:{p}" for p in params], "seed", "status", "verdict", "passed", "failed_criteria",
            "error", "event"]
    head += [c for m in judged for c in (f"status:{m}", f"reason:{m}")]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(head + metrics)
    for run in results.runs:
        base = [
            run.id,
            run.case,
            *[_csv(run.parameters.get(p)) for p in params],
            _csv(run.seed),
            run.status,
            run.status_word,
            _csv(run.passed),
            ";".join(v.name for v in run.failed_criteria),
            run.error or "",
        ]
        for i, event in enumerate(run.events or [{}]):
            verdicts = {v.metric: v for v in run.verdicts if v.event in (None, i)}
            cells = [c for m in judged for c in ((verdicts[m].status, verdicts[m].reason) if m in verdicts else ("", ""))]
            writer.writerow(base + [i if run.events else ""] + cells + _csv_cells(map(event.get, metrics)))
    return buf.getvalue().encode()


_CSV_G = f"%.{DIGITS}g"  # "%.10g" % x is f"{x:.10g}" (files.plain)


def _csv_cells(values: Iterator[Any]) -> list[str]:
    """:func:`_csv` of each value (a row of 10,000 runs' metrics: mostly floats, converted here)."""
    isfinite = math.isfinite
    out = []
    for value in values:
        out.append(str(float(_CSV_G % value)) if type(value) is float and isfinite(value) else _csv(value))
    return out


def _csv(value: Any) -> str:
    kind = type(value)
    if kind is str:
        return value
    if kind is float and math.isfinite(value):
        return str(float(_CSV_G % value))  # what plain() gives, written
    value = plain(value)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, dict)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


def fmt_value(value: Any, digits: int = 4) -> str:
    """A value for a table: numbers to ``digits`` significant digits (large ones whole), None
    as an en dash, booleans as True/False (as criteria write them)."""
    value = plain(value)
    if value is None:
        return "\u2013"
    if isinstance(value, float):
        return f"{value:.0f}" if 10**digits <= abs(value) < 1e12 else f"{value:.{digits}g}"
    return str(value)


def param_text(value: Any) -> str:
    """A parameter value for a label: numbers short, a demand profile as 'to 8 in 0.3 s'."""
    value = plain(value)
    if isinstance(value, list) and value and all(isinstance(p, dict) and {"t_s", "value"} <= set(p) for p in value):
        last = value[-1]
        return f"to {fmt_value(last['value'])} in {fmt_value(last['t_s'])} s"
    if isinstance(value, (list, dict)):
        return json.dumps(value, separators=(",", ":"))
    return fmt_value(value)


def results_json(results: CampaignResults, extra: dict[str, Any] | None = None) -> bytes:
    """``results.json`` bytes (keys in a fixed order; one run per line)."""
    return b"".join(results_json_chunks(results, extra))


def results_json_chunks(results: CampaignResults, extra: dict[str, Any] | None = None) -> Iterator[bytes]:
    """``results.json`` piece by piece, one run at a time, so that writing the results of
    10,000 runs never holds their text at once. The head, the answer, the repeat statistics and
    the baseline comparison are indented by two spaces; each run is one line of compact JSON
    (``grep <run id> results.json`` finds it whole; indenting the runs made the file 45 % larger).
    orjson writes the shortest float that reads back, as Python's json does, with exponents as
    ``1e-7``."""
    head = results.head_json()
    tail = plain(extra) if extra else {}

    def dumps(value: Any, depth: int) -> bytes:
        text = orjson.dumps(value, option=orjson.OPT_INDENT_2)
        return text.replace(b"\n", b"\n" + b"  " * depth) if depth else text

    keys = list(head) + ["runs"] + list(tail)
    yield b"{"
    for i, key in enumerate(keys):
        yield (b"," if i else b"") + b"\n  " + orjson.dumps(key) + b": "
        if key != "runs":
            yield dumps(head[key] if key in head else tail[key], 1)
        elif not results.runs:
            yield b"[]"
        else:
            for k, run in enumerate(results.runs):
                yield (b",\n    " if k else b"[\n    ") + orjson.dumps(run.to_json())
            yield b"\n  ]"
    yield b"\n}\n"
