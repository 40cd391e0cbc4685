"""Compare a campaign's results with a baseline (an earlier ``results.json``).

Runs are matched by case and parameters (the run id changes with any vehicle or code
version change, which is exactly what a baseline comparison looks for), every run-level and
per-event metric is compared with an absolute and relative tolerance::

    |new - old| <= abs + rel |old|

Booleans and strings must be equal. A change beyond the tolerance is a regression, except
for metrics with a known better direction (``better: lower`` or ``higher``), where a change
that way is an improvement. A criterion that passed in the baseline and fails now is a
regression too. A baseline of another campaign (other name) is a usage error.

Tolerance file (YAML)::

    defaults: {abs: 0.0, rel: 0.01}
    metrics:
      stopping_distance_m: {abs: 0.05, rel: 0.005, better: lower}
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from brakelab.criteria import KNOWN_METRICS, metric_unit
from brakelab.errors import BrakelabInputError, did_you_mean
from brakelab.io.validation import raise_for_validation
from brakelab.report.results import RESULTS_FORMAT, CampaignResults, RunResult, plain

RESULTS_NAME = "results.json"
REPORT_DIR = "report"


class Tolerance(BaseModel):
    """How far a metric may move before it counts as changed."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    abs: float = Field(0.0, ge=0, description="absolute tolerance, in the metric's unit")
    rel: float = Field(0.0, ge=0, description="relative tolerance, fraction of the baseline value [-]")
    better: Literal["lower", "higher", "none"] = "none"

    def allows(self, old: float, new: float) -> bool:
        return abs(new - old) <= self.abs + self.rel * abs(old) + 1e-12 * max(abs(old), 1.0)


# Defaults per metric: measurement-sized bands, and the direction that is better where one is.
# Every key is a metric of brakelab.criteria.KNOWN_METRICS (a test checks it). Booleans and
# strings (locked_*, stopped, mu_observable, first_axle_locked) are compared exactly; counts
# within one cycle; durations within a few wheel-speed samples (5 ms at 200 Hz) and 5 %.
_LOCKUP_DURATION = Tolerance(abs=0.02, rel=0.05, better="lower")
DEFAULT_TOLERANCES: dict[str, Tolerance] = {
    "initial_speed_kmh": Tolerance(abs=0.2),
    "final_speed_kmh": Tolerance(abs=0.5),
    "stopping_distance_m": Tolerance(abs=0.02, rel=0.005, better="lower"),
    "time_to_stop_s": Tolerance(abs=0.01, rel=0.005, better="lower"),
    "reaction_time_s": Tolerance(abs=0.005, better="lower"),
    "mean_decel_mps2": Tolerance(abs=0.05, rel=0.005, better="higher"),
    "peak_decel_mps2": Tolerance(abs=0.1, rel=0.01),
    "mfdd_mps2": Tolerance(abs=0.05, rel=0.005, better="higher"),
    "mu_peak_est": Tolerance(abs=0.02),
    "mu_peak_std": Tolerance(abs=0.02),
    "mu_used_max": Tolerance(abs=0.02),
    "braking_efficiency": Tolerance(abs=0.005, better="higher"),
    "brake_balance_front": Tolerance(abs=0.005),
    "ideal_brake_balance_front": Tolerance(abs=0.005),
    "adhesion_utilisation_front": Tolerance(abs=0.01),
    "adhesion_utilisation_rear": Tolerance(abs=0.01),
    **{f"lockup_duration_s_{w}": _LOCKUP_DURATION for w in ("fl", "fr", "rl", "rr")},
    "abs_cycles": Tolerance(abs=1.0),
    "abs_cycles_front": Tolerance(abs=1.0),
    "abs_cycles_rear": Tolerance(abs=1.0),
    "energy_kinetic_j": Tolerance(rel=0.005),
    "energy_absorbed_j": Tolerance(rel=0.01),
    "mean_brake_power_w": Tolerance(rel=0.01),
    "energy_friction_j": Tolerance(rel=0.01),
    "energy_regen_j": Tolerance(abs=50.0, rel=0.01, better="higher"),
    "regen_share": Tolerance(abs=0.005, better="higher"),
    "stopping_distance_eq22_m": Tolerance(abs=0.02, rel=0.005),
    "stopping_distance_eq23_m": Tolerance(abs=0.02, rel=0.005),
}
STD_REL = 0.25  # an uncertainty (<metric>_std) may move by its metric's band plus 25 % of itself
FALLBACK_TOLERANCE = Tolerance(abs=1e-9, rel=0.01)


class ToleranceFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    defaults: Tolerance | None = None
    metrics: dict[str, Tolerance] = Field(default_factory=dict)


@dataclass(frozen=True)
class Tolerances:
    """Per-metric tolerances: file entries over the built-in defaults."""

    per_metric: dict[str, Tolerance] = field(default_factory=lambda: dict(DEFAULT_TOLERANCES))
    fallback: Tolerance = FALLBACK_TOLERANCE

    def of(self, metric: str) -> Tolerance:
        """The metric's tolerance; ``<metric>_std`` gets its metric's band widened by
        :data:`STD_REL` (no better direction); anything else the fallback."""
        if metric in self.per_metric:
            return self.per_metric[metric]
        if metric.endswith("_std") and metric[:-4] in self.per_metric:
            t = self.per_metric[metric[:-4]]
            return Tolerance(abs=t.abs, rel=t.rel + STD_REL)
        return self.fallback


def read_tolerances(path: str | Path) -> Tolerances:
    """Read a tolerance file (see the module doc); unknown keys and metric names are rejected.
    ``defaults`` applies to metrics with no entry of their own (built-in or in the file)."""
    path = Path(path)
    if not path.is_file():
        raise BrakelabInputError("no such tolerance file", file=str(path), field="--tolerance", expected="a YAML file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise BrakelabInputError(f"not valid YAML: {exc}", file=str(path)) from None
    try:
        parsed = ToleranceFile.model_validate(data)
    except ValidationError as err:
        raise_for_validation(err, ToleranceFile, file=str(path))
        raise  # unreachable
    for name in parsed.metrics:
        if name not in KNOWN_METRICS:
            raise BrakelabInputError(
                "unknown metric",
                file=str(path),
                field=f"metrics.{name}",
                suggestion=did_you_mean(name, KNOWN_METRICS) or "see brakelab.criteria.KNOWN_METRICS",
            )
    return Tolerances(
        per_metric={**DEFAULT_TOLERANCES, **parsed.metrics},
        fallback=parsed.defaults if parsed.defaults is not None else FALLBACK_TOLERANCE,
    )


def read_baseline(path: str | Path) -> CampaignResults:
    """A baseline: a campaign output directory (its ``report/results.json``), a report
    directory, or a ``results.json`` file."""
    path = Path(path)
    candidates = [path] if path.is_file() else [path / REPORT_DIR / RESULTS_NAME, path / RESULTS_NAME]
    target = next((p for p in candidates if p.is_file()), None)
    if target is None:
        raise BrakelabInputError(
            "no baseline results found",
            file=str(path),
            field="--baseline",
            expected=f"a results.json file or a directory holding {REPORT_DIR}/{RESULTS_NAME}",
            suggestion="run 'brakelab report DIR' on the baseline campaign first",
        )
    try:
        data = json.loads(target.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise BrakelabInputError(f"not readable JSON ({exc})", file=str(target), field="--baseline") from None
    if not isinstance(data, dict) or data.get("format") != RESULTS_FORMAT:
        raise BrakelabInputError(
            "not a brakelab results file",
            file=str(target),
            field="format",
            expected=RESULTS_FORMAT,
            found=data.get("format") if isinstance(data, dict) else None,
        )
    try:
        return CampaignResults.from_json(data)
    except (KeyError, TypeError) as exc:
        raise BrakelabInputError(f"malformed results file ({exc})", file=str(target)) from None


@dataclass(frozen=True)
class Difference:
    """One metric of one run, compared."""

    run_id: str
    baseline_run_id: str
    run_label: str
    metric: str  # 'stopping_distance_m', or 'event 2: stopping_distance_m'
    old: Any
    new: Any
    kind: str  # regression | improvement | within
    tolerance: str

    @property
    def delta(self) -> float | None:
        if isinstance(self.old, bool) or isinstance(self.new, bool):
            return None
        if isinstance(self.old, (int, float)) and isinstance(self.new, (int, float)):
            return float(self.new) - float(self.old)
        return None

    def to_json(self) -> dict[str, Any]:
        return plain(
            {
                "run_id": self.run_id,
                "baseline_run_id": self.baseline_run_id,
                "run": self.run_label,
                "metric": self.metric,
                "baseline": self.old,
                "value": self.new,
                "delta": self.delta,
                "kind": self.kind,
                "tolerance": self.tolerance,
            }
        )


@dataclass(frozen=True)
class Comparison:
    """Every compared metric that moved (within tolerance or not), and unmatched runs."""

    baseline_campaign: dict[str, Any]
    differences: tuple[Difference, ...]
    compared_runs: int
    compared_values: int
    missing_in_baseline: tuple[str, ...]  # run labels with no baseline run
    missing_now: tuple[str, ...]  # baseline run labels absent now

    @property
    def regressions(self) -> list[Difference]:
        return [d for d in self.differences if d.kind == "regression"]

    @property
    def improvements(self) -> list[Difference]:
        return [d for d in self.differences if d.kind == "improvement"]

    def to_json(self) -> dict[str, Any]:
        return {
            "campaign": plain(self.baseline_campaign),
            "compared_runs": self.compared_runs,
            "compared_values": self.compared_values,
            "regressions": len(self.regressions),
            "improvements": len(self.improvements),
            "missing_in_baseline": list(self.missing_in_baseline),
            "missing_now": list(self.missing_now),
            "differences": [d.to_json() for d in self.differences],
        }


def _describe(tol: Tolerance, unit: str = "") -> str:
    parts = []
    if tol.abs:
        parts.append(f"{tol.abs:g}{' ' + unit if unit else ''}")
    if tol.rel:
        parts.append(f"{100 * tol.rel:g} %")
    text = " + ".join(parts) if parts else "exact"
    return text if tol.better == "none" else f"{text}, {tol.better} is better"


def _compare_value(metric: str, old: Any, new: Any, tol: Tolerance) -> str | None:
    """'regression', 'improvement', 'within' (moved inside the band) or None (unchanged)."""
    if old == new and type(old) is type(new):
        return None
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (old, new))
    if not numeric:
        return "regression"
    if tol.allows(float(old), float(new)):
        return "within"
    if tol.better == "lower" and new < old or tol.better == "higher" and new > old:
        return "improvement"
    return "regression"


def _compare_metrics(
    prefix: str,
    old: dict[str, Any],
    new: dict[str, Any],
    tols: Tolerances,
    run: RunResult,
    base: RunResult,
    out: list[Difference],
) -> int:
    count = 0
    for name in dict.fromkeys([*old, *new]):
        a, b = plain(old.get(name)), plain(new.get(name))
        if isinstance(a, (dict, list)) or isinstance(b, (dict, list)):
            continue
        count += 1
        tol = tols.of(name)
        kind = _compare_value(name, a, b, tol)
        if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
            tol = Tolerance()  # booleans and strings: exact
        if kind is not None:
            out.append(Difference(run.id, base.id, run.label(), f"{prefix}{name}", a, b, kind, _describe(tol, metric_unit(name))))
    return count


def compare(results: CampaignResults, baseline: CampaignResults, tolerances: Tolerances | None = None) -> Comparison:
    """Compare ``results`` with ``baseline`` run by run (see the module doc)."""
    if baseline.name != results.name:
        raise BrakelabInputError(
            f"the baseline is from campaign '{baseline.name}', not '{results.name}'",
            field="--baseline",
            expected=f"results of campaign '{results.name}'",
            found=baseline.name,
            suggestion="compare against a baseline of the same campaign",
        )
    tols = tolerances or Tolerances()
    by_key = {r.key: r for r in baseline.runs}
    matched = [(r, by_key[r.key]) for r in results.runs if r.key in by_key]
    if results.runs and baseline.runs and not matched:
        raise BrakelabInputError(
            "the baseline shares no run (case and parameters) with these results",
            field="--baseline",
            suggestion="was the baseline made from another version of the campaign's cases?",
        )
    diffs: list[Difference] = []
    values = 0
    for run, base in matched:
        if run.status != base.status:
            diffs.append(
                Difference(
                    run.id,
                    base.id,
                    run.label(),
                    "status",
                    base.status,
                    run.status,
                    "regression" if run.status != "done" else "improvement",
                    "exact",
                )
            )
        # the run-level metrics are those of the first event: compare the events only, each metric once
        if base.events or run.events:
            many = max(len(base.events), len(run.events)) > 1
            if len(base.events) != len(run.events):
                diffs.append(
                    Difference(
                        run.id, base.id, run.label(), "events", len(base.events), len(run.events), "regression", "exact"
                    )
                )
            for i, (eo, en) in enumerate(zip(base.events, run.events)):
                values += _compare_metrics(f"event {i}: " if many else "", eo, en, tols, run, base, diffs)
        else:
            values += _compare_metrics("", base.metrics, run.metrics, tols, run, base, diffs)
        was = {(v.event, v.metric): v.passed for v in base.verdicts}
        for v in run.verdicts:
            if was.get((v.event, v.metric)) and not v.passed:
                diffs.append(
                    Difference(
                        run.id,
                        base.id,
                        run.label(),
                        f"criterion {v.name} {v.limit}",
                        "pass",
                        v.status,
                        "regression",
                        "exact",
                    )
                )
    now_keys = {r.key for r in results.runs}
    return Comparison(
        baseline_campaign=baseline.campaign,
        differences=tuple(diffs),
        compared_runs=len(matched),
        compared_values=values,
        missing_in_baseline=tuple(r.label() for r in results.runs if r.key not in by_key),
        missing_now=tuple(r.label() for r in baseline.runs if r.key not in now_keys),
    )
