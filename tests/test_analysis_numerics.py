"""The analysis' numpy stand-ins for scipy (brakelab.analysis.numerics) against scipy itself, the
scipy-free loading of filterpy's Kalman filter (brakelab.analysis.kalman) against filterpy
imported the ordinary way, and the analysis path's import hygiene (issue 12: start-up)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.interpolate
import scipy.linalg
import scipy.signal

from brakelab.analysis import numerics

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("scipy", "numba", "llvmlite", "pandas", "matplotlib", "dask")


def _knots(rng: np.random.Generator, n: int, jitter: float) -> np.ndarray:
    return np.cumsum(rng.uniform(1.0 - jitter, 1.0 + jitter, n) * 0.005) + rng.uniform(-1, 1)


@pytest.mark.parametrize("seed", range(6))
def test_cubic_spline_matches_scipy(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 400))
    x = _knots(rng, n, 0.9 if seed % 2 else 0.0)
    y = np.cumsum(rng.normal(size=n)) + 10 * np.sin(x * 7)
    t = np.linspace(x[0] - 0.02, x[-1] + 0.02, 3 * n)  # past both ends: extrapolated
    ours = numerics.cubic_spline(x, y, t)
    theirs = scipy.interpolate.CubicSpline(x, y)(t)
    np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-10 * np.max(np.abs(y)))


@pytest.mark.parametrize("seed", range(6))
def test_pchip_matches_scipy(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(4, 400))
    x = _knots(rng, n, 0.9 if seed % 2 else 0.0)
    y = np.cumsum(rng.normal(size=n))
    y[n // 3:n // 3 + 5] = y[n // 3]  # a flat stretch: zero slopes
    t = np.linspace(x[0] - 0.02, x[-1] + 0.02, 3 * n)
    ours = numerics.pchip(x, y, t)
    theirs = scipy.interpolate.PchipInterpolator(x, y, extrapolate=False)(t)
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(theirs))
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12 * np.max(np.abs(y)), equal_nan=True)


@pytest.mark.parametrize("window, order, deriv", [(5, 2, 1), (5, 2, 0), (7, 3, 1), (9, 2, 2), (11, 4, 0)])
def test_savgol_matches_scipy(window, order, deriv):
    rng = np.random.default_rng(window * 10 + order)
    x = np.cumsum(rng.normal(size=500))
    ours = numerics.savgol_filter(x, window, order, deriv=deriv, delta=0.005)
    theirs = scipy.signal.savgol_filter(x, window, order, deriv=deriv, delta=0.005)
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9 * np.max(np.abs(theirs)))


@pytest.mark.parametrize("alpha", [0.002, 0.05, 0.5])
def test_filtfilt_first_order_matches_scipy(alpha):
    rng = np.random.default_rng(int(alpha * 1000))
    x = np.cumsum(rng.normal(size=2000)) * 1e-3 + 0.2
    ours = numerics.filtfilt([alpha], [1.0, alpha - 1.0], x)
    theirs = scipy.signal.filtfilt([alpha], [1.0, alpha - 1.0], x)
    np.testing.assert_allclose(ours, theirs, rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("alpha", [0.002, 0.05, 0.5])
def test_lfilter_paths_equal_scipy_exactly(alpha):
    """The first-order path of _lfilter (the pitch blend's) and its general loop give scipy's
    lfilter exactly: the same values (not within a tolerance), NaN where scipy has NaN."""
    rng = np.random.default_rng(int(alpha * 1000) + 1)
    x = np.concatenate([np.cumsum(rng.normal(size=700)) * 1e-3, [0.0, -0.0, np.inf, 1.0, np.nan, 2.0]])
    b, a, zi = np.array([alpha, 0.0]), np.array([1.0, alpha - 1.0]), np.array([0.123])
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(numerics._lfilter(b, a, x, zi), scipy.signal.lfilter(b, a, x, zi=zi)[0])
    b3, a3, zi3 = np.array([0.2, 0.1, 0.05]), np.array([1.0, -0.5, 0.1]), np.array([0.1, 0.2])
    np.testing.assert_array_equal(numerics._lfilter(b3, a3, x[:700], zi3), scipy.signal.lfilter(b3, a3, x[:700], zi=zi3)[0])


def test_filtfilt_second_order_matches_scipy():
    rng = np.random.default_rng(7)
    x = rng.normal(size=300)
    b, a = scipy.signal.butter(2, 0.1)
    np.testing.assert_allclose(numerics.filtfilt(b, a, x), scipy.signal.filtfilt(b, a, x), rtol=1e-10, atol=1e-12)


def test_block_diag_matches_scipy():
    blocks = ([[1.0, 2.0], [3.0, 4.0]], [[5.0]], np.array([[1e-14]]), np.ones((2, 3)))
    np.testing.assert_array_equal(numerics.block_diag(*blocks), scipy.linalg.block_diag(*blocks))
    np.testing.assert_array_equal(numerics.block_diag([[1.0, 2.0]]), scipy.linalg.block_diag([[1.0, 2.0]]))


def _run_filter(kf_class, smoother, q_noise, seed: int):
    """A 4-state filter like the speed estimate's, over noisy measurements, then RTS-smoothed."""
    rng = np.random.default_rng(seed)
    dt = 0.005
    kf = kf_class(dim_x=4, dim_z=1)
    kf.F = np.eye(4)
    kf.F[0, 1] = dt
    kf.Q = numerics.block_diag(q_noise(dim=2, dt=dt, var=4.0), [[1e-6 * dt]], [[1e-14]])
    kf.x = np.array([10.0, 0.0, 0.0, 0.0])
    kf.P = np.diag([0.25, 4.0, 0.01, 1e-4])
    xs, ps, fs, qs = [], [], [], []
    for k in range(400):
        kf.predict()
        h = np.array([[1.0, 0.0, 0.0, 0.0]]) if k % 3 else np.array([[0.0, 1.0, 1.0, 0.5]])
        z = 10.0 - 5.0 * k * dt + rng.normal(0, 0.05)
        kf.update(np.array([z if k % 3 else -5.0 + rng.normal(0, 0.3)]), R=np.array([[0.05**2]]), H=h)
        xs.append(kf.x.copy())
        ps.append(kf.P.copy())
        fs.append(kf.F.copy())
        qs.append(kf.Q.copy())
    return (np.array(xs), np.array(ps), kf.S.copy(), kf.K.copy()), smoother(np.array(xs), np.array(ps), np.array(fs),
                                                                          np.array(qs))


def test_loaded_kalman_filter_equals_filterpy_exactly():
    import filterpy.common
    import filterpy.kalman

    from brakelab.analysis import kalman

    assert kalman.KalmanFilter is not filterpy.kalman.KalmanFilter  # a separately loaded copy ...
    for seed in range(3):
        ours = _run_filter(kalman.KalmanFilter, kalman.rts_smoother, kalman.Q_discrete_white_noise, seed)
        theirs = _run_filter(filterpy.kalman.KalmanFilter, filterpy.kalman.rts_smoother,
                             filterpy.common.Q_discrete_white_noise, seed)
        for a, b in zip([*ours[0], *ours[1]], [*theirs[0], *theirs[1]]):
            np.testing.assert_array_equal(a, b)  # ... whose results are filterpy's, bit for bit
    for dim in (2, 3, 4):
        np.testing.assert_array_equal(kalman.Q_discrete_white_noise(dim, dt=0.01, var=2.0),
                                      filterpy.common.Q_discrete_white_noise(dim, dt=0.01, var=2.0))


def test_inv_is_numpys_bit_for_bit():
    """kalman.inv (numpy's LAPACK inverse called directly) gives numpy.linalg.inv's bits, raises
    its LinAlgError on a singular matrix (no warning), and hands anything else to numpy."""
    import warnings

    from brakelab.analysis import kalman

    assert kalman.inv is not np.linalg.inv  # the direct path is in use on this numpy
    rng = np.random.default_rng(3)
    for dim in (1, 2, 3, 4, 25):
        for _ in range(50):
            a = rng.normal(size=(dim, dim))
            a = a @ a.T + dim * np.eye(dim) * rng.uniform(1e-6, 10.0)
            assert kalman.inv(a).tobytes() == np.linalg.inv(a).tobytes()
            view = np.stack([a, a])[1]  # a view, as the smoother's Pp[k]
            assert kalman.inv(view).tobytes() == np.linalg.inv(a).tobytes()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(np.linalg.LinAlgError):
            kalman.inv(np.ones((3, 3)))
    np.testing.assert_array_equal(kalman.inv(np.eye(3, dtype=np.float32)), np.linalg.inv(np.eye(3, dtype=np.float32)))
    np.testing.assert_array_equal(kalman.inv([[2.0, 0.0], [0.0, 4.0]]), np.linalg.inv([[2.0, 0.0], [0.0, 4.0]]))
    stack = rng.normal(size=(3, 2, 2)) + 3 * np.eye(2)
    np.testing.assert_array_equal(kalman.inv(stack), np.linalg.inv(stack))


def test_loaded_filter_multiplies_with_numpys_own_dot():
    """The loaded kalman_filter.py's ``dot`` is numpy's C dot without the __array_function__
    dispatch (on this numpy), and gives numpy.dot's bits for the shapes the filters multiply."""
    from brakelab.analysis import kalman

    dot = kalman._kalman_filter.dot
    assert dot is not np.dot and dot is getattr(np.dot, "_implementation", None)
    rng = np.random.default_rng(5)
    for shape_a, shape_b in (((4, 4), (4, 4)), ((4, 4), (4, 1)), ((1, 4), (4, 1)), ((2, 4), (4, 4)), ((4, 2), (2, 2)),
                             ((3, 25), (25, 25)), ((25, 3), (3, 1)), ((3, 3), (3, 3))):
        a, b = rng.normal(size=shape_a), rng.normal(size=shape_b)
        assert dot(a, b).tobytes() == np.dot(a, b).tobytes()
        assert dot(b.T, a.T).tobytes() == np.dot(b.T, a.T).tobytes()  # transposed views, as filterpy's H.T


def test_smoother_method_with_the_inv_hook_equals_filterpys_function():
    """The speed filter's smoother, KalmanFilter.rts_smoother (its F and Q at every step) with
    kalman.inv, gives filterpy.kalman.rts_smoother's results with constant F and Q, bit for bit."""
    import filterpy.kalman

    from brakelab.analysis import kalman

    for seed in range(3):
        (xs, ps, _, _), _ = _run_filter(kalman.KalmanFilter, lambda *a: None, kalman.Q_discrete_white_noise, seed)
        kf = kalman.KalmanFilter(dim_x=4, dim_z=1)
        kf.F = np.eye(4)
        kf.F[0, 1] = 0.005
        kf.Q = numerics.block_diag(kalman.Q_discrete_white_noise(dim=2, dt=0.005, var=4.0), [[1e-6 * 0.005]], [[1e-14]])
        ours = kf.rts_smoother(xs, ps, inv=kalman.inv)
        n = len(xs)
        theirs = filterpy.kalman.rts_smoother(xs, ps, np.broadcast_to(kf.F, (n, 4, 4)), np.broadcast_to(kf.Q, (n, 4, 4)))
        for a, b in zip(ours[:2], theirs[:2]):
            assert a.tobytes() == b.tobytes()


def test_loaded_kalman_filter_defers_scipy_to_the_likelihood():
    """The deferred filterpy.stats.logpdf works when asked for (and only then imports scipy)."""
    code = """
import sys, json
import numpy as np
from brakelab.analysis.kalman import KalmanFilter
kf = KalmanFilter(dim_x=2, dim_z=1)
kf.F = np.array([[1.0, 0.1], [0.0, 1.0]]); kf.H = np.array([[1.0, 0.0]])
kf.predict(); kf.update(np.array([0.3]))
before = "scipy" in sys.modules
ll = kf.log_likelihood
print(json.dumps({"before": before, "after": "scipy" in sys.modules, "ll": ll}))
"""
    out = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                    cwd=ROOT, env=_env()).stdout)
    assert out["before"] is False and out["after"] is True
    import filterpy.kalman
    kf = filterpy.kalman.KalmanFilter(dim_x=2, dim_z=1)
    kf.F = np.array([[1.0, 0.1], [0.0, 1.0]])
    kf.H = np.array([[1.0, 0.0]])
    kf.predict()
    kf.update(np.array([0.3]))
    assert out["ll"] == kf.log_likelihood


def _env() -> dict[str, str]:
    import os
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


# Not needed to analyse a brakelab log: YAML (mapping files, rosbag2 metadata), the MCAP writer,
# the ROS 2 decoder (CDR channels), numpy.ma (np.median's first call), the other commands.
STARTUP_EXTRAS = ("yaml", "mcap.writer", "mcap_ros2.decoder", "numpy.ma", "rich.progress", "brakelab.cli.campaign",
                  "brakelab.cli.report", "brakelab.cli.design", "brakelab.cli.simulate", "brakelab.cli.vehicle")


def test_analyse_imports_no_heavy_library(tmp_path):
    """In a fresh process, ``brakelab analyse`` of a log (and ``inspect``) leaves scipy, numba,
    pandas, matplotlib and dask unimported: an import-hygiene test, not a timing test."""
    log = tmp_path / "stop.mcap"
    subprocess.run([sys.executable, "-m", "brakelab.cli.main", "simulate", "--speed-kmh", "40", "--manoeuvre", "ebs",
                    "--seed", "1", "--out", str(log)], check=True, capture_output=True, cwd=ROOT, env=_env())
    code = f"""
import json, runpy, sys
sys.argv = ["brakelab", *json.loads(sys.argv[1])]
try:
    runpy.run_module("brakelab.cli.main", run_name="__main__")
except SystemExit as exc:
    code = exc.code
def executed(name):  # a lazy module (brakelab.lazy) in sys.modules whose code has not run does not count
    return name in sys.modules and type(sys.modules[name]).__name__ != "_LazyModule"
print(json.dumps({{"exit": code, "heavy": [m for m in {HEAVY!r} if m in sys.modules],
                  "startup": [m for m in {STARTUP_EXTRAS!r} if executed(m)]}}))
"""
    for args in (["analyse", str(log)], ["analyse", str(log), "--format", "json"], ["inspect", str(log)]):
        run = subprocess.run([sys.executable, "-c", code, json.dumps(args)], capture_output=True, text=True,
                             cwd=ROOT, env=_env())
        out = json.loads(run.stdout.strip().splitlines()[-1])
        assert out["exit"] in (0, None), (args, run.stderr[-2000:])
        assert out["heavy"] == [], args
        if args[0] == "analyse":  # nor what a brakelab log does not need (issue 12: start-up)
            assert out["startup"] == [], args


def test_analysis_pipeline_imports_no_heavy_library():
    code = f"""
import json, sys
import brakelab.analysis.pipeline, brakelab.io.log_reader, brakelab.analysis
for name in brakelab.analysis.__all__:
    getattr(brakelab.analysis, name)
print(json.dumps([m for m in {HEAVY!r} + ("filterpy.stats", "filterpy.kalman", "filterpy.common")
                  if m in sys.modules]))
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=_env(), check=True)
    assert json.loads(run.stdout) == []


def test_loaded_kalman_filter_pickles():
    import pickle

    from brakelab.analysis import kalman

    kf = kalman.KalmanFilter(dim_x=2, dim_z=1)
    kf.x = np.array([1.0, 2.0])
    back = pickle.loads(pickle.dumps(kf))
    assert type(back) is kalman.KalmanFilter
    np.testing.assert_array_equal(back.x, kf.x)
    assert pickle.loads(pickle.dumps(kalman.rts_smoother)) is kalman.rts_smoother


def test_loaded_filter_keeps_its_measurement_as_copy_deepcopy_does():
    """The loaded kalman_filter.py's ``deepcopy`` (update's ``self.z = deepcopy(z)``) returns what
    copy.deepcopy returns: a float itself, a copy of a numeric ndarray (same bits, shape, order,
    not the same object), and anything else by copy.deepcopy (nested lists copied, object arrays
    deep-copied)."""
    import copy

    from brakelab.analysis import kalman

    deepcopy = kalman._kalman_filter.deepcopy
    assert deepcopy is not copy.deepcopy
    z = 3.25
    assert deepcopy(z) is z is copy.deepcopy(z)
    for a in (np.array([[1.5], [-2.0]]), np.arange(6.0).reshape(2, 3).T, np.array([1, 2], dtype=np.int64)):
        ours, theirs = deepcopy(a), copy.deepcopy(a)
        assert ours is not a and ours.tobytes() == theirs.tobytes() and ours.shape == theirs.shape
        assert ours.flags.c_contiguous == theirs.flags.c_contiguous and ours.dtype == theirs.dtype
    nested = [[1.0], [2.0]]
    copied = deepcopy(nested)
    assert copied == nested and copied is not nested and copied[0] is not nested[0]
    objects = np.array([[1.0], None], dtype=object)
    copied = deepcopy(objects)
    assert copied[0] == [1.0] and copied[0] is not objects[0]
    kf = kalman.KalmanFilter(dim_x=2, dim_z=2)
    z = np.array([[1.0], [2.0]])
    kf.update(z)
    assert kf.z is not z and kf.z.tobytes() == z.tobytes()
