"""The campaign file schema (pydantic): a vehicle, defaults, criteria and a list of cases.

A case takes any field of :class:`~brakelab.simulation.scenario.Scenario` under the same name
(``initial_speed_kmh``, ``surface``, ``strategy``, ...), with the same types and ranges, plus
``name``, ``vehicle_overrides``, ``sweep``, ``repeats``, ``spread`` and ``criteria``. Unknown
keys are rejected. See ``docs/campaign-format.md``.
"""

from __future__ import annotations

import copy
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictFloat, create_model, model_validator

from brakelab.campaign.limits import MAX_RUNS  # noqa: F401  (re-exported)

from brakelab.campaign.report_spec import ReportSpec, check_report_names
from brakelab.criteria import Criterion
from brakelab.simulation.scenario import Scenario

SCENARIO_FIELDS: tuple[str, ...] = tuple(Scenario.model_fields)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# Every Scenario field, with its type and range, optional here: only the keys a file sets count.
ScenarioFields: type[BaseModel] = create_model(
    "ScenarioFields",
    __base__=_Strict,
    __doc__="Scenario fields as a campaign gives them (defaults or a case); unset keys are left out.",
    **{name: (info.annotation, copy.copy(info)) for name, info in Scenario.model_fields.items()},
)


def scenario_values(fields: BaseModel) -> dict[str, Any]:
    """The Scenario fields a file actually set (JSON-like values)."""
    return fields.model_dump(include=set(SCENARIO_FIELDS), exclude_unset=True, mode="json")


class Sweep(_Strict):
    """Runs over lists of values: ``product`` (every combination) or ``zip`` (i-th with i-th).

    A parameter is a Scenario field (``initial_speed_kmh``) or a dotted vehicle key
    (``brakes.balance_front``).
    """

    mode: Literal["product", "zip"]
    parameters: dict[str, list[Any]] = Field(min_length=1)

    @model_validator(mode="after")
    def _lists(self) -> "Sweep":
        for key, values in self.parameters.items():
            if not values:
                raise ValueError(f"parameters.{key} has no values")
        if self.mode == "zip":
            lengths = {key: len(values) for key, values in self.parameters.items()}
            if len(set(lengths.values())) > 1:
                raise ValueError(f"zip needs lists of one length, got {lengths}")
        return self


class Spread(_Strict):
    """A Monte Carlo spread of one parameter, drawn from each run's derived seed.

    ``normal_std``: nominal value plus a normal deviate of this standard deviation (in the
    parameter's unit); ``uniform: [low, high]``: a value drawn uniformly, replacing the nominal.
    """

    normal_std: StrictFloat | None = Field(None, gt=0)
    uniform: tuple[StrictFloat, StrictFloat] | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> "Spread":
        if (self.normal_std is None) == (self.uniform is None):
            raise ValueError("a spread is either normal_std or uniform")
        if self.uniform is not None and not self.uniform[0] < self.uniform[1]:
            raise ValueError(f"uniform needs [low, high] with low < high, got {list(self.uniform)}")
        return self


class Case(ScenarioFields):
    """One manoeuvre with its conditions; ``sweep`` and ``repeats`` expand it into runs."""

    name: str = Field(min_length=1)
    description: str = ""
    vehicle_overrides: dict[str, Any] = {}
    sweep: Sweep | None = None
    repeats: int = Field(1, ge=1, le=1000, description="Monte Carlo repeats, each with its derived seed")
    spread: dict[str, Spread] = {}
    criteria: dict[str, Criterion] = {}


class Campaign(_Strict):
    """A campaign file."""

    name: str = Field(min_length=1)
    description: str = ""
    vehicle: str = Field("fenice", description="built-in vehicle name or a file relative to the campaign file")
    vehicle_overrides: dict[str, Any] = {}
    seed: int = Field(0, ge=0, description="base seed; each run's seed is derived from it")
    defaults: ScenarioFields = ScenarioFields()  # type: ignore[valid-type]
    criteria: dict[str, Criterion] = {}
    cases: list[Case] = Field(min_length=1)
    report: ReportSpec | None = None  # the question the report answers (brakelab.campaign.report_spec)

    @model_validator(mode="after")
    def _report_names(self) -> "Campaign":
        if self.report is not None:
            known = {"case", "repeat", *SCENARIO_FIELDS, *self.vehicle_overrides}
            for case in self.cases:
                known |= {*(case.sweep.parameters if case.sweep else {}), *case.spread, *case.vehicle_overrides}
            check_report_names(self.report, known)
        return self
