"""``brakelab run``, ``brakelab campaign validate|show``: exit codes and what they print."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

from typer.testing import CliRunner

from brakelab.campaign.expand import plan_campaign
from brakelab.cli.main import app

REPO = Path(__file__).resolve().parents[1]
runner = CliRunner()

TINY = """\
    name: tiny
    seed: 9
    defaults: {manoeuvre: ebs, trigger_time_s: 0.1, hold_time_s: 0.1}
    cases:
      - name: stop
        sweep: {mode: product, parameters: {initial_speed_kmh: [20, 25], surface: [dry, wet]}}
    """


def tiny(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(textwrap.dedent(TINY))
    return path


def test_validate_prints_the_run_count_per_case():
    result = runner.invoke(app, ["campaign", "validate", str(REPO / "brakelab" / "campaigns" / "fs_ebs_test.yaml")])
    assert result.exit_code == 0, result.output
    assert "valid, 6 runs" in result.output
    assert "dry: 3" in result.output and "wet: 1" in result.output and "single_failure: 2" in result.output


def test_validate_a_bad_file_exits_2_with_file_line_and_no_traceback(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: t\ncases:\n  - name: a\n    surfce: wet\n")
    result = runner.invoke(app, ["campaign", "validate", str(path)])
    assert result.exit_code == 2
    assert f"{path}:4:5: cases.0.surfce: unknown key; did you mean 'surface'?" in result.output
    assert "Traceback" not in result.output


def test_show_lists_every_run_id(tmp_path):
    path = tiny(tmp_path)
    result = runner.invoke(app, ["campaign", "show", str(path)])
    assert result.exit_code == 0, result.output
    for run in plan_campaign(path).runs:
        assert run.id in result.output


def test_run_then_refuse_then_resume(tmp_path):
    path, out = tiny(tmp_path), tmp_path / "out"
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "--jobs", "1", "--quiet", "--no-report"])
    assert result.exit_code == 0, result.output
    assert "tiny: 4 done, 0 failed (4 simulated, 0 kept from before)" in result.output
    assert json.loads((out / "manifest.json").read_text())["counts"]["done"] == 4

    again = runner.invoke(app, ["run", str(path), "--out", str(out), "--jobs", "1", "--quiet", "--no-report"])
    assert again.exit_code == 2
    assert "the output directory is not empty; nothing was written" in again.output

    resumed = runner.invoke(app, ["run", str(path), "--out", str(out), "--resume", "--jobs", "1", "--no-report"])
    assert resumed.exit_code == 0, resumed.output
    assert "(0 simulated, 4 kept from before)" in resumed.output


def test_a_failed_run_exits_1_and_names_the_run(tmp_path):
    path, out = tiny(tmp_path), tmp_path / "out"
    first = runner.invoke(app, ["run", str(path), "--out", str(out), "--jobs", "1", "--quiet", "--no-report"])
    assert first.exit_code == 0
    victim = plan_campaign(path).runs[1].id
    (out / "runs" / f"{victim}.mcap").unlink()
    (out / "runs" / f"{victim}.mcap").mkdir()  # the log cannot be written
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "--resume", "--jobs", "1", "--quiet",
                                 "--no-report"])
    assert result.exit_code == 1
    assert "3 done, 1 failed" in result.output
    assert f"failed {victim} (stop): IsADirectoryError" in result.output


def test_bad_options_exit_2(tmp_path):
    path, out = tiny(tmp_path), tmp_path / "out"
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "--jobs", "0"])
    assert result.exit_code == 2 and "the number of jobs must be at least 1" in result.output
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "--resume", "--force"])
    assert result.exit_code == 2 and "--resume and --force exclude each other" in result.output
    result = runner.invoke(app, ["run", str(tmp_path / "missing.yaml"), "--out", str(out)])
    assert result.exit_code == 2 and "no such campaign file" in result.output
    assert not out.exists(), "nothing is written for bad input"
