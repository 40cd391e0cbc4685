"""The campaign runner on the real simulator: manifest, failures, resume after a kill, executors.

The report at the end of a campaign is tested with the report; here it is switched off.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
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
from brakelab.report.results import plain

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

# sixteen longer runs (about 0.2 s each), so that a kill lands partway (the manifest is
# rewritten about once a second while runs complete)
SLOW = """\
    name: slow
    seed: 4
    cases:
      - name: stops
        manoeuvre: ebs
        hold_time_s: 3
        sweep: {mode: product, parameters: {initial_speed_kmh: [60, 65, 70, 75, 80, 85, 90, 95], surface: [dry, wet]}}
    """
SLOW_RUNS = 16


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


def _interruptible() -> None:
    """Ctrl-C's default disposition in the child, as in a terminal: a test session started in the
    background (``cmd &`` in a script, nohup) ignores SIGINT, and a child inherits that."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(campaign: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([*CLI, "run", str(campaign), "--out", str(out), "--quiet", "--no-report", *extra], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_interruptible)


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
    assert 1 <= len(done) < SLOW_RUNS, "the kill must land partway"
    kept = {r["id"]: (out / r["log"]).stat().st_mtime_ns for r in done}

    resumed = subprocess.run([*CLI, "run", str(campaign), "--out", str(out), "--resume", "--quiet", "--no-report",
                              "--jobs", "2"],
                             cwd=REPO, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{SLOW_RUNS - len(done)} simulated, {len(done)} kept from before" in resumed.stdout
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
    assert 1 <= len(done) < SLOW_RUNS
    for run in done:
        assert file_sha256(out / run["log"]) == run["log_sha256"] and log_is_complete(out / run["log"])
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")], "no temporary file left"
    # every log is a planned run's (owned by the manifest); a run finishing as Ctrl-C lands
    # inside a submit may be left unrecorded (pending), never half-written
    names = {p.name for p in (out / "runs").iterdir()}
    assert {Path(r["log"]).name for r in done} <= names <= {f"{r['id']}.mcap" for r in manifest["runs"]}


# --- at scale: analysis where the log is made, --keep-logs, the cache, the lock, disk errors ---

# five short runs; the wet stop from 60 km/h fails its 10 m limit
JUDGED = """\
    name: judged
    seed: 6
    defaults: {trigger_time_s: 0.1, hold_time_s: 1, manoeuvre: ebs}
    criteria:
      stopping_distance_m: {max: 10, source: "FS EBS inspection"}
    cases:
      - name: dry
        surface: dry
        sweep: {mode: zip, parameters: {initial_speed_kmh: [30, 40]}}
        repeats: 2
      - name: wet
        surface: wet
        initial_speed_kmh: 60
    """


def results_runs(out: Path) -> list[dict]:
    return json.loads((out / "report" / "results.json").read_text())["runs"]


@pytest.fixture(scope="module")
def judged(tmp_path_factory):
    """JUDGED run in process with the report and every log kept: (campaign file, out dir)."""
    base = tmp_path_factory.mktemp("judged")
    path = write(base, JUDGED, "judged.yaml")
    outcome = run_campaign(path, base / "all")
    assert not outcome.ok and outcome.post.failed_criteria == 1
    return path, base / "all"


def test_the_worker_analyses_each_run_and_the_report_builds_from_its_results(judged, tmp_path):
    path, out = judged
    manifest = json.loads(manifest_text(out))
    assert manifest["keep_logs"] == "all"
    for run in manifest["runs"]:
        record = json.loads((out / "analysis" / f"{run['id']}.json").read_text())
        assert record["format"] == "brakelab-run-analysis"
        assert record["log_sha256"] == run["log_sha256"] and record["criteria"] == run["criteria"]
        assert record["result"]["id"] == run["id"] and run["log_kept"] is True
        # the manifest's keys are not repeated in the record; results.json has them, from the manifest
        assert not set(record["result"]) & {"case", "parameters", "seed", "status", "log", "log_sha256"}
    reported = {r["id"]: r for r in results_runs(out)}
    for run in manifest["runs"]:
        for key in ("case", "parameters", "seed", "status", "log", "log_sha256"):
            assert reported[run["id"]][key] == plain(run[key]), key
    # the same report from the logs alone (runs made elsewhere): byte-identical results
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    shutil.rmtree(copy / "analysis")
    from brakelab.report.build import write_report

    write_report(copy, formats="json,csv,md,junit")
    for name in ("results.json", "results.csv", "summary.md", "junit.xml"):
        assert (copy / "report" / name).read_bytes() == (out / "report" / name).read_bytes(), name
    assert sorted(os.listdir(copy / "analysis")) == sorted(os.listdir(out / "analysis")), "the report cached them"


def test_a_stale_analysis_result_is_not_used(judged, tmp_path):
    path, out = judged
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    run = json.loads(manifest_text(copy))["runs"][0]
    cache = copy / "analysis" / f"{run['id']}.json"
    record = json.loads(cache.read_text())
    assert "metrics" not in record["result"]  # compact: the metrics of the run are its first event's
    record["result"]["events"][0]["stopping_distance_m"] = 99.0  # a tampered result ...
    for key, value in (("brakelab_version", "0.0.0"), ("log_sha256", "0" * 64), ("criteria", {})):
        cache.write_text(json.dumps({**record, key: value}))  # ... made for another version, log or criteria
        from brakelab.report.build import write_report

        write_report(copy, formats="json")
        assert results_runs(copy)[0]["metrics"]["stopping_distance_m"] != 99.0, key
        assert json.loads(cache.read_text())["brakelab_version"] == record["brakelab_version"]  # rewritten


def test_keep_logs_failed_keeps_the_failing_and_drawn_runs_and_resume_does_no_work(judged, tmp_path):
    path, full = judged
    out = tmp_path / "failed"
    outcome = run_campaign(path, out, keep_logs="failed")
    manifest = json.loads(manifest_text(out))
    assert manifest["keep_logs"] == "failed"
    runs = results_runs(out)
    failing = {r["id"] for r in runs if not r["passed"]}
    assert failing and {r["id"] for r in manifest["runs"] if r["case"] == "wet"} == failing
    kept = {p.stem for p in (out / "runs").iterdir()}
    assert failing <= kept < {r["id"] for r in manifest["runs"]}
    for entry in manifest["runs"]:  # the manifest says what was kept; every kept log is the one analysed
        assert entry["log_kept"] == (entry["id"] in kept) and bool(entry["log"]) == entry["log_kept"]
        if entry["log_kept"]:
            assert file_sha256(out / entry["log"]) == entry["log_sha256"]
    html = (out / "report" / "report.html").read_text()
    assert "not kept" not in html, "every run the report draws has its log back"
    # the results are those of the campaign that kept every log, but for where the log is
    for a, b in zip(runs, results_runs(full)):
        assert {**a, "log": None} == {**b, "log": None}
    assert outcome.post.failed_criteria == 1
    # --resume with nothing new: nothing simulated, nothing changed
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file() and "report" not in p.parts}
    again = run_campaign(path, out, resume=True, keep_logs="failed")
    assert (again.simulated, again.skipped) == (0, 5)
    assert {p.relative_to(out): p.read_bytes() for p in out.rglob("*")
            if p.is_file() and "report" not in p.parts} == before


def test_keep_logs_none_keeps_no_log_and_the_report_says_so(judged, tmp_path):
    path, full = judged
    out = tmp_path / "none"
    run_campaign(path, out, keep_logs="none")
    assert os.listdir(out / "runs") == []
    runs = results_runs(out)
    assert [r["verdicts"] for r in runs] == [r["verdicts"] for r in results_runs(full)]
    assert "its log was not kept" in (out / "report" / "report.html").read_text()
    # a run whose log was not kept and whose results are gone is in error, never a pass
    victim = runs[0]["id"]
    (out / "analysis" / f"{victim}.json").unlink()
    from brakelab.report.build import write_report

    outcome = write_report(out, formats="json")
    entry = next(r for r in outcome.results.runs if r.id == victim)
    assert entry.in_error and not entry.passed and "not kept" in entry.error
    # and --resume runs it again (the others are kept from their results)
    again = run_campaign(path, out, resume=True, keep_logs="none", report=False)
    assert (again.simulated, again.skipped) == (1, 4)


def test_a_rerun_of_the_report_reads_no_log(judged, tmp_path, monkeypatch):
    path, out = judged
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    import brakelab.report.runs as runs_module

    def no_reading(*args, **kwargs):
        raise AssertionError("a log was analysed again")

    monkeypatch.setattr(runs_module._pipeline, "analyse_log", no_reading)  # the analysis, imported on first use
    from brakelab.report.build import write_report

    write_report(copy, formats="json,csv,md,junit")
    assert (copy / "report" / "results.json").read_bytes() == (out / "report" / "results.json").read_bytes()


def test_a_second_process_on_the_out_dir_is_refused_with_the_pid(small, tmp_path):
    from brakelab.io.manifest import lock_out_dir

    path, _ = small
    out = tmp_path / "locked"
    with lock_out_dir(out):
        with pytest.raises(BrakelabInputError, match=f"in use by another brakelab process \\(PID {os.getpid()}\\)"):
            run_campaign(path, out, report=False)
        proc = subprocess.run([*CLI, "run", str(path), "--out", str(out), "--quiet", "--no-report"], cwd=REPO,
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and f"PID {os.getpid()}" in proc.stderr and "Traceback" not in proc.stderr
    assert not (out / ".brakelab.lock").exists(), "the lock file goes with its holder"
    assert run_campaign(path, out, report=False).ok


def test_a_killed_manifest_writer_leaves_no_temporary_after_resume(small, tmp_path):
    path, clean = small
    out = tmp_path / "out"
    shutil.copytree(clean, out)
    (out / ".manifest.json.tmp-99999").write_text("{half")
    run_campaign(path, out, resume=True, report=False)
    assert not list(out.glob(".manifest.json.tmp-*"))
    assert manifest_text(out) == manifest_text(clean)


def test_run_refuses_a_non_empty_out_dir_before_printing_anything(small):
    path, out = small
    proc = subprocess.run([*CLI, "run", str(path), "--out", str(out), "--jobs", "2"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    # the error is all there is: no "N runs on 2 local processes", no 0/N bar
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1 and "not empty" in proc.stderr
    assert proc.stdout == ""


def _in_tmpfs(script: str, size: str = "2m") -> subprocess.CompletedProcess:
    """Run the shell ``script`` in a mount namespace of its own with an empty tmpfs of ``size``
    at $T (mounted there only: nothing outside sees it, nothing is left behind)."""
    return subprocess.run(
        ["unshare", "-m", "sh", "-c",
         f'set -e; T=$(mktemp -d); mount --make-rprivate /; mount -t tmpfs -o size={size} tmpfs "$T"; {script}'],
        cwd=REPO, capture_output=True, text=True, timeout=600, env={**os.environ, "PYTHONPATH": str(REPO)})


needs_root = pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("unshare"),
                                reason="needs root for unshare -m and a tmpfs")

# checks, inside the namespace, that the manifest is valid and names only complete logs
CHECK = (
    "import json, sys; from pathlib import Path; from brakelab.io.manifest import file_sha256, log_is_complete; "
    "out = Path(sys.argv[1]); m = json.loads((out / 'manifest.json').read_text()); "
    "done = [r for r in m['runs'] if r['status'] == 'done']; "
    "assert all(log_is_complete(out / r['log']) and file_sha256(out / r['log']) == r['log_sha256'] for r in done); "
    "assert m['counts']['done'] == len(done); "
    "print('manifest ok', len(done), 'done', m['counts']['pending'], 'pending', "
    "len(list(out.rglob('.*.tmp-*'))), 'temporaries')"
)


@needs_root
@pytest.mark.slow
def test_a_full_disk_exits_2_with_a_message_and_a_consistent_manifest(tmp_path):
    campaign = write(tmp_path, SLOW, "slow.yaml")
    cli = f'{sys.executable} -c "from brakelab.cli.main import app; app()"'
    proc = _in_tmpfs(f'{cli} run {campaign} --out "$T/out" --quiet --no-report --jobs 1 || echo "exit $?"; '
                     f'{sys.executable} -c "{CHECK}" "$T/out"', size="700k")
    assert "exit 2" in proc.stdout, proc.stdout + proc.stderr
    assert "the disk is full" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert "manifest ok" in proc.stdout and " 0 temporaries" in proc.stdout, proc.stdout + proc.stderr
    done = int(proc.stdout.split("manifest ok ")[1].split()[0])
    assert 0 < done < SLOW_RUNS, "the disk fills partway"


@needs_root
@pytest.mark.slow
def test_a_read_only_out_dir_exits_2_with_a_message_and_changes_nothing(tmp_path):
    campaign = write(tmp_path, SMALL, "small.yaml")
    cli = f'{sys.executable} -c "from brakelab.cli.main import app; app()"'
    proc = _in_tmpfs(
        f'{cli} run {campaign} --out "$T/out" --quiet --no-report --jobs 1; mount -o remount,ro "$T"; '
        f'S=$(sha256sum "$T/out/manifest.json"); '
        f'{cli} run {campaign} --out "$T/out" --quiet --no-report --force || echo "force exit $?"; '
        f'{cli} run {campaign} --out "$T/new" --quiet --no-report || echo "new exit $?"; '
        f'[ "$S" = "$(sha256sum "$T/out/manifest.json")" ] && echo "manifest unchanged"; '
        f'{sys.executable} -c "{CHECK}" "$T/out"')
    out = proc.stdout
    assert "force exit 2" in out and "new exit 2" in out and "manifest unchanged" in out, out + proc.stderr
    assert proc.stderr.count("the file system is read-only") == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert "manifest ok 6 done" in out


def test_the_report_phases_report_progress(judged, tmp_path):
    path, out = judged
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    from brakelab.report.build import write_report

    seen: dict[str, list[tuple[int, int]]] = {}
    write_report(copy, formats="json,md,html", progress=lambda phase, done, total: seen.setdefault(phase, []).append(
        (done, total)))
    assert list(seen) == ["results", "figures", "files"]
    for phase, calls in seen.items():
        assert calls[-1][0] == calls[-1][1] > 0, phase
        assert [d for d, _ in calls] == sorted(d for d, _ in calls), phase


def test_resume_with_nothing_new_does_no_work_report_included(judged, tmp_path):
    path, out = judged
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    run_campaign(path, copy, resume=True)  # records what the report was made from
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in copy.rglob("*") if p.is_file()}
    import brakelab.report.build as build

    def no_report(*args, **kwargs):
        raise AssertionError("the report was made again")

    original = build.write_report
    build.write_report = no_report
    try:
        again = run_campaign(path, copy, resume=True)
    finally:
        build.write_report = original
    assert (again.simulated, again.skipped) == (0, 5) and again.post.reused
    assert again.post.failed_criteria == 1 and not again.ok  # the verdicts still count
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in copy.rglob("*") if p.is_file()} == before
    # one run's results are rewritten (an upgrade re-analysed it, say): the report is made again
    record = copy / "analysis" / f"{again.manifest['runs'][0]['id']}.json"
    data = json.loads(record.read_bytes())
    data["result"]["warnings"].append("a note")
    record.write_text(json.dumps(data))
    third = run_campaign(path, copy, resume=True)
    assert not third.post.reused


def test_keep_logs_failed_with_two_jobs_gives_the_bytes_of_one_job_and_resumes(judged, tmp_path):
    """Runs built from the plan as they are submitted, analysed from the bytes in memory on two
    worker processes: the same manifest, analysis results and logs as in process; a campaign
    cut short completes on --resume to the same bytes."""
    path, _ = judged
    one = tmp_path / "one"
    run_campaign(path, one, keep_logs="failed", report=False)
    with make_backend(jobs=2) as backend:
        run_campaign(path, tmp_path / "two", executor=backend.executor, max_in_flight=backend.max_in_flight,
                     keep_logs="failed", report=False)

    def files(out: Path) -> dict[str, bytes]:
        return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}

    reference = files(one)
    assert {k for k in reference if k.startswith("analysis/")} and {k for k in reference if k.startswith("runs/")}
    assert files(tmp_path / "two") == reference
    # cut short: the first two runs only (a plan's runs slice without being built), then resumed
    plan = plan_campaign(path)
    part = tmp_path / "part"
    first = run_campaign(dataclasses.replace(plan, runs=plan.runs[:2]), part, keep_logs="failed", report=False)
    assert first.simulated == 2
    rest = run_campaign(plan, part, keep_logs="failed", report=False, resume=True)
    assert (rest.simulated, rest.skipped) == (3, 2)
    assert files(part) == reference


def test_workers_forked_with_the_plan_build_each_run_from_its_index_to_the_same_bytes(judged, tmp_path, monkeypatch):
    """make_backend(plan=...): the forked workers inherit the plan and the runner sends each
    run's index, not its vehicle and scenario; the files are those of a run in process. A pool
    forked without the plan, or for another plan, gets whole runs."""
    from brakelab.campaign import executors

    path, _ = judged
    one = tmp_path / "one"
    run_campaign(path, one, keep_logs="failed", report=False)
    plan = plan_campaign(path)
    sent: list[executors.RunTask] = []
    submit = ProcessPoolExecutor.submit

    def spy(self, fn, *args, **kwargs):
        sent.extend(a for a in args if isinstance(a, executors.RunTask))
        return submit(self, fn, *args, **kwargs)

    monkeypatch.setattr(ProcessPoolExecutor, "submit", spy)
    with make_backend(jobs=2, plan=plan) as backend:
        assert executors.plan_in_workers(backend.executor) is plan
        run_campaign(plan, tmp_path / "two", executor=backend.executor, max_in_flight=backend.max_in_flight,
                     keep_logs="failed", report=False)
    assert executors.plan_in_workers(backend.executor) is None  # closed: forgotten
    assert len(sent) == len(plan.runs) and all(t.plan_index is not None and t.vehicle is None for t in sent)
    assert [t.id for t in sent] == [plan.refs[t.plan_index].id for t in sent]
    sent.clear()
    with make_backend(jobs=2, plan=plan_campaign(path)) as backend:  # another plan object: whole runs
        run_campaign(plan, tmp_path / "three", executor=backend.executor, max_in_flight=backend.max_in_flight,
                     keep_logs="failed", report=False)
    assert sent and all(t.plan_index is None and t.vehicle is not None for t in sent)

    def files(out: Path) -> dict[str, bytes]:
        return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}

    assert files(tmp_path / "two") == files(one) == files(tmp_path / "three")


def test_a_run_sent_by_index_to_a_worker_without_the_plan_fails_as_a_run(tmp_path):
    from brakelab.campaign import executors

    outcome = executors.execute_run(executors.RunTask("x", None, None, 1, str(tmp_path), plan_index=0))
    assert outcome.status == "failed" and "holds no plan" in outcome.error and not outcome.fatal


def test_a_result_cached_by_another_build_of_the_same_version_is_made_again(judged, tmp_path):
    """A ``git pull`` changes the analysis and leaves the version as it was: a cached result is
    keyed by the build (the version and a digest of the package's files), and one made by
    another build is not used. A kept log is analysed again; a run whose log was not kept says
    which build made its result, and ``--resume`` runs it again."""
    import brakelab
    from brakelab.io.build import build_id
    from brakelab.report.build import write_report

    path, out = judged
    assert build_id().startswith(brakelab.__version__ + "+") and len(build_id()) == len(brakelab.__version__) + 13
    other = brakelab.__version__ + "+000000000000"
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    run = json.loads(manifest_text(copy))["runs"][0]
    cache = copy / "analysis" / f"{run['id']}.json"
    record = json.loads(cache.read_text())
    assert record["brakelab_version"] == build_id()
    record["result"]["events"][0]["stopping_distance_m"] = 99.0  # what the other build found
    cache.write_text(json.dumps({**record, "brakelab_version": other}))
    write_report(copy, formats="json")
    assert results_runs(copy)[0]["metrics"]["stopping_distance_m"] != 99.0
    assert json.loads(cache.read_text())["brakelab_version"] == build_id()  # analysed again, rewritten
    # without the log: in error, saying which build made the result; --resume makes the run again
    none = tmp_path / "none"
    run_campaign(path, none, keep_logs="none", report=False)
    run = json.loads(manifest_text(none))["runs"][0]
    cache = none / "analysis" / f"{run['id']}.json"
    cache.write_text(json.dumps({**json.loads(cache.read_text()), "brakelab_version": other}))
    outcome = write_report(none, formats="json")
    entry = next(r for r in outcome.results.runs if r.id == run["id"])
    assert entry.in_error and not entry.passed and f"another brakelab build ({other}; this is {build_id()})" in entry.error
    again = run_campaign(path, none, resume=True, keep_logs="none", report=False)
    assert (again.simulated, again.skipped) == (1, 4)
    assert json.loads(cache.read_text())["brakelab_version"] == build_id()


def test_the_build_digest_follows_the_package_files(tmp_path):
    from brakelab.io.build import source_digest

    pkg = tmp_path / "pkg"
    (pkg / "analysis").mkdir(parents=True)
    (pkg / "analysis" / "x.py").write_text("A = 1\n")
    (pkg / "data.yaml").write_text("a: 1\n")
    first = source_digest(pkg)
    (pkg / "__pycache__").mkdir()
    (pkg / "__pycache__" / "x.cpython-311.pyc").write_bytes(b"\0")
    (pkg / "notes.txt").write_text("not a source")
    assert source_digest(pkg) == first  # compiled files and other files do not count
    (pkg / "analysis" / "x.py").write_text("A = 2\n")
    assert source_digest(pkg) != first
    (pkg / "analysis" / "x.py").write_text("A = 1\n")
    assert source_digest(pkg) == first
    (pkg / "data.yaml").rename(pkg / "data2.yaml")  # a renamed file is another build
    assert source_digest(pkg) != first
