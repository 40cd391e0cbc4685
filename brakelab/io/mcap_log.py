"""Write a simulated run as a brakelab MCAP log, and read its metadata record.

The format is the contract of :mod:`brakelab.io.log_schema` and ``docs/log-format.md``:
profile ``brakelab``, one channel per topic, JSON messages (compact, deterministic, NaN as
``null``) described by JSON Schema, log time = publish time = ``LOG_EPOCH_NS + round(t_s * 1e9)``,
messages in global time order (equal times in topic order), zstd chunks of 256 KiB.
"""

from __future__ import annotations

import json
import os
import struct
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from brakelab import __version__
from brakelab.errors import BrakelabDataError, BrakelabInputError
from brakelab.io.files import plain
from brakelab.io.log_schema import ALL_TOPICS, FORMAT_VERSION, LOG_EPOCH_NS, METADATA_NAME, PROFILE, Topic, json_schema
from brakelab.simulation.result import SimResult
from brakelab.simulation.sensors import sample_sensors, sample_truth

CHUNK_SIZE_BYTES = 256 * 1024
MESSAGE_ENCODING = "json"
SCHEMA_ENCODING = "jsonschema"
NUMBER_FORMAT = "%.12g"  # numbers in messages: 12 significant digits
TIME_FORMAT = "%.15g"  # t_s: 15 significant digits, the log time to the nanosecond
METRIC_DIGITS = 12  # significant digits of floats in the events / truth_metrics metadata

# metadata values that are JSON documents, and those that are integers / floats
_JSON_KEYS = ("vehicle", "scenario", "events", "truth_metrics")
_INT_KEYS = ("seed", "simulation_seed")
_FLOAT_KEYS = ("record_dt_s",)


def _dumps(obj: Any) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def schema_name(topic: Topic) -> str:
    """Schema name of a topic: ``/sensors/imu`` -> ``brakelab.sensors.imu``."""
    return "brakelab" + topic.name.replace("/", ".")


def _numbers(values: np.ndarray, where: str) -> tuple[list, str]:
    """A numeric column as (values, printf slot): ``%.12g``, or pre-rendered text if it has NaN."""
    values = np.asarray(values, dtype=float) + 0.0  # -0.0 -> 0.0
    if np.isinf(values).any():
        raise ValueError(f"{where}: infinite value, a log cannot hold it")
    if np.isnan(values).any():
        return ["null" if v != v else NUMBER_FORMAT % v for v in values.tolist()], "%s"
    return values.tolist(), NUMBER_FORMAT


def encode_topic(topic: Topic, data: dict[str, np.ndarray]) -> list[bytes]:
    """The JSON messages of one topic, one per sample, keys in schema order.

    Compact JSON (no spaces), numbers ``%.12g`` (``t_s`` ``%.15g``: the log time to the ns),
    NaN as null, arrays as JSON arrays. Built by one printf over all rows for speed.
    """
    columns = [np.asarray(data["t_s"], dtype=float).tolist()]
    parts = [f'{json.dumps("t_s")}:{TIME_FORMAT}']
    for f in topic.fields:
        where = f"{topic.name}.{f.name}"
        values = data[f.name]
        key = json.dumps(f.name)
        if f.kind == "number":
            column, slot = _numbers(values, where)
            columns.append(column)
            parts.append(f"{key}:{slot}")
        elif f.kind == "boolean":
            columns.append(["true" if v else "false" for v in np.asarray(values, dtype=bool).tolist()])
            parts.append(f"{key}:%s")
        elif f.kind == "string":
            columns.append(list(map(json.dumps, np.asarray(values, dtype=str).tolist())))
            parts.append(f"{key}:%s")
        else:
            slots = []
            for j in range(values.shape[1]):
                column, slot = _numbers(values[:, j], where)
                columns.append(column)
                slots.append(slot)
            parts.append(f"{key}:[{','.join(slots)}]")
    rows = list(zip(*columns))
    text = "\n".join(["{" + ",".join(parts) + "}"] * len(rows)) % tuple(chain.from_iterable(rows))
    return text.encode().split(b"\n") if rows else []


def log_metadata(result: SimResult, seed: int) -> dict[str, str]:
    """The metadata record of a log (all values strings, JSON documents where structured)."""
    return {
        "brakelab_version": __version__,
        "format_version": FORMAT_VERSION,
        "vehicle": _dumps(result.vehicle.model_dump(mode="json")),
        "scenario": _dumps(result.scenario.model_dump(mode="json")),
        "seed": str(seed),
        "simulation_seed": str(result.seed),
        "record_dt_s": repr(float(result.record_dt_s)),
        "events": _dumps(plain(result.events, METRIC_DIGITS)),
        "truth_metrics": _dumps(plain(result.metrics, METRIC_DIGITS)),
    }


def _write(stream, result: SimResult, seed: int) -> None:
    samples = sample_sensors(result, seed) | sample_truth(result)
    topics = [t for t in ALL_TOPICS if t.name in samples]
    writer = Writer(stream, chunk_size=CHUNK_SIZE_BYTES, compression=CompressionType.ZSTD)
    writer.start(profile=PROFILE, library=f"brakelab/{__version__}")
    channel_ids = []
    for topic in topics:
        schema_id = writer.register_schema(
            name=schema_name(topic), encoding=SCHEMA_ENCODING, data=_dumps(json_schema(topic)).encode()
        )
        channel_ids.append(writer.register_channel(topic.name, MESSAGE_ENCODING, schema_id))
    writer.add_metadata(METADATA_NAME, log_metadata(result, seed))

    payloads = [encode_topic(topic, samples[topic.name]) for topic in topics]
    times = [LOG_EPOCH_NS + np.rint(samples[topic.name]["t_s"] * 1e9).astype(np.int64) for topic in topics]
    all_times = np.concatenate(times)
    which = np.concatenate([np.full(len(t), i) for i, t in enumerate(times)])
    index = np.concatenate([np.arange(len(t)) for t in times])
    order = np.argsort(all_times, kind="stable")  # topics were concatenated in topic order
    add = writer.add_message
    for t_ns, i, k in zip(all_times[order].tolist(), which[order].tolist(), index[order].tolist()):
        add(channel_ids[i], t_ns, payloads[i][k], t_ns, k)
    writer.finish()


def write_log(result: SimResult, path: str | Path, seed: int | None = None) -> Path:
    """Write ``result`` as an MCAP log at ``path`` and return the path.

    ``seed`` seeds the sensor noise (default: the simulation's seed). The file is written to
    ``.<name>.tmp-<pid>`` beside ``path`` and renamed over it only after a complete write, so
    a failure leaves any earlier file at ``path`` untouched (the temporary file is removed).
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise BrakelabInputError(
            "the log's directory does not exist", file=str(path), expected="an existing directory",
            found=str(path.parent),
        )
    seed = result.seed if seed is None else seed
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as stream:
            _write(stream, result, seed)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_log_metadata(path: str | Path) -> dict[str, Any]:
    """The brakelab metadata record of a log, decoded; {} for an MCAP log without one.

    JSON values (vehicle, scenario, events, truth_metrics) come back as Python data, seeds as
    int, ``record_dt_s`` as float, other keys as strings.
    """
    path = Path(path)
    if not path.is_file():
        raise BrakelabInputError("no such log file", file=str(path), expected="an MCAP file")
    try:
        with open(path, "rb") as stream:
            raw = next((dict(m.metadata) for m in make_reader(stream).iter_metadata() if m.name == METADATA_NAME), None)
    except (McapError, struct.error, EOFError, ValueError) as exc:
        raise BrakelabDataError(f"{path}: not a readable MCAP log ({exc})") from None
    if raw is None:
        return {}
    out: dict[str, Any] = dict(raw)
    try:
        for key in _JSON_KEYS:
            if key in raw:
                out[key] = json.loads(raw[key])
        for key in _INT_KEYS:
            if key in raw:
                out[key] = int(raw[key])
        for key in _FLOAT_KEYS:
            if key in raw:
                out[key] = float(raw[key])
    except ValueError as exc:
        raise BrakelabDataError(f"{path}: metadata record '{METADATA_NAME}' is damaged ({exc})") from None
    return out
