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
PASS/MISS column and the case that is worst: over the whole matrix, then over the logs whose
timing the log says (``independent.score.timing_known``: the others hold an undeclared latency or
clock offset, or an EBS state below 20 Hz, and are judged against their uncertainty). The
verdict row is split into verdicts pass/fail against the truth's and cautious ones (marginal
with the truth within 3 std of the value, or unavailable).

    python benchmarks/bench_analysis.py [--minutes 10] [--repeat 3]
    python benchmarks/bench_analysis.py --accuracy [--campaign FILE ...]
    python benchmarks/bench_analysis.py --foreign [--level ci|full] [--format brakelab|ros2|both] [--keep DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from brakelab.analysis.pipeline import analyse_log, truth_comparison, validation_vehicle
from brakelab.api import write_run_log
from brakelab.io.log_reader import read_log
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
        path = write_run_log(simulate(veh, scenario, seed=1), folder / "bench.mcap")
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


def _ms(x) -> str:
    return "-" if x is None else f"{1000.0 * x:+.1f}"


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
            f"{'MFDD err %':>10s} {'mdec err %':>10s} {'react ms':>8s} {'mu est':>7s} {'mu true':>7s} {'mu err %':>8s} observable")
    print(head)
    print("-" * len(head))
    for name, veh, scenario, seed in runs:
        veh = validation_vehicle(veh)
        log = read_log(write_run_log(simulate(veh, scenario, seed=seed), folder / "acc.mcap"))
        result = analyse_log(log)
        if not result.events:
            print(f"{name:34s} no event: {[e.reason for e in result.rejected] or result.warnings}")
            continue
        m, c = result.events[0].metrics, truth_comparison(result, log)[0]
        mu = m.get("mu_peak_est")
        mu_err = _pct(c.get("mu_peak_rel_err")) if m.get("mu_observable") else "(bound)"
        print(f"{name:34s} {c['v_rmse_mps']:7.3f} {c['a_rmse_mps2']:7.3f} {c['a_rmse_moving_mps2']:8.3f} "
              f"{c['slip_max']:8.4f} {c['slip_state_p99']:9.4f} {c['slip_state_max']:9.3f} {_pct(c.get('stopping_distance_m_rel_err')):>8s} "
              f"{_pct(c.get('mfdd_mps2_rel_err')):>10s} {_pct(c.get('mean_decel_mps2_rel_err')):>10s} "
              f"{_ms(c.get('reaction_time_s_err_s')):>8s} "
              f"{'-' if mu is None else f'{mu:.3f}':>7s} "
              f"{c.get('mu_truth', float('nan')):7.3f} {mu_err:>8s} {m.get('mu_observable')}")


def foreign(level: str, formats: tuple[str, ...], folder: Path, reuse: bool = False) -> list[dict]:
    """Run brakelab on the independent bench's matrix; print per-log rows and the worst-case table."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from independent import matrix
    from independent.score import score_matrix, worst_case

    runs = matrix(level)
    print(f"independent bench, level {level}: {len(runs)} cases x {len(formats)} formats")
    head = (f"{'case':62s} {'fmt':8s} {'SD %':>7s} {'MFDD %':>7s} {'tstop %':>7s} {'mdec %':>7s} {'react ms':>8s} "
            f"{'mu est':>6s} {'std':>6s} {'mu true':>7s} {'obs':>3s} {'z':>5s}  misses")
    print(head)
    print("-" * len(head))
    t0 = time.perf_counter()

    def show(r: dict) -> None:
        e, mu = r["errors"], r["mu"]

        def p(k):
            return "-" if e.get(k) is None else f"{100 * e[k]:+.2f}"

        rt = "-" if e.get("reaction_time_s") is None else f"{1e3 * e['reaction_time_s']:+.1f}"
        z = mu.get("z")
        print(f"{r['case'][:62]:62s} {r['format']:8s} {p('stopping_distance_m'):>7s} {p('mfdd_mps2'):>7s} "
              f"{p('time_to_stop_s'):>7s} {p('mean_decel_mps2'):>7s} {rt:>8s} "
              f"{'-' if mu.get('est') is None else format(mu['est'], '.3f'):>6s} "
              f"{'-' if mu.get('std') is None else format(mu['std'], '.3f'):>6s} {mu.get('truth', float('nan')):7.3f} "
              f"{'yes' if mu.get('observable') else 'no':>3s} {'-' if z is None else format(z, '.1f'):>5s}  "
              f"{', '.join(r['misses']) or '-'}", flush=True)

    rows = score_matrix(level, folder, formats, reuse=reuse, on_row=show)
    print(f"({time.perf_counter() - t0:.0f} s)")
    print()
    known = [r for r in rows if r.get("timing_known")]
    for title, subset in ((f"WORST CASE over {len(rows)} analysed logs ({len(runs)} cases x {', '.join(formats)})", rows),
                          (f"WORST CASE over the {len(known)} of them whose timing the log says (every latency declared, "
                           "no clock offset between topics, EBS state at 20 Hz or faster)", known)):
        print(title)
        head = f"{'quantity':34s} {'target':34s} {'worst':>22s} {'result':6s} worst case"
        print(head)
        print("-" * len(head))
        for w in worst_case(subset):
            print(f"{w['quantity']:34s} {w['target']:34s} {w['worst']:>22s} {'PASS' if w['ok'] else 'MISS':6s} {w['where']}")
        print()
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
    ap.add_argument("--keep", help="with --foreign: write the cases' logs into this folder (kept, and reused by the "
                                   "next run when made by the same bench sources)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if args.foreign:
            formats = ("brakelab", "ros2") if args.format == "both" else (args.format,)
            foreign(args.level, formats, Path(args.keep) if args.keep else Path(tmp), reuse=bool(args.keep))
        elif args.accuracy:
            accuracy(args.campaign, Path(tmp))
        else:
            speed(args.minutes, args.repeat, Path(tmp))


if __name__ == "__main__":
    main()
