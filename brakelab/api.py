"""Library API: the calls the CLI makes, usable from Python and notebooks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import ValidationError

from brakelab.io.validation import raise_for_validation
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.scenario import Scenario


def make_scenario(values: dict[str, Any], *, file: str | None = None) -> Scenario:
    """Validate scenario values (errors name the field)."""
    try:
        return Scenario.model_validate(values)
    except ValidationError as err:
        raise_for_validation(err, Scenario, file=file)
        raise  # unreachable


def simulate_run(vehicle: str | Path = "fenice", scenario: dict | Scenario | None = None, *, seed: int = 0,
                 overrides: dict[str, Any] | None = None):
    """Load the vehicle, validate the scenario and simulate: returns a SimResult."""
    from brakelab.simulation.engine import simulate

    veh = load_vehicle(vehicle, overrides)
    scen = scenario if isinstance(scenario, Scenario) else make_scenario(scenario or {})
    return simulate(veh, scen, seed=seed)


def simulate_to_log(vehicle: str | Path = "fenice", scenario: dict | Scenario | None = None, *, seed: int = 0,
                    out: str | Path = "run.mcap", overrides: dict[str, Any] | None = None):
    """Simulate one run and record it as an MCAP log: returns (SimResult, log path)."""
    result = simulate_run(vehicle, scenario, seed=seed, overrides=overrides)
    return result, write_run_log(result, out, seed=seed)


def write_run_log(result, path: str | Path, seed: int | None = None) -> Path:
    """Record a simulated run (a SimResult) as an MCAP log at ``path``: returns the path.

    The sensors are sampled here (noise seeded by ``seed``, default the simulation's seed) and
    the samples and metadata handed to the log writer, which writes atomically.
    """
    from brakelab.io.mcap_log import write_log
    from brakelab.simulation.recording import log_contents

    samples, metadata = log_contents(result, seed)
    return write_log(path, samples, metadata)


def validate_accumulator(current_csv: str | Path, voltage_csv: str | Path, *, vehicle: str | Path = "fenice",
                         offset: str | float = "auto", overrides: dict[str, Any] | None = None):
    """Drive the vehicle's pack model with a measured current trace and compare it with the
    measured voltage (``time_s,pack_current_A`` and ``time_s,pack_voltage_V`` CSV files):
    returns a :class:`brakelab.analysis.accumulator_validation.PackValidation`."""
    from brakelab.analysis.accumulator_validation import validate_pack
    from brakelab.io.telemetry_csv import CURRENT_COLUMNS, VOLTAGE_COLUMNS, read_channel
    from brakelab.physics.accumulator import PackParams

    veh = load_vehicle(vehicle, overrides)
    t_i, current = read_channel(current_csv, CURRENT_COLUMNS)
    t_v, voltage = read_channel(voltage_csv, VOLTAGE_COLUMNS)
    params = PackParams.from_vehicle(veh.accumulator)
    return validate_pack(t_i, current, t_v, voltage, params, offset=offset,
                         cell_nominal_v=veh.accumulator.cell_nominal_voltage_v)
