"""``--out`` as a storage URL (brakelab.io.storage): the campaign directory written through
fsspec. ``memory://`` is fsspec's real in-memory file system (one process); the cluster test
(tests/test_dask_cluster.py) does the same against a real S3 server.

The files at the URL must be those a local run writes, byte for byte; the rules of a local
directory hold (refuse a non-empty one, --resume, --force, the lock); a bad URL is exit 2.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import fsspec
import pytest

from brakelab.campaign.executors import RunTask, execute_run
from brakelab.campaign.expand import plan_campaign
from brakelab.campaign.runner import run_campaign
from brakelab.errors import BrakelabInputError
from brakelab.io import storage
from brakelab.io.manifest import file_sha256, log_relpath

REPO = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-c", "from brakelab.cli.main import app; app()"]

CAMPAIGN = """\
    name: stored
    seed: 7
    defaults: {trigger_time_s: 0.1, hold_time_s: 0.5, manoeuvre: ebs}
    criteria:
      stopping_distance_m: {max: 10, source: "FS EBS inspection"}
    cases:
      - name: dry
        surface: dry
        initial_speed_kmh: 30
      - name: wet
        surface: wet
        initial_speed_kmh: 60
    """


@pytest.fixture
def campaign(tmp_path) -> Path:
    path = tmp_path / "stored.yaml"
    path.write_text(textwrap.dedent(CAMPAIGN))
    return path


@pytest.fixture
def memory():
    fs = fsspec.filesystem("memory")
    yield fs
    if fs.exists("/brakelab-test"):
        fs.rm("/brakelab-test", recursive=True)


def _local_files(out: Path) -> dict[str, bytes]:
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


def _stored_files(fs, root: str) -> dict[str, bytes]:
    return {key[len(root) + 1:]: fs.cat_file(key) for key in sorted(fs.find(root))}


def test_a_campaign_at_a_url_writes_the_files_of_a_local_run_byte_for_byte(campaign, tmp_path, memory):
    local = run_campaign(campaign, tmp_path / "local", keep_logs="failed")
    remote = run_campaign(campaign, "memory://brakelab-test/a", keep_logs="failed")
    assert remote.out_dir == "memory://brakelab-test/a"
    assert local.manifest == remote.manifest
    files = _local_files(tmp_path / "local")
    stored = _stored_files(memory, "/brakelab-test/a")
    assert sorted(stored) == sorted(files)  # no lock, no temporary left
    for name, data in files.items():
        assert stored[name] == data, name
    assert any(name.startswith("runs/") for name in stored) and "report/results.json" in stored

    # --resume on the URL: nothing run again, nothing changed
    again = run_campaign(campaign, "memory://brakelab-test/a", keep_logs="failed", resume=True)
    assert again.simulated == 0 and again.skipped == 2
    assert _stored_files(memory, "/brakelab-test/a") == stored

    # the rules of a local directory: refused when not empty, --force replaces only what it owns
    with pytest.raises(BrakelabInputError, match="not empty"):
        run_campaign(campaign, "memory://brakelab-test/a")
    memory.pipe_file("/brakelab-test/a/notes.txt", b"mine")
    forced = run_campaign(campaign, "memory://brakelab-test/a", force=True, report=False)
    assert forced.simulated == 2
    after = _stored_files(memory, "/brakelab-test/a")
    assert after["notes.txt"] == b"mine"
    assert not any(name.startswith("report/") for name in after)  # the old report was the old manifest's
    logs = [log_relpath(r["id"]) for r in forced.manifest["runs"]]  # --keep-logs all this time
    assert all(after[rel] == files[rel] for rel in logs if rel in files) and all(rel in after for rel in logs)


def test_a_url_holding_files_but_no_manifest_or_locked_is_refused(campaign, memory):
    memory.pipe_file("/brakelab-test/b/other.txt", b"x")
    with pytest.raises(BrakelabInputError, match="holds no manifest.json"):
        run_campaign(campaign, "memory://brakelab-test/b", resume=True, report=False)
    memory.pipe_file("/brakelab-test/c/.brakelab.lock", b"otherhost 1234 token\n")
    with pytest.raises(BrakelabInputError, match=r"in use by another brakelab process.*remove memory://brakelab-test/c/"
                                                 r"\.brakelab\.lock"):
        run_campaign(campaign, "memory://brakelab-test/c", report=False)
    assert memory.cat_file("/brakelab-test/c/.brakelab.lock") == b"otherhost 1234 token\n"  # not ours: left


def test_a_worker_given_a_storage_url_writes_the_log_there_and_sends_no_bytes(tmp_path, memory):
    plan = plan_campaign(_write(tmp_path))
    run = plan.runs[0]
    task = RunTask(run.id, run.vehicle, run.scenario, run.seed, str(tmp_path / "nowhere"), None, "all",
                   return_log=True, store_url="memory://brakelab-test/w")
    outcome = execute_run(task)
    assert outcome.status == "done" and outcome.log_kept and outcome.log_bytes is None
    data = memory.cat_file(f"/brakelab-test/w/{log_relpath(run.id)}")
    (tmp_path / "runs").mkdir()
    back = execute_run(RunTask(run.id, run.vehicle, run.scenario, run.seed, str(tmp_path), None, "all"))
    assert data == (tmp_path / log_relpath(run.id)).read_bytes() and back.log_sha256 == outcome.log_sha256
    assert file_sha256(tmp_path / log_relpath(run.id)) == outcome.log_sha256
    assert not (tmp_path / "nowhere").exists()


def _write(tmp_path: Path) -> Path:
    path = tmp_path / "one.yaml"
    path.write_text(textwrap.dedent(CAMPAIGN))
    return path


@pytest.mark.parametrize(("url", "words"), [
    ("nosuchproto://bucket/x", "unknown storage protocol 'nosuchproto'"),
    ("s3://", "names no directory"),
    ("memory://", "names no directory"),
])
def test_a_bad_storage_url_is_an_input_error_naming_the_option(url, words):
    with pytest.raises(BrakelabInputError, match=words) as err:
        storage.check_out(url, resume=False, force=False)
    assert "--out" in str(err.value)


def test_a_missing_backend_is_exit_2_naming_the_option_and_the_package(campaign):
    pytest.importorskip("fsspec")
    try:
        import gcsfs  # noqa: F401
        pytest.skip("gcsfs is installed: its absence cannot be shown")
    except ImportError:
        pass
    proc = subprocess.run([*CLI, "run", str(campaign), "--out", "gs://bucket/prefix"], cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    text = " ".join(proc.stderr.split())
    assert "--out" in text and "pip install gcsfs" in text and "Traceback" not in text, text
    bad = subprocess.run([*CLI, "run", str(campaign), "--out", "nosuchproto://x/y"], cwd=REPO,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "unknown storage protocol" in bad.stderr and "Traceback" not in bad.stderr
    report = subprocess.run([*CLI, "report", "gs://bucket/prefix"], cwd=REPO, capture_output=True, text=True,
                            timeout=300)
    assert report.returncode == 2 and "pip install gcsfs" in " ".join(report.stderr.split()), report.stderr


def test_a_file_url_is_the_local_directory(campaign, tmp_path):
    out = tmp_path / "viaurl"
    outcome = run_campaign(campaign, f"file://{out}", report=False)
    assert outcome.out_dir == out and (out / "manifest.json").is_file()
    assert storage.local_path(f"file://{out}") == out and storage.local_path("rel/dir") == Path("rel/dir")
    assert storage.remote_store(str(out)) is None
