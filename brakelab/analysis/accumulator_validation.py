"""Validate a pack model against measured telemetry: drive it with the measured current and
compare its terminal voltage with the measured one.

Method (docs/accumulator.md): the current, less its sensor offset (``offset``: ``"auto"``
estimates it from rest intervals, :mod:`brakelab.analysis.pack_current`; ``"none"``; or a number
of amperes), is held from each sample to the next; the model runs on the union of the two time
bases and is read at the voltage instants; the initial SOC comes from the first voltage sample
(RC voltage 0, the pack at rest). No model parameter is fitted to the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brakelab.analysis.pack_current import CurrentOffset, estimate_current_offset
from brakelab.physics.accumulator import (PackParams, cell_parameters, initial_soc_from_voltage, simulate_pack_states,
                                          zero_order_hold)


@dataclass(frozen=True)
class PackValidation:
    """Errors of the model against the measurement (model minus measured) [V]."""

    rms_v: float
    max_abs_v: float
    mean_v: float
    rms_pct_nominal: float
    nominal_v: float
    offset_a: float  # mean offset removed from the reading [A] (0 for "none")
    offset_std_a: float
    offset_mode: str
    soc0: float
    soc_end: float
    temperature_end_c: float  # NaN without a thermal model
    samples: int
    rest_intervals: int
    time_s: np.ndarray  # voltage instants
    measured_v: np.ndarray
    model_v: np.ndarray

    def to_json(self) -> dict:
        keys = ("rms_v", "max_abs_v", "mean_v", "rms_pct_nominal", "nominal_v", "offset_a", "offset_std_a",
                "offset_mode", "soc0", "soc_end", "temperature_end_c", "samples", "rest_intervals")
        out = {}
        for k in keys:
            v = getattr(self, k)
            out[k] = None if isinstance(v, float) and not np.isfinite(v) else v
        return out


def nominal_pack_voltage(params: PackParams, cell_nominal_v: float | None) -> float:
    """Ns x the cell's nominal voltage (or its OCV at SOC 0.5) [V]."""
    if cell_nominal_v is None:
        cell_nominal_v = cell_parameters(0.5, 0.0, *params.tables)[0]
    return params.cells_series * float(cell_nominal_v)


def validate_pack(
    current_time_s: np.ndarray, current_a: np.ndarray, voltage_time_s: np.ndarray, voltage_v: np.ndarray,
    params: PackParams, *, offset: str | float = "auto", cell_nominal_v: float | None = None,
) -> PackValidation:
    """Drive the pack model with the measured current and compare voltages (module docstring)."""
    t_i = np.asarray(current_time_s, dtype=float)
    i_meas = np.asarray(current_a, dtype=float)
    t_v = np.asarray(voltage_time_s, dtype=float)
    v_meas = np.asarray(voltage_v, dtype=float)
    if offset == "auto":
        est: CurrentOffset | None = estimate_current_offset(t_i, i_meas)
        offset_i = est.offset_at(t_i)
        mean, std, n_rest = est.mean_a, est.std_a, len(est.intervals_s)
    elif offset == "none":
        offset_i, mean, std, n_rest = np.zeros_like(i_meas), 0.0, float("nan"), 0
    else:
        value = float(offset)
        offset_i, mean, std, n_rest = np.full_like(i_meas, value), value, 0.0, 0
    corrected = i_meas - offset_i
    t = np.union1d(t_i, t_v)
    current = zero_order_hold(t_i, corrected, t)
    soc0 = initial_soc_from_voltage(v_meas[0], params, current[0])
    v_model, soc, temp = simulate_pack_states(t, current, params, soc0)
    idx = np.searchsorted(t, t_v)
    err = v_model[idx] - v_meas
    nominal = nominal_pack_voltage(params, cell_nominal_v)
    rms = float(np.sqrt(np.mean(err**2)))
    return PackValidation(
        rms_v=rms, max_abs_v=float(np.max(np.abs(err))), mean_v=float(np.mean(err)),
        rms_pct_nominal=100.0 * rms / nominal, nominal_v=nominal, offset_a=mean, offset_std_a=std,
        offset_mode=str(offset), soc0=float(soc0), soc_end=float(soc[-1]), temperature_end_c=float(temp[-1]),
        samples=int(err.size), rest_intervals=n_rest, time_s=t_v, measured_v=v_meas, model_v=v_model[idx],
    )
