"""A campaign's output directory: ``DIR/manifest.json`` and the logs in ``DIR/runs/``.

The manifest is rewritten atomically (temporary file, fsync, ``os.replace``) so a killed
campaign leaves either the previous or the next manifest, never half of one. Only the files a
manifest lists (run logs, their temporary files, outputs) are ever removed.
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader

from brakelab.errors import BrakelabInputError

MANIFEST_NAME = "manifest.json"
RUNS_DIR = "runs"
MANIFEST_FORMAT = "brakelab-campaign-manifest"
MANIFEST_FORMAT_VERSION = 1


def log_relpath(run_id: str) -> str:
    """Where the log of run ``run_id`` goes, relative to the output directory (POSIX)."""
    return f"{RUNS_DIR}/{run_id}.mcap"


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


def manifest_text(manifest: dict[str, Any]) -> str:
    """The manifest as JSON, one top-level key and one run per line (readable and diffable).

    Built with the C encoder: ``indent`` would select the pure-Python one, which costs about
    10 ms per write for 100 runs, and the manifest is rewritten after every run.
    """
    def dumps(value: Any) -> str:
        return json.dumps(value, allow_nan=False, ensure_ascii=False)

    lines = []
    for key, value in manifest.items():
        if key == "runs" and value:
            runs = ",\n".join(f"    {dumps(run)}" for run in value)
            lines.append(f'  "runs": [\n{runs}\n  ]')
        else:
            lines.append(f"  {dumps(key)}: {dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def write_manifest(out_dir: str | Path, manifest: dict[str, Any]) -> Path:
    """Write ``DIR/manifest.json`` atomically and return its path."""
    path = Path(out_dir) / MANIFEST_NAME
    tmp = path.with_name(f".{MANIFEST_NAME}.tmp-{os.getpid()}")
    text = manifest_text(manifest)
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
    """Files of ``DIR`` the manifest owns: run logs and their temporary files, and outputs."""
    files = []
    for run in manifest.get("runs", []):
        log = out_dir / log_relpath(run["id"])
        files.append(log)
        files.extend(_temporaries(log))
    files.extend(out_dir / rel for rel in manifest.get("outputs", []))
    return files


def remove_run_logs(out_dir: str | Path, runs: list[dict[str, Any]]) -> None:
    """Remove the logs (and leftover temporary files) of these manifest entries."""
    for path in _owned_files(Path(out_dir), {"runs": runs}):
        path.unlink(missing_ok=True)


def remove_temporaries(out_dir: str | Path, run_ids: list[str]) -> None:
    """Remove the temporary files a killed campaign left of these runs' logs (a log becomes a
    file of its own name only once complete, so a ``.<name>.tmp-<pid>`` is never a result)."""
    for run_id in run_ids:
        for path in _temporaries(Path(out_dir) / log_relpath(run_id)):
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
    if out.exists() and not out.is_dir():
        raise BrakelabInputError("the output path is a file", file=str(out), expected="a directory")
    if not out.exists() or not any(out.iterdir()):
        (out / RUNS_DIR).mkdir(parents=True, exist_ok=True)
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
    (out / RUNS_DIR).mkdir(exist_ok=True)
    if resume:
        return manifest
    for path in _owned_files(out, manifest):
        path.unlink(missing_ok=True)
    (out / MANIFEST_NAME).unlink()
    return None
