"""The output directory: atomic manifest, complete-log check, and what --resume/--force may touch."""

from __future__ import annotations

import json
import os

import pytest

from brakelab.api import write_run_log
from brakelab.errors import BrakelabInputError
from brakelab.io.manifest import (MANIFEST_FORMAT, file_sha256, log_is_complete, log_relpath, manifest_text,
                                  open_out_dir, read_manifest, write_manifest)
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario


def manifest_with(*ids: str, outputs=()) -> dict:
    return {"format": MANIFEST_FORMAT, "campaign": {"name": "t"}, "outputs": list(outputs),
            "runs": [{"id": i, "status": "done", "log": log_relpath(i)} for i in ids]}


def test_write_manifest_replaces_atomically_and_leaves_no_temporary(tmp_path):
    write_manifest(tmp_path, manifest_with("a"))
    inode = os.stat(tmp_path / "manifest.json").st_ino
    write_manifest(tmp_path, manifest_with("a", "b"))
    assert [r["id"] for r in read_manifest(tmp_path)["runs"]] == ["a", "b"]
    assert os.listdir(tmp_path) == ["manifest.json"]
    assert os.stat(tmp_path / "manifest.json").st_ino != inode  # a new file renamed over the old one


def test_manifest_text_is_json_with_one_run_per_line():
    manifest = manifest_with("a", "b", outputs=["report/é.html"])
    manifest["runs"][0]["parameters"] = {"brakes.balance_front": 0.7, "surface": "wet", "demand_profile": [[0, 1.5]]}
    text = manifest_text(manifest)
    assert json.loads(text) == manifest
    lines = text.splitlines()
    assert [line.strip().rstrip(",") for line in lines if line.startswith("    ")] == [
        json.dumps(run, ensure_ascii=False) for run in manifest["runs"]]
    assert json.loads(manifest_text({"runs": []})) == {"runs": []}


def test_read_manifest_rejects_other_json(tmp_path):
    assert read_manifest(tmp_path) is None
    (tmp_path / "manifest.json").write_text('{"something": "else"}')
    with pytest.raises(BrakelabInputError, match="not a brakelab campaign manifest"):
        read_manifest(tmp_path)
    (tmp_path / "manifest.json").write_text("{broken")
    with pytest.raises(BrakelabInputError, match="not a readable manifest"):
        read_manifest(tmp_path)


def test_log_is_complete_only_for_a_whole_mcap(tmp_path):
    scenario = Scenario(initial_speed_kmh=20, hold_time_s=0.1, trigger_time_s=0.1)
    result = simulate(load_vehicle("fenice"), scenario, seed=3)
    log = write_run_log(result, tmp_path / "run.mcap", seed=3)
    data = log.read_bytes()
    assert log_is_complete(log)
    cut = tmp_path / "cut.mcap"
    for size in (len(data) - 1, len(data) // 2, 8, 0):
        cut.write_bytes(data[:size])
        assert not log_is_complete(cut), size
    assert not log_is_complete(tmp_path / "missing.mcap")
    assert file_sha256(log) == file_sha256(tmp_path / "run.mcap")


def test_new_or_empty_directory_is_created(tmp_path):
    assert open_out_dir(tmp_path / "new", resume=False, force=False) is None
    assert (tmp_path / "new" / "runs").is_dir()
    (tmp_path / "empty").mkdir()
    assert open_out_dir(tmp_path / "empty", resume=True, force=False) is None


def test_non_empty_directory_without_a_flag_is_left_alone(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(BrakelabInputError, match="the output directory is not empty; nothing was written"):
        open_out_dir(tmp_path, resume=False, force=False)
    for flags in ({"resume": True, "force": False}, {"resume": False, "force": True}):
        with pytest.raises(BrakelabInputError, match="holds no manifest.json; refusing to write into it"):
            open_out_dir(tmp_path, **flags)
    with pytest.raises(BrakelabInputError, match="--resume and --force exclude each other"):
        open_out_dir(tmp_path, resume=True, force=True)
    assert sorted(os.listdir(tmp_path)) == ["notes.txt"]


def test_force_removes_only_what_the_manifest_owns(tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    for name in ("a.mcap", ".a.mcap.tmp-123", "b.mcap", "mine.mcap"):
        (runs / name).write_text(name)
    (tmp_path / "analysis").mkdir()
    for name in ("a.json", ".b.json.tmp-7", "mine.json"):
        (tmp_path / "analysis" / name).write_text(name)
    (tmp_path / "report.html").write_text("report")
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / ".manifest.json.tmp-4242").write_text("killed writer")
    write_manifest(tmp_path, manifest_with("a", "b", "c", outputs=["report.html"]))
    assert open_out_dir(tmp_path, resume=False, force=True) is None
    assert sorted(os.listdir(runs)) == ["mine.mcap"]
    assert sorted(os.listdir(tmp_path / "analysis")) == ["mine.json"]
    assert sorted(os.listdir(tmp_path)) == ["analysis", "notes.txt", "runs"]


def test_resume_returns_the_manifest_and_removes_nothing(tmp_path):
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "a.mcap").write_text("a")
    write_manifest(tmp_path, manifest_with("a"))
    manifest = open_out_dir(tmp_path, resume=True, force=False)
    assert manifest == json.loads((tmp_path / "manifest.json").read_text())
    assert (tmp_path / "runs" / "a.mcap").read_text() == "a"
