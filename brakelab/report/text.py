"""The report's outcome as plain text lines (what ``brakelab report`` and ``brakelab run``
print): the overall verdict, the counts of the four statuses, each failing criterion of each
run once (value +- uncertainty with its unit, status and reason; the stops of a run
collapsed), runs in error with their reason, regressions; long lists cut with a count."""

from __future__ import annotations

from brakelab.report.results import criterion_groups, worst

MAX_LINES = 20  # per list (failures, errors, regressions)


def outcome_lines(outcome, max_lines: int = MAX_LINES) -> list[str]:
    """Lines for a terminal or a CI log (no markup: print them with markup off)."""
    res = outcome.results
    c = outcome.comparison
    counts = res.verdict_counts
    overall = res.overall
    if c is not None and c.regressions and overall in ("PASS", "NO CRITERIA"):
        overall = "FAIL"
    judged = [r for r in res.runs if r.verdicts and not r.in_error]
    lines = [
        f"{res.name}: {overall}: {len(res.runs)} runs, {sum(r.passed for r in judged)} passed, "
        f"{sum(not r.passed for r in judged)} failed, {outcome.runs_in_error} in error; criteria "
        f"{counts['pass']} pass, {counts['fail']} fail, {counts['marginal']} marginal, "
        f"{counts['unavailable']} unavailable"
    ]
    fails = []
    for r in res.runs:
        for group in criterion_groups(r):
            bad = [v for v in group if not v.passed]
            if not bad:
                continue
            w = worst(bad)
            events = f" in {len(bad)} of {len(group)} events, worst" if len(group) > 1 else ""
            fails.append(
                f"  {w.status.upper()} {r.id} {r.label()}: {w.metric}{events} = {w.value_text}, limit {w.limit_text}"
                + (f" ({w.source})" if w.source else "")
                + (f": {w.reason}" if w.reason else "")
            )
    errors = [f"  ERROR {r.id} {r.label()}: {r.error or r.status}" for r in res.runs if r.in_error]
    for block in (fails, errors):
        lines += block[:max_lines]
        if len(block) > max_lines:
            lines.append(f"  ... {len(block) - max_lines} more in the report (summary.md, results.csv)")
    if c is not None:
        lines.append(
            f"baseline: {len(c.regressions)} regressions, {len(c.improvements)} improvements over {c.compared_runs} runs"
        )
        lines += [
            f"  REGRESSION {d.run_id} {d.run_label}: {d.metric} {d.old} -> {d.new} (tolerance {d.tolerance})"
            for d in c.regressions[:max_lines]
        ]
        if len(c.regressions) > max_lines:
            lines.append(f"  ... {len(c.regressions) - max_lines} more in the report")
    from brakelab.io.storage import display

    lines += [f"wrote {display(outcome.out_dir, rel)}" for rel in outcome.outputs]
    return lines
