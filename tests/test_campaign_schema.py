"""Campaign files: schema errors name file, line and key; names are checked; bundled files are valid."""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import pytest

from brakelab.campaign.expand import load_campaign, plan_campaign
from brakelab.errors import BrakelabInputError
from brakelab.io.campaign_file import read_campaign_file

CAMPAIGNS = Path(__file__).resolve().parents[1] / "brakelab" / "campaigns"
BUNDLED = ("fs_ebs_test", "fs_brake_test", "brake_balance_sweep", "regen_strategies", "brake_fade", "quick")


def write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def raises_at(path: Path, line: int, rest: str, column: int | None = None):
    """pytest.raises pinned to the whole message: '<file>:<line>:<column>: <rest>' (any column
    unless given)."""
    col = r"\d+" if column is None else str(column)
    return pytest.raises(BrakelabInputError, match="^" + re.escape(f"{path}:{line}:") + col + re.escape(f": {rest}") + "$")


def test_misspelt_key_names_file_line_and_suggests(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            manoeuvre: ebs
            initial_sped_kmh: 40
        """)
    with raises_at(path, 5, "cases.0.initial_sped_kmh: unknown key; did you mean 'initial_speed_kmh'?"):
        load_campaign(path)


def test_misspelt_top_level_key(tmp_path):
    path = write(tmp_path, """\
        name: t
        vehicle_overides: {brakes.balance_front: 0.7}
        cases: [{name: a}]
        """)
    with raises_at(path, 2, "vehicle_overides: unknown key; did you mean 'vehicle_overrides'?"):
        load_campaign(path)


def test_wrong_type(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            abs: maybe
        """)
    with raises_at(path, 4, "cases.0.abs: Input should be a valid boolean, unable to interpret input"):
        load_campaign(path)


def test_value_out_of_range(tmp_path):
    path = write(tmp_path, """\
        name: t
        defaults:
          surface: wet
        cases:
          - name: a
          - name: b
            initial_speed_kmh: 200
        """)
    with raises_at(path, 7, "cases.1.initial_speed_kmh: Input should be less than or equal to 130 "
                            "(expected <= 130.0, found 200)"):
        load_campaign(path)


def test_swept_value_out_of_range_points_at_the_list_item(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            sweep:
              mode: product
              parameters:
                initial_speed_kmh:
                  - 40
                  - 300
        """)
    with raises_at(path, 9, 'cases.0.sweep.parameters.initial_speed_kmh.1: Input should be less than or equal to 130 '
                            '(in the run with {"initial_speed_kmh": 300}) (expected <= 130.0, found 300)'):
        plan_campaign(path)


def test_unknown_vehicle_override_points_at_the_override(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            vehicle_overrides:
              brakes.balance_frnt: 0.7
        """)
    with raises_at(path, 5, "cases.0.vehicle_overrides.brakes.balance_frnt: unknown vehicle parameter; "
                            "did you mean 'balance_front'?"):
        plan_campaign(path)


def test_vehicle_override_out_of_range(tmp_path):
    path = write(tmp_path, """\
        name: t
        vehicle_overrides: {brakes.balance_front: 1.5}
        cases: [{name: a}]
        """)
    with raises_at(path, 2, "vehicle_overrides.brakes.balance_front: Input should be less than or equal to 1 "
                            "(vehicle parameter brakes.balance_front) (expected <= 1.0, found 1.5)"):
        plan_campaign(path)


def test_unknown_surface_in_a_surface_change(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            surface_changes:
              - {from_x_m: 20, surface: wett}
        """)
    where = f"{path}:5:24: cases.0.surface_changes.0.surface: unknown surface"
    with pytest.raises(BrakelabInputError, match=re.escape(where) + r".*did you mean 'wet'\?"):
        plan_campaign(path)


def test_scenario_consistency_error_points_at_the_field_it_names(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            initial_speed_kmh: 40
            release_speed_kmh: 45
        """)
    with raises_at(path, 5, "cases.0.release_speed_kmh: release_speed_kmh must be below initial_speed_kmh"):
        plan_campaign(path)


def test_unknown_metric_in_criteria(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            criteria:
              stoping_distance_m: {max: 10}
        """)
    with raises_at(path, 5, "cases.0.criteria.stoping_distance_m: unknown metric; did you mean 'stopping_distance_m'?"):
        load_campaign(path)


def test_criterion_needs_a_number(tmp_path):
    path = write(tmp_path, """\
        name: t
        criteria:
          mean_decel_mps2: {min: ten}
        cases: [{name: a}]
        """)
    with raises_at(path, 3, "criteria.mean_decel_mps2.min: Input should be a valid number (found 'ten')"):
        load_campaign(path)


def test_sweep_parameter_that_is_neither_field_nor_vehicle_key(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            sweep:
              mode: zip
              parameters:
                surfce: [dry, wet]
        """)
    with raises_at(path, 7, "cases.0.sweep.parameters.surfce: not a scenario field nor a dotted vehicle key "
                            "(section.key); did you mean 'surface'?"):
        load_campaign(path)


def test_zip_needs_equal_lengths(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            sweep:
              mode: zip
              parameters: {surface: [dry, wet], initial_speed_kmh: [40]}
        """)
    with raises_at(path, 4, "cases.0.sweep: zip needs lists of one length, got {'surface': 2, 'initial_speed_kmh': 1}"):
        load_campaign(path)


def test_sweep_mode_must_be_said(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            sweep: {parameters: {surface: [dry, wet]}}
        """)
    with raises_at(path, 4, "cases.0.sweep.mode: required key is missing"):
        load_campaign(path)


def test_duplicate_case_name(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
          - name: a
            surface: wet
        """)
    with raises_at(path, 4, "cases.1.name: case name 'a' is also used by case 0"):
        load_campaign(path)


def test_duplicate_yaml_key(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            surface: dry
            surface: wet
        """)
    with raises_at(path, 5, "cases.0.surface: key 'surface' given twice (first on line 4)"):
        read_campaign_file(path)


def test_identical_runs_are_rejected(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            sweep: {mode: product, parameters: {initial_speed_kmh: [40, 40.0]}}
        """)
    with raises_at(path, 3, "cases.0: run 2 of case 'a' is identical to run 1 of case 'a' "
                            "(same vehicle, scenario and seed); remove the duplicate"):
        plan_campaign(path)


def test_not_yaml_and_not_a_mapping(tmp_path):
    bad = write(tmp_path, "name: t\ncases: [\n", "bad.yaml")
    with pytest.raises(BrakelabInputError, match=re.escape(f"{bad}:3:1: not valid YAML")):
        read_campaign_file(bad)
    seq = write(tmp_path, "- a\n- b\n", "seq.yaml")
    with pytest.raises(BrakelabInputError, match="a campaign file must be a mapping"):
        read_campaign_file(seq)
    with pytest.raises(BrakelabInputError, match="no such campaign file"):
        read_campaign_file(tmp_path / "missing.yaml")
    with pytest.raises(BrakelabInputError, match="the campaign file is empty"):
        read_campaign_file(write(tmp_path, "# nothing yet\n", "empty.yaml"))


def test_missing_vehicle_file(tmp_path):
    path = write(tmp_path, """\
        name: t
        vehicle: fenise
        cases: [{name: a}]
        """)
    where = f"{path}:2:1: vehicle: no such vehicle file or built-in vehicle"
    with pytest.raises(BrakelabInputError, match=re.escape(where) + r".*did you mean 'fenice'\?"):
        plan_campaign(path)


def test_line_of_falls_back_to_the_enclosing_key(tmp_path):
    path = write(tmp_path, """\
        name: t
        cases:
          - name: a
            demand_profile: [{t_s: 0, value: 0}]
        """)
    source = read_campaign_file(path)
    assert source.line_of(("cases", 0, "demand_profile", 0, "t_s")) == 4
    assert source.line_of(("cases", 0, "no_such_key")) == 3
    assert source.line_of(("nothing",)) == 1  # the document itself


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_campaigns_are_valid(name):
    plan = plan_campaign(CAMPAIGNS / f"{name}.yaml")
    assert plan.campaign.name == name
    assert plan.runs
    assert plan.campaign.description.strip(), "each bundled campaign says what it tests"


def test_docs_list_every_scenario_field_and_case_key():
    from brakelab.campaign.schema import Campaign, Case

    text = (Path(__file__).resolve().parents[1] / "docs" / "campaign-format.md").read_text()
    for name in list(Case.model_fields) + list(Campaign.model_fields):
        assert f"`{name}`" in text, f"docs/campaign-format.md does not document '{name}'"
