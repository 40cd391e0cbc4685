"""Pass/fail criteria on named braking metrics, and their evaluation.

The one place criteria are defined and judged: campaigns declare them, the analysis and the
report call :func:`evaluate_criteria` on the metrics of an event. A criterion is
``{max: x}``, ``{min: x}`` (both together: a band, limits included) or ``{equals: v}``
(a bare value is shorthand for ``equals``), with an optional ``source`` naming the rule
(``"FSAE DT.3.2.5"``). A metric that is missing, None or NaN is *unavailable*, which fails.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, StrictBool, StrictFloat, model_validator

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
)

Status = Literal["pass", "fail", "unavailable"]


class Criterion(BaseModel):
    """A limit on one metric: ``max``/``min`` (inclusive) or ``equals``; ``source`` cites the rule."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    max: StrictFloat | None = None
    min: StrictFloat | None = None
    equals: StrictBool | StrictFloat | str | None = None
    source: str = ""

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any) -> Any:
        return data if isinstance(data, dict) else {"equals": data}

    @model_validator(mode="after")
    def _one_kind(self) -> "Criterion":
        if self.equals is not None and (self.max is not None or self.min is not None):
            raise ValueError("a criterion is either equals or min/max, not both")
        if self.equals is None and self.max is None and self.min is None:
            raise ValueError("a criterion needs max, min or equals")
        if self.max is not None and self.min is not None and self.min > self.max:
            raise ValueError(f"min ({self.min}) is above max ({self.max})")
        return self

    def describe(self) -> str:
        """The limit as text, e.g. '<= 10' or 'in [5, 8]' or '== True'."""
        if self.equals is not None:
            return f"== {self.equals}"
        if self.min is not None and self.max is not None:
            return f"in [{self.min}, {self.max}]"
        return f"<= {self.max}" if self.max is not None else f">= {self.min}"


@dataclass(frozen=True)
class Verdict:
    """The judgement of one criterion on one set of metrics."""

    metric: str
    criterion: Criterion
    value: Any
    status: Status
    message: str

    @property
    def passed(self) -> bool:
        return self.status == "pass"


def _unavailable(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _judge(criterion: Criterion, value: Any) -> tuple[Status, str]:
    if criterion.equals is not None:
        ok = value == criterion.equals and isinstance(value, bool) == isinstance(criterion.equals, bool)
        return ("pass" if ok else "fail"), f"{value!r} {'==' if ok else '!='} {criterion.equals!r}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return "fail", f"{value!r} is not a number"
    if criterion.min is not None and value < criterion.min:
        return "fail", f"{value:.6g} < {criterion.min}"
    if criterion.max is not None and value > criterion.max:
        return "fail", f"{value:.6g} > {criterion.max}"
    return "pass", f"{value:.6g} {criterion.describe()}"


def evaluate_criteria(criteria: Mapping[str, Criterion], metrics: Mapping[str, Any]) -> list[Verdict]:
    """Judge each criterion on ``metrics`` (metric name -> value), in the order of ``criteria``.

    Numpy scalars are accepted (converted with ``.item()``). A missing, None or NaN metric
    gives the status 'unavailable', which does not pass.
    """
    verdicts = []
    for name, criterion in criteria.items():
        value = metrics.get(name)
        if hasattr(value, "item") and callable(value.item):
            value = value.item()
        if _unavailable(value):
            verdicts.append(Verdict(name, criterion, None, "unavailable", f"{name} is unavailable"))
            continue
        status, message = _judge(criterion, value)
        verdicts.append(Verdict(name, criterion, value, status, message))
    return verdicts
