"""Expansion: sweep counts, precedence of defaults, derived seeds, spreads and run ids."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from brakelab.campaign.expand import derive_seed, plan_campaign, run_id
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.scenario import Scenario

VEHICLE_DATA = Path(__file__).resolve().parents[1] / "brakelab" / "vehicle" / "data" / "fenice.yaml"

PINNED = """\
    name: pin
    seed: 11
    cases:
      - name: ebs_dry
        manoeuvre: ebs
        initial_speed_kmh: 40
        surface: dry
    """
# Computed once from PINNED. If this changes, every stored campaign output gets re-run: it
# changes when the FENICE data, the Scenario/Vehicle schema, the brakelab version or the
# hashing changes, and must not change for anything else.
PINNED_ID = "22f1a926d43f"  # FENICE data (accumulator, ABS settings), then brakelab 0.2.0
PINNED_SEED = 2363652044


def write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_product_count_and_order(tmp_path):
    plan = plan_campaign(write(tmp_path, """\
        name: t
        cases:
          - name: a
            sweep:
              mode: product
              parameters:
                surface: [dry, wet]
                initial_speed_kmh: [40, 60, 80]
                brakes.balance_front: [0.6, 0.7]
            repeats: 2
          - name: b
        """))
    assert len(plan.runs) == 2 * 3 * 2 * 2 + 1
    a = [r for r in plan.runs if r.case == "a"]
    # first key slowest, repeats innermost
    assert [r.parameters["surface"] for r in a[:12]] == ["dry"] * 12
    assert [r.parameters["initial_speed_kmh"] for r in a[:4]] == [40] * 4
    assert [r.parameters["repeat"] for r in a[:4]] == [0, 1, 0, 1]
    assert {(r.scenario.surface, r.scenario.initial_speed_kmh, r.vehicle.brakes.balance_front) for r in a} == {
        (s, float(v), b) for s in ("dry", "wet") for v in (40, 60, 80) for b in (0.6, 0.7)}
    assert plan.runs[-1].parameters == {}
    assert len({r.id for r in plan.runs}) == len(plan.runs)


def test_zip_count_pairs_values(tmp_path):
    plan = plan_campaign(write(tmp_path, """\
        name: t
        cases:
          - name: a
            sweep:
              mode: zip
              parameters:
                initial_speed_kmh: [40, 60, 80]
                surface: [dry, wet, snow]
        """))
    assert [(r.scenario.initial_speed_kmh, r.scenario.surface) for r in plan.runs] == [
        (40.0, "dry"), (60.0, "wet"), (80.0, "snow")]


def test_precedence_defaults_case_sweep(tmp_path):
    plan = plan_campaign(write(tmp_path, """\
        name: t
        vehicle_overrides: {brakes.balance_front: 0.6, chassis.mass_kg: 250}
        defaults: {surface: wet, initial_speed_kmh: 50, abs: true}
        cases:
          - name: a
            initial_speed_kmh: 70
            vehicle_overrides: {brakes.balance_front: 0.65}
            sweep: {mode: zip, parameters: {surface: [dry], chassis.mass_kg: [300]}}
          - name: b
        """))
    a, b = plan.runs
    assert (a.scenario.surface, a.scenario.initial_speed_kmh, a.scenario.abs) == ("dry", 70.0, True)
    assert (a.vehicle.brakes.balance_front, a.vehicle.chassis.mass_kg) == (0.65, 300.0)
    assert (b.scenario.surface, b.scenario.initial_speed_kmh, b.scenario.abs) == ("wet", 50.0, True)
    assert (b.vehicle.brakes.balance_front, b.vehicle.chassis.mass_kg) == (0.6, 250.0)
    # what a case does not set keeps the Scenario default
    assert b.scenario.grade_pct == Scenario().grade_pct


def test_vehicle_file_is_relative_to_the_campaign_file(tmp_path):
    (tmp_path / "cars").mkdir()
    heavier = VEHICLE_DATA.read_text().replace("mass_kg: {value: 277.0", "mass_kg: {value: 290.0")
    (tmp_path / "cars" / "mine.yaml").write_text(heavier)
    (tmp_path / "plans").mkdir()
    plan = plan_campaign(write(tmp_path / "plans", """\
        name: t
        vehicle: ../cars/mine.yaml
        cases: [{name: a}]
        """))
    assert plan.runs[0].vehicle.chassis.mass_kg == 290.0


def test_derived_seeds_are_deterministic_and_shared_across_sweep_points(tmp_path):
    text = """\
        name: t
        seed: 5
        cases:
          - name: a
            repeats: 3
            sweep: {mode: product, parameters: {initial_speed_kmh: [40, 60]}}
          - name: b
            repeats: 3
        """
    first = plan_campaign(write(tmp_path, text, "one.yaml"))
    second = plan_campaign(write(tmp_path, text, "two.yaml"))
    assert [r.seed for r in first.runs] == [r.seed for r in second.runs]
    a = [r for r in first.runs if r.case == "a"]
    b = [r for r in first.runs if r.case == "b"]
    # repeats differ; sweep points share the seed of a repeat (common random numbers)
    assert len({r.seed for r in a[:3]}) == 3
    assert [r.seed for r in a[:3]] == [r.seed for r in a[3:]]
    assert [r.seed for r in a[:3]] == [derive_seed(5, "a", k) for k in range(3)]
    # another case, another base seed: other seeds
    assert not {r.seed for r in a} & {r.seed for r in b}
    reseeded = plan_campaign(write(tmp_path, text.replace("seed: 5", "seed: 6"), "three.yaml"))
    assert not {r.seed for r in reseeded.runs} & {r.seed for r in first.runs}


def test_run_id_is_pinned_and_depends_only_on_what_determines_the_run(tmp_path):
    run = plan_campaign(write(tmp_path, PINNED)).runs[0]
    assert (run.id, run.seed) == (PINNED_ID, PINNED_SEED), "run ids changed: see the comment at PINNED_ID"
    assert run.id == run_id(load_vehicle("fenice"), Scenario(manoeuvre="ebs", initial_speed_kmh=40, surface="dry"),
                            PINNED_SEED)

    # same values written differently (comments, order, defaults spelled out, another file): same id
    same = plan_campaign(write(tmp_path, """\
        # the same run
        seed: 11
        name: pin-renamed
        description: the campaign name and description are not part of a run
        defaults: {surface: dry}
        cases:
          - initial_speed_kmh: 40.0
            name: ebs_dry
            grade_pct: 0
            vehicle_overrides: {brakes.balance_front: 0.74}
        """, "same.yaml")).runs[0]
    assert same.id == PINNED_ID

    def changed(old: str, new: str) -> str:
        return plan_campaign(write(tmp_path, PINNED.replace(old, new), "changed.yaml")).runs[0].id

    ids = {
        changed("initial_speed_kmh: 40", "initial_speed_kmh: 41"),
        changed("surface: dry", "surface: wet"),
        changed("seed: 11", "seed: 12"),
        changed("- name: ebs_dry", "- name: ebs_dry_2"),  # the case name seeds the noise
        changed("surface: dry", "surface: dry\n    vehicle_overrides: {brakes.balance_front: 0.7}"),
    }
    assert len(ids) == 5 and PINNED_ID not in ids


def test_spreads_follow_their_distributions(tmp_path):
    plan = plan_campaign(write(tmp_path, """\
        name: t
        cases:
          - name: a
            initial_speed_kmh: 60
            repeats: 400
            spread:
              initial_speed_kmh: {normal_std: 2.0}
              brakes.pad_friction: {uniform: [0.38, 0.46]}
        """))
    speeds = np.array([r.scenario.initial_speed_kmh for r in plan.runs])
    pads = np.array([r.vehicle.brakes.pad_friction for r in plan.runs])
    assert [r.parameters["initial_speed_kmh"] for r in plan.runs] == speeds.tolist()
    n = len(speeds)
    assert abs(speeds.mean() - 60.0) < 4 * 2.0 / np.sqrt(n)
    assert 0.85 < speeds.std(ddof=1) / 2.0 < 1.15
    assert pads.min() >= 0.38 and pads.max() <= 0.46
    assert abs(pads.mean() - 0.42) < 4 * (0.08 / np.sqrt(12)) / np.sqrt(n)
    # each parameter has its own stream: the two draws are uncorrelated
    assert abs(np.corrcoef(speeds, pads)[0, 1]) < 4 / np.sqrt(n)


def test_a_spread_of_a_vehicle_parameter_uses_the_overridden_nominal(tmp_path):
    plan = plan_campaign(write(tmp_path, """\
        name: t
        vehicle_overrides: {chassis.mass_kg: 300}
        cases:
          - name: a
            repeats: 50
            spread: {chassis.mass_kg: {normal_std: 5.0}}
        """))
    masses = np.array([r.vehicle.chassis.mass_kg for r in plan.runs])
    assert abs(masses.mean() - 300.0) < 4 * 5.0 / np.sqrt(50)


# The bundled campaigns expanded by the eager expander of brakelab 0.2.0 (before plans were
# built on demand): sha256 of every run's case, parameters, seed, vehicle, scenario and
# criteria, in plan order. It changes with the FENICE data or the schemas, like PINNED_ID.
BUNDLED_RUNS = 1091
BUNDLED_DIGEST = "18259680e68661df576565f90cc689f31c236ba4ea6fb3801e5b76d8324c684a"


def _run_digest(files) -> tuple[int, str]:
    import hashlib
    import json

    digest, n = hashlib.sha256(), 0
    for f in files:
        for r in plan_campaign(f).runs:
            n += 1
            digest.update(json.dumps([f.stem, r.case, r.parameters, r.seed, r.vehicle.model_dump(mode="json"),
                                      r.scenario.model_dump(mode="json"),
                                      {k: c.model_dump(mode="json") for k, c in r.criteria.items()}],
                                     sort_keys=True).encode())
    return n, digest.hexdigest()


def test_plans_built_on_demand_give_the_runs_of_the_eager_expansion_in_order():
    bundled = sorted((VEHICLE_DATA.parents[2] / "campaigns").glob("*.yaml"))
    assert _run_digest(bundled) == (BUNDLED_RUNS, BUNDLED_DIGEST)


def test_a_run_built_again_is_the_run_expanded_and_keeps_its_id(tmp_path):
    from brakelab.campaign.expand import RunList, RunRef, RunSpec

    plan = plan_campaign(write(tmp_path, """\
        name: mc
        seed: 4
        defaults: {manoeuvre: ebs}
        cases:
          - name: a
            repeats: 300
            spread:
              brakes.pad_friction: {normal_std: 0.02}
              initial_speed_kmh: {uniform: [38, 42]}
          - name: b
            surface: wet
            sweep: {mode: product, parameters: {initial_speed_kmh: [40, 50]}}
            repeats: 2
        """))
    assert isinstance(plan.runs, RunList) and len(plan.runs) == 304
    assert all(isinstance(r, RunRef) for r in plan.refs)  # compact: no vehicle, no scenario
    forward = list(plan.runs)
    assert all(isinstance(r, RunSpec) for r in forward)
    # any order of access (the vehicle cache holds 256) gives the same runs, with the ids of the plan
    backward = [plan.runs[k] for k in reversed(range(len(plan.runs)))][::-1]
    assert forward == backward
    assert [r.id for r in forward] == [ref.id for ref in plan.refs]
    assert all(run_id(r.vehicle, r.scenario, r.seed) == r.id for r in forward)
    assert [r.parameters for r in forward] == [ref.parameters for ref in plan.refs]
    assert len({r.vehicle.brakes.pad_friction for r in forward[:300]}) == 300  # each run its own vehicle
    assert plan.runs[1:3] == forward[1:3] and len(plan.runs[:1]) == 1
    # the runs of a case share their criteria
    assert plan.refs[0].criteria is plan.refs[299].criteria


def test_a_vehicle_validated_by_its_changed_sections_is_the_vehicle_validated_whole(tmp_path):
    """The expander validates only the sections an override touched (the others are the base
    vehicle's, validated once): the same vehicle, the same JSON, as validating the values whole."""
    from brakelab.campaign.expand import _Expander, _vehicle_json, load_campaign
    from brakelab.vehicle.model import Vehicle

    campaign, source = load_campaign(write(tmp_path, """\
        name: sections
        seed: 2
        vehicle_overrides: {chassis.mass_kg: 255}
        defaults: {manoeuvre: ebs}
        cases:
          - name: a
            sweep: {mode: product, parameters: {brakes.balance_front: [0.6, 0.7]}}
            repeats: 3
            spread: {brakes.pad_friction: {normal_std: 0.02}, initial_speed_kmh: {uniform: [38, 42]}}
        """))
    expander = _Expander(campaign, source)
    for k in range(2):
        for repeat in range(3):
            run = expander.run(0, k, repeat)
            _, values = expander.vehicle({"chassis.mass_kg": 255, "brakes.balance_front": run.parameters[
                "brakes.balance_front"], "brakes.pad_friction": run.parameters["brakes.pad_friction"]}, {}, ())
            whole = Vehicle.model_validate(values)
            assert run.vehicle == whole and run.vehicle.model_dump() == whole.model_dump()
            assert expander.vehicle_json(run.vehicle) == _vehicle_json(whole)
            assert run.vehicle.accumulator is expander.base_vehicle.accumulator  # not touched: shared
            assert run.vehicle.brakes is not expander.base_vehicle.brakes
            assert run.vehicle.brakes.pad_friction == run.parameters["brakes.pad_friction"]
            again = expander.run(0, k, repeat, check=False, known=run)  # seed and draws taken, not drawn
            assert again == run
