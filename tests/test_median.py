"""brakelab.median equals numpy's median bit for bit, without importing numpy.ma."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from brakelab.median import median, nanmedian

finite = st.floats(-1e12, 1e12, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(arrays(np.float64, st.integers(1, 60), elements=finite))
def test_median_equals_numpy_on_floats(x):
    assert median(x) == np.median(x)
    assert type(median(x)) is type(np.median(x))


@settings(max_examples=200, deadline=None)
@given(arrays(np.int64, st.integers(1, 40), elements=st.integers(-10**6, 10**6)))
def test_median_equals_numpy_on_integers(x):
    assert median(x) == np.median(x)
    assert np.asarray(median(x)).dtype == np.asarray(np.median(x)).dtype


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 6), st.integers(1, 9)),
              elements=st.one_of(st.floats(-1e6, 1e6), st.just(float("nan")))), st.sampled_from([0, 1]))
def test_median_along_an_axis_and_with_nans(x, axis):
    np.testing.assert_array_equal(median(x, axis=axis), np.median(x, axis=axis))
    assert np.isnan(median(x)) == np.isnan(np.median(x))
    if not np.isnan(np.median(x)):
        assert median(x) == np.median(x)


@settings(max_examples=400, deadline=None)
@given(arrays(np.float64, st.integers(2, 40),
              elements=st.sampled_from([0.0, -0.0, 1.0, -1.0, 2.5, 1e-300, float("inf"), float("-inf"), float("nan")])))
def test_median_of_doubles_is_numpys_bit_for_bit(x):
    """The 1-D float64 path: the same bits as numpy's (signed zeros, infinities, NaN), the same type."""
    with np.errstate(invalid="ignore"):  # inf + -inf in the middle: NaN, as numpy's
        got, want = median(x), np.median(x)
        general = median(x.reshape(1, -1))
    assert type(got) is type(want)
    assert np.asarray(got).tobytes() == np.asarray(want).tobytes()
    assert general.tobytes() == want.tobytes()


def test_nanmedian():
    x = np.array([3.0, np.nan, 1.0, 2.0, np.nan, 10.0])
    assert nanmedian(x) == np.nanmedian(x) == 2.5
    assert np.isnan(nanmedian([np.nan, np.nan]))
    assert nanmedian([4.0]) == 4.0


def test_empty_is_nan_as_numpy():
    with pytest.warns(RuntimeWarning):
        assert np.isnan(median(np.array([])))


def test_no_numpy_ma_import():
    code = ("import sys, numpy as np; from brakelab.median import median, nanmedian; "
            "median(np.arange(7.0)); median(np.ones((3, 4)), axis=1); nanmedian([1.0, float('nan')]); "
            "print('numpy.ma' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
