"""Judge brakelab on a bench case: run its analysis (public functions: ``read_log``,
``load_mapping``, ``load_vehicle``, ``analyse_log``, ``evaluate_criteria``) on one of the case's
logs and compare with the model's truth.

    from independent import make_case, CASES, FAULTS
    from independent.score import score_case
    case = make_case(CASES["ebs80_mu12_axle"], FAULTS["imu_scale+1.5%"], 1, tmp)
    s = score_case(case, "ros2")          # or "brakelab"
    s["errors"]["time_to_stop_s"]         # relative error, estimate / truth - 1
    s["misses"]                           # the targets this case misses

The targets (issue 9) are in ``TARGETS``; ``score_case`` says which ones the case misses.
This module is the only one of the bench that imports brakelab.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .bench import Case

FORMATS = ("brakelab", "ros2")

# relative targets, |estimate/truth - 1|
REL_TARGETS = {"stopping_distance_m": 0.015, "mfdd_mps2": 0.02, "time_to_stop_s": 0.02, "mean_decel_mps2": 0.02}
REACTION_TARGET_S = 0.010  # plus half the EBS sample period
MU_REL_TARGET = 0.05       # observable peak within 5 %
MU_Z_P99 = 3.0             # |err|/std <= 3 for 99 % of observable cases ...
MU_Z_MAX = 5.0             # ... never above 5
MU_BOUND_OVER = 0.02       # a not-observable lower bound never above the truth by more than 2 %
TARGETS = {**REL_TARGETS, "reaction_time_s": REACTION_TARGET_S, "mu_peak_rel": MU_REL_TARGET, "mu_z_p99": MU_Z_P99,
           "mu_z_max": MU_Z_MAX, "mu_bound_over": MU_BOUND_OVER}


@dataclass(frozen=True)
class Limit:
    metric: str
    kind: str  # "min" | "max"
    value: float
    source: str
    applies_kmh: tuple[float, float] = (0.0, 1e9)  # cases whose speed at the trigger is in this band


CRITERIA = (
    Limit("mean_decel_mps2", "min", 10.0, "FSAE DT.3.2.5 (as issue 9: mean deceleration > 10 m/s^2)"),
    Limit("reaction_time_s", "max", 0.2, "FSAE DT.3.2.5 (EBS reaction <= 200 ms)"),
    Limit("stopping_distance_m", "max", 10.0, "stopping distance <= 10 m at 40 km/h", (35.0, 45.0)),
)


def analyse(case: Case, fmt: str = "brakelab"):
    """brakelab's analysis of one of the case's logs: (AnalysisResult, LogData)."""
    from brakelab.analysis.pipeline import analyse_log
    from brakelab.io.log_reader import read_log
    from brakelab.io.mapping import load_mapping
    from brakelab.io.vehicle_file import load_vehicle

    if fmt == "brakelab":
        log = read_log(case.brakelab_log)
        return analyse_log(log), log
    if fmt == "ros2":
        log = read_log(case.ros_bag, load_mapping(case.mapping))
        return analyse_log(log, load_vehicle(case.vehicle_file)), log
    raise ValueError(f"format: expected one of {FORMATS}, found {fmt!r}")


def _num(x) -> float | None:
    if x is None or isinstance(x, bool):
        return None
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def truth_status(limit: Limit, truth: float) -> str:
    return "pass" if (truth >= limit.value if limit.kind == "min" else truth <= limit.value) else "fail"


def judge_verdicts(metrics: dict, unavailable: dict, truth: dict) -> list[dict]:
    """brakelab's verdicts (its own ``evaluate_criteria``) next to the truth's. A verdict is
    ``ok`` when it equals the truth's, or when the truth lies within the reported uncertainty of
    the limit (|truth - limit| <= 2 std; a marginal verdict then is honest)."""
    from brakelab.criteria import Criterion, evaluate_criteria

    out = []
    v0 = _num(truth.get("initial_speed_kmh")) or 0.0
    for lim in CRITERIA:
        t = _num(truth.get(lim.metric))
        if t is None or not (lim.applies_kmh[0] <= v0 <= lim.applies_kmh[1]):
            continue
        crit = Criterion(**{lim.kind: float(lim.value), "source": lim.source})
        verdict = evaluate_criteria({lim.metric: crit}, metrics, unavailable)[0]
        std = _num(metrics.get(f"{lim.metric}_std"))
        t_status = truth_status(lim, t)
        near = std is not None and abs(t - lim.value) <= 2.0 * std
        out.append({"metric": lim.metric, "limit": f"{lim.kind} {lim.value:g}", "source": lim.source, "truth": t,
                    "value": _num(metrics.get(lim.metric)), "std": std, "status": verdict.status, "truth_status": t_status,
                    "ok": verdict.status == t_status or near})
    return out


def score_case(case: Case, fmt: str = "brakelab", result=None) -> dict[str, Any]:
    """Errors of brakelab's analysis of ``case`` (format ``fmt``) against the truth, and the
    targets missed. Keys: ``errors`` (relative errors; ``reaction_time_s`` in seconds;
    ``mu_peak`` relative), ``reaction_allowance_s``, ``mu`` (est, std, observable, truth, z),
    ``verdicts``, ``misses`` (list of quantity names), ``event`` (metrics of the first event or
    None), ``warnings``."""
    if result is None:
        result, _log = analyse(case, fmt)
    truth = case.truth
    out: dict[str, Any] = {"case": case.name, "format": fmt, "errors": {}, "misses": [], "verdicts": [], "mu": {},
                           "warnings": list(result.warnings), "event": None,
                           "reaction_allowance_s": REACTION_TARGET_S + 0.5 / case.faults.ebs.rate_hz}
    if not result.events:
        out["misses"].append("no event")
        return out
    ev = result.events[0]
    m = ev.metrics
    out["event"] = m
    out["unavailable"] = dict(ev.unavailable)
    for name, target in REL_TARGETS.items():
        est, tr = _num(m.get(name)), _num(truth.get(name))
        err = None if est is None or not tr else est / tr - 1.0
        out["errors"][name] = err
        if err is None or abs(err) > target:
            out["misses"].append(name)
    est, tr = _num(m.get("reaction_time_s")), _num(truth.get("reaction_time_s"))
    err = None if est is None or tr is None else est - tr
    out["errors"]["reaction_time_s"] = err
    if err is None or abs(err) > out["reaction_allowance_s"]:
        out["misses"].append("reaction_time_s")
    # peak friction
    mu_t = float(truth["mu_peak"])
    mu_e, mu_s = _num(m.get("mu_peak_est")), _num(m.get("mu_peak_std"))
    obs = bool(m.get("mu_observable"))
    rel = None if mu_e is None else mu_e / mu_t - 1.0
    z = None if rel is None or not obs else (abs(mu_e - mu_t) / mu_s if mu_s else math.inf)
    out["mu"] = {"est": mu_e, "std": mu_s, "observable": obs, "truth": mu_t, "rel_err": rel, "z": z}
    out["errors"]["mu_peak"] = rel
    if obs:
        if rel is None or abs(rel) > MU_REL_TARGET:
            out["misses"].append("mu_peak observable (5 %)")
        if z is None or z > MU_Z_MAX:
            out["misses"].append("mu_peak observable (|err|/std <= 5)")
    elif rel is not None and rel > MU_BOUND_OVER:
        out["misses"].append("mu_peak lower bound")
    out["verdicts"] = judge_verdicts(m, ev.unavailable, truth)
    out["misses"] += [f"verdict {v['metric']}" for v in out["verdicts"] if not v["ok"]]
    return out
