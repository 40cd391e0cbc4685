"""The run view's brake torque "from the line pressure" is drawn only while the wheel turns.

A wheel that does not turn (locked, or the car stopped) holds whatever the tyre's force needs,
up to what the pressure could hold, so the pressure does not give its torque; drawn there, the
estimate fell to about zero on a locked wheel (the sign of a wheel speed of zero) while the
truth held some 270 N m, and swung by +-100 N m of noise at standstill.
"""

from __future__ import annotations

import numpy as np

from brakelab.analysis.pipeline import analyse_log
from brakelab.api import simulate_run, write_run_log
from brakelab.io.log_reader import read_log
from brakelab.report.results import RunResult
from brakelab.report.runs import RunData
from brakelab.report.views import SLIP_LINE_MIN_SPEED_MPS, estimate_series


def test_the_torque_from_pressure_is_left_out_where_the_wheel_is_locked_or_the_car_stopped(tmp_path):
    result = simulate_run("fenice", {"manoeuvre": "ebs", "initial_speed_kmh": 40, "surface": "wet"}, seed=3)
    log = read_log(write_run_log(result, tmp_path / "run.mcap", seed=3))
    analysis = analyse_log(log)
    d = RunData(RunResult("r", "c", {}, 3, "done", None, "run.mcap", None), loaded_log=log,
                loaded_vehicle=result.vehicle, loaded_analysis=analysis)
    torques = {label: y for panel, label, _t, y, _kind in estimate_series(d) if panel == "torque"}
    columns = analysis.events[0].series_columns
    locked_somewhere = False
    for w in ("fl", "fr", "rl", "rr"):
        y = torques[f"from pressure {w}"]
        locked = np.asarray(columns[f"locked_{w}"], dtype=bool)
        still = locked | (np.asarray(columns["v_est_mps"]) <= SLIP_LINE_MIN_SPEED_MPS)
        raw = np.asarray(columns[f"brake_torque_{w}_nm"], dtype=float)
        locked_somewhere |= bool(locked.any())
        assert np.isnan(y[still]).all()
        np.testing.assert_array_equal(y[~still], raw[~still])
    assert locked_somewhere  # the wet EBS stop without ABS locks its wheels
    # and while the wheels turn under pressure the torque is drawn
    assert np.isfinite(torques["from pressure fl"]).sum() > 10
