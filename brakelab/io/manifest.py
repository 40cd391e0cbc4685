"""A campaign's output directory: ``DIR/manifest.json``, the logs in ``DIR/runs/`` and each
run's compact analysis results in ``DIR/analysis/``.

The manifest is rewritten atomically (temporary file, fsync, ``os.replace``) so a killed
campaign leaves either the previous or the next manifest, never half of one. Only the files a
manifest lists (run logs, their analysis results, temporary files, outputs) are ever removed.

While a campaign runs, ``DIR/.brakelab.lock`` (holding the PID) is locked with ``flock``: a
second process on the same directory is refused with that PID (:func:`lock_out_dir`).
A full disk, a read-only directory or a missing permission is a :class:`BrakelabInputError`
naming the path (:func:`out_dir_error`), never an OSError traceback.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import orjson
from mcap.exceptions import McapError
from mcap.reader import make_reader

from brakelab.errors import BrakelabInputError

MANIFEST_NAME = "manifest.json"
RUNS_DIR = "runs"
ANALYSIS_DIR = "analysis"
LOCK_NAME = ".brakelab.lock"
MANIFEST_FORMAT = "brakelab-campaign-manifest"
MANIFEST_FORMAT_VERSION = 1
ANALYSIS_FORMAT = "brakelab-run-analysis"
KEEP_LOGS = ("all", "failed", "none")

# errors of the output directory itself (not of one run): the campaign stops, exit 2
OUT_DIR_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM})


def is_out_dir_error(exc: BaseException) -> bool:
    """True for an OSError that no run can get past: disk full, quota, read-only, permission."""
    return isinstance(exc, OSError) and exc.errno in OUT_DIR_ERRNOS


def out_dir_error(exc: OSError, out_dir: str | Path) -> BrakelabInputError:
    """The user-facing error for a write into the output directory that failed."""
    what = {errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is exceeded",
            errno.EROFS: "the file system is read-only", errno.EACCES: "permission denied",
            errno.EPERM: "operation not permitted"}.get(exc.errno, exc.strerror or str(exc))
    where = f" ({exc.filename})" if exc.filename and str(exc.filename) != str(out_dir) else ""
    return BrakelabInputError(
        f"cannot write into the output directory: {what}{where}",
        file=str(out_dir),
        suggestion="free space or choose a writable --out; the manifest lists every run finished so far, "
                   "--resume completes the campaign",
    )


def log_relpath(run_id: str) -> str:
    """Where the log of run ``run_id`` goes, relative to the output directory (POSIX)."""
    return f"{RUNS_DIR}/{run_id}.mcap"


def analysis_relpath(run_id: str) -> str:
    """Where the compact analysis results of run ``run_id`` go, relative to the output directory."""
    return f"{ANALYSIS_DIR}/{run_id}.json"


# what the manifest entry of a run holds: not repeated in its analysis record (the manifest's win)
MANIFEST_RESULT_KEYS = ("case", "parameters", "seed", "status", "log", "log_sha256")


def analysis_record(result: dict[str, Any], log_sha256: str, criteria: dict[str, Any], version: str) -> bytes:
    """The bytes of ``DIR/analysis/<run id>.json``: the RunResult JSON of one run, keyed by
    what it was computed from (the log's sha256, the criteria, the brakelab version). Compact
    (about 3.4 kB a run): no spaces, the run's ``metrics`` left out when they are those of its
    first event (:func:`read_analysis` puts them back), and the keys its manifest entry holds
    (:data:`MANIFEST_RESULT_KEYS`: the reader takes them from there)."""
    events = result.get("events")
    same = bool(events) and "metrics" in result and result["metrics"] == events[0]  # the first event's
    result = {key: value for key, value in result.items()
              if key not in MANIFEST_RESULT_KEYS and not (same and key == "metrics")}
    record = {"format": ANALYSIS_FORMAT, "brakelab_version": version, "log_sha256": log_sha256,
              "criteria": criteria, "result": result}
    return (json.dumps(record, allow_nan=False, ensure_ascii=False, separators=(",", ":")) + "\n").encode()


def write_analysis(out_dir: str | Path, run_id: str, data: bytes) -> Path:
    """Write a run's analysis record (bytes of :func:`analysis_record`) atomically (temporary
    file, then renamed; plain ``os`` calls: the campaign's process writes one per run)."""
    directory = os.path.join(out_dir, ANALYSIS_DIR)
    path = os.path.join(directory, f"{run_id}.json")  # analysis_relpath
    tmp = os.path.join(directory, f".{run_id}.json.tmp-{os.getpid()}")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC, 0o666)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except FileNotFoundError:  # the analysis directory of an output directory made before it existed
        os.makedirs(directory, exist_ok=True)
        return write_analysis(out_dir, run_id, data)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return Path(path)


def _analysis_file(out_dir: str | Path, run_id: str) -> dict[str, Any] | None:
    """The analysis record of a run as read (a dict of the format :data:`ANALYSIS_FORMAT`), or
    None when there is none, or it is unreadable or of another format."""
    path = os.path.join(out_dir, ANALYSIS_DIR, f"{run_id}.json")  # analysis_relpath; a report reads thousands
    try:  # orjson: the same values as json.loads for what analysis_record writes, in a third of the time; it
        with open(path, "rb") as stream:  # refuses NaN/Infinity, which analysis_record never writes (stale: None)
            record = orjson.loads(stream.read())
    except (OSError, ValueError):  # orjson.JSONDecodeError is a ValueError
        return None
    if not isinstance(record, dict) or record.get("format") != ANALYSIS_FORMAT:
        return None
    return record


def read_analysis(out_dir: str | Path, run_id: str, *, log_sha256: str | None, criteria: dict[str, Any],
                  version: str) -> dict[str, Any] | None:
    """The cached RunResult JSON of a run, or None when there is none or it is stale: made by
    another brakelab build (``version``: :func:`brakelab.io.build.build_id`), from another log
    (sha256) or for other criteria, or unreadable. Without the keys of
    :data:`MANIFEST_RESULT_KEYS`: the caller takes them from the manifest."""
    record = _analysis_file(out_dir, run_id)
    if record is None:
        return None
    if (record.get("brakelab_version") != version or not log_sha256 or record.get("log_sha256") != log_sha256
            or record.get("criteria") != criteria):
        return None
    result = record.get("result")
    if not isinstance(result, dict) or result.get("id") != run_id:
        return None
    events = result.get("events")
    if "metrics" not in result and isinstance(events, list) and events and isinstance(events[0], dict):
        result["metrics"] = dict(events[0])
    return result


def analysis_build(out_dir: str | Path, run_id: str) -> str | None:
    """The brakelab build recorded in a run's analysis record (``brakelab_version``), or None
    when there is no readable record: to say why a cached result was not used."""
    record = _analysis_file(out_dir, run_id)
    version = record.get("brakelab_version") if record is not None else None
    return version if isinstance(version, str) else None


def file_sha256(path: str | Path) -> str:
    """sha256 of a file's bytes, hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def log_is_complete(path: str | Path) -> bool:
    """True when ``path`` is an MCAP file whose footer and summary section read back."""
    try:
        with open(path, "rb") as stream:
            summary = make_reader(stream).get_summary()
    except (McapError, struct.error, EOFError, ValueError, OSError):
        return False
    return summary is not None and summary.statistics is not None


def manifest_dumps(value: Any) -> str:
    """One manifest value as compact-ish JSON (the C encoder: ``indent`` would select the
    pure-Python one, which costs about 10 ms per write for 100 runs)."""
    return json.dumps(value, allow_nan=False, ensure_ascii=False)


RUN_INDENT = "    "  # before each run's line in the manifest


def manifest_text(manifest: dict[str, Any], run_lines: list[str] | None = None, *, indented: bool = False) -> str:
    """The manifest as JSON, one top-level key and one run per line (readable and diffable).

    ``run_lines``: the runs already encoded by :func:`manifest_dumps` (the runner keeps them,
    as a run's entry changes once, so that a rewrite of 10,000 runs is a join, not 10,000
    encodings); ``indented``: each of them starts with :data:`RUN_INDENT` already.
    """
    lines = []
    for key, value in manifest.items():
        if key == "runs" and value:
            encoded = run_lines if run_lines is not None else [manifest_dumps(run) for run in value]
            runs = ",\n".join(encoded if indented and run_lines is not None else (RUN_INDENT + line for line in encoded))
            lines.append(f'  "runs": [\n{runs}\n  ]')
        else:
            lines.append(f"  {manifest_dumps(key)}: {manifest_dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def write_manifest(out_dir: str | Path, manifest: dict[str, Any], run_lines: list[str] | None = None) -> Path:
    """Write ``DIR/manifest.json`` atomically and return its path."""
    return write_manifest_text(out_dir, manifest_text(manifest, run_lines))


def write_manifest_text(out_dir: str | Path, text: str) -> Path:
    """Write ``DIR/manifest.json`` (the text of :func:`manifest_text`) atomically."""
    path = Path(out_dir) / MANIFEST_NAME
    tmp = path.with_name(f".{MANIFEST_NAME}.tmp-{os.getpid()}")
    try:
        with open(tmp, "w", encoding="utf-8") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_manifest(out_dir: str | Path) -> dict[str, Any] | None:
    """The manifest of ``DIR``, or None when there is none."""
    path = Path(out_dir) / MANIFEST_NAME
    if not path.is_file():
        return None
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise BrakelabInputError(f"not a readable manifest ({exc})", file=str(path)) from None
    if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
        found = manifest.get("format") if isinstance(manifest, dict) else type(manifest).__name__
        raise BrakelabInputError("not a brakelab campaign manifest", file=str(path), field="format",
                                 expected=MANIFEST_FORMAT, found=found)
    from brakelab.io.manifest_check import check_manifest  # schema, paths inside DIR, unique ids

    return check_manifest(manifest, path)


def _temporaries(log: Path) -> list[Path]:
    """The temporary files of writers of ``log`` (``.<name>.tmp-<pid>``, see :func:`write_log`)."""
    return sorted(log.parent.glob(f".{log.name}.tmp-*"))


def _owned_files(out_dir: Path, manifest: dict[str, Any]) -> list[Path]:
    """Files of ``DIR`` the manifest owns: run logs and analysis results with their temporary
    files, and outputs."""
    files = []
    for run in manifest.get("runs", []):
        for rel in (log_relpath(run["id"]), analysis_relpath(run["id"])):
            path = out_dir / rel
            files.append(path)
            files.extend(_temporaries(path))
    files.extend(out_dir / rel for rel in manifest.get("outputs", []))
    return files


def remove_manifest_temporaries(out_dir: str | Path) -> None:
    """Remove ``.manifest.json.tmp-<pid>`` files a killed writer left (call under the lock)."""
    for path in Path(out_dir).glob(f".{MANIFEST_NAME}.tmp-*"):
        path.unlink(missing_ok=True)


def remove_run_logs(out_dir: str | Path, runs: list[dict[str, Any]]) -> None:
    """Remove the logs (and leftover temporary files) of these manifest entries."""
    for path in _owned_files(Path(out_dir), {"runs": runs}):
        path.unlink(missing_ok=True)


def remove_temporaries(out_dir: str | Path, run_ids: list[str]) -> None:
    """Remove the temporary files a killed campaign left of these runs' logs (a log becomes a
    file of its own name only once complete, so a ``.<name>.tmp-<pid>`` is never a result)."""
    for run_id in run_ids:
        for rel in (log_relpath(run_id), analysis_relpath(run_id)):
            for path in _temporaries(Path(out_dir) / rel):
                path.unlink(missing_ok=True)


def open_out_dir(out_dir: str | Path, *, resume: bool, force: bool) -> dict[str, Any] | None:
    """Make ``DIR`` ready for a campaign; return the manifest to resume from, or None.

    A missing or empty directory is created. A non-empty one needs ``resume`` (its manifest is
    returned) or ``force`` (the files its manifest owns and the manifest are removed, nothing
    else). Either way it must hold a manifest: other files are never touched.
    """
    out = Path(out_dir)
    if resume and force:
        raise BrakelabInputError("--resume and --force exclude each other", field="--out", found=str(out))
    manifest = check_out_dir(out, resume=resume, force=force)
    try:
        (out / RUNS_DIR).mkdir(parents=True, exist_ok=True)
        (out / ANALYSIS_DIR).mkdir(exist_ok=True)
        remove_manifest_temporaries(out)
        if manifest is None or resume:
            return manifest
        for path in _owned_files(out, manifest):
            path.unlink(missing_ok=True)
        (out / MANIFEST_NAME).unlink()
    except OSError as exc:
        if is_out_dir_error(exc):
            raise out_dir_error(exc, out) from None
        raise
    return None


def _is_empty(out: Path) -> bool:
    """No file but the lock file (and empty ``runs/`` and ``analysis/`` directories)."""
    for child in out.iterdir():
        if child.name == LOCK_NAME:
            continue
        if child.name in (RUNS_DIR, ANALYSIS_DIR) and child.is_dir() and not any(child.iterdir()):
            continue
        return False
    return True


def check_out_dir(out_dir: str | Path, *, resume: bool, force: bool) -> dict[str, Any] | None:
    """Refuse an output directory that :func:`open_out_dir` would refuse, changing nothing;
    return the manifest to resume from (or the one ``force`` replaces), or None."""
    out = Path(out_dir)
    if resume and force:
        raise BrakelabInputError("--resume and --force exclude each other", field="--out", found=str(out))
    if out.exists() and not out.is_dir():
        raise BrakelabInputError("the output path is a file", file=str(out), expected="a directory")
    if not out.exists() or _is_empty(out):
        return None
    if not (resume or force):
        raise BrakelabInputError(
            "the output directory is not empty; nothing was written",
            file=str(out),
            suggestion="use --resume to complete it, --force to replace its campaign outputs, or another --out",
        )
    manifest = read_manifest(out)
    if manifest is None:
        raise BrakelabInputError(
            f"the output directory is not empty and holds no {MANIFEST_NAME}; refusing to write into it",
            file=str(out),
            suggestion="choose an empty or new --out directory",
        )
    return manifest


@contextlib.contextmanager
def lock_out_dir(out_dir: str | Path) -> Iterator[Path]:
    """Hold ``DIR/.brakelab.lock`` (created with the directory when missing) for a campaign.

    The lock is an exclusive ``flock``; the file holds the PID of its holder. A second process
    gets a BrakelabInputError naming that PID. The file is removed on release.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BrakelabInputError("the output path is a file", file=str(out), expected="a directory")
    path = out / LOCK_NAME
    try:
        out.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise BrakelabInputError(
                    f"the output directory is in use by another brakelab process (PID {holder}); nothing was changed",
                    file=str(out), suggestion="wait for it to finish, or choose another --out",
                ) from None
            try:  # the holder before us may have removed the file after we opened it: lock the new one
                same = os.stat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    except OSError as exc:
        if is_out_dir_error(exc):
            raise out_dir_error(exc, out) from None
        raise
    try:
        yield path
    finally:
        with contextlib.suppress(OSError):
            path.unlink()
        os.close(fd)
