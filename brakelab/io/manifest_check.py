"""Check a campaign manifest read back from disk: its schema, its paths, its logs' hashes.

``brakelab report DIR`` and ``brakelab run --resume/--force`` trust ``DIR/manifest.json``
only after :func:`check_manifest`:

- the schema (pydantic): ``runs`` a list of entries, each ``id`` a plain file name,
  ``status`` one of pending/done/failed, ``log`` and ``log_sha256`` text or null (a sha256 of
  64 hex digits), ``criteria`` a mapping, ``outputs`` a list of paths. Keys this version does
  not know are kept (a newer writer may add some); wrong types are an error naming the key
  path, e.g. ``manifest.json: runs.3.log: Input should be a valid string (found 123)``;
- every path the manifest names (``log``, ``outputs``) is relative and resolves inside DIR
  (``../../etc/passwd`` or ``/etc/passwd`` are refused: a manifest never makes brakelab read
  or remove a file elsewhere); run ids are unique.

:func:`run_log_path` and :func:`log_hash_problem` are the per-run checks of the report: a log
whose sha256 differs from the one the manifest recorded puts that run in error (it is not
the log the campaign wrote for this run, so its criteria cannot be judged on it).
"""

from __future__ import annotations

import errno
import os
import re
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, ValidationError, field_validator

from brakelab.errors import BrakelabInputError
from brakelab.io.validation import raise_for_validation

_SAFE_ID = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


class _Open(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)


# a path every check below lets through as it is: '/'-separated names of letters, digits and
# '_.-', none starting with '.' (so no '..', no drive, no root); matched first (a report checks
# the log path of every run kept, pathlib's parse costs 10 us a path)
_PLAIN_RELATIVE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*(?:/[A-Za-z0-9_][A-Za-z0-9_.-]*)*")


def _relative_path(value: str | None) -> str | None:
    if value is None:
        return None
    if type(value) is str and _PLAIN_RELATIVE.fullmatch(value):
        return value
    if not value or "\x00" in value:
        raise ValueError("a path must be non-empty text")
    if PurePosixPath(value).is_absolute() or PureWindowsPath(value).is_absolute() or PureWindowsPath(value).drive:
        raise ValueError(f"an absolute path ({value!r}); paths in a manifest are relative to its directory")
    if ".." in PurePosixPath(value.replace("\\", "/")).parts:
        raise ValueError(f"the path {value!r} leaves the campaign directory ('..')")
    return value


class ManifestRun(_Open):
    """One run of the manifest, as the runner writes it."""

    id: StrictStr
    case: StrictStr = ""
    parameters: dict[str, Any] = {}
    seed: StrictInt | None = None
    status: Literal["pending", "done", "failed"]
    error: StrictStr | None = None
    log: StrictStr | None = None
    log_sha256: StrictStr | None = Field(None, pattern=r"^[0-9a-f]{64}$")
    criteria: dict[str, Any] = {}

    @field_validator("id")
    @classmethod
    def _id(cls, value: str) -> str:
        if not _SAFE_ID.fullmatch(value):
            raise ValueError(f"a run id is a plain file name (letters, digits, '_', '-', '.'), found {value!r}")
        return value

    @field_validator("log")
    @classmethod
    def _log(cls, value: str | None) -> str | None:
        return _relative_path(value)


class ManifestCampaign(_Open):
    name: StrictStr = ""
    file: StrictStr | None = None
    sha256: StrictStr | None = None


class Manifest(_Open):
    """``DIR/manifest.json``."""

    format: StrictStr
    format_version: StrictInt = 1
    campaign: ManifestCampaign = ManifestCampaign()
    counts: dict[str, StrictInt] = {}
    runs: list[ManifestRun]
    outputs: list[StrictStr] = []

    @field_validator("outputs")
    @classmethod
    def _outputs(cls, value: list[str]) -> list[str]:
        for item in value:
            _relative_path(item)
        return value


def _resolved(path: str) -> str:
    """``Path(path).resolve()`` as text: ``os.path.realpath``, and a symbolic link loop a
    RuntimeError, as pathlib raises it (without pathlib's objects: a report checks the log
    path of every run kept, a worker that of every run)."""
    resolved = os.path.realpath(path)
    try:
        os.stat(resolved)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise RuntimeError(f"Symlink loop from {exc.filename!r}") from None
    return resolved


def _inside(out_dir: str | Path, relative: str, base: str | None = None) -> str | None:
    """``out_dir / relative`` when it resolves (symbolic links followed) inside ``out_dir``
    (``base``: ``out_dir`` resolved already, by :func:`resolved_dir`)."""
    base = base if base is not None else _resolved(os.fspath(out_dir))
    path = _resolved(os.path.join(base, relative))
    return path if path == base or path.startswith(base if base.endswith(os.sep) else base + os.sep) else None


def check_manifest(data: Any, path: str | Path) -> dict[str, Any]:
    """``data`` (the parsed JSON of ``path``) if it is a valid manifest, else BrakelabInputError."""
    label = str(path)
    try:
        Manifest.model_validate(data)
    except ValidationError as err:
        raise_for_validation(err, Manifest, file=label)
    out_dir = Path(path).parent
    base = resolved_dir(out_dir)
    seen: dict[str, int] = {}
    for i, run in enumerate(data["runs"]):
        if run["id"] in seen:
            raise BrakelabInputError(f"run id {run['id']!r} is also run {seen[run['id']]}", file=label,
                                     field=f"runs.{i}.id")
        seen[run["id"]] = i
        log = run.get("log")
        if log is not None and _inside(out_dir, log, base) is None:
            raise BrakelabInputError("the log path resolves outside the campaign directory", file=label,
                                     field=f"runs.{i}.log", found=log)
    for i, rel in enumerate(data.get("outputs") or []):
        if _inside(out_dir, rel, base) is None:
            raise BrakelabInputError("the output path resolves outside the campaign directory", file=label,
                                     field=f"outputs.{i}", found=rel)
    return data


def resolved_dir(out_dir: str | Path) -> str:
    """``out_dir`` resolved (symbolic links followed), as :func:`run_log_path` takes it to check
    many runs' logs against it."""
    return _resolved(os.fspath(out_dir))


def run_log_path(out_dir: str | Path, log: str, base: str | None = None) -> Path:
    """The file of a run's ``log`` (relative to ``out_dir``); BrakelabInputError when the path is
    absolute or resolves outside ``out_dir`` (also for an entry that did not come through
    :func:`check_manifest`). ``base``: :func:`resolved_dir` of ``out_dir``, when known."""
    try:
        _relative_path(log)
    except ValueError as exc:
        raise BrakelabInputError(str(exc), field="log", found=log) from None
    path = _inside(out_dir, log, base)
    if path is None:
        raise BrakelabInputError("the log path resolves outside the campaign directory", field="log", found=log)
    return Path(out_dir) / log


def log_hash_problem(found_sha256: str, recorded_sha256: str | None) -> str | None:
    """The error of a run whose log is not the one the manifest recorded, else None."""
    if recorded_sha256 and found_sha256 != recorded_sha256:
        return (f"the log is not the one the campaign wrote for this run (sha256 {found_sha256[:12]}, "
                f"manifest {recorded_sha256[:12]}); its criteria are not judged on it")
    return None
