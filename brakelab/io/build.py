"""Which build of brakelab made a cached result: its version and a digest of its own files.

brakelab is installed from a git checkout (``pip install -e .``) as often as from a release, so
the version alone does not say which code analysed a run: a ``git pull`` changes the analysis and
leaves the version as it was. A cached analysis result (``DIR/analysis/<run id>.json``) and the
report of a campaign are therefore keyed by :func:`build_id`, the version and a digest of the
package's Python sources and data files (vehicle data, bundled campaigns): any change to them
makes the cache stale, and a kept log is analysed again. Read once per process.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from brakelab import __version__

_SUFFIXES = (".py", ".yaml", ".yml", ".json", ".csv")


def source_digest(root: str | Path) -> str:
    """sha256 (hex) of the source and data files under ``root``: each file's path relative to
    ``root`` and its bytes, in path order (``__pycache__`` left out). OSError when unreadable."""
    root = Path(root)
    digest = hashlib.sha256()
    files = sorted(p for p in root.rglob("*") if p.suffix in _SUFFIXES and "__pycache__" not in p.parts and p.is_file())
    for path in files:
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


@functools.cache
def build_id() -> str:
    """``<version>+<12 hex digits>``: the version and the :func:`source_digest` of the installed
    package. The version alone when the sources cannot be read."""
    try:
        return f"{__version__}+{source_digest(Path(__file__).resolve().parents[1])[:12]}"
    except OSError:
        return __version__
