"""What the log of a simulated run holds: the logged samples and the metadata record.

The sensor models (:mod:`brakelab.simulation.sensors`) sample the run's ground truth here, in
the simulation layer; the log writer (:func:`brakelab.io.mcap_log.write_log`) only writes what
it is handed. :func:`brakelab.api.write_run_log` joins the two.
"""

from __future__ import annotations

import json
from typing import Any

from brakelab import __version__
from brakelab.io.files import plain
from brakelab.io.log_schema import FORMAT_VERSION
from brakelab.simulation.result import SimResult
from brakelab.simulation.sensors import Samples, sample_sensors, sample_truth

METRIC_DIGITS = 12  # significant digits of floats in the events / truth_metrics metadata


def _dumps(obj: Any) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def log_metadata(result: SimResult, seed: int) -> dict[str, str]:
    """The metadata record of a run's log (all values strings, JSON documents where structured)."""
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


def log_samples(result: SimResult, seed: int) -> Samples:
    """Every topic a run's log holds: the sensors (noise seeded by ``seed``) and the truth."""
    return sample_sensors(result, seed) | sample_truth(result)


def log_contents(result: SimResult, seed: int | None = None) -> tuple[Samples, dict[str, str]]:
    """(samples, metadata) of the run's log, as :func:`brakelab.io.mcap_log.write_log` takes them.

    ``seed`` seeds the sensor noise (default: the simulation's seed).
    """
    seed = result.seed if seed is None else seed
    return log_samples(result, seed), log_metadata(result, seed)
