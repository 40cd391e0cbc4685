"""Physics: pure functions of state and parameters, one module per domain, SI units.

Hot-path functions are compiled with numba (``@njit``) and called by the simulation engine;
they are plain functions of floats and can be called from Python as well. The analysis uses the
numba-free array forms in :mod:`brakelab.physics.plain` instead (it must not import numba: start-up).
"""
