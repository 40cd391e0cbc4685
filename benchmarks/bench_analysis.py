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

    python benchmarks/bench_analysis.py [--minutes 10] [--repeat 3]
    python benchmarks/bench_analysis.py --accuracy [--campaign FILE ...]
"""

from __future__ import annotations

import argparse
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
              f"{_pct(c.get('mfdd_mps2_rel_err')):>10s} {'-' if mu is None else f'{mu:.3f}':>7s} "
              f"{c.get('mu_truth', float('nan')):7.3f} {mu_err:>8s} {m.get('mu_observable')}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--accuracy", action="store_true", help="print the accuracy table instead of timing")
    ap.add_argument("--campaign", action="append", default=[], help="campaign file whose runs to judge (repeatable)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if args.accuracy:
            accuracy(args.campaign, Path(tmp))
        else:
            speed(args.minutes, args.repeat, Path(tmp))


if __name__ == "__main__":
    main()
