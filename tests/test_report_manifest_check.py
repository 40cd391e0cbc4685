"""``brakelab report`` checks its inputs (issue 10 item 7): the manifest against a schema, log
paths inside DIR, a log's sha256 against the manifest's. A real two-run campaign, damaged by
hand in each test."""

from __future__ import annotations

import json
import os
import shutil
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

from brakelab.cli.main import app
from brakelab.errors import BrakelabInputError
from brakelab.io.manifest import read_manifest
from brakelab.io.manifest_check import resolved_dir, run_log_path
from brakelab.report.runs import load_run

runner = CliRunner()

CAMPAIGN = """\
    name: two
    seed: 3
    defaults: {manoeuvre: ebs, trigger_time_s: 0.1, hold_time_s: 0.1, surface: dry}
    criteria:
      stopping_distance_m: {max: 50}
    cases:
      - name: slow
        initial_speed_kmh: 20
      - name: fast
        initial_speed_kmh: 40
    """


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("campaign")
    (base / "two.yaml").write_text(textwrap.dedent(CAMPAIGN))
    out = base / "out"
    result = runner.invoke(app, ["run", str(base / "two.yaml"), "--out", str(out), "--jobs", "1", "--quiet",
                                 "--no-report"])
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture()
def copy(campaign_dir, tmp_path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(campaign_dir, out)
    return out


def edit(out: Path, change) -> None:
    path = out / "manifest.json"
    manifest = json.loads(path.read_text())
    change(manifest)
    path.write_text(json.dumps(manifest))


def report(out: Path):
    return runner.invoke(app, ["report", str(out), "--format", "json"])


def set_run(i: int, key: str, value):
    def change(m):
        m["runs"][i][key] = value
    return change


@pytest.mark.parametrize(("change", "message"), [
    (set_run(0, "log", 123), "runs.0.log: Input should be a valid string (found 123)"),
    (lambda m: m.update(runs={r["id"]: r for r in m["runs"]}), "runs: Input should be a valid list"),
    (lambda m: m.pop("runs"), "runs: required key is missing"),
    (set_run(1, "status", "finished"), "runs.1.status: Input should be 'pending', 'done' or 'failed'"),
    (set_run(0, "log_sha256", 7), "runs.0.log_sha256: Input should be a valid string"),
    (set_run(0, "log_sha256", "abc"), "runs.0.log_sha256: String should match pattern"),
    (set_run(0, "criteria", ["stopped"]), "runs.0.criteria: Input should be a valid dictionary"),
    (set_run(0, "id", "../../escape"), "runs.0.id: a run id is a plain file name"),
    (set_run(0, "log", "../../../../etc/passwd"), "runs.0.log: the path '../../../../etc/passwd' leaves the campaign"),
    (set_run(0, "log", "/etc/passwd"), "runs.0.log: an absolute path ('/etc/passwd')"),
    (set_run(0, "log", "runs/../../x.mcap"), "leaves the campaign directory"),
    (lambda m: m.update(outputs=["../../../home/x"]), "outputs: the path '../../../home/x' leaves"),
    (lambda m: m["runs"][1].update(id=m["runs"][0]["id"]), "runs.1.id: run id"),
    (lambda m: m.update(campaign="two"), "campaign: Input should be a valid dictionary"),
])
def test_a_hand_edited_manifest_exits_2_with_the_key(copy, change, message):
    edit(copy, change)
    result = report(copy)
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit), result.exception
    assert f"{copy / 'manifest.json'}: " in result.output
    assert message in result.output, result.output


def test_a_manifest_that_is_a_list_or_not_json(copy):
    (copy / "manifest.json").write_text("[1, 2]")
    assert report(copy).exit_code == 2
    (copy / "manifest.json").write_text("{not json")
    result = report(copy)
    assert result.exit_code == 2 and "not a readable manifest" in result.output


def test_resume_refuses_a_hand_edited_manifest(copy, campaign_dir):
    edit(copy, set_run(0, "log", 123))
    result = runner.invoke(app, ["run", str(campaign_dir.parent / "two.yaml"), "--out", str(copy), "--jobs", "1",
                                 "--quiet", "--no-report", "--resume"])
    assert result.exit_code == 2, result.output
    assert "runs.0.log: Input should be a valid string" in result.output


def test_a_log_symlinked_out_of_the_directory_is_refused(copy, tmp_path):
    outside = tmp_path / "elsewhere.mcap"
    manifest = read_manifest(copy)
    log = copy / manifest["runs"][0]["log"]
    shutil.move(log, outside)
    os.symlink(outside, log)
    result = report(copy)
    assert result.exit_code == 2, result.output
    assert "runs.0.log: the log path resolves outside the campaign directory" in result.output


def test_load_run_refuses_a_path_outside_even_without_read_manifest(copy):
    entry = dict(read_manifest(copy)["runs"][0], log="../../../../etc/passwd")
    data = load_run(copy, entry)
    assert data.result.error and "leaves the campaign directory" in data.result.error
    assert not data.result.verdicts
    with pytest.raises(BrakelabInputError, match="absolute path"):
        run_log_path(copy, "/etc/passwd")
    assert run_log_path(copy, "runs/x.mcap") == copy / "runs" / "x.mcap"


def test_another_runs_log_puts_the_run_in_error(copy):
    """The slow run's log replaced by the fast run's: judged against the slow run's criteria it
    would pass or fail on the wrong data. It is a run in error, and the report exits 1."""
    manifest = read_manifest(copy)
    slow, fast = manifest["runs"]
    shutil.copyfile(copy / fast["log"], copy / slow["log"])
    result = report(copy)
    assert result.exit_code == 1, result.output
    runs = {r["id"]: r for r in json.loads((copy / "report" / "results.json").read_text())["runs"]}
    assert "is not the one the campaign wrote for this run" in runs[slow["id"]]["error"]
    assert not runs[slow["id"]].get("verdicts")
    assert runs[fast["id"]]["error"] is None


def test_the_untouched_campaign_reports(copy):
    result = report(copy)
    assert result.exit_code == 0, result.output


def _pathlib_inside(out_dir: Path, relative: str) -> bool | str:
    """What the check answered with pathlib objects (before it used os.path.realpath)."""
    try:
        base = Path(out_dir).resolve()
        path = (base / relative).resolve()
    except RuntimeError as exc:
        return f"RuntimeError: {exc}"
    return path == base or path.is_relative_to(base)


def test_the_log_path_check_answers_as_pathlib_did(tmp_path):
    from brakelab.io.manifest_check import _inside

    out = tmp_path / "campaign"
    (out / "runs").mkdir(parents=True)
    (tmp_path / "elsewhere").mkdir()
    (out / "runs" / "a.mcap").write_bytes(b"")
    os.symlink(tmp_path / "elsewhere", out / "linked")  # a directory link out of DIR
    os.symlink(out / "runs", out / "inner")  # a link that stays inside
    os.symlink("loop2", out / "runs" / "loop1")
    os.symlink("loop1", out / "runs" / "loop2")
    (tmp_path / "campaign-other").mkdir()  # a sibling whose name starts with DIR's
    cases = ["runs/a.mcap", "runs/missing.mcap", "./runs/a.mcap", "runs//a.mcap", "runs/../runs/a.mcap",
             "../campaign/runs/a.mcap", "../campaign-other/x.mcap", "..", ".", "linked/x.mcap", "inner/a.mcap",
             "runs/loop1", "runs/loop1/x.mcap", "/etc/passwd"]
    for relative in cases:
        for base in (out, Path(os.path.relpath(out))):
            try:
                found: bool | str = _inside(base, relative) is not None
            except RuntimeError as exc:
                found = f"RuntimeError: {exc}"
            assert found == _pathlib_inside(base, relative), (base, relative)
    assert _inside(Path("/"), "etc/passwd") is not None
    for relative in cases:  # with DIR resolved once (a report of many runs), the same answers
        try:
            once: bool | str = _inside(out, relative, resolved_dir(out)) is not None
        except RuntimeError as exc:
            once = f"RuntimeError: {exc}"
        assert once == _pathlib_inside(out, relative), relative


def _full_relative_check(value: str) -> bool:
    """The checks of ``_relative_path`` without its regular-expression shortcut."""
    from pathlib import PurePosixPath, PureWindowsPath

    if not value or "\x00" in value:
        return False
    if PurePosixPath(value).is_absolute() or PureWindowsPath(value).is_absolute() or PureWindowsPath(value).drive:
        return False
    return ".." not in PurePosixPath(value.replace("\\", "/")).parts


def test_the_plain_relative_path_shortcut_lets_through_only_what_the_full_check_does():
    import random

    from brakelab.io.manifest_check import _PLAIN_RELATIVE, _relative_path

    rng = random.Random(5)
    alphabet = "a_-./\\:Z9 \x00"
    hits = 0
    for _ in range(50000):
        value = "".join(rng.choice(alphabet) for _ in range(rng.randint(0, 9)))
        if _PLAIN_RELATIVE.fullmatch(value):
            hits += 1
            assert _full_relative_check(value), value
        try:
            ok = _relative_path(value) == value
        except ValueError:
            ok = False
        assert ok == _full_relative_check(value), value
    assert hits > 1000  # the shortcut was taken
    for value in ("runs/a.mcap", "report/results.json", "a..b/c.mcap"):
        assert _PLAIN_RELATIVE.fullmatch(value) and _relative_path(value) == value
    for value in ("..", "runs/../x", "./runs/a.mcap", "/etc/passwd", "C:x", "runs//a.mcap", ".hidden/x"):
        assert not _PLAIN_RELATIVE.fullmatch(value)
