"""Expand a campaign into runs: defaults, sweeps, repeats and spreads, each run validated.

Every run has a vehicle (after overrides), a Scenario, a seed and an id. Seeds are derived
from the campaign's base seed, the case name and the repeat index (sha256), not from the
swept values: the points of a sweep share the noise of a repeat (common random numbers), so
their differences come from the parameter. A run's id is a hash of everything that
determines its log: vehicle values, scenario, seed and brakelab version.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ValidationError

from brakelab import __version__
from brakelab.criteria import KNOWN_METRICS, Criterion
from brakelab.campaign.schema import MAX_RUNS, SCENARIO_FIELDS, Campaign, Case, scenario_values
from brakelab.errors import BrakelabInputError, did_you_mean
from brakelab.io.campaign_file import CampaignSource, read_campaign_file
from brakelab.io.safe_yaml import finite_problem, read_yaml_file
from brakelab.io.validation import raise_for_validation
from brakelab.io.vehicle_file import apply_overrides, read_vehicle_raw
from brakelab.physics.tyre import resolve_surface
from brakelab.simulation.engine import DEFAULT_DT_S
from brakelab.simulation.params import build_params
from brakelab.simulation.scenario import Scenario
from brakelab.vehicle import BUILTIN_VEHICLES
from brakelab.vehicle.model import Vehicle

Loc = tuple[str | int, ...]


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign, ready to simulate."""

    id: str
    case: str
    parameters: dict[str, Any]  # swept and drawn values by key, and 'repeat' when repeated
    seed: int
    vehicle: Vehicle
    scenario: Scenario
    criteria: dict[str, Criterion]


@dataclass(frozen=True)
class CampaignPlan:
    """A validated campaign and its runs in a fixed order (cases, sweep points, repeats)."""

    campaign: Campaign
    source: CampaignSource
    runs: tuple[RunSpec, ...]


def derive_seed(*parts: Any) -> int:
    """A 32-bit seed from the sha256 of ``parts`` (JSON), e.g. (base seed, case name, repeat)."""
    digest = hashlib.sha256(json.dumps(parts, separators=(",", ":")).encode()).digest()
    return int.from_bytes(digest[:4], "big")


def run_id(vehicle: Vehicle, scenario: Scenario, seed: int, *, vehicle_json: str | None = None) -> str:
    """12 hex digits of the sha256 of vehicle values, scenario, seed and brakelab version.

    ``vehicle_json``: :func:`vehicle_json` of ``vehicle``, when the caller has it (a campaign's
    runs share few vehicles); the digest is the same.
    """
    def dumps(value: Any) -> str:
        return json.dumps(value, sort_keys=True, separators=(",", ":"))

    # the sorted-keys JSON of {"brakelab_version", "scenario", "seed", "vehicle"}, composed
    text = (f'{{"brakelab_version":{dumps(__version__)},"scenario":{dumps(scenario.model_dump(mode="json"))},'
            f'"seed":{dumps(seed)},"vehicle":{vehicle_json if vehicle_json is not None else _vehicle_json(vehicle)}}}')
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _vehicle_json(vehicle: Vehicle) -> str:
    return json.dumps(vehicle.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))


def _input_error(err: ValidationError, model: type[BaseModel]) -> BrakelabInputError:
    try:
        raise_for_validation(err, model, file=None)
    except BrakelabInputError as exc:
        return exc
    raise AssertionError("raise_for_validation did not raise")  # pragma: no cover


def _relocate(source: CampaignSource, exc: BrakelabInputError, loc: Loc, note: str = "") -> BrakelabInputError:
    found = exc.found.item() if isinstance(exc.found, np.generic) else exc.found
    return source.error(exc.message + note, loc, expected=exc.expected, found=found, suggestion=exc.suggestion)


def load_campaign(path: str | Path) -> tuple[Campaign, CampaignSource]:
    """Read and validate a campaign file (schema and names; runs are checked by :func:`expand`)."""
    source = read_campaign_file(path)
    try:
        campaign = Campaign.model_validate(source.data)
    except ValidationError as err:
        raise_for_validation(err, Campaign, file=source.label, line_of=source.position_of)
    _check_names(campaign, source)
    return campaign, source


def _check_names(campaign: Campaign, source: CampaignSource) -> None:
    def check_metrics(criteria: dict[str, Criterion], loc: Loc) -> None:
        for metric in criteria:
            if metric not in KNOWN_METRICS:
                raise source.error(
                    "unknown metric", loc + (metric,), suggestion=did_you_mean(metric, KNOWN_METRICS)
                    or "metrics: " + ", ".join(KNOWN_METRICS)
                )

    def check_parameter(key: str, loc: Loc) -> None:
        if "." not in key and key not in SCENARIO_FIELDS:
            hint = did_you_mean(key, SCENARIO_FIELDS)
            raise source.error(
                "not a scenario field nor a dotted vehicle key (section.key)",
                loc,
                suggestion=hint or "scenario fields: " + ", ".join(SCENARIO_FIELDS),
            )

    check_metrics(campaign.criteria, ("criteria",))
    names: dict[str, int] = {}
    for i, case in enumerate(campaign.cases):
        if case.name in names:
            raise source.error(f"case name '{case.name}' is also used by case {names[case.name]}", ("cases", i, "name"))
        names[case.name] = i
        check_metrics(case.criteria, ("cases", i, "criteria"))
        for key in (case.sweep.parameters if case.sweep else {}):
            check_parameter(key, ("cases", i, "sweep", "parameters", key))
        for key in case.spread:
            check_parameter(key, ("cases", i, "spread", key))


def _vehicle_ref(campaign: Campaign, source: CampaignSource):
    """(built-in name or file path, position_of for the file's key paths or None)."""
    if campaign.vehicle in BUILTIN_VEHICLES:
        return campaign.vehicle, None
    path = source.path.parent / campaign.vehicle
    if not path.is_file():
        raise source.error(
            "no such vehicle file or built-in vehicle",
            ("vehicle",),
            expected="one of " + ", ".join(BUILTIN_VEHICLES) + " or a YAML file relative to the campaign file",
            found=campaign.vehicle,
            suggestion=did_you_mean(campaign.vehicle, BUILTIN_VEHICLES),
        )
    try:  # the guarded reader: an alias bomb, NUL byte, .nan or bad encoding in the vehicle file
        vehicle_file = read_yaml_file(path, "vehicle file")
    except BrakelabInputError as exc:
        raise _vehicle_error(source, exc) from None
    return str(path), vehicle_file.position_of


def _vehicle_error(source: CampaignSource, exc: BrakelabInputError) -> BrakelabInputError:
    """An error of the vehicle (its file, or its values after overrides), placed at the
    campaign's ``vehicle:`` line, the vehicle file's own position kept in the message."""
    return source.error(str(exc), ("vehicle",))


def case_run_count(case: Case) -> int:
    """The number of runs ``case`` expands to (sweep points times repeats), without expanding it."""
    points = 1
    if case.sweep is not None:
        lengths = [len(values) for values in case.sweep.parameters.values()]
        if case.sweep.mode == "product":
            for n in lengths:
                points *= n
        else:
            points = min(lengths)
    return points * case.repeats


def count_runs(campaign: Campaign) -> int:
    """The number of runs ``campaign`` expands to, counted without expanding it."""
    return sum(case_run_count(case) for case in campaign.cases)


def _check_size(campaign: Campaign, source: CampaignSource, max_runs: int) -> None:
    n = count_runs(campaign)
    if n > max_runs:
        per_case = ", ".join(f"{c.name}: {case_run_count(c):,}" for c in campaign.cases)
        raise source.error(
            f"the campaign expands to {n:,} runs, more than the limit of {max_runs:,} ({per_case}); "
            "shrink the sweeps or repeats, or raise the limit with --max-runs",
            ("cases",),
        )


def _sweep_points(case: Case, i: int) -> list[list[tuple[str, Any, Loc]]]:
    """Each point: (key, value, where in the file) for every swept parameter."""
    if case.sweep is None:
        return [[]]
    columns = [
        [(key, value, ("cases", i, "sweep", "parameters", key, j)) for j, value in enumerate(values)]
        for key, values in case.sweep.parameters.items()
    ]
    combos = itertools.product(*columns) if case.sweep.mode == "product" else zip(*columns)
    return [list(point) for point in combos]


def _lookup(values: dict, dotted: str) -> Any:
    node: Any = values
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


class _Expander:
    def __init__(self, campaign: Campaign, source: CampaignSource) -> None:
        self.campaign = campaign
        self.source = source
        try:  # the vehicle file itself: its errors name that file, placed at the campaign's vehicle line
            ref, position_of = _vehicle_ref(campaign, source)
            self.vehicle_values, _, self.vehicle_label = read_vehicle_raw(ref)
            self._check_finite(self.vehicle_values)
            try:
                base = Vehicle.model_validate(self.vehicle_values)
            except ValidationError as err:
                raise_for_validation(err, Vehicle, file=self.vehicle_label, line_of=position_of)
        except BrakelabInputError as exc:
            if exc.file == source.label:
                raise
            raise _vehicle_error(source, exc) from None
        self._vehicles: dict[str, tuple[Vehicle, dict]] = {"{}": (base, self.vehicle_values)}

    def _check_finite(self, values: dict, origins: dict[str, Loc] | None = None, case_loc: Loc = ()) -> None:
        bad = finite_problem(values)
        if bad is None:
            return
        key, value = bad
        if origins is not None and key in origins:
            raise self.source.error(f"not a finite number: {value} (vehicle parameter {key})", origins[key])
        raise BrakelabInputError(f"not a finite number: {value}", file=self.vehicle_label, field=key)

    def vehicle(self, overrides: dict[str, Any], origins: dict[str, Loc], case_loc: Loc) -> tuple[Vehicle, dict]:
        """The validated vehicle and its values after ``overrides`` (cached per set of overrides:
        the points of a sweep over scenario fields share one vehicle)."""
        key = json.dumps(overrides, sort_keys=True, default=str)
        cached = self._vehicles.get(key)
        if cached is not None:
            return cached
        try:
            values = apply_overrides(self.vehicle_values, overrides, self.vehicle_label)
        except BrakelabInputError as exc:
            raise _relocate(self.source, exc, origins.get(exc.field or "", case_loc)) from None
        self._check_finite(values, origins, case_loc)
        try:
            vehicle = Vehicle.model_validate(values)
        except ValidationError as err:
            exc = _input_error(err, Vehicle)
            loc = origins.get(exc.field or "", case_loc + ("vehicle_overrides",))
            raise _relocate(self.source, exc, loc, f" (vehicle parameter {exc.field})") from None
        self._vehicles[key] = (vehicle, values)
        return vehicle, values

    def draw(self, case: Case, i: int, seed: int, scenario: dict, overrides: dict, origins: dict[str, Loc]) -> dict:
        """Draw each spread parameter from its own stream of the run's seed; set it in place."""
        drawn: dict[str, Any] = {}
        vehicle_values = None
        for key in sorted(case.spread):
            spread = case.spread[key]
            loc: Loc = ("cases", i, "spread", key)
            rng = np.random.default_rng(derive_seed(seed, "spread", key))
            if spread.uniform is not None:
                value = float(rng.uniform(*spread.uniform))
            else:
                if key in SCENARIO_FIELDS:
                    nominal = scenario.get(key, Scenario.model_fields[key].default)
                else:
                    if vehicle_values is None:
                        _, vehicle_values = self.vehicle(overrides, origins, ("cases", i))
                    nominal = _lookup(vehicle_values, key)
                if isinstance(nominal, bool) or not isinstance(nominal, (int, float)):
                    raise self.source.error(
                        "normal_std needs a numeric nominal value; set the parameter in the case",
                        loc,
                        found=nominal,
                    )
                value = float(nominal + spread.normal_std * rng.standard_normal())
            (scenario if key in SCENARIO_FIELDS else overrides)[key] = value
            origins[key] = loc
            drawn[key] = value
        return drawn

    def case_runs(self, case: Case, i: int) -> list[RunSpec]:
        base: dict[str, Any] = scenario_values(self.campaign.defaults)
        base_origins: dict[str, Loc] = {key: ("defaults", key) for key in base}
        own = scenario_values(case)
        base.update(own)
        base_origins.update({key: ("cases", i, key) for key in own})
        base_overrides = dict(self.campaign.vehicle_overrides)
        base_origins.update({key: ("vehicle_overrides", key) for key in base_overrides})
        base_overrides.update(case.vehicle_overrides)
        base_origins.update({key: ("cases", i, "vehicle_overrides", key) for key in case.vehicle_overrides})
        criteria = {**self.campaign.criteria, **case.criteria}

        runs = []
        for point in _sweep_points(case, i):
            for repeat in range(case.repeats):
                scenario, overrides, origins = dict(base), dict(base_overrides), dict(base_origins)
                parameters: dict[str, Any] = {}
                for key, value, loc in point:
                    (scenario if key in SCENARIO_FIELDS else overrides)[key] = value
                    origins[key] = loc
                    parameters[key] = value
                seed = derive_seed(self.campaign.seed, case.name, repeat)
                parameters.update(self.draw(case, i, seed, scenario, overrides, origins))
                if case.repeats > 1:
                    parameters["repeat"] = repeat
                vehicle, _ = self.vehicle(overrides, origins, ("cases", i))
                run = RunSpec("", case.name, parameters, seed, vehicle, self.scenario(scenario, origins, i, parameters),
                              criteria)
                self.check_simulable(run, origins, i)
                runs.append(run)
        return runs

    def check_simulable(self, run: RunSpec, origins: dict[str, Loc], i: int) -> None:
        """What the simulator rejects for this vehicle and scenario together (e.g. mass + payload)."""
        try:
            build_params(run.vehicle, run.scenario, DEFAULT_DT_S, 1)
        except BrakelabInputError as exc:
            note = f" (in the run with {json.dumps(run.parameters)})" if run.parameters else ""
            raise _relocate(self.source, exc, origins.get(exc.field or "", ("cases", i)), note) from None

    def scenario(self, values: dict, origins: dict[str, Loc], i: int, parameters: dict) -> Scenario:
        """The run's Scenario; errors point at the key the bad value came from."""
        note = f" (in the run with {json.dumps(parameters)})" if parameters else ""
        try:
            scenario = Scenario.model_validate(values)
        except ValidationError as err:
            first = err.errors()[0]
            loc = tuple(first.get("loc", ()))
            if loc:
                where = origins.get(str(loc[0]), ("cases", i, loc[0])) + loc[1:]
            else:  # a check across fields: point at the first field the message names that the file set
                named = sorted((first.get("msg", "").find(f), f) for f in SCENARIO_FIELDS
                               if f in first.get("msg", "") and f in origins)
                where = origins[named[0][1]] if named else ("cases", i)
            raise _relocate(self.source, _input_error(err, Scenario), where, note) from None
        surfaces = [(scenario.surface, origins.get("surface", ("cases", i)))]
        surfaces += [
            (change.surface, origins.get("surface_changes", ("cases", i)) + (j, "surface"))
            for j, change in enumerate(scenario.surface_changes)
        ]
        for name, loc in surfaces:
            try:
                resolve_surface(name)
            except BrakelabInputError as exc:
                raise _relocate(self.source, exc, loc, note) from None
        return scenario


def expand(campaign: Campaign, source: CampaignSource, max_runs: int = MAX_RUNS) -> CampaignPlan:
    """All runs of ``campaign``, validated, with seeds and ids. Identical runs are an error.

    The number of runs is counted first: more than ``max_runs`` is refused before anything is built.
    """
    _check_size(campaign, source, max_runs)
    expander = _Expander(campaign, source)
    runs: list[RunSpec] = []
    seen: dict[str, tuple[str, int]] = {}
    vehicle_json: dict[int, str] = {}  # by id() of the cached Vehicle objects, alive in the expander
    for i, case in enumerate(campaign.cases):
        for k, run in enumerate(expander.case_runs(case, i)):
            key = id(run.vehicle)
            if key not in vehicle_json:
                vehicle_json[key] = _vehicle_json(run.vehicle)
            rid = run_id(run.vehicle, run.scenario, run.seed, vehicle_json=vehicle_json[key])
            if rid in seen:
                other, n = seen[rid]
                raise source.error(
                    f"run {k + 1} of case '{case.name}' is identical to run {n + 1} of case '{other}'"
                    " (same vehicle, scenario and seed); remove the duplicate",
                    ("cases", i),
                )
            seen[rid] = (case.name, k)
            runs.append(dataclasses.replace(run, id=rid))
    return CampaignPlan(campaign=campaign, source=source, runs=tuple(runs))


def plan_campaign(path: str | Path, max_runs: int = MAX_RUNS) -> CampaignPlan:
    """Read, validate and expand a campaign file (at most ``max_runs`` runs)."""
    return expand(*load_campaign(path), max_runs=max_runs)

