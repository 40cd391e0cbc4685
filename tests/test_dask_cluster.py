"""``brakelab run --scheduler`` against a real Dask cluster: a ``dask scheduler`` and two
``dask worker`` processes started here on 127.0.0.1 (random free ports, no dashboard), each
worker in a working directory of its own.

As root, each worker runs in a mount namespace of its own (``unshare -m``) where the client's
directory is hidden under an empty tmpfs: the workers share no disk with the client, as on a
cloud cluster, and the logs can only come back with the outcomes. The results must match
``--jobs 1`` byte for byte, and nothing may be printed on exit (no "IOLoop is closed").
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-c", "from brakelab.cli.main import app; app()"]

# five short runs, one failing its criterion (a wet stop from 60 km/h takes more than 10 m)
CAMPAIGN = """\
    name: cluster
    seed: 5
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


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO), "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}


def _can_unshare() -> bool:
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        return False
    return subprocess.run(["unshare", "-m", "true"], capture_output=True).returncode == 0


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(scheduler address, client directory, isolated): a scheduler and two workers, stopped after."""
    base = tmp_path_factory.mktemp("cluster")
    client_dir = base / "client"
    client_dir.mkdir()
    scheduler_file = base / "scheduler.json"
    procs: list[subprocess.Popen] = []
    logs = []

    def start(cmd: list[str], cwd: Path, name: str) -> None:
        log = open(base / f"{name}.log", "w")
        logs.append(log)
        procs.append(subprocess.Popen(cmd, cwd=cwd, env=_env(), stdout=log, stderr=subprocess.STDOUT))

    (base / "scheduler").mkdir()
    start(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
           "--scheduler-file", str(scheduler_file)], base / "scheduler", "scheduler")
    isolated = _can_unshare()
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() or not scheduler_file.read_text().strip():
            assert time.monotonic() < deadline, (base / "scheduler.log").read_text()
            assert procs[0].poll() is None, (base / "scheduler.log").read_text()
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        for name in ("worker1", "worker2"):
            wdir = base / name
            wdir.mkdir()
            worker = ["dask", "worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--nworkers", "1",
                      "--no-dashboard", "--local-directory", str(wdir), "--name", name]
            if isolated:  # the client's directory is an empty tmpfs in the worker's view
                worker = ["unshare", "-m", "sh", "-c",
                          f'mount --make-rprivate / && mount -t tmpfs -o size=1m tmpfs "{client_dir}" && exec "$@"',
                          "sh", *worker]
            start(worker, wdir, name)
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=120)
        yield address, client_dir, isolated
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        for log in logs:
            log.close()


def _run(campaign: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, "run", str(campaign), "--out", str(out), "--quiet", *extra], cwd=REPO, env=_env(),
                          capture_output=True, text=True, timeout=600)


def _files(out: Path) -> dict[str, bytes]:
    """Every file the campaign wrote, by path relative to the out dir; the HTML left out (its
    figures are compared through the results they draw from)."""
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and p.name != "report.html"}


@pytest.mark.slow
def test_a_real_cluster_without_a_shared_disk_gives_the_results_of_jobs_1_byte_for_byte(cluster):
    address, client_dir, isolated = cluster
    campaign = client_dir / "cluster.yaml"
    campaign.write_text(textwrap.dedent(CAMPAIGN))
    local = _run(campaign, client_dir / "local", "--jobs", "1", "--keep-logs", "failed")
    assert local.returncode == 1, local.stderr  # the wet stop fails its criterion
    remote = _run(campaign, client_dir / "remote", "--scheduler", address, "--keep-logs", "failed")
    assert remote.returncode == 1, remote.stderr
    assert "dask scheduler" not in remote.stderr  # --quiet
    for text in ("Exception ignored", "IOLoop", "Traceback"):
        assert text not in remote.stderr and text not in remote.stdout, remote.stderr
    local_files, remote_files = _files(client_dir / "local"), _files(client_dir / "remote")
    assert sorted(remote_files) == sorted(local_files)
    for name in local_files:
        assert remote_files[name] == local_files[name], name
    manifest = json.loads(local_files["manifest.json"])
    assert manifest["keep_logs"] == "failed"
    failed = [r for r in manifest["runs"] if r["case"] == "wet"]
    assert failed and all(r["log_kept"] and r["log"] for r in failed)
    assert any(name.startswith("runs/") for name in remote_files)
    if not isolated:
        pytest.skip("not root: the workers shared the client's disk (the results still matched)")


@pytest.mark.slow
def test_resume_on_the_cluster_does_no_work_and_prints_nothing_on_exit(cluster):
    address, client_dir, _ = cluster
    campaign = client_dir / "resume.yaml"
    campaign.write_text(textwrap.dedent(CAMPAIGN))
    out = client_dir / "resumed"
    first = _run(campaign, out, "--scheduler", address, "--no-report")
    assert first.returncode == 0, first.stderr
    before = _files(out)
    again = _run(campaign, out, "--scheduler", address, "--no-report", "--resume")
    assert again.returncode == 0, again.stderr
    assert "0 simulated, 5 kept from before" in again.stdout
    assert again.stderr == ""
    assert _files(out) == before
