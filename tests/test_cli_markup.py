"""Square brackets in user text survive the CLI: rich markup is escaped wherever a message
echoes a file name, a key, a value or an error text (issue 10 finding 8; issue 12: ``--help``
kept ``[km/h]``)."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from brakelab.cli.main import app

runner = CliRunner()


def test_a_log_named_with_brackets_keeps_its_name(tmp_path):
    log = tmp_path / "run[red].mcap"
    log.write_bytes(b"not an mcap file at all")
    result = runner.invoke(app, ["analyse", str(log)])
    assert result.exit_code == 2, result.output
    assert "run[red].mcap" in result.output
    result = runner.invoke(app, ["inspect", str(log)])
    assert result.exit_code == 2, result.output
    assert "run[red].mcap" in result.output


def test_a_bracketed_error_message_keeps_its_text(tmp_path):
    path = tmp_path / "c[bold].yaml"
    path.write_text("name: t\ncases:\n  - name: a\n    spread: {grade_pct: {uniform: [5, 1]}}\n")
    result = runner.invoke(app, ["campaign", "validate", str(path)])
    assert result.exit_code == 2
    assert f"{path}:4:" in result.output
    assert "uniform needs [low, high] with low < high, got [5.0, 1.0]" in result.output


def test_names_with_brackets_in_validate_and_show(tmp_path):
    path = tmp_path / "c[red].yaml"
    path.write_text("name: '[b]t[/b]'\ncases:\n  - name: 'stop[red]'\n    initial_speed_kmh: 30\n")
    result = runner.invoke(app, ["campaign", "validate", str(path)])
    assert result.exit_code == 0, result.output
    assert f"{path}: valid, 1 runs" in result.output
    assert "stop[red]: 1" in result.output
    shown = runner.invoke(app, ["campaign", "show", str(path)], terminal_width=300)
    assert shown.exit_code == 0, shown.output
    assert "[b]t[/b]: 1 runs" in shown.output and "stop[red]" in shown.output


def test_help_keeps_units_in_brackets():
    result = runner.invoke(app, ["simulate", "--help"], terminal_width=200)
    assert result.exit_code == 0
    assert "[km/h]" in result.output and "[m/s^2]" in result.output
    assert "Initial speed [km/h]" in result.output
