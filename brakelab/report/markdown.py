"""``summary.md``: the verdict in GitHub-flavoured Markdown, for a job summary or a PR comment.

Tables only (no HTML, no images); long tables are cut at :data:`MAX_ROWS` rows with a line
saying how many were left out, so the file stays under GitHub's 65 536-character comment limit.
"""

from __future__ import annotations

from brakelab.report.baseline import Comparison
from brakelab.report.results import CampaignResults, fmt_value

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


def summary_markdown(results: CampaignResults, comparison: Comparison | None = None) -> str:
    """The Markdown summary of a campaign's results."""
    c = results.campaign
    counts = results.verdict_counts
    not_run = [r for r in results.runs if r.in_error]
    regressions = comparison.regressions if comparison else []
    ok = not results.failed_runs and not regressions
    out = [f"# brakelab report: {c.get('name', '?')}: {'PASS' if ok else 'FAIL'}", ""]
    sha = str(c.get("sha256") or "")[:12]
    out += [
        f"Campaign file `{c.get('file', '?')}` (sha256 `{sha}`), vehicle `{c.get('vehicle', '?')}`, "
        f"brakelab {results.brakelab_version}.",
        "",
    ]
    out += [
        f"**{len(results.runs)} runs**: {sum(r.passed for r in results.runs)} passed, "
        f"{len(results.failed_runs) - len(not_run)} failed a criterion, {len(not_run)} in error (not run, or log not analysable). "
        f"Criteria: {counts['pass']} passed, {counts['fail']} failed, {counts['unavailable']} unavailable.",
        "",
    ]
    if comparison is None:
        out += ["No baseline given.", ""]
    else:
        out += [
            f"Baseline: {len(regressions)} regressions, {len(comparison.improvements)} improvements over "
            f"{comparison.compared_runs} compared runs ({comparison.compared_values} values).",
            "",
        ]

    out += ["## Cases", ""]
    cases = list(dict.fromkeys(r.case for r in results.runs))
    rows = []
    for case in cases:
        runs = [r for r in results.runs if r.case == case]
        rows.append(
            [
                case,
                len(runs),
                sum(r.passed for r in runs),
                sum(not r.in_error and not r.passed for r in runs),
                sum(r.in_error for r in runs),
            ]
        )
    out += table(["case", "runs", "passed", "failed", "in error"], rows) + [""]

    failed = [(r, v) for r in results.runs for v in r.failed_criteria]
    out += ["## Failed criteria", ""]
    if failed:
        out += table(
            ["run", "id", "criterion", "limit", "measured", "source"],
            [
                [
                    r.label(),
                    r.id,
                    v.name,
                    v.limit,
                    v.value if v.status == "fail" else "unavailable",
                    v.source or "campaign",
                ]
                for r, v in failed
            ],
        ) + [""]
    else:
        out += ["None.", ""]
    if not_run:
        out += ["## Runs in error", ""]
        out += table(
            ["run", "id", "status", "error"], [[r.label(), r.id, r.status, r.error or ""] for r in not_run]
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
    if present:
        out += ["## Key metrics", ""]
        out += table(
            ["run", "verdict", *present],
            [[r.label(), "pass" if r.passed else "FAIL", *[r.metrics.get(m) for m in present]] for r in results.runs],
        ) + [""]
    return "\n".join(out).rstrip() + "\n"
