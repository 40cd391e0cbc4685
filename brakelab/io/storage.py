"""Where a campaign directory lives: a local directory (the default), or a storage URL read and
written through fsspec (``s3://bucket/prefix``, ``gs://...``, ``memory://...``).

A plain path and a ``file://`` URL are a local directory and behave exactly as before
(:mod:`brakelab.io.manifest`: ``flock`` lock, temporary file then ``os.replace``).

A remote directory is worked on through a local copy, a :class:`Mirror`: the campaign runs in a
temporary local directory as it would locally, and :meth:`Mirror.push` uploads what changed
since the last push: every new or changed file first, ``manifest.json`` last, then removes the
files the local copy no longer has. So the manifest at the URL never names a file that is not
there yet, as locally. What object stores guarantee:

- each file is written by one call (``fs.pipe_file``: a single PUT, or a multipart upload that
  becomes visible only when complete, on S3 and GCS): a reader sees the previous object or the
  new one, never a part. There is no rename on an object store, so there is no temporary key;
  no fsync either: once the call returns, the store has the object.
- the lock is an object, ``.brakelab.lock`` (host, PID, a random token), made when absent and
  read back; it is advisory: two clients starting in the same instant may both pass (a store
  without conditional writes cannot do better), and a killed client leaves it behind, to be
  removed by hand once no campaign runs there (the error says so).
- the "refuse a non-empty ``--out``" rule holds on the listing of the prefix (nothing but the
  lock may be there without ``--resume`` or ``--force``).

Workers of a cluster that reach the store (any protocol but ``file``, ``local`` and
``memory``, the last living in one process) write the logs they keep straight to it
(:func:`write_url`) instead of sending their bytes back; the client downloads the kept logs the
report needs before it writes it (:meth:`Mirror.fetch_logs`).

A missing backend (``s3fs`` for ``s3://``, ``gcsfs`` for ``gs://``), an unknown protocol or a
store that cannot be reached is a :class:`BrakelabInputError` naming the option: exit 2.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import socket
import tempfile
import uuid
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from brakelab.errors import BrakelabInputError

_URL = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*(::[A-Za-z][A-Za-z0-9+.\-]*)*://")
LOCAL_PROTOCOLS = frozenset({"file", "local"})
IN_PROCESS_PROTOCOLS = frozenset({"memory"})  # not reachable from another process
CREDENTIALS_HINT = ("check the URL and the credentials: the backend reads its usual ones (for s3://, "
                    "AWS_ACCESS_KEY_ID/AWS_SECRET_ACCESS_KEY or AWS_PROFILE, and AWS_ENDPOINT_URL for a "
                    "non-AWS server; for gs://, GOOGLE_APPLICATION_CREDENTIALS)")


def is_url(text: str | os.PathLike) -> bool:
    """True for ``protocol://...`` (a plain path is not a URL)."""
    return isinstance(text, str) and bool(_URL.match(text))


def local_path(text: str | os.PathLike) -> Path | None:
    """The local directory that ``text`` names (a plain path, or a ``file://`` URL), or None
    for a URL of another protocol."""
    if not is_url(text):
        return Path(text)
    protocol, _, rest = str(text).partition("://")
    if protocol.lower() in LOCAL_PROTOCOLS:
        return Path(rest or ".").absolute()
    return None


def display(out: str | os.PathLike, rel: str = "") -> str:
    """``out`` joined with the relative POSIX path ``rel``, for messages."""
    if is_url(out) and local_path(out) is None:
        return f"{str(out).rstrip('/')}/{rel}" if rel else str(out)
    return str(Path(out) / rel) if rel else str(out)


def _option_error(message: str, url: str, option: str, suggestion: str | None = None) -> BrakelabInputError:
    return BrakelabInputError(message, file=url, field=option, suggestion=suggestion)


@dataclass
class Store:
    """A directory at a storage URL: files by POSIX path relative to it."""

    url: str  # without a trailing slash
    protocol: str
    fs: Any = field(repr=False)
    root: str
    option: str = "--out"  # the option or argument that named it, for messages

    @property
    def workers_can_reach(self) -> bool:
        """True when other machines can write here (not a local path, not in-process memory)."""
        return self.protocol not in LOCAL_PROTOCOLS | IN_PROCESS_PROTOCOLS

    def key(self, rel: str) -> str:
        return f"{self.root}/{rel}" if rel else self.root

    def url_of(self, rel: str) -> str:
        return f"{self.url}/{rel}" if rel else self.url

    def _failed(self, what: str, rel: str, exc: BaseException) -> BrakelabInputError:
        return BrakelabInputError(f"cannot {what} the storage URL ({type(exc).__name__}: {exc})",
                                  file=self.url_of(rel), field=self.option, suggestion=CREDENTIALS_HINT)

    def read_bytes(self, rel: str) -> bytes | None:
        """The file's bytes, or None when there is none."""
        try:
            return self.fs.cat_file(self.key(rel))
        except FileNotFoundError:
            return None
        except Exception as exc:
            raise self._failed("read from", rel, exc) from None

    def write_bytes(self, rel: str, data: bytes) -> None:
        """Write one file in one call (all or nothing on an object store, see the module doc)."""
        try:
            self.fs.pipe_file(self.key(rel), bytes(data))
        except Exception as exc:
            raise self._failed("write to", rel, exc) from None

    def put_file(self, rel: str, path: str | Path) -> None:
        """Upload a local file (one call, as :meth:`write_bytes`)."""
        try:
            self.fs.put_file(str(path), self.key(rel))
        except Exception as exc:
            raise self._failed("write to", rel, exc) from None

    def get_file(self, rel: str, path: str | Path) -> bool:
        """Download into ``path`` (a temporary name, then renamed); False when there is none."""
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(f".{target.name}.tmp-{os.getpid()}")
        try:
            self.fs.get_file(self.key(rel), str(tmp))
            os.replace(tmp, target)
            return True
        except FileNotFoundError:
            return False
        except Exception as exc:
            raise self._failed("read from", rel, exc) from None
        finally:
            tmp.unlink(missing_ok=True)

    def remove(self, rels: Iterable[str]) -> None:
        for rel in rels:
            try:
                self.fs.rm_file(self.key(rel))
            except FileNotFoundError:
                pass
            except Exception as exc:
                raise self._failed("remove from", rel, exc) from None

    def listing(self) -> list[str]:
        """Every file under the directory, relative, sorted."""
        try:
            found = self.fs.find(self.root)
        except FileNotFoundError:
            return []
        except Exception as exc:
            raise self._failed("list", "", exc) from None
        prefix = self.fs._strip_protocol(self.root).rstrip("/") + "/"
        rels = []
        for name in found:
            name = self.fs._strip_protocol(name)
            if name.startswith(prefix):
                rels.append(name[len(prefix):])
        return sorted(rels)


def open_store(url: str, option: str = "--out") -> Store:
    """The store of a URL (not a local path); a BrakelabInputError naming ``option`` for an
    unknown protocol, a backend that is not installed, or a URL without a path."""
    try:
        import fsspec
        from fsspec.registry import known_implementations, registry
    except ImportError:  # pragma: no cover - a dependency of brakelab
        raise _option_error("storage URLs need fsspec", url, option, "pip install fsspec") from None
    protocol = url.split("://", 1)[0].split("::")[-1].lower()
    if protocol not in known_implementations and protocol not in registry:
        raise _option_error(f"unknown storage protocol '{protocol}'", url, option,
                            "use a local directory, or a URL fsspec knows, e.g. s3://bucket/prefix, "
                            "gs://bucket/prefix, memory://name")
    try:
        fs, root = fsspec.core.url_to_fs(url)
    except ImportError as exc:
        hint = known_implementations.get(protocol, {}).get("err") or str(exc)
        raise _option_error(f"no fsspec backend installed for '{protocol}://' ({hint})", url, option,
                            f"install it (e.g. pip install {_package(protocol)}) where brakelab runs, "
                            "and on the cluster's workers") from None
    except Exception as exc:
        raise _option_error(f"not a usable storage URL ({type(exc).__name__}: {exc})", url, option) from None
    root = root.rstrip("/")
    if not root.strip("/"):
        raise _option_error("the storage URL names no directory", url, option,
                            "give a bucket and a prefix, e.g. s3://bucket/campaigns/ebs")
    return Store(url.rstrip("/"), protocol, fs, root, option)


def _package(protocol: str) -> str:
    return {"s3": "s3fs", "s3a": "s3fs", "gs": "gcsfs", "gcs": "gcsfs", "abfs": "adlfs", "az": "adlfs",
            "sftp": "paramiko", "ssh": "paramiko"}.get(protocol, f"the fsspec backend for {protocol}")


def remote_store(out: str | os.PathLike, option: str = "--out") -> Store | None:
    """The store of ``out`` when it is a URL that is not a local directory, else None."""
    if local_path(out) is not None:
        return None
    return open_store(str(out), option)


def write_local(out_dir: str | Path, rel: str, data: bytes) -> Path:
    """Write a file of a local campaign directory atomically: ``.<name>.tmp-<pid>``, then
    renamed (the temporary name is the one :func:`brakelab.io.manifest.remove_temporaries`
    clears after a kill)."""
    path = Path(out_dir) / rel
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def remove_local(out_dir: str | Path, rel: str) -> None:
    """Remove a file of a local campaign directory (none there is fine)."""
    (Path(out_dir) / rel).unlink(missing_ok=True)


def write_url(url: str, rel: str, data: bytes) -> None:
    """Write one file below a storage URL (a cluster worker writing a log it keeps)."""
    open_store(url).write_bytes(rel, data)


def _hidden(rel: str) -> bool:
    """Lock and temporary files (``.name...``) are never copied."""
    return rel.rsplit("/", 1)[-1].startswith(".")


@dataclass
class Mirror:
    """A remote campaign directory worked on through a local copy (see the module doc)."""

    store: Store
    local: Path
    known: dict[str, tuple[int, int]] = field(default_factory=dict)  # files local and remote share: size, mtime

    def _stat(self, rel: str) -> tuple[int, int]:
        st = (self.local / rel).stat()
        return st.st_size, st.st_mtime_ns

    def download(self, rels: Iterable[str]) -> list[str]:
        """Copy these files from the store into the local copy; the ones that were there."""
        got = []
        for rel in rels:
            if self.store.get_file(rel, self.local / rel):
                self.known[rel] = self._stat(rel)
                got.append(rel)
        return got

    def fetch_logs(self, entries: Iterable[dict[str, Any]]) -> None:
        """Download the kept logs (``log`` of each manifest entry) the local copy lacks: the
        logs cluster workers wrote to the store themselves."""
        self.download(e["log"] for e in entries
                      if isinstance(e.get("log"), str) and not (self.local / e["log"]).is_file())

    def push(self) -> None:
        """Upload what changed (the manifest last), then remove what the local copy removed."""
        from brakelab.io.manifest import MANIFEST_NAME

        present = {}
        for path in sorted(self.local.rglob("*")):
            rel = path.relative_to(self.local).as_posix()
            if path.is_file() and not _hidden(rel):
                present[rel] = self._stat(rel)
        changed = [rel for rel, stat in present.items() if self.known.get(rel) != stat]
        for rel in sorted(changed, key=lambda r: r == MANIFEST_NAME):
            self.store.put_file(rel, self.local / rel)
            self.known[rel] = present[rel]
        gone = sorted(set(self.known) - set(present))
        self.store.remove(gone)
        for rel in gone:
            del self.known[rel]

    def open(self, *, resume: bool, force: bool) -> None:
        """Check the remote directory as :func:`brakelab.io.manifest.check_out_dir` checks a
        local one; with ``resume``, copy the files its manifest owns into the local copy; with
        ``force``, remove them (and the manifest) from the store."""
        manifest = check_remote_out(self.store, resume=resume, force=force, local=self.local)
        if manifest is None:
            return
        owned = owned_files(manifest)
        if force:
            from brakelab.io.manifest import MANIFEST_NAME

            self.store.remove([*owned, MANIFEST_NAME])
            (self.local / MANIFEST_NAME).unlink()
            self.known.clear()
            return
        there = set(self.store.listing())  # one listing, not a request per file that may not be there
        self.download(rel for rel in owned if rel in there)


def owned_files(manifest: dict[str, Any]) -> list[str]:
    """The files a manifest owns, relative: each run's log and analysis results, the outputs."""
    from brakelab.io.manifest import analysis_relpath, log_relpath

    rels = []
    for run in manifest.get("runs", []):
        rels += [log_relpath(run["id"]), analysis_relpath(run["id"])]
    rels += [rel for rel in manifest.get("outputs", []) if isinstance(rel, str)]
    return list(dict.fromkeys(rels))


def check_remote_out(store: Store, *, resume: bool, force: bool, local: Path | None = None
                     ) -> dict[str, Any] | None:
    """Refuse a remote directory that is not empty without ``resume`` or ``force``, or that
    holds no manifest; return its manifest (copied into ``local`` when given), or None."""
    from brakelab.io.manifest import LOCK_NAME, MANIFEST_NAME, read_manifest

    if resume and force:
        raise BrakelabInputError("--resume and --force exclude each other", field="--out", found=store.url)
    files = [rel for rel in store.listing() if rel != LOCK_NAME]
    if not files:
        return None
    if not (resume or force):
        raise BrakelabInputError(
            "the output URL is not empty; nothing was written", file=store.url,
            suggestion="use --resume to complete it, --force to replace its campaign outputs, or another --out")
    data = store.read_bytes(MANIFEST_NAME)
    if data is None:
        raise BrakelabInputError(
            f"the output URL is not empty and holds no {MANIFEST_NAME}; refusing to write into it", file=store.url,
            suggestion="choose an empty or new --out")
    with contextlib.ExitStack() as stack:
        where = local if local is not None else Path(stack.enter_context(tempfile.TemporaryDirectory()))
        (where / MANIFEST_NAME).write_bytes(data)
        try:
            return read_manifest(where)
        except BrakelabInputError as exc:
            raise BrakelabInputError(exc.message, file=store.url_of(MANIFEST_NAME), field=exc.field,
                                     expected=exc.expected, found=exc.found) from None


def check_out(out: str | os.PathLike, *, resume: bool, force: bool) -> dict[str, Any] | None:
    """:func:`brakelab.io.manifest.check_out_dir` for a local directory or a storage URL."""
    store = remote_store(out)
    if store is None:
        from brakelab.io.manifest import check_out_dir

        return check_out_dir(local_path(out), resume=resume, force=force)
    return check_remote_out(store, resume=resume, force=force)


@contextlib.contextmanager
def store_lock(store: Store) -> Iterator[None]:
    """Hold the advisory lock object ``.brakelab.lock`` of a remote directory (module doc)."""
    from brakelab.io.manifest import LOCK_NAME

    holder = store.read_bytes(LOCK_NAME)
    if holder is not None:
        raise BrakelabInputError(
            f"the output URL is in use by another brakelab process ({holder.decode(errors='replace').split()[:2]}); "
            "nothing was changed", file=store.url,
            suggestion=f"wait for it to finish, or choose another --out; if no campaign runs there (a client was "
                       f"killed), remove {store.url_of(LOCK_NAME)}")
    token = f"{socket.gethostname()} {os.getpid()} {uuid.uuid4().hex}\n".encode()
    store.write_bytes(LOCK_NAME, token)
    if store.read_bytes(LOCK_NAME) != token:
        raise BrakelabInputError("the output URL was locked by another brakelab process at the same moment; "
                                 "nothing was changed", file=store.url, suggestion="choose another --out")
    try:
        yield
    finally:
        if store.read_bytes(LOCK_NAME) == token:
            store.remove([LOCK_NAME])


@contextlib.contextmanager
def remote_out_dir(store: Store, *, resume: bool, force: bool) -> Iterator[Mirror]:
    """A remote campaign directory, locked, checked and (``resume``) copied into a temporary
    local directory, removed at the end; the caller pushes what it writes."""
    local = Path(tempfile.mkdtemp(prefix="brakelab-out-"))
    try:
        with store_lock(store):
            mirror = Mirror(store, local)
            mirror.open(resume=resume, force=force)
            yield mirror
    finally:
        shutil.rmtree(local, ignore_errors=True)


@contextlib.contextmanager
def remote_report_dir(store: Store) -> Iterator[Mirror]:
    """A remote campaign directory copied for ``brakelab report``: the manifest, the runs'
    analysis results, their kept logs and the report; the caller pushes the new report."""
    from brakelab.io.manifest import MANIFEST_NAME, read_manifest

    local = Path(tempfile.mkdtemp(prefix="brakelab-report-"))
    try:
        mirror = Mirror(store, local)
        if not mirror.download([MANIFEST_NAME]):
            raise BrakelabInputError(f"not a campaign output directory: no {MANIFEST_NAME}", file=store.url,
                                     suggestion="run 'brakelab run CAMPAIGN --out URL' first")
        manifest = read_manifest(local) or {}
        there = set(store.listing())
        mirror.download(rel for rel in owned_files(manifest) if rel in there)
        yield mirror
    finally:
        shutil.rmtree(local, ignore_errors=True)
