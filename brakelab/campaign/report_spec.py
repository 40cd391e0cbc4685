"""The ``report:`` section of a campaign file: the question its report answers.

```yaml
report:
  view: sweep                  # sweep | comparison | monte_carlo | fade | rule_check
  question: "Where does the braking efficiency peak against the front balance?"
  x: brakes.balance_front      # sweep: the swept parameter; comparison: what is compared
  y: [efficiency_peak, first_axle_locked]   # metrics (KNOWN_METRICS) or report quantities
  group: [surface]             # parameters that split the lines / panels
```

The report's first figure answers it (``docs/report.md``). ``x`` and ``group`` name a
scenario field, a dotted vehicle key (``brakes.balance_front``) or ``case``; ``y`` names
metrics of :data:`brakelab.criteria.KNOWN_METRICS` or the report quantities of
:data:`REPORT_QUANTITIES`. Unknown keys, views and names are errors.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from brakelab.criteria import KNOWN_METRICS

VIEWS: tuple[str, ...] = ("sweep", "comparison", "monte_carlo", "fade", "rule_check")

# Quantities the report derives from the metrics and the campaign (not analysis metrics).
REPORT_QUANTITIES: dict[str, str] = {
    "efficiency_peak": "peak deceleration over mu g, mu the surface's peak friction (eq. 2.17 with D = peak)",
    "efficiency_mfdd": "MFDD over mu g, mu the surface's peak friction",
    "energy_regen_kj": "regenerated energy at the terminals [kJ] (also shown in Wh)",
    "max_disc_temp_c": "hottest disc during the stop [degC] (simulator truth)",
}

# Views that need x (what goes on the horizontal axis / what is compared).
_NEEDS_X = ("sweep", "comparison")


def _is_name(text: str) -> bool:
    return bool(text) and all(part.isidentifier() for part in text.split("."))


class ReportSpec(BaseModel):
    """What the campaign's report shows first."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    view: Literal["sweep", "comparison", "monte_carlo", "fade", "rule_check"]
    question: str = Field("", description="the question the first figure answers, in words")
    x: str | None = Field(None, description="sweep: swept parameter; comparison: the compared parameter")
    y: list[str] = Field(default_factory=list, description="metrics or report quantities on the vertical axis")
    group: list[str] = Field(default_factory=list, description="parameters that split lines or panels")
    limit_c: float | None = Field(
        None, gt=0, lt=3000, description="fade: disc material limit [degC]; a hotter disc is a warning"
    )

    @field_validator("y")
    @classmethod
    def _known_y(cls, names: list[str]) -> list[str]:
        for name in names:
            if name not in KNOWN_METRICS and name not in REPORT_QUANTITIES:
                known = ", ".join(REPORT_QUANTITIES)
                raise ValueError(f"unknown metric '{name}' (a metric of brakelab.criteria.KNOWN_METRICS or one of {known})")
        if len(set(names)) != len(names):
            raise ValueError(f"y names a metric twice: {names}")
        return names

    @field_validator("x")
    @classmethod
    def _x_name(cls, name: str | None) -> str | None:
        if name is not None and not _is_name(name):
            raise ValueError(f"x must be a parameter name (scenario field or section.key), found '{name}'")
        return name

    @field_validator("group")
    @classmethod
    def _group_names(cls, names: list[str]) -> list[str]:
        for name in names:
            if not _is_name(name):
                raise ValueError(f"group must name parameters (scenario field or section.key), found '{name}'")
        return names

    @model_validator(mode="after")
    def _view_needs(self) -> "ReportSpec":
        if self.view in _NEEDS_X and self.x is None:
            raise ValueError(f"view '{self.view}' needs x (the {'swept' if self.view == 'sweep' else 'compared'} parameter)")
        if self.x is not None and self.x in self.group:
            raise ValueError(f"'{self.x}' is both x and a group")
        if self.limit_c is not None and self.view != "fade":
            raise ValueError("limit_c applies to the fade view only")
        return self


def check_report_names(spec: ReportSpec, known: set[str]) -> None:
    """``x`` and ``group`` must be among ``known`` (the campaign's swept, spread and case
    parameters, or 'case'/'strategy'/...): raises ValueError naming the first that is not."""
    for name in ([spec.x] if spec.x else []) + list(spec.group):
        if name not in known:
            listing = ", ".join(sorted(known)) or "none"
            raise ValueError(f"report names '{name}', which no case of the campaign sets or sweeps (known: {listing})")
