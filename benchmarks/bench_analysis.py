"""Time ``brakelab analyse`` against a bare iteration over the same log with the mcap library,
and print the analysis' accuracy against truth on simulated logs.

Speed (default): a log of about ``--minutes`` of repeated stops (and a single EBS stop) is
simulated and written; then, side by side on the same file, the best of ``--repeat`` runs of

* a bare ``mcap.reader.make_reader(f).iter_messages()`` loop (messages counted, nothing decoded),
* ``read_log`` (decode the mapped fields) and ``analyse_log`` (events, filters, metrics).

Target (issue 4): read + analyse <= 1.5 x the bare iteration.

Accuracy (``--accuracy``): the analysis of simulated logs against their truth topics and the
simulator's truth metrics, one row per run, for the built-in set of manoeuvres or for the runs
of campaign files (``--campaign campaigns/quick.yaml ...``). Columns: speed and deceleration
RMSE over the event (the deceleration also while moving, "a moving"); above 3 m/s, the
largest error of the slip of eq. 2.12 and the 99th percentile and largest error of the tyre's
transient slip state; relative errors of stopping distance and MFDD, estimated peak mu against
the surface's and whether it was observable. The runs log their truth at 1 kHz for this.

Foreign logs (``--foreign [--level ci|full]``, issue 9): logs brakelab did not write. The
independent bench (``tests/independent``: a second model of the car, sharing no code with
brakelab's simulator or estimator) makes each case of its matrix (cases x sensor faults), records
it as a ROS 2 bag with a mapping and in brakelab's format, and brakelab's analysis is run on both.
One row per analysed log, then the WORST CASE per quantity against the issue's targets with a
PASS/MISS column and the case that is worst.

    python benchmarks/bench_analysis.py [--minutes 10] [--repeat 3]
    python benchmarks/bench_analysis.py --accuracy [--campaign FILE ...]
    python benchmarks/bench_analysis.py --foreign [--level ci|full] [--format brakelab|ros2|both] [--keep DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from brakelab.analysis.pipeline import analyse_log, truth_comparison, validation_vehicle
from brakelab.io.log_reader import read_log
from brakelab.io.mcap_log import write_log
from brakelab.io.vehicle_file import load_vehicle
from brakelab.simulation.engine import simulate
from brakelab.simulation.scenario import Scenario

GENTLE = ({"t_s": 0.0, "value": 0.0}, {"t_s": 0.5, "value": 3.0})
BUILT_IN = {
    "EBS 80 km/h dry": {},
    "EBS 80 km/h wet": {"surface": "wet"},
    "EBS 80 km/h dry, ABS": {"abs": True},
    "EBS 80 km/h wet, ABS": {"surface": "wet", "abs": True},
    "EBS 40 km/h dry": {"initial_speed_kmh": 40.0},
    "EBS 40 km/h wet": {"initial_speed_kmh": 40.0, "surface": "wet"},
    "EBS 80 km/h asphalt wet, ABS": {"surface": "asphalt_wet", "abs": True},
    "EBS 80 km/h dry, 5 % uphill": {"grade_pct": 5.0},
    "demand 8 m/s^2 dry": {"manoeuvre": "demand"},
    "demand 3 m/s^2 wet": {"manoeuvre": "demand", "surface": "wet", "demand_profile": GENTLE},
    "pedal dry, parallel regen": {"manoeuvre": "pedal", "strategy": "parallel"},
    "demand 60 km/h, series regen": {"manoeuvre": "demand", "strategy": "series", "initial_speed_kmh": 60.0},
}


def best_of(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def bare_iteration(path: Path) -> int:
    with open(path, "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


def speed(minutes: float, repeat: int, folder: Path) -> None:
    veh = load_vehicle("fenice")
    cycle_s = 16.0  # brake 80 -> 30 km/h (about 1 s), drive back at 3 m/s^2 (4.6 s), 10 s cruise
    long_run = Scenario(manoeuvre="demand", initial_speed_kmh=80.0, release_speed_kmh=30.0, cool_down_s=10.0,
                        stops=max(1, int(minutes * 60 / cycle_s)), max_duration_s=min(3600.0, minutes * 60 + 60))
    for label, scenario in (("one EBS stop", Scenario()), (f"{minutes:g}-minute log of repeated stops", long_run)):
        t0 = time.perf_counter()
        path = write_log(simulate(veh, scenario, seed=1), folder / "bench.mcap")
        made = time.perf_counter() - t0
        t_bare, n = best_of(lambda: bare_iteration(path), repeat)
        t_read, log = best_of(lambda: read_log(path), repeat)
        t_analyse, result = best_of(lambda: analyse_log(log), repeat)
        duration = max(float(s.t_s[-1]) for s in log.signals.values())
        print(f"{label}: {duration:.0f} s of log, {n} messages, {path.stat().st_size / 2**20:.1f} MiB, "
              f"{len(result.events)} events (made in {made:.1f} s)")
        print(f"  bare mcap iteration   {t_bare * 1e3:9.1f} ms")
        print(f"  read_log              {t_read * 1e3:9.1f} ms")
        per_event = t_analyse / max(len(result.events), 1)
        total = t_read + t_analyse
        print(f"  analyse_log           {t_analyse * 1e3:9.1f} ms  ({per_event * 1e3:.0f} ms per event)")
        print(f"  read + analyse        {total * 1e3:9.1f} ms  = {total / t_bare:.2f} x the bare iteration (target <= 1.5)")


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:+.2f}"


def accuracy(campaigns: list[str], folder: Path) -> None:
    runs = []
    if campaigns:
        from brakelab.campaign.expand import plan_campaign

        for path in campaigns:
            plan = plan_campaign(path)
            runs += [(f"{plan.campaign.name}/{r.id}", r.vehicle, r.scenario, r.seed) for r in plan.runs]
    else:
        veh = load_vehicle("fenice")
        runs = [(name, veh, Scenario(**values), 100 + k) for k, (name, values) in enumerate(BUILT_IN.items())]
    head = (f"{'run':34s} {'v RMSE':>7s} {'a RMSE':>7s} {'a moving':>8s} {'slip max':>8s} {'state p99':>9s} {'state max':>9s} {'SD err %':>8s} "
            f"{'MFDD err %':>10s} {'mu est':>7s} {'mu true':>7s} {'mu err %':>8s} observable")
    print(head)
    print("-" * len(head))
    for name, veh, scenario, seed in runs:
        veh = validation_vehicle(veh)
        log = read_log(write_log(simulate(veh, scenario, seed=seed), folder / "acc.mcap"))
        result = analyse_log(log)
        if not result.events:
            print(f"{name:34s} no event: {[e.reason for e in result.rejected] or result.warnings}")
            continue
        m, c = result.events[0].metrics, truth_comparison(result, log)[0]
        mu = m.get("mu_peak_est")
        mu_err = _pct(c.get("mu_peak_rel_err")) if m.get("mu_observable") else "(bound)"
        print(f"{name:34s} {c['v_rmse_mps']:7.3f} {c['a_rmse_mps2']:7.3f} {c['a_rmse_moving_mps2']:8.3f} "
              f"{c['slip_max']:8.4f} {c['slip_state_p99']:9.4f} {c['slip_state_max']:9.3f} {_pct(c.get('stopping_distance_m_rel_err')):>8s} "
              f"{_pct(c.get('mfdd_mps2_rel_err')):>10s} {'-' if mu is None else f'{mu:.3f}':>7s} "
              f"{c.get('mu_truth', float('nan')):7.3f} {mu_err:>8s} {m.get('mu_observable')}")


def _fmt_pct(x) -> str:
    return "n/a" if x is None else f"{100 * x:+.2f} %"


def _worst(rows, key):
    """(worst |value| row, count of rows without a value) of ``key(row)``."""
    vals = [(abs(key(r)), r) for r in rows if key(r) is not None]
    missing = sum(1 for r in rows if key(r) is None)
    return (max(vals, key=lambda p: p[0]) if vals else None), missing


def foreign(level: str, formats: tuple[str, ...], folder: Path) -> list[dict]:
    """Run brakelab on the independent bench's matrix; print per-log rows and the worst-case table."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from independent import make_case, matrix
    from independent.score import (MU_BOUND_OVER, MU_REL_TARGET, MU_Z_MAX, MU_Z_P99, REACTION_TARGET_S, REL_TARGETS,
                                   score_case)

    runs = matrix(level)
    print(f"independent bench, level {level}: {len(runs)} cases x {len(formats)} formats")
    head = (f"{'case':62s} {'fmt':8s} {'SD %':>7s} {'MFDD %':>7s} {'tstop %':>7s} {'mdec %':>7s} {'react ms':>8s} "
            f"{'mu est':>6s} {'std':>6s} {'mu true':>7s} {'obs':>3s} {'z':>5s}  misses")
    print(head)
    print("-" * len(head))
    rows = []
    t0 = time.perf_counter()
    for spec, faults, seed in runs:
        case = make_case(spec, faults, seed, folder)
        for fmt in formats:
            try:
                r = score_case(case, fmt)
            except Exception as exc:  # noqa: BLE001 - a crash is a result of the bench, reported per case
                r = {"case": case.name, "format": fmt, "errors": {}, "mu": {}, "verdicts": [], "event": None,
                     "misses": [f"error: {type(exc).__name__}: {exc}"[:120]], "reaction_allowance_s": 0.0}
            r["truth"] = case.truth
            rows.append(r)
            e, mu = r["errors"], r["mu"]

            def p(k):
                return "-" if e.get(k) is None else f"{100 * e[k]:+.2f}"

            rt = "-" if e.get("reaction_time_s") is None else f"{1e3 * e['reaction_time_s']:+.1f}"
            z = mu.get("z")
            print(f"{case.name[:62]:62s} {fmt:8s} {p('stopping_distance_m'):>7s} {p('mfdd_mps2'):>7s} "
                  f"{p('time_to_stop_s'):>7s} {p('mean_decel_mps2'):>7s} {rt:>8s} "
                  f"{'-' if mu.get('est') is None else format(mu['est'], '.3f'):>6s} "
                  f"{'-' if mu.get('std') is None else format(mu['std'], '.3f'):>6s} {mu.get('truth', float('nan')):7.3f} "
                  f"{'yes' if mu.get('observable') else 'no':>3s} {'-' if z is None else format(z, '.1f'):>5s}  "
                  f"{', '.join(r['misses']) or '-'}", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s)")
    # worst case per quantity
    print()
    print(f"WORST CASE over {len(rows)} analysed logs ({len(runs)} cases x {', '.join(formats)})")
    head = f"{'quantity':34s} {'target':34s} {'worst':>22s} {'result':6s} worst case"
    print(head)
    print("-" * len(head))

    def line(quantity, target, worst_text, ok, where):
        print(f"{quantity:34s} {target:34s} {worst_text:>22s} {'PASS' if ok else 'MISS':6s} {where}")

    def where(r):
        return f"{r['case']} [{r['format']}]"

    labels = {"stopping_distance_m": "stopping distance", "mfdd_mps2": "MFDD", "time_to_stop_s": "time to stop",
              "mean_decel_mps2": "mean deceleration"}
    for name, target in REL_TARGETS.items():
        w, missing = _worst(rows, lambda r, n=name: r["errors"].get(n))
        text = "n/a" if w is None else f"{100 * w[0]:.2f} %" + (f" ({missing} n/a)" if missing else "")
        line(labels[name], f"|err| <= {100 * target:.1f} %", text, w is not None and w[0] <= target and not missing,
             "-" if w is None else where(w[1]))
    # reaction time: against each log's own allowance
    rt = [(abs(r["errors"]["reaction_time_s"]) - r["reaction_allowance_s"], r) for r in rows
          if r["errors"].get("reaction_time_s") is not None]
    missing = sum(1 for r in rows if r["errors"].get("reaction_time_s") is None)
    if rt:
        m, r = max(rt, key=lambda p: p[0])
        text = f"{1e3 * abs(r['errors']['reaction_time_s']):.1f} ms (allow {1e3 * r['reaction_allowance_s']:.0f})"
        line("reaction time", f"|err| <= {1e3 * REACTION_TARGET_S:.0f} ms + half EBS period", text + (f" ({missing} n/a)" if missing else ""),
             m <= 0 and not missing, where(r))
    else:
        line("reaction time", f"|err| <= {1e3 * REACTION_TARGET_S:.0f} ms + half EBS period", "n/a", False, "-")
    obs = [r for r in rows if r["mu"].get("observable")]
    w, _ = _worst(obs, lambda r: r["mu"].get("rel_err"))
    line(f"peak mu, observable ({len(obs)} logs)", f"|err| <= {100 * MU_REL_TARGET:.0f} %",
         "none observable" if w is None else f"{100 * w[0]:.2f} %", w is None or w[0] <= MU_REL_TARGET,
         "-" if w is None else where(w[1]))
    zs = sorted((r["mu"]["z"], where(r)) for r in obs if r["mu"].get("z") is not None)
    if zs:
        k99 = min(len(zs) - 1, math.ceil(0.99 * len(zs)) - 1)
        line("peak mu, observable: |err|/std", f"p99 <= {MU_Z_P99:g}", f"p99 {zs[k99][0]:.1f}", zs[k99][0] <= MU_Z_P99, zs[k99][1])
        line("peak mu, observable: |err|/std", f"max <= {MU_Z_MAX:g}", f"max {zs[-1][0]:.1f}", zs[-1][0] <= MU_Z_MAX, zs[-1][1])
    not_obs = [r for r in rows if r["event"] is not None and not r["mu"].get("observable") and r["mu"].get("rel_err") is not None]
    if not_obs:
        r = max(not_obs, key=lambda r: r["mu"]["rel_err"])
        line(f"peak mu, not observable ({len(not_obs)} logs)", f"bound <= truth + {100 * MU_BOUND_OVER:.0f} %",
             f"{100 * r['mu']['rel_err']:+.2f} %", r["mu"]["rel_err"] <= MU_BOUND_OVER, where(r))
    else:
        line("peak mu, not observable (0 logs)", f"bound <= truth + {100 * MU_BOUND_OVER:.0f} %", "-", True, "-")
    verdicts = [(v, r) for r in rows for v in r["verdicts"]]
    bad = [(v, r) for v, r in verdicts if not v["ok"]]
    no_event = [r for r in rows if r["event"] is None]
    text = f"{len(bad)} of {len(verdicts)} wrong"
    detail = "-" if not bad else (f"{bad[0][0]['metric']} {bad[0][0]['status']} (truth {bad[0][0]['truth']:.3g}: "
                                  f"{bad[0][0]['truth_status']}) {where(bad[0][1])}")
    line("criterion verdicts vs truth", "differ only if marginal (2 std)", text, not bad, detail)
    line("logs analysed (an event found)", "all", f"{len(rows) - len(no_event)} of {len(rows)}", not no_event,
         "-" if not no_event else where(no_event[0]))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--accuracy", action="store_true", help="print the accuracy table instead of timing")
    ap.add_argument("--campaign", action="append", default=[], help="campaign file whose runs to judge (repeatable)")
    ap.add_argument("--foreign", action="store_true", help="judge brakelab on the independent bench's logs (issue 9)")
    ap.add_argument("--level", choices=("ci", "full"), default="ci", help="matrix of --foreign")
    ap.add_argument("--format", choices=("brakelab", "ros2", "both"), default="both", help="log format(s) of --foreign")
    ap.add_argument("--keep", help="with --foreign: write the cases' logs into this folder (kept)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if args.foreign:
            formats = ("brakelab", "ros2") if args.format == "both" else (args.format,)
            foreign(args.level, formats, Path(args.keep) if args.keep else Path(tmp))
        elif args.accuracy:
            accuracy(args.campaign, Path(tmp))
        else:
            speed(args.minutes, args.repeat, Path(tmp))


if __name__ == "__main__":
    main()
