"""Peak friction estimate on friction-used samples drawn from known Burckhardt curves."""

from __future__ import annotations

import numpy as np
import pytest

from brakelab.analysis.friction import estimate_friction
from brakelab.analysis.wheels import WheelEstimate
from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics.tyre import SURFACES, burckhardt_mu, burckhardt_peak, load_factor

VEH = load_vehicle("fenice")


def wheels_from(slip: np.ndarray, surface: str, noise: float, seed: int, fz: float = 600.0) -> WheelEstimate:
    """Four wheels following ``slip`` (n,) on ``surface``, friction used with noise, at load ``fz``."""
    s = SURFACES[surface]
    rng = np.random.default_rng(seed)
    n = slip.size
    lf = load_factor(fz, VEH.tyre.nominal_load_n, VEH.tyre.load_sensitivity)
    mu = np.array([burckhardt_mu(x, s.c1, s.c2, s.c3, 0.0, 0.0) for x in slip]) * lf
    mu4 = mu[:, None] + rng.normal(0.0, noise, (n, 4))
    slip4 = np.repeat(slip[:, None], 4, axis=1)
    fz4 = np.full((n, 4), fz)
    zeros = np.zeros((n, 4))
    return WheelEstimate(omega_radps=np.full((n, 4), 50.0), alpha_radps2=zeros, slip_kinematic=slip4, slip=slip4,
                         brake_torque_nm=zeros, regen_torque_nm=zeros, fx_n=mu4 * fz4, fx_from_torque=np.ones((n, 4), bool),
                         fz_n=fz4, mu_used=mu4, locked=slip4 > 0.9, axle_force_n=np.zeros((n, 2)),
                         axle_load_n=np.full((n, 2), 2 * fz), total_ground_force_n=(mu4 * fz4).sum(axis=1))


@pytest.mark.parametrize("surface", ["fs_dry", "fs_wet", "asphalt_dry", "asphalt_wet"])
def test_peak_found_when_the_tyre_passes_it(surface):
    s = SURFACES[surface]
    slip = np.linspace(0.0, 0.6, 300)
    fr = estimate_friction(wheels_from(slip, surface, 0.02, seed=3), np.full(slip.size, 15.0), VEH)
    true_peak = burckhardt_peak(s.c1, s.c2, s.c3)[1]
    assert fr.observable, fr.reason
    assert fr.mu_peak == pytest.approx(true_peak, rel=0.02)
    assert abs(fr.mu_peak - true_peak) < 4 * fr.mu_peak_std
    assert fr.slip_peak == pytest.approx(burckhardt_peak(s.c1, s.c2, s.c3)[0], abs=0.05)


def test_gentle_braking_gives_a_lower_bound_not_a_peak():
    slip = np.linspace(0.0, 0.03, 300)  # never near the peak slip (0.17)
    s = SURFACES["fs_dry"]
    fr = estimate_friction(wheels_from(slip, "fs_dry", 0.02, seed=4), np.full(slip.size, 15.0), VEH)
    assert not fr.observable
    assert "slip reached" in fr.reason
    used = burckhardt_mu(0.03, s.c1, s.c2, s.c3, 0.0, 0.0)
    assert fr.mu_peak <= fr.mu_used_max  # the bound is the whole car's (here: the four wheels' mean)
    assert used - 0.05 < fr.mu_peak < burckhardt_peak(s.c1, s.c2, s.c3)[1]


def test_the_answer_does_not_depend_on_the_order_of_the_samples():
    slip = np.concatenate([np.linspace(0.0, 0.5, 200), np.linspace(0.5, 0.05, 200)])
    a = estimate_friction(wheels_from(slip, "fs_wet", 0.02, seed=5), np.full(slip.size, 15.0), VEH)
    b = estimate_friction(wheels_from(slip[::-1], "fs_wet", 0.02, seed=5), np.full(slip.size, 15.0), VEH)
    assert a.mu_peak == pytest.approx(b.mu_peak, rel=0.01)


def test_load_sensitivity_is_removed():
    """Heavily loaded wheels use less friction; the estimate is the surface at nominal load."""
    slip = np.linspace(0.0, 0.6, 300)
    s = SURFACES["fs_dry"]
    wheels = wheels_from(slip, "fs_dry", 0.01, seed=6, fz=1000.0)
    fr = estimate_friction(wheels, np.full(slip.size, 15.0), VEH)
    assert fr.mu_peak == pytest.approx(burckhardt_peak(s.c1, s.c2, s.c3)[1], rel=0.02)
    assert wheels.mu_used.max() < 0.98 * fr.mu_peak  # what the loaded tyre used is below the nominal peak
    assert fr.mu_used_max == pytest.approx(fr.mu_peak, rel=0.02)  # ... and the lower bound is at nominal load


def test_slow_samples_are_not_used():
    slip = np.linspace(0.0, 0.6, 300)
    fr = estimate_friction(wheels_from(slip, "fs_dry", 0.02, seed=7), np.full(slip.size, 2.0), VEH)
    assert not fr.observable and fr.samples == 0


@pytest.mark.parametrize("noise, observable", [
    (0.1, True),  # a precise peak (std about 2 %)
    (0.3, False),  # reached, but the fit's std is about 7 %: not an observation, the lower bound
])
def test_a_reached_peak_is_reported_only_when_the_fit_is_precise(noise, observable):
    """A lock-up on a wet track (a few samples up to the peak, then the slide) with growing noise."""
    s = SURFACES["fs_wet"]
    slip = np.concatenate([np.linspace(0.0, 0.3, 30), np.full(20, 1.0)])
    fr = estimate_friction(wheels_from(slip, "fs_wet", noise, seed=8), np.full(slip.size, 15.0), VEH)
    true_peak = burckhardt_peak(s.c1, s.c2, s.c3)[1]
    assert fr.observable is observable, fr.reason
    if observable:
        assert abs(fr.mu_peak - true_peak) < 2 * fr.mu_peak_std
    else:
        assert "peak uncertain" in fr.reason and fr.mu_peak <= fr.mu_used_max


def test_a_sudden_lock_up_is_not_an_observed_peak():
    """The tyre jumps from small slip to locked within two samples (a front axle locking at
    200 Hz): slip below the peak and the slide above it, nothing near the top. The flat fit
    that joins them must not pass as the peak (issue 9: 0.96 +- 0.005 on a mu 1.4 track); the
    answer is a lower bound at or below the truth."""
    s = SURFACES["fs_dry"]
    slip = np.concatenate([np.linspace(0.0, 0.04, 60), [0.5], np.ones(200)])
    fr = estimate_friction(wheels_from(slip, "fs_dry", 0.01, seed=11), np.full(slip.size, 15.0), VEH)
    _, mu_true = burckhardt_peak(s.c1, s.c2, s.c3)
    assert fr.observable is False
    assert "either side" in fr.reason or "below" in fr.reason
    assert fr.mu_peak <= mu_true * 1.02


def test_the_lower_bound_is_the_whole_cars_friction():
    """One wheel's friction used can read high (its share of the load transfer is a model); the
    bound is the car's: the sum of the braking forces over the sum of the (load-weighted) loads."""
    slip = np.linspace(0.0, 0.05, 300)
    wh = wheels_from(slip, "fs_dry", 0.0, seed=12)
    wh.mu_used[:, 0] *= 1.3  # one wheel reads 30 % high
    wh.fx_n[:, 0] *= 1.3
    fr = estimate_friction(wh, np.full(slip.size, 15.0), VEH)
    assert fr.observable is False
    assert fr.mu_used_max > 1.2 * fr.mu_peak  # the wheel's figure ...
    truth_total = wh.total_ground_force_n.max() / (4 * 600.0 * load_factor(600.0, VEH.tyre.nominal_load_n,
                                                                            VEH.tyre.load_sensitivity))
    assert fr.mu_peak == pytest.approx(truth_total, rel=0.01)  # ... the bound the car's


def test_the_pressures_timing_weighs_the_samples_where_the_torque_ramps():
    """The friction used of eq. 2.10 is off by dT/dt times the pressures' timing against the
    wheel speeds: the samples of the ramp weigh less (their variance larger), steady ones as
    before; without a timing uncertainty (a simulator's log) the variance is the old one."""
    from brakelab.analysis.friction import _variance

    slip = np.linspace(0.0, 0.3, 200)
    w = wheels_from(slip, "fs_dry", 0.0, seed=1)
    torque = np.zeros((200, 4))
    torque[50:70] = np.linspace(0.0, 600.0, 20)[:, None]  # a 0.1 s ramp to 600 N m at 200 Hz
    torque[70:] = 600.0
    w.brake_torque_nm = torque
    base, timed = _variance(w, VEH), _variance(w, VEH, 0.005, 0.005)
    assert np.array_equal(base, _variance(w, VEH, 0.0, 0.005))
    assert (timed[55:65] > 4 * base[55:65]).all()
    assert np.allclose(timed[:45], base[:45]) and np.allclose(timed[80:], base[80:])
