"""The campaign's question and the report's answer to it: the first figure and table.

A campaign declares its question in a ``report:`` section (:mod:`brakelab.campaign.report_spec`):
a view and what goes on x, y and group. Without one the view is inferred: ``fade`` when a run
has repeated stops, ``comparison`` when the blending strategy varies, ``sweep`` when a numeric
parameter is swept, ``monte_carlo`` when parameters are spread over repeats, ``rule_check``
when there are criteria. The views (``docs/report.md``):

- ``sweep``: the quantity against the swept parameter with the design tool's prediction
  (ideal balance of eq. 2.16, the first axle to lock and the efficiency of eq. 2.17);
- ``comparison``: the compared settings on one axis against the deceleration they reached,
  energy in kJ (and Wh), with a warning when the decelerations differ at the same demand;
- ``monte_carlo``: P(fail) per case and criterion with a Wilson 95 % interval, the ECDF of
  each judged metric against its limit, the spread parameters ranked by Spearman's rank
  correlation, and the run table collapsed to the failing and extreme runs;
- ``fade``: each stop's deceleration against the limits, the fade onset and the disc
  temperature against the pad's fade onset and a stated material limit;
- ``rule_check``: every rule clause with its limit, value, uncertainty and margin.

Everything here is built from the results (and, where the log was kept, the run's vehicle and
truth channels), in a fixed order: the same inputs give the same figures.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from brakelab.campaign.report_spec import ReportSpec
from brakelab.criteria import metric_unit
from brakelab.physics import closed_form as cf
from brakelab.physics import tyre
from brakelab.plotting import COLOURS, DASHES, new_figure, style
from brakelab.report.plots import axis_label
from brakelab.report.results import CampaignResults, CriterionResult, RunResult, fmt_value, param_text, plain
from brakelab.report.runs import RunData
from brakelab.report.stats import ecdf, rank_effect, summarise, wilson_interval
from brakelab.units import G_MPS2

MARKERS = ("o", "s", "D", "P", "X", "*", "h", "p")  # never ^ or v: those tell the axle that locked
AXLE_MARKERS = {"front": "v", "rear": "^", "none": "o"}
MAX_LISTED_RUNS = 20  # failing runs listed in the collapsed run table
DECEL_DIFFERENCE = 0.10  # decelerations at one demand differing by more than this fraction: warned
MIN_FADE_STOPS = 3
WH_PER_KJ = 1.0 / 3.6


@dataclass
class Table:
    """A table of the answer: cells are text, or (text, status) to colour a verdict."""

    title: str
    head: list[str]
    rows: list[list[Any]]
    note: str = ""


@dataclass
class Answer:
    """The report's answer to the campaign's question."""

    view: str
    question: str
    declared: bool  # the campaign declared the view (else inferred)
    figures: list[tuple[str, str, Figure]] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)  # for results.json

    def markdown(self) -> list[str]:
        """The question, the warnings and the first table, as Markdown lines."""
        from brakelab.report.markdown import table  # noqa: PLC0415 (markdown imports nothing of this)

        out = [f"## The question ({self.view})", "", self.question, ""]
        out += [f"> **Warning:** {w}" for w in self.warnings] + ([""] if self.warnings else [])
        for t in self.tables[:1]:
            out += [f"**{t.title}**", ""]
            out += table(t.head, [[c[0] if isinstance(c, tuple) else c for c in row] for row in t.rows], 20)
            out += [""] + ([f"_{t.note}_", ""] if t.note else [])
        return out

    def to_json(self) -> dict[str, Any]:
        return plain(
            {
                "view": self.view,
                "question": self.question,
                "declared": self.declared,
                "warnings": self.warnings,
                "tables": [
                    {"title": t.title, "head": t.head,
                     "rows": [[c[0] if isinstance(c, tuple) else c for c in row] for row in t.rows]}
                    for t in self.tables
                ],
                **self.data,
            }
        )


# --- helpers ---------------------------------------------------------------------------------


def _num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v))


def _text(v: Any) -> str:
    return json.dumps(plain(v), sort_keys=True)


def surface_mu(name: str | None) -> float | None:
    """Peak friction of a named surface (the tyre model's Burckhardt peak), or None."""
    if not name:
        return None
    try:
        s = tyre.resolve_surface(str(name))
    except (KeyError, ValueError):
        return None
    return float(tyre.burckhardt_peak(s.c1, s.c2, s.c3)[1])


def _efficiency(run: RunResult, decel_metric: str) -> float | None:
    mu = surface_mu(run.scenario.get("surface") or run.parameters.get("surface"))
    d = run.metrics.get(decel_metric)
    return float(d) / (mu * G_MPS2) if mu and _num(d) else None


def _energy_regen_kj(run: RunResult) -> float | None:
    e = run.metrics.get("energy_regen_j")
    return float(e) * 1e-3 if _num(e) else None


# the report quantities derived from metrics (the others of REPORT_QUANTITIES are metrics' names)
_DERIVED: dict[str, Callable[[RunResult], Any]] = {
    "efficiency_peak": lambda run: _efficiency(run, "peak_decel_mps2"),
    "efficiency_mfdd": lambda run: _efficiency(run, "mfdd_mps2"),
    "energy_regen_kj": _energy_regen_kj,
}


def quantity(run: RunResult, name: str) -> Any:
    """A metric of the run, or a report quantity (:data:`REPORT_QUANTITIES`) derived from them."""
    derive = _DERIVED.get(name)
    return run.metrics.get(name) if derive is None else derive(run)


def _label(name: str) -> str:
    if name == "efficiency_peak":
        return "efficiency: peak decel / (mu g) [-]"
    if name == "efficiency_mfdd":
        return "efficiency: MFDD / (mu g) [-]"
    if name == "energy_regen_kj":
        return "regenerated energy [kJ]"
    return axis_label(name)


def _param(run: RunResult, key: str) -> Any:
    if key == "case":
        return run.case
    if key in run.parameters:
        return run.parameters[key]
    return run.scenario.get(key)


def _group_text(run: RunResult, keys: list[str]) -> str:
    return ", ".join(f"{k}={param_text(_param(run, k))}" for k in keys)


def limits(v: CriterionResult) -> tuple[float | None, float | None]:
    """(min, max) of a criterion from its limit text ('<= 10', '>= 5', 'in [5, 8]')."""
    text = v.limit.split(" ")
    try:
        if text[0] == "<=":
            return None, float(text[1])
        if text[0] == ">=":
            return float(text[1]), None
        if text[0] == "in":
            lo, hi = v.limit[v.limit.index("[") + 1 : v.limit.index("]")].split(",")
            return float(lo), float(hi)
    except (IndexError, ValueError):
        pass
    return None, None


def _swept(runs: list[RunResult]) -> list[str]:
    keys = list(dict.fromkeys(k for r in runs for k in r.parameters if k != "repeat"))
    return [k for k in keys if len({_text(r.parameters.get(k)) for r in runs}) > 1]


def _done(results: CampaignResults) -> list[RunResult]:
    return [r for r in results.runs if r.status == "done" and not r.error and r.metrics]


def _cases(runs: list[RunResult]) -> dict[str, list[RunResult]]:
    out: dict[str, list[RunResult]] = {}
    for r in runs:
        out.setdefault(r.case, []).append(r)
    return out


def _spread_keys(runs: list[RunResult]) -> list[str]:
    """Numeric parameters that vary between the repeats of one case (Monte Carlo spreads)."""
    out: list[str] = []
    for case_runs in _cases(runs).values():
        reps = [r for r in case_runs if "repeat" in r.parameters]
        for k in dict.fromkeys(k for r in reps for k in r.parameters):
            if k == "repeat" or k in out:
                continue
            vals = [r.parameters.get(k) for r in reps]
            if all(_num(v) for v in vals) and len(set(vals)) > max(2, len(reps) // 2):  # drawn, not swept
                out.append(k)
    return out


# --- which view ------------------------------------------------------------------------------


def spec_of(results: CampaignResults) -> tuple[ReportSpec | None, bool]:
    """The campaign's report spec (declared: True), else one inferred from the runs."""
    declared = results.campaign.get("report")
    if isinstance(declared, dict):
        try:
            return ReportSpec.model_validate(declared), True
        except ValueError:
            pass  # a manifest from another version: infer
    runs = _done(results)
    if any(len(r.events) >= MIN_FADE_STOPS for r in runs):
        return ReportSpec(view="fade", y=["mean_decel_mps2"]), False
    strategies = {str(r.scenario.get("strategy")) for r in runs if r.scenario.get("strategy")}
    if len(strategies) > 1:
        return ReportSpec(view="comparison", x="strategy", y=["energy_regen_kj", "regen_share"]), False
    if _spread_keys(runs):
        return ReportSpec(view="monte_carlo"), False
    numeric = [k for k in _swept(runs) if all(_num(r.parameters.get(k)) for r in runs)]
    if numeric:
        x = max(numeric, key=lambda k: (len({r.parameters[k] for r in runs}), -numeric.index(k)))
        y = ["efficiency_peak", "first_axle_locked"] if x == "brakes.balance_front" else ["stopping_distance_m"]
        return ReportSpec(view="sweep", x=x, y=y), False
    if results.has_criteria:
        return ReportSpec(view="rule_check"), False
    return None, False


def answer(results: CampaignResults, loaded: list[RunData]) -> Answer | None:
    """The answer to the campaign's question (None when the campaign has nothing to ask)."""
    spec, declared = spec_of(results)
    if spec is None:
        return None
    build = {"sweep": _sweep, "comparison": _comparison, "monte_carlo": _monte_carlo, "fade": _fade,
             "rule_check": _rule_check}[spec.view]
    question = " ".join((spec.question or _default_question(spec)).split())
    ans = Answer(spec.view, question, declared)
    build(ans, spec, results, loaded)
    return ans


def _default_question(spec: ReportSpec) -> str:
    ys = ", ".join(spec.y) or "the judged metrics"
    return {
        "sweep": f"How do {ys} change with {spec.x}?",
        "comparison": f"How do the settings of {spec.x} compare on {ys}?",
        "monte_carlo": "How likely is each criterion to fail under the spreads, and which spread drives it?",
        "fade": "Does the deceleration hold over the repeated stops, and how hot do the discs get?",
        "rule_check": "Does the car meet every rule clause, and by what margin?",
    }[spec.view]


# --- sweep ------------------------------------------------------------------------------------


def _vehicle(loaded: list[RunData]):
    return next((d.vehicle for d in loaded if d.vehicle is not None), None)


def _sweep(ans: Answer, spec: ReportSpec, results: CampaignResults, loaded: list[RunData]) -> None:
    runs = [r for r in _done(results) if _num(r.parameters.get(spec.x))]
    if not runs:
        ans.warnings.append(f"no run sweeps {spec.x}: nothing to draw")
        return
    ys = spec.y or ["stopping_distance_m"]
    others = [k for k in _swept(runs) if k != spec.x and k != "repeat"]
    colour_keys = [k for k in (spec.group or others[:1]) if k != spec.x]
    style_keys = [k for k in others if k not in colour_keys]
    veh = _vehicle(loaded)
    balance = spec.x == "brakes.balance_front"
    colour_vals = list(dict.fromkeys(_group_text(r, colour_keys) for r in runs))
    style_vals = list(dict.fromkeys(_group_text(r, style_keys) for r in runs))

    # the design tool's prediction per surface (eq. 2.16, 2.17) on a balance sweep
    pred: dict[str, dict[str, Any]] = {}
    if balance and veh is not None:
        c = veh.chassis
        for r in runs:
            name = str(r.scenario.get("surface") or "")
            mu = surface_mu(name)
            if mu is None or name in pred:
                continue
            grid = np.linspace(min(r.parameters[spec.x] for r in runs), max(r.parameters[spec.x] for r in runs), 121)
            lock = [cf.lockup_decel(mu, float(b), c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m) for b in grid]
            pred[name] = {
                "mu": mu,
                "ideal": cf.ideal_front_share(mu, c.wheelbase_m, c.cg_to_front_axle_m, c.cg_height_m),
                "grid": grid,
                "efficiency": np.array([d / (mu * G_MPS2) for d, _ in lock]),
                "axle": [a for _, a in lock],
            }

    with style():
        fig = new_figure(7.4, 1.8 + 2.5 * len(ys))
        axes = fig.subplots(len(ys), 1, sharex=True, squeeze=False)[:, 0]
        for ax, y in zip(axes, ys):
            categorical = any(isinstance(quantity(r, y), (str, bool)) for r in runs)
            cats = (["rear", "none", "front"] if y == "first_axle_locked" else
                    sorted({str(quantity(r, y)) for r in runs}))
            for ci, cv in enumerate(colour_vals):
                for si, sv in enumerate(style_vals):
                    sel = [r for r in runs if _group_text(r, colour_keys) == cv and _group_text(r, style_keys) == sv]
                    if not sel:
                        continue
                    colour, dash = COLOURS[ci % len(COLOURS)], DASHES[si % len(DASHES)]
                    xs = sorted({float(r.parameters[spec.x]) for r in sel})
                    if categorical:
                        off = (si - (len(style_vals) - 1) / 2) * 0.08 + (ci - (len(colour_vals) - 1) / 2) * 0.25
                        for x in xs:
                            vals = [str(quantity(r, y)) for r in sel if float(r.parameters[spec.x]) == x]
                            for v in dict.fromkeys(vals):
                                if v in cats:
                                    ax.plot([x], [cats.index(v) + off], MARKERS[si % len(MARKERS)], color=colour,
                                            ms=5, mfc=colour if si == 0 else "white")
                        continue
                    mean, lo, hi = [], [], []
                    for x in xs:
                        s = summarise([quantity(r, y) for r in sel if float(r.parameters[spec.x]) == x])
                        mean.append(s.mean if s else np.nan)
                        lo.append(s.ci_low if s else np.nan)
                        hi.append(s.ci_high if s else np.nan)
                    mean_a = np.array(mean)
                    ax.plot(xs, mean_a, color=colour, ls=dash, lw=1.3)
                    if any(h > m for h, m in zip(hi, mean)):  # intervals only over repeats
                        ax.fill_between(xs, lo, hi, color=colour, alpha=0.12, lw=0)
                    if balance and y in ("efficiency_peak", "efficiency_mfdd", "peak_decel_mps2", "braking_efficiency"):
                        for x, m in zip(xs, mean):  # the marker tells which axle locked first
                            axles = [str(r.metrics.get("first_axle_locked")) for r in sel
                                     if float(r.parameters[spec.x]) == x]
                            a = max(dict.fromkeys(axles), key=axles.count) if axles else "none"  # ties: first seen
                            ax.plot([x], [m], AXLE_MARKERS.get(a, "o"), color=colour, ms=6, mec="k", mew=0.5)
                    else:
                        ax.plot(xs, mean_a, "o", color=colour, ms=3.5)
            for ci, (name, p) in enumerate(pred.items()):
                colour = COLOURS[next((i for i, cv in enumerate(colour_vals) if name in cv), ci) % len(COLOURS)]
                ax.axvline(p["ideal"], color=colour, ls=":", lw=1.4)
                if y == "efficiency_peak":
                    ax.plot(p["grid"], p["efficiency"], color=colour, lw=2.6, alpha=0.35)
                if y == "first_axle_locked":
                    ax.plot(p["grid"], [cats.index(a) for a in p["axle"]], color=colour, lw=2.6, alpha=0.35)
            if categorical:
                ax.set_yticks(range(len(cats)), cats)
                ax.set_ylim(-0.6, len(cats) - 0.4)
                ax.set_ylabel(y.replace("_", " "))
            else:
                ax.set_ylabel(_label(y))
            ax.set_title(_label(y).split(" [")[0], fontsize=9, loc="left")
        axes[-1].set_xlabel(axis_label(spec.x))
        handles = [Line2D([], [], color=COLOURS[i % len(COLOURS)], lw=2, label=cv or "all runs")
                   for i, cv in enumerate(colour_vals)]
        handles += [Line2D([], [], color="0.3", ls=DASHES[i % len(DASHES)], marker=MARKERS[i % len(MARKERS)], ms=4,
                           label=sv) for i, sv in enumerate(style_vals) if sv]
        if pred:
            handles += [Line2D([], [], color="0.5", lw=2.6, alpha=0.35, label="design prediction (eq. 2.16/2.17)"),
                        Line2D([], [], color="0.3", ls=":", lw=1.4, label="ideal balance (eq. 2.16)"),
                        Line2D([], [], color="0.3", ls="", marker="v", mec="k", label="front locked first"),
                        Line2D([], [], color="0.3", ls="", marker="^", mec="k", label="rear locked first")]
        fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=7)
        fig.suptitle(f"{', '.join(_label(y).split(' [')[0] for y in ys)} against {spec.x}")
    n_rep = max(len([r for r in runs if r.parameters.get(spec.x) == x]) for x in {r.parameters[spec.x] for r in runs})
    caption = (f"{ans.question} {', '.join(ys)} against {spec.x}, one colour per {' and '.join(colour_keys) or 'run'}"
               f"{', one line style per ' + ' and '.join(style_keys) if style_keys else ''}; ")
    caption += ("points are single runs (no interval)" if n_rep <= len(colour_vals) * max(len(style_vals), 1)
                else "mean with the 95 % interval over repeats") + "."
    if pred:
        caption += (" Thick pale lines: the design tool's prediction (first-axle lock-up, eq. 2.16 and 2.17, quasi-"
                    "static, no rotor inertia); dotted: the ideal balance of each surface; markers: the axle that "
                    "locked first (down: front, up: rear). Efficiency is peak deceleration over mu g, mu the "
                    "surface's peak friction (" + ", ".join(f"{n} {p['mu']:.3g}" for n, p in pred.items()) + ").")
    ans.figures.append((caption, "answer-sweep", fig))

    # the table: where the quantity peaks, and where the first axle switches
    rows = []
    y0 = next((y for y in ys if not any(isinstance(quantity(r, y), (str, bool)) for r in runs)), None)
    for cv in colour_vals:
        for sv in style_vals:
            sel = sorted((r for r in runs if _group_text(r, colour_keys) == cv and _group_text(r, style_keys) == sv),
                         key=lambda r: float(r.parameters[spec.x]))
            if not sel:
                continue
            row = [", ".join(x for x in (cv, sv) if x) or "all runs"]
            if y0:
                best = max((r for r in sel if _num(quantity(r, y0))), key=lambda r: quantity(r, y0), default=None)
                row += [fmt_value(best.parameters[spec.x]) if best else "-",
                        fmt_value(quantity(best, y0), 3) if best else "-"]
            if balance:
                axles = [(float(r.parameters[spec.x]), str(r.metrics.get("first_axle_locked"))) for r in sel]
                switch = next((f"{a[0]:g}..{b[0]:g}" for a, b in zip(axles, axles[1:]) if a[1] != b[1]), "no switch")
                name = str(sel[0].scenario.get("surface") or "")
                p = pred.get(name)
                row += [switch, f"{p['ideal']:.3f}" if p else "-",
                        f"{p['grid'][int(np.argmax(p['efficiency']))]:.3f}" if p else "-"]
            rows.append(row)
    head = ["group"] + ([f"{spec.x} at the best {y0}", f"best {y0}"] if y0 else [])
    if balance:
        head += ["first axle to lock switches between", "ideal balance (eq. 2.16)", "predicted best balance"]
    ans.tables.append(Table(f"Where {y0 or ys[0]} peaks" + (" and where the first axle to lock switches" if balance
                                                             else ""), head, rows))


# --- comparison -------------------------------------------------------------------------------


def _demand_level(r: RunResult) -> str:
    prof = r.scenario.get("demand_profile") or r.parameters.get("demand_profile")
    if isinstance(prof, list) and prof and isinstance(prof[-1], dict) and "value" in prof[-1]:
        return f"{float(prof[-1]['value']):g}"
    return str(r.scenario.get("manoeuvre", ""))


def _comparison(ans: Answer, spec: ReportSpec, results: CampaignResults, loaded: list[RunData]) -> None:
    runs = [r for r in _done(results) if _param(r, spec.x) is not None]
    ys = spec.y or ["energy_regen_kj", "regen_share"]
    cats = list(dict.fromkeys(str(_param(r, spec.x)) for r in runs))
    cols = spec.group[:1] or [k for k in _swept(runs) if k == "initial_speed_kmh"][:1]
    col_vals = list(dict.fromkeys(_group_text(r, cols) for r in runs)) or [""]
    rest = [k for k in _swept(runs) if k not in cols and k not in ("demand_profile", spec.x)]  # marker fill
    rest_vals = list(dict.fromkeys(_group_text(r, rest) for r in runs))
    demands = list(dict.fromkeys(_demand_level(r) for r in runs))

    with style():
        fig = new_figure(7.6, 1.6 + 2.6 * len(ys))
        axes = fig.subplots(len(ys), len(col_vals), squeeze=False, sharex="col")
        for row, y in enumerate(ys):
            for col, cv in enumerate(col_vals):
                ax = axes[row, col]
                for k, cat in enumerate(cats):
                    for j, rv in enumerate(rest_vals):
                        sel = [r for r in runs if str(_param(r, spec.x)) == cat and _group_text(r, cols) == cv
                               and _group_text(r, rest) == rv]
                        pts = sorted((float(r.metrics["mean_decel_mps2"]), float(quantity(r, y))) for r in sel
                                     if _num(r.metrics.get("mean_decel_mps2")) and _num(quantity(r, y)))
                        if not pts:
                            continue
                        ax.plot(*zip(*pts), color=COLOURS[k % len(COLOURS)], ls=DASHES[j % len(DASHES)],
                                marker=MARKERS[k % len(MARKERS)], ms=5, mfc=COLOURS[k % len(COLOURS)] if j == 0 else "white")
                for d in demands:
                    ax.axvline(float(d), color="0.6", lw=0.8, ls=":") if d.replace(".", "", 1).isdigit() else None
                ax.set_title(f"{_label(y).split(' [')[0]}{', ' + cv if cv else ''}", fontsize=9, loc="left")
                if col == 0:
                    ax.set_ylabel(_label(y))
                if y == "energy_regen_kj":
                    sec = ax.secondary_yaxis("right", functions=(lambda e: e * WH_PER_KJ, lambda w: w / WH_PER_KJ))
                    sec.set_ylabel("[Wh]", fontsize=8)
                if row == len(ys) - 1:
                    ax.set_xlabel("mean deceleration reached [m/s$^2$]")
        handles = [Line2D([], [], color=COLOURS[k % len(COLOURS)], marker=MARKERS[k % len(MARKERS)], lw=1.6, ms=5,
                          label=f"{spec.x} {c}") for k, c in enumerate(cats)]
        handles += [Line2D([], [], color="0.3", ls=DASHES[j % len(DASHES)], marker="o", ms=5,
                           mfc="0.3" if j == 0 else "white", label=rv) for j, rv in enumerate(rest_vals) if rv]
        handles.append(Line2D([], [], color="0.6", ls=":", lw=0.8, label="demanded deceleration"))
        fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=7)
        fig.suptitle(f"{' and '.join(_label(y).split(' [')[0] for y in ys)} per {spec.x}, against the deceleration reached")
    caption = (f"{ans.question} Each {spec.x} on one axis, against the mean deceleration it reached (dotted: the "
               "demands), so that settings are compared at equal deceleration; one panel per "
               f"{' and '.join(cols) or 'campaign'}; single runs (no interval).")
    if "energy_regen_kj" in ys:
        caption += " Energy in kJ (right axis: Wh)."
    ans.figures.append((caption, "answer-comparison", fig))

    # do the decelerations differ at one demand?
    rows = []
    for d in demands:
        reached: dict[str, list[float]] = {}
        for cv in col_vals:
            for rv in rest_vals:
                row_cells = []
                found = False
                for cat in cats:
                    sel = [r for r in runs if _demand_level(r) == d and _group_text(r, cols) == cv
                           and _group_text(r, rest) == rv and str(_param(r, spec.x)) == cat]
                    dec = summarise([r.metrics.get("mean_decel_mps2") for r in sel])
                    e = summarise([quantity(r, "energy_regen_kj") for r in sel])
                    sh = summarise([r.metrics.get("regen_share") for r in sel])
                    if dec:
                        found = True
                        reached.setdefault(cat, []).append(dec.mean)
                    row_cells.append(
                        f"{fmt_value(dec.mean, 3) if dec else '-'} m/s^2; "
                        f"{fmt_value(e.mean, 3) if e else '-'} kJ ({fmt_value(e.mean * WH_PER_KJ, 3) if e else '-'} Wh); "
                        f"share {fmt_value(sh.mean, 2) if sh else '-'}"
                    )
                if found:
                    rows.append([d, ", ".join(x for x in (cv, rv) if x)] + row_cells)
        if not reached:
            continue
        every = [v for vs in reached.values() for v in vs]
        scale = float(d) if d.replace(".", "", 1).isdigit() else max(every)
        means = {c: float(np.mean(vs)) for c, vs in reached.items()}
        if max(means.values()) - min(means.values()) > DECEL_DIFFERENCE * max(abs(scale), 1e-9):
            spread = ", ".join(f"{c} {min(vs):.2f}" + (f"-{max(vs):.2f}" if max(vs) - min(vs) >= 0.005 else "")
                               for c, vs in reached.items())
            ans.warnings.append(
                f"at a demand of {d} m/s^2 the settings of {spec.x} reach different decelerations ({spread} m/s^2): "
                "the energies are not at equal deceleration; read them against the deceleration reached"
            )
    ans.tables.append(Table(f"Per {spec.x}: mean deceleration reached, regenerated energy and its share",
                            ["demand [m/s^2]", "group", *cats], rows))


# --- Monte Carlo ------------------------------------------------------------------------------


def judged_metrics(runs: list[RunResult]) -> list[str]:
    return list(dict.fromkeys(v.metric for r in runs for v in r.verdicts))


def _monte_carlo(ans: Answer, spec: ReportSpec, results: CampaignResults, loaded: list[RunData]) -> None:
    cases = _cases(results.runs)
    metrics = list(dict.fromkeys([*spec.y, *judged_metrics(results.runs)]))
    # P(fail) per case and criterion
    rows, pfail = [], []
    for case, runs in cases.items():
        crits = list(dict.fromkeys((v.metric, v.limit) for r in runs for v in r.verdicts))
        for metric, limit in crits:
            judged = [(r, [v for v in r.verdicts if v.metric == metric and v.limit == limit]) for r in runs]
            judged = [(r, vs) for r, vs in judged if vs]
            n = len(judged) + sum(r.in_error for r in runs if all(v.metric != metric for v in r.verdicts))
            failed = sum(r.in_error or any(not v.passed for v in vs) for r, vs in judged) + (n - len(judged))
            st = {s: sum(any(v.status == s for v in vs) for _, vs in judged) for s in ("fail", "marginal", "unavailable")}
            lo, hi = wilson_interval(failed, n)
            unit = metric_unit(metric)
            pfail.append({"case": case, "metric": metric, "limit": limit, "n": n, "failed": failed,
                          "p_fail": failed / n if n else None, "wilson_low": lo, "wilson_high": hi, **st})
            rows.append([case, f"{metric} {limit}{' ' + unit if unit and not limit.startswith('==') else ''}", n,
                         (str(failed), "fail" if failed else "pass"),
                         f"{100 * failed / n:.1f} %" if n else "-", f"{100 * lo:.1f} .. {100 * hi:.1f} %",
                         ", ".join(f"{k} {v}" for k, v in st.items() if v) or "-"])
    ans.data["p_fail"] = pfail
    ans.tables.append(Table("P(fail) per case and criterion, with the Wilson 95 % interval",
                            ["case", "criterion", "runs", "failed", "P(fail)", "95 % interval (Wilson)", "statuses"],
                            rows, "A run in error, an unavailable verdict and a marginal one (unless marginal: pass) "
                                  "count as failed."))
    numeric = [m for m in metrics if any(_num(quantity(r, m)) for r in results.runs)]
    if numeric:
        ans.figures.append(_ecdf_figure(ans, results, numeric, pfail))
    spreads = _spread_keys(results.runs)
    if spreads and numeric:
        fig, table = _ranking(results, spreads, numeric)
        ans.figures.append(fig)
        ans.tables.append(table)
    ans.tables.append(_collapsed_runs(results, numeric))


def _ecdf_figure(ans: Answer, results: CampaignResults, metrics: list[str], pfail: list[dict]):
    cases = _cases(results.runs)
    with style():
        fig = new_figure(7.2, 1.4 + 2.3 * len(metrics))
        axes = fig.subplots(len(metrics), 1, squeeze=False)[:, 0]
        for ax, m in zip(axes, metrics):
            for k, (case, runs) in enumerate(cases.items()):
                x, p = ecdf([quantity(r, m) for r in runs])
                if not x.size:
                    continue
                colour = COLOURS[k % len(COLOURS)]
                lims = list(dict.fromkeys(l for r in runs for v in r.verdicts if v.metric == m for l in limits(v)
                                          if l is not None))
                pf = next((q for q in pfail if q["case"] == case and q["metric"] == m), None)
                label = f"{case} ({x.size} runs)"
                if pf and pf["n"] and lims:
                    label += (f": P(fail) {100 * pf['p_fail']:.1f} % [{100 * pf['wilson_low']:.1f}, "
                              f"{100 * pf['wilson_high']:.1f}] at {', '.join(f'{l:g}' for l in lims)}"
                              f"{' ' + metric_unit(m) if metric_unit(m) else ''}")
                ax.step(np.concatenate(([x[0]], x)), np.concatenate(([0.0], p)), where="post", color=colour,
                        ls=DASHES[k % len(DASHES)], label=label)
                for lim in lims:
                    ax.axvline(lim, color=colour, lw=1.2, ls=(0, (4, 2)))
            ax.set_xlabel(_label(m))
            ax.set_ylabel("fraction of runs [-]")
            ax.set_ylim(0.0, 1.02)
            ax.set_title(f"{m}: empirical cumulative distribution (dashed: limit)", fontsize=9, loc="left")
            ax.legend(loc="best", fontsize=7)
        fig.suptitle("Distribution of each judged metric against its limit")
    return (f"{ans.question} The empirical cumulative distribution of each judged metric per case, its limit "
            "(dashed) and the probability of failure with its Wilson 95 % interval.", "answer-ecdf", fig)


def _ranking(results: CampaignResults, spreads: list[str], metrics: list[str]):
    effects = []
    for case, runs in _cases(results.runs).items():
        for m in metrics:
            y = [quantity(r, m) for r in runs]
            y = [float(v) if _num(v) else np.nan for v in y]
            for p in spreads:
                x = [float(r.parameters[p]) if _num(r.parameters.get(p)) else np.nan for r in runs]
                e = rank_effect(p, m, x, y)
                if np.isfinite(e.rho):
                    effects.append((case, e))
    effects.sort(key=lambda ce: (ce[0], ce[1].metric, -abs(ce[1].rho), ce[1].parameter))
    labels = [f"{c}: {e.metric} ~ {e.parameter}" for c, e in effects]
    with style():
        fig = new_figure(7.2, 1.4 + 0.28 * max(len(effects), 2))
        ax = fig.add_subplot()
        y = np.arange(len(effects))
        ax.barh(y, [e.rho for _, e in effects], color=[COLOURS[spreads.index(e.parameter) % len(COLOURS)]
                                                       for _, e in effects])
        ax.set_yticks(y, labels, fontsize=7)
        ax.invert_yaxis()
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlim(-1.05, 1.05)
        ax.set_xlabel("Spearman rank correlation rho [-]")
        ax.set_title("Which spread drives each metric (per case)", fontsize=10)
        ax.grid(axis="y", visible=False)
    caption = ("The spread parameters ranked by their effect on each judged metric: Spearman's rank correlation "
               "over the runs of each case (+1: the metric rises with the parameter; near 0: no monotonic effect).")
    rows = [[c, e.metric, e.parameter, f"{e.rho:+.3f}", f"{e.p_value:.2g}", e.n] for c, e in effects]
    table = Table("Spread parameters by effect (Spearman rank correlation)",
                  ["case", "metric", "spread parameter", "rho", "p-value", "runs"], rows)
    return (caption, "answer-ranking", fig), table


def _collapsed_runs(results: CampaignResults, metrics: list[str]) -> Table:
    """The failing runs (at most MAX_LISTED_RUNS) and the extreme runs of each metric and case."""
    chosen: dict[str, list[str]] = {}
    failing = [r for r in results.runs if not r.passed and (r.verdicts or r.in_error)]
    for r in failing[:MAX_LISTED_RUNS]:
        chosen.setdefault(r.id, []).append("failed" if not r.in_error else "in error")
    for case, runs in _cases(results.runs).items():
        for m in metrics:
            scored = [(float(quantity(r, m)), i, r) for i, r in enumerate(runs) if _num(quantity(r, m))]
            if len(scored) >= 2:
                chosen.setdefault(min(scored)[2].id, []).append(f"lowest {m}")
                chosen.setdefault(max(scored)[2].id, []).append(f"highest {m}")
    by_id = {r.id: r for r in results.runs}
    order = {r.id: i for i, r in enumerate(results.runs)}
    rows = []
    for rid in sorted(chosen, key=order.__getitem__):
        r = by_id[rid]
        verdict = (r.status_word, "fail" if r.status_word in ("FAIL", "ERROR") else "pass")
        rows.append([r.label(), rid, verdict, "; ".join(chosen[rid])]
                    + [fmt_value(quantity(r, m)) for m in metrics])
    more = max(0, len(failing) - MAX_LISTED_RUNS)
    note = (f"{len(results.runs)} runs in all; {len(failing)} failed or in error"
            + (f", {more} of them not listed here" if more else "") + ". Every run: results.csv.")
    return Table("Failing and extreme runs", ["run", "id", "verdict", "why listed", *metrics], rows, note)


# --- fade -------------------------------------------------------------------------------------


def _event_max(d: RunData, key: str, t0: float, t1: float) -> float | None:
    sig = d.log.truth.get(key) if d.log is not None else None
    if sig is None or not len(sig.t_s):
        return None
    m = (sig.t_s >= t0) & (sig.t_s <= t1)
    return float(np.max(sig.values[m])) if m.any() else None


def _fade(ans: Answer, spec: ReportSpec, results: CampaignResults, loaded: list[RunData]) -> None:
    series = []
    for d in loaded:
        r = d.result
        if len(r.events) < MIN_FADE_STOPS:
            continue
        decel = np.array([float(e["mean_decel_mps2"]) if _num(e.get("mean_decel_mps2")) else np.nan for e in r.events])
        temps = np.full(len(r.events), np.nan)
        if d.analysis is not None and d.log is not None:
            for k, e in enumerate(d.analysis.events[: len(r.events)]):
                t = _event_max(d, "/truth/wheels.disc_temp_c", float(e.event.t_start_s), float(e.t_end_s))
                temps[k] = np.nan if t is None else t
        mins = sorted({lo for v in r.verdicts if v.metric == "mean_decel_mps2" for lo in [limits(v)[0]] if lo is not None})
        onset_c = d.vehicle.brakes.fade_onset_temperature_c if d.vehicle is not None else None
        series.append((r, decel, temps, mins, onset_c))
    if not series:
        ans.warnings.append("no run with repeated stops: nothing to draw")
        return
    rows = []
    with style():
        fig = new_figure(7.4, 6.6)
        ax_d, ax_t = fig.subplots(2, 1, sharex=True)
        for k, (r, decel, temps, mins, onset_c) in enumerate(series):
            colour, dash = COLOURS[k % len(COLOURS)], DASHES[k % len(DASHES)]
            stops = np.arange(1, len(decel) + 1)
            ax_d.plot(stops, decel, color=colour, ls=dash, marker=".", label=r.label())
            for lim in mins:
                ax_d.axhline(lim, color=colour, lw=1.0, ls=(0, (5, 3)))
            failing = [i for i, v in enumerate(r.verdicts) if v.metric == "mean_decel_mps2" and not v.passed]
            first_fail = min((r.verdicts[i].event for i in failing if r.verdicts[i].event is not None), default=None)
            if first_fail is not None:
                ax_d.plot([first_fail + 1], [decel[first_fail]], "x", color=colour, ms=9, mew=2)
            onset = None
            if np.isfinite(temps).any():
                ax_t.plot(stops, temps, color=colour, ls=dash, marker=".")
                if onset_c is not None:
                    hot = np.flatnonzero(temps > onset_c)
                    onset = int(hot[0]) + 1 if hot.size else None
                    if onset:
                        ax_d.axvline(onset, color=colour, lw=0.9, ls=":")
                        ax_t.axvline(onset, color=colour, lw=0.9, ls=":")
                peak = float(np.nanmax(temps))
                if spec.limit_c is not None and peak > spec.limit_c:
                    at = int(np.flatnonzero(temps > spec.limit_c)[0]) + 1
                    ans.warnings.append(
                        f"{r.label()}: the hottest disc reaches {peak:.0f} degC (first above the stated material limit "
                        f"{spec.limit_c:g} degC at stop {at}): the simulated pads and discs are outside what they "
                        "are made for, and the fade model beyond its data"
                    )
            loss = 100.0 * (1.0 - np.nanmin(decel) / decel[0]) if np.isfinite(decel[0]) and decel[0] else math.nan
            rows.append([r.label(), len(decel), fmt_value(decel[0], 3), fmt_value(float(np.nanmin(decel)), 3),
                         f"{loss:.0f} %", fmt_value(mins[0]) if mins else "-",
                         str(first_fail + 1) if first_fail is not None else "none",
                         str(onset) if onset else "none",
                         fmt_value(float(np.nanmax(temps)), 4) if np.isfinite(temps).any() else "not logged"])
        onsets = {o for *_, o in series if o is not None}
        for o in sorted(onsets):
            ax_t.axhline(o, color="0.35", lw=1.2, ls="--")
            ax_t.annotate(f"pad fade onset {o:g} degC", (0.01, o), xycoords=("axes fraction", "data"), fontsize=7,
                          va="bottom", color="0.3")
        if spec.limit_c is not None:
            ax_t.axhline(spec.limit_c, color="#b3261e", lw=1.4)
            ax_t.annotate(f"material limit {spec.limit_c:g} degC", (0.01, spec.limit_c),
                          xycoords=("axes fraction", "data"), fontsize=7, va="bottom", color="#b3261e")
        if not any(np.isfinite(t).any() for _, _, t, _, _ in series):
            ax_t.text(0.5, 0.5, "disc temperature not in these logs", transform=ax_t.transAxes, ha="center")
        ax_d.set_ylabel(axis_label("mean_decel_mps2"))
        ax_d.set_title("Mean deceleration of each stop (dashed: the criterion's limit; x: first failing stop)",
                       fontsize=9, loc="left")
        ax_t.set_ylabel("hottest disc [degC]")
        ax_t.set_title("Hottest disc during each stop (simulator truth; dotted: fade onset reached)", fontsize=9,
                       loc="left")
        ax_t.set_xlabel("stop number [-]")
        fig.legend(*ax_d.get_legend_handles_labels(), loc="outside lower center", ncols=3, fontsize=7)
        fig.suptitle("Brake fade over repeated stops")
    ans.figures.append((f"{ans.question} Each stop's mean deceleration against the criterion's limit, and the "
                        "hottest disc against the pad's fade onset" + (" and the stated material limit" if
                                                                       spec.limit_c else "") +
                        "; the dotted vertical line is the first stop after the disc passed the fade onset.",
                        "answer-fade", fig))
    ans.tables.append(Table("Fade per run", ["run", "stops", "first stop [m/s^2]", "lowest [m/s^2]",
                                             "loss", "limit [m/s^2]", "first failing stop", "fade onset at stop",
                                             "hottest disc [degC]"], rows))


# --- rule check -------------------------------------------------------------------------------


def _rule_check(ans: Answer, spec: ReportSpec, results: CampaignResults, loaded: list[RunData]) -> None:
    rows, bars = [], []
    for case, runs in _cases(results.runs).items():
        crits = list(dict.fromkeys((v.metric, v.limit, v.source) for r in runs for v in r.verdicts))
        for metric, limit, source in crits:
            vs = [v for r in runs for v in r.verdicts if (v.metric, v.limit, v.source) == (metric, limit, source)]
            lo, hi = limits(vs[0])
            margins = []
            for v in vs:
                if _num(v.value):
                    m = min(x for x in ((float(v.value) - lo) if lo is not None else math.inf,
                                        (hi - float(v.value)) if hi is not None else math.inf))
                    margins.append((m if math.isfinite(m) else None, v))
            worst_m = min((m for m in margins if m[0] is not None), key=lambda m: m[0], default=None)
            w = worst_m[1] if worst_m else min(vs, key=lambda v: v.passed)
            status = next((v.status for v in vs if not v.passed), "pass")
            unit = metric_unit(metric)
            margin_text = "-"
            if worst_m is not None:
                m = worst_m[0]
                sig = f" ({m / w.std:+.1f} sigma)" if w.std else ""
                ref = abs(lo if lo is not None else hi) or 1.0
                margin_text = f"{m:+.3g}{' ' + unit if unit else ''} ({100 * m / ref:+.0f} %){sig}"
                bars.append((f"{case}: {metric} {w.limit_text}", 100 * m / ref,
                             200 * w.std / ref if w.std else 0.0, status))
            n = f"{sum(v.passed for v in vs)} of {len(vs)} pass" if len(vs) > 1 else ""
            rows.append([case, f"{metric} {w.limit_text}", source or "campaign", w.value_text,
                         fmt_value(w.std, 2) if w.std else "none given", margin_text,
                         (w.status_text if not w.passed else "pass") + (f" ({n})" if n else ""), status])
    rows = [row[:-2] + [(row[-2], row[-1])] for row in rows]
    ans.tables.append(Table("Each rule clause: limit, value (worst run), uncertainty and margin",
                            ["case", "clause", "rule", "value", "uncertainty (std)", "margin (+ inside)", "verdict"],
                            rows, "Margin: distance of the worst run's value from the limit, positive on the passing "
                                  "side; in percent of the limit and in standard uncertainties where one is known."))
    if not bars:
        return
    with style():
        fig = new_figure(7.2, 1.3 + 0.34 * len(bars))
        ax = fig.add_subplot()
        y = np.arange(len(bars))
        colour = {"pass": "#1b7a3a", "fail": "#b3261e", "marginal": "#c77700", "unavailable": "#777777"}
        errs = [b[2] for b in bars]
        ax.barh(y, [b[1] for b in bars], xerr=errs if any(errs) else None, color=[colour[b[3]] for b in bars],
                capsize=2)
        ax.set_yticks(y, [b[0] for b in bars], fontsize=7)
        ax.invert_yaxis()
        ax.axvline(0.0, color="k", lw=1.0)
        ax.set_xlabel("margin to the limit [% of the limit] (+ inside; bars: 2 sigma)")
        ax.grid(axis="y", visible=False)
        ax.set_title("Margin of each rule clause (worst run)", fontsize=10)
    ans.figures.insert(0, (f"{ans.question} The margin of each rule clause, worst run of each case, in percent of "
                           "the limit, with two standard uncertainties where the analysis gives one; green pass, red "
                           "fail, orange marginal.", "answer-rules", fig))


# --- overlays ---------------------------------------------------------------------------------


OVERLAY_LABEL_2COL = 48  # characters of a run label that two legend columns hold in the overlay's 7.4 in


def overlay_figure(loaded: list[RunData], max_runs: int = 12) -> Iterator[tuple[str, str, Figure]]:
    """Speed against distance and deceleration against time of several runs, aligned on the
    trigger (start of each run's first braking event), from the analysis' estimates."""
    from brakelab.report.views import overlay_trace

    yield from overlay_traces_figure([overlay_trace(d) for d in loaded], max_runs)


def overlay_traces_figure(traces: list[Any], max_runs: int = 12) -> Iterator[tuple[str, str, Figure]]:
    """:func:`overlay_figure` of the runs' :class:`~brakelab.report.views.OverlayTrace` (None:
    a run without an analysed braking event, left out), e.g. sent back with their run views."""
    picked = [tr for tr in traces if tr is not None][:max_runs]
    if len(picked) < 2:
        return
    # the legend below the panels: two columns of labels up to OVERLAY_LABEL_2COL characters
    # (a run's label holds its case and swept parameters), else one, the figure taller by its rows
    ncols = 2 if max(len(tr.label) for tr in picked) <= OVERLAY_LABEL_2COL else 1
    rows = -(-len(picked) // ncols)
    with style():
        fig = new_figure(7.4, 5.6 + 0.16 * rows)
        ax_v, ax_a = fig.subplots(2, 1)
        for k, tr in enumerate(picked):
            t, v, a = tr.t_s, tr.v_mps, tr.decel_mps2
            if t.size < 2:
                continue
            s = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))))
            colour, dash = COLOURS[k % len(COLOURS)], DASHES[(k // len(COLOURS)) % len(DASHES)]
            ax_v.plot(s, v * 3.6, color=colour, ls=dash, lw=1.2, label=tr.label)
            ax_a.plot(t, a, color=colour, ls=dash, lw=1.0)
        ax_v.set_xlabel("distance from the trigger [m]")
        ax_v.set_ylabel("speed [km/h]")
        ax_v.set_title("Speed against distance", fontsize=9, loc="left")
        ax_v.set_ylim(0.0, None)
        ax_a.set_xlabel("time from the trigger [s]")
        ax_a.set_ylabel("deceleration [m/s$^2$]")
        ax_a.set_title("Deceleration against time", fontsize=9, loc="left")
        fig.legend(*ax_v.get_legend_handles_labels(), loc="outside lower center", ncols=ncols, fontsize=6.5)
        fig.suptitle("Runs overlaid, aligned on the trigger")
    yield (f"Overlay of {len(picked)} runs (the runs drawn in the run views), aligned on the start of each run's "
           "first braking event and drawn to its end: estimated speed against distance, and estimated deceleration "
           "against time.",
           "overlay", fig)

