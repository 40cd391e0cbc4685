"""``brakelab run --scheduler`` against a real Dask cluster: a ``dask scheduler`` and two
``dask worker`` processes started here on 127.0.0.1 (random free ports, no dashboard), each
worker in a working directory of its own.

As root, each worker runs in a mount namespace of its own (``unshare -m``) where the client's
directory is hidden under an empty tmpfs: the workers share no disk with the client, as on a
cloud cluster, and the logs can only come back with the outcomes, or go to a storage URL that
the workers and the client reach over the network: a real S3 server (moto's) on 127.0.0.1, read
and written through s3fs. The results must match ``--jobs 1`` byte for byte, and nothing may be
printed on exit (no "IOLoop is closed").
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


S3_ENV: dict[str, str] = {}  # a local S3 server's endpoint and credentials, for the client and the workers


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO), "DASK_DISTRIBUTED__WORKER__DAEMON": "False", **S3_ENV}


@pytest.fixture(scope="module")
def s3():
    """A real S3 server (moto's, over HTTP on 127.0.0.1) with a bucket; None without moto or s3fs."""
    try:
        import s3fs  # noqa: F401
        from moto.server import ThreadedMotoServer
    except ImportError:
        yield None
        return
    import logging

    logging.getLogger("werkzeug").setLevel(logging.ERROR)  # no request lines in the test output
    server = ThreadedMotoServer(ip_address="127.0.0.1", port=0, verbose=False)
    server.start()
    _, port = server.get_host_and_port()
    S3_ENV.update(AWS_ENDPOINT_URL=f"http://127.0.0.1:{port}", AWS_ACCESS_KEY_ID="brakelab-test",
                  AWS_SECRET_ACCESS_KEY="brakelab-test", AWS_DEFAULT_REGION="us-east-1")
    saved = {k: os.environ.get(k) for k in S3_ENV}
    os.environ.update(S3_ENV)  # this process reads the bucket back with the same settings
    import fsspec

    fs = fsspec.filesystem("s3", skip_instance_cache=True)
    fs.mkdir("brakelab-campaigns")
    try:
        yield fs
    finally:
        server.stop()
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        S3_ENV.clear()


def _can_unshare() -> bool:
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        return False
    return subprocess.run(["unshare", "-m", "true"], capture_output=True).returncode == 0


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, s3):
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


def _bucket_files(fs, prefix: str) -> dict[str, bytes]:
    """Every object below ``prefix``, by path relative to it, the HTML left out (as :func:`_files`)."""
    return {key[len(prefix) + 1:]: fs.cat_file(key) for key in sorted(fs.find(prefix))
            if not key.endswith("/report.html")}


@pytest.mark.slow
def test_a_cluster_writing_to_object_storage_gives_the_results_of_jobs_1_byte_for_byte(cluster, s3, tmp_path):
    """--out s3://...: the workers write the logs they keep to the bucket themselves, the client the
    manifest, analysis results and report; the bucket then holds what a --jobs 1 local run wrote.
    A --resume on the URL does no work; brakelab report works on the URL and on a local copy."""
    if s3 is None:
        pytest.skip("needs moto and s3fs (pip install -e '.[dev]')")
    address, client_dir, isolated = cluster
    campaign = client_dir / "s3.yaml"
    campaign.write_text(textwrap.dedent(CAMPAIGN))
    local = _run(campaign, client_dir / "local-s3", "--jobs", "1")
    assert local.returncode == 1, local.stderr
    url = "s3://brakelab-campaigns/ebs/cluster"
    remote = subprocess.run([*CLI, "run", str(campaign), "--out", url, "--quiet", "--scheduler", address],
                            cwd=REPO, env=_env(), capture_output=True, text=True, timeout=600)
    assert remote.returncode == 1, remote.stderr
    assert f"manifest {url}/manifest.json" in remote.stdout
    for text in ("Exception ignored", "IOLoop", "Traceback"):
        assert text not in remote.stderr and text not in remote.stdout, remote.stderr
    local_files = _files(client_dir / "local-s3")
    bucket = _bucket_files(s3, "brakelab-campaigns/ebs/cluster")
    assert ".brakelab.lock" not in bucket  # released
    assert sorted(bucket) == sorted(local_files)
    for name in local_files:
        assert bucket[name] == local_files[name], name
    assert sum(name.startswith("runs/") for name in bucket) == 5

    from distributed import Client

    with Client(address, timeout="30s") as client:  # the workers wrote to the bucket: they loaded s3fs
        loaded = client.run(lambda: __import__("sys").modules.get("s3fs") is not None)
    assert any(loaded.values()), loaded

    again = subprocess.run([*CLI, "run", str(campaign), "--out", url, "--quiet", "--scheduler", address, "--resume"],
                           cwd=REPO, env=_env(), capture_output=True, text=True, timeout=600)
    assert again.returncode == 1, again.stderr
    assert "0 simulated, 5 kept from before" in again.stdout
    assert _bucket_files(s3, "brakelab-campaigns/ebs/cluster") == bucket

    refused = subprocess.run([*CLI, "run", str(campaign), "--out", url, "--quiet"], cwd=REPO, env=_env(),
                             capture_output=True, text=True, timeout=600)
    assert refused.returncode == 2 and "not empty" in refused.stderr, refused.stderr

    report = subprocess.run([*CLI, "report", url], cwd=REPO, env=_env(), capture_output=True, text=True, timeout=600)
    assert report.returncode == 1, report.stderr
    assert f"wrote {url}/report/results.json" in report.stdout
    assert _bucket_files(s3, "brakelab-campaigns/ebs/cluster") == bucket  # the same report again

    copy = tmp_path / "copy"
    s3.get("brakelab-campaigns/ebs/cluster/", str(copy), recursive=True)
    offline = subprocess.run([*CLI, "report", str(copy)], cwd=REPO, env=_env(), capture_output=True, text=True,
                             timeout=600)
    assert offline.returncode == 1, offline.stderr
    assert (copy / "report" / "results.json").read_bytes() == local_files["report/results.json"]
    if not isolated:
        pytest.skip("not root: the workers shared the client's disk (the results still matched)")
