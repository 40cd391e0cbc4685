"""What the report shows: which figures, built from which data.

Campaign view: the answer to the campaign's question (:mod:`brakelab.report.questions`), the
drawn runs overlaid on the trigger, metrics against a swept parameter for rule checks, the
design check, and the table of repeats. Run view: time series, friction against slip,
energy flow.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from brakelab.lazy import lazy_module
from brakelab.physics import closed_form as cf
from brakelab.plotting import figure_garbage, render_rgba
from brakelab.report import plots

# imported on first use: a worker that draws run views needs neither the campaign questions nor
# the design tool (nor the scipy modules they bring: scipy.optimize, scipy.special)
diagrams = lazy_module("brakelab.design.diagrams")
design_plots = lazy_module("brakelab.design.plots")
questions = lazy_module("brakelab.report.questions")
tyre = lazy_module("brakelab.physics.tyre")  # numba: for the campaign figures, not the run views
from brakelab.report.results import CampaignResults, RunResult, param_text, plain
from brakelab.report.runs import RunData
from brakelab.report.stats import group_stats, summarise
from brakelab.units import kmh_to_mps

SWEEP_METRICS = ("stopping_distance_m", "braking_efficiency", "mean_decel_mps2")
REPEAT_METRICS = (
    "stopping_distance_m",
    "mean_decel_mps2",
    "mfdd_mps2",
    "reaction_time_s",
    "braking_efficiency",
    "regen_share",
    "mu_peak_est",
)
SLIP_MIN_SPEED_MPS = 3.0  # slip points are drawn only faster than this (slip is ill-defined near standstill)
SLIP_LINE_MIN_SPEED_MPS = 0.5  # the estimated slip's line stops below this (the car has stopped)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _swept(runs: list[RunResult]) -> list[str]:
    """Parameters that take several values over the runs, Monte Carlo spreads left out (a
    value drawn per run is not a sweep point: as an axis or a group it gave one legend entry
    per run, a legend taller than the figure, and matplotlib's "constrained_layout not
    applied" warning)."""
    spread = set(questions._spread_keys(runs))
    keys = list(dict.fromkeys(k for r in runs for k in r.parameters if k != "repeat" and k not in spread))
    return [k for k in keys if len({json.dumps(plain(r.parameters.get(k)), sort_keys=True) for r in runs}) > 1]


def _group_label(run: RunResult, keys: list[str]) -> str:
    return ", ".join(f"{k}={param_text(run.parameters.get(k))}" for k in keys)


def _sweep_axis(runs: list[RunResult]) -> tuple[str | None, list[str]]:
    """The numeric swept parameter with most distinct values, and the other swept ones."""
    swept = _swept(runs)
    numeric = [k for k in swept if all(_is_number(r.parameters.get(k)) for r in runs)]
    if not numeric:
        return None, swept
    x = max(numeric, key=lambda k: (len({r.parameters[k] for r in runs}), -numeric.index(k)))
    return x, [k for k in swept if k != x]


def _cases(results: CampaignResults) -> dict[str, list[RunResult]]:
    out: dict[str, list[RunResult]] = {}
    for r in results.runs:
        out.setdefault(r.case, []).append(r)
    return out


def _ideal_lines(runs: list[RunData], x_name: str) -> dict[str, float]:
    """Ideal front share of eq. 2.16 for each surface of a balance sweep (peak mu of the surface)."""
    if x_name != "brakes.balance_front":
        return {}
    lines: dict[str, float] = {}
    for d in runs:
        if d.vehicle is None:
            continue
        name = d.result.scenario.get("surface")
        if not name or name in lines:
            continue
        s = tyre.resolve_surface(name)
        mu = tyre.burckhardt_peak(s.c1, s.c2, s.c3)[1]
        c = d.vehicle.chassis
        lines[name] = cf.ideal_front_share(mu, c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m)
    return {f"ideal balance {k} (eq. 2.16)": v for k, v in lines.items()}


def sweep_plots(results: CampaignResults, loaded: list[RunData]) -> list[plots.SweepPlot]:
    out = []
    by_id = {d.result.id: d for d in loaded}
    for case, runs in _cases(results).items():
        done = [r for r in runs if r.status == "done" and r.metrics]
        x_name, others = _sweep_axis(done)
        metrics = tuple(m for m in SWEEP_METRICS if any(_is_number(r.metrics.get(m)) for r in done))
        if x_name is None or not metrics:
            continue
        points: dict[str, dict[str, dict[float, list]]] = {}
        for r in done:
            label = _group_label(r, others) or case
            for m in metrics:
                points.setdefault(label, {}).setdefault(m, {}).setdefault(float(r.parameters[x_name]), []).append(
                    r.metrics.get(m)
                )
        groups = {label: {m: group_stats(p) for m, p in per.items()} for label, per in points.items()}
        out.append(
            plots.SweepPlot(
                case, x_name, tuple(others), metrics, groups, _ideal_lines([by_id[r.id] for r in done], x_name)
            )
        )
    return out


def campaign_figures(
    results: CampaignResults, loaded: list[RunData], answer: questions.Answer | None = None,
    drawn: list[RunData] | None = None,
) -> Iterator[tuple[str, str, Figure]]:
    """(caption, anchor, figure) of the campaign view, in order: the answer to the campaign's
    question first (:mod:`brakelab.report.questions`), then the drawn runs overlaid on the
    trigger, the metrics against a swept parameter (rule checks only: the other views draw
    their own), and the design check."""
    if answer is not None:
        yield from answer.figures
    yield from questions.overlay_figure(drawn or [])
    yield from check_figures(results, loaded, answer)


def check_figures(results: CampaignResults, loaded: list[RunData], answer: questions.Answer | None = None
                  ) -> Iterator[tuple[str, str, Figure]]:
    """The campaign view's figures after the overlay: the metrics against a swept parameter
    (rule checks only) and the design check."""
    if answer is None or answer.view == "rule_check":
        for i, p in enumerate(sweep_plots(results, loaded)):
            per = f", one line per {' and '.join(p.group_by)}" if p.group_by else ""
            many = any(bool(np.any(s.n > 1)) for g in p.groups.values() for s in g.values())
            stat = "mean over repeats with 95 % confidence intervals" if many else "single runs (no interval)"
            caption = f"Case {p.case}: {', '.join(p.metrics)} against {p.x_name}; {stat}{per}."
            if p.reference_lines:
                caption += " Dotted: the ideal balance of eq. 2.16 at the surface's peak friction."
            yield caption, f"sweep-{i}", plots.sweep_figure(p, f"Case {p.case}: metrics against {p.x_name}")
    yield from design_figures(results, loaded)


def design_figures(results: CampaignResults, loaded: list[RunData]) -> Iterator[tuple[str, str, Figure]]:
    """The front-vs-rear force diagram (Fig. 2.3) of the campaign's vehicle on its surfaces."""
    first = next((d for d in loaded if d.vehicle is not None), None)
    names = list(dict.fromkeys(str(r.scenario["surface"]) for r in results.runs if r.scenario.get("surface")))
    if first is None or not names:
        return
    surfaces = {tyre.resolve_surface(n).name: tyre.resolve_surface(n) for n in names}
    mu_of = {name: round(tyre.burckhardt_peak(s.c1, s.c2, s.c3)[1], 3) for name, s in surfaces.items()}
    mus = tuple(sorted(set(mu_of.values())))
    speed_kmh = max(float(r.scenario.get("initial_speed_kmh", 0.0)) for r in results.runs if r.scenario)
    veh = first.vehicle
    fd = diagrams.force_diagram(veh, mus, kmh_to_mps(speed_kmh))
    yield (
        f"Design check (seed Fig. 2.3, eq. 2.14): lock-up boundaries at the peak friction of this campaign's "
        f"surfaces ({', '.join(f'{name} mu {mu:g}' for name, mu in mu_of.items())}) and the installed distribution of "
        f"the vehicle of run {first.result.id} (balance {veh.brakes.balance_front:g}), with the regen limit at "
        f"{speed_kmh:g} km/h.",
        "design-forces",
        design_plots.force_diagram_figure(fd),
    )


def repeat_rows(results: CampaignResults) -> list[dict[str, Any]]:
    """Mean, spread and 95 % interval over the repeats of each (case, parameters) group."""
    groups: dict[str, list[RunResult]] = {}
    for r in results.runs:
        if r.status == "done" and "repeat" in r.parameters:
            key = r.case + (
                f" ({_group_label(r, [k for k in r.parameters if k != 'repeat'])})" if len(r.parameters) > 1 else ""
            )
            groups.setdefault(key, []).append(r)
    rows = []
    for label, runs in groups.items():
        if len(runs) < 2:
            continue
        for m in REPEAT_METRICS:
            s = summarise([r.metrics.get(m) for r in runs if _is_number(r.metrics.get(m))])
            if s is not None:
                rows.append(
                    plain(
                        {
                            "group": label,
                            "metric": m,
                            "n": s.n,
                            "mean": s.mean,
                            "std": s.std,
                            "ci_low": s.ci_low,
                            "ci_high": s.ci_high,
                        }
                    )
                )
    return rows


def extreme_runs(results: CampaignResults) -> list[tuple[str, str]]:
    """Per case: the runs at the ends of what the case spans, for each judged metric (else the
    stopping distance); a case of one run is its own extreme (a campaign of a few single-run
    cases, like the quick start's, shows each of them). (run id, why), in case order."""
    out: list[tuple[str, str]] = []
    for case, runs in _cases(results).items():
        if len(runs) == 1:
            out.append((runs[0].id, f"the only run of case {case}"))
            continue
        judged = list(dict.fromkeys(v.metric for r in runs for v in r.verdicts)) or ["stopping_distance_m"]
        for m in judged:
            scored = [(r.metrics[m], i, r) for i, r in enumerate(runs) if _is_number(r.metrics.get(m))]
            if len(scored) < 2:
                continue
            lo, hi = min(scored)[2], max(scored)[2]
            out.append((lo.id, f"lowest {m} of case {case}"))
            if hi.id != lo.id:
                out.append((hi.id, f"highest {m} of case {case}"))
    return out


# --- run view --------------------------------------------------------------------------------


def event_windows(d: RunData) -> list[tuple[float, float]]:
    """(start, end) [s] of the accepted braking events."""
    if d.analysis is None:
        return []
    return [(float(e.event.t_start_s), float(e.t_end_s)) for e in d.analysis.events]


def _sig(d: RunData, name: str):
    s = d.log.signals.get(name) if d.log is not None else None
    return (s.t_s, s.values) if s is not None and len(s.t_s) else None


def _truth(d: RunData, name: str):
    s = d.log.truth.get(name) if d.log is not None else None
    return (s.t_s, s.values) if s is not None and len(s.t_s) else None


def run_series(d: RunData) -> plots.RunSeries:
    """The run view's lines: measurements, estimates (analysis) and truth when the log has it."""
    s = plots.RunSeries()
    veh = d.vehicle
    for est in estimate_series(d):
        s.add(*est)
    if veh is not None:
        radii = (veh.wheels.rolling_radius_front_m,) * 2 + (veh.wheels.rolling_radius_rear_m,) * 2
        for i, w in enumerate(plots.WHEELS):
            if sig := _sig(d, f"wheel_speed_{w}_radps"):
                s.add("speed", f"wheel x r {w.upper()}", sig[0], sig[1] * radii[i], "measured")
    if g := _sig(d, "gnss_speed_mps"):
        s.add("speed", "GNSS", *g, "measured")
    if v := _truth(d, "/truth/vehicle.v_mps"):
        s.add("speed", "truth", *v, "truth")
    if ax := _sig(d, "accel_x_mps2"):
        s.add("decel", "IMU -ax (specific force)", ax[0], -ax[1], "measured")
    if dem := _sig(d, "demand_decel_mps2"):
        s.add("decel", "demand", *dem, "demand")
    if a := _truth(d, "/truth/vehicle.a_mps2"):
        s.add("decel", "truth", a[0], -a[1], "truth")
    if sl := _truth(d, "/truth/wheels.slip"):
        for i, w in enumerate(plots.WHEELS):
            s.add("slip", f"truth {w}", sl[0], sl[1][:, i], "truth")
    for axle in ("front", "rear"):
        if p := _sig(d, f"brake_pressure_{axle}_pa"):
            s.add("pressure", axle, p[0], p[1] / 1e5, "measured")
    if bt := _truth(d, "/truth/wheels.brake_torque_nm"):
        for i, w in enumerate(plots.WHEELS):
            s.add("torque", f"truth {w}", bt[0], bt[1][:, i], "truth")
    if veh is not None:
        for w in ("rl", "rr"):
            if mt := _sig(d, f"motor_torque_{w}_nm"):
                s.add(
                    "torque",
                    f"regen {w.upper()}",
                    mt[0],
                    np.maximum(-mt[1], 0.0) * veh.motor.reduction_ratio,
                    "measured",
                )
    cur, volt = _sig(d, "battery_current_a"), _sig(d, "battery_voltage_v")
    if cur:
        s.add("current", "pack current (discharge +)", *cur, "measured")
    if cur and volt:
        t = cur[0]
        p_in = -cur[1] * np.interp(t, volt[0], volt[1])  # power into the pack [W]
        e = np.concatenate(([0.0], np.cumsum(0.5 * (p_in[1:] + p_in[:-1]) * np.diff(t))))
        s.add("energy", "from V x I", t, e * 1e-3, "measured")
    if ee := _truth(d, "/truth/energy.regen_elec_j"):
        s.add("energy", "regen at the terminals (truth)", ee[0], ee[1] * 1e-3, "truth")
    if dt := _truth(d, "/truth/wheels.disc_temp_c"):
        for i, w in enumerate(plots.WHEELS):
            s.add("disc", f"truth {w}", dt[0], dt[1][:, i], "truth")
    s.spans = [(t0, t1, f"event {k}") for k, (t0, t1) in enumerate(event_windows(d))]
    s.lockups = lockup_spans(d)
    return s


def _series(e, speed: bool = False) -> dict[str, np.ndarray]:
    """An event's series, column -> values (``speed``: the speed filter's, on its own grid,
    when the event has them): the arrays the analysis made, which its ``series`` DataFrame
    holds (without pandas: a process that draws run views does not import it, 40 MB)."""
    columns = e.speed_series_columns if speed and e.speed_series_columns is not None else e.series_columns
    return {name: np.asarray(values) for name, values in columns.items()}


def _rows(columns: dict[str, np.ndarray]) -> int:
    return len(next(iter(columns.values()))) if columns else 0


def estimate_series(d: RunData) -> list[tuple[str, str, np.ndarray, np.ndarray, str]]:
    """(panel, label, t, y, 'estimate') from the analysis' per-event series."""
    out = []
    if d.analysis is None:
        return out
    for k, e in enumerate(d.analysis.events):
        df = _series(e)
        if not _rows(df) or "v_est_mps" not in df:
            continue
        t = df["t_s"]
        hide = "_" if k else ""  # one legend entry for all events
        sp = _series(e, speed=True)  # the filter's own grid
        ts = sp["t_s"]
        out.append(("speed", f"{hide}estimate", ts, sp["v_est_mps"], "estimate"))
        out.append(("decel", f"{hide}estimate", ts, -sp["a_est_mps2"], "estimate"))
        for w in plots.WHEELS:
            if f"slip_{w}" in df:
                # drawn while the car moves: at standstill no patch slides and the state says nothing
                slip = np.where(df["v_est_mps"] > SLIP_LINE_MIN_SPEED_MPS, df[f"slip_{w}"], np.nan)
                out.append(("slip", f"{hide}estimate {w}", t, slip, "estimate"))
            if f"brake_torque_{w}_nm" in df:
                # a wheel that does not turn (locked, or the car stopped) holds whatever the
                # tyre's force needs, up to what the pressure could hold: the pressure does not
                # give its torque (the sign of a wheel speed about zero is noise), so it is not
                # drawn there
                torque = np.asarray(df[f"brake_torque_{w}_nm"], dtype=float)
                still = np.asarray(df["v_est_mps"]) <= SLIP_LINE_MIN_SPEED_MPS
                if f"locked_{w}" in df:
                    still = still | np.asarray(df[f"locked_{w}"], dtype=bool)
                torque = np.where(still, np.nan, torque)
                out.append(("torque", f"{hide}from pressure {w}", t, torque, "estimate"))
    return out


def lockup_spans(d: RunData) -> list[tuple[str, float, float]]:
    """(wheel, t0, t1) where the analysis found a wheel locked (else where the true slip stayed
    above 0.9 while the car moved faster than 1 m/s)."""
    pieces: list[tuple[str, np.ndarray, np.ndarray]] = []
    for e in d.analysis.events if d.analysis is not None else []:
        df = _series(e)
        pieces += [(w, df["t_s"], np.asarray(df[f"locked_{w}"], dtype=bool)) for w in plots.WHEELS
                   if f"locked_{w}" in df]
    if not pieces and (sl := _truth(d, "/truth/wheels.slip")) and (v := _truth(d, "/truth/vehicle.v_mps")):
        moving = np.interp(sl[0], v[0], v[1]) > 1.0
        pieces = [(w, sl[0], (sl[1][:, i] > 0.9) & moving) for i, w in enumerate(plots.WHEELS)]
    spans = []
    for w, t, on in pieces:
        edges = np.flatnonzero(np.diff(np.concatenate(([False], on, [False])).astype(np.int8)))
        spans += [(w, float(t[a]), float(t[b - 1])) for a, b in zip(edges[::2], edges[1::2])]
    return spans


def slip_points(d: RunData) -> plots.SlipPoints:
    """Friction used against slip per wheel from the analysis series (slip above 3 m/s only,
    where it is defined), with the estimated peak of the run's first event."""
    slip: dict[str, list[np.ndarray]] = {}
    mu: dict[str, list[np.ndarray]] = {}
    for e in d.analysis.events if d.analysis is not None else []:
        df = _series(e)
        for w in plots.WHEELS:
            if f"slip_{w}" not in df or f"mu_used_{w}" not in df:
                continue
            x, y = df[f"slip_{w}"], df[f"mu_used_{w}"]
            keep = np.isfinite(x) & np.isfinite(y) & (df["v_est_mps"] > SLIP_MIN_SPEED_MPS)
            slip.setdefault(w, []).append(x[keep])
            mu.setdefault(w, []).append(y[keep])
    m = d.result.metrics
    truth = _truth(d, "/truth/vehicle.mu_surface_peak")
    curve_slip = curve_mu = None
    first = d.analysis.events[0] if d.analysis is not None and d.analysis.events else None
    if first is not None and first.friction is not None and first.friction.curve is not None:
        curve_slip = np.linspace(0.0, 1.0, 201)
        curve_mu = first.friction.curve.mu(curve_slip)
    return plots.SlipPoints(
        curve_slip=curve_slip,
        curve_mu=curve_mu,
        slip={w: np.concatenate(v) for w, v in slip.items()},
        mu={w: np.concatenate(v) for w, v in mu.items()},
        peak_mu=m.get("mu_peak_est") if _is_number(m.get("mu_peak_est")) else None,
        peak_std=m.get("mu_peak_std") if _is_number(m.get("mu_peak_std")) else None,
        peak_observable=m.get("mu_observable") if isinstance(m.get("mu_observable"), bool) else None,
        truth_peak=float(np.max(truth[1])) if truth else None,
    )


def energy_flow(d: RunData) -> plots.EnergyFlow:
    """Energy released against where it went: from the analysis (sensors) and from truth."""
    released: dict[str, float] = {}
    sinks: dict[str, dict[str, float]] = {}
    ev = d.result.events
    kin = [e.get("energy_kinetic_j") for e in ev]
    if ev and all(_is_number(k) for k in kin):
        total = float(sum(kin))
        fr = sum(float(e.get("energy_friction_j") or 0.0) for e in ev)
        rg = sum(float(e.get("energy_regen_j") or 0.0) for e in ev)
        released["analysis (sensors)"] = total
        sinks["analysis (sensors)"] = {
            "friction heat": fr,
            "to accumulator": rg,
            "other / unresolved": max(total - fr - rg, 0.0),
        }
    acc = {
        k: _truth(d, f"/truth/energy.{k}")
        for k in (
            "kinetic_j",
            "rotational_j",
            "friction_j",
            "slip_j",
            "drag_j",
            "rolling_j",
            "driveline_j",
            "regen_mech_j",
            "regen_elec_j",
            "drive_j",
            "grade_j",
        )
    }
    if all(v is not None for v in acc.values()):
        windows = event_windows(d) or [(float(acc["kinetic_j"][0][0]), float(acc["kinetic_j"][0][-1]))]
        change = {k: 0.0 for k in acc}
        for t0, t1 in windows:
            for k, (t, y) in acc.items():
                change[k] += float(np.interp(t1, t, y) - np.interp(t0, t, y))
        total = -change["kinetic_j"] - change["rotational_j"] + change["drive_j"]
        s = {
            "friction heat": change["friction_j"],
            "tyre slip": change["slip_j"],
            "drag": change["drag_j"],
            "rolling": change["rolling_j"],
            "driveline": change["driveline_j"],
            "regen losses": change["regen_mech_j"] - change["regen_elec_j"],
            "to accumulator": change["regen_elec_j"],
        }
        s["other / unresolved"] = max(total - sum(s.values()), 0.0)
        released["truth (simulator)"] = total
        sinks["truth (simulator)"] = s
    return plots.EnergyFlow(released, sinks)


def run_figures(d: RunData, reuse: bool = False) -> Iterator[tuple[str, str, Figure]]:
    """(caption, anchor, figure) of one run's view; with ``reuse``, the time series is drawn on
    this thread's run-view figure (:func:`~brakelab.report.plots.run_figure`): render each figure
    before asking for the next."""
    r = d.result
    yield (
        f"Run {r.label()} ({r.id}): speed, deceleration, slip, pressures, torques, accumulator current and "
        "energy, disc temperatures. Shaded: braking events; bars: lock-ups. Solid thick: estimates; thin: "
        "measurements; dashed: simulator truth (validation only).",
        f"run-{r.id}-series",
        plots.run_figure(run_series(d), f"Run {r.label()}", reuse=reuse),
    )
    yield (
        f"Run {r.label()}: friction used (Fx/Fz) against slip per wheel above {SLIP_MIN_SPEED_MPS:g} m/s, and the "
        "estimated peak friction with its standard deviation (a lower bound when the tyre did not reach it).",
        f"run-{r.id}-slip",
        plots.slip_points_figure(slip_points(d), f"Friction against slip, run {r.id}"),
    )
    flow = energy_flow(d)
    if flow.sinks:
        yield (
            f"Run {r.label()}: where the braking energy went (kinetic energy released, to friction heat, tyre "
            "slip, drag, rolling resistance, regeneration losses and the accumulator).",
            f"run-{r.id}-energy",
            plots.energy_flow_figure(flow, f"Energy flow during braking, run {r.id}"),
        )


PNG_COLOURS = 64  # palette of the report's PNGs: line plots need few; a quarter of the bytes of RGBA
# zlib level of the report's PNGs: 8 encodes in half the time of 9 for 2.5 % more bytes (the same
# pixels); 7 would be 4x faster but 12 % larger (a run view's figures, measured in 2026-12)
PNG_ZLIB_LEVEL = 8


def report_png(fig: Figure) -> bytes:
    """The figure as a palette PNG (quantised to :data:`PNG_COLOURS` colours, no dithering,
    deterministic, zlib level :data:`PNG_ZLIB_LEVEL`): about a quarter of the size of the RGBA PNG, so that 20 run views and the
    campaign figures keep report.html under 5 MB."""
    return png_of_rgba(*render_rgba(fig))  # the PNG's pixels, without encoding and decoding a PNG


def png_of_rgba(width: int, height: int, rgba: bytes) -> bytes:
    """The report's palette PNG of ``width`` x ``height`` RGBA pixels (see :func:`report_png`)."""
    import io  # noqa: PLC0415

    from PIL import Image  # noqa: PLC0415 (matplotlib's own dependency)

    image = Image.frombuffer("RGBA", (width, height), rgba, "raw", "RGBA", 0, 1).convert("RGB")
    quantised = image.quantize(colors=PNG_COLOURS, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    out = io.BytesIO()
    quantised.save(out, "PNG", compress_level=PNG_ZLIB_LEVEL)
    return out.getvalue()


@dataclass(frozen=True)
class OverlayTrace:
    """A run's lines in the overlay of the drawn runs (:func:`brakelab.report.questions.overlay_figure`):
    its first braking event's estimated speed [m/s] and deceleration [m/s^2] against the time
    from the trigger [s], the event only (empty: nothing to draw, the run keeps its colour)."""

    label: str
    t_s: np.ndarray
    v_mps: np.ndarray
    decel_mps2: np.ndarray


def overlay_trace(d: RunData) -> OverlayTrace | None:
    """The run's lines in the overlay, or None for a run without an analysed braking event (the
    overlay leaves it out)."""
    if d.analysis is None or not d.analysis.events:
        return None
    e = d.analysis.events[0]
    sp = _series(e, speed=True)
    if "v_est_mps" not in sp:
        empty = np.empty(0)
        return OverlayTrace(d.result.label(), empty, empty, empty)
    t = sp["t_s"] - float(e.event.t_start_s)
    v = sp["v_est_mps"]
    a = -sp["a_est_mps2"]
    keep = (t >= 0) & (t <= float(e.t_end_s) - float(e.event.t_start_s))  # the braking event only
    return OverlayTrace(d.result.label(), t[keep], v[keep], a[keep])


@dataclass(frozen=True)
class DrawnRunView:
    """What a run view contributes to the report: its figures, (caption, anchor, PNG), and its
    lines in the overlay of the drawn runs."""

    figures: list[tuple[str, str, bytes]]
    overlay: OverlayTrace | None


def drawn_run_view(d: RunData) -> DrawnRunView:
    """One run's view drawn (a picklable job for an executor: the report's other figures are
    made meanwhile), from a copy of ``d``: the log and the analysis read for it are dropped
    once it is drawn."""
    d = dataclasses.replace(d)
    return DrawnRunView(rendered_run_figures(d), overlay_trace(d))


def rendered_run_figures(d: RunData) -> list[tuple[str, str, bytes]]:
    """(caption, anchor, PNG) of one run's view (a picklable job for an executor); none for a
    run whose log was not kept or could not be read (its view shows its verdicts and metrics)."""
    if d.log is None:
        return []
    out = []
    with figure_garbage() as collect:
        for caption, anchor, fig in run_figures(d, reuse=True):
            out.append((caption, anchor, report_png(fig)))
            del fig
            collect()
    return out
