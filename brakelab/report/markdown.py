"""``summary.md``: the verdict in GitHub-flavoured Markdown, for a job summary or a PR comment.

Tables only (no HTML, no images); long tables are cut at :data:`MAX_ROWS` rows with a line
saying how many were left out, so the file stays under GitHub's 65 536-character comment limit.
"""

from __future__ import annotations

from brakelab.report.baseline import Comparison
from brakelab.criteria import metric_unit
from brakelab.report.results import CampaignResults, criterion_groups, fmt_value, worst

MAX_ROWS = 40
KEY_METRICS = (
    "stopping_distance_m",
    "mean_decel_mps2",
    "reaction_time_s",
    "braking_efficiency",
    "brake_balance_front",
    "regen_share",
)


def _cell(value: object) -> str:
    text = value if isinstance(value, str) else fmt_value(value)
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def table(head: list[str], rows: list[list[object]], max_rows: int = MAX_ROWS) -> list[str]:
    """A GFM table; rows beyond ``max_rows`` are summarised in a line after it."""
    lines = ["| " + " | ".join(_cell(h) for h in head) + " |", "|" + "|".join(" --- " for _ in head) + "|"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows[:max_rows]]
    if len(rows) > max_rows:
        lines += ["", f"_{len(rows) - max_rows} more rows in the HTML report and results.csv._"]
    return lines


def metric_text(metrics: dict, name: str) -> str:
    """A metric with its uncertainty (``<name>_std``) and unit: '4.75 +- 0.03 m'."""
    value = metrics.get(name)
    if value is None:
        return fmt_value(None)
    std = metrics.get(f"{name}_std")
    pm = f" +- {fmt_value(std, 2)}" if isinstance(std, (int, float)) and not isinstance(std, bool) and std else ""
    unit = metric_unit(name)
    return f"{fmt_value(value)}{pm}{' ' + unit if unit and not isinstance(value, bool) else ''}"


def failure_groups(results: CampaignResults) -> list[dict]:
    """Failed, marginal-counted-as-failed and unavailable verdicts collapsed per (case,
    criterion): how many runs and events, the statuses, the worst value and a reason."""
    groups: dict[tuple[str, str, str], dict] = {}
    for run in results.runs:
        for vs in criterion_groups(run):
            bad = [v for v in vs if not v.passed]
            g = groups.setdefault(
                (run.case, vs[0].metric, vs[0].limit),
                {"case": run.case, "criterion": f"{vs[0].metric} {vs[0].limit_text}", "source": vs[0].source,
                 "runs": 0, "failed_runs": 0, "events": 0, "failed_events": 0, "statuses": {}, "bad": []},
            )
            g["runs"] += 1
            g["events"] += len(vs)
            if bad:
                g["failed_runs"] += 1
                g["failed_events"] += len(bad)
                for v in bad:
                    g["statuses"][v.status] = g["statuses"].get(v.status, 0) + 1
                g["bad"].append((run, worst(bad)))
    out = []
    for g in groups.values():
        if not g["failed_runs"]:
            continue
        w = worst([v for _, v in g["bad"]])
        run = next(r for r, v in g["bad"] if v is w)
        g["worst"] = f"{w.value_text} ({run.label()})"
        g["reason"] = next((v.reason for _, v in g["bad"] if v.reason), "")
        g["example_runs"] = [r.id for r, _ in g["bad"][:3]]
        out.append(g)
    return out


def summary_markdown(results: CampaignResults, comparison: Comparison | None = None,
                     answer_lines: list[str] | None = None) -> str:
    """The Markdown summary of a campaign's results (``answer_lines``: the campaign's
    question and its answer, from :mod:`brakelab.report.questions`)."""
    c = results.campaign
    counts = results.verdict_counts
    not_run = [r for r in results.runs if r.in_error]
    regressions = comparison.regressions if comparison else []
    overall = results.overall
    if regressions and overall in ("PASS", "NO CRITERIA"):
        overall = "FAIL"
    out = [f"# brakelab report: {c.get('name', '?')}: {overall}", ""]
    sha = str(c.get("sha256") or "")[:12]
    out += [
        f"Campaign file `{c.get('file', '?')}` (sha256 `{sha}`), vehicle `{c.get('vehicle', '?')}`, "
        f"brakelab {results.brakelab_version}.",
        "",
    ]
    judged = [r for r in results.runs if r.verdicts and not r.in_error]
    out += [
        f"**{len(results.runs)} runs**: {sum(r.passed for r in judged)} passed, "
        f"{sum(not r.passed for r in judged)} failed a criterion, {len(not_run)} in error (not run, log damaged "
        f"or not analysable), {sum(not r.verdicts and not r.in_error for r in results.runs)} without criteria. "
        f"Criteria: {counts['pass']} pass, {counts['fail']} fail, {counts['marginal']} marginal, "
        f"{counts['unavailable']} unavailable (marginal fails unless the criterion says `marginal: pass`; "
        "unavailable always fails).",
        "",
    ]
    if not results.has_criteria:
        out += ["This campaign has no criteria: nothing is judged, and nothing passes.", ""]
    if comparison is None:
        out += ["No baseline given.", ""]
    else:
        out += [
            f"Baseline: {len(regressions)} regressions, {len(comparison.improvements)} improvements over "
            f"{comparison.compared_runs} compared runs ({comparison.compared_values} values).",
            "",
        ]
    if answer_lines:
        out += answer_lines + [""]

    out += ["## Cases", ""]
    cases = list(dict.fromkeys(r.case for r in results.runs))
    rows = []
    for case in cases:
        runs = [r for r in results.runs if r.case == case]
        rows.append(
            [
                case,
                len(runs),
                sum(r.passed and bool(r.verdicts) for r in runs),
                sum(not r.in_error and not r.passed for r in runs),
                sum(r.in_error for r in runs),
            ]
        )
    out += table(["case", "runs", "passed", "failed", "in error"], rows) + [""]

    if results.has_criteria:
        groups = failure_groups(results)
        out += ["## Failed criteria", ""]
        if groups:
            out += table(
                ["case", "criterion", "failed runs", "failed events", "statuses", "worst", "reason", "source"],
                [
                    [
                        g["case"],
                        g["criterion"],
                        f"{g['failed_runs']} of {g['runs']}",
                        f"{g['failed_events']} of {g['events']}",
                        ", ".join(f"{n} {k}" for k, n in sorted(g["statuses"].items())),
                        g["worst"],
                        g["reason"],
                        g["source"] or "campaign",
                    ]
                    for g in groups
                ],
            ) + ["", "_One row per case and criterion; every run and event is in results.csv._", ""]
        else:
            out += ["None.", ""]
    if not_run:
        out += ["## Runs in error", ""]
        out += table(
            ["run", "id", "status", "reason"], [[r.label(), r.id, r.status, r.error or ""] for r in not_run]
        ) + [""]

    if comparison is not None:
        out += ["## Regressions against the baseline", ""]
        if regressions:
            out += table(
                ["run", "metric", "baseline", "now", "change", "tolerance"],
                [[d.run_label, d.metric, d.old, d.new, d.delta, d.tolerance] for d in regressions],
            ) + [""]
        else:
            out += ["None.", ""]
        if comparison.missing_in_baseline or comparison.missing_now:
            out += [
                f"Runs without a baseline: {len(comparison.missing_in_baseline)}; "
                f"baseline runs gone: {len(comparison.missing_now)}.",
                "",
            ]

    present = [m for m in KEY_METRICS if any(m in r.metrics for r in results.runs)]
    if present and len(results.runs) <= MAX_ROWS:
        out += ["## Key metrics", ""]
        out += table(
            ["run", "verdict", *present],
            [[r.label(), r.status_word, *[metric_text(r.metrics, m) for m in present]] for r in results.runs],
        ) + [""]
    elif present:
        out += [f"_Key metrics of all {len(results.runs)} runs: results.csv._", ""]
    return "\n".join(out).rstrip() + "\n"
