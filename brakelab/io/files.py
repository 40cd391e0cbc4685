"""Writing output files: atomically (temporary name, then rename), never over a user's file
unless told to; and the JSON-ready form of result data written to them."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from brakelab.errors import BrakelabInputError


def check_writable(out_dir: str | Path, names: Iterable[str], *, overwrite: bool) -> list[Path]:
    """The target paths; a BrakelabInputError if ``out_dir`` is a file, or (without
    ``overwrite``) if any target exists already."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BrakelabInputError("the output path is a file", file=str(out), expected="a directory")
    targets = [out / name for name in names]
    existing = [p for p in targets if p.exists()]
    if existing and not overwrite:
        raise BrakelabInputError(
            "file exists already; nothing was written",
            file=str(existing[0]),
            suggestion="use --force to replace it, or another --out",
        )
    return targets


def write_files(out_dir: str | Path, files: Mapping[str, bytes | Iterable[bytes]], *, overwrite: bool) -> list[Path]:
    """Write ``files`` (name -> bytes, or an iterable of bytes written piece by piece) into
    ``out_dir`` atomically (temporary name, rename).

    Without ``overwrite`` nothing is written when any of them exists already.
    """
    targets = check_writable(out_dir, files, overwrite=overwrite)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    for path, data in zip(targets, files.values()):
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        try:
            with open(tmp, "wb") as stream:
                if isinstance(data, (bytes, bytearray, memoryview)):
                    stream.write(data)
                else:
                    for piece in data:
                        stream.write(piece)
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
    return targets


class _GFormats(dict):
    """digits -> the %-format of a float at that many significant digits ("%.10g")."""

    def __missing__(self, digits: int) -> str:
        self[digits] = spec = f"%.{digits}g"
        return spec


_G_FORMATS = _GFormats()


def plain(obj: Any, digits: int = 10) -> Any:
    """JSON-ready copy: numpy scalars to Python, floats at ``digits`` significant digits, NaN/inf to None."""
    kind = type(obj)  # the common plain types first (a report of 10,000 runs passes millions of values)
    if kind is str or kind is bool or kind is int or obj is None:
        return obj
    # "%.10g" % x: the same text as f"{x:.10g}" (the same CPython conversion), without
    # building the format spec each time: about a third faster
    if kind is float:
        return float(_G_FORMATS[digits] % obj) if math.isfinite(obj) else None
    if kind is dict:  # the values of a metrics dict are mostly plain floats: converted here, not by a call each
        out = {}
        spec = _G_FORMATS[digits]
        isfinite = math.isfinite
        for k, v in obj.items():
            t = type(v)
            if t is float:
                v = float(spec % v) if isfinite(v) else None
            elif not (t is str or t is bool or t is int or v is None):
                v = plain(v, digits)
            out[k if type(k) is str else str(k)] = v
        return out
    if isinstance(obj, dict):
        return {str(k): plain(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [plain(v, digits) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return float(_G_FORMATS[digits] % x) if math.isfinite(x) else None
    return obj
