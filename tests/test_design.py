"""Brake design diagrams against the seed's closed forms and the worked numbers of
shared/reference/fenice.md."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from brakelab.cli.main import app
from brakelab.design import diagrams, plots
from brakelab.io.vehicle_file import load_vehicle
from brakelab.physics import closed_form as cf
from brakelab.physics.accumulator import PackParams, initial_soc_from_voltage
from brakelab.plotting import render
from brakelab.units import G_MPS2, kmh_to_mps


@pytest.fixture(scope="module")
def fenice():
    return load_vehicle("fenice")


def _at(x: np.ndarray, y: np.ndarray, x0: float) -> float:
    return float(np.interp(x0, x, y))


# --- fenice.md worked numbers --------------------------------------------------------------


def test_ideal_balance_matches_fenice_md(fenice):
    bd = diagrams.balance_diagram(fenice, 0.6, 1.8, points=13)  # mu steps of 0.1
    assert _at(bd.mu, bd.ideal_ratio, 1.8) == pytest.approx(2.33, abs=0.005)
    assert _at(bd.mu, bd.ideal_share, 1.8) == pytest.approx(0.70, abs=0.005)
    assert _at(bd.mu, bd.ideal_share, 1.0) == pytest.approx(0.58, abs=0.005)
    # FENICE's 0.74 is front-biased: the fronts lock first over the whole range
    assert set(bd.first_axle_linear) == {"front"}


def test_front_lockup_decel_and_efficiency_match_fenice_md(fenice):
    a = diagrams.axle_force_limits(fenice, 1.8)
    assert a.lockup_axle == "front"
    assert a.lockup_decel_mps2 == pytest.approx(16.2, abs=0.05)
    assert a.efficiency == pytest.approx(0.92, abs=0.005)
    # on Fig. 2.2 this is where the installed front line meets the eq. 2.13 front limit
    front_max = _at(a.decel_mps2, a.front_max_n, a.lockup_decel_mps2)
    installed = _at(a.decel_mps2, a.front_installed_n, a.lockup_decel_mps2)
    assert installed == pytest.approx(front_max, rel=1e-6)
    assert a.lockup_force_n == pytest.approx(front_max, rel=1e-6)


def test_regen_limit_at_80_kmh_matches_fenice_md(fenice):
    # fenice.md: "about 10 kW near 420 V ... about 450 N, about 1.6 m/s^2" from the charge limit
    pack = PackParams.from_vehicle(fenice.accumulator)
    soc = initial_soc_from_voltage(420.0, pack, current_a=-24.0)
    r = diagrams.regen_force_limit(fenice, kmh_to_mps(80.0), soc)
    assert r.limited_by == "charge"
    assert r.charge_current_a == pytest.approx(24.0)
    assert r.pack_voltage_v == pytest.approx(420.0, abs=0.01)
    assert r.charge_power_w == pytest.approx(10e3, rel=0.02)
    # fenice.md's "about 450 N" is P / v; the wheel brakes 1 / (eta_motor eta_gearbox) more for
    # the power that reaches the pack (the losses are taken from the wheel's power)
    mo = fenice.motor
    eta = mo.efficiency * mo.gearbox_efficiency
    assert r.force_n == pytest.approx(r.charge_power_w / (eta * kmh_to_mps(80.0)), rel=1e-9)
    assert r.force_n == pytest.approx(450.0 / eta, rel=0.02)
    assert r.decel_mps2 == pytest.approx(1.6 / eta, rel=0.03)
    # the two motors alone could give five times as much at this speed (below the torque cut);
    # regenerating, the wheel torque is the motor's x ratio / gearbox efficiency
    assert r.motor_speed_rpm < mo.torque_cut_speed_rpm
    assert r.motor_force_n == pytest.approx(
        2 * mo.max_torque_nm * mo.reduction_ratio / mo.gearbox_efficiency / fenice.wheels.rolling_radius_rear_m
    )


def test_regen_limit_cut_off_and_full_pack(fenice):
    assert diagrams.regen_force_limit(fenice, kmh_to_mps(4.0)).force_n == 0.0
    assert diagrams.regen_force_limit(fenice, kmh_to_mps(4.0)).limited_by == "cut-off"
    full = diagrams.regen_force_limit(fenice, kmh_to_mps(80.0), soc=1.0)
    assert full.force_n == 0.0 and full.limited_by == "charge"
    # at low speed the charge limit (P / v) is large and the motor envelope binds
    slow = diagrams.regen_force_limit(fenice, kmh_to_mps(15.0))
    assert slow.limited_by == "motor"


# --- Fig. 2.3 ------------------------------------------------------------------------------


def test_ideal_point_lies_on_both_boundaries(fenice):
    fd = diagrams.force_diagram(fenice, (0.6, 1.0, 1.8))
    c = fenice.chassis
    args = (c.mass_kg, c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m)
    for b in fd.boundaries:
        # eq. 2.14 evaluated at the eq. 2.13 point of Dx = mu g gives that point back
        assert cf.front_limit_given_rear(b.mu, *args, b.ideal_rear_n) == pytest.approx(b.ideal_front_n, rel=1e-9)
        assert cf.rear_limit_given_front(b.mu, *args, b.ideal_front_n) == pytest.approx(b.ideal_rear_n, rel=1e-9)
        assert (b.ideal_front_n + b.ideal_rear_n) / c.mass_kg == pytest.approx(b.mu * G_MPS2, rel=1e-9)
        # the I-curve passes through it
        assert _at(fd.ideal_mu, fd.ideal_front_n, b.mu) == pytest.approx(b.ideal_front_n, rel=1e-3)


def test_installed_distribution_agrees_with_closed_form_below_the_knee(fenice):
    # at mu 1.8 the fronts lock with 118 N m per rear wheel, below the 130 N m knee
    fd = diagrams.force_diagram(fenice, (1.8,))
    lock = fd.boundaries[0].installed
    d_lin, axle = cf.lockup_decel(
        1.8, 0.74, fenice.chassis.wheelbase_m, fenice.chassis.cg_to_front_axle_m, fenice.chassis.cg_height_m
    )
    assert lock.limited_by == axle == "front"
    assert lock.decel_mps2 == pytest.approx(d_lin, rel=2e-4)
    assert lock.rear_force_n * fenice.wheels.rolling_radius_rear_m / 2 < fenice.brakes.prop_valve_cut_torque_nm


def test_proportioning_valve_knee_and_torque_limits(fenice):
    inst = diagrams.installed_distribution(fenice)
    b = fenice.brakes
    rear = inst.rear_torque_wheel_nm
    req = inst.torque_request_nm
    below = req < inst.knee_request_nm
    above = (rear > b.prop_valve_cut_torque_nm + 1.0) & (rear < b.max_torque_rear_nm - 1.0)
    slope_below = np.polyfit(req[below], rear[below], 1)[0]
    slope_above = np.polyfit(req[above], rear[above], 1)[0]
    assert slope_below == pytest.approx(0.5 * (1 - b.balance_front))
    assert slope_above == pytest.approx(slope_below / b.prop_valve_cut_factor)
    assert rear.max() == pytest.approx(b.max_torque_rear_nm)
    assert inst.front_torque_wheel_nm.max() == pytest.approx(b.max_torque_front_nm)


def test_rear_biased_car_locks_the_rears_later_with_the_valve():
    # balance 0.5: the rears lock first at mu 1.8, and the valve delays it
    with_valve = load_vehicle("fenice", {"brakes.balance_front": 0.5})
    without = load_vehicle("fenice", {"brakes.balance_front": 0.5, "brakes.prop_valve_enabled": False})
    lock_v = diagrams.force_diagram(with_valve, (1.8,)).boundaries[0].installed
    lock_n = diagrams.force_diagram(without, (1.8,)).boundaries[0].installed
    c = without.chassis
    d_lin, axle = cf.lockup_decel(1.8, 0.5, c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m)
    assert axle == "rear" and lock_n.limited_by == "rear"
    assert lock_n.decel_mps2 == pytest.approx(d_lin, rel=2e-4)
    assert lock_v.decel_mps2 > lock_n.decel_mps2 + 0.5


def test_weak_brakes_are_torque_limited():
    veh = load_vehicle("fenice", {"brakes.max_torque_front_nm": 200.0, "brakes.max_torque_rear_nm": 100.0})
    lock = diagrams.force_diagram(veh, (1.8,)).boundaries[0].installed
    assert lock.limited_by == "torque"
    expected = 2 * 200.0 / veh.wheels.rolling_radius_front_m + 2 * 100.0 / veh.wheels.rolling_radius_rear_m
    assert lock.decel_mps2 == pytest.approx(expected / veh.chassis.mass_kg)


# --- balance over a mu range -----------------------------------------------------------------


def test_best_balance_equalises_the_ends_of_the_range(fenice):
    c = fenice.chassis
    L, lf, lr, k = c.wheelbase_m, c.cg_to_front_axle_m, c.cg_to_rear_axle_m, c.cg_height_m / c.wheelbase_m
    lo, hi = 0.6, 1.8
    phi, worst = diagrams.best_balance(fenice, lo, hi)
    # front lock at mu_lo and rear lock at mu_hi give the same efficiency:
    # (Lr/L)/(phi - lo k) = (Lf/L)/(1 - phi + hi k)  =>  phi = (Lr + k (Lr hi + Lf lo)) / L
    assert phi == pytest.approx((lr + k * (lr * hi + lf * lo)) / L, abs=1e-5)
    for other in (phi - 0.01, phi + 0.01, fenice.brakes.balance_front):
        assert min(diagrams.linear_balance_efficiency(fenice, u, other)[0] for u in np.linspace(lo, hi, 61)) < worst
    bd = diagrams.balance_diagram(fenice, lo, hi)
    assert bd.installed_worst_efficiency == pytest.approx(bd.efficiency_linear[0])  # worst at mu 0.6
    assert np.min(bd.efficiency_best) == pytest.approx(worst)


def test_balance_rejects_bad_ranges(fenice):
    from brakelab.errors import BrakelabInputError

    with pytest.raises(BrakelabInputError, match="mu range must increase"):
        diagrams.balance_diagram(fenice, 1.8, 0.6)
    with pytest.raises(BrakelabInputError, match="tip over the front axle"):
        diagrams.axle_force_limits(fenice, 4.0)


# --- Fig. 2.1 ------------------------------------------------------------------------------


def test_slip_curves_peaks(fenice):
    sc = diagrams.slip_curves()
    step = sc.slip[1] - sc.slip[0]
    for name, mu in sc.mu.items():
        i = int(np.argmax(mu))
        assert mu[i] == pytest.approx(sc.peak_mu[name], abs=1e-4)
        assert mu[i] <= sc.peak_mu[name] + 1e-12
        if sc.peak_slip[name] < 1.0:  # an interior peak (ice has none: c3 = 0)
            assert abs(sc.slip[i] - sc.peak_slip[name]) <= step
        assert mu[0] == 0.0
    assert sc.peak_mu["fs_dry"] == pytest.approx(1.8, abs=0.01)  # FENICE mu_tr
    only = diagrams.slip_curves(("dry", "wet"))
    assert list(only.mu) == ["fs_dry", "fs_wet"]


# --- figures -------------------------------------------------------------------------------


def _figures(veh):
    return {
        "forces": plots.axle_forces_figure(diagrams.axle_force_limits(veh, 1.8)),
        "diagram": plots.force_diagram_figure(diagrams.force_diagram(veh, (1.0, 1.8))),
        "balance": plots.balance_figure(diagrams.balance_diagram(veh, 0.6, 1.8)),
        "slip": plots.slip_curves_figure(diagrams.slip_curves(("dry", "wet", "snow"))),
    }


def test_figures_are_titled_with_units_and_render_identically(fenice):
    first, second = _figures(fenice), _figures(fenice)
    for name, fig in first.items():
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>" or not ax.get_ylabel():
                continue
            assert ax.get_title(), name
            assert "[" in ax.get_ylabel(), name
        # same inputs, same bytes: PNG then SVG, as `brakelab design --out` writes them
        png, svg = render(fig, "png"), render(fig, "svg")
        assert png == render(second[name], "png") and svg == render(second[name], "svg"), name
        assert png.startswith(b"\x89PNG") and b"<svg" in svg[:600]


# --- effective limits against the simulator --------------------------------------------------


def _simulated_front_lock(vehicle) -> float:
    """Deceleration at which a front tyre first uses its peak friction on a slowly ramped demand."""
    from brakelab.simulation.engine import simulate
    from brakelab.simulation.scenario import Scenario

    scen = Scenario(manoeuvre="demand", initial_speed_kmh=110, trigger_time_s=0.2, tractive_system_on=False,
                    demand_profile=[{"t_s": 0, "value": 0}, {"t_s": 4.0, "value": 22.0}])
    r = simulate(vehicle, scen)
    at_limit = r["fx_n"] / np.maximum(r["fz_n"], 1.0) >= 0.995 * r["mu_peak"]
    k = int(np.argmax(at_limit[:, :2].any(axis=1)))
    assert at_limit[:, :2].any() and not at_limit[:k, 2:].any()  # the fronts first
    return float(-r["a_mps2"][k])


@pytest.mark.parametrize("over", [{}, {"brakes.balance_front": 0.66}, {"tyre.load_sensitivity": 0.0}])
def test_effective_lockup_agrees_with_the_simulator(over):
    # drag off: the design figures are for the tyres' forces, without the speed-dependent drag
    vehicle = load_vehicle("fenice", over | {"aero.drag_coefficient": 0.0})
    e = diagrams.effective_lockup(vehicle, 1.8)
    quasi = diagrams.axle_force_limits(vehicle, 1.8)
    assert e.axle == "front"
    simulated = _simulated_front_lock(vehicle)
    assert e.decel_mps2 == pytest.approx(simulated, rel=0.02)
    # the quasi-static figure misses it by 6-13 %: rotors, load sensitivity
    assert abs(quasi.lockup_decel_mps2 / simulated - 1.0) > 0.05
    assert e.efficiency == pytest.approx(e.decel_mps2 / (1.8 * G_MPS2))
    assert 0.0 < e.efficiency_attainable < 1.0


def test_rotor_inertia_moves_the_ground_balance_forward(fenice):
    e = diagrams.effective_lockup(fenice, 1.8)
    assert e.ground_balance == pytest.approx(0.78, abs=0.01)  # issue 11: about 0.78 with 0.74 installed
    light = load_vehicle("fenice", {"motor.rotor_inertia_kgm2": 0.0})
    assert diagrams.effective_lockup(light, 1.8).ground_balance < e.ground_balance


# --- CLI -----------------------------------------------------------------------------------


def test_cli_forces_prints_numbers_and_writes_figures(tmp_path):
    runner = CliRunner()
    res = runner.invoke(
        app, ["design", "forces", "--mu", "1.8", "--out", str(tmp_path / "fig")], env={"COLUMNS": "160"}
    )
    assert res.exit_code == 0, res.output
    assert "quasi-static (eq. 2.13-2.17" in res.output
    assert "front axle locks first at 16.18 m/s^2" in res.output
    assert "braking efficiency 0.916" in res.output
    assert "effective (load sensitivity, wheel and rotor spin inertia" in res.output
    assert "front axle locks first at 14.31 m/s^2" in res.output
    assert "limited by charge" in res.output
    names = sorted(p.name for p in (tmp_path / "fig").iterdir())
    assert names == ["axle_forces_mu1.8.png", "axle_forces_mu1.8.svg", "force_diagram.png", "force_diagram.svg"]
    again = runner.invoke(app, ["design", "forces", "--mu", "1.8", "--out", str(tmp_path / "fig")])
    assert again.exit_code == 2
    assert "exists already" in again.output and "--force" in again.output
    forced = runner.invoke(app, ["design", "forces", "--mu", "1.8", "--out", str(tmp_path / "fig"), "--force"])
    assert forced.exit_code == 0


def test_cli_balance_and_slip_curves(tmp_path):
    runner = CliRunner()
    res = runner.invoke(app, ["design", "balance", "--mu-range", "0.6", "1.8"], env={"COLUMNS": "160"})
    assert res.exit_code == 0, res.output
    assert "best balance 0.603" in res.output
    assert "eff. effective" in res.output
    bad = runner.invoke(app, ["design", "slip-curves", "--surface", "dyr"])
    assert bad.exit_code == 2
    assert "did you mean 'dry'?" in bad.output
    ok = runner.invoke(app, ["design", "slip-curves", "--out", str(tmp_path)])
    assert ok.exit_code == 0 and (tmp_path / "slip_curves.svg").is_file()
    veh = runner.invoke(app, ["design", "forces", "--set", "brakes.balance_frnt=0.7"])
    assert veh.exit_code == 2 and "balance_front" in veh.output
