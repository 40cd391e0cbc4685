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


# faults whose timing the log does not say (the mapping and the vehicle file declare no latency,
# as a team that does not know it would): an undeclared delay looks exactly like a later brake
UNDECLARED_TIMING = ("latency20ms", "latency_mixed", "clock_offset")
SLOW_TRIGGER_HZ = 20.0  # an EBS state sampled slower than this: the trigger is known to +-1/(2 rate) only


def timing_known(faults) -> bool:
    """Whether the log says its timing: every latency declared, no clock offset between topics,
    and the EBS state sampled at ``SLOW_TRIGGER_HZ`` or faster. The others are limited by
    information the log does not hold (a 10 Hz state puts the trigger anywhere in 100 ms:
    +-1.1 m at 80 km/h); their errors are judged against their reported uncertainty."""
    return faults.name not in UNDECLARED_TIMING and faults.ebs.rate_hz >= SLOW_TRIGGER_HZ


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
                           "warnings": list(result.warnings), "event": None, "timing_known": timing_known(case.faults),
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


def _where(r: dict) -> str:
    return f"{r['case']} [{r['format']}]"


def worst_case(rows: list[dict]) -> list[dict]:
    """The worst case per quantity of ``score_case`` rows, against the targets: a list of
    ``{quantity, target, worst (text), value (number or None), ok, where}``. A quantity that a
    log does not produce counts against its target (``n/a``)."""
    out = []

    def put(quantity, target, text, value, ok, where):
        out.append({"quantity": quantity, "target": target, "worst": text, "value": value, "ok": bool(ok), "where": where})

    labels = {"stopping_distance_m": "stopping distance", "mfdd_mps2": "MFDD", "time_to_stop_s": "time to stop",
              "mean_decel_mps2": "mean deceleration"}
    for name, target in REL_TARGETS.items():
        vals = [(abs(r["errors"][name]), r) for r in rows if r["errors"].get(name) is not None]
        missing = len(rows) - len(vals)
        w = max(vals, key=lambda p: p[0]) if vals else None
        text = "n/a" if w is None else f"{100 * w[0]:.2f} %" + (f" ({missing} n/a)" if missing else "")
        put(labels[name], f"|err| <= {100 * target:.1f} %", text, None if w is None else w[0],
            w is not None and w[0] <= target and not missing, "-" if w is None else _where(w[1]))
    rt = [(abs(r["errors"]["reaction_time_s"]) - r["reaction_allowance_s"], r) for r in rows
          if r["errors"].get("reaction_time_s") is not None]
    missing = len(rows) - len(rt)
    target = f"|err| <= {1e3 * REACTION_TARGET_S:.0f} ms + half EBS period"
    if rt:
        m, r = max(rt, key=lambda p: p[0])
        text = f"{1e3 * abs(r['errors']['reaction_time_s']):.1f} ms (allow {1e3 * r['reaction_allowance_s']:.0f})"
        put("reaction time", target, text + (f" ({missing} n/a)" if missing else ""), abs(r["errors"]["reaction_time_s"]),
            m <= 0 and not missing, _where(r))
    else:
        put("reaction time", target, "n/a", None, False, "-")
    obs = [r for r in rows if r["mu"].get("observable")]
    vals = [(abs(r["mu"]["rel_err"]), r) for r in obs if r["mu"].get("rel_err") is not None]
    w = max(vals, key=lambda p: p[0]) if vals else None
    put(f"peak mu, observable ({len(obs)} logs)", f"|err| <= {100 * MU_REL_TARGET:.0f} %",
        "none observable" if w is None else f"{100 * w[0]:.2f} %", None if w is None else w[0],
        w is None or w[0] <= MU_REL_TARGET, "-" if w is None else _where(w[1]))
    zs = sorted((r["mu"]["z"], _where(r)) for r in obs if r["mu"].get("z") is not None)
    if zs:
        k99 = min(len(zs) - 1, math.ceil(0.99 * len(zs)) - 1)
        put("peak mu, observable: |err|/std", f"p99 <= {MU_Z_P99:g}", f"p99 {zs[k99][0]:.1f}", zs[k99][0],
            zs[k99][0] <= MU_Z_P99, zs[k99][1])
        put("peak mu, observable: |err|/std", f"max <= {MU_Z_MAX:g}", f"max {zs[-1][0]:.1f}", zs[-1][0],
            zs[-1][0] <= MU_Z_MAX, zs[-1][1])
    bounds = [r for r in rows if r["event"] is not None and not r["mu"].get("observable") and r["mu"].get("rel_err") is not None]
    target = f"bound <= truth + {100 * MU_BOUND_OVER:.0f} %"
    if bounds:
        r = max(bounds, key=lambda r: r["mu"]["rel_err"])
        put(f"peak mu, not observable ({len(bounds)} logs)", target, f"{100 * r['mu']['rel_err']:+.2f} %", r["mu"]["rel_err"],
            r["mu"]["rel_err"] <= MU_BOUND_OVER, _where(r))
    else:
        put("peak mu, not observable (0 logs)", target, "-", None, True, "-")
    verdicts = [(v, r) for r in rows for v in r["verdicts"]]
    bad = [(v, r) for v, r in verdicts if not v["ok"]]
    detail = "-" if not bad else (f"{bad[0][0]['metric']} {bad[0][0]['status']} (truth {bad[0][0]['truth']:.3g}: "
                                  f"{bad[0][0]['truth_status']}) {_where(bad[0][1])}")
    put("criterion verdicts vs truth", "differ only if marginal (2 std)", f"{len(bad)} of {len(verdicts)} wrong", len(bad),
        not bad, detail)
    # the same verdicts split: a pass or fail against the truth's (confidently wrong), and the
    # marginal or unavailable ones among them with how far the truth lies from the value
    opposite = [(v, r) for v, r in bad if v["status"] in ("pass", "fail")]
    put("  of which pass/fail against truth", "none", f"{len(opposite)} of {len(verdicts)}", len(opposite), not opposite,
        "-" if not opposite else f"{opposite[0][0]['metric']} {_where(opposite[0][1])}")
    cautious = [(v, r) for v, r in bad if v["status"] not in ("pass", "fail")]
    far = [(abs(v["value"] - v["truth"]) / v["std"], v, r) for v, r in cautious
           if v["status"] == "marginal" and v["std"]]
    worst = max(far, key=lambda p: p[0]) if far else None
    put("  of which marginal / unavailable", "marginal: truth within 3 std",
        f"{len(cautious) - len(far)} n/a, {len(far)} max {worst[0]:.1f} std" if worst else f"{len(cautious)} n/a",
        None if worst is None else worst[0], worst is None or worst[0] <= 3.0,
        "-" if worst is None else f"{worst[1]['metric']} {_where(worst[2])}")
    no_event = [r for r in rows if r["event"] is None]
    put("logs analysed (an event found)", "all", f"{len(rows) - len(no_event)} of {len(rows)}", len(no_event), not no_event,
        "-" if not no_event else _where(no_event[0]))
    return out


def score_named(case: str, fault: str = "nominal", seed: int = 1, fmt: str = "ros2", folder=None) -> dict[str, Any]:
    """One named case of ``CASES`` with one fault of ``FAULTS`` through brakelab: ``score_case``
    (made in ``folder``, or a temporary folder removed afterwards)."""
    import tempfile
    from pathlib import Path

    from .bench import CASES, FAULTS, make_case

    if folder is None:
        with tempfile.TemporaryDirectory() as tmp:
            return score_case(make_case(CASES[case], FAULTS[fault], seed, Path(tmp)), fmt)
    return score_case(make_case(CASES[case], FAULTS[fault], seed, Path(folder), reuse=True), fmt)


def score_matrix(level: str = "ci", folder=None, formats: tuple[str, ...] = FORMATS, *, reuse: bool = True,
                 on_row=None) -> list[dict]:
    """``score_case`` of every case of ``matrix(level)`` in every format: the rows for
    :func:`worst_case`. Cases are made in ``folder`` (reused when already made by the same bench
    sources); ``on_row(row)`` is called as each row is ready. A crash of the analysis is a
    row with the error in ``misses``. Each row also holds the case's ``truth``."""
    from pathlib import Path

    from .bench import make_case, matrix

    rows = []
    for spec, faults, seed in matrix(level):
        case = make_case(spec, faults, seed, Path(folder), reuse=reuse)
        for fmt in formats:
            try:
                r = score_case(case, fmt)
            except Exception as exc:  # noqa: BLE001 - a crash is a result of the bench, reported per case
                r = {"case": case.name, "format": fmt, "errors": {}, "mu": {}, "verdicts": [], "event": None,
                     "misses": [f"error: {type(exc).__name__}: {exc}"[:160]], "reaction_allowance_s": 0.0, "warnings": []}
            r["truth"] = case.truth
            rows.append(r)
            if on_row is not None:
                on_row(r)
    return rows
