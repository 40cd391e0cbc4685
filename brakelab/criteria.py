"""The metric vocabulary, criteria on it, and the one rule that turns a value into a verdict.

This module sits below both the analysis (which produces the metrics) and campaigns and
reports (which declare and judge criteria). A criterion is ``{max: x}``, ``{min: x}`` (both
together: a band, limits included) or ``{equals: v}`` (a bare value is shorthand for
``equals``), with an optional ``source`` naming the rule (``"FSAE DT.3.2.5"``) and
``marginal: pass|fail`` (how a marginal verdict counts; default ``fail``).

The verdict rule (docs/metrics.md, "Verdicts"):

- ``unavailable``: the metric is missing, None or NaN, its data are incomplete or damaged
  (the analysis names the reason), or its uncertainty is not finite. Never a pass.
- ``marginal``: a numeric limit lies within two standard uncertainties of the value
  (``|value - limit| <= 2 * <metric>_std``), whichever side of it the value is.
- ``pass`` / ``fail``: otherwise, by the limit.

In CI, ``fail`` and ``unavailable`` always fail; ``marginal`` fails unless the criterion says
``marginal: pass``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, StrictBool, StrictFloat, field_validator, model_validator

# Metric names of the analysis, per braking event (defined in docs/metrics.md); the analysis
# (``brakelab.analysis.metrics.METRIC_NAMES``) produces exactly these. Criteria may only name them.
_WHEELS = ("fl", "fr", "rl", "rr")
KNOWN_METRICS: tuple[str, ...] = (
    "initial_speed_kmh", "final_speed_kmh", "stopped", "stopping_distance_m", "time_to_stop_s", "reaction_time_s",
    "mean_decel_mps2", "peak_decel_mps2", "mfdd_mps2", "mu_peak_est", "mu_peak_std", "mu_observable", "mu_used_max",
    "braking_efficiency", "brake_balance_front", "ideal_brake_balance_front", "adhesion_utilisation_front",
    "adhesion_utilisation_rear", *(f"locked_{w}" for w in _WHEELS), *(f"lockup_duration_s_{w}" for w in _WHEELS),
    "all_wheels_locked", "front_locked", "rear_locked", "first_axle_locked", "lockup_order", "abs_cycles",
    "abs_cycles_front", "abs_cycles_rear", "energy_kinetic_j", "energy_absorbed_j", "mean_brake_power_w",
    "energy_friction_j", "energy_regen_j", "regen_share", "stopping_distance_eq22_m", "stopping_distance_eq23_m",
    # standard uncertainties, ``<metric>_std`` (what evaluate_criteria reads next to a value)
    "initial_speed_kmh_std", "final_speed_kmh_std", "stopping_distance_m_std", "time_to_stop_s_std",
    "reaction_time_s_std", "mean_decel_mps2_std", "peak_decel_mps2_std", "mfdd_mps2_std", "mu_peak_est_std",
    "mu_used_max_std", "braking_efficiency_std", "brake_balance_front_std", "ideal_brake_balance_front_std",
    "adhesion_utilisation_front_std", "adhesion_utilisation_rear_std",
    *(f"lockup_duration_s_{w}_std" for w in _WHEELS), "energy_kinetic_j_std", "energy_absorbed_j_std",
    "mean_brake_power_w_std", "stopping_distance_eq22_m_std", "stopping_distance_eq23_m_std",
    "energy_regen_j_std", "regen_share_std",
    # the pack current sensor's offset removed from energy_regen_j (brakelab.analysis.pack_current)
    "pack_current_offset_a", "pack_current_offset_a_std",
)

Status = Literal["pass", "fail", "marginal", "unavailable"]
STATUSES: tuple[str, ...] = ("pass", "fail", "marginal", "unavailable")
MARGINAL_SIGMAS = 2.0  # a limit within this many standard uncertainties of the value is marginal

# Units of the metrics, by name suffix (the unit is in every dimensional metric's name).
_SUFFIX_UNITS = (("_kmh", "km/h"), ("_mps2", "m/s^2"), ("_m", "m"), ("_s", "s"), ("_j", "J"), ("_w", "W"),
                 ("_a", "A"))


@functools.lru_cache(maxsize=1024)  # a report asks it for every verdict of 10,000 runs, of a few names
def metric_unit(name: str) -> str:
    """The unit of a metric (``stopping_distance_m`` -> ``m``; ``lockup_duration_s_fl`` -> ``s``);
    ``""`` for dimensionless ones (friction, ratios, counts, booleans). ``<metric>_std`` has the
    metric's unit."""
    base = name[:-4] if name.endswith("_std") else name
    if base.startswith("lockup_duration_s_"):
        return "s"
    for suffix, unit in _SUFFIX_UNITS:
        if base.endswith(suffix):
            return unit
    return ""


class Criterion(BaseModel):
    """A limit on one metric: ``max``/``min`` (inclusive) or ``equals``; ``source`` cites the rule;
    ``marginal`` says whether a marginal verdict counts as a pass or a fail (default fail)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    max: StrictFloat | None = None
    min: StrictFloat | None = None
    equals: StrictBool | StrictFloat | str | None = None
    source: str = ""
    marginal: Literal["pass", "fail"] = "fail"

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any) -> Any:
        return data if isinstance(data, dict) else {"equals": data}

    @field_validator("max", "min")
    @classmethod
    def _finite(cls, value: float | None) -> float | None:
        if value is not None and not math.isfinite(value):
            raise ValueError(f"a limit must be a finite number, found {value}")
        return value

    @field_validator("equals")
    @classmethod
    def _finite_equals(cls, value: Any) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"a limit must be a finite number, found {value}")
        return value

    @model_validator(mode="after")
    def _one_kind(self) -> "Criterion":
        if self.equals is not None and (self.max is not None or self.min is not None):
            raise ValueError("a criterion is either equals or min/max, not both")
        if self.equals is None and self.max is None and self.min is None:
            raise ValueError("a criterion needs max, min or equals")
        if self.max is not None and self.min is not None and self.min > self.max:
            raise ValueError(f"min ({self.min}) is above max ({self.max})")
        return self

    def describe(self, unit: str = "") -> str:
        """The limit as text, e.g. '<= 10 m' or 'in [5, 8]' or '== True'."""
        u = f" {unit}" if unit else ""
        if self.equals is not None:
            return f"== {self.equals}"
        if self.min is not None and self.max is not None:
            return f"in [{self.min:g}, {self.max:g}]{u}"
        return f"<= {self.max:g}{u}" if self.max is not None else f">= {self.min:g}{u}"


@dataclass(frozen=True)
class Verdict:
    """The judgement of one criterion on one set of metrics.

    ``std`` is the value's standard uncertainty (None where the metric carries none, e.g. a
    boolean); ``reason`` says why a verdict is unavailable or marginal ("" otherwise).
    """

    metric: str
    criterion: Criterion
    value: Any
    status: Status
    message: str
    std: float | None = None
    reason: str = ""

    @property
    def passed(self) -> bool:
        """Whether the verdict counts as passed (in CI): pass, or marginal with ``marginal: pass``."""
        return self.status == "pass" or (self.status == "marginal" and self.criterion.marginal == "pass")


def _missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _scalar(value: Any) -> Any:
    if hasattr(value, "item") and callable(value.item):
        return value.item()
    return value


def _fmt(value: float, unit: str) -> str:
    return f"{value:.6g}{' ' + unit if unit else ''}"


def _judge(criterion: Criterion, value: Any, std: float, unit: str) -> tuple[Status, str, str]:
    """(status, message, reason) of a present value with standard uncertainty ``std`` (0 if none)."""
    if criterion.equals is not None:
        ok = value == criterion.equals and isinstance(value, bool) == isinstance(criterion.equals, bool)
        return ("pass" if ok else "fail"), f"{value!r} {'==' if ok else '!='} {criterion.equals!r}", ""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return "fail", f"{value!r} is not a number", ""
    pm = f" +- {std:.2g}" if std > 0 else ""
    shown = f"{_fmt(value, unit)}{pm}" if not unit or not pm else f"{value:.6g}{pm} {unit}"
    failed = (criterion.min is not None and value < criterion.min) or (criterion.max is not None and value > criterion.max)
    limits = [x for x in (criterion.min, criterion.max) if x is not None]
    near = [x for x in limits if std > 0 and abs(value - x) <= MARGINAL_SIGMAS * std]
    if near:
        limit = near[0]
        reason = (f"the limit {limit:g} lies within {MARGINAL_SIGMAS:g} sigma of the value "
                  f"({shown}; {abs(value - limit) / std:.2g} sigma away)")
        return "marginal", f"{shown} {criterion.describe(unit)}: marginal", reason
    if failed:
        op = "<" if criterion.min is not None and value < criterion.min else ">"
        limit = criterion.min if op == "<" else criterion.max
        return "fail", f"{shown} {op} {limit:g}{' ' + unit if unit else ''}", ""
    return "pass", f"{shown} {criterion.describe(unit)}", ""


def evaluate_criteria(criteria: Mapping[str, Criterion], metrics: Mapping[str, Any],
                      unavailable: Mapping[str, str] | None = None) -> list[Verdict]:
    """Judge each criterion on ``metrics`` (metric name -> value), in the order of ``criteria``.

    ``<metric>_std`` in ``metrics`` is the standard uncertainty of ``<metric>`` (absent: none
    known, taken as 0). ``unavailable`` maps metric names to the reason their value cannot be
    trusted (a gap, a truncation, a damaged record): such a metric is unavailable whatever its
    value. Numpy scalars are accepted. See the module docstring for the rule.
    """
    reasons = unavailable or {}
    verdicts = []
    for name, criterion in criteria.items():
        value = _scalar(metrics.get(name))
        std = _scalar(metrics.get(f"{name}_std"))
        if name in reasons:
            verdicts.append(Verdict(name, criterion, None if _missing(value) else value, "unavailable",
                                    f"{name} is unavailable: {reasons[name]}", None, reasons[name]))
            continue
        if _missing(value):
            reason = f"{name} could not be computed from this log"
            verdicts.append(Verdict(name, criterion, None, "unavailable", f"{name} is unavailable", None, reason))
            continue
        # a std that is there but not a finite number (NaN, or None once written to JSON) is an
        # unknown uncertainty, not none: the value cannot be judged
        std_unknown = f"{name}_std" in metrics and (std is None or (
            not isinstance(std, bool) and isinstance(std, (int, float)) and not math.isfinite(std)))
        if std_unknown:
            reason = f"the uncertainty of {name} is unknown ({std})"
            verdicts.append(Verdict(name, criterion, value, "unavailable", f"{name} is too uncertain", None, reason))
            continue
        s = float(std) if isinstance(std, (int, float)) and not isinstance(std, bool) else 0.0
        status, message, reason = _judge(criterion, value, max(s, 0.0), metric_unit(name))
        verdicts.append(Verdict(name, criterion, value, status, message, s if s > 0 else None, reason))
    return verdicts
