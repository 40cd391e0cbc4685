"""CLI habits (issue 12): choices from enums, the same output options everywhere, units in
tables and --help, warnings on stderr, untruncated vehicle keys, bundled campaigns by name."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import get_args

import pytest
from typer.testing import CliRunner

from brakelab.cli import choices
from brakelab.cli.main import app
from brakelab.physics.tyre import SURFACE_ALIASES, SURFACES
from brakelab.simulation.scenario import Manoeuvre, Strategy

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "sample_logs" / "quick_ebs_dry_40kmh.mcap"
runner = CliRunner()


def _env(**extra: str) -> dict[str, str]:
    """The environment of a piped brakelab, outside CI (whose plain output is tested as well)."""
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "COLUMNS")}
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


def test_choice_enums_match_the_library():
    assert [m.value for m in choices.Manoeuvre] == list(get_args(Manoeuvre))
    assert [s.value for s in choices.Strategy] == list(get_args(Strategy))
    assert {s.value for s in choices.Surface} == set(SURFACE_ALIASES) | set(SURFACES)


def test_choices_are_listed_and_case_insensitive(tmp_path):
    help_text = runner.invoke(app, ["simulate", "--help"], env={"COLUMNS": "200"}).output
    assert "ebs|demand|pedal|coast" in help_text and "one-pedal" in help_text and "[km/h]" in help_text
    res = runner.invoke(app, ["simulate", "--manoeuvre", "EBS", "--surface", "Wet", "--speed-kmh", "30",
                              "--out", str(tmp_path / "a.mcap")])
    assert res.exit_code == 0, res.output
    bad = runner.invoke(app, ["simulate", "--manoeuvre", "brake", "--out", str(tmp_path / "b.mcap")])
    assert bad.exit_code == 2 and "ebs" in bad.output and not (tmp_path / "b.mcap").exists()


def test_inspect_and_analyse_take_the_same_format_option():
    a = runner.invoke(app, ["inspect", str(SAMPLE), "--format", "json"])
    b = runner.invoke(app, ["analyse", str(SAMPLE), "--format", "JSON"])
    assert a.exit_code == 0 and b.exit_code == 0, a.output + b.output
    assert SAMPLE.name in json.dumps(json.loads(a.stdout)["log"])
    assert json.loads(b.stdout)["events"]
    legacy = runner.invoke(app, ["inspect", str(SAMPLE), "--json"])  # the old spelling still works
    assert json.loads(legacy.stdout) == json.loads(a.stdout)


def test_analyse_table_has_units_and_no_box_when_piped():
    out = subprocess.run([sys.executable, "-m", "brakelab.cli.main", "analyse", str(SAMPLE)], capture_output=True,
                         text=True, check=True, env=_env(COLUMNS="")).stdout
    line = next(x for x in out.splitlines() if x.strip().startswith("stopping_distance_m"))
    assert line.split()[1] == "m"
    assert next(x for x in out.splitlines() if "mean_decel_mps2" in x).split()[1] == "m/s^2"
    assert not any(c in out for c in "│╭─┃━")  # plain columns, nothing wraps at 80


def test_warnings_go_to_stderr(tmp_path):
    from brakelab.api import simulate_to_log

    _r, path = simulate_to_log(scenario={"initial_speed_kmh": 40.0}, seed=2, out=tmp_path / "v.mcap",
                               overrides={"brakes.balance_front": "0.7"})
    res = subprocess.run([sys.executable, "-m", "brakelab.cli.main", "analyse", str(path), "--vehicle", "fenice"],
                         capture_output=True, text=True, env=_env())
    assert res.returncode == 0, res.stderr
    assert "warning:" in res.stderr and "warning:" not in res.stdout


def test_vehicle_show_never_truncates_and_credits_overrides():
    out = subprocess.run([sys.executable, "-m", "brakelab.cli.main", "vehicle", "show", "--set",
                          "brakes.balance_front=0.7"], capture_output=True, text=True, check=True,
                         env=_env(COLUMNS="80")).stdout
    assert "accumulator.thermal.r0_activation_temperature_k" in out
    row = next(x for x in out.splitlines() if x.split() and x.split()[0] == "brakes.balance_front")
    assert "0.7" in row and "--set" in row


def test_bundled_campaigns_by_name_from_any_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["campaign", "validate", "quick"])
    assert res.exit_code == 0 and "4 runs" in res.output
    bad = runner.invoke(app, ["campaign", "validate", "quik"])
    assert bad.exit_code == 2 and "did you mean 'quick'" in bad.output


@pytest.mark.parametrize("cmd", [["--help"], ["simulate", "--help"], ["analyse", "--help"]])
def test_help_keeps_units_and_brackets(cmd):
    res = runner.invoke(app, cmd, env={"COLUMNS": "200"})
    assert res.exit_code == 0
    if cmd != ["--help"]:
        assert "[" in res.output


def test_a_directory_of_logs_is_many_logs_and_a_rosbag2_directory_one(tmp_path, shared_data):
    import shutil

    folder = tmp_path / "logs"
    (folder / "day2").mkdir(parents=True)
    for k, name in enumerate(sorted((REPO / "sample_logs").glob("*.mcap"))[:3]):
        shutil.copy(name, (folder if k < 2 else folder / "day2") / name.name)
    bag = shared_data / "rosbag2" / "rosbag2_tests" / "resources" / "mcap" / "cdr_test"
    shutil.copytree(bag, folder / "bag")
    res = runner.invoke(app, ["inspect", str(folder), "--format", "json"])
    docs = [json.loads(line) for line in res.stdout.splitlines() if line.strip()]
    assert len(docs) == 4  # three separate logs and the bag as one, never merged
    ana = runner.invoke(app, ["analyse", str(folder), "--format", "json"])
    per_log = [json.loads(line) for line in ana.stdout.splitlines() if line.strip()]
    assert len([d for d in per_log if d.get("events")]) == 3
    assert "Traceback" not in ana.output
    empty = tmp_path / "empty"
    empty.mkdir()
    res = runner.invoke(app, ["analyse", str(empty)])
    assert res.exit_code == 2 and "no logs in this directory" in res.output


def test_campaign_list_names_every_bundled_campaign():
    from brakelab.io.bundled_campaigns import bundled_campaign_paths

    res = runner.invoke(app, ["campaign", "list"], env={"COLUMNS": "300"})
    assert res.exit_code == 0
    names = list(bundled_campaign_paths())
    assert {"quick", "fs_ebs_test", "fs_ebs_monte_carlo"} <= set(names)
    assert all(n in res.output for n in names)


def test_names_are_printed_as_written(tmp_path):
    """A ":name:" in a file name is not turned into an emoji (rich's emoji codes are off)."""
    log = tmp_path / ":fire:.mcap"
    log.write_bytes(SAMPLE.read_bytes())
    run = subprocess.run([sys.executable, "-m", "brakelab.cli.main", "analyse", str(log)], capture_output=True,
                         text=True, env=_env())
    assert run.returncode == 0, run.stderr
    assert f"log: {log}" in run.stdout


def test_the_command_imports_only_the_named_command_but_the_library_gets_all():
    """`brakelab analyse` registers (and imports) only the analyse command; `app` imported by a
    script whose own arguments look like a command still has every command (issue 12: start-up)."""
    probe = ("import sys, json; sys.argv = {argv!r}; from brakelab.cli.main import app; import typer.main; "
             "print(json.dumps(sorted(c.name for c in typer.main.get_command(app).commands.values())))")
    every = {"simulate", "vehicle", "run", "campaign", "inspect", "analyse", "report", "design", "accumulator"}
    for argv, expected in ((["/venv/bin/brakelab", "analyse", "x.mcap"], {"analyse"}),
                           (["brakelab-script.py", "run", "quick"], {"run", "campaign"}),
                           (["my_script.py", "run", "quick"], every),
                           (["/venv/bin/brakelab", "--help"], every),
                           (["/venv/bin/brakelab", "analyze"], every)):
        out = subprocess.run([sys.executable, "-c", probe.format(argv=argv)], capture_output=True, text=True,
                             env=_env(), check=True).stdout
        assert set(json.loads(out)) == expected, argv
