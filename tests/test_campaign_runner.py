"""The campaign runner on the real simulator: manifest, failures, resume after a kill, executors.

The report at the end of a campaign is tested with the report; here it is switched off.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from brakelab.campaign.executors import make_backend
from brakelab.campaign.expand import plan_campaign
from brakelab.campaign.runner import run_campaign
from brakelab.errors import BrakelabInputError
from brakelab.io.manifest import file_sha256, log_is_complete
from brakelab.io.mcap_log import read_log_metadata

REPO = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-c", "from brakelab.cli.main import app; app()"]

# six short runs: two cases, a zip sweep and repeats
SMALL = """\
    name: small
    seed: 3
    defaults: {trigger_time_s: 0.1, hold_time_s: 0.1}
    cases:
      - name: ebs
        manoeuvre: ebs
        sweep: {mode: zip, parameters: {initial_speed_kmh: [20, 30], surface: [dry, wet]}}
        repeats: 2
        criteria:
          stopping_distance_m: {max: 10, source: "FS EBS inspection"}
      - name: demand
        manoeuvre: demand
        strategy: series
        initial_speed_kmh: 30
        demand_profile: [{t_s: 0, value: 0}, {t_s: 0.2, value: 6}]
        sweep: {mode: product, parameters: {initial_soc: [0.5, 0.97]}}
    """

# eight longer runs (about 0.2 s each), so that a kill lands partway
SLOW = """\
    name: slow
    seed: 4
    cases:
      - name: stops
        manoeuvre: ebs
        hold_time_s: 3
        sweep: {mode: product, parameters: {initial_speed_kmh: [70, 75, 80, 85], surface: [dry, wet]}}
    """


def write(tmp_path: Path, text: str, name: str) -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def logs(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "runs").iterdir())}


def manifest_text(out: Path) -> str:
    return (out / "manifest.json").read_text()


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """SMALL run once in process: (campaign file, output directory)."""
    base = tmp_path_factory.mktemp("small")
    path = write(base, SMALL, "small.yaml")
    outcome = run_campaign(path, base / "out", report=False)
    assert outcome.ok and outcome.simulated == 6
    return path, base / "out"


def test_manifest_lists_every_run_with_its_log(small):
    path, out = small
    plan = plan_campaign(path)
    manifest = json.loads(manifest_text(out))
    assert manifest["campaign"] == {"name": "small", "file": "small.yaml", "sha256": file_sha256(path),
                                    "vehicle": "fenice", "seed": 3}
    assert manifest["counts"] == {"runs": 6, "done": 6, "failed": 0, "pending": 0}
    assert [r["id"] for r in manifest["runs"]] == [r.id for r in plan.runs]
    for entry, run in zip(manifest["runs"], plan.runs):
        log = out / entry["log"]
        assert entry["log"] == f"runs/{run.id}.mcap" and entry["status"] == "done" and entry["error"] is None
        assert entry["log_sha256"] == file_sha256(log) and log_is_complete(log)
        assert (entry["case"], entry["parameters"], entry["seed"]) == (run.case, run.parameters, run.seed)
        meta = read_log_metadata(log)
        # the log holds the run it was asked for
        assert meta["seed"] == run.seed
        assert meta["scenario"] == run.scenario.model_dump(mode="json")
        assert meta["vehicle"] == run.vehicle.model_dump(mode="json")
    assert manifest["runs"][0]["criteria"] == {"stopping_distance_m": {"max": 10.0, "source": "FS EBS inspection"}}
    assert sorted(os.listdir(out / "runs")) == sorted(f"{r.id}.mcap" for r in plan.runs)


def test_unchanged_rerun_with_resume_does_no_work(small, tmp_path):
    path, out = small
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    text = manifest_text(out)
    outcome = run_campaign(path, out, resume=True, report=False)
    assert (outcome.simulated, outcome.skipped) == (0, 6)
    assert manifest_text(out) == text
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()} == before


def test_existing_output_is_not_overwritten_without_a_flag(small):
    path, out = small
    text = manifest_text(out)
    with pytest.raises(BrakelabInputError, match="the output directory is not empty; nothing was written"):
        run_campaign(path, out, report=False)
    assert manifest_text(out) == text


def test_resume_into_another_campaign_is_refused(small, tmp_path):
    _, out = small
    other = write(tmp_path, SMALL.replace("name: small", "name: other"), "other.yaml")
    with pytest.raises(BrakelabInputError, match="holds campaign 'small', not 'other'; nothing was changed"):
        run_campaign(other, out, resume=True, report=False)


def test_a_failed_run_is_recorded_the_others_go_on_and_resume_retries_it(small, tmp_path):
    path, clean = small
    out = tmp_path / "out"
    run_campaign(path, out, report=False)
    victim = json.loads(manifest_text(out))["runs"][2]["id"]
    # the disk goes wrong for one run: its log cannot be renamed into place
    (out / "runs" / f"{victim}.mcap").unlink()
    (out / "runs" / f"{victim}.mcap").mkdir()
    outcome = run_campaign(path, out, resume=True, report=False)
    assert not outcome.ok and (outcome.simulated, outcome.skipped, outcome.failed) == (1, 5, 1)
    entry = next(r for r in outcome.manifest["runs"] if r["id"] == victim)
    assert entry["status"] == "failed" and entry["log"] is None
    assert entry["error"].startswith("IsADirectoryError")
    assert outcome.manifest["counts"] == {"runs": 6, "done": 5, "failed": 1, "pending": 0}
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")], "no temporary file left"
    (out / "runs" / f"{victim}.mcap").rmdir()
    outcome = run_campaign(path, out, resume=True, report=False)
    assert outcome.ok and (outcome.simulated, outcome.skipped) == (1, 5)
    assert logs(out) == logs(clean) and manifest_text(out) == manifest_text(clean)


def test_resume_reruns_a_damaged_log_and_drops_runs_no_longer_planned(small, tmp_path):
    path, clean = small
    out = tmp_path / "out"
    bigger = write(tmp_path, SMALL.replace("[0.5, 0.97]", "[0.5, 0.97, 0.2]"), "small.yaml")
    run_campaign(bigger, out, report=False)
    extra = json.loads(manifest_text(out))["runs"][-1]["id"]
    damaged = json.loads(manifest_text(out))["runs"][0]["id"]
    log = out / "runs" / f"{damaged}.mcap"
    log.write_bytes(log.read_bytes()[:-100])  # a log cut short
    (out / "runs" / f".{damaged}.mcap.tmp-99999").write_bytes(b"")  # a killed writer's half-written file
    outcome = run_campaign(path, out, resume=True, report=False)
    assert (outcome.simulated, outcome.skipped) == (1, 5)
    assert not (out / "runs" / f"{extra}.mcap").exists()
    assert logs(out) == logs(clean) and manifest_text(out) == manifest_text(clean)


def test_force_replaces_only_the_campaign_outputs(small, tmp_path):
    path, clean = small
    out = tmp_path / "out"
    run_campaign(path, out, report=False)
    (out / "notes.txt").write_text("mine")
    (out / "runs" / "mine.mcap").write_text("mine")
    outcome = run_campaign(path, out, force=True, report=False)
    assert outcome.simulated == 6
    assert (out / "notes.txt").read_text() == "mine" and (out / "runs" / "mine.mcap").read_text() == "mine"
    assert manifest_text(out) == manifest_text(clean)


def test_jobs_1_jobs_2_and_dask_give_identical_manifests_and_logs(small, tmp_path):
    from distributed import LocalCluster

    path, clean = small  # --jobs 1: in process
    with make_backend(jobs=2) as backend:
        assert isinstance(backend.executor, ProcessPoolExecutor)
        run_campaign(path, tmp_path / "pool", executor=backend.executor, max_in_flight=backend.max_in_flight,
                     report=False)
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster, \
            make_backend(scheduler=cluster.scheduler_address) as backend:
        assert backend.max_in_flight == 4
        run_campaign(path, tmp_path / "dask", executor=backend.executor, max_in_flight=backend.max_in_flight,
                     report=False)
    for out in (tmp_path / "pool", tmp_path / "dask"):
        assert manifest_text(out) == manifest_text(clean)
        assert logs(out) == logs(clean)


def _start(campaign: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([*CLI, "run", str(campaign), "--out", str(out), "--quiet", "--no-report", *extra], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_done_runs(proc: subprocess.Popen, out: Path, timeout_s: float = 60.0) -> int:
    """Poll the manifest until it shows a finished run; return how many are done."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            done = json.loads((out / "manifest.json").read_text())["counts"]["done"]
        except (FileNotFoundError, json.JSONDecodeError):
            done = 0  # the manifest is replaced atomically: never half-written
        if done >= 1:
            return done
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    raise AssertionError("no run finished in time")


@pytest.mark.slow
def test_resume_after_a_killed_campaign_completes_it_byte_identical(tmp_path):
    campaign = write(tmp_path, SLOW, "slow.yaml")
    clean = tmp_path / "clean"
    assert run_campaign(campaign, clean, report=False).ok

    out = tmp_path / "killed"
    proc = _start(campaign, out, "--jobs", "1")
    _wait_for_done_runs(proc, out)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    manifest = json.loads(manifest_text(out))
    done = [r for r in manifest["runs"] if r["status"] == "done"]
    assert 1 <= len(done) < 8, "the kill must land partway"
    kept = {r["id"]: (out / r["log"]).stat().st_mtime_ns for r in done}

    resumed = subprocess.run([*CLI, "run", str(campaign), "--out", str(out), "--resume", "--quiet", "--no-report",
                              "--jobs", "2"],
                             cwd=REPO, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{8 - len(done)} simulated, {len(done)} kept from before" in resumed.stdout
    assert {i: (out / "runs" / f"{i}.mcap").stat().st_mtime_ns for i in kept} == kept, "finished runs were not redone"
    assert logs(out) == logs(clean)
    assert manifest_text(out) == manifest_text(clean)


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_runs_and_exits_130(tmp_path):
    campaign = write(tmp_path, SLOW, "slow.yaml")
    out = tmp_path / "out"
    proc = _start(campaign, out, "--jobs", "2")
    _wait_for_done_runs(proc, out)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    manifest = json.loads(manifest_text(out))
    done = [r for r in manifest["runs"] if r["status"] == "done"]
    assert 1 <= len(done) < 8
    for run in done:
        assert file_sha256(out / run["log"]) == run["log_sha256"] and log_is_complete(out / run["log"])
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")], "no temporary file left"
    # every log is a planned run's (owned by the manifest); a run finishing as Ctrl-C lands
    # inside a submit may be left unrecorded (pending), never half-written
    names = {p.name for p in (out / "runs").iterdir()}
    assert {Path(r["log"]).name for r in done} <= names <= {f"{r['id']}.mcap" for r in manifest["runs"]}
