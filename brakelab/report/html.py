"""``report.html``: one self-contained page (inline CSS, figures as base64 PNG, no script, no
network), readable on screen and in print.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass, field
from html import escape

from brakelab.report.baseline import Comparison
from brakelab.report.questions import Answer, Table
from brakelab.report.results import CampaignResults, RunResult, criterion_groups, fmt_value, worst
from brakelab.report.stats import wilson_interval

METRIC_COLUMNS = 3  # metric/value pairs per row in a run's metric table
MAX_TABLE_RUNS = 40  # a case with more runs gets aggregate tables instead of a row per run
MAX_LISTED_RUNS = 20  # failing runs listed under an aggregate table
CSV_LINK = '<a href="results.csv"><code>results.csv</code></a>'  # relative: the files beside the page
JSON_LINK = '<a href="results.json"><code>results.json</code></a>'
BADGE = {"PASS": "pass", "FAIL": "fail", "ERROR": "error", "NO CRITERIA": "none"}

CSS = """
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; font-size: 14px; color: #1a1a1a;
       max-width: 1100px; margin: 0 auto; padding: 0 1.2em 3em; line-height: 1.4; }
h1 { font-size: 1.6em; margin: 0.8em 0 0.2em; } h2 { font-size: 1.3em; border-bottom: 2px solid #ccc;
       margin-top: 2em; padding-bottom: 0.2em; } h3 { font-size: 1.1em; margin-top: 1.6em; }
.meta { color: #444; font-size: 0.92em; } .badge { display: inline-block; padding: 0.05em 0.5em;
       border-radius: 0.3em; font-size: 0.8em; vertical-align: middle; color: #fff; }
.badge.pass { background: #1b7a3a; } .badge.fail { background: #b3261e; }
.badge.error { background: #6a1b9a; } .badge.none { background: #666; }
.warning { background: #fff1cc; border-left: 4px solid #c77700; padding: 0.3em 0.6em; margin: 0.4em 0; }
.question { font-size: 1.08em; font-style: italic; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 0.86em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.45em; text-align: right; vertical-align: top; }
th { background: #eee; } td.l, th.l { text-align: left; }
td.pass { background: #e3f4e6; } td.fail { background: #fbe0dd; font-weight: bold; }
td.unavailable { background: #ece3f5; } td.marginal { background: #fff1cc; } td.error { background: #ece3f5; }
td.k { text-align: left; color: #333; } .reason { display: block; font-size: 0.85em; color: #444; }
td.regression { background: #fbe0dd; } td.improvement { background: #e3f4e6; }
figure { margin: 1em 0 1.6em; page-break-inside: avoid; break-inside: avoid; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #333; margin-top: 0.3em; }
code { font-size: 0.92em; } .note { color: #555; font-size: 0.9em; }
nav ol { margin: 0.3em 0; } details summary { cursor: pointer; }
@media print { body { max-width: none; font-size: 11px; } h2 { page-break-before: auto; }
       a { color: inherit; text-decoration: none; } details > * { display: block; } }
"""


@dataclass(frozen=True)
class FigureEntry:
    """A numbered figure: PNG bytes and its caption."""

    number: int
    caption: str
    png: bytes
    anchor: str

    def html(self) -> str:
        data = base64.b64encode(self.png).decode()
        cap = escape(self.caption)
        return (
            f'<figure id="{self.anchor}"><img src="data:image/png;base64,{data}" '
            f'alt="Figure {self.number}: {cap}"><figcaption><b>Figure {self.number}.</b> {cap}</figcaption></figure>'
        )


@dataclass
class RunView:
    run: RunResult
    why: str  # failing, sweep extreme, asked for
    figures: list[FigureEntry] = field(default_factory=list)


@dataclass
class ReportPage:
    results: CampaignResults
    comparison: Comparison | None
    campaign_figures: list[FigureEntry]
    repeats: list[dict]  # rows: group, metric, n, mean, std, ci_low, ci_high
    run_views: list[RunView]
    omitted_views: int  # failing runs not shown (over the limit)
    notes: list[str] = field(default_factory=list)
    answer: Answer | None = None  # the campaign's question and its answer (figures: anchors 'answer-...')


def _table(head: list[str], rows: list[list[str]], left: int = 1) -> str:
    """Rows of already-escaped cells (a cell may be (html, css class))."""

    def cell(tag: str, i: int, c) -> str:
        text, cls = c if isinstance(c, tuple) else (c, "")
        classes = " ".join(x for x in (cls, "l" if i < left else "") if x)
        attr = f' class="{classes}"' if classes else ""
        return f"<{tag}{attr}>{text}</{tag}>"

    out = [
        "<table><thead><tr>" + "".join(cell("th", i, escape(h)) for i, h in enumerate(head)) + "</tr></thead><tbody>"
    ]
    out += ["<tr>" + "".join(cell("td", i, c) for i, c in enumerate(row)) + "</tr>" for row in rows]
    return "\n".join(out) + "</tbody></table>"


def _e(value) -> str:
    return escape(fmt_value(value))


def _verdict_cell(verdicts: list) -> str | tuple[str, str]:
    """One run's verdicts on one criterion: the value with its uncertainty and unit, the
    status and its reason; for a run of several braking events how many events failed."""
    if not verdicts:
        return ""
    if len(verdicts) == 1:
        v = verdicts[0]
        word = "" if v.status in ("pass", "fail") else f" {v.status}" + (" (counts as pass)" if v.passed else "")
        reason = f'<span class="reason">{escape(v.reason)}</span>' if v.reason else ""
        return f'<span title="{escape(v.message)}">{escape(v.value_text)}{escape(word)}</span>{reason}', v.status
    bad = [v for v in verdicts if not v.passed]
    w = worst(bad) if bad else None
    status = w.status if w else "pass"
    text = (f"{len(bad)} of {len(verdicts)} events fail; worst {w.value_text}" if w
            else f"all {len(verdicts)} events pass")
    reason = f'<span class="reason">{escape(w.reason)}</span>' if w and w.reason else ""
    title = "; ".join(f"{v.name}: {v.message}" for v in bad[:10])
    return f'<span title="{escape(title)}">{escape(text)}</span>{reason}', status


def _run_cell(r: RunResult) -> tuple[str, str]:
    word = r.status_word
    return escape(word), {"pass": "pass", "FAIL": "fail", "ERROR": "error", "no criteria": ""}[word]


def _aggregate_case(runs: list[RunResult]) -> list[str]:
    """A case of many runs: one row per criterion (counts per status, P(fail) with the Wilson
    interval), then the failing runs (at most MAX_LISTED_RUNS)."""
    keyed = [[((v.metric, v.limit_text, v.source), v) for v in r.verdicts] for r in runs]  # each key made once
    crit = list(dict.fromkeys(key for kvs in keyed for key, _ in kvs))
    rows = []
    for m, lim, src in crit:
        per_run = [[v for key, v in kvs if key == (m, lim, src)] for kvs in keyed]
        judged = [vs for vs in per_run if vs]
        worsts = [vs[0] if len(vs) == 1 else worst(vs) for vs in judged]  # the worst of one verdict: itself
        counts = {s: sum(w.status == s for w in worsts) for s in ("pass", "fail", "marginal", "unavailable")}
        failed = sum(r.in_error or any(not v.passed for v in vs) for r, vs in zip(runs, per_run))
        n = len(runs)
        lo, hi = wilson_interval(failed, n)
        rows.append([escape(f"{m} {lim}"), escape(src or "campaign"), str(n)]
                    + [(str(counts[s]), s if counts[s] and s != "pass" else "") for s in counts]
                    + [(str(n - len(judged)), "error" if n > len(judged) else "")]
                    + [(f"{100 * failed / n:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]", "fail" if failed else "pass")])
    out = [_table(["criterion", "rule", "runs", "pass", "fail", "marginal", "unavailable", "in error",
                   "P(fail) [Wilson 95 %]"], rows, left=2)]
    failing = [r for r in runs if not r.passed]
    if failing:
        frows = []
        for r in failing[:MAX_LISTED_RUNS]:
            bad = [worst(g) for g in criterion_groups(r) if any(not v.passed for v in g)]
            what = "; ".join(f"{v.metric} {v.value_text} ({v.status_text})" for v in bad) or (r.error or "")
            frows.append([escape(r.label()), f"<code>{escape(r.id)}</code>", _run_cell(r), escape(what)])
        out.append(_table(["failing run", "id", "verdict", "what failed"], frows, left=2))
        if len(failing) > MAX_LISTED_RUNS:
            out.append(f"<p class='note'>{len(failing) - MAX_LISTED_RUNS} more failing runs: {CSV_LINK}.</p>")
    return out


def _verdict_section(page: ReportPage, number: int) -> str:
    res = page.results
    counts = res.verdict_counts
    not_run = [r for r in res.runs if r.in_error]
    judged = [r for r in res.runs if r.verdicts and not r.in_error]
    out = [
        f'<section id="verdicts"><h2>{number}. Verdicts</h2>',
        f"<p>{len(res.runs)} runs: {sum(r.passed for r in judged)} passed every criterion, "
        f"{sum(not r.passed for r in judged)} failed one or more, {len(not_run)} in error (not run, log damaged or "
        f"not analysable), {sum(not r.verdicts and not r.in_error for r in res.runs)} without criteria. "
        f"Criteria judged: {counts['pass']} pass, {counts['fail']} fail, {counts['marginal']} marginal (the limit "
        f"within 2 sigma; fails unless the criterion says marginal: pass), {counts['unavailable']} unavailable "
        "(a metric that cannot be computed or trusted fails, with its reason). Values: measured +- standard "
        "uncertainty.</p>",
    ]
    if not res.has_criteria:
        out.append("<p><b>This campaign has no criteria:</b> nothing is judged and nothing passes.</p>")
    for case in dict.fromkeys(r.case for r in res.runs):
        runs = [r for r in res.runs if r.case == case]
        out.append(f"<h3>Case {escape(case)}</h3>")
        if not any(r.verdicts for r in runs):
            out.append(f"<p>{len(runs)} runs, no criteria"
                       + (f"; {sum(r.in_error for r in runs)} in error" if any(r.in_error for r in runs) else "")
                       + ".</p>")
        elif len(runs) > MAX_TABLE_RUNS:
            out += _aggregate_case(runs)
        else:
            crit = list(dict.fromkeys((v.metric, v.limit_text, v.source) for r in runs for v in r.verdicts))
            head = ["run", "id", "verdict"] + [f"{m} {lim}" + (f" ({src})" if src else "") for m, lim, src in crit]
            rows = []
            for r in runs:
                by: dict[tuple, list] = {}
                for v in r.verdicts:
                    by.setdefault((v.metric, v.limit_text, v.source), []).append(v)
                row = [escape(r.label()), f"<code>{escape(r.id)}</code>", _run_cell(r)]
                row += [_verdict_cell(by.get(key, [])) for key in crit]
                rows.append(row)
            out.append(_table(head, rows, left=2))
        for r in [r for r in runs if r.error][:MAX_LISTED_RUNS]:
            out.append(
                f'<p class="note">In error: {escape(r.label())} (<code>{escape(r.id)}</code>): {escape(r.error or "")}</p>'
            )
    out.append("</section>")
    return "\n".join(out)


def _answer_table(t: Table) -> str:
    rows = [[(escape(str(c[0])), c[1]) if isinstance(c, tuple) else escape(str(c)) for c in row] for row in t.rows]
    note = f"<p class='note'>{escape(t.note)}</p>" if t.note else ""
    return f"<h3>{escape(t.title)}</h3>" + _table(t.head, rows, left=2) + note


def _answer_section(page: ReportPage, number: int) -> str:
    a = page.answer
    out = [f'<section id="answer"><h2>{number}. The question</h2>']
    if a is None:
        out.append("<p>This campaign declares no question (a <code>report:</code> section) and none could be "
                   "inferred.</p></section>")
        return "\n".join(out)
    how = "declared by the campaign" if a.declared else "inferred: the campaign has no report: section"
    out.append(f"<p class='question'>{escape(a.question)}</p><p class='note'>View: {escape(a.view)} ({how}).</p>")
    out += [f"<p class='warning'><b>Warning:</b> {escape(w)}</p>" for w in a.warnings]
    out += [_answer_table(t) for t in a.tables[:1]]  # the answer in numbers, then its figures
    out += [f.html() for f in page.campaign_figures if f.anchor.startswith("answer-")]
    out += [_answer_table(t) for t in a.tables[1:]]
    out.append("</section>")
    return "\n".join(out)


def _baseline_section(page: ReportPage, number: int) -> str:
    c = page.comparison
    out = [f'<section id="baseline"><h2>{number}. Baseline comparison</h2>']
    if c is None:
        out.append("<p>No baseline given (<code>--baseline DIR_OR_JSON</code>).</p></section>")
        return "\n".join(out)
    base = c.baseline_campaign
    out.append(
        f"<p>Baseline: campaign <b>{escape(str(base.get('name')))}</b>, file sha256 "
        f"<code>{escape(str(base.get('sha256', ''))[:12])}</code>. {c.compared_runs} runs and "
        f"{c.compared_values} values compared: <b>{len(c.regressions)} regressions</b>, "
        f"{len(c.improvements)} improvements, "
        f"{sum(d.kind == 'within' for d in c.differences)} changes within tolerance.</p>"
    )
    moved = [d for d in c.differences if d.kind != "within"]
    if moved:
        rows = [
            [
                escape(d.run_label),
                escape(d.metric),
                _e(d.old),
                _e(d.new),
                _e(d.delta),
                escape(d.tolerance),
                (escape(d.kind), d.kind),
            ]
            for d in moved
        ]
        out.append(_table(["run", "metric", "baseline", "now", "change", "tolerance", "verdict"], rows, left=2))
    if c.missing_in_baseline:
        out.append(f"<p class='note'>New runs without a baseline: {escape(', '.join(c.missing_in_baseline))}</p>")
    if c.missing_now:
        out.append(f"<p class='note'>Baseline runs not in these results: {escape(', '.join(c.missing_now))}</p>")
    out.append("</section>")
    return "\n".join(out)


def _campaign_section(page: ReportPage, number: int) -> str:
    out = [f'<section id="campaign"><h2>{number}. Campaign metrics</h2>']
    figures = [f for f in page.campaign_figures if not f.anchor.startswith("answer-")]
    if not figures and not page.repeats:
        out.append("<p>No overlay, sweep, design check or repeats in this campaign.</p>")
    out += [f.html() for f in figures]
    if page.repeats:
        out.append("<h3>Repeats: mean, spread and 95 % confidence interval of the mean (Student t)</h3>")
        rows = [
            [
                escape(r["group"]),
                escape(r["metric"]),
                str(r["n"]),
                _e(r["mean"]),
                _e(r["std"]),
                f"{_e(r['ci_low'])} .. {_e(r['ci_high'])}",
            ]
            for r in page.repeats
        ]
        out.append(_table(["group", "metric", "n", "mean", "std", "95 % CI"], rows, left=2))
    out.append("</section>")
    return "\n".join(out)


def _run_section(page: ReportPage, number: int) -> str:
    out = [f'<section id="runs"><h2>{number}. Run views</h2>']
    if not page.run_views:
        out.append(
            "<p>No run view: every run passed and no sweep or run was asked for (<code>--runs id,...|all</code>).</p>"
        )
    if page.omitted_views:
        out.append(
            f"<p class='note'>{page.omitted_views} more failing or asked-for runs are not drawn (at most 20 run "
            "views); ask for them with <code>--runs id,...</code>.</p>"
        )
    for view in page.run_views:
        r = view.run
        word = r.status_word
        badge = f'<span class="badge {BADGE.get(word.upper(), "none")}">{escape(word)}</span>'
        out.append(f'<h3 id="run-{escape(r.id)}">{escape(r.label())} <code>{escape(r.id)}</code> {badge}</h3>')
        out.append(
            f"<p class='note'>Shown because: {escape(view.why)}. Seed {escape(str(r.seed))}, log "
            f"<code>{escape(str(r.log))}</code> (sha256 <code>{escape(str(r.log_sha256 or '')[:12])}</code>).</p>"
        )
        if r.error:
            out.append(f"<p class='warning'><b>In error:</b> {escape(r.error)}</p>")
        if r.verdicts:
            vrows = []
            for g in criterion_groups(r):
                w = worst(g)
                vrows.append([escape(f"{w.metric} {w.limit_text}"), escape(w.source or "campaign"),
                              escape(w.value_text if len(g) == 1 else f"worst {w.value_text} ({len(g)} events)"),
                              escape(fmt_value(w.std, 2) if w.std else "none given"),
                              (escape(w.status_text), w.status)])
            out.append(_table(["criterion", "rule", "value", "std", "verdict"], vrows, left=2))
        if r.warnings:
            items = "".join(f"<li>{escape(w)}</li>" for w in r.warnings)
            out.append(
                f"<details{' open' if len(r.warnings) <= 3 else ''}><summary>{len(r.warnings)} note(s) of the "
                f"analysis</summary><ul class='note'>{items}</ul></details>"
            )
        if len(r.events) == 1:  # metric/value pairs side by side
            pairs = [((escape(k), "k"), _e(v)) for k, v in r.events[0].items()]
            rows = [[c for p in pairs[i : i + METRIC_COLUMNS] for c in p] for i in range(0, len(pairs), METRIC_COLUMNS)]
            rows[-1] += [""] * (2 * METRIC_COLUMNS - len(rows[-1]))
            out.append(
                "<details open><summary>Metrics of the braking event</summary>"
                + _table(["metric", "value"] * METRIC_COLUMNS, rows, left=0)
                + "</details>"
            )
        elif r.events:
            names = list(dict.fromkeys(k for e in r.events for k in e))
            rows = [[escape(n)] + [_e(e.get(n)) for e in r.events] for n in names]
            out.append(
                f"<details><summary>Metrics of the {len(r.events)} braking events</summary>"
                + _table(["metric"] + [f"event {i}" for i in range(len(r.events))], rows)
                + "</details>"
            )
        out += [f.html() for f in view.figures]
    out.append("</section>")
    return "\n".join(out)


def _all_runs_section(page: ReportPage, key_metrics: tuple[str, ...], number: int) -> str:
    res = page.results
    present = [m for m in key_metrics if any(m in r.metrics for r in res.runs)]
    if len(res.runs) > MAX_TABLE_RUNS:
        return (f'<section id="all-runs"><h2>{number}. All runs</h2><p>{len(res.runs)} runs: every run, its '
                f"parameters, verdicts (status and reason per criterion) and metrics are in {CSV_LINK} (one row "
                f"per run and braking event) and {JSON_LINK}, beside this page; the question and the verdicts "
                f"above aggregate them and list the failing and extreme runs. A page of one row per run would "
                f"grow with the campaign: this one stays the same size.</p></section>")
    rows = [
        [
            escape(r.label()),
            f"<code>{escape(r.id)}</code>",
            escape(str(r.seed)),
            _run_cell(r),
        ]
        + [_e(r.metrics.get(m)) for m in present]
        for r in res.runs
    ]
    return (
        f'<section id="all-runs"><h2>{number}. All runs</h2>'
        + _table(["run", "id", "seed", "verdict", *present], rows, left=2)
        + "</section>"
    )


def report_html(page: ReportPage, key_metrics: tuple[str, ...]) -> bytes:
    """The whole page as UTF-8 bytes."""
    res = page.results
    c = res.campaign
    overall = res.overall
    if page.comparison and page.comparison.regressions and overall in ("PASS", "NO CRITERIA"):
        overall = "FAIL"
    badge = f'<span class="badge {BADGE[overall]}">{overall}</span>'
    title = f"brakelab report: {c.get('name', '?')}"
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{escape(title)}</title><style>{CSS}</style></head><body>",
        f"<header><h1>{escape(title)} {badge}</h1>",
        f"<p class='meta'>Campaign file <code>{escape(str(c.get('file', '?')))}</code>, sha256 "
        f"<code>{escape(str(c.get('sha256', '')))}</code>; vehicle <code>{escape(str(c.get('vehicle', '?')))}</code>; "
        f"campaign seed {escape(str(c.get('seed', '?')))}; brakelab {escape(res.brakelab_version)}.</p>",
        *[f"<p class='note'>{escape(n)}</p>" for n in page.notes],
        "</header>",
        "<nav><b>Contents</b><ol><li><a href='#answer'>The question</a></li><li><a href='#verdicts'>Verdicts</a>"
        "</li><li><a href='#baseline'>Baseline comparison</a></li><li><a href='#campaign'>Campaign metrics</a></li>"
        "<li><a href='#runs'>Run views</a></li><li><a href='#all-runs'>All runs</a></li></ol></nav>",
        _answer_section(page, 1),
        _verdict_section(page, 2),
        _baseline_section(page, 3),
        _campaign_section(page, 4),
        _run_section(page, 5),
        _all_runs_section(page, key_metrics, 6),
        "<footer><p class='note'>Written by brakelab from the campaign's manifest and logs; the same inputs give "
        "the same file. Plots: PNG, numbered in order of appearance.</p></footer>",
        "</body></html>",
    ]
    return ("\n".join(parts) + "\n").encode()
