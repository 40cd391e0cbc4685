"""filterpy's linear Kalman filter, loaded without scipy (issue 12: start-up, issue 13: memory).

The analysis uses filterpy's :class:`KalmanFilter`, :func:`rts_smoother` and
:func:`Q_discrete_white_noise`. Imported the ordinary way they cost about 1.3 s and 100 MB:
``filterpy.kalman``'s package ``__init__`` imports every filter filterpy has (EKF, UKF, IMM,
...); ``filterpy/kalman/kalman_filter.py`` imports ``filterpy.stats`` (for ``logpdf``, used only
by the ``log_likelihood``/``likelihood`` properties), whose module imports ``scipy.stats``,
``scipy.linalg`` and ``scipy.sparse``; and ``filterpy.common`` imports ``scipy.linalg`` (for
``block_diag`` and ``expm``) in ``discretization.py`` and ``kinematic.py``.

None of that scipy code is on the filter's path. So this module executes filterpy's own source
files, unchanged, as private modules, with their imports redirected:

* ``kalman_filter.py`` (``KalmanFilter``, ``rts_smoother``): ``from filterpy.common import
  pretty_str, reshape_z`` is served by ``filterpy/common/helpers.py`` (numpy and the standard
  library only), and ``from filterpy.stats import logpdf`` by a function that imports
  ``filterpy.stats`` (and so scipy) when it is first called;
* ``discretization.py`` (``Q_discrete_white_noise``): ``from scipy.linalg import expm,
  block_diag`` gets :func:`brakelab.analysis.numerics.block_diag` (a copy of the blocks into a
  zero matrix, equal to scipy's bit for bit) and an ``expm`` that imports scipy when called.

Every other import of those files is the ordinary one, but for one name: ``kalman_filter.py``'s
``dot`` (``from numpy import dot``) is numpy's C ``dot`` itself, without the ``__array_function__``
dispatch that ``numpy.dot`` wraps it in (a Python call per product, for arrays that are not
ndarrays; the filter's are ndarrays: the same function computes the same product). The filter
and the smoother take some 11,000 products of small matrices a campaign run, which that dispatch
made a tenth slower (issue 13). That is a numpy internal (``numpy.dot._implementation``): checked
at import against ``numpy.dot``, else ``numpy.dot`` itself. Likewise its ``deepcopy`` (``from copy
import deepcopy``, which ``update`` calls once to keep the measurement as ``self.z``) returns at
once what ``copy.deepcopy`` returns for the measurements the filters give (a float: itself; an
ndarray of numbers: the array's own ``__deepcopy__``, a copy), without ``copy.deepcopy``'s generic
dispatch and memo (a tenth of an update); anything else goes to ``copy.deepcopy``.

The code that runs is filterpy's, so the results are filterpy's exactly (``tests/test_analysis_numerics.py`` compares them with a normally
imported ``filterpy.kalman.KalmanFilter``, and checks that importing the analysis leaves scipy
out of ``sys.modules``).
"""

from __future__ import annotations

import builtins
import copy
import importlib
import importlib.util
from pathlib import Path
from types import ModuleType
from typing import Any, Callable

import numpy as np

from brakelab.analysis import numerics

__all__ = ["KalmanFilter", "Q_discrete_white_noise", "inv", "rts_smoother"]


def _filterpy_dir() -> Path:
    spec = importlib.util.find_spec("filterpy")  # the package's __init__ imports nothing heavy
    if spec is None or spec.origin is None:
        raise ModuleNotFoundError("No module named 'filterpy'", name="filterpy")
    return Path(spec.origin).parent


def _deferred(module: str, name: str) -> Callable[..., Any]:
    """``module.name``, imported at the first call."""
    def call(*args: Any, **kwargs: Any) -> Any:
        return getattr(importlib.import_module(module), name)(*args, **kwargs)
    call.__name__ = call.__qualname__ = name
    call.__doc__ = f"{module}.{name}, imported at the first call (brakelab.analysis.kalman)."
    return call


def _namespace(name: str, **attrs: Any) -> ModuleType:
    module = ModuleType(name)
    module.__dict__.update(attrs)
    return module


def _exec_file(path: Path, name: str, redirects: dict[str, ModuleType]) -> ModuleType:
    """Execute the source file ``path`` as a module called ``name`` (not put in sys.modules),
    its ``import``/``from ... import`` of a module in ``redirects`` served from there."""
    real_import = builtins.__import__

    def redirected_import(mod: str, globals: Any = None, locals: Any = None, fromlist: Any = (), level: int = 0):
        if level == 0 and mod in redirects:
            return redirects[mod]
        return real_import(mod, globals, locals, fromlist, level)

    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    # the module's own builtins: only its import statements see the redirection
    module.__dict__["__builtins__"] = {**builtins.__dict__, "__import__": redirected_import}
    spec.loader.exec_module(module)
    return module


def _undispatched_dot() -> Callable[..., Any]:
    """numpy's C ``dot`` without the ``__array_function__`` dispatch of ``numpy.dot`` (which
    only matters for arguments that are not ndarrays), where this numpy has it and it gives
    ``numpy.dot``'s products on a test; else ``numpy.dot``."""
    impl = getattr(np.dot, "_implementation", None)
    if impl is None or not callable(impl):
        return np.dot
    try:
        a = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.25], [0.5, 0.25, 2.0]]) / 3.0
        x = np.array([[0.1], [-2.0], [7.0]])
        tests = ((a, a), (a, x), (a.T, a), (x.T, a), (a[:1], x), (2.5, a))
        if all(np.array_equal(impl(p, q), np.dot(p, q)) for p, q in tests):
            return impl
    except Exception:
        pass
    return np.dot


def _measurement_deepcopy(x: Any, memo: dict | None = None) -> Any:
    """``copy.deepcopy(x, memo)``: the same object for a float (atomic to ``copy``) and for an
    ndarray without Python objects in it (a copy by its ``__deepcopy__``, which for such an array
    uses no memo), without the generic dispatch; anything else by ``copy.deepcopy`` itself."""
    cls = type(x)
    if cls is float:
        return x
    if cls is np.ndarray and not x.dtype.hasobject:
        return x.__deepcopy__({} if memo is None else memo)
    return copy.deepcopy(x, memo)


def _load() -> tuple[ModuleType, ModuleType]:
    root = _filterpy_dir()
    helpers = _exec_file(root / "common" / "helpers.py", "brakelab.analysis._filterpy_helpers", {})
    common = _namespace("filterpy.common", pretty_str=helpers.pretty_str, reshape_z=helpers.reshape_z)
    stats = _namespace("filterpy.stats", logpdf=_deferred("filterpy.stats", "logpdf"))
    kalman_filter = _exec_file(root / "kalman" / "kalman_filter.py", "brakelab.analysis._filterpy_kalman_filter",
                               {"filterpy.common": common, "filterpy.stats": stats})
    kalman_filter.dot = _undispatched_dot()  # the module's ``from numpy import dot``
    kalman_filter.deepcopy = _measurement_deepcopy  # the module's ``from copy import deepcopy``
    linalg = _namespace("scipy.linalg", block_diag=numerics.block_diag, expm=_deferred("scipy.linalg", "expm"))
    discretization = _exec_file(root / "common" / "discretization.py", "brakelab.analysis._filterpy_discretization",
                                {"scipy.linalg": linalg})
    return kalman_filter, discretization


_kalman_filter, _discretization = _load()

KalmanFilter = _kalman_filter.KalmanFilter
rts_smoother = _kalman_filter.rts_smoother
Q_discrete_white_noise = _discretization.Q_discrete_white_noise
# found here by pickle (a filter handed to another process), the private modules being nowhere on sys.path
for _obj in (KalmanFilter, rts_smoother, Q_discrete_white_noise):
    _obj.__module__ = __name__


def _lapack_inv() -> Callable[[np.ndarray], np.ndarray] | None:
    """``numpy.linalg.inv`` of a float64 square matrix without its wrapper's generic work: the
    same LAPACK routine (numpy's ``_umath_linalg.inv`` gufunc, ``gesv`` against the identity)
    under the same floating-point error state (a singular matrix raises ``LinAlgError``), so
    the very same result. Those are numpy internals: None (use numpy.linalg.inv) where this
    numpy has them not, or where they do not give numpy.linalg.inv's result on a test matrix."""
    try:
        from numpy._core._ufunc_config import _extobj_contextvar, _make_extobj
        from numpy.linalg import _umath_linalg
        from numpy.linalg._linalg import _raise_linalgerror_singular

        # numpy.linalg.inv's errstate(call=..., invalid="call", over/divide/under="ignore")
        state = _make_extobj(call=_raise_linalgerror_singular, all=None, divide="ignore", over="ignore",
                             under="ignore", invalid="call")
        gufunc, set_state, reset_state = _umath_linalg.inv, _extobj_contextvar.set, _extobj_contextvar.reset
    except (ImportError, AttributeError, TypeError):
        return None

    def lapack_inv(a: np.ndarray) -> np.ndarray:
        if type(a) is np.ndarray and a.ndim == 2 and a.dtype.char == "d" and a.shape[0] == a.shape[1] > 0:
            token = set_state(state)
            try:
                return gufunc(a)  # (a float64 array: numpy's "d->d" loop, which numpy.linalg.inv names)
            finally:
                reset_state(token)
        return np.linalg.inv(a)

    try:
        test = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.25], [0.5, 0.25, 2.0]]) / 3.0
        same = np.array_equal(lapack_inv(test), np.linalg.inv(test))
        try:
            lapack_inv(np.ones((2, 2)))
            same = False  # singular: numpy.linalg.inv raises
        except np.linalg.LinAlgError:
            pass
    except Exception:
        return None
    return lapack_inv if same else None


#: ``numpy.linalg.inv``, the same result with less overhead for the filters' small matrices (the
#: smoother inverts a 4 x 4 matrix at each step); for the filters' ``inv`` hooks
inv: Callable[[np.ndarray], np.ndarray] = _lapack_inv() or np.linalg.inv
