"""Property-based: for any valid parameters the car comes to rest and stays there."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.physics.tyre import SURFACES as SURFACE_SETS
from brakelab.physics.tyre import burckhardt_peak, initial_slope
from brakelab.simulation.scenario import Scenario

SURFACES = ["fs_dry", "fs_wet", "asphalt_dry", "asphalt_wet", "concrete_dry", "cobblestone_dry"]


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    speed_kmh=st.floats(15.0, 110.0),
    surface=st.sampled_from(SURFACES),
    balance=st.floats(0.5, 0.85),
    grade_pct=st.floats(-10.0, 10.0),
    abs_on=st.booleans(),
    manoeuvre=st.sampled_from(["ebs", "demand"]),
    strategy=st.sampled_from(["friction", "series"]),
)
def test_car_stops_and_stays_stopped(speed_kmh, surface, balance, grade_pct, abs_on, manoeuvre, strategy):
    vehicle = load_vehicle("fenice", {"brakes.balance_front": balance})
    scen = Scenario(manoeuvre=manoeuvre, initial_speed_kmh=speed_kmh, surface=surface, grade_pct=grade_pct,
                    abs=abs_on, strategy=strategy, hold_time_s=1.5, max_duration_s=40.0,
                    demand_profile=[{"t_s": 0.0, "value": 0.0}, {"t_s": 0.3, "value": 6.0}])
    r = simulate(vehicle, scen)
    for name, values in r.channels.items():
        assert np.all(np.isfinite(values)), name
    stand = r.events["standstill_s"]
    assert stand is not None, "never came to rest"
    settled = r.t_s >= stand + 1.0  # the tyres' carcass springs settle within a second
    v = r["v_mps"][settled]
    x = r["x_m"][settled]
    omega = r["omega_radps"][settled]
    assert np.max(np.abs(v)) < 1e-3  # no creeping ...
    assert np.ptp(x) < 1e-3  # ... over the last second
    assert np.all(omega == 0.0)  # the brakes hold every wheel: no chatter
    # and it never rolled back more than the tyres' carcass deflection at peak force, sigma mu_peak / (dmu/ds)(0)
    c = SURFACE_SETS[surface]
    deflection = vehicle.tyre.relaxation_length_m * burckhardt_peak(c.c1, c.c2, c.c3)[1] / initial_slope(c.c1, c.c2, c.c3)
    assert r["x_m"][r.t_s >= stand].min() > r["x_m"][np.searchsorted(r.t_s, stand)] - 1.5 * deflection
