"""``brakelab analyse``: output formats, files in --out, criteria and exit codes."""

from __future__ import annotations

import csv
import io
import json

import pytest
from typer.testing import CliRunner

from brakelab.analysis.metrics import METRIC_NAMES
from brakelab.api import write_run_log
from brakelab.cli.main import app
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario

runner = CliRunner()


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    veh = load_vehicle("fenice")
    ebs = write_run_log(simulate(veh, Scenario(initial_speed_kmh=40.0), seed=11), folder / "ebs.mcap")
    wet = write_run_log(simulate(veh, Scenario(initial_speed_kmh=40.0, surface="wet"), seed=12), folder / "wet.mcap")
    return ebs, wet


def _criteria(tmp_path, text: str):
    path = tmp_path / "criteria.yaml"
    path.write_text(text)
    return str(path)


def test_table(logs):
    result = runner.invoke(app, ["analyse", str(logs[0])])
    assert result.exit_code == 0, result.output
    assert "stopping_distance_m" in result.output and "event 0 (ebs" in result.output


def test_json_prints_one_object_per_log(logs):
    result = runner.invoke(app, ["analyse", str(logs[0]), str(logs[1]), "--format", "json"])
    assert result.exit_code == 0, result.output
    docs = [json.loads(line) for line in result.stdout.splitlines()]
    assert [d["log"]["path"] for d in docs] == [str(p) for p in logs]
    for d in docs:
        assert set(d) >= {"brakelab_version", "log", "events"} and len(d["log"]["sha256"]) == 64
        (event,) = d["events"]
        assert set(METRIC_NAMES) <= set(event)
    assert docs[0]["events"][0]["stopping_distance_m"] < docs[1]["events"][0]["stopping_distance_m"]  # dry stops shorter


def test_csv_has_a_row_per_event(logs):
    result = runner.invoke(app, ["analyse", str(logs[0]), str(logs[1]), "--format", "csv"])
    assert result.exit_code == 0
    rows = list(csv.DictReader(io.StringIO(result.stdout)))
    assert len(rows) == 2 and float(rows[0]["mfdd_mps2"]) > 10.0


def test_out_writes_files_once_and_never_over_them(logs, tmp_path):
    out = tmp_path / "out"
    first = runner.invoke(app, ["analyse", str(logs[0]), "--out", str(out), "--format", "json"])
    assert first.exit_code == 0, first.output
    names = sorted(p.name for p in out.iterdir())
    assert names == ["ebs.analysis.json", "ebs.event0.csv", "ebs.event0.speed.csv", "ebs.metrics.csv"]
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    doc = json.loads(before["ebs.analysis.json"])
    assert doc["events"][0]["unavailable"] == {} or isinstance(doc["events"][0]["unavailable"], dict)
    series = list(csv.DictReader(io.StringIO(before["ebs.event0.csv"].decode())))
    assert {"t_s", "v_est_mps", "a_est_mps2", "slip_fl", "wheel_speed_fl_radps", "fx_front_n"} <= set(series[0])
    again = runner.invoke(app, ["analyse", str(logs[0]), "--out", str(out)])
    assert again.exit_code == 2 and "exists already" in again.output
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    forced = runner.invoke(app, ["analyse", str(logs[0]), "--out", str(out), "--force"])
    assert forced.exit_code == 0
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # same inputs, same bytes


def test_criteria_decide_the_exit_code(logs, tmp_path):
    good = _criteria(tmp_path, "criteria:\n  reaction_time_s: {max: 0.2, source: FSAE DT.3.2.5}\n  stopped: true\n")
    result = runner.invoke(app, ["analyse", str(logs[0]), "--criteria", good])
    assert result.exit_code == 0, result.output
    assert "pass reaction_time_s <= 0.2 (FSAE DT.3.2.5)" in result.output
    bad = _criteria(tmp_path, "mean_decel_mps2: {min: 30}\n")
    result = runner.invoke(app, ["analyse", str(logs[0]), "--criteria", bad, "--format", "json"])
    assert result.exit_code == 1
    doc = json.loads(result.stdout)
    assert doc["criteria_passed"] is False and doc["events"][0]["criteria"][0]["status"] == "fail"


@pytest.mark.parametrize("text, words", [
    ("stoping_distance_m: {max: 10}\n", "did you mean 'stopping_distance_m'"),
    ("stopping_distance_m: {min: 10, max: 5}\n", "stopping_distance_m"),
    ("stopping_distance_m: {maximum: 5}\n", "unknown key"),
    ("- 1\n- 2\n", "mapping"),
])
def test_a_bad_criteria_file_exits_2_naming_the_problem(logs, tmp_path, text, words):
    result = runner.invoke(app, ["analyse", str(logs[0]), "--criteria", _criteria(tmp_path, text)])
    assert result.exit_code == 2
    assert words in result.output and "criteria.yaml" in result.output
    assert "Traceback" not in result.output


def test_bad_input_exits_2_without_traceback(logs, tmp_path):
    junk = tmp_path / "notes.mcap"
    junk.write_text("time,speed\n0,1\n")
    result = runner.invoke(app, ["analyse", str(junk)])
    assert result.exit_code == 2 and "error" in result.output and "Traceback" not in result.output
    result = runner.invoke(app, ["analyse", str(logs[0]), "--format", "jsn"])
    assert result.exit_code == 2 and "did you mean 'json'" in result.output
    result = runner.invoke(app, ["analyse", str(logs[0]), "--vehicle", "fenica"])
    assert result.exit_code == 2 and "did you mean 'fenice'" in result.output


def test_a_log_with_no_quantity_exits_2_and_says_what_is_missing(shared_data):
    """Nothing of the mapping in the log: exit 2 (an empty list of events would read as a pass
    in CI), naming the mapping and the log's topics."""
    path = next((shared_data / "mcap-conformance").rglob("*.mcap"))
    result = runner.invoke(app, ["analyse", str(path)])
    assert result.exit_code == 2, result.output
    assert "no quantity found to analyse with the mapping <built-in brakelab>" in result.output
    assert "Traceback" not in result.output
