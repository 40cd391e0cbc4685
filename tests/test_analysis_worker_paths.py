"""The shortcuts of a campaign worker's analysis (issue 13) give what the general path gives, bit
for bit.

* the speed filter's grid holds only the channels the filter reads
  (``estimation.SPEED_GRID_CHANNELS``): the analysis equals the one on a grid of every channel;
* ``estimate_speed`` handed the wheels' reference speed of the uncut grid equals the one that
  computes it on its own grid;
* the free-axle, standstill and wheel-speed comparisons without ``nan_to_num``
  (``estimation._not_above``, ``_abs_below``) equal their definitions on NaN, +-inf and values at
  the limit, for every kind of limit;
* ``read_log_bytes`` given the digest of the bytes gives the LogData it gives computing it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import brakelab.analysis.estimation as estimation
import brakelab.analysis.pipeline as pipeline
from brakelab.api import write_run_log
from brakelab.io.log_reader import read_log, read_log_bytes
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario

REPO = Path(__file__).resolve().parents[1]
FENICE = load_vehicle("fenice")


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """The sample logs and two simulated ones: a regenerating stop with GNSS, a wet ABS stop."""
    folder = tmp_path_factory.mktemp("logs")
    out = [read_log(p) for p in sorted((REPO / "sample_logs").glob("*.mcap"))]
    runs = [(Scenario(manoeuvre="demand", strategy="series", gnss=True), 7),
            (Scenario(surface="wet", initial_speed_kmh=60.0, abs=True, gnss=True), 3)]
    for k, (scenario, seed) in enumerate(runs):
        out.append(read_log(write_run_log(simulate(FENICE, scenario, seed=seed), folder / f"run{k}.mcap")))
    return out


def _bits(value):
    """A comparable form of analysis values: arrays by dtype, shape and bytes (NaN's bits too)."""
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, np.ascontiguousarray(value).tobytes())
    if isinstance(value, float):
        return ("float", value.hex() if math.isfinite(value) else repr(value))
    if isinstance(value, dict):
        return {k: _bits(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_bits(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__name__, {f.name: _bits(getattr(value, f.name)) for f in dataclasses.fields(value)
                                       if f.name != "_frames"})
    return value


def _analysis(log):
    result = pipeline.analyse_log(log)
    assert result.events, log.path  # (the comparison must see a speed filter run)
    return _bits([(e.metrics, e.unavailable, e.notes, e.series_columns, e.speed_series_columns, e.friction, e.t_end_s)
                  for e in result.events])


def test_the_speed_grids_channels_give_the_analysis_of_a_grid_of_every_channel(logs, monkeypatch):
    for log in logs:
        fast = _analysis(log)
        with monkeypatch.context() as m:
            m.setattr(pipeline, "SPEED_GRID_CHANNELS", None)  # resample's names=None: every channel
            general = _analysis(log)
        assert fast == general, log.path


def test_speed_grid_channels_leave_the_other_channels_as_they_are(logs):
    for log in logs:
        signals = estimation.align_latency({k: s for k, s in log.signals.items() if len(s)}, FENICE)
        t0, t1 = 1.0, 3.0
        every = estimation.resample(signals, t0, t1, 200.0)
        some = estimation.resample(signals, t0, t1, 200.0, estimation.SPEED_GRID_CHANNELS)
        assert set(some.channels) == set(every.channels) & estimation.SPEED_GRID_CHANNELS
        assert list(some.channels) == [k for k in every.channels if k in some.channels]  # the same order
        for name, values in some.channels.items():
            assert values.tobytes() == every.channels[name].tobytes(), name
        assert _bits(some.gnss) == _bits(every.gnss)


def test_estimate_speed_given_the_uncut_grids_wheel_speed_equals_its_own(logs):
    for log in logs:
        signals = estimation.align_latency({k: s for k, s in log.signals.items() if len(s)}, FENICE)
        start = min(float(s.t_s[0]) for s in signals.values()) + 0.5
        grid = estimation.resample(signals, start, start + 4.0, 200.0)
        settings = estimation.SpeedSettings()
        whole = estimation.wheel_reference_speed(grid, FENICE, settings)
        for cut in (len(grid), len(grid) - 1, len(grid) // 2):
            part = pipeline._window(grid, 0, cut)
            calib = slice(0, 40)
            own = estimation.estimate_speed(part, FENICE, calib, settings)
            given = estimation.estimate_speed(part, FENICE, calib, settings, v_wheel=whole[:len(part)])
            assert _bits(given) == _bits(own), (log.path, cut)


SPECIALS = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 1.0e5, np.nextafter(1.0e5, 0.0), np.nextafter(1.0e5, np.inf),
                     -1.0e5, 2.0, -2.0, 1.9999999, 1e308, -1e308, np.finfo(float).max, -np.finfo(float).max, 0.06,
                     -0.06, 0.05, 5e-324])
LIMITS = [1.0e5, 2.0, 0.0, -0.0, 0.06, -3.0, np.inf, -np.inf, np.nan, np.finfo(float).max, -np.finfo(float).max]


def test_not_above_is_its_definition():
    for limit in LIMITS:
        want = ~(np.nan_to_num(SPECIALS, nan=np.inf) > limit)
        assert np.array_equal(estimation._not_above(SPECIALS, limit), want), limit
        want_abs = ~(np.abs(np.nan_to_num(SPECIALS, nan=np.inf)) > limit)
        assert np.array_equal(estimation._not_above(np.abs(SPECIALS), limit), want_abs), limit


def test_abs_below_is_its_definition():
    table = np.column_stack([SPECIALS, SPECIALS[::-1], np.roll(SPECIALS, 3)])
    for limit in LIMITS:
        for cols in (table, table[:, :1], table[:, [0, 2]]):
            want = np.all(np.abs(np.nan_to_num(cols, nan=np.inf)) < limit, axis=1)
            assert np.array_equal(estimation._abs_below(cols, limit), want), limit


def test_read_log_bytes_given_its_digest_gives_the_same_log(logs):
    for path in sorted((REPO / "sample_logs").glob("*.mcap")):
        data = path.read_bytes()
        for truth in (True, False):
            a = read_log_bytes(data, path, truth=truth)
            b = read_log_bytes(data, path, truth=truth, sha256=hashlib.sha256(data).hexdigest())
            assert _bits(dataclasses.asdict(a)) == _bits(dataclasses.asdict(b))
            assert a.sha256 == hashlib.sha256(data).hexdigest()


def test_small_inverse_of_one_measurement_is_numpys_division():
    values = [*SPECIALS.tolist(), 3.0, 1e-300, -7.25e12, 0.1, 1 / 3, 5e-324, -5e-324]
    for v in values:
        s = np.array([[v]])
        with warnings.catch_warnings(record=True) as numpys:
            warnings.simplefilter("always")
            want = 1.0 / s
        with warnings.catch_warnings(record=True) as ours:
            warnings.simplefilter("always")
            got = estimation._small_inverse(s)
        assert got.shape == want.shape and got.dtype == want.dtype
        assert got.tobytes() == want.tobytes(), v
        assert [str(w.message) for w in ours] == [str(w.message) for w in numpys], v  # (numpy's own warnings)
    s32 = np.array([[3.0]], dtype=np.float32)  # (another dtype: numpy's own division)
    assert estimation._small_inverse(s32).dtype == (1.0 / s32).dtype


def test_filtfilts_cached_filter_state_gives_the_computed_ones_result(monkeypatch):
    from brakelab.analysis import numerics

    rng = np.random.default_rng(5)
    x = np.cumsum(rng.normal(size=300))
    filters = [([0.025], [1.0, -0.975]), ([0.2], [1.0, -0.8]), ([0.0], [1.0, -0.5]), ([-0.0], [1.0, -0.5]),
               ([0.1, 0.2, 0.1], [1.0, -0.9, 0.3]), ([0.3, 0.1], [2.0, -0.5, 0.1])]
    for b, a in filters * 2:  # (the second round from the cache)
        cached = numerics.filtfilt(b, a, x)
        with monkeypatch.context() as m:
            m.setattr(numerics, "_filter_state", numerics._filter_state.__wrapped__)
            computed = numerics.filtfilt(b, a, x)
        assert cached.tobytes() == computed.tobytes(), (b, a)


def test_the_cruise_slope_is_shared_only_by_fits_of_the_same_samples():
    rng = np.random.default_rng(11)
    n, dt = 120, 0.005
    v = 20.0 - 0.3 * np.arange(n) * dt + rng.normal(0, 0.01, n)
    raw = rng.normal(0.2, 0.05, n)
    calib = slice(0, 80)
    for nan_raw, nan_corr in (((), ()), ((5, 9), (5, 9)), ((5,), ()), ((), (30, 31)), ((3,), (4,))):
        f_raw, f_corr = raw.copy(), raw + 0.01
        f_raw[list(nan_raw)] = np.nan
        f_corr[list(nan_corr)] = np.nan
        grid = estimation.Grid(t_s=np.arange(n) * dt, dt_s=dt, channels={"accel_x_mps2": f_raw})
        fits: dict = {}
        shared = (estimation._calibration(v, f_corr, calib, dt, fits), estimation._gravity_x(grid, v, calib, dt, fits))
        alone = (estimation._calibration(v, f_corr, calib, dt), estimation._gravity_x(grid, v, calib, dt))
        assert _bits(list(shared)) == _bits(list(alone)), (nan_raw, nan_corr)
        assert len(fits) == (1 if nan_raw == nan_corr else 2)
