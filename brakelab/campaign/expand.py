"""Expand a campaign into runs: defaults, sweeps, repeats and spreads, each run validated.

Every run has a vehicle (after overrides), a Scenario, a seed and an id. Seeds are derived
from the campaign's base seed, the case name and the repeat index (sha256), not from the
swept values: the points of a sweep share the noise of a repeat (common random numbers), so
their differences come from the parameter. A run's id is a hash of everything that
determines its log: vehicle values, scenario, seed and brakelab version.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
from collections.abc import Callable, Iterator, Sequence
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
class RunRef:
    """A run without its vehicle and scenario (what the manifest lists): id, case, parameters,
    seed and criteria, and where it is in the campaign (case index, sweep point, repeat)."""

    id: str
    case: str
    parameters: dict[str, Any]
    seed: int
    criteria: dict[str, Criterion]  # shared by the runs of a case
    where: tuple[int, int, int]  # case index, sweep point, repeat


class RunList(Sequence):
    """The runs of a plan in order, built on demand: a 10,000-run plan holds a :class:`RunRef`
    per run (a few hundred bytes), not 10,000 vehicles and scenarios. Indexing or iterating
    gives the :class:`RunSpec`, the same as expanding the campaign again (``refs`` gives the
    compact runs, without building anything)."""

    def __init__(self, refs: Sequence[RunRef], build: Callable[[RunRef], RunSpec] | None) -> None:
        self.refs = tuple(refs)
        self._build = build

    def __len__(self) -> int:
        return len(self.refs)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return RunList(self.refs[index], self._build)
        return self._spec(self.refs[index])

    def __iter__(self) -> Iterator[RunSpec]:
        return map(self._spec, self.refs)

    def _spec(self, ref: RunRef | RunSpec) -> RunSpec:
        return ref if isinstance(ref, RunSpec) else self._build(ref)  # type: ignore[misc]

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (RunList, tuple, list)):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class CampaignPlan:
    """A validated campaign and its runs in a fixed order (cases, sweep points, repeats).

    ``runs``: a :class:`RunList` (built on demand) or any sequence of :class:`RunSpec`."""

    campaign: Campaign
    source: CampaignSource
    runs: Sequence[RunSpec]

    @property
    def refs(self) -> Sequence[RunRef | RunSpec]:
        """Each run's id, case, parameters, seed and criteria, without building its vehicle and
        scenario (a RunSpec has these attributes too)."""
        return self.runs.refs if isinstance(self.runs, RunList) else self.runs


_COMPACT = json.JSONEncoder(separators=(",", ":"))  # json.dumps(..., separators=(",", ":")), built once
_SORTED = json.JSONEncoder(sort_keys=True, separators=(",", ":"))


def derive_seed(*parts: Any) -> int:
    """A 32-bit seed from the sha256 of ``parts`` (JSON), e.g. (base seed, case name, repeat)."""
    digest = hashlib.sha256(_COMPACT.encode(parts).encode()).digest()
    return int.from_bytes(digest[:4], "big")


def run_id(vehicle: Vehicle, scenario: Scenario, seed: int, *, vehicle_json: str | None = None) -> str:
    """12 hex digits of the sha256 of vehicle values, scenario, seed and brakelab version.

    ``vehicle_json``: :func:`vehicle_json` of ``vehicle``, when the caller has it (a campaign's
    runs share few vehicles); the digest is the same.
    """
    dumps = _SORTED.encode
    # the sorted-keys JSON of {"brakelab_version", "scenario", "seed", "vehicle"}, composed
    text = (f'{{"brakelab_version":{dumps(__version__)},"scenario":{dumps(scenario.model_dump(mode="json"))},'
            f'"seed":{dumps(seed)},"vehicle":{vehicle_json if vehicle_json is not None else _vehicle_json(vehicle)}}}')
    return hashlib.sha256(text.encode()).hexdigest()[:12]


@functools.cache
def _field_keys(model: type[BaseModel]) -> tuple[tuple[str, str], ...]:
    """The field names of ``model`` in sorted order, each with its JSON text."""
    return tuple((name, _SORTED.encode(name)) for name in sorted(model.model_fields))


def _vehicle_json(vehicle: Vehicle) -> str:
    return _SORTED.encode(vehicle.model_dump(mode="json"))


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


_CACHED_VEHICLES = 256  # vehicles (and their JSON) kept by an expander


def _overridden(values: dict, overrides: dict[str, Any]) -> dict | None:
    """``values`` with the dotted keys of ``overrides`` set, copying only the dicts on their
    paths (the rest is shared with ``values``, which is not changed); None when a path is not
    in ``values`` or a value is text (:func:`apply_overrides` then gives the error or parses it)."""
    out = dict(values)
    copied: set[tuple[str, ...]] = set()
    for dotted, value in overrides.items():
        if isinstance(value, str):
            return None
        parts = dotted.split(".")
        node = out
        for depth, part in enumerate(parts[:-1]):
            child = node.get(part) if isinstance(node, dict) else None
            if not isinstance(child, dict):
                return None
            path = tuple(parts[: depth + 1])
            if path not in copied:
                child = node[part] = dict(child)
                copied.add(path)
            node = child
        if not isinstance(node, dict) or parts[-1] not in node:
            return None
        node[parts[-1]] = value
    return out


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
        self.base_vehicle = base
        self._vehicles: dict[str, tuple[Vehicle, dict]] = {"{}": (base, self.vehicle_values)}
        self._json: dict[int, tuple[Vehicle, str]] = {}
        self._section_json: dict[int, tuple[BaseModel, str]] = {}  # JSON of the base vehicle's sections
        self._bases: dict[int, tuple] = {}

    def _with_base_sections(self, values: dict) -> dict:
        """``values`` with each section that no override touched (the base's own dict, shared by
        :func:`_overridden`) replaced by the base vehicle's validated section: pydantic takes a
        model instance as it is, so only the sections an override changed are validated again
        (the same vehicle as validating ``values`` whole: the others were validated once, here)."""
        base_values, base = self.vehicle_values, self.base_vehicle
        out = dict(values)
        for key, section in values.items():
            if isinstance(section, dict) and section is base_values.get(key):
                model = getattr(base, key, None)
                if isinstance(model, BaseModel):
                    out[key] = model
        return out

    def _check_finite(self, values: dict, origins: dict[str, Loc] | None = None, case_loc: Loc = ()) -> None:
        bad = finite_problem(values)
        if bad is None:
            return
        key, value = bad
        if origins is not None and key in origins:
            raise self.source.error(f"not a finite number: {value} (vehicle parameter {key})", origins[key])
        raise BrakelabInputError(f"not a finite number: {value}", file=self.vehicle_label, field=key)

    def vehicle(self, overrides: dict[str, Any], origins: dict[str, Loc], case_loc: Loc, check: bool = True
                ) -> tuple[Vehicle, dict]:
        """The validated vehicle and its values after ``overrides`` (cached per set of overrides,
        the last few hundred: the points of a sweep over scenario fields share one vehicle).
        ``check``: check the values are finite (off for a plan already expanded)."""
        key = json.dumps(overrides, sort_keys=True, default=str)
        cached = self._vehicles.get(key)
        if cached is not None:
            return cached
        values = _overridden(self.vehicle_values, overrides)
        if values is None:  # an unknown key, or a value given as text: the reader's rules and errors
            try:
                values = apply_overrides(self.vehicle_values, overrides, self.vehicle_label)
            except BrakelabInputError as exc:
                raise _relocate(self.source, exc, origins.get(exc.field or "", case_loc)) from None
        if check and finite_problem(overrides) is not None:  # the base values are finite (checked once)
            self._check_finite(values, origins, case_loc)
        try:
            vehicle = Vehicle.model_validate(self._with_base_sections(values))
        except ValidationError as err:
            exc = _input_error(err, Vehicle)
            loc = origins.get(exc.field or "", case_loc + ("vehicle_overrides",))
            raise _relocate(self.source, exc, loc, f" (vehicle parameter {exc.field})") from None
        if len(self._vehicles) >= _CACHED_VEHICLES:
            self._vehicles.pop(next(iter(self._vehicles)))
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

    def _case_base(self, i: int) -> tuple[dict, dict, dict, dict[str, Criterion], list]:
        """Scenario values, vehicle overrides, their origins, the criteria and the sweep points
        of case ``i`` (computed once per case: the criteria are shared by its runs)."""
        cached = self._bases.get(i)
        if cached is not None:
            return cached
        case = self.campaign.cases[i]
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
        self._bases[i] = (base, base_overrides, base_origins, criteria, _sweep_points(case, i))
        return self._bases[i]

    def run(self, i: int, k: int, repeat: int, check: bool = True, known: RunRef | None = None) -> RunSpec:
        """Run ``repeat`` of sweep point ``k`` of case ``i`` (id not set). ``check``: validate
        what the file gave (off when building a run of a plan already expanded); ``known``: the
        run's ref from that expansion, whose seed and drawn values are taken, not drawn again."""
        case = self.campaign.cases[i]
        base, base_overrides, base_origins, criteria, points = self._case_base(i)
        scenario, overrides, origins = dict(base), dict(base_overrides), dict(base_origins)
        parameters: dict[str, Any] = {}
        for key, value, loc in points[k]:
            (scenario if key in SCENARIO_FIELDS else overrides)[key] = value
            origins[key] = loc
            parameters[key] = value
        if known is not None:  # the values :meth:`draw` gave this run, in its order
            seed = known.seed
            drawn = {key: known.parameters[key] for key in sorted(case.spread)}
            for key, value in drawn.items():
                (scenario if key in SCENARIO_FIELDS else overrides)[key] = value
                origins[key] = ("cases", i, "spread", key)
            parameters.update(drawn)
        else:
            seed = derive_seed(self.campaign.seed, case.name, repeat)
            parameters.update(self.draw(case, i, seed, scenario, overrides, origins))
        if case.repeats > 1:
            parameters["repeat"] = repeat
        vehicle, _ = self.vehicle(overrides, origins, ("cases", i), check=check)
        run = RunSpec("", case.name, parameters, seed, vehicle, self.scenario(scenario, origins, i, parameters),
                      criteria)
        if check:
            self.check_simulable(run, origins, i)
        return run

    def case_runs(self, case: Case, i: int) -> Iterator[tuple[RunSpec, tuple[int, int, int]]]:
        """The runs of case ``i`` in order (sweep points, then repeats), each with where it is."""
        for k in range(len(self._case_base(i)[4])):
            for repeat in range(case.repeats):
                yield self.run(i, k, repeat), (i, k, repeat)

    def vehicle_json(self, vehicle: Vehicle) -> str:
        """:func:`_vehicle_json` of ``vehicle``, cached while the vehicle is in the cache (a
        campaign's runs share few vehicles, unless a vehicle parameter is spread)."""
        key = id(vehicle)
        cached = self._json.get(key)
        if cached is None or cached[0] is not vehicle:
            if len(self._json) >= _CACHED_VEHICLES:
                self._json.pop(next(iter(self._json)))
            cached = self._json[key] = (vehicle, self._composed_json(vehicle))
        return cached[1]

    def _composed_json(self, vehicle: Vehicle) -> str:
        """:func:`_vehicle_json` of ``vehicle`` (the same text), its sections shared with the base
        vehicle (see :meth:`_with_base_sections`) encoded once: the sorted-keys JSON of a model is
        its fields in sorted order, each section's own sorted-keys JSON."""
        parts = []
        for name, key in _field_keys(type(vehicle)):
            value = getattr(vehicle, name)
            if isinstance(value, BaseModel):
                if value is getattr(self.base_vehicle, name, None):  # few objects: cached by id
                    cached = self._section_json.get(id(value))
                    if cached is None or cached[0] is not value:
                        cached = self._section_json[id(value)] = (value, _SORTED.encode(value.model_dump(mode="json")))
                    text = cached[1]
                else:
                    text = _SORTED.encode(value.model_dump(mode="json"))
            elif value is None or type(value) in (str, int, float, bool):
                text = _SORTED.encode(value)
            else:  # anything else: the whole dump, as pydantic serialises it
                return _vehicle_json(vehicle)
            parts.append(f"{key}:{text}")
        return "{" + ",".join(parts) + "}"

    def check_simulable(self, run: RunSpec, origins: dict[str, Loc], i: int) -> None:
        """What the simulator rejects for this vehicle and scenario together (e.g. mass + payload)."""
        try:
            build_params(run.vehicle, run.scenario, DEFAULT_DT_S, 1)
        except BrakelabInputError as exc:
            note = f" (in the run with {json.dumps(run.parameters)})" if run.parameters else ""
            raise _relocate(self.source, exc, origins.get(exc.field or "", ("cases", i)), note) from None

    def scenario(self, values: dict, origins: dict[str, Loc], i: int, parameters: dict) -> Scenario:
        """The run's Scenario; errors point at the key the bad value came from."""
        def note() -> str:  # encoded only for an error, not for every run
            return f" (in the run with {json.dumps(parameters)})" if parameters else ""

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
            raise _relocate(self.source, _input_error(err, Scenario), where, note()) from None
        surfaces = [(scenario.surface, origins.get("surface", ("cases", i)))]
        surfaces += [
            (change.surface, origins.get("surface_changes", ("cases", i)) + (j, "surface"))
            for j, change in enumerate(scenario.surface_changes)
        ]
        for name, loc in surfaces:
            try:
                resolve_surface(name)
            except BrakelabInputError as exc:
                raise _relocate(self.source, exc, loc, note()) from None
        return scenario


def expand(campaign: Campaign, source: CampaignSource, max_runs: int = MAX_RUNS) -> CampaignPlan:
    """All runs of ``campaign``, validated, with seeds and ids. Identical runs are an error.

    The number of runs is counted first: more than ``max_runs`` is refused before anything is
    built. Every run is built and checked here once; the plan keeps only its :class:`RunRef`
    and builds the :class:`RunSpec` again when asked (:class:`RunList`).
    """
    _check_size(campaign, source, max_runs)
    expander = _Expander(campaign, source)
    refs: list[RunRef] = []
    seen: dict[str, tuple[str, int]] = {}
    for i, case in enumerate(campaign.cases):
        for k, (run, where) in enumerate(expander.case_runs(case, i)):
            rid = run_id(run.vehicle, run.scenario, run.seed, vehicle_json=expander.vehicle_json(run.vehicle))
            if rid in seen:
                other, n = seen[rid]
                raise source.error(
                    f"run {k + 1} of case '{case.name}' is identical to run {n + 1} of case '{other}'"
                    " (same vehicle, scenario and seed); remove the duplicate",
                    ("cases", i),
                )
            seen[rid] = (case.name, k)
            refs.append(RunRef(rid, run.case, run.parameters, run.seed, run.criteria, where))

    def build(ref: RunRef) -> RunSpec:
        return dataclasses.replace(expander.run(*ref.where, check=False, known=ref), id=ref.id)

    return CampaignPlan(campaign=campaign, source=source, runs=RunList(refs, build))


def plan_campaign(path: str | Path, max_runs: int = MAX_RUNS) -> CampaignPlan:
    """Read, validate and expand a campaign file (at most ``max_runs`` runs)."""
    return expand(*load_campaign(path), max_runs=max_runs)

