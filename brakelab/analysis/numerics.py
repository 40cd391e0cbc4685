"""The few numerical routines the analysis took from scipy, in numpy (issue 12: start-up).

Importing ``scipy.signal``, ``scipy.interpolate`` and ``scipy.linalg`` costs the analysis about
0.5 s and tens of MB before it reads a byte; these are small. Each follows scipy's definition
(same boundary conditions and edge handling) and is tested against scipy as the oracle in
``tests/test_analysis_numerics.py``; the design and report code keep using scipy itself.

* :func:`savgol_filter` - ``scipy.signal.savgol_filter`` with ``mode="interp"`` (its default);
* :func:`filtfilt` - ``scipy.signal.filtfilt`` with its default odd padding;
* :func:`cubic_spline` - ``scipy.interpolate.CubicSpline(x, y)(t)`` (not-a-knot ends, extrapolated);
* :func:`pchip` - ``scipy.interpolate.PchipInterpolator(x, y, extrapolate=False)(t)``;
* :func:`block_diag` - ``scipy.linalg.block_diag``.
"""

from __future__ import annotations

import functools
import math

import numpy as np


def block_diag(*blocks) -> np.ndarray:
    """Block-diagonal matrix of 2-D blocks (scalars and 1-D rows are taken as 1 x n)."""
    mats = [np.atleast_2d(np.asarray(b)) for b in blocks]
    if not mats:
        return np.empty((1, 0))
    dtype = np.result_type(*[m.dtype for m in mats])
    out = np.zeros((sum(m.shape[0] for m in mats), sum(m.shape[1] for m in mats)), dtype=dtype)
    r = c = 0
    for m in mats:
        out[r:r + m.shape[0], c:c + m.shape[1]] = m
        r, c = r + m.shape[0], c + m.shape[1]
    return out


def _poly_derivative_rows(t: np.ndarray, at: np.ndarray, polyorder: int, deriv: int) -> np.ndarray:
    """Least-squares weights: row i maps samples at ``t`` to the ``deriv``-th derivative, at
    ``at[i]``, of the polynomial of degree ``polyorder`` fitted to them."""
    vander = t[:, None] ** np.arange(polyorder + 1)[None, :]  # (w, p + 1)
    pinv = np.linalg.pinv(vander)  # coefficients = pinv @ samples
    powers = np.arange(polyorder + 1)
    factor = np.array([math.prod(range(p - deriv + 1, p + 1)) if p >= deriv else 0 for p in powers], dtype=float)
    expo = np.maximum(powers - deriv, 0)
    basis = factor[None, :] * at[:, None] ** expo[None, :]  # d^deriv/dt^deriv of t^p at ``at``
    return basis @ pinv


@functools.lru_cache(maxsize=16)
def _savgol_rows(window_length: int, polyorder: int, deriv: int) -> tuple[np.ndarray, np.ndarray]:
    """(centre weights, edge rows) of :func:`savgol_filter`, computed once per filter (read-only)."""
    half = window_length // 2
    centred = np.arange(-half, half + 1, dtype=float)
    weights = _poly_derivative_rows(centred, np.zeros(1), polyorder, deriv)[0]
    t = np.arange(window_length, dtype=float)
    edge = _poly_derivative_rows(t, t, polyorder, deriv)
    weights.flags.writeable = edge.flags.writeable = False
    return weights, edge


def savgol_filter(x: np.ndarray, window_length: int, polyorder: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """Savitzky-Golay filter of the 1-D ``x`` (``window_length`` odd, > ``polyorder``): the
    ``deriv``-th derivative (per ``delta``) of a local polynomial fit; at each end the polynomial
    fitted to the first / last window (scipy's ``mode="interp"``)."""
    x = np.asarray(x, dtype=float)
    n = x.size
    if window_length % 2 != 1 or window_length <= polyorder or n < window_length:
        raise ValueError("window_length must be odd, larger than polyorder and at most len(x)")
    half = window_length // 2
    weights, edge = _savgol_rows(window_length, polyorder, deriv)
    out = np.empty(n)
    windows = np.lib.stride_tricks.sliding_window_view(x, window_length)
    out[half:n - half] = windows @ weights
    out[:half] = edge[:half] @ x[:window_length]
    out[n - half:] = edge[window_length - half:] @ x[n - window_length:]
    return out / delta**deriv


def _lfilter(b: np.ndarray, a: np.ndarray, x: np.ndarray, zi: np.ndarray) -> np.ndarray:
    """Direct form II transposed, ``a[0] == 1`` and ``len(b) == len(a)``, initial state ``zi``."""
    order = len(a) - 1
    z = [float(v) for v in zi]
    bb = [float(v) for v in b]
    aa = [float(v) for v in a]
    if order == 1:  # first order (the pitch blend's): the loop below with its one state a local
        z0, b0, b1, a1 = z[0], bb[0], bb[1], aa[1]
        ys = []
        for xk in x.tolist():
            yk = z0 + b0 * xk
            z0 = b1 * xk - a1 * yk
            ys.append(yk)
        return np.array(ys, dtype=float)
    out = np.empty(x.size)
    for k, xk in enumerate(x.tolist()):
        yk = z[0] + bb[0] * xk
        for j in range(order - 1):
            z[j] = z[j + 1] + bb[j + 1] * xk - aa[j + 1] * yk
        z[order - 1] = bb[order] * xk - aa[order] * yk
        out[k] = yk
    return out


@functools.lru_cache(maxsize=16)
def _filter_state(b_bytes: bytes, a_bytes: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(b, a, zi) of :func:`filtfilt`: the coefficients (float64, at least 2 of each; given as
    their bytes, so that a cached entry is of these very bits) padded to one length and divided
    by ``a[0]``, and scipy's ``lfilter_zi``; computed once per filter (the pitch blend's is the
    same at every event), read-only."""
    b = np.frombuffer(b_bytes, dtype=float)
    a = np.frombuffer(a_bytes, dtype=float)
    n = max(len(a), len(b))
    b = np.concatenate([b, np.zeros(n - len(b))]) / a[0]
    a = np.concatenate([a, np.zeros(n - len(a))]) / a[0]
    # lfilter_zi: (I - A^T) zi = b[1:] - a[1:] b[0], A the companion matrix of a
    companion = np.zeros((n - 1, n - 1))
    companion[0, :] = -a[1:]
    companion[1:, :-1] += np.eye(n - 2)
    zi = np.linalg.solve(np.eye(n - 1) - companion.T, b[1:] - a[1:] * b[0])
    for arr in (b, a, zi):
        arr.flags.writeable = False
    return b, a, zi


def filtfilt(b, a, x: np.ndarray) -> np.ndarray:
    """Zero-phase IIR filter of the 1-D ``x``: forward, then backward, after odd extension by
    ``3 max(len(a), len(b))`` samples at each end and with the steady-state initial conditions
    (scipy's ``lfilter_zi``) scaled to the first sample of each pass."""
    b = np.atleast_1d(np.asarray(b, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    x = np.asarray(x, dtype=float)
    n = max(len(a), len(b))
    padlen = 3 * n
    if x.size <= padlen:
        raise ValueError(f"the input must be longer than {padlen} samples")
    if n < 2:
        return x * (b[0] / a[0]) ** 2
    if b.ndim != 1 or a.ndim != 1:
        raise ValueError("b and a must be 1-D")
    b, a, zi = _filter_state(b.tobytes(), a.tobytes())
    ext = np.concatenate((2 * x[0] - x[padlen:0:-1], x, 2 * x[-1] - x[-2:-(padlen + 2):-1]))
    y = _lfilter(b, a, ext, zi * ext[0])
    y = _lfilter(b, a, y[::-1], zi * y[-1])[::-1]
    return y[padlen:-padlen]


def _ppoly_eval(x: np.ndarray, c: np.ndarray, t: np.ndarray, extrapolate: bool) -> np.ndarray:
    """Piecewise cubic with breakpoints ``x`` and coefficients ``c`` (4, n-1), highest power first, at ``t``."""
    t = np.asarray(t, dtype=float)
    i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, x.size - 2)
    d = t - x[i]
    y = ((c[0, i] * d + c[1, i]) * d + c[2, i]) * d + c[3, i]
    if not extrapolate:
        y = np.where((t < x[0]) | (t > x[-1]), np.nan, y)
    return y


def _hermite_coefficients(x: np.ndarray, y: np.ndarray, slopes: np.ndarray) -> np.ndarray:
    dx = np.diff(x)
    secant = np.diff(y) / dx
    t = (slopes[:-1] + slopes[1:] - 2.0 * secant) / dx
    return np.stack([t / dx, (secant - slopes[:-1]) / dx - t, slopes[:-1], y[:-1]])


def _solve_tridiagonal(lower: np.ndarray, diag: np.ndarray, upper: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Thomas algorithm: ``lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i]``."""
    n = diag.size
    lo, di, up, r = lower.tolist(), diag.tolist(), upper.tolist(), rhs.tolist()
    # (the recurrences on the previous values held in locals: the same operations in the same order)
    c = up[0] / di[0]
    d = r[0] / di[0]
    cp, dp = [c], [d]
    for lo_i, di_i, up_i, r_i in zip(lo[1:n - 1], di[1:n - 1], up[1:n - 1], r[1:n - 1]):
        m = di_i - lo_i * c
        c = up_i / m
        d = (r_i - lo_i * d) / m
        cp.append(c)
        dp.append(d)
    if n == 1:
        return np.array([d])
    m = di[-1] - lo[-1] * c  # the last row: no upper neighbour
    d = (r[-1] - lo[-1] * d) / m
    out = [d]
    for c_i, d_i in zip(reversed(cp), reversed(dp)):  # (rows n - 2 .. 0)
        d = d_i - c_i * d
        out.append(d)
    out.reverse()
    return np.array(out)


def cubic_spline(x: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The not-a-knot cubic spline through (``x``, ``y``) (``x`` increasing, at least 4 points)
    at ``t``, extrapolated beyond the ends with the end pieces."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = x.size
    if n < 4:
        raise ValueError("cubic_spline needs at least 4 points")
    dx = np.diff(x)
    secant = np.diff(y) / dx
    # the slopes s solve a tridiagonal system (scipy's CubicSpline, bc_type="not-a-knot")
    lower, diag, upper, rhs = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    diag[1:-1] = 2.0 * (dx[:-1] + dx[1:])
    upper[1:-1] = dx[:-1]
    lower[1:-1] = dx[1:]
    rhs[1:-1] = 3.0 * (dx[1:] * secant[:-1] + dx[:-1] * secant[1:])
    d0 = x[2] - x[0]
    diag[0], upper[0] = dx[1], d0
    rhs[0] = ((dx[0] + 2.0 * d0) * dx[1] * secant[0] + dx[0] ** 2 * secant[1]) / d0
    d1 = x[-1] - x[-3]
    diag[-1], lower[-1] = dx[-2], d1
    rhs[-1] = (dx[-1] ** 2 * secant[-2] + (2.0 * d1 + dx[-1]) * dx[-2] * secant[-1]) / d1
    slopes = _solve_tridiagonal(lower, diag, upper, rhs)
    return _ppoly_eval(x, _hermite_coefficients(x, y, slopes), t, extrapolate=True)


def _pchip_end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > abs(3.0 * m0):
        return 3.0 * m0
    return d


def pchip(x: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The monotone piecewise-cubic Hermite interpolant (Fritsch-Butland slopes, scipy's
    ``PchipInterpolator``) through (``x``, ``y``) at ``t``; NaN outside [x[0], x[-1]]."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < 3:
        raise ValueError("pchip needs at least 3 points")
    h = np.diff(x)
    m = np.diff(y) / h
    slopes = np.zeros(x.size)
    sm = np.sign(m)
    flat = (sm[1:] != sm[:-1]) | (m[1:] == 0) | (m[:-1] == 0)
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        whmean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
        slopes[1:-1] = np.where(flat, 0.0, 1.0 / whmean)
    slopes[0] = _pchip_end_slope(h[0], h[1], m[0], m[1])
    slopes[-1] = _pchip_end_slope(h[-1], h[-2], m[-1], m[-2])
    return _ppoly_eval(x, _hermite_coefficients(x, y, slopes), t, extrapolate=False)
