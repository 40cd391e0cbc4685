"""CLI of issue 2: brakelab simulate and brakelab vehicle show; vehicle file validation."""

from __future__ import annotations

import pytest
import yaml
from typer.testing import CliRunner

from brakelab.cli.main import app
from brakelab.errors import BrakelabInputError
from brakelab.io.log_reader import read_log
from brakelab.io.vehicle_file import load_vehicle, read_vehicle_raw

runner = CliRunner()


def test_simulate_writes_a_log_and_prints_truth(tmp_path):
    out = tmp_path / "run.mcap"
    res = runner.invoke(app, ["simulate", "--vehicle", "fenice", "--speed-kmh", "80", "--surface", "dry",
                              "--manoeuvre", "ebs", "--strategy", "friction", "--seed", "1", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "stopping distance" in res.output and "FL, FR, RL, RR" in res.output
    log = read_log(out)
    assert log.source == "brakelab"
    assert log.metadata["seed"] in (1, "1")
    assert log.has("wheel_speed_fl_radps") and log.has("brake_pressure_front_pa")


def test_simulate_does_not_overwrite_without_force(tmp_path):
    out = tmp_path / "run.mcap"
    out.write_bytes(b"precious")
    res = runner.invoke(app, ["simulate", "--out", str(out)])
    assert res.exit_code == 2
    assert "--force" in res.output
    assert out.read_bytes() == b"precious"


@pytest.mark.parametrize("args, message", [
    (["--surface", "dyr"], "did you mean 'dry'"),
    (["--manoeuvre", "brake"], "manoeuvre"),
    (["--strategy", "regen"], "strategy"),
    (["--speed-kmh", "-5"], "initial_speed_kmh"),
    (["--set", "brakes.balanse_front=0.6"], "did you mean 'balance_front'"),
])
def test_simulate_bad_input_exits_2_with_the_field_named(tmp_path, args, message):
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path / "x.mcap"), *args])
    assert res.exit_code == 2
    assert message in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "x.mcap").exists()


def test_speed_above_the_top_speed_is_refused_naming_it(tmp_path):
    out = tmp_path / "x.mcap"
    res = runner.invoke(app, ["simulate", "--speed-kmh", "120", "--out", str(out)])
    assert res.exit_code == 2
    assert "initial_speed_kmh" in res.output and "110.5 km/h" in res.output and "6500 rpm" in res.output
    assert not out.exists()
    # the limit is the car's: a longer gear reaches 120 km/h (6500 rpm / 4 x 0.203 m = 124.3 km/h)
    res = runner.invoke(app, ["simulate", "--speed-kmh", "120", "--set", "motor.reduction_ratio=4.0", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "ebs from 120 km/h" in res.output


def test_campaign_validate_refuses_impossible_scenarios(tmp_path):
    for case, field in (("{name: fast, manoeuvre: ebs, initial_speed_kmh: 115}", "initial_speed_kmh"),
                        ("{name: fade, stops: 3, release_speed_kmh: 20, tractive_system_on: false}", "tractive_system_on"),
                        ("{name: fade, stops: 3, release_speed_kmh: 20, drive_accel_mps2: 12}", "drive_accel_mps2")):
        path = tmp_path / "c.yaml"
        path.write_text(f"name: c\nvehicle: fenice\ncases:\n  - {case}\n")
        res = runner.invoke(app, ["campaign", "validate", str(path)])
        assert res.exit_code == 2, res.output
        assert f"cases.0.{field}" in res.output and "Traceback" not in res.output


def test_vehicle_show_prints_values_units_and_sources():
    res = runner.invoke(app, ["vehicle", "show", "fenice"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "brakes.balance_front" in res.output and "0.74" in res.output
    assert "brakes.max_torque_rear_nm" in res.output and "260" in res.output and "N m" in res.output


def _own_vehicle(tmp_path, edit):
    values, _, _ = read_vehicle_raw("fenice")
    edit(values)
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(values))
    return path


def test_own_vehicle_file_loads(tmp_path):
    path = _own_vehicle(tmp_path, lambda v: v["chassis"].update(mass_kg=250.0))
    assert load_vehicle(path).chassis.mass_kg == 250.0


@pytest.mark.parametrize("edit, pattern", [
    (lambda v: v["chassis"].update(mass_kg=-1.0), r"car\.yaml: chassis\.mass_kg: .*greater than 0"),
    (lambda v: v["brakes"].update(balance_front=1.2), r"brakes\.balance_front: .*less than or equal to 1"),
    (lambda v: v["brakes"].update(balanse_front=0.7), r"brakes\.balanse_front: unknown key; did you mean 'balance_front'"),
    (lambda v: v["chassis"].update(cg_to_front_axle_m=2.0), r"chassis: cg_to_front_axle_m .* must be less than wheelbase_m"),
    (lambda v: v.pop("tyre"), r"tyre: required key is missing"),
    # a misspelt required key: the unknown key (with its suggestion) is reported, not the missing one
    (lambda v: v["chassis"].update(mas_kg=v["chassis"].pop("mass_kg")),
     r"chassis\.mas_kg: unknown key; did you mean 'mass_kg'"),
])
def test_invalid_vehicle_values_are_rejected_with_the_field(tmp_path, edit, pattern):
    path = _own_vehicle(tmp_path, edit)
    with pytest.raises(BrakelabInputError, match=pattern):
        load_vehicle(path)


def test_vehicle_show_of_a_bad_file_exits_2(tmp_path):
    path = _own_vehicle(tmp_path, lambda v: v["chassis"].update(mass_kg=-1.0))
    res = runner.invoke(app, ["vehicle", "show", str(path)])
    assert res.exit_code == 2 and "chassis.mass_kg" in res.output
