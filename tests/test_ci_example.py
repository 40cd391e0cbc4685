"""The GitHub Actions example works from a team's own repository (examples/ci/)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from brakelab.cli.main import app

CI = Path(__file__).resolve().parents[1] / "examples" / "ci"


def workflow(name: str) -> dict:
    # PyYAML reads the key `on` as True (YAML 1.1); take it back
    data = yaml.safe_load((CI / name).read_text())
    data["on"] = data.pop(True, data.get("on"))
    return data


def steps(name: str) -> list[dict]:
    return [s for job in workflow(name)["jobs"].values() for s in job["steps"]]


def brakelab_commands(name: str) -> list[list[str]]:
    out = []
    for step in steps(name):
        for line in step.get("run", "").splitlines():
            line = line.strip()
            if line.startswith("brakelab "):
                out.append(shlex.split(line)[1:])
    return out


def test_installs_a_pinned_brakelab_not_the_repository():
    env = workflow("brakelab.yml")["env"]
    assert re.fullmatch(r"brakelab==\d+\.\d+\.\d+", env["BRAKELAB"])
    runs = " ".join(s.get("run", "") for s in steps("brakelab.yml"))
    assert "pip install" in runs and "-e ." not in runs


def test_every_brakelab_command_and_option_exists():
    commands = brakelab_commands("brakelab.yml")
    assert {c[0] for c in commands} >= {"run", "report"}
    runner = CliRunner()
    for cmd in commands:
        help_text = runner.invoke(app, [cmd[0], "--help"], env={"COLUMNS": "200"}).output
        for word in cmd[1:]:
            if word.startswith("--"):
                assert word.split("=")[0] in help_text, f"brakelab {cmd[0]} has no option {word}"


def test_report_written_once_and_baseline_kept_even_when_main_fails():
    commands = brakelab_commands("brakelab.yml")
    runs = [c for c in commands if c[0] == "run"]
    assert runs and all("--no-report" in c for c in runs)  # the report step writes the summary once
    keep = next(s for s in steps("brakelab.yml") if s.get("with", {}).get("name") == "brakelab-baseline"
                and "upload" in s["uses"])
    assert keep["if"].startswith("always()") and "success" not in keep["if"]


def test_campaign_job_is_read_only_and_publishing_handles_forks():
    assert set(workflow("brakelab.yml")["permissions"].values()) <= {"read"}
    publish = workflow("brakelab-publish.yml")
    assert "workflow_run" in publish["on"]
    assert publish["permissions"]["checks"] == "write" and publish["permissions"]["pull-requests"] == "write"
    assert not any("checkout" in s.get("uses", "") for s in steps("brakelab-publish.yml"))  # runs no PR code


@pytest.mark.parametrize("name", ["brakelab.yml"])
def test_numba_cache_is_kept(name):
    assert "NUMBA_CACHE_DIR" in workflow(name)["env"]
    assert any("actions/cache" in s.get("uses", "") for s in steps(name))
