"""Read measured accumulator telemetry (FENICE CSV export) into SI numpy arrays.

Files: ``telemetry_<run>_current.csv`` (``time_s,pack_current_A``, positive = discharge) and
``telemetry_<run>_voltage.csv`` (``time_s,pack_voltage_V``), each on its own time base.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakelab.errors import BrakelabInputError, did_you_mean

CURRENT_COLUMNS = ("time_s", "pack_current_A")
VOLTAGE_COLUMNS = ("time_s", "pack_voltage_V")


@dataclass(frozen=True, eq=False)
class TelemetryRun:
    """One run: pack current [A] and pack voltage [V] on their own time bases [s]."""

    name: str
    current_time_s: np.ndarray
    current_a: np.ndarray
    voltage_time_s: np.ndarray
    voltage_v: np.ndarray


def read_channel(path: str | Path, columns: tuple[str, str]) -> tuple[np.ndarray, np.ndarray]:
    """Read a two-column CSV with header ``columns``; return (time [s], values).

    Time must be strictly increasing and every value a finite number.
    """
    path = Path(path)
    label = str(path)
    if not path.is_file():
        siblings = sorted(p.name for p in path.parent.glob("*.csv")) if path.parent.is_dir() else []
        raise BrakelabInputError(
            "no such telemetry file", file=label, expected="an existing CSV file", suggestion=did_you_mean(path.name, siblings)
        )
    with path.open(newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != columns:
            wrong = [got.strip() for got, want in zip(header or [], columns) if got.strip() != want]
            raise BrakelabInputError(
                "unexpected header",
                file=label,
                field="header",
                line=1,
                expected=",".join(columns),
                found=",".join(header) if header else "(empty file)",
                suggestion=did_you_mean(wrong[0], columns) if wrong else None,
            )
        times: list[float] = []
        values: list[float] = []
        for line_no, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != 2:
                raise BrakelabInputError(
                    "wrong number of columns", file=label, line=line_no, expected="2", found=len(row)
                )
            for col, text, out in ((columns[0], row[0], times), (columns[1], row[1], values)):
                try:
                    value = float(text)
                except ValueError:
                    value = math.nan
                if not math.isfinite(value):
                    raise BrakelabInputError(
                        "not a finite number", file=label, field=col, line=line_no, expected="a number", found=text
                    )
                out.append(value)
            if len(times) > 1 and not times[-1] > times[-2]:
                raise BrakelabInputError(
                    "time must increase strictly",
                    file=label,
                    field=columns[0],
                    line=line_no,
                    expected=f"> {times[-2]}",
                    found=times[-1],
                )
    if not times:
        raise BrakelabInputError("no data rows", file=label, expected="at least one row after the header")
    return np.array(times), np.array(values)


def read_telemetry_run(data_dir: str | Path, run: str) -> TelemetryRun:
    """Read ``telemetry_<run>_current.csv`` and ``telemetry_<run>_voltage.csv`` from ``data_dir``."""
    data_dir = Path(data_dir)
    current_path = data_dir / f"telemetry_{run}_current.csv"
    if not current_path.is_file():
        runs = sorted(p.name.removeprefix("telemetry_").removesuffix("_current.csv") for p in data_dir.glob("telemetry_*_current.csv"))
        raise BrakelabInputError(
            "no such telemetry run",
            file=str(current_path),
            field="run",
            expected="one of " + ", ".join(runs) if runs else f"telemetry_<run>_current.csv in {data_dir}",
            found=run,
            suggestion=did_you_mean(run, runs),
        )
    t_i, current = read_channel(current_path, CURRENT_COLUMNS)
    t_v, voltage = read_channel(data_dir / f"telemetry_{run}_voltage.csv", VOLTAGE_COLUMNS)
    return TelemetryRun(run, t_i, current, t_v, voltage)
