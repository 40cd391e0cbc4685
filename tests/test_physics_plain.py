"""brakelab.physics.plain (the numba-free forms the analysis uses) against the simulator's njit
kernels, on random inputs: one set of formulas, two forms, equal to the last bit."""

from __future__ import annotations

import numpy as np
import pytest

from brakelab.physics import brakes, load_transfer, motion, plain, tyre

N = 400


@pytest.fixture
def rng():
    return np.random.default_rng(20261220)


def _elementwise(kernel, *columns):
    return np.array([kernel(*args) for args in zip(*columns)])


def test_tyre_forms_equal_kernels(rng):
    v = rng.uniform(-2, 40, N)
    v[:10] = 0.0
    omega = rng.uniform(-5, 150, N)
    r = rng.uniform(0.2, 0.3, N)
    np.testing.assert_array_equal(plain.steady_slip(v, omega, r, 0.5),
                                  _elementwise(tyre.steady_slip, v, omega, r, [0.5] * N))
    fz = rng.uniform(-100, 3000, N)
    np.testing.assert_array_equal(plain.load_factor(fz, 800.0, 0.3), _elementwise(tyre.load_factor, fz, [800.0] * N,
                                                                                 [0.3] * N))
    slip = np.concatenate([rng.uniform(-1.5, 1.5, N), [0.0, 5e-5, -5e-5, 1.0, 2.0]])
    for c in ((1.872, 30.0, 0.35), (0.05, 306.39, 0.0), (1.2801, 23.99, 0.52)):
        for s in slip:
            assert plain.relaxation_length(float(s), 0.12, *c) == tyre.relaxation_length(float(s), 0.12, *c)
    for args in zip(slip, v, omega, r, rng.uniform(0.003, 0.2, N), rng.uniform(1e-4, 1e-3, N)):
        args = tuple(float(a) for a in args)
        assert plain.slip_state_step(*args) == tyre.slip_state_step(*args)
    for c in ((1.872, 30.0, 0.35), (0.05, 306.39, 0.0), (1.2801, 23.99, 0.52), (0.4004, 33.708, 0.1204)):
        assert plain.burckhardt_peak(*c) == tyre.burckhardt_peak(*c)


def test_slip_state_series_equals_its_compilation(rng):
    """The analysis' slip-state recursion (plain floats on lists) and its numba compilation (on
    arrays, what a campaign worker runs) agree bit for bit: free rolling, lock-ups, spin-ups,
    chatter, a start below 0.1 m/s, slips across the whole curve and past 1."""
    n = 600
    v = np.maximum(0.0, np.linspace(30.0, -1.0, n) + rng.normal(0, 0.3, n))
    for start in (v[0], 0.05):
        v[0] = start
        for r in (0.203, 0.2251):
            omega = (v / r) * np.clip(1.0 - np.abs(rng.normal(0, 0.4, n)), -0.3, 1.3)
            omega[n // 3:n // 2] = 0.0
            for c in ((1.872, 30.0, 0.35), (0.05, 306.39, 0.0), (1.2801, 23.99, 0.52)):
                for sigma0, dt, sub in ((0.12, 0.005, 5), (0.3, 0.002, 4), (0.05, 0.01, 1)):
                    want = plain.slip_state_series(v.tolist(), omega.tolist(), r, sigma0, *c, dt, sub)
                    got = tyre.slip_state_series(v, omega, r, sigma0, *c, dt, sub)
                    assert np.abs(want).max() > 0.5  # a lock-up is in it
                    np.testing.assert_array_equal(got, want)


def test_motion_forms_equal_kernels(rng):
    v = rng.uniform(-5, 40, N)
    np.testing.assert_array_equal(plain.drag_force(v, 1.2, 1.1, 1.3),
                                  _elementwise(motion.drag_force, v, [1.2] * N, [1.1] * N, [1.3] * N))
    np.testing.assert_array_equal(plain.downforce(v, 1.2, 2.5, 1.3),
                                  _elementwise(motion.downforce, v, [1.2] * N, [2.5] * N, [1.3] * N))
    x = np.concatenate([rng.uniform(-50, 50, N), [0.0]])
    np.testing.assert_array_equal(plain.regularised_sign(x, 0.7), _elementwise(motion.regularised_sign, x, [0.7] * (N + 1)))


def test_brake_forms_equal_kernels(rng):
    temp = rng.uniform(250, 900, N)
    speed = rng.uniform(0, 40, N)
    ff = plain.pad_friction_factor(temp, speed, 573.0, 773.0, 0.3, 0.02)
    np.testing.assert_array_equal(ff, _elementwise(brakes.pad_friction_factor, temp, speed, [573.0] * N, [773.0] * N,
                                                   [0.3] * N, [0.02] * N))
    p = rng.uniform(-1e5, 1.2e7, N)
    gain = plain.caliper_gain_nm_per_pa(0.025, 4, 0.09, 0.45)
    assert gain == brakes.caliper_gain_nm_per_pa(0.025, 4, 0.09, 0.45)
    np.testing.assert_array_equal(plain.brake_capacity(p, gain, ff, 900.0),
                                  _elementwise(brakes.brake_capacity, p, [gain] * N, ff, [900.0] * N))


def test_axle_loads_equal_kernel(rng):
    ground = rng.uniform(-2000, 6000, N)
    down = rng.uniform(0, 800, N)
    ours = plain.axle_normal_loads(280.0, 9.80665, 0.0, 1.53, 0.8, 0.3, ground, down, 0.45)
    theirs = np.array([load_transfer.axle_normal_loads(280.0, 9.80665, 0.0, 1.53, 0.8, 0.3, g, d, 0.45)
                       for g, d in zip(ground, down)])
    np.testing.assert_array_equal(np.column_stack(ours), theirs)
